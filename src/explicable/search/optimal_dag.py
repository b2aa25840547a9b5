"""Every optimal plan of a task at once, or every plan within a slack of the optimal cost:
the graph of the states on such a plan.

:func:`optimal_dag` runs A* from the initial state with a *consistent* heuristic and does
not stop at the first goal: it expands every state whose ``f = g + h`` is at most the bound
``B = C* + slack`` (``C*`` the optimal cost). With a consistent heuristic each of these
states is expanded with its least cost from the initial state ``g*``, and every state ``s``
on a plan of cost at most ``B`` has ``f(s) ≤ g*(s) + h*(s) ≤ B``, so the whole plan lies in
the expanded graph. One backward sweep over the expanded steps then gives each state's
distance to a goal state *within that graph*, ``d(s)``: at least ``h*(s)``, and exact along
every plan within ``B``. A step ``s → s'`` taken at cost ``g`` from the initial state
continues a plan within the bound exactly when ``g + cost + d(s') ≤ B``
(:meth:`OptimalDag.steps`), so walking such steps forward gives the plans within the bound
and nothing else, without a dead end. With ``slack`` 0 these are the optimal plans, and the
graph is a DAG (every step raises ``g*``); with a slack a walk may come back to a state (a
loop), which a walker must leave out.

States are identified by ``state & key`` (all facts by default). With the facts relevant
to the goal as ``key`` (:class:`explicable.heuristics.layers.RelaxedLayers`), states that
differ only in facts no goal needs are one, as the exact distance tables
(:mod:`explicable.heuristics.exact`) identify them: such facts enable nothing the goal
needs, so both states have the same plans.

Where the expansion limit or the deadline stops A* after it found ``C*`` with every state
of ``f < F`` expanded, the bound becomes ``F − 1`` (costs are integers) if that is still at
least ``C*``: fewer plans, all of them within the bound.

Used for E7's optimal-plan oracle (:class:`explicable.datasets.optimal.OptimalPlans`, with
``h^max``) and for FF-EXPD's choice among the plans within a slack of the optimal cost
(:mod:`explicable.synthesis.optimal`, with the exact tables' lower bound).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from heapq import heappop, heappush

from explicable.model.task import Operator, Task

INF = float("inf")

#: A*'s expansions before :func:`optimal_dag` gives up by default (FF-EXPD's; the rover's
#: E3 problems take at most a few hundred for the optimal plans, a few thousand with a
#: slack of 2)
MAX_EXPANSIONS = 5_000


class TooLarge(Exception):
    """The search for the optimal plans expanded more than its limit, or its heuristic
    does not know a state (a table that grew beyond its own limit)."""


@dataclass(frozen=True)
class OptimalDag:
    """The states on a plan of ``task`` of cost at most ``bound`` (module docstring): the
    optimal ``cost`` (in actions when ``unit``), the least cost ``g`` from the initial state
    of every state seen, each state's distance ``to_goal`` within the graph, the ``alive``
    states (on a plan within the bound; each state by ``state & key``), and A*'s
    expansions."""

    task: Task
    cost: float
    bound: float
    key: int
    unit: bool
    g: dict[int, float]
    to_goal: dict[int, float]
    alive: frozenset[int]
    expanded: int

    def steps(self, state: int, g: float, bound: float | None = None
              ) -> Iterator[tuple[Operator, int, bool]]:
        """The steps from ``state``, reached at cost ``g`` by a walk of :meth:`steps` from
        the initial state, that continue a plan of cost at most ``bound`` (default and at
        most: the graph's): ``(operator, next state, whether it is a goal state)``, in the
        task's operator order."""
        task, key, to_goal, unit = self.task, self.key, self.to_goal, self.unit
        bound = self.bound if bound is None else min(bound, self.bound)
        for op in task.applicable(state):
            s1 = task.apply(state, op)
            g1 = g + (1 if unit else op.cost)
            if task.is_goal(s1):
                if g1 <= bound:
                    yield op, s1, True
                continue
            d = to_goal.get(s1 & key)
            if d is not None and g1 + d <= bound:
                yield op, s1, False


def optimal_dag(task: Task, heuristic: Callable[..., float], key: int = -1,
                unit: bool = False, max_expansions: int = MAX_EXPANSIONS,
                deadline: float | None = None, slack: float = 0,
                cutoff: bool = False) -> OptimalDag | None:
    """The plans of ``task`` (``unit``: in actions) of cost at most the optimal cost plus
    ``slack`` as an :class:`OptimalDag`, by A* with ``heuristic`` (consistent and admissible
    for those costs; ``inf`` for a dead end; it may raise :class:`TooLarge`); None when the
    goal cannot be reached. :class:`TooLarge` when A* would expand more than
    ``max_expansions`` states or is still expanding at ``deadline`` (a
    :func:`time.perf_counter` value) before every state of ``f ≤ C*`` is expanded (later,
    the bound shrinks: module docstring).

    ``cutoff``: the heuristic takes a second argument, the largest value that matters
    (``inf`` until the bound is known, then the bound less the state's ``g``), and may
    return any value above it when its own is above it: a state beyond the bound is never
    expanded, so its exact value is not needed (FF-EXPD's lower bound then skips the rest of
    its tables). The graph is the same."""
    if slack < 0:
        raise ValueError(f"the slack must be at least 0, not {slack}")
    s0 = task.init
    g: dict[int, float] = {s0 & key: 0}
    h0 = heuristic(s0, INF) if cutoff else heuristic(s0)
    if h0 == INF:
        return None
    heap: list[tuple[float, float, int, int]] = [(h0, 0, 0, s0)]
    counter = 1
    cost = bound = INF
    #: expanded key -> (successor key, the step's cost, whether a goal state)
    edges: dict[int, list[tuple[int, float, bool]]] = {}
    while heap:
        f, gs, _, s = heappop(heap)
        if f > bound:
            break
        k = s & key
        if gs > g[k] or k in edges:
            continue
        if task.is_goal(s):
            if gs < cost:
                cost, bound = gs, gs + slack
            continue
        late = deadline is not None and not len(edges) % 64 and time.perf_counter() > deadline
        if len(edges) >= max_expansions or late:
            if f - 1 >= cost:   # every state of f < F expanded: plans of cost < F
                bound = f - 1
                break
            raise TooLarge("the time limit came first" if late
                           else f"more than {max_expansions} states with f <= C*")
        out = edges[k] = []
        for op in task.applicable(s):
            s1 = task.apply(s, op)
            k1, c = s1 & key, (1 if unit else op.cost)
            out.append((k1, c, task.is_goal(s1)))
            g1 = gs + c
            if g1 < g.get(k1, INF):
                g[k1] = g1
                if cutoff:
                    h1 = heuristic(s1, bound - g1)
                    if g1 + h1 > bound:
                        continue   # beyond the bound: never expanded
                else:
                    h1 = heuristic(s1)
                if h1 < INF:
                    heappush(heap, (g1 + h1, g1, counter, s1))
                    counter += 1
    if cost == INF:
        return None
    # the backward sweep: each state's distance to a goal state within the graph
    # (Dijkstra over the expanded steps reversed)
    into: dict[int, list[tuple[int, float]]] = {}
    to_goal: dict[int, float] = {}
    queue: list[tuple[float, int]] = []
    for k, out in edges.items():
        for k1, c, goal in out:
            if goal:
                if c < to_goal.get(k, INF):
                    to_goal[k] = c
                    heappush(queue, (c, k))
            else:
                into.setdefault(k1, []).append((k, c))
    done: set[int] = set()
    while queue:
        d, k1 = heappop(queue)
        if k1 in done:
            continue
        done.add(k1)
        for k, c in into.get(k1, ()):
            if d + c < to_goal.get(k, INF):
                to_goal[k] = d + c
                heappush(queue, (d + c, k))
    alive = frozenset(k for k, d in to_goal.items() if g[k] + d <= bound)
    return OptimalDag(task, cost, bound, key, unit, g, to_goal, alive, len(edges))
