"""The plan format: one ground action a line, ``(name arg ...)``, ``;`` comments.

Fast Downward's ``sas_plan`` files read as they are. An optional last comment
``; cost = C (general cost)`` or ``(unit cost)`` records the cost.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from explicable.errors import InputError
from explicable.fileio import atomic_write_text
from explicable.model.task import normalize_action


def parse_plan(text: str, where: str = "plan") -> list[tuple[int, str]]:
    """``(line number, normalized action)`` for each action line of a plan text."""
    out = []
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.strip()
        if not line or line.startswith(";"):
            continue
        if not (line.startswith("(") and line.endswith(")")) or line.count("(") != 1 \
                or line.count(")") != 1 or len(line) < 3:
            raise InputError(f"not a ground action: {line!r} (expected '(name arg ...)')",
                             where, n)
        out.append((n, normalize_action(line)))
    return out


def read_plan(path: str | Path) -> list[tuple[int, str]]:
    """The actions of a plan file with their line numbers."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("plan file not found", p) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read plan file: {exc}", p) from None
    return parse_plan(text, str(p))


def format_plan(actions: Sequence[str], cost: float | None = None, unit: bool = False) -> str:
    """The plan as text in the plan format."""
    lines = [normalize_action(a) for a in actions]
    if cost is not None:
        c = int(cost) if float(cost).is_integer() else cost
        lines.append(f"; cost = {c} ({'unit' if unit else 'general'} cost)")
    return "\n".join(lines) + "\n"


def write_plan(path: str | Path, actions: Sequence[str], cost: float | None = None,
               unit: bool = False) -> None:
    """Write a plan file atomically."""
    atomic_write_text(path, format_plan(actions, cost, unit))
