"""FF's complete fallback: lazy greedy best-first search with helpful actions as preferred
operators. It finds valid plans, proves unsolvability by exhausting the
non-dead-end states, and respects its limits."""

from __future__ import annotations

import pytest

from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import fast_downward, ff
from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem

# a counter that only goes up, and a goal that needs it at 3 first and then back at 0: EHC
# and every search must see that the task is unsolvable
LADDER = """
(define (domain ladder) (:requirements :strips)
  (:predicates (at ?n) (next ?a ?b) (top ?n) (done))
  (:action up :parameters (?a ?b) :precondition (and (at ?a) (next ?a ?b))
    :effect (and (at ?b) (not (at ?a))))
  (:action finish :parameters (?n) :precondition (and (at ?n) (top ?n)) :effect (done)))
"""


def ladder(goal: str) -> str:
    return ("(define (problem l) (:domain ladder) (:objects n0 n1 n2 n3) (:init (at n0) "
            f"(next n0 n1) (next n1 n2) (next n2 n3) (top n3)) (:goal {goal}))")


@pytest.mark.parametrize("seed", range(4))
def test_the_fallback_alone_finds_valid_plans(seed):
    problem = rover_problem(30 + seed, hidden=seed % 2, w=3, h=3)
    task = ground_texts(ROVER_DOMAIN, problem)
    lazy = ff.solve(task, use_ehc=False)
    eager = ff.solve(task, use_ehc=False, fallback="eager")
    for res in (lazy, eager):
        assert res.solvable and validate(task, res.names).valid
    assert lazy.cost >= fast_downward.solve(ROVER_DOMAIN, problem).cost


def test_the_fallback_with_action_costs():
    task = ground_texts(COSTS_DOMAIN, costs_problem("(on h l1)"))
    res = ff.solve(task, use_ehc=False)
    assert res.solvable and validate(task, res.names).cost == res.cost


def test_the_fallback_proves_unsolvability():
    task = ground_texts(LADDER, ladder("(and (done) (at n0))"))
    for kind in ("lazy", "eager"):
        res = ff.solve(task, fallback=kind)
        assert res.plan is None and res.solvable is False
    ok = ff.solve(ground_texts(LADDER, ladder("(done)")), use_ehc=False)
    assert ok.solvable and ok.cost == 4


def test_the_fallback_stops_at_its_node_limit():
    task = ground_texts(ROVER_DOMAIN, rover_problem(3, hidden=6))
    res = ff.solve(task, use_ehc=False, node_limit=3)
    assert res.plan is None and res.solvable is None
    with pytest.raises(ValueError):
        ff.solve(task, fallback="beam")


# a cheap way to the goal through a chain of 11 unit-cost steps, and one action that costs
# 50 and reaches it at once: a cost-guided greedy search walks the chain, a unit-cost one
# flies
DETOUR = """
(define (domain detour) (:requirements :strips :action-costs)
  (:predicates (at ?n) (next ?a ?b) (last ?n) (done))
  (:functions (total-cost))
  (:action step :parameters (?a ?b) :precondition (and (at ?a) (next ?a ?b))
    :effect (and (at ?b) (not (at ?a)) (increase (total-cost) 1)))
  (:action finish :parameters (?n) :precondition (and (at ?n) (last ?n))
    :effect (and (done) (increase (total-cost) 1)))
  (:action fly :parameters () :precondition (and) :effect (and (done)
    (increase (total-cost) 50))))
"""
DETOUR_PROBLEM = ("(define (problem d) (:domain detour) (:objects "
                  + " ".join(f"n{i}" for i in range(11)) + ") (:init (at n0) "
                  + " ".join(f"(next n{i} n{i + 1})" for i in range(10))
                  + " (last n10) (= (total-cost) 0)) (:goal (done)) "
                  "(:metric minimize (total-cost)))")


def test_the_unit_cost_fallback_ignores_action_costs():
    # (the lazy search, FF's fallback: the eager one would see the goal among the first
    # successors either way)
    task = ground_texts(DETOUR, DETOUR_PROBLEM)
    by_cost = ff.solve(task, use_ehc=False)
    unit = ff.solve(task, use_ehc=False, unit_fallback=True)
    assert (len(by_cost.plan), by_cost.cost) == (11, 11)
    assert unit.names == ["(fly)"] and unit.cost == 50
    for res in (by_cost, unit):
        assert validate(task, res.names).cost == res.cost
    # hill-climbing is not affected: it follows the costs and walks the chain
    assert ff.solve(task, unit_fallback=True).cost == 11


def test_the_unit_cost_fallback_changes_nothing_without_costs():
    task = ground_texts(ROVER_DOMAIN, rover_problem(7, hidden=3, w=3, h=3))
    a = ff.solve(task, use_ehc=False)
    b = ff.solve(task, use_ehc=False, unit_fallback=True)
    assert not task.uses_costs and a.names == b.names and a.expanded == b.expanded
