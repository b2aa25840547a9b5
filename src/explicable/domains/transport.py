"""Gripper-like and logistics-like transport problems, written for the project.

Two classic shapes of users' domains, for the tests and benchmarks of the model-based human
(:mod:`explicable.datasets.labeller`): a robot with two grippers carrying balls between two rooms, and
packages moved by trucks within cities and by airplanes between the cities' airports. The
domain texts and the seeded problem generators are the project's own (no benchmark file is
copied); every action costs 1. Each generator returns the problem text (the agent's goal:
every ball or package at its destination) and the public goal, a random part of it.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

GRIPPER_DOMAIN = """(define (domain gripper-like)
  (:requirements :strips :typing)
  (:types room ball gripper)
  (:predicates (at-robby ?r - room) (at ?b - ball ?r - room) (free ?g - gripper)
               (carry ?b - ball ?g - gripper))
  (:action move :parameters (?from ?to - room)
    :precondition (at-robby ?from)
    :effect (and (at-robby ?to) (not (at-robby ?from))))
  (:action pick :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (at ?b ?r) (at-robby ?r) (free ?g))
    :effect (and (carry ?b ?g) (not (at ?b ?r)) (not (free ?g))))
  (:action drop :parameters (?b - ball ?r - room ?g - gripper)
    :precondition (and (carry ?b ?g) (at-robby ?r))
    :effect (and (at ?b ?r) (free ?g) (not (carry ?b ?g)))))
"""

LOGISTICS_DOMAIN = """(define (domain logistics-like)
  (:requirements :strips :typing)
  (:types truck airplane - vehicle package vehicle - physobj
          airport location - place city place physobj - object)
  (:predicates (in-city ?loc - place ?c - city) (at ?obj - physobj ?loc - place)
               (in ?p - package ?v - vehicle))
  (:action load-truck :parameters (?p - package ?t - truck ?l - place)
    :precondition (and (at ?t ?l) (at ?p ?l))
    :effect (and (not (at ?p ?l)) (in ?p ?t)))
  (:action load-airplane :parameters (?p - package ?a - airplane ?l - place)
    :precondition (and (at ?p ?l) (at ?a ?l))
    :effect (and (not (at ?p ?l)) (in ?p ?a)))
  (:action unload-truck :parameters (?p - package ?t - truck ?l - place)
    :precondition (and (at ?t ?l) (in ?p ?t))
    :effect (and (not (in ?p ?t)) (at ?p ?l)))
  (:action unload-airplane :parameters (?p - package ?a - airplane ?l - place)
    :precondition (and (in ?p ?a) (at ?a ?l))
    :effect (and (not (in ?p ?a)) (at ?p ?l)))
  (:action drive-truck :parameters (?t - truck ?from ?to - place ?c - city)
    :precondition (and (at ?t ?from) (in-city ?from ?c) (in-city ?to ?c))
    :effect (and (not (at ?t ?from)) (at ?t ?to)))
  (:action fly-airplane :parameters (?a - airplane ?from ?to - airport)
    :precondition (at ?a ?from)
    :effect (and (not (at ?a ?from)) (at ?a ?to))))
"""


@dataclass(frozen=True)
class Generated:
    """A generated problem: its PDDL text (the agent's goal) and the public goal's atoms."""

    problem: str
    public_goal: list[str]
    n_objects: int


def gripper_problem(balls: int, public: int, seed: int = 0) -> Generated:
    """``balls`` balls in room ``rooma`` (the robot there too), the agent's goal all of them
    in ``roomb``, the public goal ``public`` of them chosen with ``seed``."""
    rng = random.Random(f"gripper/{balls}/{public}/{seed}")
    names = [f"ball{i}" for i in range(1, balls + 1)]
    goal = [f"(at {b} roomb)" for b in names]
    shown = sorted(rng.sample(range(balls), min(public, balls)))
    text = f"""(define (problem gripper-{balls}-{seed}) (:domain gripper-like)
  (:objects rooma roomb - room {' '.join(names)} - ball left right - gripper)
  (:init (at-robby rooma) (free left) (free right) {' '.join(f'(at {b} rooma)' for b in names)})
  (:goal (and {' '.join(goal)})))"""
    return Generated(text, [goal[i] for i in shown], balls + 4)


def logistics_problem(packages: int, public: int | None = None, cities: int = 3,
                      locations: int = 3, airplanes: int = 1, seed: int = 0) -> Generated:
    """``cities`` cities of ``locations`` places each (the first an airport), one truck per
    city, ``airplanes`` airplanes, ``packages`` packages at random places with random other
    destinations (``seed``); the public goal ``public`` of them (default all)."""
    rng = random.Random(f"logistics/{packages}/{cities}/{locations}/{airplanes}/{seed}")
    places = [[f"c{c}-{'ap' if i == 0 else f'l{i}'}" for i in range(locations)]
              for c in range(cities)]
    flat = [p for city in places for p in city]
    objects = [f"city{c}" for c in range(cities)]
    init = []
    for c, city in enumerate(places):
        init += [f"(in-city {p} city{c})" for p in city]
        init.append(f"(at truck{c} {rng.choice(city)})")
    for a in range(airplanes):
        init.append(f"(at plane{a} {rng.choice(places)[0]})")
    goal = []
    for p in range(packages):
        start, dest = rng.sample(flat, 2)
        init.append(f"(at pkg{p} {start})")
        goal.append(f"(at pkg{p} {dest})")
    shown = sorted(rng.sample(range(packages), packages if public is None
                              else min(public, packages)))
    airports = " ".join(city[0] for city in places)
    others = " ".join(p for city in places for p in city[1:])
    text = f"""(define (problem logistics-{packages}-{seed}) (:domain logistics-like)
  (:objects {' '.join(objects)} - city {airports} - airport {others} - location
            {' '.join(f'truck{c}' for c in range(cities))} - truck
            {' '.join(f'plane{a}' for a in range(airplanes))} - airplane
            {' '.join(f'pkg{p}' for p in range(packages))} - package)
  (:init {' '.join(init)})
  (:goal (and {' '.join(goal)})))"""
    n = cities + len(flat) + cities + airplanes + packages
    return Generated(text, [goal[i] for i in shown], n)
