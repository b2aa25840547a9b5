"""Every cost-optimal plan of a small task, counted and sampled uniformly.

:class:`OptimalPlans` takes the graph of the states on an optimal plan from
:func:`explicable.search.optimal_dag.optimal_dag` (A* with ``h^max``, admissible and
consistent, that expands every node with ``f <= C*``): the optimal plans are its paths
from the initial state. Counting the paths from each state (in decreasing ``g``, costs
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

from explicable.heuristics.relaxed import INF, Relaxation
from explicable.model.task import Operator, Task
from explicable.search.optimal_dag import TooLarge, optimal_dag

__all__ = ["OptimalPlans", "TooLarge", "unit_distance_heuristic"]


class OptimalPlans:
    """The optimal plans of ``task`` (``unit``: fewest actions) as a counted DAG.

    :class:`TooLarge` when more than ``node_limit`` states have ``f <= C*``; ``cost`` is
    None when the goal cannot be reached.
    """

    def __init__(self, task: Task, unit: bool = False, node_limit: int = 200_000,
                 heuristic: Callable[[int], float] | None = None):
        self.task = task
        h = heuristic or Relaxation(task, unit=unit).hmax
        dag = optimal_dag(task, h, unit=unit, max_expansions=node_limit)
        self.cost: int | None = None if dag is None else int(dag.cost)
        self.expanded = 0 if dag is None else dag.expanded
        #: state -> [(operator, successor)] of its steps on an optimal plan (none: a goal)
        self._edges: dict[int, list[tuple[Operator, int]]] = {}
        #: state -> the number of optimal plans from it
        self._count: dict[int, int] = {}
        if dag is not None:
            for s in sorted(dag.alive, key=dag.g.__getitem__, reverse=True):
                kept = self._edges[s] = []
                c = 0
                for op, t, goal in dag.steps(s, dag.g[s]):
                    if goal:
                        self._count[t] = 1
                    kept.append((op, t))
                    c += self._count[t]
                self._count[s] = c
            if task.is_goal(task.init):
                self._count[task.init] = 1
        self.count = self._count.get(task.init, 0)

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
