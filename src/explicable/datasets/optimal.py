"""Every cost-optimal plan of a small task, counted and sampled uniformly.

:class:`OptimalPlans` runs A* with ``h^max`` (admissible and consistent) and keeps
expanding until every node with ``f <= C*`` is expanded: with a consistent heuristic
every state on an optimal plan is then expanded with its optimal ``g``. The optimal plans
are the paths of the DAG of edges ``s -> s'`` with ``g(s) + c = g(s')`` that end in a
goal state at ``g = C*``; counting the paths from each state (in decreasing ``g``, costs
are positive) gives their number and a uniform sampler (each step chosen in proportion to
the plans through it), and small DAGs are enumerated outright. This is the optimal-plan
oracle of E7 (``explicable.experiments.e7``) for domains without a solver of their own
(the rover has :mod:`explicable.domains.rover.solver`).

``heuristic`` replaces ``h^max``; it must be admissible and consistent. The exact
unit-cost distances of :class:`explicable.heuristics.exact.ExactDistances` for the task's
goal are (:func:`unit_distance_heuristic`): with unit costs they are ``h*`` itself, and
the search expands only the states of optimal plans; with costs of at least 1 they are a
lower bound that changes by at most 1 a step.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from heapq import heappop, heappush

from explicable.heuristics.relaxed import INF, Relaxation
from explicable.model.task import Operator, Task


class TooLarge(Exception):
    """The search for the optimal plans expanded more than its node limit."""


class OptimalPlans:
    """The optimal plans of ``task`` (``unit``: fewest actions) as a counted DAG.

    :class:`TooLarge` when more than ``node_limit`` states have ``f <= C*``; ``cost`` is
    None when the goal cannot be reached.
    """

    def __init__(self, task: Task, unit: bool = False, node_limit: int = 200_000,
                 heuristic: Callable[[int], float] | None = None):
        self.task = task
        h = heuristic or Relaxation(task, unit=unit).hmax
        g: dict[int, int] = {task.init: 0}
        h0 = h(task.init)
        self.cost: int | None = None
        #: state -> [(operator, successor)] of the DAG (before pruning to optimal plans)
        edges: dict[int, list[tuple[Operator, int]]] = {}
        goals: set[int] = set()
        if h0 == INF:
            self.count = 0
            self._count: dict[int, int] = {}
            self._edges = edges
            return
        heap = [(h0, 0, task.init)]
        best = INF
        expanded = 0
        closed: set[int] = set()
        while heap:
            f, gs, s = heappop(heap)
            if f > best:
                break
            if s in closed or gs > g[s]:
                continue
            closed.add(s)
            if task.is_goal(s):
                best = gs if best == INF else best
                if gs == best:
                    goals.add(s)
                continue
            expanded += 1
            if expanded > node_limit:
                raise TooLarge(f"more than {node_limit} states with f <= C*")
            out = edges[s] = []
            for op in task.applicable(s):
                t = task.apply(s, op)
                gt = gs + (1 if unit else op.cost)
                old = g.get(t)
                if old is not None and gt > old:
                    continue
                out.append((op, t))
                if old is None or gt < old:
                    g[t] = gt
                    ht = h(t)
                    if ht < INF:
                        heappush(heap, (gt + ht, gt, t))
        if best == INF:
            self.count = 0
            self._count = {}
            self._edges = edges
            return
        self.cost = int(best)
        count: dict[int, int] = {s: 1 for s in goals}
        for s in sorted(edges, key=g.__getitem__, reverse=True):
            gs = g[s]
            c = 0
            kept = []
            for op, t in edges[s]:
                n = count.get(t, 0)
                if n and g[t] == gs + (1 if unit else op.cost):
                    kept.append((op, t))
                    c += n
            edges[s] = kept
            if c:
                count[s] = c
        self.count = count.get(task.init, 0)
        self._count = count
        self._edges = edges
        self.expanded = expanded

    def sample(self, rng: random.Random) -> list[str]:
        """One optimal plan, uniformly at random among all of them."""
        if not self.count:
            raise ValueError("the task has no plan")
        s, plan = self.task.init, []
        while True:
            options = self._edges.get(s)
            if not options:  # a goal state at C*
                return plan
            pick = rng.randrange(self._count[s])
            for op, t in options:
                pick -= self._count[t]
                if pick < 0:
                    plan.append(op.name)
                    s = t
                    break

    def plans(self, limit: int) -> list[list[str]] | None:
        """Every optimal plan (in operator order) when there are at most ``limit``, else
        None."""
        if self.count > limit:
            return None
        out: list[list[str]] = []

        def walk(s: int, prefix: list[str]) -> None:
            options = self._edges.get(s)
            if not options:
                out.append(list(prefix))
                return
            for op, t in options:
                prefix.append(op.name)
                walk(t, prefix)
                prefix.pop()

        if self.count:
            walk(self.task.init, [])
        return out


def unit_distance_heuristic(task: Task, max_states: int = 50_000
                            ) -> Callable[[int], float] | None:
    """The exact unit-cost distance to ``task``'s goal as a heuristic (module docstring),
    or None when its table does not fit ``max_states``; every action must cost at least 1.
    """
    from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
    from explicable.heuristics.layers import RelaxedLayers

    if any(op.cost < 1 for op in task.operators):
        return None
    table = ExactDistances(task, task.goal, RelaxedLayers(task, task.goal), max_states)
    if table(task.init) is None:
        return None

    def h(state: int) -> float:
        d = table(state)
        if d is None:
            raise TooLarge("the exact table grew beyond its limit")
        return INF if d >= UNSOLVABLE else d

    return h
