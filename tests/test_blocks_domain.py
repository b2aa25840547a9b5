"""The heavy-blocks domain, its human view, scenarios and renaming (spec 3.3)."""

from __future__ import annotations

import random

import pytest

from explicable.datasets import blocks as dataset
from explicable.datasets import blocks_plans as plans
from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains.blocks import template
from explicable.domains.blocks.scenario import (
    GOAL_ATOM,
    TASK,
    Scenario,
    domain_text,
    goal_formula,
    human_domain_text,
    problem_pddl,
    public_goal,
    rename_text,
    stacks_of_atoms,
)
from explicable.errors import InputError
from explicable.labels.measures import theta
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import astar, fast_downward, ff

EXAMPLE = Scenario((("l2", "l1"), ("h",)), frozenset({"h"}), 3)
COST_OPTIMAL = ["(unstack l1 l2)", "(stack l1 h)", "(pick-up l2)", "(stack l2 l1)"]
EXPECTED = ["(pick-up h)", "(stack h l1)"]


def example_task():
    return ground_texts(domain_text(), problem_pddl(EXAMPLE))


def test_spec_example_costs_and_plans():
    task = example_task()
    assert validate(task, COST_OPTIMAL).cost == 4
    assert validate(task, EXPECTED).cost == 6
    best = astar.solve(task)
    assert best.cost == 4 and best.names == COST_OPTIMAL
    unit = astar.solve(task, unit=True)
    assert unit.cost == 2 and unit.names == EXPECTED
    fd = fast_downward.solve(domain_text(), problem_pddl(EXAMPLE))
    assert fd.cost == 4 and validate(task, fd.plan).cost == 4
    info = plans.analyse(task)
    assert info.conflict and info.explicable.plan == tuple(EXPECTED)
    assert info.explicable.cost == 6


def test_spec_example_labels():
    lab = ModelBasedLabeller(human_domain_text(), problem_pddl(EXAMPLE), TASK)
    got = [lp.key() for lp in lab.label(COST_OPTIMAL)]
    assert got == ["START/BUILD", "-/-", "BUILD/BUILD", "BUILD/BUILD", "BUILD/-"]
    assert theta(lab.label(COST_OPTIMAL)) == pytest.approx(3 / 4)
    assert [lp.key() for lp in lab.label(EXPECTED)] == ["START/BUILD", "BUILD/BUILD", "BUILD/-"]
    assert theta(lab.label(EXPECTED)) == 1.0


def test_goal_is_a_tower_of_any_blocks():
    task = example_task()
    assert task.fact_names(task.goal) == [GOAL_ATOM]
    assert task.goal == task.goal_from_atoms(public_goal(EXAMPLE))
    assert not task.is_goal(task.init)
    # three different towers of height 3 all reach the goal; a tower of 2 does not
    for plan in (COST_OPTIMAL, EXPECTED, ["(pick-up h)", "(stack h l1)", "(unstack h l1)",
                                          "(put-down h)", "(unstack l1 l2)", "(stack l1 h)",
                                          "(pick-up l2)", "(stack l2 l1)"]):
        assert validate(task, plan).valid
    assert not validate(task, ["(unstack l1 l2)", "(stack l1 h)"]).valid
    assert goal_formula(EXAMPLE) == "(exists (?b - block) (level ?b n3))"


def test_levels_follow_the_stacks():
    task = example_task()
    s = task.init
    assert {"(level l2 n1)", "(level l1 n2)", "(level h n1)"} <= set(task.atoms(s))
    s = task.apply(s, task.operator("(unstack l1 l2)"))
    assert not any(a.startswith("(level l1") for a in task.atoms(s))  # held: no level
    s = task.apply(s, task.operator("(stack l1 h)"))
    assert "(level l1 n2)" in task.atoms(s)
    # a state reached through Task.replace recomputes the derived facts from scratch
    t2 = task.replace(init=s)
    s2 = t2.apply(t2.init, t2.operator("(unstack l1 h)"))
    assert not any(a.startswith("(level l1") for a in t2.atoms(s2))
    assert astar.distance(task, s) == 2  # pick-up l2, stack l2 l1


def test_human_view_has_unit_costs_and_the_same_actions():
    agent = example_task()
    human = ground_texts(human_domain_text(), problem_pddl(EXAMPLE))
    assert {op.name for op in agent.operators} == {op.name for op in human.operators}
    assert {op.cost for op in human.operators} == {1}
    assert agent.operator("(pick-up h)").cost == 5
    assert agent.operator("(unstack h l1)").cost == 5
    assert agent.operator("(unstack l1 l2)").cost == 1
    assert agent.operator("(stack h l1)").cost == 1
    assert agent.operator("(put-down h)").cost == 1


def test_ff_solves_the_domain():
    task = example_task()
    result = ff.solve(task)
    assert result.plan is not None and validate(task, result.plan).valid


def test_agent_task_equals_direct_grounding():
    rng = random.Random(3)
    pool = dataset.shapes(4, 4)
    for shape in rng.sample(pool, 12):
        sc = dataset.scenario_of_shape(shape, 4, rng, heavy_cost=rng.choice([2, 5, 9]))
        fast = template.agent_task(sc)
        direct = ground_texts(domain_text(), problem_pddl(sc))
        assert sorted(fast.atoms(fast.init)) == sorted(direct.atoms(direct.init))
        assert {(op.name, op.cost) for op in fast.operators} == \
            {(op.name, op.cost) for op in direct.operators}
        assert astar.solve(fast).cost == astar.solve(direct).cost


def test_scenario_json_round_trip_and_validation():
    sc = Scenario.from_json({"stacks": [["l2", "l1"], ["h"]], "heavy": ["h"], "height": 3,
                             "heavy_cost": 5})
    assert sc == EXAMPLE
    assert sc.to_json() == {"stacks": [["l2", "l1"], ["h"]], "heavy": ["h"], "height": 3,
                            "heavy_cost": 5}
    for bad in ({"stacks": [["a", "a"]], "height": 2}, {"stacks": [["a"]], "heavy": ["b"],
                                                         "height": 2},
                {"stacks": [["n1"]], "height": 2}, {"stacks": [["a"]], "height": 0},
                {"stacks": [[]], "height": 2}, {"stacks": "a", "height": 2}):
        with pytest.raises(InputError):
            Scenario.from_json(bad)
    # tasks that ran out of memory (a hang for one dataset line)
    for bad, msg in (({"stacks": [["a"]], "height": 10**9}, "tower height 1000000000 is more"),
                     ({"stacks": [[f"b{i}"] for i in range(3000)], "height": 2}, "3000 blocks")):
        with pytest.raises(InputError, match=msg):
            Scenario.from_json(bad)


def test_stacks_of_atoms():
    task = example_task()
    assert stacks_of_atoms(task.atoms(task.init)) == ([["h"], ["l2", "l1"]], None)
    s = task.apply(task.init, task.operator("(pick-up h)"))
    assert stacks_of_atoms(task.atoms(s)) == ([["l2", "l1"]], "h")


def test_rename_text_swaps_whole_names_only():
    text = "(on b1 b10) (pick-up b1) (level b1 n1) ?b1 b1-x"
    assert rename_text(text, {"b1": "b10", "b10": "b1"}) == \
        "(on b10 b1) (pick-up b10) (level b10 n1) ?b1 b1-x"
    assert rename_text("(unstack l1 l2)", {}) == "(unstack l1 l2)"


def test_renamed_problem_is_the_renamed_scenario():
    mapping = {"h": "l2", "l1": "h", "l2": "l1"}
    renamed = rename_text(problem_pddl(EXAMPLE), mapping)
    t1 = ground_texts(domain_text(), renamed)
    t2 = ground_texts(domain_text(), problem_pddl(EXAMPLE.renamed(mapping)))
    assert sorted(t1.atoms(t1.init)) == sorted(t2.atoms(t2.init))
    assert {(op.name, op.cost) for op in t1.operators} == \
        {(op.name, op.cost) for op in t2.operators}
    plan = [rename_text(a, mapping) for a in COST_OPTIMAL]
    assert validate(t1, plan).cost == 4
