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


def test_opt_has_a_default_time_limit_and_says_so(tmp_path, monkeypatch, capsys):
    from explicable.cli import main
    from explicable.synthesis import planners

    (tmp_path / "d.pddl").write_text(ROVER_DOMAIN)
    (tmp_path / "p.pddl").write_text(rover_problem(1, hidden=6))
    args = ["plan", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"), "--planner", "opt"]
    assert planners.OPT_TIME_LIMIT == 300.0
    monkeypatch.setattr(planners, "OPT_TIME_LIMIT", 1e-3)
    assert main(args) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "stopped at the time limit of 0.001 s (opt's default; " \
        "give --time-limit S for longer)" in err
    assert main([*args, "--time-limit", "30", "--json"]) == 0   # the user's limit counts
    assert '"time_limit": 30.0' in capsys.readouterr().out
