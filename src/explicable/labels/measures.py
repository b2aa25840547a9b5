"""Explicability ``θ`` and predictability ``β`` of a labelled plan (spec section 2).

``labels`` is the sequence of ``N + 1`` label pairs of a plan ``⟨a_0 … a_N⟩`` (``labels[0]``
belongs to the null action ``a_0``). Other measures plug in through :data:`MEASURES`: any
callable from such a sequence to a number in ``[0, 1]``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Protocol


class _Labelled(Protocol):
    current: frozenset[str]
    next: frozenset[str]


Measure = Callable[[Sequence[_Labelled]], float]


def _check(labels: Sequence[_Labelled]) -> int:
    if len(labels) == 0:
        raise ValueError("a labelled plan has at least the label pair of a_0")
    return len(labels) - 1


def theta(labels: Sequence[_Labelled]) -> float:
    """Explicability: the share of the real actions ``a_1..a_N`` with a non-empty current
    label; ``1.0`` when ``N = 0``."""
    n = _check(labels)
    if n == 0:
        return 1.0
    return sum(1 for lp in labels[1:] if lp.current) / n


def beta(labels: Sequence[_Labelled]) -> float:
    """Predictability: the share of ``a_0..a_N`` whose current label is one task and whose
    next label is the current label of the next action with a different current label
    (``a_j``; ``j = N`` when there is none), or is empty together with every later next
    label."""
    n = _check(labels)
    cur = [frozenset(lp.current) for lp in labels]
    nxt = [frozenset(lp.next) for lp in labels]
    # empty_from[i]: every L²(a_k), k >= i, is empty
    empty_from = [False] * (n + 2)
    empty_from[n + 1] = True
    for i in range(n, -1, -1):
        empty_from[i] = empty_from[i + 1] and not nxt[i]
    # j for each i, scanning from the end: nearest later index whose current label differs
    count = 0
    j_of = [n] * (n + 1)
    for i in range(n - 1, -1, -1):
        if cur[i + 1] != cur[i]:
            j_of[i] = i + 1
        else:
            j_of[i] = j_of[i + 1]
    for i in range(n + 1):
        if len(cur[i]) != 1:
            continue
        if nxt[i] == cur[j_of[i]] or empty_from[i]:
            count += 1
    return count / (n + 1)


#: measure name -> function; the two defaults of every experiment, more can be registered
MEASURES: dict[str, Measure] = {"theta": theta, "beta": beta}


def register_measure(name: str, fn: Measure) -> None:
    """Add a plug-in measure (a mapping from a label sequence to ``[0, 1]``)."""
    if not name.isidentifier():
        raise ValueError(f"measure name {name!r} must be an identifier")
    MEASURES[name] = fn
