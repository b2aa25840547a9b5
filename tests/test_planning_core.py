"""The planning core: grounding, simulation, FF, A*, cross-checked with Fast Downward."""

from __future__ import annotations

import pytest

from explicable.heuristics.relaxed import Relaxation
from explicable.model.ground import ground_texts
from explicable.model.simulate import trajectory, validate
from explicable.search import astar, fast_downward, ff
from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem

EXISTS_TOWER = "(exists (?a ?b ?c - block) (and (on ?a ?b) (on ?b ?c)))"


def test_rover_grounding_matches_pddl():
    task = ground_texts(ROVER_DOMAIN, rover_problem(1))
    ops = {op.name for op in task.operators}
    assert "(navigate l0 l1)" in ops and "(navigate l0 l5)" not in ops
    # exactly one (at ?l) holds, and the successor generator finds the four moves
    assert sum(a.startswith("(at ") for a in task.atoms(task.init)) == 1
    here = next(a for a in task.atoms(task.init) if a.startswith("(at "))
    moves = [op for op in task.applicable(task.init) if op.schema == "navigate"]
    assert moves and all(op.args[0] == here[4:-1] for op in moves)
    # applicable() agrees with a scan over all operators
    s = task.init
    for op in task.operators[:3]:
        s = task.apply(s, op) if s & op.pre == op.pre else s
    scan = {op.name for op in task.operators if s & op.pre == op.pre}
    assert {op.name for op in task.applicable(s)} == scan


def test_static_cost_function_and_existential_goal():
    task = ground_texts(COSTS_DOMAIN, costs_problem(EXISTS_TOWER))
    assert task.uses_costs and task.axioms
    costs = {op.name: op.cost for op in task.operators}
    assert costs["(pick-up h)"] == 5 and costs["(unstack l1 l2)"] == 1
    assert costs["(stack l1 h)"] == 1
    res = astar.solve(task)
    assert res.cost == 4  # unstack l1 l2, stack l1 h, pick-up l2, stack l2 l1
    assert [op.name for op in res.plan][0] == "(unstack l1 l2)"
    unit = astar.solve(task, unit=True)
    assert unit.cost == 2 and len(unit.plan) == 2  # pick-up h, stack h l1
    assert fast_downward.solve(COSTS_DOMAIN, costs_problem(EXISTS_TOWER)).cost == 4


def test_disjunctive_goal():
    goal = "(or (holding l2) (on h l1))"
    task = ground_texts(COSTS_DOMAIN, costs_problem(goal))
    res = astar.solve(task)
    fd = fast_downward.solve(COSTS_DOMAIN, costs_problem(goal))
    assert res.cost == fd.cost == 3  # unstack l1 l2, put-down l1, pick-up l2
    assert validate(task, res.plan).valid


def test_trajectory_and_first_failing_step():
    task = ground_texts(COSTS_DOMAIN, costs_problem(EXISTS_TOWER))
    states = trajectory(task, ["(pick-up h)", "(stack h l1)"])
    assert len(states) == 3 and task.is_goal(states[-1])
    assert "(on h l1)" in task.atoms(states[-1])
    bad = validate(task, ["(pick-up h)", "(pick-up l1)"])
    assert not bad.valid and bad.failed_step == 2
    assert "(handempty)" in bad.reason
    never = validate(task, ["(unstack h l1)"])
    assert never.failed_step == 1 and "(on h l1)" in never.reason
    unknown = validate(task, ["(fly h)"])
    assert unknown.failed_step == 1 and "unknown action 'fly'" in unknown.reason
    short = validate(task, ["(pick-up h)"])
    assert not short.valid and short.failed_step is None and "goal" in short.reason


def test_relaxed_plan_is_a_relaxed_solution():
    task = ground_texts(ROVER_DOMAIN, rover_problem(3, hidden=2))
    rel = Relaxation(task)
    h, plan = rel.relaxed_plan(task.init)
    reached = task.init
    for op in plan:  # in order, each action's precondition holds in the relaxed state
        assert reached & op.pre == op.pre
        reached |= op.add
    assert reached & task.goal == task.goal
    assert h == len(plan) >= rel.hmax(task.init)


@pytest.mark.parametrize("seed", range(8))
def test_rover_ff_plans_validate_and_are_no_cheaper_than_optimal(seed):
    problem = rover_problem(100 + seed, hidden=seed % 4)
    task = ground_texts(ROVER_DOMAIN, problem)
    # the default astar(lmcut()) with up to one hidden goal; with more, LM-cut can take
    # minutes on these tasks, and astar(ipdb()) is as optimal and far faster
    search = None if seed % 4 < 2 else "astar(ipdb())"
    fd = fast_downward.solve(ROVER_DOMAIN, problem, search=search)
    assert fd.plan is not None
    result = ff.solve(task)
    check = validate(task, result.plan)
    assert check.valid, check.reason
    assert check.cost == result.cost >= fd.cost
    # Fast Downward's plan validates in our model too, at the cost it reports
    assert validate(task, fd.plan).cost == fd.cost


@pytest.mark.parametrize("seed", range(4))
def test_in_process_astar_matches_fast_downward(seed):
    problem = rover_problem(200 + seed, hidden=seed % 2, w=3, h=3)
    task = ground_texts(ROVER_DOMAIN, problem)
    fd = fast_downward.solve(ROVER_DOMAIN, problem)
    ours = astar.solve(task, time_limit=120)  # seed 2: ~17 s on a quiet machine
    assert validate(task, ours.plan).valid
    assert ours.cost == fd.cost


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(6))
def test_rover_ff_with_many_hidden_goals_against_fast_downward(seed):
    problem = rover_problem(300 + seed, hidden=4 + seed % 3)
    task = ground_texts(ROVER_DOMAIN, problem)
    fd = fast_downward.solve(ROVER_DOMAIN, problem, search="astar(ipdb())")
    result = ff.solve(task)
    assert validate(task, result.plan).valid
    assert result.cost >= fd.cost == validate(task, fd.plan).cost


def test_unsolvable_and_limits():
    # a storage but no resource: relaxed-unreachable goal
    problem = rover_problem(5).replace("(resource-at", "(visited")
    task = ground_texts(ROVER_DOMAIN, problem)
    assert ff.solve(task).solvable is False
    assert astar.solve(task).solvable is False
    task = ground_texts(ROVER_DOMAIN, rover_problem(6, hidden=6))
    limited = astar.solve(task, node_limit=5)
    assert limited.plan is None and limited.solvable is None


def test_bucket_and_heap_explorations_agree():
    import random

    rng = random.Random(7)
    for problem in (rover_problem(11, hidden=3), costs_problem(EXISTS_TOWER)):
        domain = ROVER_DOMAIN if "rover" in problem else COSTS_DOMAIN
        task = ground_texts(domain, problem)
        rel = Relaxation(task)
        state = task.init
        for _ in range(60):
            for use_max in (True, False):
                a = rel._explore(state, rel.goal_facts, use_max)
                b = rel._explore_heap(state, rel.goal_facts, use_max)
                assert a[2] == b[2]
                if a[2]:
                    assert [a[0][f] for f in rel.goal_facts] == [b[0][f] for f in rel.goal_facts]
            state = task.apply(state, rng.choice(list(task.applicable(state))))


def test_relaxed_plan_split_is_the_relaxed_plan_and_a_subplan_for_the_part():
    """relaxed_plan_split gives FF's relaxed plan unchanged, and the cost of its part that
    supports a subset of the goal facts: between 0 (no facts) and the whole (all facts),
    and a relaxed solution for that subset on its own."""
    import random

    from explicable.model.task import iter_bits

    rng = random.Random(3)
    task = ground_texts(ROVER_DOMAIN, rover_problem(5, hidden=3))
    rel = Relaxation(task)
    goal_facts = list(iter_bits(task.goal))
    state = task.init
    for _ in range(40):
        whole = rel.relaxed_plan(state)
        part = sum(1 << f for f in goal_facts if rng.random() < 0.5)
        h, plan, h_part = rel.relaxed_plan_split(state, part)
        assert (h, plan) == whole
        assert 0 <= h_part <= h
        assert rel.relaxed_plan_split(state, 0)[2] == 0
        assert rel.relaxed_plan_split(state, task.goal)[2] == h
        chosen, cost = rel._extract(state, tuple(iter_bits(part)), *rel._explore(
            state, rel.goal_facts, False)[:2])
        reached = state
        for a, _ in sorted(chosen.items(), key=lambda x: (x[1], x[0])):
            op = rel.ops[a]
            assert reached & op.pre == op.pre
            reached |= op.add
        assert reached & part == part and cost == h_part
        state = task.apply(state, rng.choice(list(task.applicable(state))))
