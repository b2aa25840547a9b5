"""Derived facts whose default value must hold: negated derived
predicates and ``forall``/``imply`` preconditions, which the translator turns into axioms
whose *default* value is the precondition. The relaxation must reach them, so no planner
calls these solvable tasks unsolvable."""

from __future__ import annotations

import pytest

from explicable.heuristics.index import negated_axioms
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import Relaxation
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import astar, fast_downward, ff

# A vault opens only when no alarm is armed (a negated derived predicate) and, for every
# door, a locked door implies we hold its key (forall + imply).
VAULT_DOMAIN = """
(define (domain vault)
  (:requirements :strips :typing :negative-preconditions :derived-predicates
                 :universal-preconditions :disjunctive-preconditions)
  (:types alarm door)
  (:predicates (armed ?a - alarm) (locked ?d - door) (have-key ?d - door) (open-vault)
               (alarm-on))
  (:derived (alarm-on) (exists (?a - alarm) (armed ?a)))
  (:action disarm :parameters (?a - alarm) :precondition (armed ?a)
    :effect (not (armed ?a)))
  (:action take-key :parameters (?d - door) :precondition (locked ?d)
    :effect (have-key ?d))
  (:action open :parameters ()
    :precondition (and (not (alarm-on)) (forall (?d - door) (imply (locked ?d) (have-key ?d))))
    :effect (open-vault)))
"""


def vault_problem(alarms: int, doors: int) -> str:
    objs = " ".join(f"a{i}" for i in range(alarms)) + " - alarm " + \
        " ".join(f"d{i}" for i in range(doors)) + " - door"
    init = " ".join(f"(armed a{i})" for i in range(alarms)) + " " + \
        " ".join(f"(locked d{i})" for i in range(doors))
    return (f"(define (problem v) (:domain vault) (:objects {objs}) (:init {init}) "
            "(:goal (open-vault)))")


def test_the_translation_has_default_value_preconditions():
    task = ground_texts(VAULT_DOMAIN, vault_problem(2, 2))
    opener = next(op for op in task.operators if op.schema == "open")
    # the opener needs derived facts at their default value
    assert opener.pre & task.derived_defaults
    assert opener.pre & task.derived_defaults & ~task.init  # ... which do not hold yet


@pytest.mark.parametrize("alarms,doors", [(1, 1), (2, 3), (3, 0), (0, 2)])
def test_heuristics_are_finite_and_admissible(alarms, doors):
    task = ground_texts(VAULT_DOMAIN, vault_problem(alarms, doors))
    optimum = alarms + doors + 1  # disarm each alarm, take each key, open
    rel = Relaxation(task)
    # the negated axioms are exact here (no cycles), so h^max and h^FF see every step
    assert rel.hmax(task.init) == (2 if alarms or doors else 1)
    rp = rel.relaxed_plan(task.init)
    assert rp is not None and rp[0] == optimum  # the relaxed plan is the real one
    layers = RelaxedLayers(task, task.goal).explore(task.init)
    assert layers.plan is not None and len(layers.plan) == optimum
    for solver in (ff.solve, astar.solve):
        res = solver(task)
        assert res.solvable and res.cost == optimum
        assert validate(task, res.plan).valid
    fd = fast_downward.solve(VAULT_DOMAIN, vault_problem(alarms, doors))
    assert fd.cost == optimum


def test_cyclic_negation_is_reached_in_every_state():
    # reachability through a recursive derived predicate: the negation would be cyclic
    domain = """
(define (domain graph)
  (:requirements :strips :derived-predicates :negative-preconditions)
  (:predicates (edge ?a ?b) (reach ?a) (start ?a) (cut ?a ?b) (done) (bad ?a))
  (:derived (reach ?b) (start ?b))
  (:derived (reach ?b) (exists (?a) (and (reach ?a) (edge ?a ?b))))
  (:action cut :parameters (?a ?b) :precondition (edge ?a ?b)
    :effect (not (edge ?a ?b)))
  (:action finish :parameters (?x) :precondition (and (bad ?x) (not (reach ?x)))
    :effect (done)))"""
    problem = """(define (problem p) (:domain graph) (:objects n1 n2 n3)
  (:init (start n1) (edge n1 n2) (edge n2 n3) (bad n3)) (:goal (done)))"""
    task = ground_texts(domain, problem)
    rules, always = negated_axioms(task)
    assert always  # (not (reach n3)) is approximated: reached in every state
    res = ff.solve(task)
    assert res.solvable and validate(task, res.plan).valid and res.cost == 2
    assert astar.solve(task).cost == 2
