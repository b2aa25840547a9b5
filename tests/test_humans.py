"""The model-based simulated human (spec 3.4) on hand-made cases."""

from __future__ import annotations

import pytest

from explicable.datasets.labeller import ModelBasedLabeller
from explicable.errors import InputError
from explicable.labels.pairs import START, pair

# a corridor l0 - l1 - l2 - l3 - l4 and a costly jump from l0 to l3
DOMAIN = """
(define (domain corridor)
  (:requirements :strips :typing :action-costs)
  (:types loc)
  (:predicates (at ?l - loc) (adj ?a ?b - loc) (jumpable ?a ?b - loc) (visited ?l - loc))
  (:functions (total-cost) - number)
  (:action move :parameters (?a ?b - loc)
    :precondition (and (at ?a) (adj ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (visited ?b) (increase (total-cost) 1)))
  (:action jump :parameters (?a ?b - loc)
    :precondition (and (at ?a) (jumpable ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (visited ?b) (increase (total-cost) 5))))
"""


def problem(start: str, goal: str = "(at l3)") -> str:
    adj = " ".join(f"(adj l{i} l{i + 1}) (adj l{i + 1} l{i})" for i in range(4))
    return f"""(define (problem p) (:domain corridor)
  (:objects l0 l1 l2 l3 l4 - loc)
  (:init (at {start}) {adj} (jumpable l0 l3) (= (total-cost) 0))
  (:goal {goal})
  (:metric minimize (total-cost)))"""


def keys(labels):
    return [lp.key() for lp in labels]


def test_progress_detour_and_arrival():
    lab = ModelBasedLabeller(DOMAIN, problem("l1"), "GO")
    plan = ["(move l1 l2)", "(move l2 l1)", "(move l1 l2)", "(move l2 l3)"]
    # d: 2 -> 1 -> 2 -> 1 -> 0
    assert keys(lab.label(plan)) == ["START/GO", "GO/GO", "-/-", "GO/GO", "GO/-"]
    assert lab.distance(lab.task.init) == 2


def test_moving_away_from_the_goal_then_back():
    # l1 -> l0: with the jump, the number of actions to l3 drops from 2 to 1
    lab = ModelBasedLabeller(DOMAIN, problem("l1"), "GO")
    assert keys(lab.label(["(move l1 l0)", "(jump l0 l3)"])) == ["START/GO", "GO/GO", "GO/-"]
    # with the human's costs (unit=False) the same move goes from 2 to 3: inexplicable
    costly = ModelBasedLabeller(DOMAIN, problem("l1"), "GO", unit=False)
    assert keys(costly.label(["(move l1 l0)", "(jump l0 l3)"])) == ["START/GO", "-/-", "GO/-"]


def test_no_progress_is_inexplicable():
    lab = ModelBasedLabeller(DOMAIN, problem("l4"), "GO")
    # l4 -> l3 reaches the goal; leaving it (0 -> 1) and returning (1 -> 0)
    plan = ["(move l4 l3)", "(move l3 l4)", "(move l4 l3)"]
    assert keys(lab.label(plan)) == ["START/GO", "GO/-", "-/-", "GO/-"]


def test_goal_already_holds():
    lab = ModelBasedLabeller(DOMAIN, problem("l3"), "GO")
    assert lab.label([]) == [pair(START, ())]
    assert keys(lab.label(["(move l3 l2)", "(move l2 l3)"])) == ["START/-", "-/-", "GO/-"]


def test_public_goal_atoms_replace_the_problem_goal():
    lab = ModelBasedLabeller(DOMAIN, problem("l1", "(and (at l3) (visited l2))"), "GO",
                             goal_atoms=["(visited l0)"])
    assert keys(lab.label(["(move l1 l2)", "(move l2 l1)", "(move l1 l0)"])) == \
        ["START/GO", "-/-", "GO/GO", "GO/-"]


def test_unknown_or_inapplicable_action_is_an_input_error():
    lab = ModelBasedLabeller(DOMAIN, problem("l1"), "GO")
    with pytest.raises(InputError, match="step 1"):
        lab.label(["(fly l1 l3)"])
    with pytest.raises(InputError, match="step 2"):
        lab.label(["(move l1 l2)", "(move l1 l2)"])
    with pytest.raises(InputError):
        ModelBasedLabeller(DOMAIN, problem("l1"), "-")
