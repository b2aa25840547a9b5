"""Anytime FF-EXPD and its guards: FF's plan first, the search's plans only when they pass
the guards (no loops or removable actions, a cost bound, a predicted measure at least FF's
plan's, a model sure of the task), a time limit honoured, every stage reported."""

from __future__ import annotations

import json
import random
import subprocess
import sys
import time
from pathlib import Path

import pytest

from explicable.domains.blocks.template import agent_task
from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.errors import InputError
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import ff
from explicable.synthesis import anytime, guards
from explicable.synthesis.settings import PRESETS, ExpdSettings

EXE = str(Path(sys.executable).with_name("explicable"))
ROVER = Path(__file__).parents[1] / "src/explicable/domains/rover/domain.pddl"


@pytest.fixture(scope="module")
def model(rover_model):
    return rover_model


def scenario(seed, hidden=4):
    return generate_scenario(random.Random(seed), max_hidden=hidden, min_hidden=hidden)


# a corridor a - b - c with a key at a: the goal is the robot at c
CORRIDOR_DOMAIN = """(define (domain corridor) (:requirements :strips)
  (:predicates (at ?x) (adj ?x ?y) (key ?x) (holding))
  (:action move :parameters (?x ?y) :precondition (and (at ?x) (adj ?x ?y))
    :effect (and (at ?y) (not (at ?x))))
  (:action pick :parameters (?x) :precondition (and (at ?x) (key ?x))
    :effect (and (holding) (not (key ?x))))
  (:action drop :parameters (?x) :precondition (and (at ?x) (holding))
    :effect (and (key ?x) (not (holding)))))"""
CORRIDOR = """(define (problem corridor) (:domain corridor)
  (:objects a b c)
  (:init (at a) (key a) (adj a b) (adj b a) (adj b c) (adj c b))
  (:goal (at c)))"""


def test_tidy_cuts_loops_and_removable_actions():
    task = ground_texts(CORRIDOR_DOMAIN, CORRIDOR)

    def tidy(names):
        got = [op.name for op in guards.tidy(task, task.plan_operators(names))]
        assert validate(task, got).valid
        return got

    # loops: back to a and on again, a pick and a drop of the key
    assert tidy(["(move a b)", "(move b a)", "(move a b)", "(move b c)"]) == \
        ["(move a b)", "(move b c)"]
    assert tidy(["(pick a)", "(drop a)", "(move a b)", "(move b c)"]) == \
        ["(move a b)", "(move b c)"]
    # a removable action that is no loop: the key picked and carried along
    assert tidy(["(move a b)", "(move b a)", "(pick a)", "(move a b)", "(move b c)"]) == \
        ["(move a b)", "(move b c)"]
    assert tidy(["(pick a)", "(move a b)", "(move b c)"]) == ["(move a b)", "(move b c)"]
    # a plan with every action needed stays as it is
    assert tidy(["(move a b)", "(move b c)"]) == ["(move a b)", "(move b c)"]


def test_ff_plan_first_and_the_guards(model):
    m, _ = model
    sc = scenario(3)
    task = scenario_task(sc)
    settings = PRESETS["single"].with_(public_goal=tuple(public_goal(sc)))
    res = anytime.plan(task, m, settings)
    rep = res.report
    assert res.plan is not None and validate(task, res.names).valid
    assert rep.stopped == "done" and rep.stages[0].name == "ff" and rep.stages[0].ran
    base = ff.solve(task, unit_fallback=True, phase_order="cost")
    assert rep.ff_cost == task.plan_cost(guards.tidy(task, base.plan))
    # never costlier than the bound, never predicted below FF's plan
    assert res.cost <= settings.cost_bound * rep.ff_cost
    assert rep.predicted[0] >= rep.ff_predicted[0]
    assert guards.tidy(task, res.plan) == list(res.plan)
    # a model below the least accuracy asked for: FF's plan, said so
    strict = settings.with_(min_accuracy=1.0)
    m.regularization_ = type("R", (), {"c1": 0.0, "c2": 0.1, "scores": ((0.0, 0.1, 0.8),)})()
    try:
        got = anytime.plan(task, m, strict)
    finally:
        m.regularization_ = None
    assert got.report.stage == "ff" and "accuracy 0.800" in got.report.guard
    assert got.names == [op.name for op in guards.tidy(task, base.plan)]
    assert any("accuracy" in w for w in got.report.warnings)
    # a bound of 1: a plan costlier than FF's is not returned
    tight = anytime.plan(task, m, settings.with_(cost_bound=1.0))
    assert tight.cost <= tight.report.ff_cost


def test_a_model_of_another_domain_is_refused(model):
    m, _ = model
    from explicable.datasets.blocks import test_problems

    blocks = agent_task(test_problems()[0].scenario)
    with pytest.raises(InputError, match="another domain"):
        anytime.plan(blocks, m, ExpdSettings())


def test_time_limit_honoured_with_the_plan_so_far(model):
    m, _ = model
    sc = scenario(5, hidden=6)
    task = scenario_task(sc)
    settings = PRESETS["e3"].with_(public_goal=tuple(public_goal(sc)))
    for limit in (1.0, 3.0):
        t0 = time.perf_counter()
        res = anytime.plan(task, m, settings, time_limit=limit)
        spent = time.perf_counter() - t0
        assert res.plan is not None and validate(task, res.names).valid
        assert spent <= 1.1 * limit + 0.3, spent  # (the margin: a loaded machine's fork)
        assert res.report.stopped in ("done", "time limit")
    assert res.report.stopped == "time limit" or res.report.stage != ""


def test_stages_that_cannot_run_are_reported(model):
    m, _ = model
    sc = scenario(7, hidden=2)
    task = scenario_task(sc)
    # h_cost ff: no exact tables, so no rollouts: E3's flags cannot run
    settings = PRESETS["e3"].with_(public_goal=tuple(public_goal(sc)), h_cost="ff")
    res = anytime.plan(task, m, settings)
    rep = res.report
    skipped = {s.name for s in rep.stages if not s.ran}
    assert {"rollout", "lookahead", "policies", "optimal", "improve"} <= skipped
    assert rep.suffix == "relaxed" and rep.policies == 1
    assert any(w.startswith("optimal: needs the rollout completion") for w in rep.warnings)


def test_cli_json_reports_stages_and_warnings(model, tmp_path):
    _, path = model
    sc = scenario(7, hidden=2)
    prob = tmp_path / "p.pddl"
    prob.write_text(problem_pddl(sc, goal="agent"))
    args = [EXE, "plan", str(ROVER), str(prob), "--planner", "ff-expd", "--model", str(path),
            "--json", "--preset", "e3", "--h-cost", "ff"]
    for atom in public_goal(sc):
        args += ["--public-goal", atom]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["policies"] == 1 and out["suffix"] == "relaxed"
    assert out["weights"]["theta"] == 4.0  # the preset's
    assert out["stopped"] == "done" and out["stage"]
    assert out["predicted_theta"] is not None and out["ff_predicted_theta"] is not None
    assert "warning: policies:" in proc.stderr and "warning: optimal:" in proc.stderr
    assert {s["name"] for s in out["stages"] if not s["ran"]} >= {"policies", "optimal"}


def test_ff_out_of_time_the_search_still_answers(model, monkeypatch):
    m, _ = model
    sc = scenario(11, hidden=3)
    task = scenario_task(sc)
    # FF gets (almost) none of the time: FF-EXPD's search answers alone, its plan tidied
    monkeypatch.setattr(anytime, "FF_SHARE", 1e-9)
    res = anytime.plan(task, m, PRESETS["single"].with_(public_goal=tuple(public_goal(sc))),
                       time_limit=30.0)
    assert res.plan is not None and validate(task, res.names).valid
    assert res.report.stages[0].note == "no plan within its share of the time limit"
    assert res.report.stage.startswith("search") and res.report.ff_cost is None
    assert guards.tidy(task, res.plan) == list(res.plan)
