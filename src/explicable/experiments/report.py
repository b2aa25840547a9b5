"""``report.md``: each experiment's numbers beside the paper's, the tests and the plots.

:func:`render` turns the results object (``interfaces.md`` schema) and a few facts about
the run (sizes, wall times, FF-EXPD weights and fallbacks) into Markdown. The paper's
numbers are those of spec section 7; the issue's targets are checked line by line.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from explicable.experiments.plots import PAPER_E5_EXPD, PAPER_E5_FF
from explicable.experiments.stats import stars

PAPER = {
    "E1": "ratios θ_CRF/θ* and β_CRF/β* generally within 50-150 %, flat in k "
          "(train 1,000 plans with 1-3 hidden goals; 100 test plans per k = 1..6).",
    "E2": "similar at small k, diverging as k grows; θ significant at 0.001 except k = 1; "
          "β significant at 0.01 at k = 3, 5, 6 (model from 1,900 plans; 50 public goals "
          "× 20 problems per k).",
    "E3": "θ significantly higher in every trial; β higher, less significant "
          "(6 trials × 100 problems, max 6 hidden goals, kept when FF's predicted θ < 0.85).",
    "E4": "both θ and β significantly higher in every trial (as E3).",
    "E5": "FF 21.9-24.1 steps, FF-EXPD 23.4-26.3 (about 10 % longer).",
    "E6": "explicable actions 77.8 % (OPT) vs 97.3 % (FF-EXPD); mean θ 0.78 vs 0.98; "
          "p < 0.001 (13 people; here the simulated human of spec 3.3).",
}


def _f(x: Any, digits: int = 3) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    return f"{x:.{digits}f}"


def _p(p: float | None) -> str:
    if p is None:
        return "–"
    s = f"{p:.1e}" if p < 0.001 else f"{p:.3f}"
    return s + (" " + stars(p) if stars(p) else "")


def _pct(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def _table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(" --- " for _ in header) + "|"]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


def _check(ok: bool | None) -> str:
    return "–" if ok is None else ("met" if ok else "**not met**")


def _e1(rows: list[dict]) -> list[str]:
    out = _table(["k", "n", "skipped", "θ ratio (mean ± std)", "β ratio (mean ± std)",
                  "label accuracy"],
                 [[str(r["k"]), str(r["n"]), str(r["n_skipped"]),
                   f"{_f(r['theta_ratio_mean'])} ± {_f(r['theta_ratio_std'])}",
                   f"{_f(r['beta_ratio_mean'])} ± {_f(r['beta_ratio_std'])}",
                   _f(r["label_accuracy"])] for r in rows])
    inside = [r for r in rows if all(
        r[f"{m}_ratio_mean"] is not None and 0.5 <= r[f"{m}_ratio_mean"] <= 1.5
        for m in ("theta", "beta"))]
    out += ["", f"Mean ratios within 50-150 % at {len(inside)} of {len(rows)} values of k."]
    return out


def _e2(rows: list[dict]) -> list[str]:
    out = _table(["k", "goals", "θ EXPD", "θ RAND", "θ ORACLE", "p (θ)", "β EXPD", "β RAND",
                  "β ORACLE", "p (β)"],
                 [[str(r["k"]), str(r["n_goals"]), _f(r["expd_theta"]), _f(r["rand_theta"]),
                   _f(r["oracle_theta"]), _p(r["p_theta"]), _f(r["expd_beta"]),
                   _f(r["rand_beta"]), _f(r["oracle_beta"]), _p(r["p_beta"])] for r in rows])
    big = [r for r in rows if r["k"] >= 2]
    sig = all(r["p_theta"] is not None and r["p_theta"] < 0.01
              and r["expd_theta"] > r["rand_theta"] for r in big) if big else None
    near = all(r["expd_theta"] is not None and r["oracle_theta"]
               and r["expd_theta"] >= 0.95 * r["oracle_theta"] for r in big) if big else None
    out += ["", "Targets (issue 5):", "",
            f"* EXPD θ above RAND with p < 0.01 for every k ≥ 2: {_check(sig)}",
            f"* EXPD θ within 5 % of ORACLE for every k ≥ 2: {_check(near)}"]
    return out


def _trials(rows: list[dict], beta_target: bool) -> list[str]:
    out = _table(["trial", "kept", "θ FF", "θ FF-EXPD", "p (θ)", "β FF", "β FF-EXPD",
                  "p (β)", "θ oracle", "β oracle", "time FF (s)", "time FF-EXPD (s)"],
                 [[str(r["trial"]), str(r["n"]), _f(r["ff_theta"]), _f(r["expd_theta"]),
                   _p(r["p_theta"]), _f(r["ff_beta"]), _f(r["expd_beta"]), _p(r["p_beta"]),
                   _f(r["oracle_theta"]), _f(r["oracle_beta"]), _f(r["ff_time_s"], 4),
                   _f(r["expd_time_s"], 4)] for r in rows])
    ok = [r for r in rows if r["n"]]

    def every(cond: Any) -> bool | None:
        return all(cond(r) for r in ok) if ok else None

    out += ["", "Targets (issue 5):", "",
            "* FF-EXPD θ above FF with p < 0.001 in every trial: " + _check(every(
                lambda r: r["p_theta"] is not None and r["p_theta"] < 0.001
                and r["expd_theta"] > r["ff_theta"]))]
    if beta_target:
        out.append("* FF-EXPD β above FF with p < 0.001 in every trial: " + _check(every(
            lambda r: r["p_beta"] is not None and r["p_beta"] < 0.001
            and r["expd_beta"] > r["ff_beta"])))
    # the variant's own measure against the oracle's best of it: θ for E3, β for E4
    m, sym = ("beta", "β") if beta_target else ("theta", "θ")
    n = sum(r["n"] for r in ok)
    ex_mean = sum(r[f"expd_{m}"] * r["n"] for r in ok) / n if n else None
    or_mean = sum(r[f"oracle_{m}"] * r["n"] for r in ok) / n if n else None
    out.append(f"* FF-EXPD {sym} at or above the oracle's on average ({_f(ex_mean, 4)} vs "
               f"{_f(or_mean, 4)} over the {n} kept problems): "
               + _check(None if not n else ex_mean >= or_mean - 1e-9))
    out.append("* FF-EXPD search time at most 5× FF's in every trial: " + _check(every(
        lambda r: r["expd_time_s"] <= 5 * r["ff_time_s"])))
    return out


def _e5(rows: list[dict]) -> list[str]:
    body = []
    for r in rows:
        t = r["trial"]
        paper = (f"{PAPER_E5_FF[t - 1]} / {PAPER_E5_EXPD[t - 1]}" if t <= len(PAPER_E5_FF)
                 else "–")
        longer = (r["expd_steps"] / r["ff_steps"] - 1) if r["n"] and r["ff_steps"] else None
        body.append([str(t), str(r["n"]), _f(r["ff_steps"], 1), _f(r["expd_steps"], 1),
                     _pct(longer), paper])
    out = _table(["trial", "kept", "FF steps", "FF-EXPD steps", "longer by",
                  "paper FF / FF-EXPD"], body)
    ff = [r["ff_steps"] * r["n"] for r in rows if r["n"]]
    ex = [r["expd_steps"] * r["n"] for r in rows if r["n"]]
    ratio = sum(ex) / sum(ff) - 1 if ff and sum(ff) else None
    how = "longer" if ratio is None or ratio >= 0 else "shorter"
    size = ratio if ratio is None or ratio >= 0 else -ratio
    out += ["", f"Over all kept problems FF-EXPD's plans are {_pct(size)} {how} than FF's "
                f"(target: at most 10 % longer: "
                f"{_check(None if ratio is None else ratio <= 0.10)})."]
    return out


def _e6(s: dict, problems: list[dict]) -> list[str]:
    out = _table(["", "OPT", "FF-EXPD", "paper OPT", "paper FF-EXPD"],
                 [["explicable actions", _pct(s["opt_explicable_share"]),
                   _pct(s["expd_explicable_share"]), "77.8 %", "97.3 %"],
                  ["mean θ", _f(s["opt_theta"]), _f(s["expd_theta"]), "0.78", "0.98"],
                  ["mean cost", _f(s["opt_cost"], 2), _f(s["expd_cost"], 2), "–", "–"]])
    out += ["", f"Paired t-test of θ over the {s['n_problems']} problems: p = {_p(s['p_theta'])}"
                " (paper: p < 0.001).", ""]
    if problems:
        out += _table(["problem", "h", "blocks", "OPT plan (θ, cost)", "FF-EXPD plan (θ, cost)"],
                      [[p["problem"], str(p["height"]), str(p["blocks"]),
                        f"{p['opt_plan']} ({_f(p['opt_theta'], 2)}, {p['opt_cost']})",
                        f"{p['expd_plan']} ({_f(p['expd_theta'], 2)}, {p['expd_cost']})"]
                       for p in problems])
    share = s["expd_explicable_share"]
    out += ["", "Target (issue 5): FF-EXPD at least 97 % explicable actions: "
            + _check(None if share is None else share >= 0.97)]
    return out


def render(results: Mapping[str, Any], info: Mapping[str, Any]) -> str:
    """The Markdown report of a run. ``info``: ``sizes`` (dict), ``wall_s`` (per
    experiment), ``plots`` (experiment -> file name), ``weights``, ``fallbacks``,
    ``e6_problems`` (rows), ``backend``, ``total_s``."""
    s = results["settings"]
    plots = info.get("plots", {})
    walls = info.get("wall_s", {})
    lines = ["# explicable: reproduction of the paper's evaluation", "",
             f"Run: {info.get('preset') or ('quick' if s['quick'] else 'full')} sizes, "
             f"seed {s['seed']}, "
             f"{s['jobs']} job(s) ({info.get('backend', 'serial')}); total wall time "
             f"{_f(info.get('total_s'), 1)} s. All measures of plans are ground truth "
             "(the simulated humans of spec 3.2 and 3.3) unless called predicted. "
             "Tests are two-sided t-tests (paired where the samples pair); "
             "\\* p < 0.05, \\*\\* p < 0.01, \\*\\*\\* p < 0.001.", ""]
    sections = [
        ("E1", "E1 — prediction of θ and β by the learned model",
         lambda: _e1(results["E1"])),
        ("E2", "E2 — EXPD-SELECT vs RAND-SELECT (and ORACLE-SELECT)",
         lambda: _e2(results["E2"])),
        ("E3", "E3 — FF vs FF-EXPD, θ only", lambda: _trials(results["E3"], False)),
        ("E4", "E4 — FF vs FF-EXPD, β only", lambda: _trials(results["E4"], True)),
        ("E5", "E5 — plan length of E4", lambda: _e5(results["E4"])),
        ("E6", "E6 — blocks world, OPT vs FF-EXPD",
         lambda: _e6(results["E6"], info.get("e6_problems", []))),
    ]
    for key, title, body in sections:
        data_key = "E4" if key == "E5" else key
        if data_key not in results or (key == "E5" and "E5" not in info.get("ran", ())):
            continue
        lines += [f"## {title}", "", f"Paper: {PAPER[key]}", ""]
        if key in walls:
            lines += [f"Wall time: {_f(walls[key], 1)} s.", ""]
        if key in info.get("weights", {}):
            search = info.get("search", {}).get(key, {})
            look = search.get("lookahead")
            ahead = {True: "hill-climbing also scores a node by its best helpful child's "
                           "rollout (the lookahead)",
                     False: "no lookahead (to stay within 5× FF's search time)",
                     None: "the lookahead where there are rollouts"}[look]
            if look and search.get("fallback_lookahead"):
                ahead += ", in the complete fallback search too"
            if search.get("policies", 1) > 1:
                ahead += (f"; each node's own completion is the best of {search['policies']} "
                          "rollout policies (operator order and its reverse as the last "
                          "tie-break)")
            lines += [f"FF-EXPD weights: `{info['weights'][key]}`; the plan so far is "
                      "completed by a rollout down the exact distance tables (by FF's "
                      "relaxed plan where there are none, as with the blocks world's "
                      f"costs); {ahead}; fallbacks to FF's/OPT's plan (no FF-EXPD plan "
                      f"within the limits): {info.get('fallbacks', {}).get(key, 0)}.", ""]
        lines += body()
        if key in plots:
            lines += ["", f"![{key}]({plots[key]})"]
        lines.append("")
    trained = [(k, v) for k, v in walls.items() if "model" in k]
    if trained:
        lines += ["## Models", "", "E1 trains its own models (its sizes); E2-E5 share one "
                  "rover model and E6 uses a blocks model, both trained once in this run and "
                  "saved under `models/`.", ""]
        lines += [f"* {k}: trained in {_f(v, 1)} s" for k, v in trained]
        lines.append("")
    sizes = info.get("sizes")
    if sizes:
        lines += ["## Sizes of this run", ""]
        lines += _table(["setting", "value"], [[k, f"`{v}`"] for k, v in sizes.items()])
        lines.append("")
    return "\n".join(lines)
