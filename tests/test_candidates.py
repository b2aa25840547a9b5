"""K* candidate plans (``explicable.search.kstar`` and ``explicable candidates``) with
the real K* binary of ``kstar-planner``: hand-counted plan sets, the rover's exact count of
optimal plans as a cross-check, limits that are reported, records that ``score`` and
``select`` read, and bad input."""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

from explicable.datasets.candidates import candidate_records
from explicable.domains import BUILTIN, domain_path
from explicable.domains.rover.scenario import generate_scenario, problem_from_atoms, problem_pddl
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import initial_state
from explicable.errors import InputError, NoPlanError
from explicable.labels.records import read_dataset, write_dataset
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search.kstar import driver_limit, top_plans

EXE = str(Path(sys.executable).with_name("explicable"))
ROVER = BUILTIN["rover"].read_text()

#: a 2 x 2 grid (l0 l1 / l2 l3), the rover at l0, the goal: l3 (the opposite corner)
#: visited. By hand: the optimal plans (cost 2) go l0-l1-l3 or l0-l2-l3; a plan of cost 3
#: takes one more step from l3 (to l1 or l2; a goal once reached stays reached), so 2 x 2.
#: No plan observes: Fast Downward's translator drops ``observe`` here, as no goal or
#: precondition needs its effect (K* plans for the translated task).
CORNER = problem_from_atoms((2, 2), ["(at l0)"], ["(visited l3)"], name="corner")


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300)


def test_hand_counted_plan_sets():
    opt = top_plans(ROVER, CORNER, quality=1.0)
    assert sorted(opt.plans) == [("(navigate l0 l1)", "(navigate l1 l3)"),
                                 ("(navigate l0 l2)", "(navigate l2 l3)")]
    assert opt.costs == (2, 2) and opt.complete and opt.optimal_cost == 2

    within = top_plans(ROVER, CORNER, quality=1.5)
    assert within.costs == (2, 2, 3, 3, 3, 3) and within.complete
    longer = {p for p in within.plans if len(p) == 3}
    assert longer == {opt.plans[i] + (f"(navigate l3 {x})",) for i in (0, 1)
                      for x in ("l1", "l2")}

    top3 = top_plans(ROVER, CORNER, k=3)
    assert top3.costs == (2, 2, 3) and top3.cap_hit and not top3.time_limit_hit

    capped = top_plans(ROVER, CORNER, quality=1.5, max_plans=5)
    assert capped.costs == (2, 2, 3, 3, 3) and capped.cap_hit and not capped.complete
    assert "cap of 5 plans" in capped.summary()


SWITCHES = """(define (domain switches) (:requirements :strips)
  (:predicates (on ?x))
  (:action turn-on :parameters (?x) :precondition (and) :effect (on ?x)))"""
THREE = """(define (problem three) (:domain switches) (:objects a b c) (:init)
  (:goal (and (on a) (on b) (on c))))"""


def test_unordered_counts_each_set_of_actions_once():
    # three switches to turn on in any order: 3! = 6 optimal plans, one set of actions
    ordered = top_plans(SWITCHES, THREE, quality=1.0)
    assert len(ordered.plans) == 6 and ordered.complete
    assert len({frozenset(p) for p in ordered.plans}) == 1
    unordered = top_plans(SWITCHES, THREE, quality=1.0, unordered=True)
    assert len(unordered.plans) == 1 and unordered.costs == (3,)
    assert unordered.plans[0] in ordered.plans


@pytest.mark.parametrize("seed", range(4))
def test_every_optimal_plan_of_rover_problems_matches_the_exact_count(seed):
    scn = generate_scenario(random.Random(seed), max_hidden=3, min_hidden=1)
    text = problem_pddl(scn)
    res = top_plans(ROVER, text, quality=1.0, max_plans=5000)
    solver = Solver(scn.grid)
    s0 = initial_state(scn)
    assert len(res.plans) == solver.count_optimal_plans(s0)
    assert len(set(res.plans)) == len(res.plans)
    assert set(res.costs) == {solver.agent_cost(s0)}
    task = ground_texts(ROVER, text)
    assert all(validate(task, p).valid for p in res.plans)


def test_time_limit_is_reported_and_the_driver_has_slack():
    assert driver_limit(1.0) > 1.0 + 5 and driver_limit(60.0) >= 60 * 1.5
    scn = generate_scenario(random.Random(3), max_hidden=6, min_hidden=1)
    res = top_plans(ROVER, problem_pddl(scn), quality=3.0, time_limit=0.3,
                    max_plans=10 ** 7)
    assert res.time_limit_hit and not res.cap_hit and res.plans
    assert list(res.costs) == sorted(res.costs)
    assert "time limit of 0.3 s" in res.summary()


def test_unsolvable_and_bad_settings():
    stuck = problem_from_atoms((2, 2), ["(at l0)"], ["(visited l3)", "(stored l3)"])
    with pytest.raises(NoPlanError, match="unsolvable"):
        top_plans(ROVER, stuck, quality=1.0)
    for kw in ({}, {"k": 2, "quality": 1.0}, {"k": 0}, {"quality": 0.9},
               {"k": 2, "unordered": True}, {"quality": 1.0, "time_limit": 0},
               {"quality": 1.0, "max_plans": 0}):
        with pytest.raises(InputError):
            top_plans(ROVER, CORNER, **kw)
    with pytest.raises(InputError, match="problem"):
        top_plans(ROVER, CORNER.replace("(:init", "(:init (", 1), quality=1.0)


def test_settings_beyond_what_kstar_and_the_wait_take():
    """Huge settings: a time limit of 1e300 s (an OverflowError traceback) and a cap of
    10^20 plans (K* failed with "parse error") run as practically unlimited; a quality
    bound whose cost overflows K*'s ints (it returned the optimal plans only, "complete")
    is an error."""
    res = top_plans(ROVER, CORNER, quality=1.0, time_limit=1e300, max_plans=10**20)
    assert res.costs and set(res.costs) == {res.optimal_cost} and not res.time_limit_hit
    with pytest.raises(InputError, match="more than K\\*'s costs reach"):
        top_plans(ROVER, CORNER, quality=1e10, max_plans=5)


def test_records_keep_cost_and_rank():
    res = top_plans(ROVER, CORNER, quality=1.5)
    recs = candidate_records(res, domain="rover", problem_text=CORNER, tasks=["OBSERVE"],
                             public_goal=["(visited l3)"], id_prefix="corner")
    assert [r.id for r in recs][:2] == ["corner-000", "corner-001"]
    assert [r.extra["cost"] for r in recs] == list(res.costs)
    assert all(r.source == "kstar" and r.labels is None for r in recs)


def test_cli_writes_records_that_score_and_select_read(tmp_path):
    from explicable.datasets.rover import generate

    write_dataset(tmp_path / "train.jsonl", generate(40, max_hidden=3, min_hidden=1, seed=1))
    r = run("train", str(tmp_path / "train.jsonl"), "--out", str(tmp_path / "m.json"),
            "--no-cv", "--quiet")
    assert r.returncode == 0, r.stderr
    scn = generate_scenario(random.Random(5), max_hidden=2, min_hidden=1)
    (tmp_path / "p.pddl").write_text(problem_pddl(scn))
    out = tmp_path / "cands.jsonl"
    args = ["candidates", "rover", str(tmp_path / "p.pddl"), "--quality", "1.1",
            "--max-plans", "30", "--out", str(out), "--json"]
    r = run(*args)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)
    recs = read_dataset(out)
    assert info["plans"] == len(recs) == 30 and info["cap_hit"] and not info["complete"]
    assert {rec.source for rec in recs} == {"kstar"} and recs[0].domain == "rover"
    assert recs[0].public_goal == ground_texts(ROVER, problem_pddl(scn)).fact_names(
        ground_texts(ROVER, problem_pddl(scn)).goal)

    scored = run("score", str(tmp_path / "m.json"), str(out), "--json")
    assert scored.returncode == 0, scored.stderr
    thetas = [json.loads(x)["theta"] for x in scored.stdout.splitlines()]
    assert len(thetas) == 30
    chosen = run("select", str(tmp_path / "m.json"), str(out), "--json")
    assert chosen.returncode == 0, chosen.stderr
    row = json.loads(chosen.stdout)
    assert row["candidates"] == 30 and row["value"] == pytest.approx(max(thetas))
    assert row["index"] == thetas.index(max(thetas))


def test_cli_domain_file_path_is_relative_to_the_output(tmp_path):
    (tmp_path / "dom.pddl").write_text(ROVER)
    (tmp_path / "corner.pddl").write_text(CORNER)
    out = tmp_path / "sub" / "c.jsonl"
    r = run("candidates", str(tmp_path / "dom.pddl"), str(tmp_path / "corner.pddl"),
            "--quality", "1", "--task", "VISIT", "--public-goal", "(visited l3)",
            "--out", str(out))
    assert r.returncode == 0, r.stderr
    assert "2 plans (cost 2)" in r.stderr and "complete" in r.stderr
    recs = read_dataset(out)
    assert [rec.domain for rec in recs] == ["../dom.pddl"] * 2
    assert domain_path(recs[0].domain, out.parent).resolve() == (tmp_path / "dom.pddl")
    assert recs[0].tasks == ["VISIT"] and recs[0].public_goal == ["(visited l3)"]


def test_cli_bad_input_one_error_line(tmp_path):
    (tmp_path / "corner.pddl").write_text(CORNER)
    (tmp_path / "dom.pddl").write_text(ROVER)
    (tmp_path / "bad.pddl").write_text(CORNER[:-5])
    stuck = problem_from_atoms((2, 2), ["(at l0)"], ["(stored l3)"])
    (tmp_path / "stuck.pddl").write_text(stuck)
    p, o = str(tmp_path / "corner.pddl"), str(tmp_path / "o.jsonl")
    cases = [
        (["rover", p, "--out", o], 2, "one of the arguments --k --quality"),
        (["rover", p, "--k", "2", "--quality", "1", "--out", o], 2, "not allowed"),
        (["rover", p, "--quality", "0.5", "--out", o], 2, "must be a number >= 1"),
        (["rover", p, "--k", "0", "--out", o], 2, "at least 1"),
        (["rover", p, "--k", "2", "--unordered", "--out", o], 2, "--unordered needs"),
        (["rover", p, "--quality", "1", "--time-limit", "-1", "--out", o], 2, "positive"),
        (["rover", str(tmp_path / "none.pddl"), "--k", "1", "--out", o], 2, "not found"),
        (["rover", str(tmp_path / "bad.pddl"), "--k", "1", "--out", o], 2, "bad.pddl"),
        (["rover", p, "--k", "1", "--public-goal", "(at l9)", "--out", o], 2, "(at l9)"),
        ([p, p, "--k", "1", "--out", o], 2, "domain"),
        (["rover", p, "--k", "1", "--task", "START", "--out", o], 2, "invalid task"),
        # records of a task twice: a dataset its readers refuse
        ([str(tmp_path / "dom.pddl"), p, "--k", "1", "--task", "A", "--task", "A", "--out",
          o], 2, "--task: 'A' is given twice"),
        (["rover", str(tmp_path / "stuck.pddl"), "--quality", "1", "--out", o], 1,
         "unsolvable"),
    ]
    for args, code, text in cases:
        r = run("candidates", *args)
        assert r.returncode == code, (args, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:"), (args, r.stderr)
        assert text in lines[0], (args, lines[0])
        assert "Traceback" not in r.stderr
    assert not Path(o).exists()


def test_a_killed_driver_takes_its_search_with_it():
    # K*'s driver runs the search as its own child: at the time limit both must end (the
    # search ran on orphaned before, for minutes)
    import sys
    import time

    from explicable.search.kstar import run_process_group

    code = ("import subprocess, sys, time\n"
            "p = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'])\n"
            "print(p.pid, flush=True)\n"
            "time.sleep(60)\n")
    t0 = time.perf_counter()
    rc, out, _ = run_process_group([sys.executable, "-c", code], Path("."), 2.0)
    assert rc is None and time.perf_counter() - t0 < 30
    child = int(out.split()[0])
    time.sleep(0.2)
    stat = Path(f"/proc/{child}/stat")
    # gone, or a zombie that nobody reaps (a container's first process may not)
    assert not stat.exists() or stat.read_text().split(")")[-1].split()[0] == "Z"
