"""Drawing a labelled warehouse plan: the bays and lanes (docks on the left), where the
packages wait, the public (green) and hidden (gold, italic) orders, each carrier's path
in its own colour and the labels."""

from __future__ import annotations

from pathlib import Path

from explicable.domains.errands_render import Style
from explicable.domains.errands_render import draw as _draw
from explicable.labels.records import Record


def _move(words: list[str]) -> tuple[str, str, str] | None:
    return (words[1], words[2], words[3]) if words[0] == "drive" and len(words) == 4 else None


STYLE = Style(links={"link": {"color": "0.6", "lw": 2}}, move=_move,
              robot_at=("carrier-at", 2), place_type="bay")


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record`` (a warehouse plan, labelled or not) to ``path`` (``.png``/``.svg``)."""
    _draw(record, path, STYLE, index)
