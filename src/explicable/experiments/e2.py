"""E2: EXPD-SELECT vs RAND-SELECT (and ORACLE-SELECT) over candidate plans (spec 7).

For each maximum number of hidden goals ``k``: ``e2_goals`` public goals ``G`` (a random
scenario without hidden goals); for each, ``e2_candidates`` problems that add 1..k random
hidden goals to ``G`` (different ``G'``), each solved by FF. The candidates of one ``G`` are
selected among by predicted ``θ`` / ``β`` (EXPD-SELECT), uniformly at random
(RAND-SELECT) and by the ground truth (ORACLE-SELECT); the ground-truth measure of each
choice is recorded. EXPD and RAND are compared by a paired two-sided t-test over the public
goals (they pair: the same candidates).
"""

from __future__ import annotations

import dataclasses
import random
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from explicable.datasets.rover_human import label_plan
from explicable.domains.rover.scenario import generate_scenario
from explicable.experiments import plots
from explicable.experiments.common import (
    ModelRef,
    ff_plan,
    measures,
    plan_names,
    predicted,
    rounded,
    rover_record,
    rover_task,
    significant,
)
from explicable.experiments.protocol import Context, Outcome, Row, Section
from explicable.experiments.report import check, fmt, fmt_p, table
from explicable.experiments.runner import Executor, Sizes
from explicable.experiments.schema import E2_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.labels.records import Record
from explicable.synthesis import select

#: the paper's result (spec section 7)
PAPER = ("similar at small k, diverging as k grows; θ significant at 0.001 except k = 1; "
         "β significant at 0.01 at k = 3, 5, 6 (model from 1,900 plans; 50 public goals "
         "× 20 problems per k).")


def _candidates(rng: random.Random, k: int, count: int) -> list[Any]:
    """The public part of a random scenario and ``count`` variants with 1..k hidden goals."""
    base = generate_scenario(rng, max_hidden=0, min_hidden=0)
    w, h = base.grid
    used = {base.rover, *base.resources, *base.storages, *base.observations}
    free = [(i % w, i // w) for i in range(w * h) if (i % w, i // w) not in used]
    out = []
    for _ in range(count):
        n = rng.randint(1, min(k, len(free)))
        out.append(dataclasses.replace(base, hidden=tuple(rng.sample(free, n))))
    return out


class _Memo:
    """A model whose ``predict_measures`` is computed once per record id (EXPD-SELECT asks
    for θ̂ and β̂ separately)."""

    def __init__(self, model: Any):
        self.model = model
        self.cache: dict[str, tuple[float, float]] = {}

    def predict_measures(self, record: Record) -> tuple[float, float]:
        if record.id not in self.cache:
            self.cache[record.id] = predicted(self.model, record)
        return self.cache[record.id]


def goal_task(item: tuple[int, int, int, ModelRef], seed: int) -> dict[str, Any]:
    """One public goal of E2: plan, label and predict its candidates; the three choices
    (:mod:`explicable.synthesis.select`)."""
    k, index, count, ref = item
    model = _Memo(ref.get())
    rng = random.Random(seed)
    records, rows = [], []
    for j, scn in enumerate(_candidates(rng, k, count)):
        res = ff_plan(rover_task(scn))
        plan = plan_names(res)
        if plan is None:  # cannot happen on the open rover grid; keep the run going
            continue
        rec = rover_record(scn, plan, f"e2-k{k}-g{index:03d}-c{j:02d}")
        rec.labels = label_plan(scn, plan)
        records.append(rec)
        t_hat, b_hat = model.predict_measures(rec)
        t, b = measures(rec.labels)
        rows.append({"k": k, "goal": index, "candidate": j, "hidden": len(scn.hidden),
                     "steps": len(plan), "pred_theta": t_hat, "pred_beta": b_hat,
                     "theta": t, "beta": b})
    rand = select.rand_select(records, seed=rng.randrange(2 ** 32)).index
    out = {"k": k, "goal": index, "n_candidates": len(rows)}
    for m in ("theta", "beta"):
        out[f"expd_{m}"] = rows[select.expd_select(model, records, by=m).index][m]
        out[f"rand_{m}"] = rows[rand][m]
        out[f"oracle_{m}"] = rows[select.oracle_select(records, by=m).index][m]
    return {"goal": out, "candidates": rows}


def run(ex: Executor, sizes: Sizes, ref: ModelRef) -> dict[str, Any]:
    """E2's results rows and its CSV tables (``e2`` rows, ``e2_goals``,
    ``e2_candidates``)."""
    results, goals, cands = [], [], []
    for k in sizes.ks:
        items = [(k, i, sizes.e2_candidates, ref) for i in range(sizes.e2_goals)]
        outs = ex.map(goal_task, items, f"E2-k{k}", f"E2 k={k}")
        g = [o["goal"] for o in outs]
        goals += g
        for o in outs:
            cands += o["candidates"]
        row: dict[str, Any] = {"k": k, "n_goals": len(g)}
        for m in ("theta", "beta"):
            e = [x[f"expd_{m}"] for x in g]
            r = [x[f"rand_{m}"] for x in g]
            o = [x[f"oracle_{m}"] for x in g]
            row[f"expd_{m}"] = rounded(mean(e))
            row[f"rand_{m}"] = rounded(mean(r))
            row[f"oracle_{m}"] = rounded(mean(o))
            row[f"p_{m}"] = significant(paired_t(e, r).p)
        results.append({key: row[key] for key in E2_KEYS})
    return {"rows": results, "tables": {"e2": results, "e2_goals": goals,
                                        "e2_candidates": cands}}


def report_lines(rows: Sequence[Row]) -> list[str]:
    """E2's report: the table of rows and the targets."""
    out = table(["k", "goals", "θ EXPD", "θ RAND", "θ ORACLE", "p (θ)", "β EXPD", "β RAND",
                  "β ORACLE", "p (β)"],
                 [[str(r["k"]), str(r["n_goals"]), fmt(r["expd_theta"]), fmt(r["rand_theta"]),
                   fmt(r["oracle_theta"]), fmt_p(r["p_theta"]), fmt(r["expd_beta"]),
                   fmt(r["rand_beta"]), fmt(r["oracle_beta"]), fmt_p(r["p_beta"])] for r in rows])
    big = [r for r in rows if r["k"] >= 2]
    sig = all(r["p_theta"] is not None and r["p_theta"] < 0.01
              and r["expd_theta"] > r["rand_theta"] for r in big) if big else None
    near = all(r["expd_theta"] is not None and r["oracle_theta"]
               and r["expd_theta"] >= 0.95 * r["oracle_theta"] for r in big) if big else None
    out += ["", "Targets:", "",
            f"* EXPD θ above RAND with p < 0.01 for every k ≥ 2: {check(sig)}",
            f"* EXPD θ within 5 % of ORACLE for every k ≥ 2: {check(near)}"]
    return out


class E2:
    """E2 in ``explicable reproduce``: selection with the shared rover model."""

    names = ("E2",)
    description = "selection"
    schema = {"E2": (E2_KEYS, True)}
    implies: Mapping[str, str] = {}
    preparations: Mapping[str, Any] = {}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ("rover model",)

    def run(self, ctx: Context) -> Outcome:
        o = run(ctx.executor, ctx.settings.sizes, ctx.prepared["rover model"])
        return Outcome(results={"E2": o["rows"]}, tables=o["tables"])

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plots.plot_e2(results["E2"], out / "e2.png")
        return {"E2": "e2.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        return [Section("E2", "E2 — EXPD-SELECT vs RAND-SELECT (and ORACLE-SELECT)", PAPER,
                        report_lines(results["E2"]))]


EXPERIMENT = E2()
