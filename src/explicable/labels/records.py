"""The dataset format (JSON Lines, ``interfaces.md`` "The dataset format").

One dataset line is a :class:`Record` (a plan with its
:class:`~explicable.labels.pairs.LabelPair` s); unknown keys are kept in
:attr:`Record.extra` and written back.

Readers reject a bad line with an :class:`~explicable.errors.InputError` naming the file and
the 1-based line; they never skip one silently (blank lines are not records and are passed
over).
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.fileio import atomic_write_text
from explicable.labels.pairs import START, LabelPair, valid_task_name

#: the standard keys of a dataset line, in the order they are written
STANDARD_KEYS = ("id", "domain", "problem", "scenario", "public_goal", "tasks", "plan",
                 "labels", "source", "score")


@dataclass
class Record:
    """One dataset line (one plan). ``labels`` is None when the plan is unlabelled."""

    id: str
    domain: str
    plan: list[str]
    tasks: list[str]
    problem: str | None = None
    scenario: dict[str, Any] | None = None
    public_goal: list[str] = field(default_factory=list)
    labels: list[LabelPair] | None = None
    source: str | None = None
    score: float | int | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n(self) -> int:
        """``N``, the number of real actions."""
        return len(self.plan)

    def to_json(self) -> dict[str, Any]:
        """The JSON object of this line: standard keys in a fixed order, then ``extra``
        (sorted). ``labels`` is left out when the plan is unlabelled."""
        out: dict[str, Any] = {
            "id": self.id, "domain": self.domain, "problem": self.problem,
            "scenario": self.scenario, "public_goal": list(self.public_goal),
            "tasks": list(self.tasks), "plan": list(self.plan),
        }
        if self.labels is not None:
            out["labels"] = [p.to_json() for p in self.labels]
        out["source"] = self.source
        out["score"] = self.score
        for k in sorted(self.extra):
            if k not in out:
                out[k] = self.extra[k]
        return out

    @classmethod
    def from_json(cls, obj: object, where: str | Path | None = None,
                  line: int | None = None) -> Record:
        """Check and convert one parsed line; :class:`InputError` naming ``where``:``line``."""
        if not isinstance(obj, Mapping):
            raise InputError("a dataset line must be a JSON object", where, line)

        def fail(msg: str) -> InputError:
            rid = obj.get("id")
            prefix = f"record {rid!r}: " if isinstance(rid, str) else ""
            return InputError(prefix + msg, where, line)

        for k in ("id", "domain", "plan", "tasks"):
            if k not in obj:
                raise fail(f"missing key {k!r}")
        rid, domain, plan, tasks = obj["id"], obj["domain"], obj["plan"], obj["tasks"]
        _check_required(rid, domain, plan, tasks, fail)
        problem, scenario, public_goal, source, score = _optional_fields(obj, fail)
        raw = obj.get("labels")
        labels = None if raw is None else _labels(raw, plan, tasks, fail)
        extra = {k: v for k, v in obj.items() if k not in STANDARD_KEYS}
        return cls(id=rid, domain=domain, plan=list(plan), tasks=list(tasks), problem=problem,
                   scenario=scenario, public_goal=list(public_goal), labels=labels,
                   source=source, score=score, extra=extra)


def _check_required(rid: object, domain: object, plan: object, tasks: object,
                    fail: Callable[[str], InputError]) -> None:
    """The checks of a line's ``id``, ``domain``, ``plan`` and ``tasks``."""
    if not isinstance(rid, str) or not rid:
        raise fail("'id' must be a non-empty string")
    if not isinstance(domain, str) or not domain:
        raise fail("'domain' must be a non-empty string")
    if not isinstance(plan, list) or not all(isinstance(a, str) and a.strip() for a in plan):
        raise fail("'plan' must be a list of actions like \"(navigate l1 l2)\"")
    if not isinstance(tasks, list) or not all(isinstance(t, str) for t in tasks):
        raise fail("'tasks' must be a list of task names")
    for t in tasks:
        if not valid_task_name(t) or t == START:
            raise fail(f"invalid task name {t!r} in 'tasks' (letters, digits, '_', '.', "
                       f"'-'; not '-' alone, not {START})")
    if len(set(tasks)) != len(tasks):
        raise fail("'tasks' lists a task twice")


def _optional_fields(obj: Mapping[str, Any], fail: Callable[[str], InputError]
                     ) -> tuple[str | None, dict | None, list, str | None, float | None]:
    """A line's checked ``problem``, ``scenario``, ``public_goal`` ([] when absent or
    null), ``source`` and ``score``."""
    problem = obj.get("problem")
    if problem is not None and not isinstance(problem, str):
        raise fail("'problem' must be PDDL text (a string) or null")
    scenario = obj.get("scenario")
    if scenario is not None and not isinstance(scenario, dict):
        raise fail("'scenario' must be an object or null")
    public_goal = obj.get("public_goal", [])
    if public_goal is None:
        public_goal = []
    if not isinstance(public_goal, list) or not all(isinstance(a, str) for a in public_goal):
        raise fail("'public_goal' must be a list of atoms")
    source = obj.get("source")
    if source is not None and not isinstance(source, str):
        raise fail("'source' must be a string or null")
    score = obj.get("score")
    if score is not None and (isinstance(score, bool) or not isinstance(score, int | float)
                              or not 1 <= score <= 10):
        raise fail(f"'score' must be a number from 1 to 10 or null, not {score!r}")
    return problem, scenario, public_goal, source, score


def _labels(raw: object, plan: list[str], tasks: list[str],
            fail: Callable[[str], InputError]) -> list[LabelPair]:
    """A line's checked ``labels``: one pair for ``a_0`` and one per action, over
    ``tasks``, with ``START`` only as ``a_0``'s current label."""
    if not isinstance(raw, list):
        raise fail("'labels' must be a list of label pairs")
    if len(raw) != len(plan) + 1:
        raise fail(f"{len(raw)} label pairs for {len(plan)} actions "
                   f"(expected {len(plan) + 1}: one for a_0 and one per action)")
    allowed = set(tasks)
    labels = []
    for i, item in enumerate(raw):
        try:
            lp = LabelPair.from_json(item)
        except InputError as exc:
            raise fail(f"label {i}: {exc.message}") from None
        unknown = (lp.current | lp.next) - allowed - {START}
        if unknown:
            raise fail(f"label {i}: task(s) {', '.join(sorted(unknown))} not in "
                       f"'tasks' {tasks}")
        if i == 0 and lp.current != {START}:
            raise fail(f"label 0 (a_0) must have the current label [\"{START}\"]")
        if (i > 0 and START in lp.current) or START in lp.next:
            raise fail(f"label {i}: {START} may only be the current label of a_0")
        labels.append(lp)
    return labels


def dumps_record(record: Record) -> str:
    """One dataset line (no newline): compact, UTF-8, standard keys in a fixed order and
    nested objects with sorted keys, so equal records give equal bytes."""
    obj = record.to_json()
    parts = [json.dumps(k, ensure_ascii=False) + ":"
             + json.dumps(v, ensure_ascii=False, sort_keys=True, separators=(",", ":"),
                          allow_nan=False)
             for k, v in obj.items()]
    return "{" + ",".join(parts) + "}"


def parse_record(text: str, where: str | Path | None = None, line: int | None = None) -> Record:
    """One dataset line from its text."""
    try:
        obj = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(f"not valid JSON: {exc.msg} (column {exc.colno})", where, line) from None
    except ValueError as exc:  # e.g. an integer of more digits than Python converts
        raise InputError(f"not valid JSON: {str(exc).split(';')[0]}", where, line) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", where, line) from None
    return Record.from_json(obj, where, line)


def iter_dataset(path: str | Path) -> Iterator[Record]:
    """The records of a JSON Lines dataset, one at a time, in file order."""
    for _, record in iter_dataset_lines(path):
        yield record


def iter_dataset_lines(path: str | Path) -> Iterator[tuple[int, Record]]:
    """``(line number, record)`` for each record of a JSON Lines dataset, in file order."""
    p = Path(path)
    try:
        fh = p.open("rb")
    except FileNotFoundError:
        raise InputError("dataset file not found", p) from None
    except OSError as exc:
        raise InputError(f"cannot read dataset: {exc.strerror or exc}", p) from None
    with fh:
        for number, raw in enumerate(fh, 1):
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError:
                raise InputError("not UTF-8 text", p, number) from None
            if not text.strip():
                continue
            yield number, parse_record(text, p, number)


def read_dataset(path: str | Path) -> list[Record]:
    """All records of a JSON Lines dataset."""
    return list(iter_dataset(path))


def dumps_dataset(records: Iterable[Record]) -> str:
    """The text of a dataset file: one :func:`dumps_record` line per record."""
    return "".join(dumps_record(r) + "\n" for r in records)


def write_dataset(path: str | Path, records: Iterable[Record]) -> None:
    """Write ``records`` to ``path`` as JSON Lines, atomically."""
    atomic_write_text(path, dumps_dataset(records))
