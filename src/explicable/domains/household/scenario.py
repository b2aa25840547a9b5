"""Household scenarios: a random floor plan of rooms, items to deliver, rooms to wipe.

The robot carries items in a basket (any number), so each errand depends on the others
only through the robot's position: the exact tables of one errand stay small however many
hidden errands there are.

The house is a 3 x 2 block of six of the :data:`ROOMS` (shuffled over the slots) joined by a
random connected set of doors (:func:`explicable.domains.errands.grid_links`). The public
goal: :data:`PUBLIC_DELIVERIES` items brought to other rooms (``DELIVER``) and
:data:`PUBLIC_CLEANS` room wiped (``CLEAN``). Each hidden errand is, with equal chance,
one more delivery (another item) or one more room to wipe. One more room than the goals
name is dirty (:data:`DISTRACTORS`): wiping it serves no errand.
"""

from __future__ import annotations

import random
from pathlib import Path

from explicable.domains.errands import Scenario, grid_links
from explicable.errors import InputError

DOMAIN_FILE = Path(__file__).with_name("domain.pddl")
#: the human's view: the same actions and unit costs (what they lack is the hidden goal)
HUMAN_DOMAIN_FILE = DOMAIN_FILE
PDDL_NAME = "household"
COSTS = False

TASKS = ("DELIVER", "CLEAN")
TASK_OF = {"obj-at": "DELIVER", "clean": "CLEAN"}

ROOMS = ("kitchen", "living", "hall", "bath", "bedroom", "study", "garage", "pantry",
         "laundry")
ITEMS = ("cup", "book", "towel", "keys", "plant", "remote", "shoes", "basket", "lamp",
         "pillow")
WIDTH, HEIGHT = 3, 2
PUBLIC_DELIVERIES = 1
PUBLIC_CLEANS = 1
#: dirty rooms that no goal asks to wipe
DISTRACTORS = 1
#: the most hidden errands a scenario can have (items and rooms left for them)
MAX_HIDDEN = 6


def generate_scenario(rng: random.Random, hidden: int) -> Scenario:
    """A random household scenario with ``hidden`` hidden errands (module docstring)."""
    if not 0 <= hidden <= MAX_HIDDEN:
        raise InputError(f"household: hidden errands must be in 0..{MAX_HIDDEN}, not {hidden}")
    rooms = list(ROOMS)
    rng.shuffle(rooms)
    rooms = rooms[:WIDTH * HEIGHT]
    rng.shuffle(rooms)
    slot = {(i % WIDTH, i // WIDTH): r for i, r in enumerate(rooms)}
    doors = []
    for a, b in grid_links(WIDTH, HEIGHT, rng, extra=0.25):
        doors += [f"(door {slot[a]} {slot[b]})", f"(door {slot[b]} {slot[a]})"]
    kinds = ["deliver"] * PUBLIC_DELIVERIES + ["clean"] * PUBLIC_CLEANS
    hidden_kinds = [rng.choice(("deliver", "clean")) for _ in range(hidden)]
    n_items = kinds.count("deliver") + hidden_kinds.count("deliver")
    items = rng.sample(ITEMS, n_items)
    robot = rng.choice(rooms)
    init = [f"(robot-at {robot})"]
    goals: list[str] = []
    it = iter(items)
    n_clean = kinds.count("clean") + hidden_kinds.count("clean")
    dirty = rng.sample(rooms, min(len(rooms), n_clean + DISTRACTORS))
    init += [f"(dirty {r})" for r in dirty]
    to_clean = iter(dirty)
    for kind in kinds + hidden_kinds:
        if kind == "deliver":
            item = next(it)
            start, dest = rng.sample(rooms, 2)
            init.append(f"(obj-at {item} {start})")
            goals.append(f"(obj-at {item} {dest})")
        else:
            goals.append(f"(clean {next(to_clean)})")
    n_public = len(kinds)
    layout = {r: (float(x), float(y)) for (x, y), r in slot.items()}
    return Scenario("household", {"room": tuple(rooms), "item": tuple(items)}, tuple(init),
                    tuple(doors), tuple(goals[:n_public]), tuple(goals[n_public:]), layout)
