"""``explicable plan`` and ``explicable validate`` through the console script: outputs,
exit codes, and one ``error:`` line (never a traceback) for bad input."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem, write

EXE = str(Path(sys.executable).with_name("explicable"))
TOWER = "(exists (?a ?b ?c - block) (and (on ?a ?b) (on ?b ?c)))"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=120)


def one_error_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ") and "Traceback" not in proc.stderr
    return lines[0]


@pytest.fixture()
def rover(tmp_path):
    return write(tmp_path, "domain.pddl", ROVER_DOMAIN), write(tmp_path, "p.pddl",
                                                              rover_problem(4, hidden=2))


@pytest.mark.parametrize("planner", ["ff", "opt", "astar"])
def test_plan_json_and_plan_file_validate(tmp_path, planner):
    dom = write(tmp_path, "d.pddl", COSTS_DOMAIN)
    prob = write(tmp_path, "p.pddl", costs_problem(TOWER))
    proc = run("plan", str(dom), str(prob), "--planner", planner, "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["planner"] == planner and out["length"] == len(out["plan"])
    if planner != "ff":
        assert out["cost"] == 4  # the cost-optimal plan of spec 3.3's example
    plan_file = tmp_path / "plan.txt"
    assert run("plan", str(dom), str(prob), "--planner", planner, "--out",
               str(plan_file)).returncode == 0
    assert plan_file.read_text().splitlines()[-1].startswith("; cost = ")
    check = run("validate", str(dom), str(prob), str(plan_file), "--json")
    assert check.returncode == 0
    assert json.loads(check.stdout) == {"valid": True, "cost": out["cost"],
                                        "failed_step": None, "reason": None}


def test_validate_names_first_failing_step(tmp_path, rover):
    dom, prob = rover
    text = prob.read_text()
    start = text.split("(at ")[1].split(")")[0]
    plan = write(tmp_path, "bad.plan", f"; a comment\n(observe {start})\n(unload {start})\n")
    proc = run("validate", str(dom), str(prob), str(plan), "--json")
    assert proc.returncode == 1
    out = json.loads(proc.stdout)
    assert out["valid"] is False and out["failed_step"] == 2
    assert "precondition" in out["reason"] and "(unload" in out["reason"]
    human = run("validate", str(dom), str(prob), str(plan))
    assert human.returncode == 1 and f"{plan}:3: step 2" in human.stdout
    short = write(tmp_path, "short.plan", f"(observe {start})\n")
    proc = run("validate", str(dom), str(prob), str(short), "--json")
    assert proc.returncode == 1 and json.loads(proc.stdout)["failed_step"] is None
    assert "goal" in json.loads(proc.stdout)["reason"]


def test_unsolvable_is_exit_1(tmp_path):
    dom = write(tmp_path, "d.pddl", ROVER_DOMAIN)
    prob = write(tmp_path, "p.pddl", rover_problem(5).replace("(resource-at", "(visited"))
    for planner in ("ff", "astar", "opt"):
        proc = run("plan", str(dom), str(prob), "--planner", planner)
        assert proc.returncode == 1
        assert "unsolvable" in one_error_line(proc)


BAD_DOMAINS = {
    "unbalanced": ("(define (domain d) (:predicates (p))", "cannot parse domain"),
    "requirement": ("(define (domain d) (:requirements :timed-initial-literals) "
                    "(:predicates (p)))", "unsupported requirement :timed-initial-literals"),
    "fluents": ("(define (domain d) (:requirements :fluents) (:predicates (p)))",
                "numeric fluents are not supported"),
    "numeric": ("""(define (domain d) (:requirements :strips) (:functions (fuel))
       (:predicates (p) (q)) (:action a :parameters () :precondition (> (fuel) 0)
       :effect (p)))""", "numeric fluents are not supported"),
}


@pytest.mark.parametrize("case", sorted(BAD_DOMAINS))
def test_bad_pddl_is_one_error_line(tmp_path, case):
    text, expected = BAD_DOMAINS[case]
    dom = write(tmp_path, "d.pddl", text)
    prob = write(tmp_path, "p.pddl", "(define (problem p) (:domain d) (:init) (:goal (p)))")
    proc = run("plan", str(dom), str(prob))
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert expected in line and str(dom) in line


def test_bad_plans_and_files(tmp_path, rover):
    dom, prob = rover
    cases = {
        "unknown.plan": ("(fly l1 l2)\n", "unknown action 'fly'"),
        "garbage.plan": ("navigate l1 l2\n", "garbage.plan:1: not a ground action"),
    }
    for name, (text, expected) in cases.items():
        plan = write(tmp_path, name, text)
        proc = run("validate", str(dom), str(prob), str(plan))
        if "unknown" in name:  # a well-formed action that does not exist: an invalid plan
            assert proc.returncode == 1 and expected in proc.stdout
        else:
            assert proc.returncode == 2 and expected in one_error_line(proc)
    missing = run("validate", str(dom), str(tmp_path / "nope.pddl"), str(tmp_path / "x"))
    assert missing.returncode == 2 and "not found" in one_error_line(missing)
    flag = run("plan", str(dom), str(prob), "--planner", "magic")
    assert flag.returncode == 2 and one_error_line(flag)
    expd = run("plan", str(dom), str(prob), "--planner", "ff-expd")
    assert expd.returncode == 2 and "--model" in one_error_line(expd)
