"""Exact human distances that scale (heuristics/optimal.py): every distance equals Fast
Downward's optimal cost (the real binary, on a PDDL problem written from the state),
whichever method gave it; the decomposition and symmetry are found from the model."""

from __future__ import annotations

import random

import pytest

from explicable.domains.transport import (
    GRIPPER_DOMAIN,
    LOGISTICS_DOMAIN,
    gripper_problem,
    logistics_problem,
)
from explicable.model.ground import ground_texts, sas_text
from explicable.model.simulate import trajectory
from explicable.search import fast_downward, ff
from explicable.search.optimal import (
    FAST_DOWNWARD,
    FAST_DOWNWARD_PLAN,
    SYMMETRY,
    TABLE,
    OptimalDistances,
    components,
    symmetric_classes,
)

# two robots on their own corridors, each delivering its own package: independent parts
TWO_ROBOTS = """(define (domain two-robots)
  (:requirements :strips :typing)
  (:types robot cell pkg)
  (:predicates (at ?r - robot ?c - cell) (adj ?a ?b - cell) (owns ?r - robot ?c - cell)
               (pkg-at ?p - pkg ?c - cell) (holding ?r - robot ?p - pkg) (free ?r - robot))
  (:action move :parameters (?r - robot ?a ?b - cell)
    :precondition (and (at ?r ?a) (adj ?a ?b) (owns ?r ?b))
    :effect (and (not (at ?r ?a)) (at ?r ?b)))
  (:action pick :parameters (?r - robot ?p - pkg ?c - cell)
    :precondition (and (at ?r ?c) (pkg-at ?p ?c) (free ?r))
    :effect (and (not (pkg-at ?p ?c)) (holding ?r ?p) (not (free ?r))))
  (:action drop :parameters (?r - robot ?p - pkg ?c - cell)
    :precondition (and (at ?r ?c) (holding ?r ?p))
    :effect (and (not (holding ?r ?p)) (pkg-at ?p ?c) (free ?r))))
"""


def two_robots(shared: bool = False) -> tuple[str, list[str]]:
    """Robots r1 on a0..a3 and r2 on b0..b3 (``shared``: both may use every cell, so
    the packages can meet), package p1 on a0 for a3, p2 on b3 for b0."""
    cells = [f"a{i}" for i in range(4)] + [f"b{i}" for i in range(4)]
    adj = [f"(adj {x}{i} {x}{i + 1}) (adj {x}{i + 1} {x}{i})" for x in "ab" for i in range(3)]
    own = [f"(owns r1 a{i}) (owns r2 b{i})" for i in range(4)]
    if shared:
        adj.append("(adj a3 b0) (adj b0 a3)")
        own += [f"(owns r1 b{i}) (owns r2 a{i})" for i in range(4)]
    goal = ["(pkg-at p1 a3)", "(pkg-at p2 b0)"]
    text = f"""(define (problem two) (:domain two-robots)
  (:objects r1 r2 - robot {' '.join(cells)} - cell p1 p2 - pkg)
  (:init (at r1 a1) (at r2 b2) (free r1) (free r2) (pkg-at p1 a0) (pkg-at p2 b3)
         {' '.join(adj)} {' '.join(own)})
  (:goal (and {' '.join(goal)})))"""
    return text, goal


def fd_distance(domain: str, task, state: int, goal_atoms: list[str]) -> int:
    """Fast Downward's optimal cost from ``state`` to the goal, from PDDL text written
    independently of the SAS+ path the labeller uses."""
    objects = " ".join(f"{o} - {t}" for o, t in task.objects.items())
    init = " ".join(task.atoms(state) + sorted(task.static_atoms))
    text = f"""(define (problem s) (:domain {domain.split()[2].rstrip(")")})
  (:objects {objects}) (:init {init}) (:goal (and {' '.join(goal_atoms)})))"""
    result = fast_downward.solve(domain, text, time_limit=120)
    assert result.cost is not None or result.solvable is False
    return result.cost if result.cost is not None else float("inf")


def sampled_states(task, n: int, seed: int) -> list[int]:
    states = trajectory(task, ff.solve(task).plan)
    rng = random.Random(seed)
    return rng.sample(states, min(n, len(states)))


def test_independent_parts_are_found_and_summed():
    text, goal_atoms = two_robots()
    task = ground_texts(TWO_ROBOTS, text)
    goal = task.goal_from_atoms(goal_atoms)
    parts = components(task, goal)
    assert sorted(task.fact_names(p) for p in parts) == [["(pkg-at p1 a3)"],
                                                          ["(pkg-at p2 b0)"]]
    od = OptimalDistances(task, goal, sas=sas_text(TWO_ROBOTS, text))
    # r1: a1 -> a0, pick, -> a3, drop = 6; r2: b2 -> b3, pick, -> b0, drop = 6
    assert od(task.init) == 12
    assert od.with_method(task.init)[1] == f"sum of 2 parts: {TABLE}"
    for s in sampled_states(task, 4, 0):
        assert od(s) == fd_distance(TWO_ROBOTS, task, s, goal_atoms)
    # when the robots may enter each other's cells, the parts are not independent
    text, _ = two_robots(shared=True)
    task = ground_texts(TWO_ROBOTS, text)
    assert len(components(task, task.goal_from_atoms(goal_atoms))) == 1


def test_gripper_symmetry_table_equals_fast_downward():
    g = gripper_problem(8, 4, seed=3)
    task = ground_texts(GRIPPER_DOMAIN, g.problem)
    goal = task.goal_from_atoms(g.public_goal)
    classes = symmetric_classes(task, goal)
    public = sorted(a.split()[1] for a in g.public_goal)
    assert sorted(public) in [sorted(c) for c in classes]
    assert ["left", "right"] in classes
    od = OptimalDistances(task, goal, sas=sas_text(GRIPPER_DOMAIN, g.problem))
    for s in sampled_states(task, 5, 1):
        d, method = od.with_method(s)
        assert method in (SYMMETRY, "goal")
        assert d == fd_distance(GRIPPER_DOMAIN, task, s, g.public_goal)


def test_fast_downward_fallback_when_no_table_fits():
    g = logistics_problem(2, seed=2)
    task = ground_texts(LOGISTICS_DOMAIN, g.problem)
    goal = task.goal_from_atoms(g.public_goal)
    sas = sas_text(LOGISTICS_DOMAIN, g.problem)
    small = OptimalDistances(task, goal, sas=sas, max_states=50)
    table = OptimalDistances(task, goal, sas=sas)
    for s in trajectory(task, ff.solve(task).plan):  # every state, in plan order
        d, method = small.with_method(s)
        assert method in (FAST_DOWNWARD, FAST_DOWNWARD_PLAN, "goal")
        assert d == table(s) == fd_distance(LOGISTICS_DOMAIN, task, s, g.public_goal)
    assert small.methods[FAST_DOWNWARD] >= 1


@pytest.mark.slow
def test_larger_samples_equal_fast_downward():
    for balls, public, seed in ((10, 5, 0), (12, 6, 1)):
        g = gripper_problem(balls, public, seed=seed)
        task = ground_texts(GRIPPER_DOMAIN, g.problem)
        od = OptimalDistances(task, task.goal_from_atoms(g.public_goal))
        for s in sampled_states(task, 4, seed):
            assert od(s) == fd_distance(GRIPPER_DOMAIN, task, s, g.public_goal)


def test_fast_downward_on_the_goals_variables_only_keeps_the_distances():
    # the public goal is part of the problem's goal: Fast Downward gets the task without the
    # variables that do not matter for it, and every distance stays the same
    from explicable.model.ground import sas_for_goal
    from explicable.search.optimal import goal_pairs

    g = logistics_problem(2, seed=2)
    task = ground_texts(LOGISTICS_DOMAIN, g.problem)
    goal = task.goal_from_atoms(g.public_goal[:1])
    sas = sas_text(LOGISTICS_DOMAIN, g.problem)
    text, order = sas_for_goal(LOGISTICS_DOMAIN, g.problem, goal_pairs(task, goal))
    assert len(order) < len(task.var_masks) == sas.count("begin_variable")
    assert text.count("begin_variable") == len(order)

    def pruned(pairs):
        assert pairs == goal_pairs(task, goal)
        return sas_for_goal(LOGISTICS_DOMAIN, g.problem, pairs)

    small = OptimalDistances(task, goal, sas=sas, max_states=1, sas_for_goal=pruned)
    whole = OptimalDistances(task, goal, sas=sas, max_states=1)
    for s in trajectory(task, ff.solve(task).plan):
        d, method = small.with_method(s)
        assert method in (FAST_DOWNWARD, FAST_DOWNWARD_PLAN, "goal")
        assert d == whole(s) == fd_distance(LOGISTICS_DOMAIN, task, s, g.public_goal[:1])
    assert small.methods[FAST_DOWNWARD] >= 1
