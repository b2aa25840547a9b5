"""Label pairs: the current and next task labels of one action (spec section 2).

A labelled plan of ``N`` actions has ``N + 1`` :class:`LabelPair` s; the first belongs to the
null action ``a_0`` and has the current label ``{START}``.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from explicable.errors import InputError

#: the pseudo-task of the null action ``a_0``
START = "START"

#: a task name: letters, digits, ``_``, ``.``, ``-`` (not ``-`` alone, which means ``∅`` in
#: a key); ``+`` and ``/`` are the separators of :meth:`LabelPair.key`
_TASK_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.\-]*\Z")


def valid_task_name(name: object) -> bool:
    """True when ``name`` can be a task name (and so part of a :meth:`LabelPair.key`)."""
    return isinstance(name, str) and name != "-" and _TASK_RE.match(name) is not None


def _task_set(tasks: Iterable[str] | str, what: str) -> frozenset[str]:
    if isinstance(tasks, str):
        tasks = (tasks,)
    out = frozenset(tasks)
    for t in out:
        if not valid_task_name(t):
            raise ValueError(f"invalid task name {t!r} in the {what} label "
                             "(letters, digits, '_', '.', '-'; not '-' alone)")
    return out


def _key_part(tasks: frozenset[str]) -> str:
    return "+".join(sorted(tasks)) or "-"


@dataclass(frozen=True)
class LabelPair:
    """The labels of one action: ``current`` = ``L(a_i)``, ``next`` = ``L²(a_i)``.

    An empty set is ``∅`` (inexplicable / unpredictable or nothing left).
    """

    current: frozenset[str] = frozenset()
    next: frozenset[str] = frozenset()

    def __post_init__(self) -> None:
        object.__setattr__(self, "current", _task_set(self.current, "current"))
        object.__setattr__(self, "next", _task_set(self.next, "next"))

    def key(self) -> str:
        """The canonical string, e.g. ``START/COLLECT``, ``-/-``, ``COLLECT+STORE/STORE``."""
        return _key_part(self.current) + "/" + _key_part(self.next)

    @classmethod
    def from_key(cls, key: str) -> LabelPair:
        """The inverse of :meth:`key`; :class:`ValueError` for a malformed key."""
        if not isinstance(key, str) or key.count("/") != 1:
            raise ValueError(f"malformed label key {key!r} (expected CURRENT/NEXT)")
        parts = []
        for part in key.split("/"):
            if part == "-":
                parts.append(frozenset())
                continue
            names = part.split("+")
            if not part or not all(valid_task_name(n) for n in names):
                raise ValueError(f"malformed label key {key!r}")
            parts.append(frozenset(names))
        return cls(parts[0], parts[1])

    def to_json(self) -> dict[str, list[str]]:
        """``{"current": [sorted tasks], "next": [sorted tasks]}``."""
        return {"current": sorted(self.current), "next": sorted(self.next)}

    @classmethod
    def from_json(cls, obj: object, where: str | Path | None = None,
                  line: int | None = None) -> LabelPair:
        """A pair from its JSON form; :class:`InputError` (naming ``where``/``line``) if bad."""
        if not isinstance(obj, Mapping):
            raise InputError("a label must be an object {\"current\": [...], \"next\": [...]}",
                             where, line)
        extra = set(obj) - {"current", "next"}
        if extra:
            raise InputError(f"unknown key(s) in a label: {', '.join(sorted(extra))}",
                             where, line)
        sets = []
        for k in ("current", "next"):
            v = obj.get(k, [])
            if not isinstance(v, list) or not all(isinstance(t, str) for t in v):
                raise InputError(f"label {k!r} must be a list of task names", where, line)
            if len(set(v)) != len(v):
                raise InputError(f"label {k!r} names a task twice: {v}", where, line)
            sets.append(v)
        try:
            return cls(frozenset(sets[0]), frozenset(sets[1]))
        except ValueError as exc:
            raise InputError(str(exc), where, line) from None

    def __str__(self) -> str:
        return self.key()


def pair(current: Iterable[str] | str = (), next: Iterable[str] | str = ()) -> LabelPair:  # noqa: A002
    """A :class:`LabelPair` from any iterables of task names (a string is one task)."""
    return LabelPair(_task_set(current, "current"), _task_set(next, "next"))
