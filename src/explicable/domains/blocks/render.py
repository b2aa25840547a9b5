"""Drawing a labelled blocks-world plan: the stacks after each step, with its label.

One panel per state ``s_0 .. s_N``: the stacks on the table (heavy blocks shaded and
hatched), the block in the robot's hand above them, the action that led there and its
label pair (green when the human can explain it, red when not). PNG or SVG, chosen by the
file's suffix; written atomically.
"""

from __future__ import annotations

import io
import math
from pathlib import Path

from explicable.domains.blocks.scenario import Scenario, domain_text, stacks_of_atoms
from explicable.errors import InputError
from explicable.fileio import atomic_write_bytes
from explicable.labels.measures import theta
from explicable.labels.records import Record
from explicable.model.ground import ground_texts
from explicable.model.simulate import trajectory

_FORMATS = {".png": "png", ".svg": "svg"}
_COLUMNS = 5
_LIGHT = "#f4d58d"
_HEAVY = "#5b6770"


def states_of(record: Record) -> list[tuple[list[list[str]], str | None]]:
    """``(stacks, held block)`` of each state ``s_0 .. s_N`` of the record's plan."""
    if not record.problem:
        raise InputError(f"record {record.id!r} has no problem to draw")
    task = ground_texts(domain_text(), record.problem, problem_name=f"record {record.id}")
    states = trajectory(task, record.plan, where=f"record {record.id}")
    return [stacks_of_atoms(task.atoms(s)) for s in states]


def table_slots(states: list[tuple[list[list[str]], str | None]],
                first: list[list[str]] | None = None) -> list[dict[int, list[str]]]:
    """The stacks of each state by table position: a stack keeps its place while its
    bottom block stays on the table; a block put down takes the leftmost free place.
    ``first`` orders the initial stacks (default: as in ``states[0]``)."""
    out = []
    slot_of: dict[str, int] = {}
    for k, (stacks, _) in enumerate(states):
        if k == 0 and first is not None:
            known = {s[0]: s for s in stacks}
            stacks = [known[s[0]] for s in first if s and s[0] in known] + \
                [s for s in stacks if s[0] not in {f[0] for f in first if f}]
        slots: dict[int, list[str]] = {}
        bottoms = {s[0] for s in stacks}
        slot_of = {b: i for b, i in slot_of.items() if b in bottoms}
        for s in stacks:
            if s[0] in slot_of:
                slots[slot_of[s[0]]] = s
        for s in stacks:
            if s[0] not in slot_of:
                i = 0
                while i in slots:
                    i += 1
                slot_of[s[0]] = i
                slots[i] = s
        out.append(slots)
    return out


def _box(ax, x: float, y: float, block: str, heavy: bool) -> None:
    from matplotlib.patches import Rectangle

    ax.add_patch(Rectangle((x, y), 0.9, 0.9, facecolor=_HEAVY if heavy else _LIGHT,
                           edgecolor="black", hatch="//" if heavy else None, lw=1))
    ax.text(x + 0.45, y + 0.45, block, ha="center", va="center", fontsize=8,
            color="white" if heavy else "black", weight="bold")


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record`` (a blocks-world plan) step by step into ``path`` (``.png``/``.svg``);
    ``index`` (the record's position in its data set) is shown in the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    p = Path(path)
    fmt = _FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise InputError("the picture must be a .png or .svg file", p)
    scenario = Scenario.from_json(record.scenario) if record.scenario else None
    heavy = scenario.heavy if scenario else frozenset()
    states = states_of(record)
    labels = record.labels or []
    n = len(states)
    cols = min(_COLUMNS, n)
    rows = math.ceil(n / cols)
    first = [list(st) for st in scenario.stacks] if scenario else None
    slots = table_slots(states, first)
    tallest = max(max((len(s) for s in stacks), default=0) for stacks, _ in states)
    width = max(max(sl, default=0) for sl in slots) + 2
    fig, axes = plt.subplots(rows, cols, figsize=(0.55 * width * cols + 0.4 * cols,
                                                  0.5 * (tallest + 3) * rows + 0.4),
                             squeeze=False)
    for k, ax in enumerate(axes.flat):
        ax.set_axis_off()
        if k >= n:
            continue
        held = states[k][1]
        ax.set_xlim(-0.3, width + 0.3)
        ax.set_ylim(-0.2, tallest + 2.6)
        ax.set_aspect("equal")
        ax.plot([-0.2, width + 0.2], [0, 0], color="black", lw=1.5)

        for i, stack in slots[k].items():
            for j, b in enumerate(stack):
                _box(ax, i + 0.05, j, b, b in heavy)
        hand_y = tallest + 1.3
        ax.plot([width - 0.55, width - 0.55], [hand_y + 0.9, hand_y + 1.3], color="gray", lw=2)
        if held:
            _box(ax, width - 1.0, hand_y, held, held in heavy)
        action = "start" if k == 0 else record.plan[k - 1]
        if k < len(labels):
            lp = labels[k]
            ax.text(-0.2, tallest + 2.4, lp.key(), ha="left", va="top", fontsize=9,
                    color="#1a7f37" if lp.current else "#c62828", weight="bold")
        ax.set_title(f"{k}: {action}", fontsize=9)
    head = f"{record.id}" + (f" (#{index})" if index is not None else "")
    if scenario:
        head += f" - tower of {scenario.height}, heavy blocks shaded (lift cost " \
                f"{scenario.heavy_cost})"
    if labels:
        head += f", θ = {theta(labels):.2f}"
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else None)
    plt.close(fig)
    atomic_write_bytes(p, buf.getvalue())
