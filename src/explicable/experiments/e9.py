"""E9: other observers -- does the learned model fit people it was not written for?

The spec's simulated human labels by the very rules the progress features were written
from. Here the rover's plans are labelled by the observers of
:mod:`explicable.datasets.observers` instead (straight-line distances, a greedy judge,
task priorities, forgiveness, Boltzmann noise, a coarser vocabulary, a population of
people with parameters of their own; ``docs/observers.md``), and the model is trained the
way ``explicable train`` trains by default (``features="auto"``: the feature set, L1/L2 and
the use of several annotators chosen by cross-validation on the training labels).

Data: uniformly random optimal plans for ``G'`` of random rover scenarios (1-3 hidden
goals; the solver's plans, so the sizes are cheap), one pool for training and one for
testing, each relabelled per observer. Per observer, training size and annotators per
plan: label accuracy on the test plans against every test annotator's labels (5 a plan
for a noisy observer or a population, 1 otherwise) beside its *ceiling* (1 for a
deterministic observer; otherwise the agreement of the per-step majority of 9 further
annotators with the test annotators), and the ratio θ̂/θ and β̂/β per test plan (θ, β: the
mean over the plan's test annotators: a population's mean θ). At the largest size, the
plan-features-only model (``plan``) stands beside as the ablation, and the model judged
by the observer in planning: EXPD-SELECT against RAND-SELECT and ORACLE-SELECT among
random optimal plans of one scenario, and FF against FF-EXPD (θ weights, as E3).
"""

from __future__ import annotations

import random
import statistics
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from explicable.crf.estimator import LabelModel
from explicable.datasets import observers as obs
from explicable.datasets import rover
from explicable.domains.rover.scenario import Scenario, public_goal
from explicable.domains.rover.solver import random_optimal_plans
from explicable.domains.rover.template import scenario_task
from explicable.experiments import plots
from explicable.experiments.common import (
    ModelRef,
    expd_plan,
    expd_weights,
    ff_plan,
    fresh_problem,
    plan_names,
    rounded,
    significant,
)
from explicable.experiments.protocol import Context, Outcome, Row, Section
from explicable.experiments.report import check, fmt, fmt_p, table
from explicable.experiments.runner import Sizes, task_seed
from explicable.experiments.schema import E9_KEYS, E9_PLANNING_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.labels.measures import beta, theta
from explicable.labels.records import Record

PAPER = ("not in the paper: its CRF is trained and tested on one labelling scheme (its "
         "people's); here on observers whose rules the features were not written from.")
#: test annotators a plan of a noisy observer (or a population); the reference majority's
TEST_ANNOTATORS = 5
REFERENCE_ANNOTATORS = 9
#: the plan-features-only ablation's configuration
ABLATION = "plan"


def _relabel(records: Sequence[Record], observer: str, k: int, seed: int) -> list[Record]:
    return obs.relabel(records, observer, k, seed)


def _by_plan(records: Sequence[Record]) -> dict[str, list[Record]]:
    out: dict[str, list[Record]] = {}
    for r in records:
        out.setdefault(obs.plan_id(r), []).append(r)
    return out


def _ratios(pred: Sequence[Any], group: Sequence[Record]) -> tuple[float, float]:
    t = mean([theta(r.labels) for r in group])
    b = mean([beta(r.labels) for r in group])
    return (theta(pred) / t if t else 1.0), (beta(pred) / b if b else 1.0)


def learning_task(item: tuple[str, int, int, str, Sizes, list[Record], list[Record], int],
                  seed: int) -> Row:
    """One model: an observer, training size and annotators; its test scores."""
    observer, n, k, features, sz, train_pool, test_pool, base = item
    spec = obs.parse(observer)
    test_k = 1 if spec.deterministic else TEST_ANNOTATORS
    train = _relabel(train_pool[:n], observer, k, task_seed(base, "e9-train", 0))
    test = _by_plan(_relabel(test_pool, observer, test_k, task_seed(base, "e9-test", 0)))
    start = time.process_time()
    model = LabelModel(features=features, cv=sz.e9_cv, seed=seed).fit(train)
    train_s = time.process_time() - start
    hits = total = 0
    th: list[float] = []
    be: list[float] = []
    for group in test.values():
        pred = model.predict_one(group[0])
        for r in group:
            hits += sum(p == t for p, t in zip(pred, r.labels, strict=True))
            total += len(r.labels)
        a, b = _ratios(pred, group)
        th.append(a)
        be.append(b)
    if spec.deterministic:
        ceiling = 1.0
    else:
        ref = _by_plan(obs.majority(_relabel(test_pool, observer, REFERENCE_ANNOTATORS,
                                             task_seed(base, "e9-reference", 0))))
        ch = ct = 0
        for pid, group in test.items():
            m = ref[pid][0].labels
            for r in group:
                ch += sum(p == t for p, t in zip(m, r.labels, strict=True))
                ct += len(r.labels)
        ceiling = ch / ct
    chosen = model.features_ if model.selection_ is None else model.selection_.best.features
    mode = "all" if model.selection_ is None else model.selection_.best.mode
    acc = hits / total
    return {"observer": observer, "n_train": n, "annotators": k, "features": features,
            "chosen": chosen, "mode": mode, "accuracy": rounded(acc), "ceiling": rounded(ceiling),
            "gap": rounded(ceiling - acc),
            "theta_ratio_mean": rounded(mean(th)), "theta_ratio_std": rounded(statistics.pstdev(th)),
            "beta_ratio_mean": rounded(mean(be)), "beta_ratio_std": rounded(statistics.pstdev(be)),
            "train_s": round(train_s, 3), "model": ModelRef.from_model(model)}


def planning_task(item: tuple[str, ModelRef, int, Sizes, list[Record], int], seed: int) -> Row:
    """The observer's judgement of the planners with its largest model."""
    observer, ref, n, sz, problems, base = item
    model = ref.get()
    spec = obs.parse(observer)
    k = 1 if spec.deterministic else TEST_ANNOTATORS
    rng = random.Random(seed)
    weights = expd_weights("theta")

    def judged(scn_record: Record, plan: list[str], tag: str) -> float:
        rec = rover.make_record(0, Scenario.from_json(scn_record.scenario), plan)
        rec.id = f"{scn_record.id}-{tag}"
        got = _relabel([rec], observer, k, task_seed(base, "e9-judge", 0))
        return mean([theta(r.labels) for r in got])

    sel = {"expd": [], "rand": [], "oracle": []}
    ffs: list[float] = []
    expds: list[float] = []
    for i, r in enumerate(problems):
        scn = Scenario.from_json(r.scenario)
        cands = random_optimal_plans(scn, sz.e9_candidates, random.Random(f"{seed}/{i}"))
        recs = [rover.make_record(0, scn, p) for p in cands]
        true = [judged(r, p, f"c{j}") for j, p in enumerate(cands)]
        pred = [theta(model.predict_one(x)) for x in recs]
        sel["expd"].append(true[max(range(len(cands)), key=lambda j: (pred[j], -j))])
        sel["rand"].append(true[rng.randrange(len(cands))])
        sel["oracle"].append(max(true))
        task = scenario_task(scn, "agent")
        fresh_problem()
        ff = plan_names(ff_plan(task))
        fresh_problem()
        ex = plan_names(expd_plan(task, model, public_goal(scn), weights, sz.expd_time_limit,
                                  sz.expd_node_limit)) or ff
        ffs.append(judged(r, ff, "ff"))
        expds.append(judged(r, ex, "expd"))
    return {"observer": observer, "n_train": n, "n_problems": len(problems),
            "expd_select_theta": rounded(mean(sel["expd"])),
            "rand_theta": rounded(mean(sel["rand"])),
            "oracle_theta": rounded(mean(sel["oracle"])),
            "ff_theta": rounded(mean(ffs)), "ffexpd_theta": rounded(mean(expds)),
            "p_ffexpd_ff": significant(paired_t(expds, ffs).p) if len(ffs) > 1 else None}


def run(ctx: Context) -> Outcome:
    sz = ctx.settings.sizes
    base = task_seed(ctx.settings.seed, "e9", 0)
    largest = max(sz.e9_sizes)
    train_pool = rover.generate(largest, max_hidden=3, min_hidden=1,
                                seed=task_seed(base, "e9-train-plans", 0), planner="optimal")
    test_pool = rover.generate(sz.e9_test, max_hidden=3, min_hidden=1,
                               seed=task_seed(base, "e9-test-plans", 0), planner="optimal")
    items = []
    for observer in sz.e9_observers:
        det = obs.parse(observer).deterministic
        for n in sz.e9_sizes:
            for k in ((1,) if det else sz.e9_annotators):
                items.append((observer, n, k, sz.e9_features, sz, train_pool, test_pool, base))
        items.append((observer, largest, 1, ABLATION, sz, train_pool, test_pool, base))
    rows = ctx.executor.map(learning_task, items, "E9", "E9 other observers")
    models = {}
    for r in rows:
        if r["features"] != ABLATION and r["n_train"] == largest:
            cur = models.get(r["observer"])
            if cur is None or r["annotators"] > cur[1]:
                models[r["observer"]] = (r["model"], r["annotators"])
    problems = test_pool[:sz.e9_problems]
    plan_items = [(o, models[o][0], largest, sz, problems, base) for o in sz.e9_observers]
    planning = ctx.executor.map(planning_task, plan_items, "E9-planning", "E9 planning")
    for r in rows:
        r.pop("model")
    return Outcome(results={"E9": rows, "E9_planning": planning},
                   tables={"e9": rows, "e9_planning": planning},
                   info={"E9": {"observers": list(sz.e9_observers), "sizes": list(sz.e9_sizes),
                                "test": sz.e9_test}})


def targets(rows: Sequence[Row]) -> list[tuple[str, bool | None]]:
    """The targets on these rows: deterministic observers at 400 plans (accuracy >= 0.98,
    θ ratio std <= 0.03, β ratio std <= 0.08) and 50 plans (>= 0.95); a population within
    0.01 of its ceiling with θ ratio std <= 0.04 (at the largest size)."""
    out: list[tuple[str, bool | None]] = []
    main = [r for r in rows if r["features"] != ABLATION]
    det = [r for r in main if obs.parse(r["observer"]).deterministic]
    at400 = [r for r in det if r["n_train"] == 400]
    at50 = [r for r in det if r["n_train"] == 50]
    if at400:
        out.append(("400 plans: accuracy >= 0.98 for every deterministic observer",
                    all(r["accuracy"] >= 0.98 for r in at400)))
        out.append(("400 plans: θ ratio std <= 0.03", all(r["theta_ratio_std"] <= 0.03
                                                          for r in at400)))
        out.append(("400 plans: β ratio std <= 0.08", all(r["beta_ratio_std"] <= 0.08
                                                          for r in at400)))
    if at50:
        out.append(("50 plans: accuracy >= 0.95", all(r["accuracy"] >= 0.95 for r in at50)))
    pop = [r for r in main if r["observer"].startswith("population")]
    if pop:
        big = max(r["n_train"] for r in pop)
        top = [r for r in pop if r["n_train"] == big]
        out.append((f"population, {big} plans: accuracy within 0.01 of the ceiling",
                    all(r["gap"] <= 0.01 for r in top)))
        out.append((f"population, {big} plans: θ ratio std <= 0.04",
                    all(r["theta_ratio_std"] <= 0.04 for r in top)))
    return out


def report_lines(rows: Sequence[Row], planning: Sequence[Row]) -> list[str]:
    main = [r for r in rows if r["features"] != ABLATION]
    out = table(["observer", "plans", "annotators", "chosen features", "accuracy", "ceiling",
                 "θ ratio mean ± std", "β ratio mean ± std", "train CPU s"],
                [[r["observer"], str(r["n_train"]), str(r["annotators"]),
                  r["chosen"].replace("plan,progress", "base") + f" ({r['mode']})",
                  fmt(r["accuracy"]), fmt(r["ceiling"]),
                  f"{fmt(r['theta_ratio_mean'])} ± {fmt(r['theta_ratio_std'])}",
                  f"{fmt(r['beta_ratio_mean'])} ± {fmt(r['beta_ratio_std'])}",
                  fmt(r["train_s"], 1)] for r in main])
    abl = [r for r in rows if r["features"] == ABLATION]
    if abl:
        full = {(r["observer"], r["n_train"]): r for r in main if r["annotators"] == 1}
        out += ["", "Plan features only (the paper's), beside the chosen set, at the largest "
                    "size, one annotator a plan:", ""]
        out += table(["observer", "plans", "accuracy, plan only", "accuracy, chosen"],
                     [[r["observer"], str(r["n_train"]), fmt(r["accuracy"]),
                       fmt(full.get((r["observer"], r["n_train"]), {}).get("accuracy"))]
                      for r in abl])
    if planning:
        out += ["", "Judged by each observer (mean θ of its annotators), with its largest "
                    "model: selection among random optimal plans of a scenario, and synthesis:",
                ""]
        out += table(["observer", "problems", "EXPD-SELECT", "RAND", "ORACLE", "FF", "FF-EXPD",
                      "p (FF-EXPD vs FF)"],
                     [[r["observer"], str(r["n_problems"]), fmt(r["expd_select_theta"]),
                       fmt(r["rand_theta"]), fmt(r["oracle_theta"]), fmt(r["ff_theta"]),
                       fmt(r["ffexpd_theta"]), fmt_p(r["p_ffexpd_ff"])] for r in planning])
    ts = targets(rows)
    if ts:
        out += ["", "Targets:", ""] + [f"* {name}: {check(ok)}" for name, ok in ts]
    return out


def plot(rows: Sequence[Row], path: Path) -> None:
    """Learning curves: accuracy (left) and θ ratio std (right) by training plans."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    ax, ax2 = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    main = [r for r in rows if r["features"] != ABLATION]
    for key in sorted({(r["observer"], r["annotators"]) for r in main}):
        pts = sorted((r["n_train"], r["accuracy"], r["theta_ratio_std"], r["ceiling"])
                     for r in main if (r["observer"], r["annotators"]) == key)
        label = f"{key[0]} ×{key[1]}"
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
        ax2.plot([p[0] for p in pts], [p[2] for p in pts], marker="o", label=label)
    for a in (ax, ax2):
        a.set_xscale("log")
        a.set_xlabel("training plans")
    ax.axhline(0.98, color="#999999", lw=0.8, ls="--")
    ax.set_ylabel("label accuracy")
    ax.set_title("E9: accuracy against each observer")
    ax2.axhline(0.03, color="#999999", lw=0.8, ls="--")
    ax2.set_ylabel("std of θ̂/θ per test plan")
    ax2.set_title("E9: θ ratio spread")
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    plots.save_figure(fig, path)


class E9:
    """E9 in ``explicable reproduce`` (module docstring); needs no preparation."""

    names = ("E9",)
    description = "other observers"
    schema = {"E9": (E9_KEYS, True), "E9_planning": (E9_PLANNING_KEYS, True)}
    implies: Mapping[str, str] = {}
    preparations: Mapping[str, Any] = {}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ()

    def run(self, ctx: Context) -> Outcome:
        return run(ctx)

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plot(results["E9"], out / "e9.png")
        return {"E9": "e9.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        return [Section("E9", "E9 — other observers", PAPER,
                        report_lines(results["E9"], results.get("E9_planning", [])))]


EXPERIMENT = E9()
