"""Conditional effects end to end: grounding, simulation, validation, FF with
relaxed conditional effects, A*, Fast Downward, features and FF-EXPD, on a small lift
domain whose ``stop`` action boards and drops every passenger at the floor (``forall`` +
``when``, as in miconic-simpleadl)."""

from __future__ import annotations

import random

import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.labeller import ModelBasedLabeller
from explicable.features import extract_sequence
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import Relaxation
from explicable.labels.records import Record
from explicable.model.ground import ground_texts
from explicable.model.simulate import trajectory, validate
from explicable.search import astar, fast_downward, ff
from explicable.synthesis import ff_expd

LIFT_DOMAIN = """
(define (domain lift)
  (:requirements :strips :typing :conditional-effects :negative-preconditions)
  (:types floor person)
  (:predicates (lift-at ?f - floor) (above ?a ?b - floor) (origin ?p - person ?f - floor)
               (dest ?p - person ?f - floor) (boarded ?p - person) (served ?p - person))
  (:action up :parameters (?a ?b - floor) :precondition (and (lift-at ?a) (above ?b ?a))
    :effect (and (lift-at ?b) (not (lift-at ?a))))
  (:action down :parameters (?a ?b - floor) :precondition (and (lift-at ?a) (above ?a ?b))
    :effect (and (lift-at ?b) (not (lift-at ?a))))
  (:action stop :parameters (?f - floor) :precondition (lift-at ?f)
    :effect (and
      (forall (?p - person) (when (and (origin ?p ?f) (not (served ?p))) (boarded ?p)))
      (forall (?p - person) (when (and (boarded ?p) (dest ?p ?f))
                                  (and (served ?p) (not (boarded ?p))))))))
"""


def lift_problem(trips: list[tuple[int, int]], floors: int = 3, start: int = 0) -> str:
    fl = [f"f{i}" for i in range(floors)]
    people = [f"p{i}" for i in range(len(trips))]
    above = [f"(above {fl[j]} {fl[i]})" for i in range(floors) for j in range(i + 1, floors)]
    init = [f"(lift-at {fl[start]})", *above]
    for p, (o, d) in zip(people, trips, strict=True):
        init += [f"(origin {p} {fl[o]})", f"(dest {p} {fl[d]})"]
    goal = " ".join(f"(served {p})" for p in people)
    return (f"(define (problem l) (:domain lift) (:objects {' '.join(fl)} - floor "
            f"{' '.join(people)} - person) (:init {' '.join(init)}) (:goal (and {goal})))")


TRIPS = [(1, 2), (2, 0)]
# from f0: up f1, stop (p0 boards), up f2, stop (p0 served, p1 boards), down f0, stop
PLAN = ["(up f0 f1)", "(stop f1)", "(up f1 f2)", "(stop f2)", "(down f2 f0)", "(stop f0)"]


def test_grounding_and_simulation():
    task = ground_texts(LIFT_DOMAIN, lift_problem(TRIPS))
    stop = task.operator("(stop f2)")
    assert stop.effects  # conditional effects are kept
    states = trajectory(task, PLAN)
    atoms = [set(task.atoms(s)) for s in states]
    assert "(boarded p0)" in atoms[2] and "(boarded p1)" not in atoms[2]
    assert {"(served p0)", "(boarded p1)"} <= atoms[4] and "(boarded p0)" not in atoms[4]
    assert "(served p1)" in atoms[6]
    check = validate(task, PLAN)
    assert check.valid and check.cost == 6
    # stopping at f1 first and then at f0 serves nobody
    assert not validate(task, ["(stop f0)", "(up f0 f1)", "(stop f1)"]).valid


def test_relaxed_conditional_effects():
    task = ground_texts(LIFT_DOMAIN, lift_problem(TRIPS))
    rel = Relaxation(task)
    h, ops = rel.relaxed_plan(task.init)
    # relaxed: up f1 / up f2 (from f0, both reachable), stop f1, stop f2, stop f0: every
    # stop counted once although two of its conditional effects are used
    assert len(ops) == len({op.name for op in ops}) == h
    assert h == 5
    assert rel.hmax(task.init) == 3  # up f1, stop f1 (boarded p0), stop f2 (served p0)
    layers = RelaxedLayers(task, task.goal).explore(task.init)
    assert layers.plan is not None and len(layers.plan) == 5


@pytest.mark.parametrize("seed", range(4))
def test_planners_agree_with_fast_downward(seed):
    rng = random.Random(seed)
    trips = [tuple(rng.sample(range(4), 2)) for _ in range(rng.randint(1, 3))]
    problem = lift_problem(trips, floors=4, start=rng.randrange(4))
    task = ground_texts(LIFT_DOMAIN, problem)
    fd = fast_downward.solve(LIFT_DOMAIN, problem, time_limit=60)
    opt = astar.solve(task)
    assert opt.cost == fd.cost and validate(task, fd.plan).cost == fd.cost
    res = ff.solve(task)
    check = validate(task, res.names)
    assert check.valid and res.cost >= opt.cost
    lama = fast_downward.solve(LIFT_DOMAIN, problem, search=fast_downward.LAMA_FIRST)
    assert validate(task, lama.plan).valid


def test_features_and_ff_expd(tmp_path):
    domain = tmp_path / "lift.pddl"
    domain.write_text(LIFT_DOMAIN)
    rng = random.Random(3)
    records = []
    for i in range(12):
        trips = [tuple(rng.sample(range(3), 2)) for _ in range(2)]
        problem = lift_problem(trips, start=rng.randrange(3))
        plan = ff.solve(ground_texts(LIFT_DOMAIN, problem)).names
        labels = ModelBasedLabeller(LIFT_DOMAIN, problem, "SERVE").label(plan)
        records.append(Record(id=f"r{i}", domain=str(domain), plan=plan, tasks=["SERVE"],
                              problem=problem, labels=labels))
    items = extract_sequence(records[0], task=ground_texts(LIFT_DOMAIN, records[0].problem))
    assert len(items) == len(records[0].plan) + 1
    model = LabelModel(cv=False, seed=0)
    model.fit(records)
    problem = lift_problem(TRIPS)
    task = ground_texts(LIFT_DOMAIN, problem)
    res = ff_expd.solve(task, model, None, ff_expd.THETA_ONLY)
    assert validate(task, res.names).valid
