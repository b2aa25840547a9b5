"""The README's walk-through on a user's own PDDL domain, end to end through the command line:
label plans with the model-based labeller, train, score, select, and synthesize with
FF-EXPD for a goal with a private part (spec 3.4 and 6).

The domain is a courier on a 3 x 3 grid (unit costs) that delivers a package; the private
goal is a visit of one more cell, which the human does not know about.
"""

from __future__ import annotations

import json
import random
import subprocess
import sys
from pathlib import Path

from explicable.labels.records import Record, write_dataset
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import ff

EXE = str(Path(sys.executable).with_name("explicable"))

DOMAIN = """(define (domain courier)
  (:requirements :strips :typing)
  (:types cell pkg)
  (:predicates (at ?c - cell) (adj ?a ?b - cell) (pkg-at ?p - pkg ?c - cell)
               (holding ?p - pkg) (free) (visited ?c - cell))
  (:action move :parameters (?a ?b - cell)
    :precondition (and (at ?a) (adj ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (visited ?b)))
  (:action pick :parameters (?p - pkg ?c - cell)
    :precondition (and (at ?c) (pkg-at ?p ?c) (free))
    :effect (and (not (pkg-at ?p ?c)) (holding ?p) (not (free))))
  (:action drop :parameters (?p - pkg ?c - cell)
    :precondition (and (at ?c) (holding ?p))
    :effect (and (not (holding ?p)) (pkg-at ?p ?c) (free))))
"""


def problem(start: int, pkg: int, dest: int, secret: int | None) -> tuple[str, list[str]]:
    """A 3 x 3 problem's text (goal: the delivery, and the secret visit if any) and the
    public goal's atoms."""
    adj = []
    for c in range(9):
        x, y = c % 3, c // 3
        for d in (c + 1 if x < 2 else None, c + 3 if y < 2 else None):
            if d is not None:
                adj += [f"(adj c{c} c{d})", f"(adj c{d} c{c})"]
    public = [f"(pkg-at p1 c{dest})"]
    goal = public + ([f"(visited c{secret})"] if secret is not None else [])
    text = f"""(define (problem courier-{start}-{pkg}-{dest}) (:domain courier)
  (:objects {' '.join(f'c{i}' for i in range(9))} - cell p1 - pkg)
  (:init (at c{start}) (pkg-at p1 c{pkg}) (free) {' '.join(adj)})
  (:goal (and {' '.join(goal)})))"""
    return text, public


def run(*args: str, ok: bool = True) -> subprocess.CompletedProcess:
    proc = subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300)
    if ok:
        assert proc.returncode == 0, proc.stderr
    return proc


def test_walk_through_on_a_users_domain(tmp_path):
    (tmp_path / "courier.pddl").write_text(DOMAIN)
    rng = random.Random(4)
    records = []
    for i in range(60):
        start, pkg, dest, secret = rng.sample(range(9), 4)
        text, public = problem(start, pkg, dest, secret)
        task = ground_texts(DOMAIN, text)
        plan = ff.solve(task).names  # plans for G' (the secret visit too)
        records.append(Record(id=f"c{i}", domain="courier.pddl", plan=plan,
                              tasks=["DELIVER"], problem=text, public_goal=public))
    write_dataset(tmp_path / "plans.jsonl", records)

    # label with the model-based human (the same domain, unit costs), train, score, select
    run("label", "model", str(tmp_path / "plans.jsonl"), "--human-domain",
        str(tmp_path / "courier.pddl"), "--task", "DELIVER",
        "--out", str(tmp_path / "labelled.jsonl"))
    lines = (tmp_path / "labelled.jsonl").read_text().splitlines()
    assert len(lines) == 60 and all("labels" in json.loads(x) for x in lines)
    run("train", str(tmp_path / "labelled.jsonl"), "--out", str(tmp_path / "my.model"))
    scored = run("score", str(tmp_path / "my.model"), str(tmp_path / "labelled.jsonl"))
    assert scored.stdout.strip()
    selected = run("select", str(tmp_path / "my.model"), str(tmp_path / "labelled.jsonl"),
                   "--by", "theta")
    assert selected.stdout.strip()

    # synthesize for a new problem with a private goal: the plan reaches G' and is valid
    text, public = problem(0, 2, 6, 8)
    (tmp_path / "p.pddl").write_text(text)
    args = ["plan", str(tmp_path / "courier.pddl"), str(tmp_path / "p.pddl"), "--planner",
            "ff-expd", "--model", str(tmp_path / "my.model"), "--json"]
    for atom in public:
        args += ["--public-goal", atom]
    out = json.loads(run(*args).stdout)
    task = ground_texts(DOMAIN, text)
    check = validate(task, out["plan"])
    assert check.valid, check.reason
    assert out["length"] >= 8  # pick at c2, drop at c6, and the visit of c8
    # E3's setting: the optimal plans' graph exists on the user's domain too, and its cost
    # is Fast Downward's optimal cost
    from explicable.search import fast_downward

    e3 = json.loads(run(*args, "--policies", "2", "--detours", "--improve",
                        "--optimal").stdout)
    assert validate(task, e3["plan"]).valid
    assert e3["optimal"] is not None and e3["optimal"]["plans"] >= 1
    assert e3["optimal"]["cost"] == fast_downward.solve(DOMAIN, text).cost


def test_split_cost_applies_to_a_users_unit_cost_domain():
    """FF-EXPD's split h_cost finds the transport variable of another domain (the courier's
    position, whose moves mark cells visited) and its exact h*_G matches the in-process
    optimal search for the public goal."""
    from explicable.features import featurizer_for
    from explicable.search import astar
    from explicable.synthesis import estimate

    text, public = problem(0, 2, 6, 8)
    task = ground_texts(DOMAIN, text)
    goal = task.goal_from_atoms(public)
    est = estimate.PublicDistance.create(task, goal, featurizer_for(task, goal).cache)
    assert est is not None and est.private is not None and len(est.private) == 1
    pub = task.replace(goal=goal)
    state = task.init
    for op in ff.solve(task).plan:
        assert est.hstar(state) == astar.distance(pub, state, unit=True)
        state = task.apply(state, op)
