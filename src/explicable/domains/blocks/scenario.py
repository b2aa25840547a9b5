"""Blocks-world scenarios (spec 3.3): stacks of heavy and light blocks and a tower height.

A :class:`Scenario` is the structured description stored in a record's ``scenario`` key
(``interfaces.md``): ``{"stacks": [["l2", "l1"], ["h"]], "heavy": ["h"], "height": 3,
"heavy_cost": 5}``, each stack bottom first; the robot's hand is empty.

The goal, "any ``height`` blocks stacked on each other", is the derived atom
``(tower-built)`` of ``domain.pddl`` (defined through ``(level ?b ?n)`` and the problem's
``(top n<height>)``), so :func:`public_goal` is the plain atom list ``["(tower-built)"]``:
``task.goal_from_atoms(public_goal(s))`` gives its bit set in any grounded blocks task, and
progress features can track it like any other goal atom (the ``(level ?b ?n)`` atoms give
the heights of the blocks). :func:`goal_formula` is the same goal written without the
derived predicate.

Renaming blocks (the permutation augmentation of the training set) is a string substitution
of whole names (:func:`rename_text`); labels do not change under it.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.errors import InputError

DOMAIN_FILE = Path(__file__).with_name("domain.pddl")
HUMAN_DOMAIN_FILE = Path(__file__).with_name("human_domain.pddl")

#: the single task name of the blocks world
TASK = "BUILD"
#: the goal atom (derived in domain.pddl)
GOAL_ATOM = "(tower-built)"

#: the most blocks, and the highest tower, of a scenario: 50 blocks and a tower of 50 are
#: grounded in about 15 s; 100 of each took minutes and 7 GB, 3000 blocks or a tower of
#: 10^9 ran out of memory (a hang for one dataset line)
MAX_BLOCKS = 50

_NAME_RE = re.compile(r"[a-z][a-z0-9_]*\Z")
_NUM_RE = re.compile(r"n[0-9]+\Z")


def domain_text() -> str:
    """The agent's PDDL domain (heavy blocks cost ``heavy_cost`` to lift)."""
    return DOMAIN_FILE.read_text(encoding="utf-8")


def human_domain_text() -> str:
    """The human's view: the same domain with unit costs."""
    return HUMAN_DOMAIN_FILE.read_text(encoding="utf-8")


@dataclass(frozen=True)
class Scenario:
    """Stacks of blocks (each bottom first), the heavy ones, the tower height and the cost
    of lifting a heavy block (a light one costs 1)."""

    stacks: tuple[tuple[str, ...], ...]
    heavy: frozenset[str]
    height: int
    heavy_cost: int = 5

    def __post_init__(self) -> None:
        object.__setattr__(self, "stacks", tuple(tuple(s) for s in self.stacks))
        object.__setattr__(self, "heavy", frozenset(self.heavy))
        blocks = [b for s in self.stacks for b in s]
        if not blocks:
            raise InputError("a blocks scenario needs at least one block")
        if any(not s for s in self.stacks):
            raise InputError("a blocks scenario has an empty stack")
        if len(set(blocks)) != len(blocks):
            raise InputError("a blocks scenario names a block twice")
        if len(blocks) > MAX_BLOCKS:
            raise InputError(f"a blocks scenario of {len(blocks)} blocks: at most {MAX_BLOCKS}")
        for b in blocks:
            if not isinstance(b, str) or not _NAME_RE.match(b) or _NUM_RE.match(b):
                raise InputError(f"invalid block name {b!r} (lower-case letters, digits, '_'; "
                                 "not n<digits>, which name levels)")
        unknown = self.heavy - set(blocks)
        if unknown:
            raise InputError(f"heavy block(s) {', '.join(sorted(unknown))} are not in a stack")
        if isinstance(self.height, bool) or not isinstance(self.height, int) or self.height < 1:
            raise InputError(f"tower height must be a positive integer, not {self.height!r}")
        if self.height > MAX_BLOCKS:
            raise InputError(f"tower height {self.height} is more than {MAX_BLOCKS}")
        if isinstance(self.heavy_cost, bool) or not isinstance(self.heavy_cost, int) \
                or self.heavy_cost < 1:
            raise InputError(f"heavy_cost must be a positive integer, not {self.heavy_cost!r}")

    @property
    def blocks(self) -> list[str]:
        """The block names, sorted."""
        return sorted(b for s in self.stacks for b in s)

    def lift_cost(self, block: str) -> int:
        return self.heavy_cost if block in self.heavy else 1

    def to_json(self) -> dict[str, Any]:
        """The record form: ``{"stacks", "heavy" (sorted), "height", "heavy_cost"}``."""
        return {"stacks": [list(s) for s in self.stacks], "heavy": sorted(self.heavy),
                "height": self.height, "heavy_cost": self.heavy_cost}

    @classmethod
    def from_json(cls, obj: object) -> Scenario:
        """A scenario from its record form; :class:`InputError` when malformed."""
        if not isinstance(obj, Mapping):
            raise InputError("a blocks scenario must be an object")
        stacks = obj.get("stacks")
        if not isinstance(stacks, list) or not all(
                isinstance(s, list) and all(isinstance(b, str) for b in s) for s in stacks):
            raise InputError("blocks scenario 'stacks' must be a list of lists of block names")
        heavy = obj.get("heavy", [])
        if not isinstance(heavy, list) or not all(isinstance(b, str) for b in heavy):
            raise InputError("blocks scenario 'heavy' must be a list of block names")
        return cls(tuple(tuple(s) for s in stacks), frozenset(heavy), obj.get("height", 0),
                   obj.get("heavy_cost", 5))

    def renamed(self, mapping: Mapping[str, str]) -> Scenario:
        """The same scenario with blocks renamed (names not in ``mapping`` are kept)."""
        return Scenario(tuple(tuple(mapping.get(b, b) for b in s) for s in self.stacks),
                        frozenset(mapping.get(b, b) for b in self.heavy), self.height,
                        self.heavy_cost)

    def canonical(self) -> tuple:
        """A key equal for scenarios that differ only in block names and stack order."""
        shape = sorted(tuple(b in self.heavy for b in s) for s in self.stacks)
        return tuple(shape), self.height, self.heavy_cost

    def max_stack(self) -> int:
        return max(len(s) for s in self.stacks)


def initial_atoms(scenario: Scenario) -> list[str]:
    """The fluent atoms of the initial state: the stacks, the hand empty."""
    atoms = ["(handempty)"]
    for stack in scenario.stacks:
        atoms.append(f"(ontable {stack[0]})")
        atoms.extend(f"(on {top} {below})" for below, top in zip(stack, stack[1:], strict=False))
        atoms.append(f"(clear {stack[-1]})")
    return atoms


def problem_pddl(scenario: Scenario, name: str = "blocks") -> str:
    """The PDDL problem of ``scenario`` for ``domain.pddl`` (and ``human_domain.pddl``)."""
    blocks = scenario.blocks
    nums = [f"n{i}" for i in range(1, scenario.height + 1)]
    init = initial_atoms(scenario)
    init.append(f"(bottom {nums[0]})")
    init.extend(f"(succ {a} {b})" for a, b in zip(nums, nums[1:], strict=False))
    init.append(f"(top {nums[-1]})")
    init.extend(f"(= (lift-cost {b}) {scenario.lift_cost(b)})" for b in blocks)
    init.append("(= (total-cost) 0)")
    lines = [f"(define (problem {name}) (:domain blocks-heavy)",
             f"  (:objects {' '.join(blocks)} - block {' '.join(nums)} - num)",
             "  (:init"]
    lines.extend("    " + a for a in init)
    lines.append("  )")
    lines.append(f"  (:goal {GOAL_ATOM})")
    lines.append("  (:metric minimize (total-cost)))")
    return "\n".join(lines) + "\n"


def public_goal(scenario: Scenario) -> list[str]:
    """The goal the human knows, as atoms: ``["(tower-built)"]`` (a derived atom of the
    domain; it holds when some block is at level ``scenario.height``)."""
    return [GOAL_ATOM]


def goal_formula(scenario: Scenario) -> str:
    """The goal as a PDDL formula over ``level``: ``(exists (?b - block) (level ?b n3))``."""
    return f"(exists (?b - block) (level ?b n{scenario.height}))"


def _name_pattern(names: Sequence[str]) -> re.Pattern[str]:
    alts = "|".join(re.escape(n) for n in sorted(names, key=len, reverse=True))
    return re.compile(r"(?<![\w\-?])(" + alts + r")(?![\w\-])")


def rename_text(text: str, mapping: Mapping[str, str]) -> str:
    """Replace every whole-word occurrence of a key of ``mapping`` by its value, all at once
    (so ``{a: b, b: a}`` swaps). Words are PDDL names: letters, digits, ``_`` and ``-``."""
    if not mapping:
        return text
    pattern = _name_pattern(list(mapping))
    return pattern.sub(lambda m: mapping[m.group(1)], text)


def stacks_of_atoms(atoms: Sequence[str]) -> tuple[list[list[str]], str | None]:
    """The stacks (bottom first, sorted by bottom block) and the held block of a state given
    by its atoms (``(on a b)``, ``(ontable a)``, ``(holding a)``)."""
    on: dict[str, str] = {}
    table: list[str] = []
    held = None
    for a in atoms:
        parts = a.strip("()").split()
        if parts[0] == "on":
            on[parts[2]] = parts[1]  # below -> above
        elif parts[0] == "ontable":
            table.append(parts[1])
        elif parts[0] == "holding":
            held = parts[1]
    stacks = []
    for b in sorted(table):
        stack = [b]
        while stack[-1] in on:
            stack.append(on[stack[-1]])
        stacks.append(stack)
    return stacks, held
