"""Drawing a labelled plan of an E7 domain (``household``, ``warehouse``, ``building``):
the places and their links, where each goal's object starts, the public and hidden goals,
the robots' paths with step numbers, and each step's label pair.

Each domain's ``render.draw`` calls :func:`draw` with its :class:`Style`: which static
predicates link places (and how to draw them), which actions move which robot.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from explicable.domains.errands import Scenario
from explicable.errors import InputError
from explicable.fileio import atomic_write_bytes
from explicable.labels.records import Record


@dataclass(frozen=True)
class Style:
    """How a domain is drawn: ``links`` maps a static predicate of two places to a line
    style (matplotlib keyword arguments); ``move`` maps a plan step's words (name first)
    to ``(robot, from, to)`` or None; ``robot_at`` names the initial atom predicate of a
    robot's place and the argument index of the place."""

    links: dict[str, dict] = field(default_factory=dict)
    move: Callable[[list[str]], tuple[str, str, str] | None] = lambda words: None
    robot_at: tuple[str, int] = ("at", 1)
    place_type: str = "place"


_COLORS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd")


def _atoms(atoms: tuple[str, ...]) -> list[list[str]]:
    return [a.strip("()").split() for a in atoms]


def _short(tasks: frozenset[str]) -> str:
    return "{" + ",".join(sorted(tasks)) + "}" if tasks else "∅"


def draw(record: Record, path: str | Path, style: Style, index: int | None = None) -> None:
    """Draw ``record`` (labelled or not) to ``path`` (``.png`` or ``.svg``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise InputError("the picture must be a .png or .svg file", p)
    if not isinstance(record.scenario, dict):
        raise InputError(f"record {record.id!r} has no scenario to draw")
    sc = Scenario.from_json(record.scenario, record.id)
    places = [n for n in sc.objects.get(style.place_type, ()) if n in sc.layout]
    xy = sc.layout
    n_rows = len(record.plan) + 1
    xs = [xy[n][0] for n in places] or [0.0]
    ys = [xy[n][1] for n in places] or [0.0]
    w, h = max(xs) - min(xs) + 1, max(ys) - min(ys) + 1
    fig_h = max(4.0, 1.3 * h + 1.5, 0.22 * n_rows + 1.0)
    fig = plt.figure(figsize=(1.6 * w + 5.0, fig_h))
    ax = fig.add_axes((0.02, 0.06, 1.6 * w / (1.6 * w + 5.0) - 0.01, 0.84))
    ax.set_xlim(min(xs) - 0.6, max(xs) + 0.6)
    ax.set_ylim(max(ys) + 0.6, min(ys) - 0.6)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for words in _atoms(sc.static):
        kw = style.links.get(words[0])
        if kw and len(words) == 3 and words[1] in xy and words[2] in xy and words[1] < words[2]:
            (x1, y1), (x2, y2) = xy[words[1]], xy[words[2]]
            ax.plot([x1, x2], [y1, y2], zorder=1, **kw)
    for n in places:
        x, y = xy[n]
        ax.add_patch(FancyBboxPatch((x - 0.38, y - 0.32), 0.76, 0.64,
                                    boxstyle="round,pad=0.02", fc="white", ec="0.5", zorder=2))
        ax.text(x, y - 0.24, n, fontsize=6, ha="center", va="center", color="0.35", zorder=3)
    # where goal objects start, and the goals (public solid, hidden dashed)
    start = {}
    for words in _atoms(sc.init):
        if len(words) == 3 and words[2] in xy and words[0] != style.robot_at[0]:
            start[words[1]] = words[2]
    marks: dict[str, list[tuple[str, bool]]] = {}
    for atoms, hidden in ((sc.public, False), (sc.hidden, True)):
        for words in _atoms(atoms):
            args = words[1:]
            where = next((a for a in reversed(args) if a in xy), None)
            obj = args[0] if args else ""
            if where is None and obj in start:
                where = start[obj]
            if where is not None:
                marks.setdefault(where, []).append((" ".join(words), hidden))
            if obj in start and start[obj] != where:
                marks.setdefault(start[obj], []).append((f"{obj} here", hidden))
    for n, items in marks.items():
        x, y = xy[n]
        for j, (text, hidden) in enumerate(items[:3]):
            ax.text(x, y - 0.06 + 0.14 * j, text, fontsize=5.5, ha="center", va="center",
                    color="#b8860b" if hidden else "#006400",
                    style="italic" if hidden else "normal", zorder=4)
    # robots' start and paths
    robots: dict[str, str] = {}
    pred, arg = style.robot_at
    for words in _atoms(sc.init):
        if words[0] == pred:
            robots[words[1] if arg == 2 else "robot"] = words[arg]
    color = {r: _COLORS[i % len(_COLORS)] for i, r in enumerate(sorted(robots))}
    for r, n in robots.items():
        x, y = xy[n]
        ax.plot([x], [y + 0.2], marker="o", ms=8, color=color[r], zorder=5)
        ax.text(x + 0.12, y + 0.22, r, fontsize=6, color=color[r], zorder=5)
    for step, action in enumerate(record.plan, 1):
        mv = style.move(action.strip("()").split())
        if mv is None or mv[1] not in xy or mv[2] not in xy:
            continue
        r, a, b = mv
        (x1, y1), (x2, y2) = xy[a], xy[b]
        off = 0.06 * sorted(robots).index(r) if r in robots else 0.0
        ax.annotate("", xy=(x2 + off, y2 + 0.1 + off), xytext=(x1 + off, y1 + 0.1 + off),
                    arrowprops={"arrowstyle": "->", "color": color.get(r, "k"), "lw": 1.0},
                    zorder=6)
        ax.text((x1 + x2) / 2 + off, (y1 + y2) / 2 + 0.1 + off, str(step), fontsize=6,
                color=color.get(r, "k"), zorder=7)
    title = f"{sc.domain} — {record.id}" + (f" (#{index})" if index is not None else "")
    ax.set_title(title, fontsize=9)
    # the steps with their labels
    tx = fig.add_axes((1.6 * w / (1.6 * w + 5.0) + 0.01, 0.02, 0.99 - 1.6 * w / (1.6 * w + 5.0),
                       0.94))
    tx.axis("off")
    labels = record.labels
    lines = []
    for i in range(n_rows):
        act = "a0 (start)" if i == 0 else f"{i}. {record.plan[i - 1]}"
        lab = "" if labels is None else \
            f"  {_short(labels[i].current)} / {_short(labels[i].next)}"
        lines.append(act + lab)
    tx.text(0.0, 1.0, "\n".join(lines), fontsize=6.5, va="top", family="monospace")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110,
                metadata={"Software": None} if fmt == "png" else {"Date": None})
    plt.close(fig)
    atomic_write_bytes(p, buf.getvalue())
