"""The figures of the evaluation, one PNG per figure of the paper (matplotlib, Agg).

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no
pyplot state, safe in worker processes) and saved without a timestamp or software tag, so
the same numbers give the same bytes. Each function takes the rows of the results schema
(``interfaces.md``) and writes one file.
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from explicable.experiments.stats import stars
from explicable.fileio import atomic_write_bytes

#: the paper's plan lengths of E5 (Table I), trials 1..6
PAPER_E5_FF = (21.9, 24.0, 24.1, 23.9, 22.1, 22.4)
PAPER_E5_EXPD = (23.5, 26.3, 25.2, 24.0, 23.4, 25.0)

_COLORS = {"ff": "#7f7f7f", "opt": "#7f7f7f", "expd": "#1f77b4", "rand": "#ff7f0e",
           "oracle": "#2ca02c", "topk": "#9467bd", "theta": "#1f77b4", "beta": "#d62728"}


def save_figure(fig: Figure, path: Path) -> None:
    """Save ``fig`` as PNG to ``path`` (atomically, no timestamp: same numbers, same
    bytes)."""
    _save(fig, path)


def _save(fig: Figure, path: Path) -> None:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    atomic_write_bytes(path, buf.getvalue())


def _v(x: Any) -> float:
    return float("nan") if x is None else float(x)


def plot_e1(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """E1: predicted / ground-truth ratios of θ and β (mean ± std) by the maximum number
    of hidden goals ``k``, with the paper's 50-150 % band."""
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    ks = [r["k"] for r in rows]
    ax.axhspan(0.5, 1.5, color="#eeeeee", label="paper: 50-150 %")
    ax.axhline(1.0, color="black", lw=0.8)
    for m, dx in (("theta", -0.06), ("beta", 0.06)):
        ax.errorbar([k + dx for k in ks], [_v(r[f"{m}_ratio_mean"]) for r in rows],
                    yerr=[_v(r[f"{m}_ratio_std"]) for r in rows], marker="o", capsize=3,
                    color=_COLORS[m], label=f"{'θ' if m == 'theta' else 'β'}$_{{CRF}}$ / "
                                            f"{'θ' if m == 'theta' else 'β'}*")
    ax.set_xlabel("maximum number of hidden goals k")
    ax.set_ylabel("predicted / ground truth")
    ax.set_xticks(ks)
    ax.set_title("E1: prediction of θ and β by the learned model")
    ax.legend(loc="best", fontsize=8)
    _save(fig, path)


def plot_e2(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """E2: ground-truth θ (left) and β (right) of the plans chosen by EXPD-SELECT,
    RAND-SELECT and ORACLE-SELECT, by ``k``; stars mark EXPD vs RAND significance."""
    fig = Figure(figsize=(10, 4))
    ks = [r["k"] for r in rows]
    for i, m in enumerate(("theta", "beta")):
        ax = fig.add_subplot(1, 2, i + 1)
        for sel, label in (("expd", "EXPD-SELECT"), ("rand", "RAND-SELECT"),
                           ("oracle", "ORACLE-SELECT")):
            ax.plot(ks, [_v(r[f"{sel}_{m}"]) for r in rows], marker="o", label=label,
                    color=_COLORS[sel], ls="--" if sel == "oracle" else "-")
        for r in rows:
            s = stars(r[f"p_{m}"])
            if s:
                ax.annotate(s, (r["k"], _v(r[f"expd_{m}"])), textcoords="offset points",
                            xytext=(0, 6), ha="center", fontsize=8)
        ax.set_xticks(ks)
        ax.set_xlabel("maximum number of hidden goals k")
        ax.set_ylabel(f"ground-truth {'θ' if m == 'theta' else 'β'} of the chosen plan")
        ax.set_title(f"E2: selection by {'θ' if m == 'theta' else 'β'}")
        ax.legend(loc="best", fontsize=8)
    _save(fig, path)


def plot_trials(rows: Sequence[Mapping[str, Any]], path: Path, title: str) -> None:
    """E3 / E4: per trial, mean ground-truth θ (left) and β (right) of FF, FF-EXPD and
    top-k + EXPD-SELECT plans, with the oracle ladder (best of random optimal plans, of all
    optimal plans, within the quality bound) as markers and stars for FF-EXPD's paired
    tests against FF."""
    fig = Figure(figsize=(11, 4.2))
    trials = [r["trial"] for r in rows]
    w = 0.27
    ladder = (("opt", "o", "OPT (a random optimal plan)"),
              ("oracle", "D", "best of random optimal plans"),
              ("oracle_all", "^", "best of all optimal plans"),
              ("oracle_q125", "v", "best within 1.25× optimal cost"))
    for i, m in enumerate(("theta", "beta")):
        ax = fig.add_subplot(1, 2, i + 1)
        ax.bar([t - w for t in trials], [_v(r[f"ff_{m}"]) for r in rows], w,
               label="FF", color=_COLORS["ff"])
        ax.bar(trials, [_v(r[f"expd_{m}"]) for r in rows], w,
               label="FF-EXPD", color=_COLORS["expd"])
        if all(f"topk_{m}" in r for r in rows):
            ax.bar([t + w for t in trials], [_v(r[f"topk_{m}"]) for r in rows], w,
                   label="top-k + EXPD-SELECT", color=_COLORS["topk"])
        for key, marker, label in ladder:
            # β's rungs are K*'s lower bounds (``_lb``)
            k = next((k for k in (f"{key}_{m}", f"{key}_{m}_lb") if all(k in r for r in rows)),
                     None)
            if k is not None:
                ax.plot(trials, [_v(r[k]) for r in rows], marker, color=_COLORS["oracle"],
                        label=label + (" (lower bound)" if k.endswith("_lb") else ""),
                        fillstyle="none")
        for r in rows:
            s = stars(r[f"p_{m}"])
            if s:
                ax.annotate(s, (r["trial"], _v(r[f"expd_{m}"])),
                            textcoords="offset points", xytext=(0, 3), ha="center",
                            fontsize=8)
        ax.set_ylim(0, 1.45)
        ax.set_xticks(trials)
        ax.set_xlabel("trial")
        ax.set_ylabel(f"mean ground-truth {'θ' if m == 'theta' else 'β'}")
        ax.legend(loc="upper center", fontsize=6, ncol=3)
    fig.suptitle(title)
    _save(fig, path)


def plot_e5(rows: Sequence[Mapping[str, Any]], path: Path) -> None:
    """E5: mean plan length per trial of FF and FF-EXPD (β only, the plans of E4), with the
    paper's Table I as markers."""
    fig = Figure(figsize=(6, 4))
    ax = fig.add_subplot()
    trials = [r["trial"] for r in rows]
    w = 0.38
    ax.bar([t - w / 2 for t in trials], [_v(r["ff_steps"]) for r in rows], w, label="FF",
           color=_COLORS["ff"])
    ax.bar([t + w / 2 for t in trials], [_v(r["expd_steps"]) for r in rows], w,
           label="FF-EXPD", color=_COLORS["expd"])
    pt = [t for t in trials if 1 <= t <= len(PAPER_E5_FF)]
    if pt:
        ax.plot([t - w / 2 for t in pt], [PAPER_E5_FF[t - 1] for t in pt], "k_", ms=14,
                mew=2, label="paper FF")
        ax.plot([t + w / 2 for t in pt], [PAPER_E5_EXPD[t - 1] for t in pt], "_",
                color="#08306b", ms=14, mew=2, label="paper FF-EXPD")
    ax.set_xticks(trials)
    ax.set_xlabel("trial")
    ax.set_ylabel("mean plan length (actions)")
    ax.set_title("E5: plan length, FF vs FF-EXPD (β only)")
    ax.legend(loc="lower right", fontsize=7)
    _save(fig, path)


def plot_e6(summary: Mapping[str, Any], problems: Sequence[Mapping[str, Any]],
            path: Path) -> None:
    """E6: ground-truth θ of OPT and FF-EXPD per blocks test problem (left) and the shares
    of explicable actions beside the paper's (right)."""
    fig = Figure(figsize=(10, 4))
    ax = fig.add_subplot(1, 2, 1)
    xs = list(range(1, len(problems) + 1))
    w = 0.38
    ax.bar([x - w / 2 for x in xs], [_v(p["opt_theta"]) for p in problems], w, label="OPT",
           color=_COLORS["opt"])
    ax.bar([x + w / 2 for x in xs], [_v(p["expd_theta"]) for p in problems], w,
           label="FF-EXPD", color=_COLORS["expd"])
    ax.set_xticks(xs)
    ax.set_xticklabels([f"{p['problem'][-2:]}\nh={p['height']}" for p in problems], fontsize=7)
    ax.set_ylim(0, 1.12)
    ax.set_ylabel("ground-truth θ")
    ax.set_title("E6: blocks world, per test problem")
    ax.legend(loc="lower right", fontsize=8)
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.bar([0 - w / 2, 1 - w / 2], [_v(summary["opt_explicable_share"]),
                                     _v(summary["expd_explicable_share"])], w, label="ours",
            color=_COLORS["expd"])
    ax2.bar([0 + w / 2, 1 + w / 2], [0.778, 0.973], w, label="paper (13 people)",
            color="#bbbbbb")
    ax2.set_xticks([0, 1])
    ax2.set_xticklabels(["OPT", "FF-EXPD"])
    ax2.set_ylim(0, 1.12)
    ax2.set_ylabel("share of explicable actions")
    ax2.set_title(f"p = {_fmt_p(summary.get('p_theta'))} (θ, paired)")
    ax2.legend(loc="lower right", fontsize=8)
    _save(fig, path)


def _fmt_p(p: float | None) -> str:
    if p is None:
        return "n/a"
    return f"{p:.2g}"
