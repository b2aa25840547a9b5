"""What every planner shares: the result type, search limits, search nodes, the
:class:`Evaluator` protocol of FF's search and :func:`collector_paused`."""

from __future__ import annotations

import functools
import gc
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Protocol, TypeVar

from explicable.model.task import Operator

_F = TypeVar("_F", bound=Callable[..., Any])


def collector_paused(fn: _F) -> _F:
    """``fn`` with Python's cyclic garbage collector paused while it runs (and enabled
    again after, also on an error; nested calls leave it to the outermost). Reference
    counting still frees everything that is not in a cycle at once; the collector's work
    is the full collections that objects living through a search (nodes, per-state
    tables) set off, each a walk over every object of the process. For FF-EXPD they would
    be about a fifth to a third of a problem's CPU time in a long run (the mean CPU column of
    ``benchmarks/bench_expd.py``), while the cycles a search leaves are few (its tables'
    links to each other, a few thousand objects a problem), collected as soon as the
    collector runs again. Results do not depend on it (caches keyed by ``id`` check the
    object too).

    Before the collector is enabled again, one collection of the youngest generation
    (what the call allocated) frees those cycles, and when ``fn`` returns a
    :class:`SearchResult` its time is added to the result's ``time_s``: the search pays
    for its own garbage (3.4 ms of a rover problem's E3 search; docs/results.md, "The
    garbage collector"). Left to the collector, that work would come later, outside any
    timed search, as full collections it set off."""

    @functools.wraps(fn)
    def paused(*args: Any, **kwargs: Any) -> Any:
        if not gc.isenabled():
            return fn(*args, **kwargs)
        gc.disable()
        try:
            result = fn(*args, **kwargs)
            t0 = time.perf_counter()
            gc.collect(0)
            spent = time.perf_counter() - t0
        finally:
            gc.enable()
        if isinstance(result, SearchResult):
            result = replace(result, time_s=result.time_s + spent)
        return result

    return paused  # type: ignore[return-value]


@dataclass(frozen=True)
class SearchResult:
    """A planner's answer. ``plan`` is None when no plan was found; ``solvable`` is False
    when the task was proven unsolvable and None when a limit stopped the search."""

    plan: list[Operator] | None
    cost: int | None
    expanded: int
    evaluated: int
    time_s: float
    solvable: bool | None
    planner: str = ""
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def names(self) -> list[str]:
        """The plan's actions as PDDL strings."""
        return [op.name for op in self.plan or ()]


class LimitReached(Exception):
    """Raised inside a search when its time or node limit is exhausted."""


class Limits:
    """Time (seconds) and node (expansions) limits, checked cheaply."""

    __slots__ = ("deadline", "node_limit", "expanded", "evaluated", "start")

    def __init__(self, time_limit: float | None = None, node_limit: int | None = None):
        self.start = time.perf_counter()
        self.deadline = None if time_limit is None else self.start + time_limit
        self.node_limit = node_limit
        self.expanded = 0
        self.evaluated = 0

    def expand(self) -> None:
        """Count one expansion; raise :class:`LimitReached` past a limit."""
        self.expanded += 1
        if self.node_limit is not None and self.expanded > self.node_limit:
            raise LimitReached
        if self.deadline is not None and not self.expanded & 63 \
                and time.perf_counter() > self.deadline:
            raise LimitReached

    def elapsed(self) -> float:
        return time.perf_counter() - self.start


class Node:
    """A search node: a state, how it was reached and a payload for path-based evaluators."""

    __slots__ = ("state", "parent", "op", "g", "depth", "payload")

    def __init__(self, state: int, parent: Node | None, op: Operator | None, g: int,
                 depth: int, payload: Any = None):
        self.state = state
        self.parent = parent
        self.op = op
        self.g = g
        self.depth = depth
        self.payload = payload

    def plan(self) -> list[Operator]:
        """The operators from the root to this node."""
        out = []
        node: Node | None = self
        while node is not None and node.op is not None:
            out.append(node.op)
            node = node.parent
        out.reverse()
        return out


class Evaluator(Protocol):
    """Scores the nodes of FF's search (:func:`explicable.search.ff.solve`). ``payload``
    carries per-path data (e.g. FF-EXPD's labelling of the plan so far): the root's is
    ``root_payload(state)``, a child's ``child_payload(parent, op, state)``.

    An evaluator may also have ``on_fallback()``, called before the complete best-first
    search replaces a failed hill-climbing."""

    def root_payload(self, state: int) -> Any:
        """The payload of the search's root."""
        ...

    def child_payload(self, parent: Node, op: Operator, state: int) -> Any:
        """The payload of ``parent``'s child by ``op`` (in ``state``)."""
        ...

    def evaluate(self, node: Node) -> tuple[float, Sequence[Operator]]:
        """``(h, helpful actions)``; ``h = inf`` marks a dead end."""
        ...
