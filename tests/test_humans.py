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


def problem(start: str, goal: str = "(at l3)", jump: bool = True) -> str:
    adj = " ".join(f"(adj l{i} l{i + 1}) (adj l{i + 1} l{i})" for i in range(4))
    return f"""(define (problem p) (:domain corridor)
  (:objects l0 l1 l2 l3 l4 - loc)
  (:init (at {start}) {adj} {"(jumpable l0 l3)" if jump else ""} (= (total-cost) 0))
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


# -- several tasks (spec 3.4) ---------------------------------------------------------

def test_two_tasks_current_by_the_parts_that_fell_next_by_the_nearest():
    # visit l0 (LEFT) and l4 (RIGHT) from l1: d = 1 + 4 = 5, d_LEFT = 1, d_RIGHT = 3
    lab = ModelBasedLabeller(DOMAIN, problem("l1", "(and (visited l0) (visited l4))", jump=False),
                             ["(visited l0)=LEFT", "(visited l4)=RIGHT"])
    plan = ["(move l1 l0)", "(move l0 l1)", "(move l1 l2)", "(move l2 l3)", "(move l3 l4)"]
    # d: 5 -> 4 -> 3 -> 2 -> 1 -> 0; the first move lowers d_LEFT only (d_RIGHT rises)
    assert keys(lab.label(plan)) == ["START/LEFT", "LEFT/RIGHT", "RIGHT/RIGHT",
                                     "RIGHT/RIGHT", "RIGHT/RIGHT", "RIGHT/-"]
    # going right first: d rises to 6 (l2: 2 to l4, then 4 back to l0): inexplicable
    assert keys(lab.label(["(move l1 l2)"])) == ["START/LEFT", "-/-"]


def test_a_tie_between_tasks_gives_no_next_label():
    # from l2, l0 and l4 are both 2 away: a_0's next label is a tie
    lab = ModelBasedLabeller(DOMAIN, problem("l2", "(and (visited l0) (visited l4))", jump=False),
                             ["(visited l0)=LEFT", "(visited l4)=RIGHT"])
    assert keys(lab.label(["(move l2 l1)"])) == ["START/-", "LEFT/LEFT"]


def test_several_parts_falling_at_once_and_the_tie_rule():
    text = problem("l1", "(and (visited l3) (visited l4))", jump=False)
    specs = ["(visited l3)=NEAR", "(visited l4)=FAR"]
    both = ModelBasedLabeller(DOMAIN, text, specs)
    # l1 -> l2 brings both nearer; NEAR (1 away) is then the nearest unfinished one
    assert keys(both.label(["(move l1 l2)", "(move l2 l3)"])) == \
        ["START/NEAR", "FAR+NEAR/NEAR", "FAR+NEAR/FAR"]
    rover_rule = ModelBasedLabeller(DOMAIN, text, specs, ties="none")
    assert keys(rover_rule.label(["(move l1 l2)", "(move l2 l3)"])) == \
        ["START/NEAR", "-/-", "-/-"]


def test_tasks_by_goal_predicate():
    text = problem("l1", "(and (at l3) (visited l0))")
    lab = ModelBasedLabeller(DOMAIN, text, ["at=ARRIVE", "visited=VISIT"])
    assert [(p.name, lab.task.fact_names(p.goal)) for p in lab.parts] == \
        [("ARRIVE", ["(at l3)"]), ("VISIT", ["(visited l0)"])]
    # d = 2 (move to l0, jump to l3) and d_ARRIVE = 2 (two moves, or the same way);
    # l1 -> l0 lowers d, d_VISIT (1 -> 0) and d_ARRIVE (2 -> 1: the jump)
    assert keys(lab.label(["(move l1 l0)", "(jump l0 l3)"])) == \
        ["START/VISIT", "ARRIVE+VISIT/ARRIVE", "ARRIVE/-"]


def test_one_task_is_the_single_task_rule():
    text = problem("l1")
    plan = ["(move l1 l2)", "(move l2 l1)", "(move l1 l2)", "(move l2 l3)"]
    assert keys(ModelBasedLabeller(DOMAIN, text, ["GO"]).label(plan)) == \
        keys(ModelBasedLabeller(DOMAIN, text, "GO").label(plan)) == \
        keys(ModelBasedLabeller(DOMAIN, text, "at=GO").label(plan))


def test_bad_task_specs_are_input_errors():
    text = problem("l1", "(and (at l3) (visited l0))")
    for bad, msg in [(["holding=X"], "no atom of the public goal"),
                     (["(visited l4)=X"], "not an atom of the public goal"),
                     (["at=X", "visited=X"], "named twice"),
                     (["at=START"], "invalid task name"),
                     (["(at l3=X"], "expected")]:
        with pytest.raises(InputError, match=msg):
            ModelBasedLabeller(DOMAIN, text, bad)
    with pytest.raises(InputError, match="tie rule"):
        ModelBasedLabeller(DOMAIN, text, "GO", ties="some")


# -- the bounded human ----------------------------------------------------------------

def test_bounded_human_judges_by_relaxed_plans():
    # visit l0 and l4 from l1: h* = 1 + 4 = 5, but FF's relaxed plan (no deletes: the
    # robot is everywhere it was) has 1 + 3 = 4 moves
    text = problem("l1", "(and (visited l0) (visited l4))", jump=False)
    plan = ["(move l1 l0)", "(move l0 l1)", "(move l1 l2)", "(move l2 l3)", "(move l3 l4)"]
    exact = ModelBasedLabeller(DOMAIN, text, "VISIT")
    bounded = ModelBasedLabeller(DOMAIN, text, "VISIT", human="bounded")
    states = exact.states(plan)
    assert [exact.distance(s) for s in states] == [5, 4, 3, 2, 1, 0]
    # at l0 the relaxed plan still needs 4 moves to l4: the first move is no progress
    assert [bounded.distance(s) for s in states] == [4, 4, 3, 2, 1, 0]
    assert keys(exact.label(plan)) == ["START/VISIT"] + ["VISIT/VISIT"] * 4 + ["VISIT/-"]
    assert keys(bounded.label(plan)) == ["START/VISIT", "-/-"] + ["VISIT/VISIT"] * 3 \
        + ["VISIT/-"]
    labels, info = bounded.label_with_info(plan)
    assert info["method"] == ["h^FF"] * 6 and info["human"] == "bounded"
    with pytest.raises(InputError, match="unknown human"):
        ModelBasedLabeller(DOMAIN, text, "VISIT", human="lazy")


def test_label_info_names_the_method_of_each_distance():
    text = problem("l1", "(and (visited l0) (visited l4))", jump=False)
    lab = ModelBasedLabeller(DOMAIN, text, ["(visited l0)=LEFT", "(visited l4)=RIGHT"])
    labels, info = lab.label_with_info(["(move l1 l0)"])
    assert info["distance"] == [5, 4]
    assert info["tasks"] == {"LEFT": [1, 0], "RIGHT": [3, 4]}
    assert info["method"] == ["table", "table"]
    # with no room for a table, Fast Downward answers, with the same distances
    small = ModelBasedLabeller(DOMAIN, text, ["(visited l0)=LEFT", "(visited l4)=RIGHT"],
                               max_states=1)
    labels2, info2 = small.label_with_info(["(move l1 l0)"])
    assert labels2 == labels and info2["distance"] == [5, 4]
    # s_1 lies on Fast Downward's optimal plan from s_0: no second call
    assert info2["method"] == ["fast-downward", "fast-downward-plan"]
