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
from functools import partial
from typing import Any

from explicable.experiments.common import (
    ModelRef,
    ff_plan,
    plan_names,
    predicted,
    rounded,
    rover_record,
    rover_task,
    rover_truth,
)
from explicable.experiments.runner import Executor, Sizes
from explicable.experiments.stats import mean, paired_t


def _candidates(rng: random.Random, k: int, count: int) -> list[Any]:
    """The public part of a random scenario and ``count`` variants with 1..k hidden goals."""
    from explicable.domains.rover.scenario import generate_scenario

    base = generate_scenario(rng, max_hidden=0, min_hidden=0)
    w, h = base.grid
    used = {base.rover, *base.resources, *base.storages, *base.observations}
    free = [(i % w, i // w) for i in range(w * h) if (i % w, i // w) not in used]
    out = []
    for _ in range(count):
        n = rng.randint(1, min(k, len(free)))
        out.append(dataclasses.replace(base, hidden=tuple(rng.sample(free, n))))
    return out


def _argmax(values: list[float]) -> int:
    """The index of the largest value (the first one on ties)."""
    return max(range(len(values)), key=lambda i: (values[i], -i))


def goal_task(item: tuple[int, int, int, ModelRef], seed: int) -> dict[str, Any]:
    """One public goal of E2: plan, label and predict its candidates; the three choices."""
    k, index, count, ref = item
    model = ref.get()
    rng = random.Random(seed)
    rows = []
    for j, scn in enumerate(_candidates(rng, k, count)):
        res = ff_plan(rover_task(scn))
        plan = plan_names(res)
        if plan is None:  # cannot happen on the open rover grid; keep the run going
            continue
        rec = rover_record(scn, plan, f"e2-k{k}-g{index:03d}-c{j:02d}")
        t_hat, b_hat = predicted(model, rec)
        t, b = rover_truth(scn, plan)
        rows.append({"k": k, "goal": index, "candidate": j, "hidden": len(scn.hidden),
                     "steps": len(plan), "pred_theta": t_hat, "pred_beta": b_hat,
                     "theta": t, "beta": b})
    pick = {}
    for m in ("theta", "beta"):
        pick[f"expd_{m}"] = _argmax([r[f"pred_{m}"] for r in rows])
        pick[f"oracle_{m}"] = _argmax([r[m] for r in rows])
    pick["rand"] = random.Random(seed ^ 0x5EED).randrange(len(rows))
    out = {"k": k, "goal": index, "n_candidates": len(rows)}
    for m in ("theta", "beta"):
        out[f"expd_{m}"] = rows[pick[f"expd_{m}"]][m]
        out[f"rand_{m}"] = rows[pick["rand"]][m]
        out[f"oracle_{m}"] = rows[pick[f"oracle_{m}"]][m]
    return {"goal": out, "candidates": rows}


def run(ex: Executor, sizes: Sizes, ref: ModelRef) -> dict[str, Any]:
    """E2's results rows and its CSV tables (``e2`` rows, ``e2_goals``,
    ``e2_candidates``)."""
    results, goals, cands = [], [], []
    for k in sizes.ks:
        items = [(k, i, sizes.e2_candidates, ref) for i in range(sizes.e2_goals)]
        outs = ex.map(partial(goal_task), items, f"E2-k{k}", f"E2 k={k}")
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
            row[f"p_{m}"] = rounded(paired_t(e, r).p, 8)
        results.append({key: row[key] for key in (
            "k", "n_goals", "expd_theta", "rand_theta", "oracle_theta", "p_theta",
            "expd_beta", "rand_beta", "oracle_beta", "p_beta")})
    return {"rows": results, "tables": {"e2": results, "e2_goals": goals,
                                        "e2_candidates": cands}}
