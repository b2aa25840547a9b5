"""Rover scenarios (spec 3.1): the grid, the rover's cell, resources, storages, observation
cells and hidden goals; their random generator, goals and PDDL problem text.

Cells are ``(x, y)`` pairs; cell ``(x, y)`` of a ``W x H`` grid is the PDDL object
``l{y*W + x}`` (:func:`cell_name`).
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from explicable.errors import InputError

Cell = tuple[int, int]

#: the rover's task vocabulary (spec 3.1)
TASKS = ("COLLECT", "STORE", "OBSERVE")
#: the most cells of a grid (100x100): its task is grounded in about 20 s; a grid far
#: beyond ran out of memory after minutes, a hang for a dataset line or a --grid
MAX_CELLS = 10_000
COLLECT, STORE, OBSERVE = TASKS


def cell_name(cell: Cell, width: int) -> str:
    """The PDDL object of ``cell``: ``(x, y)`` -> ``l{y*W+x}``."""
    x, y = cell
    return f"l{y * width + x}"


def cell_index(cell: Cell, width: int) -> int:
    """The row-major index of ``cell`` (``y*W + x``)."""
    return cell[1] * width + cell[0]


@dataclass(frozen=True)
class Scenario:
    """A rover scenario; every cell list is sorted, all cells distinct."""

    grid: tuple[int, int]
    rover: Cell
    resources: tuple[Cell, ...]
    storages: tuple[Cell, ...]
    observations: tuple[Cell, ...]
    hidden: tuple[Cell, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "grid", tuple(self.grid))
        w, h = self.grid
        if w < 1 or h < 1:
            raise InputError(f"grid must be at least 1x1, not {w}x{h}")
        if w * h > MAX_CELLS:
            raise InputError(f"grid {w}x{h} has more than {MAX_CELLS} cells")
        for name in ("resources", "storages", "observations", "hidden"):
            object.__setattr__(self, name, tuple(sorted(tuple(c) for c in getattr(self, name))))
        object.__setattr__(self, "rover", tuple(self.rover))
        cells = [self.rover, *self.resources, *self.storages, *self.observations, *self.hidden]
        for c in cells:
            if len(c) != 2 or not (0 <= c[0] < w and 0 <= c[1] < h):
                raise InputError(f"cell {list(c)} is outside the {w}x{h} grid")
        if len(set(cells)) != len(cells):
            raise InputError("the rover, resource, storage, observation and hidden cells "
                             "must all be distinct")
        if len(self.resources) < len(self.storages):
            raise InputError(f"{len(self.resources)} resource(s) cannot fill "
                             f"{len(self.storages)} storage area(s)")

    @property
    def width(self) -> int:
        return self.grid[0]

    @property
    def height(self) -> int:
        return self.grid[1]

    def name(self, cell: Cell) -> str:
        """The PDDL object of ``cell`` in this grid."""
        return cell_name(cell, self.grid[0])

    def to_json(self) -> dict[str, Any]:
        """The ``scenario`` object of the dataset format (cells as ``[x, y]``)."""
        def cells(cs: Iterable[Cell]) -> list[list[int]]:
            return [list(c) for c in cs]

        return {"grid": list(self.grid), "rover": list(self.rover),
                "resources": cells(self.resources), "storages": cells(self.storages),
                "observations": cells(self.observations), "hidden": cells(self.hidden)}

    @classmethod
    def from_json(cls, obj: object, where: str | None = None,
                  line: int | None = None) -> Scenario:
        """A scenario from its JSON form; :class:`InputError` naming ``where``/``line``."""
        if not isinstance(obj, Mapping):
            raise InputError("a rover scenario must be an object", where, line)

        def pair(v: object, what: str) -> tuple[int, int]:
            if (not isinstance(v, list | tuple) or len(v) != 2
                    or not all(isinstance(i, int) and not isinstance(i, bool) for i in v)):
                raise InputError(f"scenario {what}: expected [x, y] integers, not {v!r}",
                                 where, line)
            return int(v[0]), int(v[1])

        def cells(key: str) -> tuple[Cell, ...]:
            v = obj.get(key, [])
            if not isinstance(v, list):
                raise InputError(f"scenario {key!r} must be a list of [x, y] cells", where, line)
            return tuple(pair(c, key) for c in v)

        for key in ("grid", "rover"):
            if key not in obj:
                raise InputError(f"scenario: missing key {key!r}", where, line)
        try:
            return cls(pair(obj["grid"], "grid"), pair(obj["rover"], "rover"),
                       cells("resources"), cells("storages"), cells("observations"),
                       cells("hidden"))
        except InputError as exc:
            if exc.where is not None:
                raise
            raise InputError("scenario: " + exc.message, where, line) from None


def generate_scenario(rng: random.Random, max_hidden: int = 3, min_hidden: int = 1,
                      grid: tuple[int, int] = (4, 4)) -> Scenario:
    """A random scenario with the paper's settings (spec 3.1).

    ``|RE|, |ST|, |OB|`` uniform in 1..3 (``|RE| := |ST|`` when smaller), the number of
    hidden goals uniform in ``min_hidden..max_hidden``, all positions uniform without
    overlap.
    """
    if not 0 <= min_hidden <= max_hidden:
        raise InputError(f"need 0 <= min-hidden <= max-hidden, not {min_hidden}..{max_hidden}")
    w, h = grid
    most = 1 + 3 + 3 + 3 + max_hidden
    if most > w * h:
        raise InputError(f"a {w}x{h} grid has {w * h} cells, too few for up to {most} "
                         f"distinct objects (use a larger --grid or fewer hidden goals)")
    n_re = rng.randint(1, 3)
    n_st = rng.randint(1, 3)
    n_ob = rng.randint(1, 3)
    n_re = max(n_re, n_st)
    n_hg = rng.randint(min_hidden, max_hidden)
    total = 1 + n_re + n_st + n_ob + n_hg
    picks = rng.sample(range(w * h), total)
    cells = [(i % w, i // w) for i in picks]
    a, b, c = 1 + n_re, 1 + n_re + n_st, 1 + n_re + n_st + n_ob
    return Scenario(grid, cells[0], tuple(cells[1:a]), tuple(cells[a:b]), tuple(cells[b:c]),
                    tuple(cells[c:]))


def adjacent_pairs(grid: tuple[int, int]) -> list[tuple[Cell, Cell]]:
    """Every ordered pair of 4-neighbour cells, in a fixed order."""
    w, h = grid
    out = []
    for y in range(h):
        for x in range(w):
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                if 0 <= x + dx < w and 0 <= y + dy < h:
                    out.append(((x, y), (x + dx, y + dy)))
    return out


def public_goal(scenario: Scenario) -> list[str]:
    """``G``: every storage holds a resource, every observation cell is observed."""
    return ([f"(stored {scenario.name(c)})" for c in scenario.storages]
            + [f"(observed {scenario.name(c)})" for c in scenario.observations])


def agent_goal(scenario: Scenario) -> list[str]:
    """``G'``: ``G`` plus every hidden-goal cell visited."""
    return public_goal(scenario) + [f"(visited {scenario.name(c)})" for c in scenario.hidden]


def init_atoms(scenario: Scenario) -> list[str]:
    """The fluent atoms of the initial state (``adj`` is static and not included)."""
    n = scenario.name
    return ([f"(at {n(scenario.rover)})"]
            + [f"(resource-at {n(c)})" for c in scenario.resources]
            + [f"(storage-empty {n(c)})" for c in scenario.storages])


def problem_pddl(scenario: Scenario, goal: str = "agent", name: str = "rover") -> str:
    """The PDDL problem of ``scenario`` with the ``agent`` goal ``G'`` or the ``public``
    goal ``G`` (the same scenario always gives the same text)."""
    if goal == "agent":
        atoms = agent_goal(scenario)
    elif goal == "public":
        atoms = public_goal(scenario)
    else:
        raise ValueError(f"goal must be 'agent' or 'public', not {goal!r}")
    return problem_from_atoms(scenario.grid, init_atoms(scenario), atoms, name)


def problem_from_atoms(grid: tuple[int, int], init: list[str], goal: list[str],
                       name: str = "rover") -> str:
    """The PDDL problem of a ``W x H`` grid with these fluent ``init`` atoms (the ``adj``
    atoms are added) and a conjunctive goal."""
    w, h = grid
    objects = " ".join(f"l{i}" for i in range(w * h))
    adj = [f"(adj {cell_name(a, w)} {cell_name(b, w)})" for a, b in adjacent_pairs(grid)]
    lines = [f"(define (problem {name})", "  (:domain rover)",
             f"  (:objects {objects} - cell)", "  (:init"]
    lines += [f"    {a}" for a in init]
    lines += [f"    {a}" for a in adj]
    lines.append("  )")
    lines.append("  (:goal (and " + " ".join(goal) + ")))")
    return "\n".join(lines) + "\n"
