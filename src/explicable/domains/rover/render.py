"""Drawing a labelled rover plan: the grid, the rover's path with step numbers, the
resources, storages, observation cells and hidden goals, and each step's label pair."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from explicable.errors import InputError
from explicable.labels.records import Record

from .scenario import Scenario

_ABBREV = {"COLLECT": "C", "STORE": "S", "OBSERVE": "O", "START": "START"}
_ACTION_MARK = {"observe": "obs", "load": "load", "unload": "unload"}


def _short(tasks: frozenset[str]) -> str:
    return "{" + ",".join(_ABBREV.get(t, t) for t in sorted(tasks)) + "}" if tasks else "∅"


def draw(record: Record, path: str | Path, index: int | None = None) -> None:
    """Draw ``record`` (a rover plan, labelled or not) to ``path`` (``.png`` or ``.svg``).

    ``index`` (the record's position in its dataset) is shown in the title.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyArrowPatch, Rectangle

    p = Path(path)
    fmt = p.suffix.lower().lstrip(".")
    if fmt not in ("png", "svg"):
        raise InputError("the picture must be a .png or .svg file", p)
    if record.scenario is None:
        raise InputError(f"record {record.id!r} has no rover scenario to draw")
    sc = Scenario.from_json(record.scenario, record.id)
    w, h = sc.grid

    def xy(name: str) -> tuple[float, float]:
        i = int(name[1:])
        return float(i % w), float(i // w)

    labels = record.labels
    n_rows = len(record.plan) + 1
    fig_h = max(4.0, 0.8 * h + 1.0, 0.22 * n_rows + 1.0)
    fig = plt.figure(figsize=(0.9 * w + 5.2, fig_h))
    ax = fig.add_axes((0.03, 0.05, 0.9 * w / (0.9 * w + 5.2) - 0.01, 0.85))
    ax.set_xlim(-0.5, w - 0.5)
    ax.set_ylim(h - 0.5, -0.5)  # y grows downwards: l0 at the top left
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for i in range(w * h):
        x, y = i % w, i // w
        ax.add_patch(Rectangle((x - 0.5, y - 0.5), 1, 1, fill=False, lw=0.8, color="0.6"))
        ax.text(x - 0.44, y - 0.44, f"l{i}", fontsize=6, color="0.5", va="top", ha="left")
    for x, y in sc.resources:
        ax.add_patch(Rectangle((x - 0.22, y - 0.22), 0.44, 0.44, color="#b5651d", alpha=0.85))
    for x, y in sc.storages:
        ax.add_patch(Rectangle((x - 0.3, y - 0.3), 0.6, 0.6, fill=False, lw=2.2,
                               color="#2e7d32"))
    for x, y in sc.observations:
        ax.plot(x, y, marker="o", ms=16, mfc="none", mec="#6a1b9a", mew=2)
        ax.plot(x, y, marker="o", ms=5, color="#6a1b9a")
    for x, y in sc.hidden:
        ax.plot(x, y, marker="*", ms=16, mfc="none", mec="#c62828", mew=1.5)
    rx, ry = sc.rover
    ax.plot(rx, ry, marker="o", ms=11, color="#1565c0", alpha=0.5)

    # the path: one arrow per navigate, offset when an edge is travelled again
    seen: Counter = Counter()
    actions_at: dict[tuple[float, float], list[str]] = {}
    for step, action in enumerate(record.plan, 1):
        parts = action.strip("() ").split()
        if parts[0] == "navigate" and len(parts) == 3:
            (x0, y0), (x1, y1) = xy(parts[1]), xy(parts[2])
            edge = frozenset(((x0, y0), (x1, y1)))
            k = seen[edge]
            seen[edge] += 1
            off = 0.12 * ((k + 1) // 2) * (1 if k % 2 else -1)
            dx, dy = (off, 0.0) if x0 == x1 else (0.0, off)
            ok = labels is None or bool(labels[step].current)
            color = "#1565c0" if ok else "#d32f2f"
            ax.add_patch(FancyArrowPatch((x0 + dx, y0 + dy), (x1 + dx, y1 + dy),
                                         arrowstyle="-|>", mutation_scale=12, lw=1.6,
                                         color=color, shrinkA=6, shrinkB=6))
            ax.text((x0 + x1) / 2 + dx + (0.08 if x0 == x1 else 0),
                    (y0 + y1) / 2 + dy - (0.08 if y0 == y1 else 0), str(step),
                    fontsize=7, color=color, ha="center", va="center",
                    bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none",
                          "alpha": 0.8})
        elif len(parts) == 2:
            actions_at.setdefault(xy(parts[1]), []).append(
                f"{step}:{_ACTION_MARK.get(parts[0], parts[0])}")
    for (x, y), marks in actions_at.items():
        ax.text(x, y + 0.36, " ".join(marks), fontsize=6.5, ha="center", va="center",
                color="black")

    title = record.id + (f" (#{index})" if index is not None else "")
    ax.set_title(title, fontsize=9)

    # the label table
    tx = fig.add_axes((0.9 * w / (0.9 * w + 5.2) + 0.02, 0.05, 0.97
                       - 0.9 * w / (0.9 * w + 5.2), 0.85))
    tx.axis("off")
    rows = [("0", "(a0)", labels[0] if labels else None)]
    rows += [(str(i), a, labels[i] if labels else None) for i, a in enumerate(record.plan, 1)]
    line_h = min(0.06, 1.0 / max(n_rows + 1, 1))
    tx.text(0.0, 1.0, "step  action                 current / next", fontsize=7,
            family="monospace", va="top", weight="bold")
    for r, (i, action, lp) in enumerate(rows, 1):
        text = f"{i:>3}  {action:<22} "
        if lp is not None:
            text += f"{_short(lp.current)} / {_short(lp.next)}"
        color = "black" if lp is None or lp.current else "#d32f2f"
        tx.text(0.0, 1.0 - r * line_h, text, fontsize=7, family="monospace", va="top",
                color=color)
    legend = ("blue dot: start   brown box: resource   green frame: storage\n"
              "purple eye: observation   red star: hidden goal   red arrow: label ∅")
    fig.text(0.03, 0.01, legend, fontsize=6.5, color="0.3")
    p.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, p, fmt)
    plt.close(fig)


def save_figure(fig, path: Path, fmt: str) -> None:
    """Save a figure atomically and reproducibly (no date stamp, fixed SVG ids)."""
    import io

    import matplotlib

    from explicable.fileio import atomic_write_bytes

    buf = io.BytesIO()
    with matplotlib.rc_context({"svg.hashsalt": "explicable", "svg.fonttype": "path"}):
        metadata = {"Date": None} if fmt == "svg" else {"Software": None}
        fig.savefig(buf, format=fmt, dpi=150, metadata=metadata)
    atomic_write_bytes(path, buf.getvalue())
