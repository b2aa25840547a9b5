"""Warehouse scenarios: a floor grid of bays, carriers, outgoing and incoming packages.

The floor is a :data:`WIDTH` x :data:`HEIGHT` grid of bays ``b<x><y>`` joined by a random
connected set of lanes; the left column's bays are loading docks. :data:`CARRIERS`
carriers start at random bays. The public goal: :data:`PUBLIC_SHIP` outgoing package
(waiting at a shelf bay) shipped at any dock (``SHIP``) and :data:`PUBLIC_STOW` incoming
package (waiting at a dock) stowed on its shelf bay (``STOW``). Each hidden order is, with
equal chance, one more package to ship or to stow.

A carrier's trailer takes any number of packages, so the orders are independent of each
other except through the carriers' positions. Both carriers' positions matter to every
goal: the exact distances' projection (``explicable.heuristics.exact``) compresses one of
them as its transport variable and keeps the other one's explicitly.
"""

from __future__ import annotations

import random
from pathlib import Path

from explicable.domains.errands import Scenario, grid_links
from explicable.errors import InputError

DOMAIN_FILE = Path(__file__).with_name("domain.pddl")
#: the human's view: the same actions and unit costs (what they lack is the hidden goal)
HUMAN_DOMAIN_FILE = DOMAIN_FILE
PDDL_NAME = "warehouse"
COSTS = False

TASKS = ("SHIP", "STOW")
TASK_OF = {"shipped": "SHIP", "stowed": "STOW"}

WIDTH, HEIGHT = 4, 2
CARRIERS = 2
PUBLIC_SHIP = 1
PUBLIC_STOW = 1
MAX_HIDDEN = 5


def bay(x: int, y: int) -> str:
    return f"b{x}{y}"


def generate_scenario(rng: random.Random, hidden: int) -> Scenario:
    """A random warehouse scenario with ``hidden`` hidden orders (module docstring)."""
    if not 0 <= hidden <= MAX_HIDDEN:
        raise InputError(f"warehouse: hidden orders must be in 0..{MAX_HIDDEN}, not {hidden}")
    cells = [(x, y) for y in range(HEIGHT) for x in range(WIDTH)]
    bays = [bay(x, y) for x, y in cells]
    docks = [bay(0, y) for y in range(HEIGHT)]
    shelves = [bay(x, y) for x, y in cells if x > 0]
    static = [f"(dock {d})" for d in docks]
    for a, b in grid_links(WIDTH, HEIGHT, rng, extra=0.5):
        static += [f"(link {bay(*a)} {bay(*b)})", f"(link {bay(*b)} {bay(*a)})"]
    carriers = [f"c{i}" for i in range(1, CARRIERS + 1)]
    init = []
    for c, b in zip(carriers, rng.sample(bays, CARRIERS), strict=True):
        init.append(f"(carrier-at {c} {b})")
    kinds = ["ship"] * PUBLIC_SHIP + ["stow"] * PUBLIC_STOW
    kinds += [rng.choice(("ship", "stow")) for _ in range(hidden)]
    packages = [f"p{i}" for i in range(1, len(kinds) + 1)]
    goals = []
    for p, kind in zip(packages, kinds, strict=True):
        if kind == "ship":
            init.append(f"(pkg-at {p} {rng.choice(shelves)})")
            goals.append(f"(shipped {p})")
        else:
            init.append(f"(pkg-at {p} {rng.choice(docks)})")
            static.append(f"(shelf-of {p} {rng.choice(shelves)})")
            goals.append(f"(stowed {p})")
    n_public = PUBLIC_SHIP + PUBLIC_STOW
    layout = {bay(x, y): (float(x), float(y)) for x, y in cells}
    return Scenario("warehouse", {"bay": tuple(bays), "carrier": tuple(carriers),
                                  "package": tuple(packages)}, tuple(init), tuple(static),
                    tuple(goals[:n_public]), tuple(goals[n_public:]), layout)
