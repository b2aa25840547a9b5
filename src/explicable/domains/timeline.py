"""A picture of any domain's labelled plan: a timeline of its actions with their labels.

One column a step ``a_1 .. a_N`` (the action's name below it) and one lane a task of the
record's vocabulary: a filled cell where the task is in the action's current label, a ring
where it is in the next label, and a red cell in the bottom lane where the current label is
empty (an action the human cannot explain). The title gives the record's id, θ and β.
Needs no drawing of the domain's states, so it serves every PDDL domain. PNG or SVG, chosen
by the file's suffix; written atomically.
"""

from __future__ import annotations

import io
from pathlib import Path

from explicable.errors import InputError
from explicable.fileio import atomic_write_bytes
from explicable.labels.measures import beta, theta
from explicable.labels.records import Record

_FORMATS = {".png": "png", ".svg": "svg"}
_EXPLAINED = "#1a7f37"
_UNEXPLAINED = "#c62828"
#: the lane of actions with an empty current label
NONE_LANE = "(none)"


def lanes(record: Record) -> list[str]:
    """The timeline's lanes, top to bottom: the record's tasks, then :data:`NONE_LANE`."""
    return [*record.tasks, NONE_LANE]


def cells(record: Record) -> list[tuple[int, str, str]]:
    """``(step, lane, kind)`` of each mark, ``kind`` ``current``, ``next`` or ``none``."""
    out = []
    for step, lp in enumerate((record.labels or [])[1:], 1):
        if not lp.current:
            out.append((step, NONE_LANE, "none"))
        out += [(step, t, "current") for t in sorted(lp.current)]
        out += [(step, t, "next") for t in sorted(lp.next)]
    return out


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record``'s plan as a timeline into ``path`` (``.png``/``.svg``); ``index``
    (its position in the dataset) is shown in the title. An unlabelled plan is drawn
    with its actions only."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    p = Path(path)
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise InputError("the picture must be a .png or .svg file", p)
    n = len(record.plan)
    names = lanes(record)
    row = {t: len(names) - 1 - i for i, t in enumerate(names)}
    longest = max((len(a) for a in record.plan), default=10)
    fig, ax = plt.subplots(figsize=(max(6.5, 0.42 * n + 0.09 * max(map(len, names)) + 1),
                                    0.4 * len(names) + 0.07 * longest + 1.2))
    for t, y in row.items():
        ax.axhline(y + 0.5, color="#dddddd", lw=0.8)
        ax.text(0.3, y, t, ha="right", va="center", fontsize=8)
    for step, lane, kind in cells(record):
        y = row.get(lane)
        if y is None:
            continue
        if kind == "current":
            ax.add_patch(Rectangle((step - 0.4, y - 0.35), 0.8, 0.7, color=_EXPLAINED))
        elif kind == "none":
            ax.add_patch(Rectangle((step - 0.4, y - 0.35), 0.8, 0.7, color=_UNEXPLAINED))
        else:
            ax.scatter([step], [y], s=70, marker="o", facecolors="none",
                       edgecolors="#1f4e9c", linewidths=1.5, zorder=3)
    ax.set_xlim(-0.2 - 0.09 * max(len(t) for t in names), n + 0.6)
    ax.set_ylim(-0.6, len(names) - 0.4)
    ax.set_xticks(range(1, n + 1))
    ax.set_xticklabels([f"{i} {a}" for i, a in enumerate(record.plan, 1)], rotation=70,
                       ha="right", fontsize=7)
    ax.set_yticks([])
    for side in ("top", "right", "left"):
        ax.spines[side].set_visible(False)
    head = record.id + (f" (#{index})" if index is not None else "")
    if record.labels:
        head += (f": θ = {theta(record.labels):.2f}, β = {beta(record.labels):.2f}\n"
                 "filled: current label, ring: next label, red: no task explains the action")
    else:
        head += ": unlabelled"
    ax.set_title(head, fontsize=9)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else None)
    plt.close(fig)
    atomic_write_bytes(p, buf.getvalue())
