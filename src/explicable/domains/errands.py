"""What the three E7 domains share (``household``, ``warehouse``, ``building``): a scenario
that is a PDDL problem with a public/hidden goal split and a drawing layout.

A :class:`Scenario` holds the problem's objects by type, its initial fluent atoms, its
static atoms, the **public** goal ``G`` (what the human knows) and the **hidden** goal
atoms (the robot's further errands; the agent's goal is ``G' = G + hidden``), and the
places' positions for drawing. Its JSON form is the dataset records' ``scenario`` object:
``{"domain": "household", "objects": {"room": [...], ...}, "init": [...], "static":
[...], "public": [...], "hidden": [...], "layout": {"kitchen": [x, y], ...}}``.

Each domain package (``explicable.domains.<name>``) has ``domain.pddl`` (the agent's
model), a human's view (:func:`human_domain_text`), its task vocabulary ``TASKS`` with
the goal predicate each task names (``TASK_OF``, spec 3.4), a seeded
``generate_scenario(rng, hidden)`` and ``render.draw``.
"""

from __future__ import annotations

import importlib
import random
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import Any

from explicable.errors import InputError

#: the E7 domains (package names under explicable.domains)
NAMES = ("household", "warehouse", "building")

_HERE = Path(__file__).parent


@dataclass(frozen=True)
class Scenario:
    """One problem of an E7 domain (module docstring)."""

    domain: str
    objects: Mapping[str, tuple[str, ...]]
    init: tuple[str, ...]
    static: tuple[str, ...]
    public: tuple[str, ...]
    hidden: tuple[str, ...] = ()
    layout: Mapping[str, tuple[float, float]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.domain not in NAMES:
            raise InputError(f"unknown E7 domain {self.domain!r} (known: {', '.join(NAMES)})")
        object.__setattr__(self, "objects",
                           {t: tuple(v) for t, v in sorted(self.objects.items())})
        for name in ("init", "static", "public", "hidden"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        object.__setattr__(self, "layout", {k: (float(v[0]), float(v[1]))
                                            for k, v in sorted(self.layout.items())})
        overlap = set(self.public) & set(self.hidden)
        if overlap:
            raise InputError(f"goal atom(s) both public and hidden: {', '.join(sorted(overlap))}")

    @property
    def agent_goal(self) -> tuple[str, ...]:
        """``G'``: the public goal and the hidden errands."""
        return self.public + self.hidden

    def with_hidden(self, hidden: Sequence[str]) -> Scenario:
        """The same scenario with other hidden goal atoms."""
        return Scenario(self.domain, self.objects, self.init, self.static, self.public,
                        tuple(hidden), self.layout)

    def to_json(self) -> dict[str, Any]:
        return {"domain": self.domain, "objects": {t: list(v) for t, v in self.objects.items()},
                "init": list(self.init), "static": list(self.static),
                "public": list(self.public), "hidden": list(self.hidden),
                "layout": {k: [v[0], v[1]] for k, v in self.layout.items()}}

    @classmethod
    def from_json(cls, obj: object, where: str | None = None,
                  line: int | None = None) -> Scenario:
        """A scenario from its JSON form; :class:`InputError` naming ``where``/``line``."""
        if not isinstance(obj, Mapping):
            raise InputError("an E7 scenario must be an object", where, line)

        def strings(key: str) -> tuple[str, ...]:
            v = obj.get(key, [])
            if not isinstance(v, list) or not all(isinstance(a, str) for a in v):
                raise InputError(f"scenario {key!r} must be a list of strings", where, line)
            return tuple(v)

        objects = obj.get("objects")
        if not isinstance(objects, Mapping) or not all(
                isinstance(v, list) and all(isinstance(o, str) for o in v)
                for v in objects.values()):
            raise InputError("scenario 'objects' must map types to lists of names", where, line)
        layout = obj.get("layout", {})
        if not isinstance(layout, Mapping) or not all(
                isinstance(v, list) and len(v) == 2
                and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
                for v in layout.values()):
            raise InputError("scenario 'layout' must map names to [x, y]", where, line)
        try:
            return cls(str(obj.get("domain")), objects, strings("init"), strings("static"),
                       strings("public"), strings("hidden"), layout)
        except InputError as exc:
            raise InputError("scenario: " + exc.message, where, line) from None


def problem_pddl(scenario: Scenario, goal: str = "agent", name: str | None = None) -> str:
    """The PDDL problem of ``scenario`` with the ``agent`` goal ``G'`` or the ``public``
    goal ``G`` (the same scenario always gives the same text)."""
    if goal == "agent":
        atoms = scenario.agent_goal
    elif goal == "public":
        atoms = scenario.public
    else:
        raise ValueError(f"goal must be 'agent' or 'public', not {goal!r}")
    mod = domain_module(scenario.domain)
    lines = [f"(define (problem {name or scenario.domain})", f"  (:domain {mod.PDDL_NAME})",
             "  (:objects"]
    lines += [f"    {' '.join(names)} - {t}" for t, names in scenario.objects.items() if names]
    lines.append("  )")
    lines.append("  (:init")
    lines += [f"    {a}" for a in (*scenario.init, *scenario.static)]
    if getattr(mod, "COSTS", False):
        lines.append("    (= (total-cost) 0)")
    lines.append("  )")
    lines.append("  (:goal (and " + " ".join(atoms) + "))")
    if getattr(mod, "COSTS", False):
        lines.append("  (:metric minimize (total-cost))")
    lines.append(")")
    return "\n".join(lines) + "\n"


def domain_module(name: str) -> ModuleType:
    """The package ``explicable.domains.<name>`` of an E7 domain."""
    if name not in NAMES:
        raise InputError(f"unknown E7 domain {name!r} (known: {', '.join(NAMES)})")
    return importlib.import_module(f"explicable.domains.{name}")


def domain_file(name: str, human: bool = False) -> Path:
    """The agent's PDDL domain of an E7 domain (``human``: the human's view)."""
    mod = domain_module(name)
    return Path(mod.HUMAN_DOMAIN_FILE if human else mod.DOMAIN_FILE)


def domain_text(name: str, human: bool = False) -> str:
    return domain_file(name, human).read_text(encoding="utf-8")


def tasks_of_goal(name: str, atoms: Sequence[str]) -> dict[str, list[str]]:
    """The public goal's atoms grouped by task (spec 3.4: each task names the atoms of its
    goal predicates), tasks in the domain's ``TASKS`` order, empty ones left out."""
    mod = domain_module(name)
    out: dict[str, list[str]] = {t: [] for t in mod.TASKS}
    for a in atoms:
        pred = a.strip("()").split()[0]
        task = mod.TASK_OF.get(pred)
        if task is None:
            raise InputError(f"goal atom {a} names no task of the {name} domain")
        out[task].append(a)
    return {t: v for t, v in out.items() if v}


def generate(name: str, rng: random.Random, hidden: int) -> Scenario:
    """A random scenario of domain ``name`` with ``hidden`` hidden errands."""
    return domain_module(name).generate_scenario(rng, hidden)


def grid_links(width: int, height: int, rng: random.Random, extra: float
               ) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """A random connected floor plan on a ``width x height`` grid of places: a random
    spanning tree of the 4-neighbour grid plus each other neighbour link with probability
    ``extra`` (undirected pairs, sorted)."""
    cells = [(x, y) for y in range(height) for x in range(width)]
    pairs = [(a, b) for a in cells for b in cells
             if a < b and abs(a[0] - b[0]) + abs(a[1] - b[1]) == 1]
    rng.shuffle(pairs)
    parent = {c: c for c in cells}

    def root(c: tuple[int, int]) -> tuple[int, int]:
        while parent[c] != c:
            parent[c] = parent[parent[c]]
            c = parent[c]
        return c

    out = []
    for a, b in pairs:
        ra, rb = root(a), root(b)
        if ra != rb:
            parent[ra] = rb
            out.append((a, b))
        elif rng.random() < extra:
            out.append((a, b))
    return sorted(out)
