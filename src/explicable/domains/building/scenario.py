"""Building scenarios: floors of offices along a corridor, stairs and a lift, parcels to
deliver and rooms to check.

:data:`FLOORS` floors of :data:`ROOMS_PER_FLOOR` places each (``f<floor>r<x>``, a corridor
from ``x = 0`` to the last). The stairs join the places at one random ``x`` of each two
neighbouring floors; the lift stands at another ``x`` and goes between any two floors.
Climbing costs :data:`CLIMB_COST` in the robot's model and 1 in the human's. The public
goal: :data:`PUBLIC_DELIVERIES` parcel brought to another place (``DELIVER``) and
:data:`PUBLIC_CHECKS` room checked (``CHECK``); each hidden errand is, with equal chance,
one more parcel or one more room to check. Rooms with a smoke alarm can be checked; one
more has an alarm than the goals name (:data:`DISTRACTORS`).
"""

from __future__ import annotations

import random
from pathlib import Path

from explicable.domains.errands import Scenario
from explicable.errors import InputError

DOMAIN_FILE = Path(__file__).with_name("domain.pddl")
HUMAN_DOMAIN_FILE = Path(__file__).with_name("human_domain.pddl")
PDDL_NAME = "building"
COSTS = True
#: the cost of a flight of stairs in the robot's model (domain.pddl)
CLIMB_COST = 5

TASKS = ("DELIVER", "CHECK")
TASK_OF = {"parcel-at": "DELIVER", "checked": "CHECK"}

FLOORS = 3
ROOMS_PER_FLOOR = 3
PUBLIC_DELIVERIES = 1
PUBLIC_CHECKS = 1
MAX_HIDDEN = 6
#: rooms with an alarm that no goal asks to check
DISTRACTORS = 1


def place(floor: int, x: int) -> str:
    return f"f{floor}r{x}"


def generate_scenario(rng: random.Random, hidden: int) -> Scenario:
    """A random building scenario with ``hidden`` hidden errands (module docstring)."""
    if not 0 <= hidden <= MAX_HIDDEN:
        raise InputError(f"building: hidden errands must be in 0..{MAX_HIDDEN}, not {hidden}")
    places = [place(f, x) for f in range(FLOORS) for x in range(ROOMS_PER_FLOOR)]
    stairs_x, lift_x = rng.sample(range(ROOMS_PER_FLOOR), 2)
    static = []
    for f in range(FLOORS):
        for x in range(ROOMS_PER_FLOOR - 1):
            a, b = place(f, x), place(f, x + 1)
            static += [f"(hall {a} {b})", f"(hall {b} {a})"]
        if f + 1 < FLOORS:
            a, b = place(f, stairs_x), place(f + 1, stairs_x)
            static += [f"(stairs {a} {b})", f"(stairs {b} {a})"]
        for g in range(FLOORS):
            if g != f:
                static.append(f"(lift {place(f, lift_x)} {place(g, lift_x)})")
    kinds = ["deliver"] * PUBLIC_DELIVERIES + ["check"] * PUBLIC_CHECKS
    kinds += [rng.choice(("deliver", "check")) for _ in range(hidden)]
    init = [f"(at {rng.choice(places)})"]
    parcels: list[str] = []
    goals = []
    alarms = rng.sample(places, kinds.count("check") + DISTRACTORS)
    static += [f"(alarm {a})" for a in alarms]
    to_check = iter(alarms)
    for kind in kinds:
        if kind == "deliver":
            p = f"parcel{len(parcels) + 1}"
            parcels.append(p)
            start, dest = _far_apart(rng, places)
            init.append(f"(parcel-at {p} {start})")
            goals.append(f"(parcel-at {p} {dest})")
        else:
            goals.append(f"(checked {next(to_check)})")
    n_public = PUBLIC_DELIVERIES + PUBLIC_CHECKS
    layout = {place(f, x): (float(x), float(FLOORS - 1 - f)) for f in range(FLOORS)
              for x in range(ROOMS_PER_FLOOR)}
    layout["stairs"] = (float(stairs_x), -1.0)
    layout["lift"] = (float(lift_x), -1.0)
    return Scenario("building", {"place": tuple(places), "parcel": tuple(parcels)},
                    tuple(init), tuple(static), tuple(goals[:n_public]),
                    tuple(goals[n_public:]), layout)


def _far_apart(rng: random.Random, places: list[str]) -> tuple[str, str]:
    """Two places, on different floors two times in three."""
    while True:
        a, b = rng.sample(places, 2)
        if a[:2] != b[:2] or rng.random() < 1 / 3:
            return a, b
