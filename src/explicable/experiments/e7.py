"""E7: the learned pipeline on three new domains: ``household``,
``warehouse``, ``building`` (:mod:`explicable.domains.errands`).

Per domain:

* **Prediction (E1-style).** A CRF (:data:`FEATURES`: the plan features, the progress
  features and ``progress.tasks``, the exact distance to each goal group; trained as E1
  trains) learns from ``e7_train`` labelled plans with 1-3 hidden errands
  (:func:`explicable.datasets.errands.generate`: FF's plans after a short random prefix,
  labelled by the model-based human of spec 3.4 with one task per goal predicate); for
  each ``k`` of ``e7_ks`` it is tested on ``e7_test`` fresh plans with ``1..k`` hidden
  errands: the ratios ``θ̂/θ`` and ``β̂/β`` and the label-pair accuracy, as E1. With
  ``e7_ablation`` a second model without any exact distance (``plan,progress.relaxed``:
  what a domain whose exact tables do not exist gets) is measured on the same test plans
  (``relaxed_*``).
* **Synthesis (E3-style).** ``e7_problems`` fresh problems with ``1..max(e7_ks)`` hidden
  errands: FF's plan; FF-EXPD with E3's θ-only weights and search
  (:data:`explicable.experiments.e3_e4.SEARCH`); FF-EXPD with the relaxed-plan completion
  and the default weights (``suffix="relaxed"``, what users' domains without exact tables
  get); and the optimal-plan oracle in the agent's model
  (:class:`explicable.datasets.optimal.OptimalPlans`): the best ground-truth θ and β of
  ``oracle_plans`` uniformly random cost-optimal plans, and of *all* of them when there
  are at most ``e7_all_cap`` (else the random ones stand in and the cap counts as hit).
  Ground truth is the model-based human. FF-EXPD is compared with FF and with the
  all-optimal oracle by paired two-sided t-tests over the problems. Every problem is kept
  (no filter on FF's predicted θ, unlike E3). Also recorded per problem: whether the
  progress features' exact tables exist (:func:`exact_info`: the public goal's, compressed
  by a transport variable or not, and each goal group's, with their sizes; a table whose
  projection exceeds the features' limit is declined) and which completion FF-EXPD used
  (rollouts need compressed tables; with action costs they are priced in the
  agent's costs, :mod:`explicable.synthesis.ff_expd`).
* **The 1.25x rung and top-k + EXPD-SELECT (K*).** One K* call per problem
  (:func:`kstar_plans`, :mod:`explicable.search.kstar`: plans of cost at most
  ``kstar_quality`` x optimal, cheapest first, at most ``e7_kstar_max_plans`` within
  ``e7_kstar_time_limit`` seconds; the calls run in threads, K* waits on its child
  processes). :func:`ladder_task`: the best ground truth over the cheapest
  ``e7_kstar_candidates`` plans and every optimal one (the 1.25x rung), and the candidate
  of highest predicted θ (``topk_*``) and β (``topkb_*``), its time K*'s plus the model's
  labelling. The caps hit are counted.

When FF-EXPD finds no plan within its limits, FF's plan stands in (a fallback, counted).
"""

from __future__ import annotations

import functools
import random
import time
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.domains import errands as domains
from explicable.errors import NoPlanError
from explicable.experiments.common import (
    CachedPredictions,
    ModelRef,
    expd_weights,
    ff_plan,
    fresh_problem,
    measures,
    near_rung,
    needed_plans,
    plan_names,
    predicted,
    rounded,
    significant,
)
from explicable.experiments.e3_e4 import SEARCH as E3_SEARCH
from explicable.experiments.protocol import Context, Outcome, Section
from explicable.experiments.report import SLOWER, check, fmt, fmt_p, table
from explicable.experiments.runner import Executor, Settings, Sizes, progress, task_seed
from explicable.experiments.schema import E7_PREDICTION_KEYS, E7_SYNTHESIS_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.features.task_progress import MAX_STATES, table_sizes
from explicable.search.kstar import TopPlans, top_plans
from explicable.synthesis import ff_expd

DOMAINS = domains.NAMES
#: the feature configuration of every E7 model: with ``progress.tasks`` (the exact distance
#: to each goal group, :mod:`explicable.features.task_progress`), since each task of these
#: domains is a goal group and a next label is the nearest unfinished one; without it the
#: warehouse's β ratios had std 0.22-0.26 in the full run (two carriers: the relaxed
#: nearest-atom distances tie or mislead about which order is nearer)
FEATURES = "plan,progress,progress.tasks"
#: the ablation without the exact tables (``e7_ablation``): what a domain whose exact
#: tables do not exist gets
RELAXED_FEATURES = "plan,progress.relaxed"
ABLATION_KEYS = ("theta_ratio_mean", "theta_ratio_std", "beta_ratio_mean", "beta_ratio_std",
                 "label_accuracy")
#: FF-EXPD's main setting: E3's (θ only, lookahead, two rollout policies, the final
#: choice with a detour search, the improvement and the best optimal plan)
WEIGHTS = "theta"
SEARCH: dict[str, Any] = E3_SEARCH["E3"]
#: the per-problem measures averaged into a domain's synthesis row
PLANNERS = ("ff", "expd", "relaxed")
#: the per-problem key that carries a problem's scenario from the first pass to K*
SCENARIO = "scenario_json"
#: K* calls at once (threads: its searches wait on system calls far more than they compute)
KSTAR_THREADS = 4


@dataclass(frozen=True)
class DomainModels(ModelRef):
    """A domain's model (the bytes the run saves as ``models/<domain>.crfmodel``) and the
    ablation's model trained on the same plans (None without ``e7_ablation``)."""

    relaxed: ModelRef | None = None


def train_domain_models(domain: str, settings: Settings) -> DomainModels:
    """A preparation: ``domain``'s model on ``e7_train`` labelled plans with 1-3 hidden
    errands, and with ``e7_ablation`` the ``plan,progress.relaxed`` model on the same
    plans."""
    from explicable.datasets import errands
    from explicable.experiments.e1 import train_model

    sz = settings.sizes
    seed = task_seed(settings.seed, f"E7-{domain}-train", 0)
    train = errands.generate(domain, sz.e7_train, max_hidden=3, min_hidden=1, seed=seed)
    cv = sz.cv and sz.e7_cv
    main = ModelRef.from_model(train_model(train, FEATURES, seed, cv=cv))
    relaxed = ModelRef.from_model(train_model(train, RELAXED_FEATURES, seed, cv=cv)) \
        if sz.e7_ablation else None
    return DomainModels(main.data, main.digest, relaxed)


def _prep_name(domain: str) -> str:
    # the run saves a ModelRef preparation as models/<first word>.crfmodel
    return f"{domain} model"


def prediction_task(item: tuple[str, int, Sizes, DomainModels], seed: int) -> dict[str, Any]:
    """One E1-style row: ``domain``'s model on ``e7_test`` fresh plans with ``1..k``
    hidden errands (and the ablation's model, when there is one)."""
    from explicable.datasets import errands
    from explicable.experiments.e1 import evaluate

    domain, k, sz, ref = item
    relaxed = ref.relaxed
    tests = errands.generate(domain, sz.e7_test, max_hidden=k, min_hidden=1, seed=seed)
    row = {"domain": domain, "k": k, **evaluate(ref.get(), tests)}
    row["test_theta"] = rounded(mean([_theta(r.labels) for r in tests]))
    other = evaluate(relaxed.get(), tests) if relaxed is not None else {}
    for key in ABLATION_KEYS:
        row[f"relaxed_{key}"] = other.get(key)
    return row


def _theta(labels: Any) -> float:
    return measures(labels)[0]


def exact_info(task: Any, goal_atoms: list[str], max_states: int = MAX_STATES
               ) -> dict[str, Any]:
    """Whether the progress features' exact tables exist for the task's initial state
    (each explores at most ``max_states`` states, else it is declined and the features fall
    back to the relaxed ones): the public goal's (``exact_table``, compressed by a transport
    variable: ``exact_compressed``, its states ``exact_states``) and every goal group's
    (``progress.tasks``: ``group_tables``, the largest's states ``group_states``)."""
    from explicable.heuristics.exact import ExactDistances
    from explicable.heuristics.layers import RelaxedLayers

    goal = task.goal_from_atoms(goal_atoms)
    table = ExactDistances(task, goal, RelaxedLayers(task, goal), max_states)
    ok = table(task.init) is not None
    groups = table_sizes(task, goal, max_states)
    sizes = [n for n in groups.values() if n is not None]
    return {"exact_table": ok, "exact_compressed": table.transport is not None,
            "exact_states": len(table.dist) if ok else None,
            "group_tables": all(n is not None for n in groups.values()),
            "group_states": max(sizes) if sizes else None}


def problem_task(item: tuple[str, int, Sizes, ModelRef], seed: int) -> dict[str, Any]:
    """One E7 synthesis problem: FF, FF-EXPD (two completions), the optimal-plan oracle."""
    from explicable.datasets import errands
    from explicable.datasets.optimal import OptimalPlans, TooLarge, unit_distance_heuristic

    domain, index, sz, ref = item
    model = ref.get()
    rng = random.Random(seed)
    scn = domains.generate(domain, rng, rng.randint(1, max(sz.e7_ks)))
    task = errands.agent_task(scn)
    human = errands.labeller(scn)
    public = list(scn.public)

    def truth(plan: list[str]) -> tuple[float, float]:
        return measures(human.label(plan))

    row: dict[str, Any] = {"domain": domain, "problem": index, "hidden": len(scn.hidden)}
    row.update(exact_info(task, public))
    row[SCENARIO] = scn.to_json()  # for K*'s pass (run pops it)
    fresh_problem()  # (exact_info built the public goal's tables)
    ff = ff_plan(task)
    plans: dict[str, list[str] | None] = {"ff": plan_names(ff)}
    if plans["ff"] is None:
        raise RuntimeError(f"FF found no plan for E7 {domain} problem {index}")
    times = {"ff": ff.time_s}
    rid = f"e7-{domain}-{index:03d}"
    row["ff_pred_theta"], _ = predicted(model, errands.make_record(rid, scn, plans["ff"]))
    runs = {"expd": (expd_weights(WEIGHTS), "rollout", SEARCH),
            "relaxed": (expd_weights("default"), "relaxed", {})}
    for name, (weights, suffix, search) in runs.items():
        fresh_problem()
        res = _expd(task, model, public, weights, sz, suffix, search)
        p = plan_names(res)
        row[f"{name}_fallback"] = p is None
        plans[name] = p if p is not None else plans["ff"]
        times[name] = res.time_s
        row[f"{name}_suffix"] = res.report.suffix
        row[f"{name}_expanded"] = res.expanded
    for name in PLANNERS:
        p = plans[name]
        assert p is not None
        row[f"{name}_theta"], row[f"{name}_beta"] = truth(p)
        row[f"{name}_steps"] = len(p)
        row[f"{name}_cost"] = task.plan_cost([task.operator(a) for a in p])
        row[f"{name}_time_s"] = times[name]
    try:
        opt = OptimalPlans(task, node_limit=sz.e7_oracle_nodes,
                           heuristic=unit_distance_heuristic(task))
    except TooLarge:
        opt = None
    if opt is None or not opt.count:
        row.update({"optimal_cost": None, "n_optimal": None, "opt_theta": None,
                    "opt_beta": None, "oracle_theta": None,
                    "oracle_beta": None, "oracle_all_theta": None, "oracle_all_beta": None,
                    "oracle_all_capped": None})
        return row
    row["optimal_cost"], row["n_optimal"] = opt.cost, opt.count
    sample = [truth(opt.sample(rng)) for _ in range(sz.oracle_plans)]
    # OPT, the paper's baseline: one random cost-optimal plan (the first draw)
    row["opt_theta"], row["opt_beta"] = sample[0]
    row["oracle_theta"] = max(t for t, _ in sample)
    row["oracle_beta"] = max(b for _, b in sample)
    every = opt.plans(sz.e7_all_cap)
    row["oracle_all_capped"] = every is None
    got = sample if every is None else [truth(p) for p in every]
    row["oracle_all_theta"] = max(t for t, _ in got)
    row["oracle_all_beta"] = max(b for _, b in got)
    return row


def kstar_plans(scenario: dict[str, Any], sizes: Sizes, rid: str) -> TopPlans | None:
    """K*'s plans of cost at most ``kstar_quality`` x optimal for an E7 scenario (JSON),
    cheapest first, at most ``e7_kstar_max_plans`` within ``e7_kstar_time_limit`` seconds
    (None when the time limit came before its first plan)."""
    scn = domains.Scenario.from_json(scenario)
    try:
        return top_plans(domains.domain_text(scn.domain), domains.problem_pddl(scn),
                         quality=sizes.kstar_quality, max_plans=sizes.e7_kstar_max_plans,
                         time_limit=sizes.e7_kstar_time_limit, domain_name=scn.domain,
                         problem_name=rid)
    except NoPlanError:
        return None


def ladder_task(item: tuple[dict[str, Any], TopPlans | None, Sizes, ModelRef, str],
                seed: int) -> dict[str, Any]:
    """One problem's 1.25x rung and top-k + EXPD-SELECT from K*'s plans ``res``: the
    per-problem columns ``kstar_*``, ``oracle_q125_*`` (the best ground truth over the
    cheapest ``e7_kstar_candidates`` plans and every optimal one: a lower bound of the best
    within the bound when K* had more), ``topk_*`` (the candidate of highest predicted θ)
    and ``topkb_*`` (of highest predicted β); costs in the agent's model, ratios to K*'s
    optimal cost."""
    from explicable.datasets import errands
    from explicable.synthesis import select

    scenario, res, sizes, ref, rid = item
    if res is None:
        return {"kstar_plans": 0, "kstar_time_limit_hit": True, "kstar_cap_hit": False}
    scn = domains.Scenario.from_json(scenario)
    human = errands.labeller(scn)
    best = res.costs[0]
    n_opt = sum(1 for c in res.costs if c == best)
    truth: dict[int, tuple[float, float]] = {}

    def measured(i: int) -> tuple[float, float]:
        if i not in truth:
            truth[i] = measures(human.label(list(res.plans[i])))
        return truth[i]

    def best_of(indices: range, m: int) -> int:  # ties: the cheapest
        return max(indices, key=lambda i: (measured(i)[m], -i))

    out: dict[str, Any] = {"kstar_plans": len(res.plans), "kstar_time_s": res.time_s,
                           "kstar_time_limit_hit": res.time_limit_hit,
                           "kstar_cap_hit": res.cap_hit, "kstar_optimal_cost": best}
    out.update(near_rung(res, n_opt, sizes.e7_kstar_candidates, best_of, measured))
    k = min(sizes.e7_kstar_candidates, len(res.plans))
    fresh_problem()
    t0 = time.perf_counter()
    keep = needed_plans(errands.agent_task(scn), res.plans[:k])  # as E3's top-k
    records = [errands.make_record(f"{rid}-{i:04d}", scn, list(res.plans[i]), source="kstar")
               for i in keep]
    memo = CachedPredictions(ref.get())
    memo.time_s = time.perf_counter() - t0
    out["topk_candidates"] = k
    out["topk_needed"] = len(keep)
    for pre, by in (("topk", "theta"), ("topkb", "beta")):
        i = keep[select.expd_select(memo, records, by).index]
        out[f"{pre}_theta"], out[f"{pre}_beta"] = measured(i)
        out[f"{pre}_steps"] = len(res.plans[i])
        out[f"{pre}_cost"] = res.costs[i]
        out[f"{pre}_cost_ratio"] = res.costs[i] / best
    out["topk_select_time_s"] = memo.time_s
    out["topk_time_s"] = res.time_s + memo.time_s
    return out


def _expd(task: Any, model: Any, public: list[str], weights: dict[str, float], sz: Sizes,
          suffix: str, search: dict[str, Any]) -> Any:
    return ff_expd.solve(task, model, public, weights=weights, time_limit=sz.expd_time_limit,
                         node_limit=sz.expd_node_limit, suffix=suffix, **search)


def _domain_row(domain: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"domain": domain, "n": len(rows)}
    for m in ("theta", "beta"):
        ff = [r[f"ff_{m}"] for r in rows]
        for name in PLANNERS:
            out[f"{name}_{m}"] = rounded(mean([r[f"{name}_{m}"] for r in rows]))
        out[f"p_{m}"] = significant(paired_t([r[f"expd_{m}"] for r in rows], ff).p)
    for key in ("steps", "cost", "time_s"):
        digits = 5 if key == "time_s" else 4
        for name in PLANNERS:
            out[f"{name}_{key}"] = rounded(mean([r[f"{name}_{key}"] for r in rows]), digits)
    out["p_relaxed_theta"] = significant(paired_t([r["relaxed_theta"] for r in rows],
                                                  [r["ff_theta"] for r in rows]).p)
    with_oracle = [r for r in rows if r["oracle_theta"] is not None]
    out["n_oracle"] = len(with_oracle)
    for key in ("oracle_theta", "oracle_beta", "oracle_all_theta", "oracle_all_beta",
                "optimal_cost"):
        out[key] = rounded(mean([r[key] for r in with_oracle]), 6)
    out["expd_theta_on_oracle"] = rounded(mean([r["expd_theta"] for r in with_oracle]))
    for m in ("theta", "beta"):  # FF-EXPD against OPT, over the problems with an oracle
        op = [r[f"opt_{m}"] for r in with_oracle]
        out[f"opt_{m}"] = rounded(mean(op))
        out[f"p_opt_{m}"] = significant(paired_t([r[f"expd_{m}"] for r in with_oracle], op).p)
    out["p_theta_oracle"] = significant(paired_t([r["expd_theta"] for r in with_oracle],
                                                 [r["oracle_all_theta"] for r in with_oracle]).p)
    out["oracle_capped"] = sum(1 for r in with_oracle if r["oracle_all_capped"])
    # the 1.25x rung and top-k + EXPD-SELECT, over the problems K* planned for
    ks = [r for r in rows if r.get("kstar_plans")]
    out["n_kstar"] = len(ks)
    out["kstar_plans"] = rounded(mean([r["kstar_plans"] for r in ks]), 4)
    out["kstar_capped"] = sum(1 for r in ks if r["kstar_cap_hit"])
    out["kstar_timeouts"] = sum(1 for r in rows if r.get("kstar_time_limit_hit"))
    for key in ("oracle_q125_theta", "oracle_q125_beta", "oracle_q125_plans",
                "oracle_q125_theta_cost_ratio", "topk_theta", "topk_beta", "topk_steps",
                "topk_cost", "topk_cost_ratio", "topkb_theta", "topkb_beta",
                "topkb_cost_ratio"):
        out[key.replace("_theta_cost", "_cost")] = rounded(mean([r[key] for r in ks]))
    out["oracle_q125_capped"] = sum(1 for r in ks if r["oracle_q125_capped"])
    # the rung from K*'s candidates: a lower bound of the best within 1.25x (``_lb``)
    for m in ("theta", "beta"):
        out[f"oracle_q125_{m}_lb"] = out.pop(f"oracle_q125_{m}")
    out["topk_time_s"] = rounded(mean([r["topk_time_s"] for r in ks]), 5)
    out["expd_theta_on_kstar"] = rounded(mean([r["expd_theta"] for r in ks]))
    out["expd_cost_ratio"] = rounded(mean([r["expd_cost"] / r["kstar_optimal_cost"]
                                           for r in ks]))
    out["p_theta_q125"] = significant(paired_t([r["expd_theta"] for r in ks],
                                               [r["oracle_q125_theta"] for r in ks]).p)
    for m in ("theta", "beta"):
        out[f"p_topk_{m}"] = significant(paired_t([r[f"topk_{m}"] for r in ks],
                                                  [r[f"expd_{m}"] for r in ks]).p)
    out["p_topkb_beta"] = significant(paired_t([r["topkb_beta"] for r in ks],
                                               [r["expd_beta"] for r in ks]).p)
    out["exact_share"] = rounded(mean([float(r["exact_table"]) for r in rows]), 4)
    out["group_exact_share"] = rounded(mean([float(r["group_tables"]) for r in rows]), 4)
    sizes = [n for r in rows for n in (r["exact_states"], r["group_states"]) if n is not None]
    out["exact_states_max"] = max(sizes) if sizes else None
    out["exact_limit"] = MAX_STATES
    out["compressed_share"] = rounded(mean([float(r["exact_compressed"]) for r in rows]), 4)
    out["rollout_share"] = rounded(mean([float(r["expd_suffix"] == "rollout") for r in rows]),
                                   4)
    out["fallbacks"] = sum(1 for r in rows if r["expd_fallback"] or r["relaxed_fallback"])
    return out


def run(ex: Executor, sizes: Sizes, models: Mapping[str, DomainModels]) -> dict[str, Any]:
    """E7's results (``prediction`` and ``synthesis`` rows) and its per-problem rows;
    ``models``: the preparations (:func:`train_domain_models`) by name."""
    items = [(d, k, sizes, models[_prep_name(d)]) for d in DOMAINS for k in sizes.e7_ks]
    prediction = ex.map(prediction_task, items, "E7-prediction", "E7 prediction")
    main = {d: ModelRef(models[_prep_name(d)].data, models[_prep_name(d)].digest)
            for d in DOMAINS}
    probs = [(d, i, sizes, main[d]) for d in DOMAINS for i in range(sizes.e7_problems)]
    rows = ex.map(problem_task, probs, "E7", "E7 synthesis")
    rids = [f"e7-{r['domain']}-{r['problem']:03d}" for r in rows]
    with ThreadPoolExecutor(max_workers=KSTAR_THREADS) as pool:
        found = list(progress(pool.map(kstar_plans, [r[SCENARIO] for r in rows],
                                       [sizes] * len(rows), rids),
                              len(rows), "E7 K*", ex.enabled))
    ladders = ex.map(ladder_task, [(r[SCENARIO], res, sizes, main[r["domain"]], rid)
                                   for r, res, rid in zip(rows, found, rids, strict=True)],
                     "E7-ladder", "E7 top-k + select")
    for r, ladder in zip(rows, ladders, strict=True):
        r.update(ladder)
        del r[SCENARIO]
    synthesis = [_domain_row(d, [r for r in rows if r["domain"] == d]) for d in DOMAINS]
    return {"prediction": prediction, "synthesis": synthesis, "problems": rows}


# --------------------------------------------------------------------------- output

def plot(results: dict[str, Any], path: Any) -> None:
    """E7's figure: per domain, the E1-style ratios by ``k`` (left) and mean θ of FF,
    FF-EXPD, FF-EXPD with the relaxed completion, top-k + EXPD-SELECT and the oracle
    ladder's all-optimal and 1.25x rungs (right)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from explicable.experiments.plots import save_figure

    fig = Figure(figsize=(11, 4))
    FigureCanvasAgg(fig)
    ax1, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    ax1.axhspan(0.95, 1.05, color="#eeeeee", label="target 0.95-1.05")
    ax1.axhline(1.0, color="black", lw=0.8)
    markers = {"household": "o", "warehouse": "s", "building": "^"}
    for i, d in enumerate(DOMAINS):
        rows = [r for r in results["prediction"] if r["domain"] == d]
        ks = [r["k"] + (i - 1) * 0.08 for r in rows]
        for m, color in (("theta", "#1f77b4"), ("beta", "#d62728")):
            ax1.errorbar(ks, [_nan(r[f"{m}_ratio_mean"]) for r in rows],
                         yerr=[_nan(r[f"{m}_ratio_std"]) for r in rows],
                         marker=markers.get(d, "o"), capsize=2, color=color, lw=0.8,
                         label=f"{d} {'θ' if m == 'theta' else 'β'}")
    ax1.set_xticks(sorted({r["k"] for r in results["prediction"]}))
    ax1.set_xlabel("maximum number of hidden errands k")
    ax1.set_ylabel("predicted / ground truth")
    ax1.set_title("E7: prediction")
    ax1.legend(fontsize=6, ncol=2, loc="best")
    syn = results["synthesis"]
    width = 0.13
    bars = (("ff", "FF", "#7f7f7f"), ("expd", "FF-EXPD", "#1f77b4"),
            ("relaxed", "FF-EXPD relaxed completion", "#9467bd"),
            ("topk", "top-k + EXPD-SELECT (K* problems)", "#ff7f0e"),
            ("oracle_all", "all-optimal oracle (its problems)", "#2ca02c"),
            ("oracle_q125", "best within 1.25x, a lower bound (K* problems)", "#98df8a"))
    for j, (key, label, color) in enumerate(bars):
        ax2.bar([i + (j - 2.5) * width for i in range(len(syn))],
                [_nan(r.get(f"{key}_theta", r.get(f"{key}_theta_lb"))) for r in syn], width,
                color=color, label=label)
    ax2.scatter([i + 1.5 * width for i in range(len(syn))],
                [_nan(r["expd_theta_on_oracle"]) for r in syn], marker="_", s=200,
                color="black", zorder=3, label="FF-EXPD on the oracle's problems")
    ax2.scatter([i + 2.5 * width for i in range(len(syn))],
                [_nan(r.get("expd_theta_on_kstar")) for r in syn], marker="_", s=200,
                color="#d62728", zorder=3, label="FF-EXPD on the K* problems")
    ax2.set_xticks(range(len(syn)))
    ax2.set_xticklabels([r["domain"] for r in syn])
    ax2.set_ylim(0, 1.3)
    ax2.set_ylabel("mean θ (ground truth)")
    ax2.set_title("E7: synthesis")
    ax2.legend(fontsize=6, loc="upper center", ncol=2)
    fig.tight_layout()
    save_figure(fig, path)


def _nan(x: Any) -> float:
    return float("nan") if x is None else float(x)








def report(results: dict[str, Any]) -> list[str]:
    """E7's section of ``report.md`` (Markdown lines, after the heading)."""
    out = ["Three domains written for the project (`src/explicable/domains/`): a household "
           "robot delivering items and wiping rooms, a warehouse with two carriers shipping "
           "and stowing packages, an office building whose stairs cost the robot 5 and the "
           "human 1. The human knows the public goal; the robot's goal adds hidden errands. "
           "Ground truth: the model-based human of spec 3.4 in the domain's human view, one "
           "task per goal predicate.", "", "### Prediction (E1-style)", "",
           f"Features `{FEATURES}` (`progress.tasks`: the exact distance to each goal "
           "group, i.e. to each task's part of the public goal); L1/L2 by cross-validation "
           "on the training plans where the run's sizes say so (`e7_cv`).", ""]
    head = ["domain", "k", "n", "θ ratio (mean ± std)", "β ratio (mean ± std)",
            "label accuracy", "mean θ of the test plans"]
    ablation = any(r["relaxed_theta_ratio_mean"] is not None for r in results["prediction"])
    if ablation:
        head += ["without h*: θ ratio", "β ratio", "accuracy"]
    rows = []
    for r in results["prediction"]:
        row = [r["domain"], str(r["k"]), str(r["n"]),
               f"{fmt(r['theta_ratio_mean'])} ± {fmt(r['theta_ratio_std'])}",
               f"{fmt(r['beta_ratio_mean'])} ± {fmt(r['beta_ratio_std'])}",
               fmt(r["label_accuracy"]), fmt(r["test_theta"])]
        if ablation:
            row += [f"{fmt(r['relaxed_theta_ratio_mean'])} ± {fmt(r['relaxed_theta_ratio_std'])}",
                    f"{fmt(r['relaxed_beta_ratio_mean'])} ± {fmt(r['relaxed_beta_ratio_std'])}",
                    fmt(r["relaxed_label_accuracy"])]
        rows.append(row)
    out += table(head, rows)
    if ablation:
        out += ["", "'Without h*': the same training and test plans, features "
                "`plan,progress.relaxed` (no exact distance at all: neither `h*` nor "
                "`progress.tasks`), what a domain whose exact "
                "tables do not exist (too large a projection) gets."]

    def ok(r: dict[str, Any], m: str) -> bool:
        mean_, std = r[f"{m}_ratio_mean"], r[f"{m}_ratio_std"]
        return mean_ is not None and 0.95 <= mean_ <= 1.05 and std is not None and std <= 0.10

    for d in DOMAINS:
        rs = [r for r in results["prediction"] if r["domain"] == d]
        bad = [f"k = {r['k']} ({m})" for r in rs for m in ("theta", "beta") if not ok(r, m)]
        out += ["", f"Target {d} (mean ratio 0.95-1.05, std ≤ 0.10, θ and β at every k): "
                + check(not bad) + (f" (missed at {', '.join(bad)})" if bad else "")]
    out += ["", "### Synthesis (E3-style)", "",
            "Every problem kept (problems with 1 to the largest k hidden errands). FF-EXPD: E3's θ-only weights and search; 'relaxed': "
            "FF-EXPD with the relaxed-plan completion and the default weights. Oracle: the "
            "best of random cost-optimal plans in the agent's model, and of all of them "
            "(capped problems: the random ones; problems whose optimal plans need more than "
            "`e7_oracle_nodes` expansions or a larger exact table get none). p values: paired t-tests against FF "
            "(p θ, p β, p relaxed), against OPT (one random cost-optimal plan, the paper's "
            "baseline; over the problems with an oracle: p OPT, p β OPT) and against the "
            "all-optimal oracle (p oracle).", ""]
    syn = results["synthesis"]
    out += table(
        ["domain", "n", "θ FF", "θ FF-EXPD", "θ relaxed", "θ OPT", "θ oracle (random / all)",
         "p θ", "p relaxed", "p OPT", "p oracle", "β FF", "β FF-EXPD", "β OPT", "p β",
         "p β OPT"],
        [[r["domain"], str(r["n"]), fmt(r["ff_theta"]), fmt(r["expd_theta"]),
          fmt(r["relaxed_theta"]), fmt(r["opt_theta"]),
          f"{fmt(r['oracle_theta'])} / {fmt(r['oracle_all_theta'])}", fmt_p(r["p_theta"]),
          fmt_p(r["p_relaxed_theta"]), fmt_p(r["p_opt_theta"]), fmt_p(r["p_theta_oracle"]),
          fmt(r["ff_beta"]), fmt(r["expd_beta"]), fmt(r["opt_beta"]), fmt_p(r["p_beta"]),
          fmt_p(r["p_opt_beta"])] for r in syn])
    out += [""]
    out += table(
        ["domain", "steps FF / FF-EXPD / relaxed", "cost FF / FF-EXPD / relaxed / optimal",
         "time FF (ms)", "time FF-EXPD (ms, ×FF)", "time relaxed (ms, ×FF)",
         "exact table / compressed / rollouts", "oracle: problems / capped", "fallbacks"],
        [[r["domain"],
          f"{fmt(r['ff_steps'], 1)} / {fmt(r['expd_steps'], 1)} / {fmt(r['relaxed_steps'], 1)}",
          f"{fmt(r['ff_cost'], 1)} / {fmt(r['expd_cost'], 1)} / {fmt(r['relaxed_cost'], 1)} / "
          f"{fmt(r['optimal_cost'], 1)}",
          fmt(_ms(r["ff_time_s"]), 1),
          f"{fmt(_ms(r['expd_time_s']), 1)} ({fmt(_ratio(r, 'expd'), 1)}×)",
          f"{fmt(_ms(r['relaxed_time_s']), 1)} ({fmt(_ratio(r, 'relaxed'), 1)}×)",
          f"{_pc(r['exact_share'])} / {_pc(r['compressed_share'])} / "
          f"{_pc(r['rollout_share'])}", f"{r['n_oracle']} / {r['oracle_capped']}",
          str(r["fallbacks"])]
         for r in syn])
    out += ["", "Means over every problem, except the optimal cost (over the problems with an "
            "oracle). Times include FF-EXPD's set-up (features, exact tables); each planner "
            "meets its problem fresh (no tables or feature summaries left by another).", ""]
    for r in syn:
        better = r["p_theta"] is not None and r["expd_theta"] > r["ff_theta"] \
            and r["p_theta"] < 0.001
        at_oracle = None if r["oracle_all_theta"] is None else \
            r["expd_theta_on_oracle"] >= r["oracle_all_theta"]
        fast = None if not r["ff_time_s"] else r["expd_time_s"] <= 3 * r["ff_time_s"]
        out.append(f"* {r['domain']}: FF-EXPD θ above FF with p < 0.001: {check(better)}; "
                   f"at or above the all-optimal oracle: {check(at_oracle)} (FF-EXPD "
                   f"{fmt(r['expd_theta_on_oracle'], 4)} vs {fmt(r['oracle_all_theta'], 4)} "
                   f"on the {r['n_oracle']} problems with an oracle); search time at "
                   f"most 3× FF's: {check(fast)}; completion: "
                   + ("rollouts" if r["rollout_share"] == 1 else
                      "the relaxed plan" if not r["rollout_share"] else "mixed")
                   + ("" if r["exact_share"] == 1 else
                      f"; exact tables on {_pc(r['exact_share'])} of the problems"))
    if any(r["ff_time_s"] and r["expd_time_s"] > 3 * r["ff_time_s"] for r in syn):
        out += ["", SLOWER]
    out += ["", "### Oracle ladder and top-k + EXPD-SELECT (K*)", ""] + ladder_lines(syn)
    out += ["", "### Exact tables", ""] + exact_lines(results)
    return out


def ladder_lines(syn: list[dict[str, Any]]) -> list[str]:
    """The oracle ladder (best of random optimal plans, of all optimal plans, within 1.25x
    the optimal cost) beside FF, FF-EXPD and top-k + EXPD-SELECT, per domain."""
    out = ["K* (`explicable candidates`) gives each problem's plans of cost at most 1.25× "
           "optimal in the agent's model, cheapest first, up to `e7_kstar_max_plans` within "
           "`e7_kstar_time_limit` seconds. Top-k + EXPD-SELECT: of the cheapest "
           "`e7_kstar_candidates`, the plan of highest predicted θ (and, for β, of highest "
           "predicted β); its time is K*'s plus the model's labelling. The 1.25× rung: the "
           "best ground truth over those candidates and every optimal plan K* found (a lower "
           "bound of the best within 1.25× when K* had more). Over the problems K* planned "
           "for; p values are paired t-tests.", ""]
    out += table(
        ["domain", "K* problems", "θ FF", "θ FF-EXPD", "θ top-k + select", "p (top-k vs "
         "FF-EXPD)", "θ best of random optimal / all optimal", "θ best within 1.25× (lower bound)",
         "p (FF-EXPD vs 1.25×)", "cost ratio FF-EXPD / top-k / 1.25× oracle",
         "time FF-EXPD / top-k (s)", "K* plans (capped, timed out)"],
        [[r["domain"], str(r["n_kstar"]), fmt(r["ff_theta"]), fmt(r["expd_theta_on_kstar"]),
          fmt(r["topk_theta"]), fmt_p(r["p_topk_theta"]),
          f"{fmt(r['oracle_theta'])} / {fmt(r['oracle_all_theta'])}",
          fmt(r["oracle_q125_theta_lb"]), fmt_p(r["p_theta_q125"]),
          f"{fmt(r['expd_cost_ratio'])} / {fmt(r['topk_cost_ratio'])} / "
          f"{fmt(r['oracle_q125_cost_ratio'])}",
          f"{fmt(r['expd_time_s'], 4)} / {fmt(r['topk_time_s'], 4)}",
          f"{fmt(r['kstar_plans'], 1)} ({r['kstar_capped']}, {r['kstar_timeouts']})"]
         for r in syn])
    out += [""]
    out += table(["domain", "β FF", "β FF-EXPD", "β top-k + select (by β̂)", "p (vs FF-EXPD)",
                  "β best within 1.25× (lower bound)", "cost ratio top-k (by β̂)"],
                 [[r["domain"], fmt(r["ff_beta"]), fmt(r["expd_beta"]), fmt(r["topkb_beta"]),
                   fmt_p(r["p_topkb_beta"]), fmt(r["oracle_q125_beta_lb"]),
                   fmt(r["topkb_cost_ratio"])] for r in syn])
    out += ["", "The 'θ FF' and 'β' columns are over every problem, the others over the K* "
            "problems. 'Capped': K* stopped at its cap on plans (more may lie within 1.25×); "
            "'timed out': at its time limit (with none, the problem has no K* plans).", ""]
    for r in syn:
        if not r["n_kstar"]:
            out.append(f"* {r['domain']}: K* found no plans within its limits")
            continue
        at = r["expd_theta_on_kstar"] >= r["oracle_q125_theta_lb"] - 1e-9
        out.append(f"* {r['domain']}: FF-EXPD θ at or above the 1.25× oracle's lower bound: {check(at)} "
                   f"({fmt(r['expd_theta_on_kstar'], 4)} vs {fmt(r['oracle_q125_theta_lb'], 4)} (a lower bound), "
                   f"FF-EXPD's cost {fmt(r['expd_cost_ratio'], 3)}× optimal); top-k + "
                   f"EXPD-SELECT θ {fmt(r['topk_theta'], 4)} vs FF-EXPD's "
                   f"{fmt(r['expd_theta_on_kstar'], 4)} (p {fmt_p(r['p_topk_theta'])}), "
                   f"{fmt(r['topk_time_s'], 3)} s against {fmt(r['expd_time_s'], 3)} s a "
                   "problem (reported, no target)")
    return out


def exact_lines(results: dict[str, Any]) -> list[str]:
    """Per domain: whether the progress features' exact tables existed (else: declined
    above the size limit, and what the relaxed features and completion get)."""
    out = []
    pred = results["prediction"]
    for r in results["synthesis"]:
        d = r["domain"]
        whole, groups = r["exact_share"], r["group_exact_share"]
        limit = f"{r['exact_limit']:,}"
        if whole == 1 and groups == 1:
            text = (f"exact tables existed on every problem (the public goal's and each "
                    f"goal group's; the largest explored {r['exact_states_max']:,} states, "
                    f"the limit is {limit})")
        else:
            text = (f"**exact tables declined** on some problems: the public goal's table "
                    f"existed on {_pc(whole)} of them, every goal group's on {_pc(groups)} "
                    f"(a projection with more than {limit} states is not searched; the "
                    "features then carry only the relaxed distances)")
        rel = [x for x in pred if x["domain"] == d
               and x["relaxed_theta_ratio_mean"] is not None]
        if rel:
            lo_t = min(x["relaxed_theta_ratio_mean"] for x in rel)
            hi_t = max(x["relaxed_theta_ratio_mean"] for x in rel)
            sd_t = max(x["relaxed_theta_ratio_std"] for x in rel)
            bs = [x for x in rel if x["relaxed_beta_ratio_mean"] is not None]
            beta = "" if not bs else (
                f", β ratio {fmt(min(x['relaxed_beta_ratio_mean'] for x in bs))}-"
                f"{fmt(max(x['relaxed_beta_ratio_mean'] for x in bs))} (std ≤ "
                f"{fmt(max(x['relaxed_beta_ratio_std'] for x in bs))})")
            acc = min(x["relaxed_label_accuracy"] for x in rel)
            text += (f". Without any exact table (`{RELAXED_FEATURES}`): θ ratio "
                     f"{fmt(lo_t)}-{fmt(hi_t)} (std ≤ {fmt(sd_t)}){beta}, label accuracy "
                     f"≥ {fmt(acc)}")
        text += (f"; FF-EXPD with the relaxed-plan completion: θ {fmt(r['relaxed_theta'])} "
                 f"(FF {fmt(r['ff_theta'])}, FF-EXPD {fmt(r['expd_theta'])}, p against FF "
                 f"{fmt_p(r['p_relaxed_theta'])})")
        out.append(f"* {d}: {text}.")
    return out


def _ms(x: float | None) -> float | None:
    return None if x is None else 1000 * x


def _ratio(r: dict[str, Any], name: str) -> float | None:
    ff, other = r["ff_time_s"], r[f"{name}_time_s"]
    return None if not ff or other is None else other / ff


def _pc(x: float | None) -> str:
    return "–" if x is None else f"{100 * x:.0f} %"




PAPER = "not in the paper (the learned pipeline on three new domains)."


class E7:
    """E7 in ``explicable reproduce``: each domain's model (and the ablation's) is a
    preparation; the E1-style rows and the synthesis problems are the parallel tasks.
    ``results.json`` gets ``E7`` (the synthesis rows) and ``E7_prediction``."""

    names = ("E7",)
    description = "the new domains"
    schema = {"E7": (E7_SYNTHESIS_KEYS, True), "E7_prediction": (E7_PREDICTION_KEYS, True)}
    implies: Mapping[str, str] = {}
    preparations = {_prep_name(d): functools.partial(train_domain_models, d)
                    for d in DOMAINS}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return tuple(self.preparations)

    def run(self, ctx: Context) -> Outcome:
        o = run(ctx.executor, ctx.settings.sizes, ctx.prepared)
        return Outcome(results={"E7": o["synthesis"], "E7_prediction": o["prediction"]},
                       tables={"e7": o["synthesis"], "e7_prediction": o["prediction"],
                               "e7_problems": o["problems"]})

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plot({"prediction": results["E7_prediction"], "synthesis": results["E7"]},
             out / "e7.png")
        return {"E7": "e7.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        return [Section("E7", "E7 — the learned pipeline on three new domains", PAPER,
                        report({"prediction": results["E7_prediction"],
                                "synthesis": results["E7"]}))]


EXPERIMENT = E7()
