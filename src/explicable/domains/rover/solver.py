"""Exact optimal costs for rover states, and uniformly random optimal plans (spec 3.2).

With unit costs and no obstacles, an optimal plan visits its *targets* (an unobserved
observation cell, a resource to load, an empty storage to fill, a hidden cell to visit) in
some order along shortest grid paths, so its length is the Manhattan length of the tour
plus one action per observe/load/unload. :class:`Solver` minimises over the orders by
memoised recursion over (position, remaining targets, loaded), respecting that the rover
carries one resource at a time and fills only empty storages. Hidden cells cost no action;
a hidden cell passed on the way to another target is covered by ordering it in between, at
no extra distance.
"""

from __future__ import annotations

import random
from collections.abc import Iterator

from .scenario import Scenario
from .state import Board, RoverState, board, initial_state

#: the cost of an unsolvable state (storages left empty with no resource to fill them)
INF = 1 << 30


class Solver:
    """Optimal cost-to-go for the states of one grid size (memoised; keep one per
    scenario or a few related ones)."""

    def __init__(self, grid: tuple[int, int]):
        self.board: Board = board(tuple(grid))
        self._memo: dict[tuple, int] = {}
        self._count: dict[tuple, int] = {}

    # -- costs -----------------------------------------------------------------------
    def public_cost(self, s: RoverState) -> int:
        """``P(s)``: the length of an optimal plan from ``s`` to the public goal ``G``."""
        return self._cost(s.cell, s.loaded, s.resources, s.empty, s.unobserved, 0)

    def agent_cost(self, s: RoverState) -> int:
        """The length of an optimal plan from ``s`` to the agent goal ``G'`` (with the
        hidden cells still to visit)."""
        return self._cost(s.cell, s.loaded, s.resources, s.empty, s.unobserved, s.unvisited)

    def cost(self, s: RoverState, goal: str = "public") -> int:
        """:meth:`public_cost` or :meth:`agent_cost` by ``goal``."""
        return self.agent_cost(s) if goal == "agent" else self.public_cost(s)

    def _cost(self, cell: int, loaded: bool, res: int, empty: int, unobs: int, hid: int) -> int:
        if not empty:
            loaded, res = False, 0  # nothing left to carry: the cargo no longer matters
            if not unobs and not hid:
                return 0
        key = (cell, loaded, res, empty, unobs, hid)
        v = self._memo.get(key)
        if v is not None:
            return v
        d = self.board.dist[cell]
        cost = self._cost
        best = INF
        m = unobs
        while m:
            low = m & -m
            m ^= low
            t = low.bit_length() - 1
            c = d[t] + 1 + cost(t, loaded, res, empty, unobs ^ low, hid)
            if c < best:
                best = c
        if loaded:
            m = empty
            while m:
                low = m & -m
                m ^= low
                t = low.bit_length() - 1
                c = d[t] + 1 + cost(t, False, res, empty ^ low, unobs, hid)
                if c < best:
                    best = c
        else:
            m = res  # (empty is non-empty here)
            while m:
                low = m & -m
                m ^= low
                t = low.bit_length() - 1
                c = d[t] + 1 + cost(t, True, res ^ low, empty, unobs, hid)
                if c < best:
                    best = c
        m = hid
        while m:
            low = m & -m
            m ^= low
            t = low.bit_length() - 1
            # standing on an unvisited hidden cell: it is visited only by re-entering it
            c = (d[t] or 2) + cost(t, loaded, res, empty, unobs, hid ^ low)
            if c < best:
                best = c
        if best > INF:
            best = INF
        self._memo[key] = best
        return best

    # -- plans -----------------------------------------------------------------------
    def successors(self, s: RoverState) -> Iterator[tuple[str, RoverState]]:
        """The actions that can make progress from ``s`` (every navigation, and observe /
        load / unload where they change the state) with their successor states."""
        here = 1 << s.cell
        for to in self.board.neighbours[s.cell]:
            yield (f"(navigate l{s.cell} l{to})",
                   s._replace(cell=to, unvisited=s.unvisited & ~(1 << to)))
        if s.unobserved & here:
            yield f"(observe l{s.cell})", s._replace(unobserved=s.unobserved ^ here)
        if not s.loaded and s.resources & here:
            yield f"(load l{s.cell})", s._replace(loaded=True, resources=s.resources ^ here)
        if s.loaded and s.empty & here:
            yield f"(unload l{s.cell})", s._replace(loaded=False, empty=s.empty ^ here)

    def optimal_successors(self, s: RoverState, goal: str = "public"
                           ) -> list[tuple[str, RoverState]]:
        """The first actions of the optimal plans from ``s`` and their successors."""
        c = self.cost(s, goal)
        if c == 0 or c >= INF:
            return []
        return [(a, n) for a, n in self.successors(s) if self.cost(n, goal) == c - 1]

    def count_optimal_plans(self, s: RoverState, goal: str = "agent") -> int:
        """The number of distinct optimal plans from ``s`` (0 when unsolvable)."""
        key = (goal, s)
        v = self._count.get(key)
        if v is None:
            c = self.cost(s, goal)
            if c >= INF:
                v = 0
            elif c == 0:
                v = 1
            else:
                v = sum(self.count_optimal_plans(n, goal)
                        for _, n in self.optimal_successors(s, goal))
            self._count[key] = v
        return v

    def random_optimal_plan(self, s: RoverState, rng: random.Random,
                            goal: str = "agent") -> list[str]:
        """An optimal plan from ``s``, drawn uniformly from all optimal plans."""
        plan: list[str] = []
        total = self.count_optimal_plans(s, goal)
        if total == 0:
            raise ValueError("the state is unsolvable")
        while self.cost(s, goal) > 0:
            pick = rng.randrange(self.count_optimal_plans(s, goal))
            for action, n in self.optimal_successors(s, goal):
                k = self.count_optimal_plans(n, goal)
                if pick < k:
                    plan.append(action)
                    s = n
                    break
                pick -= k
        return plan


def optimal_cost(scenario: Scenario, goal: str = "public") -> int:
    """The optimal plan length of ``scenario`` from its initial state to ``G``
    (``public``) or ``G'`` (``agent``)."""
    return Solver(scenario.grid).cost(initial_state(scenario), goal)


def random_optimal_plans(scenario: Scenario, count: int, rng: random.Random,
                         goal: str = "agent") -> list[list[str]]:
    """``count`` optimal plans for the scenario, each drawn uniformly (independently) from
    all optimal plans to ``G'`` (or ``G``)."""
    solver = Solver(scenario.grid)
    s0 = initial_state(scenario)
    return [solver.random_optimal_plan(s0, rng, goal) for _ in range(count)]
