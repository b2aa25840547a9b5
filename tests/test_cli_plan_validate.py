"""``explicable plan`` and ``explicable validate`` through the console script: outputs,
exit codes, and one ``error:`` line (never a traceback) for bad input."""

from __future__ import annotations

import json
import os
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


GRID = """(define (domain g) (:requirements :strips :typing) (:types cell)
  (:predicates (at ?c - cell) (adj ?a ?b - cell))
  (:action go :parameters (?a ?b - cell) :precondition (and (at ?a) (adj ?a ?b))
   :effect (and (at ?b) (not (at ?a)))))"""
GRID_PROBLEM = """(define (problem g1) (:domain g) (:objects a b - cell)
  (:init (at a) (adj a b)) (:goal (at b)))"""


def test_undefined_types_and_the_file_to_blame(tmp_path):
    """A type that is used but never declared is an error naming its file (the translator
    grounded such a parameter over no object: "unsolvable"); the domain given as the
    problem and vice versa, and duplicate objects, name the file at fault."""
    dom = write(tmp_path, "d.pddl", GRID)
    prob = write(tmp_path, "p.pddl", GRID_PROBLEM)
    cases = [
        (write(tmp_path, "d_place.pddl", GRID.replace("(?a ?b - cell) :pre",
                                                      "(?a ?b - place) :pre")), prob,
         "d_place.pddl: undefined type 'place' (parameter ?a of action go)"),
        (dom, write(tmp_path, "p_room.pddl", GRID_PROBLEM.replace("a b - cell", "a b - room")),
         "p_room.pddl: undefined type 'room' (object a)"),
        (prob, dom, "p.pddl: invalid PDDL: Parsing domain"),
        (dom, write(tmp_path, "p_dup.pddl", GRID_PROBLEM.replace("a b - cell", "a b a - cell")),
         "p_dup.pddl: invalid PDDL: Found the following duplicate objects: a"),
    ]
    for d, p, expected in cases:
        proc = run("plan", str(d), str(p))
        assert proc.returncode == 2, proc.stdout
        assert f"error: {tmp_path}/{expected}" in one_error_line(proc)
    assert run("plan", str(dom), str(prob)).returncode == 0


def test_bad_numbers_and_outputs(tmp_path):
    """NaN and infinite limits are refused (an infinite time limit crashed Fast Downward's
    call); a folder as --out is an error, and a pipe or device as --out is written into,
    never replaced by a regular file."""
    dom = write(tmp_path, "d.pddl", GRID)
    prob = write(tmp_path, "p.pddl", GRID_PROBLEM)
    for flags in (["--time-limit", "nan"], ["--planner", "opt", "--time-limit", "inf"]):
        proc = run("plan", str(dom), str(prob), *flags)
        assert proc.returncode == 2
        assert "--time-limit must be a positive number of seconds" in one_error_line(proc)
    # a limit beyond what the wait for Fast Downward takes (an OverflowError traceback)
    proc = run("plan", str(dom), str(prob), "--planner", "opt", "--time-limit", "1e300")
    assert proc.returncode == 0 and proc.stdout.startswith("(go a b)"), proc.stderr
    folder = tmp_path / "out"
    folder.mkdir()
    proc = run("plan", str(dom), str(prob), "--out", str(folder))
    assert proc.returncode == 2
    assert f"{folder}: cannot write: it is a directory" in one_error_line(proc)
    assert list(folder.iterdir()) == [] and sorted(p.name for p in tmp_path.iterdir()) == [
        "d.pddl", "out", "p.pddl"]
    for out in (prob, tmp_path / "out" / ".." / "d.pddl"):  # the plan replaced the input
        proc = run("plan", str(dom), str(prob), "--out", str(out))
        assert proc.returncode == 2 and "cannot write: it is the input file" in one_error_line(
            proc)
    assert prob.read_text() == GRID_PROBLEM and dom.read_text() == GRID
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    reader = os.open(fifo, os.O_RDONLY | os.O_NONBLOCK)
    try:
        proc = run("plan", str(dom), str(prob), "--out", str(fifo))
        assert proc.returncode == 0, proc.stderr
        assert fifo.is_fifo() and os.read(reader, 1 << 16).startswith(b"(go a b)")
    finally:
        os.close(reader)


COST = """(define (domain cd) (:requirements :strips :action-costs) (:predicates (p) (q))
  (:functions (total-cost) - number)
  (:action a :parameters () :precondition (p) :effect (and (q) (increase (total-cost) C))))"""
COST_PROBLEM = """(define (problem cp) (:domain cd) (:init (p) (= (total-cost) 0)) (:goal (q))
  (:metric minimize (total-cost)))"""


def test_costs_of_undefined_functions_and_too_large_for_fast_downward(tmp_path):
    """An action cost of an undeclared function (the translator dropped the action: "the
    task is unsolvable") is an error naming the domain; a cost too large for Fast Downward
    no longer says "check --search" when there is no --search."""
    prob = write(tmp_path, "p.pddl", COST_PROBLEM)
    dom = write(tmp_path, "d.pddl", COST.replace(" C)", " (price))"))
    proc = run("plan", str(dom), str(prob))
    assert proc.returncode == 2
    assert one_error_line(proc) == (f"error: {dom}: undefined function 'price' (the cost of "
                                    "action a)")
    dom = write(tmp_path, "d.pddl", COST.replace(" C)", " 1" + "0" * 30 + ")"))
    assert run("plan", str(dom), str(prob)).returncode == 0
    proc = run("plan", str(dom), str(prob), "--planner", "opt")
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert "Fast Downward failed" in line and "--search" not in line


def test_sigterm_ends_the_command_and_its_fast_downward_search(tmp_path):
    """``kill``, ``timeout`` or a cluster's scheduler send SIGTERM: the command ends with
    one error line and exit code 143, and the Fast Downward search it waits for ends with
    it (before, the search ran on, orphaned)."""
    import contextlib
    import signal
    import time

    from explicable.domains.transport import LOGISTICS_DOMAIN, logistics_problem

    (tmp_path / "d.pddl").write_text(LOGISTICS_DOMAIN)
    (tmp_path / "p.pddl").write_text(logistics_problem(8, seed=1).problem)
    proc = subprocess.Popen([EXE, "plan", str(tmp_path / "d.pddl"), str(tmp_path / "p.pddl"),
                             "--planner", "opt", "--search", "astar(blind())"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    children: list[str] = []
    deadline = time.monotonic() + 60
    while not children and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
        with contextlib.suppress(OSError):
            children = Path(f"/proc/{proc.pid}/task/{proc.pid}/children").read_text().split()
    assert children and proc.poll() is None, "no Fast Downward search started"
    time.sleep(0.5)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(30) == 143
    assert proc.stderr.read() == "error: terminated\n"
    time.sleep(0.2)
    for child in children:  # gone, not running on as an orphan
        status = Path(f"/proc/{child}/status")
        assert not status.exists() or "(zombie)" in status.read_text()
