"""E8: explanations, the balanced planner and obfuscation.

* **Explanations.** The blocks test set's OPT plans (Fast Downward) are explained to the
  human of spec 3.3 (``human_domain.pddl``: every action costs 1) by their minimally
  complete explanation (:mod:`explicable.explain.reconcile`), with per-action explanations;
  ``e8_rover`` E3-like rover problems (1..``e8_max_hidden`` hidden goals) have one random
  optimal plan for ``G'`` each, explained to the human who knows the public goal ``G``.
  Reported: explanation sizes, model differences, checked edit sets, times; every
  explanation is verified (the plan optimal in the updated model) before it is counted.
* **Balancing.** For each explained problem, the FF-EXPD plan (E6's weights on the blocks,
  E3's on the rover) against the optimal plan plus its explanation, by cost + C × size
  (:func:`explicable.explain.balanced.choose`), for C in :data:`COSTS`.
* **Obfuscation.** E3's problems (``e8_obfuscate`` scenarios, kept when FF's predicted θ is
  below ``e3_keep_below``): FF against FF-EXPD with the obfuscating objective (E3's θ-only
  weights turned negative, :data:`OBFUSCATE_SEARCH`, plans at most 1.5 × FF's length); ground-truth θ and β (spec
  3.2), paired two-sided t-tests, plan lengths, how often the guard fell back to FF's plan.
"""

from __future__ import annotations

import io
import random
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from explicable.datasets.blocks import labeller
from explicable.domains import domain_path
from explicable.domains.blocks.scenario import domain_text, human_domain_text, public_goal
from explicable.domains.blocks.template import agent_task
from explicable.domains.rover.scenario import generate_scenario, problem_pddl
from explicable.domains.rover.scenario import public_goal as rover_public_goal
from explicable.domains.rover.solver import random_optimal_plans
from explicable.experiments.common import (
    ModelRef,
    expd_plan,
    expd_weights,
    ff_plan,
    fresh_problem,
    plan_names,
    predicted,
    rounded,
    rover_record,
    rover_task,
    rover_truth,
    significant,
)
from explicable.experiments.e3_e4 import SEARCH
from explicable.experiments.protocol import Context, Outcome, Row, Section
from explicable.experiments.report import fmt, fmt_p, pct, table
from explicable.experiments.runner import Sizes
from explicable.experiments.schema import E8_BALANCED_KEYS, E8_KEYS
from explicable.experiments.stats import mean, paired_t
from explicable.explain.balanced import choose
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer
from explicable.fileio import atomic_write_bytes
from explicable.model.ground import read_text
from explicable.search import fast_downward
from explicable.synthesis import ff_expd

#: the explanation costs C of the balanced planner's sweep (in action-cost units)
COSTS = (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 10.0)
#: Fast Downward's search for the rover's checks: A* with iPDB (LM-cut takes 3x longer on
#: these tasks; both are admissible, so the explanations are the same)
ROVER_SEARCH = "astar(ipdb(max_time=1))"
#: how the obfuscating FF-EXPD searches: one rollout policy, no lookahead (every
#: applicable action is a candidate there, so E3's lookahead would score every child)
OBFUSCATE_SEARCH = {"lookahead": False, "policies": 1, "fallback_lookahead": False}
#: the obfuscating search's expansions: past them the guard returns FF's plan (a complete
#: search that looks for long, inexplicable plans can take long on a few problems)
OBFUSCATE_NODES = 2_000
#: seconds per explanation (a safety net; none of the runs' explanations comes near it)
EXPLAIN_TIME_LIMIT = 300.0

PAPER = ("no experiment in the paper: it names explanations and the adversarial use as "
         "extensions.")


def _explain_row(models: ModelPair, plan: list[str], per_action: bool,
                 search: str | None) -> dict[str, Any]:
    x = Explainer(models, plan, EXPLAIN_TIME_LIMIT, search=search).explain(
        per_action=per_action)
    return {"size": len(x.edits), "differences": len(x.differences),
            "relevant": len(x.relevant), "checked": x.checked,
            "explain_time_s": round(x.time_s, 4), "verified": x.verified.complete,
            "plan_cost": x.plan_cost, "human_cost": x.human_optimal_cost,
            "explanation": " ; ".join(e.text() for e in x.edits),
            "inexplicable": len(x.actions),
            "per_action_sizes": " ".join("-" if a["edits"] is None else str(len(a["edits"]))
                                         for a in x.actions)}


def blocks_task(item: tuple[Any, ModelRef, Sizes], seed: int) -> Row:
    """One blocks test problem: OPT's explanation and FF-EXPD's plan cost."""
    prob, ref, sizes = item
    opt = fast_downward.solve(domain_text(), prob.problem)
    if opt.plan is None:
        raise RuntimeError(f"Fast Downward found no plan for {prob.group}")
    models = ModelPair(domain_text(), prob.problem, human_domain_text())
    row: Row = {"domain": "blocks", "problem": prob.group, "opt_cost": opt.cost}
    row.update(_explain_row(models, list(opt.plan), True, None))
    task = agent_task(prob.scenario)
    res = expd_plan(task, ref.get(), public_goal(prob.scenario), expd_weights("default"),
                    sizes.expd_time_limit, sizes.expd_node_limit)
    plan = plan_names(res) or list(opt.plan)
    row["expd_cost"] = task.plan_cost(task.plan_operators(plan))
    row["expd_theta"] = labeller(prob).explicable_share(plan)
    return row


def rover_explain_task(item: tuple[int, ModelRef, Sizes], seed: int) -> Row:
    """One E3-like rover problem: a random optimal plan's explanation, FF-EXPD's length."""
    index, ref, sizes = item
    rng = random.Random(seed)
    scn = generate_scenario(rng, max_hidden=sizes.e8_max_hidden, min_hidden=1)
    plan = random_optimal_plans(scn, 1, rng)[0]
    dom = read_text(domain_path("rover", None), "domain")
    models = ModelPair(dom, problem_pddl(scn), dom, None, rover_public_goal(scn))
    row: Row = {"domain": "rover", "problem": index, "hidden": len(scn.hidden),
                "opt_cost": len(plan)}
    row.update(_explain_row(models, list(plan), False, ROVER_SEARCH))
    task = rover_task(scn)
    res = expd_plan(task, ref.get(), rover_public_goal(scn), expd_weights("theta"),
                    sizes.expd_time_limit, sizes.expd_node_limit, **SEARCH["E3"])
    row["expd_cost"] = len(plan_names(res) or plan)
    return row


def obfuscate_task(item: tuple[int, ModelRef, Sizes], seed: int) -> Row:
    """One of E3's problems: FF against obfuscating FF-EXPD (kept problems only)."""
    index, ref, sizes = item
    model = ref.get()
    rng = random.Random(seed)
    scn = generate_scenario(rng, max_hidden=sizes.e3_max_hidden, min_hidden=1)
    task = rover_task(scn)
    ff = ff_plan(task)
    plan = plan_names(ff) or []
    t_hat, _ = predicted(model, rover_record(scn, plan, f"e8-p{index:03d}"))
    row: Row = {"problem": index, "hidden": len(scn.hidden), "kept": t_hat < sizes.e3_keep_below}
    if not row["kept"]:
        return row
    nodes = min(OBFUSCATE_NODES, sizes.expd_node_limit or OBFUSCATE_NODES)
    fresh_problem()
    res = ff_expd.solve(task, model, rover_public_goal(scn), expd_weights("theta"),
                        sizes.expd_time_limit, nodes, objective="obfuscate", **OBFUSCATE_SEARCH)
    obf = plan_names(res) or plan
    row["ff_theta"], row["ff_beta"] = rover_truth(scn, plan)
    row["obf_theta"], row["obf_beta"] = rover_truth(scn, obf)
    row["ff_steps"], row["obf_steps"] = len(plan), len(obf)
    row["guard"] = res.report.obfuscation_guard or "ff"
    row["obf_time_s"] = round(res.time_s, 4)
    return row


def _stats(rows: Sequence[Row], pre: str) -> dict[str, Any]:
    sizes = [r["size"] for r in rows]
    times = [r["explain_time_s"] for r in rows]
    return {f"{pre}_n": len(rows), f"{pre}_size_mean": rounded(mean(sizes), 4),
            f"{pre}_size_max": max(sizes) if sizes else None,
            f"{pre}_differences_mean": rounded(mean([r["differences"] for r in rows]), 4),
            f"{pre}_time_mean_s": rounded(mean(times), 4),
            f"{pre}_time_max_s": rounded(max(times), 4) if times else None,
            f"{pre}_verified": sum(1 for r in rows if r["verified"])}


def balanced_rows(blocks: Sequence[Row], rover: Sequence[Row]) -> list[Row]:
    """Per explanation cost C: the share of problems where the balanced planner explains
    the optimal plan, and the mean score of its choice, per domain."""
    out = []
    for c in COSTS:
        row: Row = {"explanation_cost": c}
        for pre, rows in (("blocks", blocks), ("rover", rover)):
            picks = [choose(r["expd_cost"], r["opt_cost"], r["size"], c) for r in rows]
            row[f"{pre}_explain"] = rounded(mean([p.chosen == "explain" for p in picks]), 4)
            row[f"{pre}_score"] = rounded(mean([p.scores[p.chosen] for p in picks]), 4)
        out.append(row)
    return out


def run(ctx: Context) -> dict[str, Any]:
    """E8's summary, balanced rows and per-problem tables."""
    sz, ex = ctx.settings.sizes, ctx.executor
    ref_b, probs = ctx.prepared["blocks model"], ctx.prepared["blocks problems"]
    ref_r = ctx.prepared["rover model"]
    blocks = ex.map(blocks_task, [(p, ref_b, sz) for p in probs], "E8-blocks",
                    "E8 blocks explanations")
    rover = ex.map(rover_explain_task, [(i, ref_r, sz) for i in range(sz.e8_rover)], "E8-rover",
                   "E8 rover explanations")
    obf = ex.map(obfuscate_task, [(i, ref_r, sz) for i in range(sz.e8_obfuscate)], "E8-obf",
                 "E8 obfuscation")
    kept = [r for r in obf if r["kept"]]
    summary: dict[str, Any] = {**_stats(blocks, "blocks"), **_stats(rover, "rover"),
                               "rover_hidden_mean": rounded(mean([r["hidden"] for r in rover]),
                                                            4),
                               "obf_n": len(kept)}
    for m in ("theta", "beta"):
        f, o = [r[f"ff_{m}"] for r in kept], [r[f"obf_{m}"] for r in kept]
        summary[f"ff_{m}"], summary[f"obf_{m}"] = rounded(mean(f)), rounded(mean(o))
        summary[f"p_{m}"] = significant(paired_t(o, f).p)
    summary["ff_steps"] = rounded(mean([r["ff_steps"] for r in kept]), 4)
    summary["obf_steps"] = rounded(mean([r["obf_steps"] for r in kept]), 4)
    summary["obf_guard_ff"] = sum(1 for r in kept if r["guard"] == "ff")
    return {"summary": summary, "balanced": balanced_rows(blocks, rover),
            "explanations": list(blocks) + list(rover), "obfuscation": kept}


def report_lines(s: Mapping[str, Any], balanced: Sequence[Row],
                 explanations: Sequence[Row]) -> list[str]:
    """E8's report: explanation sizes and times, the balanced planner's choices, the
    obfuscation's measures."""
    out = ["Explanations (minimally complete, each verified with Fast Downward before it "
           "counts):", ""]
    out += table(["domain", "plans", "verified", "edits (mean / max)", "differences (mean)",
                  "time (mean / max, s)"],
                 [[d, str(s[f"{d}_n"]), str(s[f"{d}_verified"]),
                   f"{fmt(s[f'{d}_size_mean'], 2)} / {s[f'{d}_size_max']}",
                   fmt(s[f"{d}_differences_mean"], 2),
                   f"{fmt(s[f'{d}_time_mean_s'], 2)} / {fmt(s[f'{d}_time_max_s'], 2)}"]
                  for d in ("blocks", "rover")])
    out += ["", f"Rover problems: {fmt(s['rover_hidden_mean'], 2)} hidden goals on average.",
            ""]
    blocks = [r for r in explanations if r["domain"] == "blocks"]
    if blocks:
        out += table(["blocks problem", "OPT cost", "human's optimum", "explanation",
                      "per-action sizes"],
                     [[r["problem"], str(r["opt_cost"]), str(r["human_cost"]),
                       r["explanation"] or "–", r["per_action_sizes"] or "–"] for r in blocks])
        out.append("")
    out += ["Balanced planner: the share of problems where the optimal plan plus its "
            "explanation beats the explicable plan (FF-EXPD) by cost + C × edits:", ""]
    out += table(["C", "blocks: explain", "blocks: mean score", "rover: explain",
                  "rover: mean score"],
                 [[fmt(r["explanation_cost"], 1), pct(r["blocks_explain"]),
                   fmt(r["blocks_score"], 2), pct(r["rover_explain"]), fmt(r["rover_score"], 2)]
                  for r in balanced])
    out += ["", f"Obfuscation on E3's problems ({s['obf_n']} kept; FF-EXPD minimizing θ̂, "
            "plans at most 1.5 × FF's length):", ""]
    out += table(["", "FF", "obfuscating FF-EXPD", "p (paired)"],
                 [["θ", fmt(s["ff_theta"]), fmt(s["obf_theta"]), fmt_p(s["p_theta"])],
                  ["β", fmt(s["ff_beta"]), fmt(s["obf_beta"]), fmt_p(s["p_beta"])],
                  ["steps", fmt(s["ff_steps"], 1), fmt(s["obf_steps"], 1), "–"]])
    out += ["", f"The guard fell back to FF's plan on {s['obf_guard_ff']} problem(s)."]
    return out


def plot(summary: Mapping[str, Any], balanced: Sequence[Row], path: Path) -> None:
    """E8: explanation sizes (left), the balanced planner's choices by C (middle), θ and β
    of FF and obfuscating FF-EXPD (right)."""
    fig = Figure(figsize=(13, 4))
    ax = fig.add_subplot(1, 3, 1)
    ds = ["blocks", "rover"]
    ax.bar([0, 1], [float(summary[f"{d}_size_mean"] or 0) for d in ds], 0.5,
           color="#1f77b4", label="mean edits")
    ax.plot([0, 1], [float(summary[f"{d}_size_max"] or 0) for d in ds], "k_", ms=30,
            label="max")
    ax.set_xticks([0, 1])
    ax.set_xticklabels([f"{d}\n({summary[f'{d}_n']} plans)" for d in ds])
    ax.set_ylabel("explanation size (edits)")
    ax.set_title("E8: minimally complete explanations")
    ax.legend(fontsize=8)
    ax2 = fig.add_subplot(1, 3, 2)
    cs = [r["explanation_cost"] for r in balanced]
    for d, color in (("blocks", "#2ca02c"), ("rover", "#d62728")):
        ax2.plot(cs, [float(r[f"{d}_explain"] or 0) for r in balanced], "o-", color=color,
                 label=d)
    ax2.set_xlabel("explanation cost C per edit")
    ax2.set_ylabel("share choosing optimal plan + explanation")
    ax2.set_ylim(-0.05, 1.05)
    ax2.set_title("balanced planner")
    ax2.legend(fontsize=8)
    ax3 = fig.add_subplot(1, 3, 3)
    w = 0.38
    for i, (name, color) in enumerate((("ff", "#7f7f7f"), ("obf", "#9467bd"))):
        ax3.bar([x + (i - 0.5) * w for x in (0, 1)],
                [float(summary[f"{name}_{m}"] or 0) for m in ("theta", "beta")], w,
                color=color, label="FF" if name == "ff" else "obfuscating FF-EXPD")
    ax3.set_xticks([0, 1])
    ax3.set_xticklabels(["θ", "β"])
    ax3.set_ylim(0, 1.05)
    ax3.set_title(f"obfuscation ({summary['obf_n']} problems)")
    ax3.legend(fontsize=8)
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, metadata={"Software": None})
    atomic_write_bytes(path, buf.getvalue())


class E8:
    """E8 in ``explicable reproduce``: both models and the blocks test problems prepared."""

    names = ("E8",)
    description = "explanations, balancing, obfuscation"
    schema = {"E8": (E8_KEYS, False), "E8_balanced": (E8_BALANCED_KEYS, True)}
    implies: Mapping[str, str] = {}
    preparations: Mapping[str, Any] = {}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ("blocks problems", "blocks model", "rover model")

    def run(self, ctx: Context) -> Outcome:
        o = run(ctx)
        return Outcome(results={"E8": o["summary"], "E8_balanced": o["balanced"]},
                       tables={"e8": [o["summary"]], "e8_balanced": o["balanced"],
                               "e8_explanations": o["explanations"],
                               "e8_obfuscation": o["obfuscation"]},
                       info={"E8": {"explanations": o["explanations"]}})

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plot(results["E8"], results["E8_balanced"], out / "e8.png")
        return {"E8": "e8.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        return [Section("E8", "E8 — explanations, balancing, obfuscation", PAPER,
                        report_lines(results["E8"], results["E8_balanced"],
                                     info.get("E8", {}).get("explanations", [])))]


EXPERIMENT = E8()
