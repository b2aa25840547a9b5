"""``--planner opt`` gets Fast Downward's full translation, not the
toolkit's own task model, which keeps every variable (LM-cut does not finish on that model
of rover problems with negative preconditions and 6 hidden goals)."""

from __future__ import annotations

import pytest

from explicable.model.ground import ground_texts, sas_text
from explicable.model.simulate import validate
from explicable.search import fast_downward
from pddl_cases import ROVER_DOMAIN, rover_problem


def test_the_full_translation_drops_what_the_goal_does_not_need():
    problem = rover_problem(3, hidden=6)
    full, model = sas_text(ROVER_DOMAIN, problem, full=True), sas_text(ROVER_DOMAIN, problem)
    assert full.count("begin_variable") * 2 < model.count("begin_variable")
    assert full.count("begin_operator") < model.count("begin_operator")


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_opt_on_rover_with_six_hidden_goals(seed):
    problem = rover_problem(seed, hidden=6)
    res = fast_downward.solve(ROVER_DOMAIN, problem, time_limit=30)
    assert res.plan is not None, "LM-cut must finish on the full translation"
    task = ground_texts(ROVER_DOMAIN, problem)
    check = validate(task, res.plan)
    assert check.valid and check.cost == res.cost
    # another admissible heuristic agrees on the cost
    other = fast_downward.solve(ROVER_DOMAIN, problem, search="astar(ipdb())", time_limit=60)
    assert other.cost == res.cost
