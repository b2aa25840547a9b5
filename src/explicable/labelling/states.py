"""The states a plan passes through, as atoms and as a drawing model for the page.

The atoms of ``s_0 .. s_N`` come from grounding the record's problem with its domain and
simulating the plan. The drawing model tells the page what to draw:

* ``{"kind": "rover", "width", "height", "rover": [x, y], "loaded", "resources": [[x, y]],
  "storages": [{"cell": [x, y], "full": bool}], "observations": [{"cell", "done"}],
  "visited": [[x, y]]}`` for the rover (cells ``l{y*W+x}``; the grid comes from the
  record's scenario; the hidden goals are never included, the human does not know them);
* ``{"kind": "blocks", "stacks": [[bottom, ..., top]], "holding": name | null}`` when the
  atoms use ``(on ?x ?y)`` / ``(ontable ?x)`` / ``(holding ?x)`` (any blocks domain);
* ``{"kind": "atoms"}`` otherwise (the page lists the atoms).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

from explicable.domains import domain_text
from explicable.errors import InputError
from explicable.labels.records import Record
from explicable.model.ground import ground_texts
from explicable.model.simulate import trajectory

_ATOM = re.compile(r"\(\s*([^\s()]+)((?:\s+[^\s()]+)*)\s*\)")
_CELL = re.compile(r"l(\d+)\Z")


def parse_atom(atom: str) -> tuple[str, tuple[str, ...]] | None:
    """``(on a b)`` -> ``("on", ("a", "b"))``; None for anything else."""
    m = _ATOM.fullmatch(atom.strip())
    if not m:
        return None
    return m.group(1).lower(), tuple(m.group(2).split())


def plan_states(record: Record, base_dir: str | Path | None, where: str | Path | None = None,
                line: int | None = None) -> list[list[str]] | None:
    """The sorted fluent atoms of each state ``s_0 .. s_N``; None when the record has no
    problem. :class:`InputError` (naming ``where``:``line``) when the plan does not run."""
    if not record.problem:
        return None

    try:
        task = ground_texts(domain_text(record.domain, base_dir), record.problem,
                            domain_name=record.domain, problem_name=f"record {record.id}")
        states = trajectory(task, record.plan, where=f"record {record.id}")
    except InputError as exc:
        raise exc.of_record(record.id, (f"record {record.id}",), where, line) from None
    return [sorted(task.atoms(s)) for s in states]


def drawing(record: Record, atoms: list[str] | None) -> dict[str, Any]:
    """The drawing model of one state (see the module docstring)."""
    if atoms is None:
        return {"kind": "none"}
    parsed = [p for p in (parse_atom(a) for a in atoms) if p is not None]
    names = {p[0] for p in parsed}
    grid = (record.scenario or {}).get("grid")
    if record.domain == "rover" and _is_grid(grid):
        return _rover(record, parsed, int(grid[0]), int(grid[1]))
    if names & {"ontable", "on-table"} or "holding" in names:
        return _blocks(parsed)
    return {"kind": "atoms"}


def _is_grid(grid: object) -> bool:
    return (isinstance(grid, list) and len(grid) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and 0 < v <= 64 for v in grid))


def _rover(record: Record, parsed: list[tuple[str, tuple[str, ...]]], w: int, h: int
           ) -> dict[str, Any]:
    def cell(obj: str) -> list[int] | None:
        m = _CELL.match(obj)
        if not m or int(m.group(1)) >= w * h:
            return None
        n = int(m.group(1))
        return [n % w, n // w]

    def cells(pred: str) -> list[list[int]]:
        out = [cell(args[0]) for name, args in parsed if name == pred and len(args) == 1]
        return sorted(c for c in out if c is not None)

    at = cells("at")
    goal = [p for p in (parse_atom(a) for a in record.public_goal) if p is not None]
    observed = cells("observed")
    to_observe = sorted(c for c in (cell(args[0]) for name, args in goal
                                    if name == "observed" and len(args) == 1) if c is not None)
    full = cells("stored")
    return {
        "kind": "rover", "width": w, "height": h,
        "rover": at[0] if at else None,
        "loaded": any(name == "loaded" for name, _ in parsed),
        "resources": cells("resource-at"),
        "storages": sorted([{"cell": c, "full": False} for c in cells("storage-empty")]
                           + [{"cell": c, "full": True} for c in full],
                           key=lambda s: s["cell"]),
        "observations": [{"cell": c, "done": c in observed} for c in to_observe],
        "visited": cells("visited"),
    }


def _blocks(parsed: list[tuple[str, tuple[str, ...]]]) -> dict[str, Any]:
    on = {args[0]: args[1] for name, args in parsed if name == "on" and len(args) == 2}
    table = sorted(args[0] for name, args in parsed
                   if name in ("ontable", "on-table") and len(args) == 1)
    holding = next((args[0] for name, args in parsed if name == "holding" and len(args) == 1),
                   None)
    above = {below: top for top, below in on.items()}
    stacks = []
    for bottom in table:
        stack, seen = [bottom], {bottom}
        while stack[-1] in above and above[stack[-1]] not in seen:
            stack.append(above[stack[-1]])
            seen.add(stack[-1])
        stacks.append(stack)
    return {"kind": "blocks", "stacks": stacks, "holding": holding}
