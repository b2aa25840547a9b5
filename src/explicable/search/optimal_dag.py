"""Every optimal plan of a task at once: the graph of the states on some optimal plan.

:func:`optimal_dag` runs A* from the initial state with a *consistent* heuristic and does
not stop at the first goal: it expands every state whose ``f = g + h`` is at most the
optimal cost ``C*``. With a consistent heuristic each of these states is expanded with its
least cost from the initial state ``g*``, and every state on an optimal plan has
``f ≤ C*``, so a step ``s → s'`` lies on an optimal plan exactly when ``g*(s') = g*(s) +
cost`` and ``s'`` is a goal state at ``C*`` or itself *alive* (such a step leaves it); the
alive states are found by one backward sweep over the expanded steps. Walking the alive
steps forward from the initial state (:meth:`OptimalDag.steps`) gives the optimal plans,
and nothing else.

States are identified by ``state & key`` (all facts by default). With the facts relevant
to the goal as ``key`` (:class:`explicable.heuristics.layers.RelaxedLayers`), states that
differ only in facts no goal needs are one, as the exact distance tables
(:mod:`explicable.heuristics.exact`) identify them: such facts enable nothing the goal
needs, so both states have the same optimal plans.

Used for E7's optimal-plan oracle (:class:`explicable.datasets.optimal.OptimalPlans`, with
``h^max``) and for FF-EXPD's choice among optimal plans (:mod:`explicable.synthesis.optimal`,
with the exact tables' lower bound).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from heapq import heappop, heappush

from explicable.model.task import Operator, Task

INF = float("inf")

#: A*'s expansions before :func:`optimal_dag` gives up by default (FF-EXPD's; the rover's
#: E3 problems take at most a few hundred)
MAX_EXPANSIONS = 5_000


class TooLarge(Exception):
    """The search for the optimal plans expanded more than its limit, or its heuristic
    does not know a state (a table that grew beyond its own limit)."""


@dataclass(frozen=True)
class OptimalDag:
    """The states on an optimal plan of ``task`` (module docstring): the optimal ``cost``
    (in actions when ``unit``), the least cost ``g`` from the initial state of every state
    seen and the ``alive`` states (each by ``state & key``), and A*'s expansions."""

    task: Task
    cost: float
    key: int
    unit: bool
    g: dict[int, float]
    alive: frozenset[int]
    expanded: int

    def steps(self, state: int, g: float) -> Iterator[tuple[Operator, int, bool]]:
        """The steps from ``state`` (reached at cost ``g`` on an optimal plan: the initial
        state or an alive state) that continue an optimal plan: ``(operator, next state,
        whether it is a goal state)``, in the task's operator order."""
        task, key, best, alive, cost, unit = (self.task, self.key, self.g, self.alive,
                                              self.cost, self.unit)
        for op in task.applicable(state):
            s1 = task.apply(state, op)
            g1 = g + (1 if unit else op.cost)
            k1 = s1 & key
            if best.get(k1) != g1:
                continue
            if task.is_goal(s1):
                if g1 == cost:
                    yield op, s1, True
            elif k1 in alive:
                yield op, s1, False


def optimal_dag(task: Task, heuristic: Callable[[int], float], key: int = -1,
                unit: bool = False, max_expansions: int = MAX_EXPANSIONS,
                deadline: float | None = None) -> OptimalDag | None:
    """The optimal plans of ``task`` (``unit``: fewest actions) as an :class:`OptimalDag`,
    by A* with ``heuristic`` (consistent and admissible for those costs; ``inf`` for a dead
    end; it may raise :class:`TooLarge`); None when the goal cannot be reached.
    :class:`TooLarge` when A* would expand more than ``max_expansions`` states, or is still
    expanding at ``deadline`` (a :func:`time.perf_counter` value)."""
    s0 = task.init
    g: dict[int, float] = {s0 & key: 0}
    h0 = heuristic(s0)
    if h0 == INF:
        return None
    heap: list[tuple[float, float, int, int]] = [(h0, 0, 0, s0)]
    counter = 1
    cost = INF
    #: expanded key -> (successor key, its cost from the root, whether a goal state)
    edges: dict[int, list[tuple[int, float, bool]]] = {}
    while heap:
        f, gs, _, s = heappop(heap)
        if f > cost:
            break
        k = s & key
        if gs > g[k] or k in edges:
            continue
        if task.is_goal(s):
            cost = min(cost, gs)
            continue
        if len(edges) >= max_expansions:
            raise TooLarge(f"more than {max_expansions} states with f <= C*")
        if deadline is not None and not len(edges) % 64 and time.perf_counter() > deadline:
            raise TooLarge("the time limit came first")
        out = edges[k] = []
        for op in task.applicable(s):
            s1 = task.apply(s, op)
            k1, g1 = s1 & key, gs + (1 if unit else op.cost)
            out.append((k1, g1, task.is_goal(s1)))
            if g1 < g.get(k1, INF):
                g[k1] = g1
                h1 = heuristic(s1)
                if h1 < INF:
                    heappush(heap, (g1 + h1, g1, counter, s1))
                    counter += 1
    if cost == INF:
        return None
    # the backward sweep: a state is alive when one of its optimal steps reaches a goal
    # state at the optimal cost or an alive state
    into: dict[int, list[int]] = {}
    alive: set[int] = set()
    todo: list[int] = []
    for k, out in edges.items():
        for k1, g1, goal in out:
            if g.get(k1) != g1:
                continue
            if goal:
                if g1 == cost and k not in alive:
                    alive.add(k)
                    todo.append(k)
            else:
                into.setdefault(k1, []).append(k)
    while todo:
        k1 = todo.pop()
        for k in into.get(k1, ()):
            if k not in alive:
                alive.add(k)
                todo.append(k)
    return OptimalDag(task, cost, key, unit, g, frozenset(alive), len(edges))
