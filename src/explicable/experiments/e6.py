"""E6: the blocks world with heavy and light blocks, OPT vs FF-EXPD (spec 3.3, 7).

FF-EXPD runs with :data:`explicable.synthesis.ff_expd.DEFAULT_WEIGHTS`. Beside OPT stands
plain FF, a baseline that needs no model: FF counts every action as 1, so it plans in the
human's model, where no block is heavy.

A model is trained on the blocks training set (23 problems, about 15,000 renamed
samples); on each of the 8 test problems, OPT (Fast Downward, A* with an admissible
heuristic) and FF-EXPD with that model plan for the tower. The simulated human of spec 3.3
labels both plans. Reported: the share of explicable actions over all actions of all plans
(the paper's 77.8 % vs 97.3 %), the mean ``θ`` per problem, a paired two-sided t-test of
``θ`` over the problems, and the mean plan costs in the agent's model.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from explicable.datasets.blocks import labeller
from explicable.domains.blocks.scenario import domain_text, public_goal
from explicable.domains.blocks.template import agent_task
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
from explicable.experiments.report import check, fmt, fmt_p, pct, table
from explicable.experiments.runner import Executor, Sizes
from explicable.experiments.schema import E6_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.labels.measures import theta
from explicable.search import fast_downward

#: the planners of each problem: the paper's two and plain FF
PLANNERS = ("opt", "expd", "ff")
#: the paper's result (spec section 7)
PAPER = ("explicable actions 77.8 % (OPT) vs 97.3 % (FF-EXPD); mean θ 0.78 vs 0.98; "
         "p < 0.001 (13 people; here the simulated human of spec 3.3).")


def problem_task(item: tuple[Any, ModelRef, Sizes, dict[str, float]],
                 seed: int) -> dict[str, Any]:
    """One blocks test problem: OPT and FF-EXPD plans and their ground-truth labels."""
    prob, ref, sizes, weights = item
    human = labeller(prob)
    task = agent_task(prob.scenario)
    opt = fast_downward.solve(domain_text(), prob.problem, time_limit=sizes.expd_time_limit)
    if opt.plan is None:
        raise RuntimeError(f"Fast Downward found no plan for {prob.group}")
    fresh_problem()
    res = expd_plan(task, ref.get(), public_goal(prob.scenario), weights,
                    sizes.expd_time_limit, sizes.expd_node_limit)
    expd = plan_names(res)
    fallback = expd is None
    if expd is None:
        expd = list(opt.plan)
    fresh_problem()
    ff = ff_plan(task)
    if ff.plan is None:
        raise RuntimeError(f"FF found no plan for {prob.group}")
    row: dict[str, Any] = {"problem": prob.group, "height": prob.scenario.height,
                           "blocks": len(prob.scenario.blocks), "expd_fallback": fallback}
    for name, plan in (("opt", list(opt.plan)), ("expd", expd), ("ff", plan_names(ff))):
        labels = human.label(plan)
        row[f"{name}_steps"] = len(plan)
        row[f"{name}_explicable"] = sum(1 for lp in labels[1:] if lp.current)
        row[f"{name}_theta"] = theta(labels)
        row[f"{name}_cost"] = task.plan_cost(task.plan_operators(plan))
        row[f"{name}_plan"] = " ".join(plan)
    row["opt_time_s"], row["expd_time_s"], row["ff_time_s"] = opt.time_s, res.time_s, ff.time_s
    return row


def run(ex: Executor, sizes: Sizes, ref: ModelRef, probs: Sequence[Any],
        weights: dict[str, float] | None = None) -> dict[str, Any]:
    """E6's results object and its per-problem table, for the blocks test problems
    ``probs`` (:func:`explicable.datasets.blocks.test_problems`)."""
    w = dict(weights or expd_weights("default"))
    items = [(p, ref, sizes, w) for p in probs]
    rows = ex.map(problem_task, items, "E6", "E6 blocks")
    steps = {n: sum(r[f"{n}_steps"] for r in rows) for n in PLANNERS}
    share = {n: (sum(r[f"{n}_explicable"] for r in rows) / steps[n]) if steps[n] else None
             for n in PLANNERS}
    ot, et = [r["opt_theta"] for r in rows], [r["expd_theta"] for r in rows]
    ft = [r["ff_theta"] for r in rows]
    summary = {"n_problems": len(rows),
               "opt_explicable_share": rounded(share["opt"]),
               "expd_explicable_share": rounded(share["expd"]),
               "opt_theta": rounded(mean(ot)), "expd_theta": rounded(mean(et)),
               "p_theta": significant(paired_t(et, ot).p),
               "opt_cost": rounded(mean([r["opt_cost"] for r in rows]), 4),
               "expd_cost": rounded(mean([r["expd_cost"] for r in rows]), 4),
               "ff_explicable_share": rounded(share["ff"]), "ff_theta": rounded(mean(ft)),
               "p_ff_theta": significant(paired_t(et, ft).p),
               "ff_cost": rounded(mean([r["ff_cost"] for r in rows]), 4)}
    return {"summary": summary, "problems": rows, "weights": w,
            "fallbacks": sum(1 for r in rows if r["expd_fallback"])}


def report_lines(s: Mapping[str, Any], problems: Sequence[Row]) -> list[str]:
    """E6's report: OPT against FF-EXPD beside the paper, the test, each problem's plans."""
    out = table(["", "OPT", "FF-EXPD", "FF (unit costs)", "paper OPT", "paper FF-EXPD"],
                 [["explicable actions", pct(s["opt_explicable_share"]),
                   pct(s["expd_explicable_share"]), pct(s["ff_explicable_share"]), "77.8 %",
                   "97.3 %"],
                  ["mean θ", fmt(s["opt_theta"]), fmt(s["expd_theta"]), fmt(s["ff_theta"]),
                   "0.78", "0.98"],
                  ["mean cost", fmt(s["opt_cost"], 2), fmt(s["expd_cost"], 2),
                   fmt(s["ff_cost"], 2), "–", "–"]])
    out += ["", f"Paired t-test of θ over the {s['n_problems']} problems, FF-EXPD against "
                f"OPT: p = {fmt_p(s['p_theta'])} (paper: p < 0.001); against FF: p = "
                f"{fmt_p(s['p_ff_theta'])}. FF counts every action as 1, so it plans in the "
                "human's model (no block heavy) and needs no model of the human: a plan "
                "explicable to this human costs no learning here.", ""]
    if problems:
        out += table(["problem", "h", "blocks", "OPT plan (θ, cost)", "FF-EXPD plan (θ, cost)",
                      "FF plan (θ, cost)"],
                      [[p["problem"], str(p["height"]), str(p["blocks"]),
                        f"{p['opt_plan']} ({fmt(p['opt_theta'], 2)}, {p['opt_cost']})",
                        f"{p['expd_plan']} ({fmt(p['expd_theta'], 2)}, {p['expd_cost']})",
                        f"{p['ff_plan']} ({fmt(p['ff_theta'], 2)}, {p['ff_cost']})"]
                       for p in problems])
    share = s["expd_explicable_share"]
    out += ["", "Target: FF-EXPD at least 97 % explicable actions: "
            + check(None if share is None else share >= 0.97)]
    return out


class E6:
    """E6 in ``explicable reproduce``: the blocks model and test problems are prepared."""

    names = ("E6",)
    description = "OPT vs FF-EXPD"
    schema = {"E6": (E6_KEYS, False)}
    implies: Mapping[str, str] = {}
    preparations: Mapping[str, Any] = {}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ("blocks problems", "blocks model")

    def run(self, ctx: Context) -> Outcome:
        o = run(ctx.executor, ctx.settings.sizes, ctx.prepared["blocks model"],
                ctx.prepared["blocks problems"])
        return Outcome(results={"E6": o["summary"]},
                       tables={"e6": [o["summary"]], "e6_problems": o["problems"]},
                       info={"E6": {"problems": o["problems"], "weights": o["weights"],
                                    "fallbacks": o["fallbacks"]}})

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plots.plot_e6(results["E6"], info.get("E6", {}).get("problems", []), out / "e6.png")
        return {"E6": "e6.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        problems = info.get("E6", {}).get("problems", [])
        return [Section("E6", "E6 — blocks world, OPT vs FF-EXPD", PAPER,
                        report_lines(results["E6"], problems))]


EXPERIMENT = E6()
