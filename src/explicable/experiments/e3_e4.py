"""E3, E4 and E5: FF vs FF-EXPD on rover problems (spec 7).

Each trial draws ``e3_problems`` scenarios with 1..``e3_max_hidden`` hidden goals and
solves each with FF; a problem is *kept* when the model's predicted ``θ`` of FF's plan is
below ``e3_keep_below``. Kept problems are solved again by FF-EXPD with ``θ`` only (E3)
and with ``β`` only (E4), as :data:`SEARCH` sets their search; both see the
same problems, so FF's plan, its labels and the oracle are computed once. All reported
measures are ground truth (the simulated human of spec 3.2); FF vs FF-EXPD are compared by
paired two-sided t-tests over the kept problems. E5 is the plan lengths (``*_steps``) of E4.

The oracle reference is the best ground-truth ``θ`` (and, separately, ``β``) among
``oracle_plans`` uniformly random optimal plans for ``G'``. When FF-EXPD finds no plan
within its limits (expansions, seconds), FF's plan stands in for it (counted as a fallback, so a failure
never helps FF-EXPD).

The oracle ladder (:func:`kstar_plans`, :func:`ladder_task`) adds two rungs from one K* call per kept problem
(:mod:`explicable.search.kstar`: every plan of cost at most ``kstar_quality`` ×
optimal, cheapest first, at most ``kstar_max_plans``): the best of *all* optimal plans
(capped when K* stopped while its plans were still optimal) and the best within
``kstar_quality`` × the optimal cost, over the cheapest ``kstar_candidates`` plans and
every optimal one (a lower bound of the true best when more plans lie within the bound).
The same cheapest ``kstar_candidates`` plans, less those with a removable action
(:func:`explicable.experiments.common.needed_plans`), are the candidates of the second
synthesis method, *top-k + EXPD-SELECT*: the candidate of highest predicted ``θ`` (E3) or
``β`` (E4), its time K*'s plus the check and the model's labelling of the candidates.
"""

from __future__ import annotations

import dataclasses
import random
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

from explicable.datasets.candidates import candidate_records
from explicable.datasets.rover_bound import best_within
from explicable.domains import BUILTIN
from explicable.domains.rover.scenario import (
    TASKS,
    Scenario,
    generate_scenario,
    problem_pddl,
    public_goal,
)
from explicable.domains.rover.solver import random_optimal_plans
from explicable.errors import NoPlanError
from explicable.experiments import plots
from explicable.experiments.common import (
    CachedPredictions,
    ModelRef,
    expd_plan,
    expd_weights,
    ff_plan,
    fresh_problem,
    near_rung,
    needed_plans,
    plan_names,
    predicted,
    rounded,
    rover_record,
    rover_task,
    rover_truth,
    significant,
)
from explicable.experiments.plots import PAPER_E5_EXPD, PAPER_E5_FF
from explicable.experiments.protocol import Context, Outcome, Row, Section
from explicable.experiments.report import SLOWER, check, fmt, fmt_p, pct, table
from explicable.experiments.runner import Executor, Sizes, progress
from explicable.experiments.schema import E3_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.search.kstar import TopPlans, top_plans
from explicable.synthesis import select
from explicable.synthesis.settings import PRESETS

#: the per-problem key that carries a kept problem's scenario from the first pass to K*
SCENARIO = "scenario_json"
#: K* runs at most this many at once (its searches wait on system calls far more than they
#: compute: four at once take about the time of one)
KSTAR_THREADS = 4
#: the paper's results (spec section 7)
PAPER = {
    "E3": "θ significantly higher in every trial; β higher, less significant "
          "(6 trials × 100 problems, max 6 hidden goals, kept when FF's predicted θ < 0.85).",
    "E4": "both θ and β significantly higher in every trial (as E3).",
    "E5": "FF 21.9-24.1 steps, FF-EXPD 23.4-26.3 (about 10 % longer).",
}
#: experiment -> the FF-EXPD weights it uses (explicable.synthesis.ff_expd's θ-only, β-only)
VARIANTS: dict[str, str] = {"E3": "theta", "E4": "beta"}
#: experiment -> how FF-EXPD searches (the options of :func:`explicable.synthesis.ff_expd.solve`),
#: from the named settings :data:`explicable.synthesis.settings.PRESETS`. Both look one step
#: ahead in hill-climbing; E3 also scores each node by a second rollout policy (the reverse
#: tie-break); neither keeps the lookahead in the fallback search. E3 then searches once more
#: with detours, adds the plans at most :data:`~explicable.synthesis.settings.OPTIMAL_SLACK`
#: costlier than optimal of highest predicted θ̂ (:mod:`explicable.synthesis.optimal`),
#: improves every plan by one-step deviations completed by rollouts
#: (:mod:`explicable.synthesis.improve`) and keeps the plan of highest predicted θ̂ within
#: 1.25× the first's cost. The beam search over plan prefixes is left out. The measurements
#: that chose each of these are in docs/results.md, "Why FF-EXPD's settings are what they are".
SEARCH: dict[str, dict[str, Any]] = {"E3": PRESETS["e3"].search_options(),
                                     "E4": PRESETS["e4"].search_options()}


def problem_task(item: tuple[int, int, tuple[str, ...], Sizes, ModelRef, dict],
                 seed: int) -> dict[str, Any]:
    """One problem of a trial: FF, the keep test, FF-EXPD per variant, the oracle."""
    trial, index, variants, sizes, ref, weights = item
    model = ref.get()
    rng = random.Random(seed)
    scn = generate_scenario(rng, max_hidden=sizes.e3_max_hidden, min_hidden=1)
    task = rover_task(scn)
    fresh_problem()
    ff = ff_plan(task)
    plan = plan_names(ff) or []
    rid = f"e3-t{trial}-p{index:03d}"
    t_hat, b_hat = predicted(model, rover_record(scn, plan, rid))
    row: dict[str, Any] = {"trial": trial, "problem": index, "hidden": len(scn.hidden),
                           "ff_pred_theta": t_hat, "ff_pred_beta": b_hat,
                           "kept": t_hat < sizes.e3_keep_below}
    if not row["kept"]:
        return row
    row["ff_theta"], row["ff_beta"] = rover_truth(scn, plan)
    row["ff_steps"], row["ff_time_s"] = len(plan), ff.time_s
    optimal = random_optimal_plans(scn, sizes.oracle_plans, rng)
    oracle = [rover_truth(scn, p) for p in optimal]
    row["oracle_theta"] = max(t for t, _ in oracle)
    row["oracle_beta"] = max(b for _, b in oracle)
    # OPT, the paper's baseline: one uniformly random optimal plan for G' (the first draw)
    row["opt_theta"], row["opt_beta"] = oracle[0]
    row["optimal_steps"] = len(optimal[0])
    row[SCENARIO] = scn.to_json()  # for the ladder's second pass (run pops it)
    goal = public_goal(scn)
    for name in variants:
        fresh_problem()
        res = expd_plan(task, model, goal, weights[name], sizes.expd_time_limit,
                        sizes.expd_node_limit, **SEARCH[name])
        p = plan_names(res)
        pre = name.lower()
        row[f"{pre}_fallback"] = p is None
        if p is None:
            p = plan
        row[f"{pre}_theta"], row[f"{pre}_beta"] = rover_truth(scn, p)
        row[f"{pre}_steps"], row[f"{pre}_time_s"] = len(p), res.time_s
        row[f"{pre}_expanded"] = res.expanded
        row[f"{pre}_cost_ratio"] = len(p) / row["optimal_steps"]
    return row


def kstar_plans(scenario: dict[str, Any], sizes: Sizes, rid: str) -> TopPlans | None:
    """K*'s plans of cost at most ``kstar_quality`` × optimal for a rover scenario (JSON),
    cheapest first (None when its time limit came before its first plan)."""
    text = problem_pddl(Scenario.from_json(scenario))
    try:
        return top_plans(BUILTIN["rover"].read_text(), text, quality=sizes.kstar_quality,
                         max_plans=sizes.kstar_max_plans, time_limit=sizes.kstar_time_limit,
                         domain_name="rover", problem_name=rid)
    except NoPlanError:
        return None


def ladder_task(item: tuple[dict[str, Any], TopPlans | None, Sizes, ModelRef, str],
                seed: int) -> dict[str, Any]:
    """One kept problem's oracle ladder above the random optimal plans and top-k +
    EXPD-SELECT from K*'s plans ``res`` (see the module's description): the per-problem
    columns ``oracle_all_*``, ``oracle_q125_*``, ``kstar_*`` and ``topk_*`` (the θ-chosen
    candidate's as ``topk_e3_*``, the β-chosen one's as ``topk_e4_*``)."""
    scenario, res, sizes, ref, rid = item
    if res is None:  # K*'s time limit before its first plan: the problem has no ladder
        return {"kstar_plans": 0, "kstar_time_limit_hit": True}
    model = ref.get()
    scn = Scenario.from_json(scenario)
    text = problem_pddl(scn)
    best = res.costs[0]
    n_opt = sum(1 for c in res.costs if c == best)
    truth: dict[int, tuple[float, float]] = {}

    def measured(i: int) -> tuple[float, float]:
        if i not in truth:
            truth[i] = rover_truth(scn, res.plans[i])
        return truth[i]

    def best_of(indices: range | list[int], m: int) -> int:  # ties: the cheapest
        return max(indices, key=lambda i: (measured(i)[m], -i))

    out: dict[str, Any] = {"kstar_plans": len(res.plans), "kstar_time_s": res.time_s,
                           "kstar_time_limit_hit": res.time_limit_hit,
                           "kstar_cap_hit": res.cap_hit, "kstar_optimal_cost": best}
    every = range(n_opt)
    out["kstar_optimal_plans"] = n_opt
    out["oracle_all_capped"] = n_opt == len(res.plans) and not res.complete
    out["kstar_all_theta"] = measured(best_of(every, 0))[0]
    out["oracle_all_beta_lb"] = measured(best_of(every, 1))[1]
    near = near_rung(res, n_opt, sizes.kstar_candidates, best_of, measured)
    out["oracle_q125_capped"] = near["oracle_q125_capped"]
    out["kstar_q125_plans"] = near["oracle_q125_plans"]
    out["kstar_q125_theta"] = near["oracle_q125_theta"]
    out["kstar_q125_theta_cost_ratio"] = near["oracle_q125_theta_cost_ratio"]
    out["oracle_q125_beta_lb"] = near["oracle_q125_beta"]
    out["oracle_q125_beta_cost_ratio"] = near["oracle_q125_beta_cost_ratio"]
    # θ's rungs exactly: a complete search over every plan within the bound
    t0 = time.perf_counter()
    exact = best_within(scn, sizes.kstar_quality)
    out["exact_time_s"] = time.perf_counter() - t0
    out["oracle_all_theta"], out["oracle_all_plans"] = exact.optimal_theta, exact.optimal_plans
    out["oracle_q125_theta"], out["oracle_q125_plans"] = exact.theta, exact.plans
    out["oracle_q125_theta_cost_ratio"] = exact.cost / exact.optimal_cost
    out["exact_states"] = exact.states
    # top-k + EXPD-SELECT over the cheapest candidates without a removable action, by
    # predicted θ (E3) and β (E4)
    k = min(sizes.kstar_candidates, len(res.plans))
    fresh_problem()
    t0 = time.perf_counter()
    keep = needed_plans(rover_task(scn), res.plans[:k])
    sub = dataclasses.replace(res, plans=[res.plans[i] for i in keep],
                              costs=[res.costs[i] for i in keep])
    records = candidate_records(sub, domain="rover", problem_text=text, tasks=TASKS,
                                public_goal=public_goal(scn), id_prefix=rid,
                                scenario=scn.to_json())
    memo = CachedPredictions(model)
    memo.time_s = time.perf_counter() - t0
    out["topk_candidates"] = k
    out["topk_needed"] = len(keep)
    for variant, by in (("e3", "theta"), ("e4", "beta")):
        i = keep[select.expd_select(memo, records, by).index]
        t, b = measured(i)
        out[f"topk_{variant}_theta"], out[f"topk_{variant}_beta"] = t, b
        out[f"topk_{variant}_steps"] = len(res.plans[i])
        out[f"topk_{variant}_cost_ratio"] = res.costs[i] / best
    out["topk_select_time_s"] = memo.time_s
    out["topk_time_s"] = res.time_s + memo.time_s
    return out


def _trial_row(trial: int, rows: list[dict[str, Any]], pre: str) -> dict[str, Any]:
    kept = [r for r in rows if r["kept"]]
    out: dict[str, Any] = {"trial": trial, "n": len(kept)}
    for m in ("theta", "beta"):
        ff = [r[f"ff_{m}"] for r in kept]
        ex = [r[f"{pre}_{m}"] for r in kept]
        out[f"ff_{m}"] = rounded(mean(ff))
        out[f"expd_{m}"] = rounded(mean(ex))
        out[f"p_{m}"] = significant(paired_t(ex, ff).p)
    out["ff_steps"] = rounded(mean([r["ff_steps"] for r in kept]), 4)
    out["expd_steps"] = rounded(mean([r[f"{pre}_steps"] for r in kept]), 4)
    out["ff_time_s"] = rounded(mean([r["ff_time_s"] for r in kept]), 5)
    out["expd_time_s"] = rounded(mean([r[f"{pre}_time_s"] for r in kept]), 5)
    out["oracle_theta"] = rounded(mean([r["oracle_theta"] for r in kept]))
    out["oracle_beta"] = rounded(mean([r["oracle_beta"] for r in kept]))
    for m in ("theta", "beta"):
        op = [r[f"opt_{m}"] for r in kept]
        out[f"opt_{m}"] = rounded(mean(op))
        out[f"p_opt_{m}"] = significant(paired_t([r[f"{pre}_{m}"] for r in kept], op).p)
    out["expd_cost_ratio"] = rounded(mean([r[f"{pre}_cost_ratio"] for r in kept]))
    # the oracle ladder (K*) and top-k + EXPD-SELECT against FF-EXPD, over the kept
    # problems K* planned for (all of them unless its time limit came before a plan)
    own = "beta" if pre == "e4" else "theta"
    kept = [r for r in kept if r.get("kstar_plans")]
    for key in ("oracle_all_theta", "oracle_all_beta_lb", "oracle_all_plans",
                "oracle_q125_theta", "oracle_q125_beta_lb", "oracle_q125_plans",
                "kstar_all_theta", "kstar_q125_theta", "kstar_q125_plans", "exact_states"):
        out[key] = rounded(mean([r[key] for r in kept]))
    out["exact_time_s"] = rounded(mean([r["exact_time_s"] for r in kept]), 5)
    out["oracle_all_capped"] = sum(1 for r in kept if r["oracle_all_capped"])
    out["oracle_q125_capped"] = sum(1 for r in kept if r["oracle_q125_capped"])
    out["oracle_q125_cost_ratio"] = rounded(mean(
        [r[f"oracle_q125_{own}_cost_ratio"] for r in kept]))
    # FF-EXPD against the exact rungs of θ, paired over the problems
    ex = [r[f"{pre}_theta"] for r in kept]
    out["p_all_theta"] = significant(paired_t(ex, [r["oracle_all_theta"] for r in kept]).p)
    out["p_q125_theta"] = significant(paired_t(ex, [r["oracle_q125_theta"] for r in kept]).p)
    for m in ("theta", "beta"):
        tk = [r[f"topk_{pre}_{m}"] for r in kept]
        out[f"topk_{m}"] = rounded(mean(tk))
        out[f"p_topk_{m}"] = significant(paired_t(tk, [r[f"{pre}_{m}"] for r in kept]).p)
    out["topk_steps"] = rounded(mean([r[f"topk_{pre}_steps"] for r in kept]), 4)
    out["topk_cost_ratio"] = rounded(mean([r[f"topk_{pre}_cost_ratio"] for r in kept]))
    out["topk_time_s"] = rounded(mean([r["topk_time_s"] for r in kept]), 5)
    return out


def run(ex: Executor, sizes: Sizes, ref: ModelRef, variants: tuple[str, ...],
        weights: dict[str, dict[str, float]] | None = None) -> dict[str, Any]:
    """The rows of ``variants`` (a subset of E3, E4), per-problem tables and fallbacks."""
    weights = {**{v: expd_weights(w) for v, w in VARIANTS.items()}, **(weights or {})}
    per_problem: list[dict[str, Any]] = []
    results: dict[str, list[dict[str, Any]]] = {v: [] for v in variants}
    for trial in range(1, sizes.e3_trials + 1):
        items = [(trial, i, variants, sizes, ref, weights) for i in range(sizes.e3_problems)]
        rows = ex.map(problem_task, items, f"E3E4-t{trial}",
                      f"{'/'.join(variants)} trial {trial}")
        kept = [r for r in rows if r["kept"]]
        rids = [f"e3-t{trial}-p{r['problem']:03d}" for r in kept]
        with ThreadPoolExecutor(max_workers=KSTAR_THREADS) as pool:
            found = list(progress(pool.map(kstar_plans, [r[SCENARIO] for r in kept],
                                           [sizes] * len(kept), rids),
                                  len(kept), f"K* trial {trial}", ex.enabled))
        ladders = ex.map(ladder_task, [(r[SCENARIO], res, sizes, ref, rid) for r, res, rid
                                       in zip(kept, found, rids, strict=True)],
                         f"E3E4-ladder-t{trial}", f"oracle ladder trial {trial}")
        for r, ladder in zip(kept, ladders, strict=True):
            r.update(ladder)
            del r[SCENARIO]
        per_problem += rows
        for v in variants:
            results[v].append(_trial_row(trial, rows, v.lower()))
    fallbacks = {v: sum(1 for r in per_problem if r.get(f"{v.lower()}_fallback"))
                 for v in variants}
    return {"rows": results, "problems": per_problem, "fallbacks": fallbacks,
            "weights": {v: weights[v] for v in variants},
            "search": {v: SEARCH[v] for v in variants}}


def rung_key(rung: str, m: str) -> str:
    """The results key of an oracle rung (``all``, ``q125``) for measure ``m``: θ's rungs
    are exact, β's K*'s lower bounds (``..._lb``)."""
    return f"oracle_{rung}_{m}" + ("_lb" if m == "beta" else "")


#: the pooled comparisons of FF-EXPD's own measure: name -> per-problem key of the other
POOLED = {"FF": "ff_{m}", "OPT": "opt_{m}", "best of all optimal": "oracle_all_{m}",
          "best within 1.25×": "oracle_q125_{m}", "top-k + EXPD-SELECT": "topk_{pre}_{m}"}


def pooled_tests(problems: Sequence[Mapping[str, Any]], pre: str) -> list[dict[str, Any]]:
    """FF-EXPD's own measure (θ for E3, β for E4) against each of :data:`POOLED`, paired
    over every kept problem of the run that has both (the exact rungs of θ only)."""
    m = "beta" if pre == "e4" else "theta"
    out = []
    for name, key in POOLED.items():
        key = key.format(m=m, pre=pre)
        if m == "beta" and key.startswith("oracle_"):
            key += "_lb"
        rows = [r for r in problems if r.get("kept") and r.get(key) is not None
                and r.get(f"{pre}_{m}") is not None]
        ex, other = [r[f"{pre}_{m}"] for r in rows], [r[key] for r in rows]
        t = paired_t(ex, other)
        out.append({"against": name, "measure": m, "n": len(rows),
                    "expd": rounded(mean(ex)), "other": rounded(mean(other)),
                    "p": significant(t.p), "lower_bound": key.endswith("_lb")})
    return out


def pooled_lines(tests: Sequence[Mapping[str, Any]], targets: bool) -> list[str]:
    """The pooled paired tests as a table, and E3's target against OPT."""
    if not tests:
        return []
    sym = "β" if tests[0]["measure"] == "beta" else "θ"
    out = [f"Pooled over every kept problem of the run: FF-EXPD's {sym} against each "
           "baseline, paired two-sided t-tests:", ""]
    out += table(["against", "problems", f"{sym} FF-EXPD", f"{sym} other", "difference", "p"],
                 [[t["against"] + (" (lower bound)" if t["lower_bound"] else ""), str(t["n"]),
                   fmt(t["expd"], 4), fmt(t["other"], 4),
                   fmt(None if t["expd"] is None or t["other"] is None
                       else t["expd"] - t["other"], 4), fmt_p(t["p"])] for t in tests])
    if targets:
        opt = next(t for t in tests if t["against"] == "OPT")
        ok = (None if opt["p"] is None or opt["expd"] is None else
              opt["expd"] > opt["other"] and opt["p"] < 0.001)
        out += ["", "* FF-EXPD θ above OPT (one random optimal plan) with p < 0.001, pooled: "
                + check(ok)]
    return out


def trial_lines(rows: Sequence[Row], beta_target: bool,
                pooled: Sequence[Mapping[str, Any]] = ()) -> list[str]:
    """E3's (``beta_target`` False) or E4's report: the trials' table and the targets."""
    out = table(["trial", "kept", "θ FF", "θ OPT", "θ FF-EXPD", "p (θ vs FF)",
                 "p (θ vs OPT)", "β FF", "β OPT", "β FF-EXPD", "p (β vs FF)", "p (β vs OPT)",
                 "θ oracle", "β oracle", "time FF (s)", "time FF-EXPD (s)"],
                [[str(r["trial"]), str(r["n"]), fmt(r["ff_theta"]), fmt(r["opt_theta"]),
                  fmt(r["expd_theta"]), fmt_p(r["p_theta"]), fmt_p(r["p_opt_theta"]),
                  fmt(r["ff_beta"]), fmt(r["opt_beta"]), fmt(r["expd_beta"]),
                  fmt_p(r["p_beta"]), fmt_p(r["p_opt_beta"]), fmt(r["oracle_theta"]),
                  fmt(r["oracle_beta"]), fmt(r["ff_time_s"], 4), fmt(r["expd_time_s"], 4)]
                 for r in rows])
    out += ["", "OPT: one uniformly random optimal plan for G′ (the paper's OPT; the first "
            "of the oracle's random optimal plans); the oracle: the best of them. p values: "
            "FF-EXPD against FF and against OPT, paired over the trial's kept problems.", ""]
    ok = [r for r in rows if r["n"]]

    def every(cond: Any) -> bool | None:
        return all(cond(r) for r in ok) if ok else None

    out += ["Targets:", "",
            "* FF-EXPD θ above FF with p < 0.001 in every trial: " + check(every(
                lambda r: r["p_theta"] is not None and r["p_theta"] < 0.001
                and r["expd_theta"] > r["ff_theta"]))]
    if beta_target:
        out.append("* FF-EXPD β above FF with p < 0.001 in every trial: " + check(every(
            lambda r: r["p_beta"] is not None and r["p_beta"] < 0.001
            and r["expd_beta"] > r["ff_beta"])))
    # the variant's own measure against the oracle's best of it: θ for E3, β for E4
    m, sym = ("beta", "β") if beta_target else ("theta", "θ")
    n = sum(r["n"] for r in ok)
    ex_mean = sum(r[f"expd_{m}"] * r["n"] for r in ok) / n if n else None
    or_mean = sum(r[f"oracle_{m}"] * r["n"] for r in ok) / n if n else None
    out.append(f"* FF-EXPD {sym} at or above the oracle's on average ({fmt(ex_mean, 4)} vs "
               f"{fmt(or_mean, 4)} over the {n} kept problems): "
               + check(None if not n else ex_mean >= or_mean - 1e-9))
    fast = every(lambda r: r["expd_time_s"] <= 5 * r["ff_time_s"])
    out.append("* FF-EXPD search time at most 5× FF's in every trial: " + check(fast))
    if fast is False:
        out += ["", SLOWER]
    if pooled:
        out += [""] + pooled_lines(pooled, targets=not beta_target)
    if ok and all("oracle_all_theta" in r for r in ok):
        out += [""] + ladder_lines(ok, m, sym, targets=not beta_target)
    return out


def _pooled(rows: Sequence[dict], key: str) -> float | None:
    """The mean of ``key`` over the problems of ``rows`` (trial means weighted by kept)."""
    pairs = [(r[key], r["n"]) for r in rows if r["n"] and r.get(key) is not None]
    n = sum(w for _, w in pairs)
    return sum(v * w for v, w in pairs) / n if n else None


def _count(x: float | None) -> str:
    """A large count for the report: ``5.9e+08``."""
    return "–" if x is None else f"{x:.2g}" if x >= 1e5 else f"{x:,.0f}"


def ladder_lines(rows: list[dict], m: str, sym: str, targets: bool) -> list[str]:
    """The oracle ladder and top-k + EXPD-SELECT beside FF and FF-EXPD; the
    targets are on θ (E3), E4's β is compared the same way without them."""
    exact = m == "theta"
    lb = "" if exact else " (lower bound)"
    out = ["Oracle ladder and top-k + EXPD-SELECT (the cheapest K* plans within 1.25× the "
           "optimal cost without a removable action, chosen by predicted "
           f"{sym}), {sym}" + (" (with targets)" if targets else "") + ":", ""]
    head = ["trial", f"{sym} FF", f"{sym} FF-EXPD", f"{sym} top-k + select",
            "p (top-k vs FF-EXPD)", "best of random optimal", "best of all optimal" + lb,
            "best within 1.25×" + lb]
    if exact:
        head += ["K*'s best within 1.25× (lower bound)", "p (FF-EXPD vs 1.25×)"]
    head += ["cost ratio FF-EXPD", "top-k", "1.25× oracle", "time FF-EXPD (s)",
             "time top-k (s)"]
    body = []
    for r in rows:
        line = [str(r["trial"]), fmt(r[f"ff_{m}"]), fmt(r[f"expd_{m}"]), fmt(r[f"topk_{m}"]),
                fmt_p(r[f"p_topk_{m}"]), fmt(r[f"oracle_{m}"]), fmt(r[rung_key("all", m)]),
                fmt(r[rung_key("q125", m)])]
        if exact:
            line += [fmt(r["kstar_q125_theta"]), fmt_p(r["p_q125_theta"])]
        line += [fmt(r["expd_cost_ratio"]), fmt(r["topk_cost_ratio"]),
                 fmt(r["oracle_q125_cost_ratio"]), fmt(r["expd_time_s"], 4),
                 fmt(r["topk_time_s"], 4)]
        body.append(line)
    out += table(head, body)
    ex, tk = _pooled(rows, f"expd_{m}"), _pooled(rows, f"topk_{m}")
    allopt, near = _pooled(rows, rung_key("all", m)), _pooled(rows, rung_key("q125", m))
    cost = _pooled(rows, "expd_cost_ratio")
    capped = sum(r["oracle_all_capped"] for r in rows)
    capped_near = sum(r["oracle_q125_capped"] for r in rows)
    out += [""]
    if exact:
        out += [f"θ's rungs are exact: a complete search over every plan within the bound "
                f"(`explicable.datasets.rover_bound`; {fmt(_pooled(rows, 'oracle_all_plans'), 1)} "
                f"optimal plans and {_count(_pooled(rows, 'oracle_q125_plans'))} plans within "
                f"1.25× a problem on average, {fmt(_pooled(rows, 'exact_states'), 1)} (state, "
                f"actions left) pairs searched in {fmt(_pooled(rows, 'exact_time_s'), 3)} s). "
                "K*'s best of its cheapest candidates and every optimal plan, the rung as it "
                f"was, is the lower bound beside it ({capped_near} problem(s) where K* had "
                "more plans than it looked at)."]
    else:
        out += [f"β has no exact search (a label counts on the next *different* task): its "
                f"rungs are K*'s, lower bounds ({capped} problem(s) whose optimal plans K*'s "
                f"cap cut short; {capped_near} where K* had more plans within 1.25× than the "
                "cheapest candidates looked at)."]
    out += ["Cost ratios are plan cost / optimal cost (the 1.25× oracle's: of its best "
            "plan); top-k's time is K*'s plus the model's labelling of its candidates.", "",
            f"* FF-EXPD {sym} at or above the best of all optimal plans{lb} on average "
            f"({fmt(ex, 4)} vs {fmt(allopt, 4)}): "
            + (check(None if ex is None or allopt is None else ex >= allopt - 1e-9)
               if targets else "reported"),
            f"* FF-EXPD {sym} at or above the best within 1.25× the optimal cost{lb} "
            f"({fmt(ex, 4)} vs {fmt(near, 4)}) with mean cost at most 1.25× optimal "
            f"({fmt(cost, 3)}): " + (check(None if ex is None or near is None or cost is None
                                          else ex >= near - 1e-9 and cost <= 1.25 + 1e-9)
                                   if targets else "reported"),
            f"* top-k + EXPD-SELECT vs FF-EXPD: {sym} {fmt(tk, 4)} vs {fmt(ex, 4)}; mean time "
            f"{fmt(_pooled(rows, 'topk_time_s'), 4)} s vs {fmt(_pooled(rows, 'expd_time_s'), 4)} "
            "s a problem (reported, no target)"]
    return out


def e5_lines(rows: Sequence[Row]) -> list[str]:
    """E5's report from E4's rows: plan lengths against FF's and the paper's."""
    body = []
    for r in rows:
        t = r["trial"]
        paper = (f"{PAPER_E5_FF[t - 1]} / {PAPER_E5_EXPD[t - 1]}" if t <= len(PAPER_E5_FF)
                 else "–")
        longer = (r["expd_steps"] / r["ff_steps"] - 1) if r["n"] and r["ff_steps"] else None
        body.append([str(t), str(r["n"]), fmt(r["ff_steps"], 1), fmt(r["expd_steps"], 1),
                     pct(longer), paper])
    out = table(["trial", "kept", "FF steps", "FF-EXPD steps", "longer by",
                  "paper FF / FF-EXPD"], body)
    ff = [r["ff_steps"] * r["n"] for r in rows if r["n"]]
    ex = [r["expd_steps"] * r["n"] for r in rows if r["n"]]
    ratio = sum(ex) / sum(ff) - 1 if ff and sum(ff) else None
    how = "longer" if ratio is None or ratio >= 0 else "shorter"
    size = ratio if ratio is None or ratio >= 0 else -ratio
    out += ["", f"Over all kept problems FF-EXPD's plans are {pct(size)} {how} than FF's "
                f"(target: at most 10 % longer: "
                f"{check(None if ratio is None else ratio <= 0.10)})."]
    return out


class E3E4:
    """E3, E4 and E5 in ``explicable reproduce``: one set of problems per trial, FF-EXPD
    with θ only (E3) and β only (E4); E5 is the plan lengths of E4."""

    names = ("E3", "E4", "E5")
    description = "synthesis"
    schema = {"E3": (E3_KEYS, True), "E4": (E3_KEYS, True)}
    implies = {"E5": "E4"}
    preparations: Mapping[str, Any] = {}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ("rover model",)

    def run(self, ctx: Context) -> Outcome:
        variants = tuple(v for v in VARIANTS if v in ctx.names)
        o = run(ctx.executor, ctx.settings.sizes, ctx.prepared["rover model"], variants)
        out = Outcome(tables={"e3_e4_problems": o["problems"]})
        for v in variants:
            out.results[v] = o["rows"][v]
            out.tables[v.lower()] = o["rows"][v]
            out.info[v] = {"weights": o["weights"][v], "search": o["search"][v],
                           "fallbacks": o["fallbacks"][v],
                           "pooled": pooled_tests(o["problems"], v.lower())}
            out.tables[f"{v.lower()}_pooled"] = out.info[v]["pooled"]
        if "E5" in ctx.names:
            out.tables["e5"] = [{k: r[k] for k in ("trial", "n", "ff_steps", "expd_steps")}
                                for r in o["rows"]["E4"]]
        return out

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        files = {}
        if "E3" in results:
            plots.plot_trials(results["E3"], out / "e3.png", "E3: FF vs FF-EXPD (θ only)")
            files["E3"] = "e3.png"
        if "E4" in results:
            plots.plot_trials(results["E4"], out / "e4.png", "E4: FF vs FF-EXPD (β only)")
            files["E4"] = "e4.png"
            if "E5" in names:
                plots.plot_e5(results["E4"], out / "e5.png")
                files["E5"] = "e5.png"
        return files

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        out = []
        fresh = ["Times are seconds of search a problem, each planner's on the problem "
                 "fresh: no exact tables or feature summaries left by the keep test or "
                 "another planner (`experiments.common.fresh_problem`).", ""]
        if "E3" in results:
            out.append(Section("E3", "E3 — FF vs FF-EXPD, θ only", PAPER["E3"],
                               fresh + trial_lines(results["E3"], False,
                                                   info.get("E3", {}).get("pooled", ()))))
        if "E4" in results:
            out.append(Section("E4", "E4 — FF vs FF-EXPD, β only", PAPER["E4"],
                               fresh + trial_lines(results["E4"], True,
                                                   info.get("E4", {}).get("pooled", ()))))
            if "E5" in names:
                out.append(Section("E5", "E5 — plan length of E4", PAPER["E5"],
                                   e5_lines(results["E4"])))
        return out


EXPERIMENT = E3E4()
