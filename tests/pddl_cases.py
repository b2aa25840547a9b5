"""Small PDDL tasks and a random rover problem writer shared by the planning-core tests."""

from __future__ import annotations

import random
from pathlib import Path

from explicable.domains import BUILTIN

ROVER_DOMAIN = BUILTIN["rover"].read_text()


def rover_problem(seed: int, hidden: int = 3, w: int = 4, h: int = 4) -> str:
    """A random rover problem for the agent's goal G' (spec 3.1), written independently of
    the project's generator so that tests cross-check it."""
    rng = random.Random(seed)
    cells = [(x, y) for y in range(h) for x in range(w)]
    n_st, n_ob = rng.randint(1, 3), rng.randint(1, 3)
    n_re = max(rng.randint(1, 3), n_st)
    picks = rng.sample(cells, 1 + n_re + n_st + n_ob + hidden)
    name = lambda c: f"l{c[1] * w + c[0]}"  # noqa: E731
    rover, rest = picks[0], picks[1:]
    re_, rest = rest[:n_re], rest[n_re:]
    st, rest = rest[:n_st], rest[n_st:]
    ob, hg = rest[:n_ob], rest[n_ob:]
    adj = [f"(adj {name((x, y))} {name((x + dx, y + dy))})" for (x, y) in cells
           for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)) if 0 <= x + dx < w and 0 <= y + dy < h]
    init = [f"(at {name(rover)})"] + adj + [f"(resource-at {name(c)})" for c in re_] + \
        [f"(storage-empty {name(c)})" for c in st]
    goal = [f"(stored {name(c)})" for c in st] + [f"(observed {name(c)})" for c in ob] + \
        [f"(visited {name(c)})" for c in hg]
    objs = " ".join(name(c) for c in cells)
    return (f"(define (problem rover-{seed}) (:domain rover) (:objects {objs} - cell)\n"
            f"  (:init {' '.join(init)})\n  (:goal (and {' '.join(goal)})))\n")


COSTS_DOMAIN = """
(define (domain costs)
  (:requirements :strips :typing :negative-preconditions :equality :action-costs)
  (:types block)
  (:predicates (clear ?b - block) (on ?a ?b - block) (ontable ?b - block) (holding ?b - block)
               (handempty) (heavy ?b - block))
  (:functions (total-cost) - number (lift-cost ?b - block) - number)
  (:action pick-up :parameters (?b - block)
    :precondition (and (clear ?b) (ontable ?b) (handempty))
    :effect (and (holding ?b) (not (clear ?b)) (not (ontable ?b)) (not (handempty))
                 (increase (total-cost) (lift-cost ?b))))
  (:action put-down :parameters (?b - block)
    :precondition (holding ?b)
    :effect (and (ontable ?b) (clear ?b) (handempty) (not (holding ?b))
                 (increase (total-cost) 1)))
  (:action stack :parameters (?a ?b - block)
    :precondition (and (holding ?a) (clear ?b) (not (= ?a ?b)))
    :effect (and (on ?a ?b) (clear ?a) (handempty) (not (holding ?a)) (not (clear ?b))
                 (increase (total-cost) 1)))
  (:action unstack :parameters (?a ?b - block)
    :precondition (and (on ?a ?b) (clear ?a) (handempty))
    :effect (and (holding ?a) (clear ?b) (not (on ?a ?b)) (not (clear ?a)) (not (handempty))
                 (increase (total-cost) (lift-cost ?a)))))
"""


def costs_problem(goal: str, heavy_cost: int = 5) -> str:
    """H alone (heavy), L1 on L2 (light); ``goal`` is the goal formula."""
    return f"""
(define (problem p) (:domain costs)
  (:objects h l1 l2 - block)
  (:init (ontable h) (clear h) (ontable l2) (on l1 l2) (clear l1) (handempty)
         (= (lift-cost h) {heavy_cost}) (= (lift-cost l1) 1) (= (lift-cost l2) 1)
         (= (total-cost) 0))
  (:goal {goal})
  (:metric minimize (total-cost)))
"""


def write(tmp: Path, name: str, text: str) -> Path:
    p = tmp / name
    p.write_text(text)
    return p
