"""``report.md``: each experiment's numbers beside the paper's, the tests and the plots.

:func:`render` puts the experiments' report sections (each experiment module writes its
own, :meth:`explicable.experiments.protocol.Experiment.sections`) together with a few facts
about the run (sizes, wall times, FF-EXPD's settings) into Markdown; the formatting helpers
(:func:`fmt`, :func:`fmt_p`, :func:`pct`, :func:`table`, :func:`check`) serve the sections.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from explicable.experiments.protocol import Section
from explicable.experiments.stats import stars
from explicable.synthesis.improve import PRIVATE_WEIGHTS


def fmt(x: Any, digits: int = 3) -> str:
    """A number for a table: ``digits`` decimals, ``–`` for None, yes/no for a bool."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}f}"


def fmt_p(p: float | None) -> str:
    """A p value with its significance stars."""
    if p is None:
        return "–"
    s = f"{p:.1e}" if p < 0.001 else f"{p:.3f}"
    return s + (" " + stars(p) if stars(p) else "")


def pct(x: float | None) -> str:
    """A share as a percentage."""
    return "–" if x is None else f"{100 * x:.1f} %"


def table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    """A Markdown table."""
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def check(ok: bool | None) -> str:
    """A target's verdict: met, **not met**, or – (not measurable)."""
    return "–" if ok is None else ("met" if ok else "**not met**")


def expd_settings(facts: Mapping[str, Any]) -> list[str]:
    """The paragraph on FF-EXPD's settings of an experiment whose facts have ``weights``
    (and ``search``, ``fallbacks``)."""
    search = facts.get("search", {})
    look = search.get("lookahead")
    ahead = {True: "hill-climbing also scores a node by its best helpful child's "
                   "rollout (the lookahead)",
             False: "no lookahead",
             None: "the lookahead where there are rollouts"}[look]
    if look and search.get("fallback_lookahead"):
        ahead += ", in the complete fallback search too"
    if search.get("policies", 1) > 1:
        ahead += (f"; each node's own completion is the best of {search['policies']} "
                  "rollout policies (operator order and its reverse as the last "
                  "tie-break)")
    alts = search.get("alternatives") or ()
    if alts:
        ahead += (f"; then {len(alts)} more search(es) with the same rollouts "
                  f"(`{list(alts)}`; detours: every applicable action a candidate), the "
                  "plan of highest predicted θ within 1.25× the first plan's cost kept")
    if search.get("improve_rounds"):
        weights = search.get("improve_weights", PRIVATE_WEIGHTS)
        also = (" and by rollouts weighing the hidden goals by "
                f"{', '.join(f'{w:g}' for w in weights)}") if weights else ""
        ahead += (f"; each plan improved first (at most {search['improve_rounds']} rounds "
                  f"of one-step deviations completed by the search's rollouts{also}, "
                  "within 1.25× the first plan's cost, no plan with a removable action)")
    if search.get("beam_width"):
        ahead += (f"; a beam search of width {search['beam_width']} over plan prefixes "
                  "(each scored by the predicted θ of prefix + rollout) adds its plan to the "
                  "choice")
    if search.get("optimal_plans"):
        slack = search.get("optimal_slack") or 0
        within = f"plans at most {slack:g} costlier than optimal" if slack else "optimal plans"
        ahead += (f"; the plan of highest predicted θ among at most "
                  f"{search['optimal_plans']} {within} (from an A* over the exact distance "
                  "tables) joins it")
    return [f"FF-EXPD weights: `{facts['weights']}`; the plan so far is "
            "completed by a rollout down the exact distance tables (priced in the "
            "agent's costs where actions have costs; by FF's relaxed plan where there "
            f"are no tables); {ahead}; fallbacks to FF's/OPT's plan (no FF-EXPD plan "
            f"within the limits): {facts.get('fallbacks', 0)}.", ""]


def render(results: Mapping[str, Any], info: Mapping[str, Any],
           sections: Sequence[Section]) -> str:
    """The Markdown report of a run: a header, the experiments' ``sections``, the models'
    training times and the sizes. ``info``: ``sizes`` (dict), ``wall_s`` (per experiment
    or preparation), ``plots`` (experiment -> file name), ``experiments`` (experiment ->
    its facts; those with ``weights`` get :func:`expd_settings`), ``preset``,
    ``backend``, ``total_s``."""
    s = results["settings"]
    plots = info.get("plots", {})
    walls = info.get("wall_s", {})
    facts = info.get("experiments", {})
    lines = ["# explicable: reproduction of the paper's evaluation", "",
             f"Run: {info.get('preset') or ('quick' if s['quick'] else 'full')} sizes, "
             f"seed {s['seed']}, "
             f"{s['jobs']} job(s) ({info.get('backend', 'serial')}); total wall time "
             f"{fmt(info.get('total_s'), 1)} s. All measures of plans are ground truth "
             "(the simulated humans of spec 3.2 and 3.3) unless called predicted. "
             "Tests are two-sided t-tests (paired where the samples pair); "
             "\\* p < 0.05, \\*\\* p < 0.01, \\*\\*\\* p < 0.001.", ""]
    for sec in sections:
        key = sec.name
        lines += [f"## {sec.title}", "", f"Paper: {sec.paper}", ""]
        if key in walls:
            lines += [f"Wall time: {fmt(walls[key], 1)} s.", ""]
        if "weights" in facts.get(key, {}):
            lines += expd_settings(facts[key])
        lines += sec.lines
        if key in plots:
            lines += ["", f"![{key}]({plots[key]})"]
        lines.append("")
    trained = [(k, v) for k, v in walls.items() if "model" in k]
    if trained:
        lines += ["## Models", "", "E1 trains its own models (its sizes; the quick run's E1 "
                  "measures the rover model instead); E2-E5 share one rover model and E6 "
                  "uses a blocks model, both trained once in this run and saved under "
                  "`models/`.", ""]
        lines += [f"* {k}: trained in {fmt(v, 1)} s" for k, v in trained]
        lines.append("")
    sizes = info.get("sizes")
    if sizes:
        lines += ["## Sizes of this run", ""]
        lines += table(["setting", "value"], [[k, f"`{v}`"] for k, v in sizes.items()])
        lines.append("")
    return "\n".join(lines)


#: why FF-EXPD's search takes many times FF's (the reports of E3, E4 and E7)
SLOWER = ("FF-EXPD's time: FF's relaxed plans are compiled (numba) and its whole search "
          "costs about as much as labelling twenty new states; FF-EXPD labels every state "
          "its rollouts, its choice among the plans within the slack and its improvement "
          "meet (features, label scores, a Viterbi step, in Python): about 170 a rover "
          "problem in its first search, about 1,600 in E3's setting "
          "(`benchmarks/bench_expd.py --variant E3-first E3-detours E3-optimal E3`, "
          "docs/results.md, \"Where the time goes\").")
