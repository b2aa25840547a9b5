"""Same-name operators: the translator splits an ``or``
precondition into one operator a disjunct, all with the action's name. Looking a plan's
step up by name must take the operator applicable in the step's state."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from explicable.model.ground import ground_texts
from explicable.model.simulate import resolve, trajectory, validate
from explicable.search import ff

# crossing needs a bridge or a boat; either can be destroyed first
FERRY_DOMAIN = """
(define (domain ferry)
  (:requirements :strips :disjunctive-preconditions)
  (:predicates (at ?x) (bridge ?x ?y) (boat ?x) (next ?x ?y))
  (:action cross :parameters (?x ?y)
    :precondition (and (at ?x) (next ?x ?y) (or (bridge ?x ?y) (boat ?x)))
    :effect (and (at ?y) (not (at ?x))))
  (:action burn :parameters (?x ?y) :precondition (bridge ?x ?y)
    :effect (not (bridge ?x ?y)))
  (:action sink :parameters (?x) :precondition (boat ?x) :effect (not (boat ?x))))
"""
FERRY_PROBLEM = """
(define (problem f) (:domain ferry) (:objects a b)
  (:init (at a) (next a b) (bridge a b) (boat a))
  (:goal (at b)))
"""
# each plan needs a different one of the two operators called (cross a b)
PLANS = (["(burn a b)", "(cross a b)"], ["(sink a)", "(cross a b)"])
EXE = str(Path(sys.executable).with_name("explicable"))


def test_the_translator_splits_the_action():
    task = ground_texts(FERRY_DOMAIN, FERRY_PROBLEM)
    ops = task.operators_named("(cross a b)")
    assert len(ops) == 2 and ops[0].pre != ops[1].pre
    assert task.operator("(cross a b)") is ops[0]


@pytest.mark.parametrize("plan", PLANS)
def test_plans_by_name_validate_and_resolve_to_applicable_operators(plan):
    task = ground_texts(FERRY_DOMAIN, FERRY_PROBLEM)
    result = validate(task, plan)
    assert result.valid and result.cost == 2
    states = trajectory(task, plan)
    assert "(at b)" in task.atoms(states[-1])
    state = task.init
    for op in resolve(task, plan):
        assert state & op.pre == op.pre
        state = task.apply(state, op)
    assert task.plan_operators(plan) == resolve(task, plan)


def test_ff_plans_by_name_and_inapplicable_steps():
    task = ground_texts(FERRY_DOMAIN, FERRY_PROBLEM)
    assert validate(task, ff.solve(task).names).valid
    result = validate(task, ["(burn a b)", "(sink a)", "(cross a b)"])
    assert not result.valid and result.failed_step == 3


@pytest.mark.parametrize("plan", PLANS)
def test_cli_validate(tmp_path, plan):
    for name, text in (("d.pddl", FERRY_DOMAIN), ("p.pddl", FERRY_PROBLEM),
                       ("plan", "\n".join(plan) + "\n")):
        (tmp_path / name).write_text(text)
    out = subprocess.run([EXE, "validate", "d.pddl", "p.pddl", "plan"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr
