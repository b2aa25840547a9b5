"""Drawing a labelled household plan: the rooms and doors, the items' start rooms, the
public (green) and hidden (gold, italic) errands, the robot's path and the labels."""

from __future__ import annotations

from pathlib import Path

from explicable.domains.errands_render import Style
from explicable.domains.errands_render import draw as _draw
from explicable.labels.records import Record


def _move(words: list[str]) -> tuple[str, str, str] | None:
    return ("robot", words[1], words[2]) if words[0] == "move" and len(words) == 3 else None


STYLE = Style(links={"door": {"color": "0.6", "lw": 3, "solid_capstyle": "butt"}},
              move=_move, robot_at=("robot-at", 1), place_type="room")


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record`` (a household plan, labelled or not) to ``path`` (``.png``/``.svg``)."""
    _draw(record, path, STYLE, index)
