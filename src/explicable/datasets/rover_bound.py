"""The most explicable rover plan within a cost bound, by a complete search.

The oracle ladder's rungs ask for the highest ground-truth ``θ`` among *every* plan for
``G'`` of cost at most a bound (the optimal cost for the all-optimal rung, 1.25 × it for
the next). K* lists such plans one by one, and within 1.25× there are millions of them
(:attr:`BestWithin.plans` counts them); its cheapest few hundred give only a lower bound.

This search needs no list. The simulated human of spec 3.2 (:mod:`.rover_human`) labels an
action from the states before and after it alone, so an action's contribution to ``θ``
(explicable or not) is a weight on an edge of the state space, and the most explicable
plan of exactly ``N`` actions is a longest path of ``N`` edges to a goal state: a
memoised depth-first search over (state, actions left), cut wherever the exact cost to
``G'`` (:class:`~explicable.domains.rover.solver.Solver`, an admissible and exact bound)
exceeds the actions left. ``θ`` of the best plan within the bound is then the maximum of
``best(N) / N`` over the lengths ``N`` from the optimal cost to the bound. No heuristic
bound on ``θ`` of a plan prefix is used: the share of explicable actions of a prefix says
nothing admissible about the share of the whole plan, so the search is exhaustive over
(state, actions left) rather than best-first.

The search covers the same plans as K*: every sequence of the PDDL domain's actions, an
``observe`` of a cell that is not (or no longer) to be observed included, which returns to
the same native state. The native state (:mod:`explicable.domains.rover.state`) decides
which actions apply, the goal and the labels, so searching over it loses no plan.
``β`` depends on labels further ahead (the next *different* task) and has no such
decomposition; its rungs stay K*'s lower bounds.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass

from explicable.datasets.rover_human import Labeller
from explicable.domains.rover.scenario import Scenario
from explicable.domains.rover.solver import INF, Solver
from explicable.domains.rover.state import RoverState, initial_state, mask

#: the value of a (state, actions left) pair from which no plan reaches ``G'``
_NONE = -1


@dataclass(frozen=True)
class BestWithin:
    """The most explicable plan for ``G'`` of cost at most ``bound``.

    ``theta``: its ground-truth ``θ`` (the maximum over every plan within the bound);
    ``plan``: one plan attaining it, the shortest such; ``optimal_cost``: the optimal cost
    of ``G'``; ``plans``: the exact number of plans of cost at most ``bound`` (distinct
    action sequences that end in a goal state); ``states``: the (state, actions left)
    pairs the search visited; ``optimal_theta`` and ``optimal_plans``: the same for the
    optimal plans alone (the all-optimal rung)."""

    theta: float
    plan: tuple[str, ...]
    optimal_cost: int
    bound: int
    plans: int
    states: int
    optimal_theta: float
    optimal_plans: int

    @property
    def cost(self) -> int:
        return len(self.plan)


def _actions(solver: Solver, s: RoverState, observable: int | None
             ) -> Iterator[tuple[str, RoverState]]:
    """Every applicable action of the PDDL domain in ``s`` and its native successor
    (``observe`` only on the cells of the mask ``observable`` unless it is None)."""
    cell, loaded, res, empty, unobs, unvis = s
    here = 1 << cell
    for to in solver.board.neighbours[cell]:
        yield (f"(navigate l{cell} l{to})",
               RoverState(to, loaded, res, empty, unobs, unvis & ~(1 << to)))
    if observable is None or observable & here:
        yield f"(observe l{cell})", RoverState(cell, loaded, res, empty, unobs & ~here, unvis)
    if not loaded and res & here:
        yield f"(load l{cell})", RoverState(cell, True, res ^ here, empty, unobs, unvis)
    if loaded and empty & here:
        yield f"(unload l{cell})", RoverState(cell, False, res, empty ^ here, unobs, unvis)


def best_within(scenario: Scenario, quality: float = 1.25, solver: Solver | None = None,
                observe_anywhere: bool = True) -> BestWithin:
    """The plan of highest ``θ`` among every plan for ``G'`` of cost at most ``quality``
    × the optimal cost; see the module. ``observe_anywhere=False`` leaves out the
    ``observe`` actions of cells that are no observation cell, as Fast Downward's
    translation (and so K*) does since no goal names their effect: they are never
    explicable and never change ``θ``'s maximum, only the count of plans."""
    if quality < 1:
        raise ValueError(f"quality must be at least 1, not {quality}")
    solver = solver or Solver(scenario.grid)
    human = Labeller(scenario, solver)
    s0 = initial_state(scenario)
    observable = None if observe_anywhere else mask(scenario.observations, scenario.width)
    opt = solver.agent_cost(s0)
    if opt >= INF:
        raise ValueError("the scenario has no plan for G'")
    bound = math.floor(quality * opt + 1e-9)
    if opt == 0:
        return BestWithin(1.0, (), 0, bound, 1, 1, 1.0, 1)
    edges: dict[RoverState, list[tuple[str, RoverState, int]]] = {}
    public: dict[RoverState, int] = {}
    agent: dict[RoverState, int] = {}
    #: (state, actions left) -> (most explicable actions, plans); (_NONE, 0): no plan
    memo: dict[tuple[RoverState, int], tuple[int, int]] = {}

    def p(s: RoverState) -> int:
        v = public.get(s)
        if v is None:
            v = public[s] = solver.public_cost(s)
        return v

    def out(s: RoverState) -> list[tuple[str, RoverState, int]]:
        e = edges.get(s)
        if e is None:
            e = edges[s] = [(a, n, 0 if human.current(s, a, n, p(s), p(n)) is None else 1)
                            for a, n in _actions(solver, s, observable)]
        return e

    def search(s: RoverState, left: int) -> tuple[int, int]:
        key = (s, left)
        got = memo.get(key)
        if got is not None:
            return got
        h = agent.get(s)
        if h is None:
            h = agent[s] = solver.agent_cost(s)
        if h > left:
            got = (_NONE, 0)
        elif left == 0:
            got = (0, 1)
        else:
            v, c = _NONE, 0
            for _, n, w in out(s):
                sv, sc = search(n, left - 1)
                if sv != _NONE:
                    if sv + w > v:
                        v = sv + w
                    c += sc
            got = (v, c)
        memo[key] = got
        return got

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 4 * bound + 100))
    try:
        values = {n: search(s0, n)[0] for n in range(opt, bound + 1)}
    finally:
        sys.setrecursionlimit(limit)
    length = max(values, key=lambda n: (values[n] / n, -n))
    plan: list[str] = []
    s, left = s0, length
    while left:
        target = memo[(s, left)][0]
        for a, n, w in out(s):
            sub = memo.get((n, left - 1), (_NONE, 0))[0]
            if sub != _NONE and sub + w == target:
                plan.append(a)
                s, left = n, left - 1
                break
    return BestWithin(values[length] / length, tuple(plan), opt, bound,
                      sum(memo[(s0, n)][1] for n in values), len(memo), values[opt] / opt,
                      memo[(s0, opt)][1])
