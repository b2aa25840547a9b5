"""In-process cost-optimal search: A* with h^max (admissible) or the blind heuristic.

Meant for small tasks and for exact distances inside labellers; Fast Downward
(:mod:`explicable.search.fast_downward`) is the reference optimal planner.
"""

from __future__ import annotations

from heapq import heappop, heappush

from explicable.heuristics.relaxed import INF, Relaxation
from explicable.model.task import Task
from explicable.search.common import LimitReached, Limits, Node, SearchResult


def solve(task: Task, heuristic: str = "hmax", time_limit: float | None = None,
          node_limit: int | None = None, unit: bool = False,
          relaxation: Relaxation | None = None) -> SearchResult:
    """A cost-optimal plan for ``task`` (``unit=True``: fewest actions)."""
    limits = Limits(time_limit, node_limit)
    if heuristic not in ("hmax", "blind"):
        raise ValueError(f"unknown heuristic {heuristic!r}")
    rel = relaxation or (Relaxation(task, unit=unit) if heuristic == "hmax" else None)

    def h(state: int) -> float:
        if rel is None:
            return 0 if task.is_goal(state) else (1 if unit else _min_cost(task))
        return rel.hmax(state)

    root = Node(task.init, None, None, 0, 0)
    h0 = h(task.init)
    if h0 == INF:
        return SearchResult(None, None, 0, 1, limits.elapsed(), False, "astar")
    best_g = {task.init: 0}
    heap = [(h0, 0, 0, root)]
    counter = 1
    try:
        while heap:
            f, _, _, node = heappop(heap)
            if node.g > best_g.get(node.state, INF):
                continue
            if task.is_goal(node.state):
                plan = node.plan()
                return SearchResult(plan, node.g, limits.expanded, limits.evaluated,
                                    limits.elapsed(), True, "astar")
            limits.expand()
            for op in task.applicable(node.state):
                succ = task.apply(node.state, op)
                g = node.g + (1 if unit else op.cost)
                if g >= best_g.get(succ, INF):
                    continue
                best_g[succ] = g
                hs = h(succ)
                limits.evaluated += 1
                if hs == INF:
                    continue
                heappush(heap, (g + hs, hs, counter, Node(succ, node, op, g, node.depth + 1)))
                counter += 1
    except LimitReached:
        return SearchResult(None, None, limits.expanded, limits.evaluated, limits.elapsed(),
                            None, "astar")
    return SearchResult(None, None, limits.expanded, limits.evaluated, limits.elapsed(), False,
                        "astar")


def _min_cost(task: Task) -> int:
    return min((op.cost for op in task.operators), default=0)


def distance(task: Task, state: int, unit: bool = True, relaxation: Relaxation | None = None
             ) -> float:
    """The optimal cost (``unit``: number of actions) from ``state`` to the goal; ``inf``
    when the goal cannot be reached."""
    result = solve(task.replace(init=state), unit=unit, relaxation=relaxation)
    return INF if result.cost is None else result.cost
