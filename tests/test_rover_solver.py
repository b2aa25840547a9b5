"""The exact rover solver against hand-computed costs and Fast Downward's optimal planner."""

from __future__ import annotations

import random
from collections import Counter

import pytest
from scipy.stats import chisquare

from explicable.domains import domain_text
from explicable.domains.rover.scenario import (
    Scenario,
    agent_goal,
    generate_scenario,
    problem_from_atoms,
    public_goal,
)
from explicable.domains.rover.solver import INF, Solver, optimal_cost, random_optimal_plans
from explicable.domains.rover.state import RoverState, initial_state, state_atoms
from explicable.domains.rover.template import scenario_task
from explicable.model.simulate import validate
from explicable.search import fast_downward as fd

#: admissible and (on these tasks) fast; LM-cut is ~20x slower, blind search far slower
FD_OPTIMAL = "astar(ipdb())"

EXAMPLE = Scenario((4, 4), (1, 1), ((0, 1),), ((0, 0),), ((3, 0),), ((2, 2),))
LINE = Scenario((5, 1), (2, 0), ((0, 0),), ((1, 0),), ((4, 0),), ())


def test_hand_computed_costs():
    # load at (0,1), unload at (0,0), observe (3,0): 1+1 + 1+1 + 3+1
    assert optimal_cost(EXAMPLE, "public") == 8
    # ... and pass (2,2) between the storage and the observation: 4 + 3 instead of 3
    # beats every other place for the hidden cell
    assert optimal_cost(EXAMPLE, "agent") == 12 - 1
    # line: left first (2+1, 1+1, 3+1) = 9 beats observing first (2+1, 4+1, 1+1) = 10
    assert optimal_cost(LINE, "public") == 9


def test_special_states():
    s = Solver((3, 3))
    # standing on an unvisited hidden cell: leave and come back
    assert s.agent_cost(RoverState(4, False, 0, 0, 0, 1 << 4)) == 2
    assert s.public_cost(RoverState(4, False, 0, 0, 0, 1 << 4)) == 0
    # an empty storage and no resource left: unsolvable
    assert s.public_cost(RoverState(0, False, 0, 1 << 8, 0, 0)) == INF
    # loaded, storage already filled: the cargo does not matter
    assert s.public_cost(RoverState(0, True, 1 << 3, 0, 1 << 8, 0)) == 5
    # standing on the observation cell
    assert s.public_cost(RoverState(8, False, 0, 0, 1 << 8, 0)) == 1


def _random_state(sc: Scenario, rng: random.Random, solver: Solver) -> RoverState:
    """A state reached by a random walk that favours the actions making progress."""
    s = initial_state(sc)
    for _ in range(rng.randint(0, 25)):
        succ = list(solver.successors(s))
        rare = [x for x in succ if not x[0].startswith("(navigate")]
        s = (rng.choice(rare) if rare and rng.random() < 0.5 else rng.choice(succ))[1]
    return s


def _fd_cost(sc: Scenario, s: RoverState, goal: list[str]) -> int:
    problem = problem_from_atoms(sc.grid, state_atoms(sc, s), goal)
    res = fd.solve(domain_text("rover"), problem, search=FD_OPTIMAL, time_limit=60)
    assert res.plan is not None
    return res.cost


def _cross_check(n: int, seed: int) -> None:
    rng = random.Random(seed)
    for i in range(n):
        sc = generate_scenario(rng, max_hidden=rng.choice([1, 3, 6]),
                               grid=rng.choice([(4, 4), (4, 4), (5, 4)]))
        solver = Solver(sc.grid)
        s = _random_state(sc, rng, solver)
        if i % 4 == 3:
            unvisited = [f"(visited l{c})" for c in range(sc.width * sc.height)
                         if s.unvisited >> c & 1]
            assert solver.agent_cost(s) == _fd_cost(sc, s, public_goal(sc) + unvisited), (sc, s)
        else:
            assert solver.public_cost(s) == _fd_cost(sc, s, public_goal(sc)), (sc, s)


def test_public_cost_matches_fast_downward():
    _cross_check(40, seed=1)


@pytest.mark.slow
def test_public_cost_matches_fast_downward_many():
    _cross_check(300, seed=2)


def test_initial_costs_match_fast_downward_on_the_examples():
    for sc in (EXAMPLE, LINE):
        s0 = initial_state(sc)
        assert optimal_cost(sc, "public") == _fd_cost(sc, s0, public_goal(sc))
        assert optimal_cost(sc, "agent") == _fd_cost(sc, s0, agent_goal(sc))


def test_random_optimal_plans_are_valid_and_optimal():
    rng = random.Random(7)
    for _ in range(15):
        sc = generate_scenario(rng, max_hidden=rng.choice([0, 3, 6]), min_hidden=0)
        task = scenario_task(sc, "agent")
        best = optimal_cost(sc, "agent")
        for plan in random_optimal_plans(sc, 3, rng):
            v = validate(task, plan)
            assert v.valid, v.reason
            assert len(plan) == best
        public = random_optimal_plans(sc, 1, rng, goal="public")[0]
        assert validate(scenario_task(sc, "public"), public).valid
        assert len(public) == optimal_cost(sc, "public")


def _all_optimal_plans(sc: Scenario) -> list[tuple[str, ...]]:
    """Every plan of optimal length for G', by brute-force enumeration in the task."""
    task = scenario_task(sc, "agent")
    length = optimal_cost(sc, "agent")
    out = []

    def dfs(state: int, prefix: list[str]) -> None:
        if len(prefix) == length:
            if task.is_goal(state):
                out.append(tuple(prefix))
            return
        for op in task.applicable(state):
            prefix.append(op.name)
            dfs(task.apply(state, op), prefix)
            prefix.pop()

    dfs(task.init, [])
    return out


def test_random_optimal_plans_are_uniform():
    # 2 shortest paths to the observation, 2 on to the resource, 1 to the storage
    sc = Scenario((3, 3), (0, 0), ((2, 2),), ((0, 2),), ((1, 1),), ())
    plans = _all_optimal_plans(sc)
    solver = Solver(sc.grid)
    assert solver.count_optimal_plans(initial_state(sc)) == len(plans) == 4
    rng = random.Random(0)
    draws = Counter(tuple(solver.random_optimal_plan(initial_state(sc), rng))
                    for _ in range(400))
    assert set(draws) == set(plans)
    assert chisquare([draws[p] for p in plans]).pvalue > 1e-3
