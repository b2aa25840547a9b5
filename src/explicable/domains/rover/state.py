"""A light native rover state and its transitions, for fast labelling and exact costs.

Cells are row-major indices ``y*W + x`` (the ``N`` of the PDDL object ``lN``); sets of cells
are bit masks over these indices. The state keeps only what the goals and the labeller
need: the rover's cell, whether it is loaded, the cells still holding a resource, the
storages still empty, the observation cells not yet observed, and the hidden-goal cells not
yet visited.
"""

from __future__ import annotations

from functools import lru_cache
from typing import NamedTuple

from explicable.errors import InputError

from .scenario import Scenario, cell_index


class RoverState(NamedTuple):
    """``cell``: the rover's cell index; the other fields are bit masks over cell indices
    (``loaded`` is a bool)."""

    cell: int
    loaded: bool
    resources: int
    empty: int
    unobserved: int
    unvisited: int = 0


class Board:
    """A ``W x H`` grid: Manhattan distances and 4-neighbours of the cell indices."""

    def __init__(self, grid: tuple[int, int]):
        w, h = grid
        self.grid = (w, h)
        self.width = w
        self.size = w * h
        self.xy = [(i % w, i // w) for i in range(w * h)]
        self.dist = [[abs(ax - bx) + abs(ay - by) for (bx, by) in self.xy]
                     for (ax, ay) in self.xy]
        self.neighbours: list[tuple[int, ...]] = []
        for x, y in self.xy:
            ns = []
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if 0 <= x + dx < w and 0 <= y + dy < h:
                    ns.append((y + dy) * w + x + dx)
            self.neighbours.append(tuple(ns))

    def cell(self, name: str) -> int:
        """The index of the PDDL object ``lN``; :class:`InputError` when not a cell here."""
        if len(name) > 1 and name[0] == "l" and name[1:].isdigit():
            i = int(name[1:])
            if i < self.size:
                return i
        raise InputError(f"{name!r} is not a cell of the {self.grid[0]}x{self.grid[1]} grid")


@lru_cache(maxsize=16)
def board(grid: tuple[int, int]) -> Board:
    """The (cached) :class:`Board` of a grid size."""
    return Board(tuple(grid))


def mask(cells, width: int) -> int:
    """The bit mask of a collection of ``(x, y)`` cells."""
    m = 0
    for c in cells:
        m |= 1 << cell_index(c, width)
    return m


def bits(m: int) -> list[int]:
    """The set bits of a mask, ascending."""
    out = []
    while m:
        low = m & -m
        out.append(low.bit_length() - 1)
        m ^= low
    return out


def initial_state(scenario: Scenario) -> RoverState:
    """The native initial state of ``scenario``."""
    w = scenario.width
    return RoverState(cell_index(scenario.rover, w), False, mask(scenario.resources, w),
                      mask(scenario.storages, w), mask(scenario.observations, w),
                      mask(scenario.hidden, w))


def apply_action(b: Board, state: RoverState, action: str) -> RoverState:
    """The successor of ``state`` under the PDDL action ``action`` (e.g. ``(load l4)``);
    :class:`InputError` when it is unknown or not applicable."""
    body = action.strip().lower()
    if body.startswith("(") and body.endswith(")"):
        body = body[1:-1]
    parts = body.split()
    if not parts:
        raise InputError(f"empty action {action!r}")
    schema, args = parts[0], parts[1:]
    arity = {"navigate": 2, "observe": 1, "load": 1, "unload": 1}.get(schema)
    if arity is None or len(args) != arity:
        raise InputError(f"unknown rover action {action!r}")
    cells = [b.cell(a) for a in args]
    if cells[0] != state.cell:
        raise InputError(f"{action}: the rover is not at {args[0]}")
    if schema == "navigate":
        to = cells[1]
        if to not in b.neighbours[state.cell]:
            raise InputError(f"{action}: {args[1]} is not adjacent to {args[0]}")
        return state._replace(cell=to, unvisited=state.unvisited & ~(1 << to))
    bit = 1 << state.cell
    if schema == "observe":
        return state._replace(unobserved=state.unobserved & ~bit)
    if schema == "load":
        if state.loaded or not state.resources & bit:
            raise InputError(f"{action}: not applicable (no resource there, or already loaded)")
        return state._replace(loaded=True, resources=state.resources & ~bit)
    if not state.loaded or not state.empty & bit:
        raise InputError(f"{action}: not applicable (not loaded, or no empty storage there)")
    return state._replace(loaded=False, empty=state.empty & ~bit)


def state_atoms(scenario: Scenario, state: RoverState) -> list[str]:
    """The fluent PDDL atoms of a native state (observed/visited only for the scenario's
    observation and hidden cells, the only ones the goals mention)."""
    w = scenario.width
    atoms = [f"(at l{state.cell})"]
    if state.loaded:
        atoms.append("(loaded)")
    atoms += [f"(resource-at l{i})" for i in bits(state.resources)]
    atoms += [f"(storage-empty l{i})" for i in bits(state.empty)]
    atoms += [f"(stored l{i})" for i in bits(mask(scenario.storages, w) & ~state.empty)]
    atoms += [f"(observed l{i})" for i in bits(mask(scenario.observations, w)
                                               & ~state.unobserved)]
    atoms += [f"(visited l{i})" for i in bits(mask(scenario.hidden, w) & ~state.unvisited)]
    return atoms
