"""Drawing a labelled building plan: the floors (top floor at the top) with their
corridors, the stairs (red, dashed: cost 5 for the robot) and the lift (blue), where the
parcels start, the public (green) and hidden (gold, italic) errands, the robot's path and
the labels."""

from __future__ import annotations

from pathlib import Path

from explicable.domains.errands_render import Style
from explicable.domains.errands_render import draw as _draw
from explicable.labels.records import Record


def _move(words: list[str]) -> tuple[str, str, str] | None:
    if words[0] in ("walk", "climb", "ride") and len(words) == 3:
        return ("robot", words[1], words[2])
    return None


STYLE = Style(links={"hall": {"color": "0.6", "lw": 2},
                     "stairs": {"color": "#d62728", "lw": 2, "ls": "--"},
                     "lift": {"color": "#1f77b4", "lw": 2, "alpha": 0.5}},
              move=_move, robot_at=("at", 1), place_type="place")


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record`` (a building plan, labelled or not) to ``path`` (``.png``/``.svg``)."""
    _draw(record, path, STYLE, index)
