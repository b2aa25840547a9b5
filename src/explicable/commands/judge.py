"""``explicable judge DOMAIN PROBLEM PLAN... [--model M] [--human-domain H]``: each plan
file labelled by the model-based human (θ, β) beside the model's prediction (θ̂, β̂), and
a summary comparing the plans."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

from explicable.commands.records import (
    add_goal_arguments,
    add_human_arguments,
    make_records,
    warn_uncovered,
)
from explicable.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("judge", help="judge and compare plan files: the labeller's θ/β "
                                     "beside the model's θ̂/β̂",
                       description="Label each PLAN with the model-based human (spec 3.4: an "
                                   "action is explicable when it shortens the distance to "
                                   "the public goal in the human's model) and, with "
                                   "--model, predict its labels; print θ and β of both per "
                                   "plan, then a summary: means, the model's errors (θ and "
                                   "β mean absolute error, label accuracy) and the plan "
                                   "each ranks first.")
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file (the agent's)")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("plans", nargs="+", metavar="PLAN", help="plan files (any planner's)")
    p.add_argument("--model", metavar="MODEL", help="a model of 'explicable train' (its task "
                   "vocabulary must be the plans')")
    p.add_argument("--human-domain", metavar="HUMAN.pddl",
                   help="the human's view of the domain (default: DOMAIN)")
    add_goal_arguments(p)
    add_human_arguments(p)
    p.add_argument("--json", action="store_true",
                   help='one JSON object per plan {"id", "plan_file", "length", "cost", '
                        '"theta", "beta", "human", "theta_pred", "beta_pred", "label_accuracy", '
                        '"time_s"}, then one {"summary": {...}}')
    p.set_defaults(func=run)


def summarize(rows: list[dict]) -> dict:
    """Means of θ and β (and θ̂, β̂), the model's errors and the first plan by each."""
    out: dict = {"plans": len(rows)}
    for key in ("theta", "beta", "theta_pred", "beta_pred"):
        vals = [r[key] for r in rows if r.get(key) is not None]
        if vals:
            out[f"mean_{key}"] = round(math.fsum(vals) / len(vals), 6)
    paired = [r for r in rows if r.get("theta_pred") is not None]
    if paired:
        for m in ("theta", "beta"):
            out[f"{m}_mae"] = round(math.fsum(abs(r[m] - r[f"{m}_pred"]) for r in paired)
                                    / len(paired), 6)
        n = sum(r["pairs"] for r in paired)
        out["label_accuracy"] = round(sum(r["pairs_equal"] for r in paired) / n, 6)
        out["best_by_model"] = _best(paired, "theta_pred", "beta_pred")
    out["best_by_judge"] = _best(rows, "theta", "beta")
    return out


def _best(rows: list[dict], first: str, second: str) -> list[str]:
    """The ids of the rows highest by ``first``, then ``second`` (several on a tie)."""
    top = max((r[first], r[second]) for r in rows)
    return [r["id"] for r in rows if (r[first], r[second]) == top]


def run(args: argparse.Namespace) -> int:
    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.datasets.vocabulary import task_specs
    from explicable.labels.measures import beta, theta
    from explicable.model.ground import ground_texts, read_text
    from explicable.model.simulate import validate

    if args.max_states < 1:
        raise InputError(f"--max-states must be at least 1, not {args.max_states}")
    if not 0 < args.fd_time_limit < math.inf:
        raise InputError(f"--fd-time-limit must be a positive number of seconds, not "
                         f"{args.fd_time_limit}")
    args.id_prefix = None
    records, uncovered = make_records(args.domain, args.problem, args.plans, args, ".")
    for r in records:   # the model's features read the domain file
        r.domain = str(Path(args.domain).resolve())
    warn_uncovered(uncovered, args.problem)
    model = None
    if args.model:
        from explicable.crf.estimator import LabelModel

        model = LabelModel.load(args.model)
        try:
            model.check_tasks(records[0])
        except InputError as exc:
            raise InputError(exc.message.replace(f"record {records[0].id!r}: ", "the plans' "),
                             args.model) from None
    human_path = args.human_domain or args.domain
    problem_text = records[0].problem or ""
    labeller = ModelBasedLabeller(read_text(human_path, "human domain"), problem_text,
                                  task_specs(records[0]), goal_atoms=records[0].public_goal,
                                  human=args.human, max_states=args.max_states,
                                  fd_time_limit=args.fd_time_limit,
                                  fallback=args.fallback, domain_name=human_path,
                                  problem_name=args.problem)
    agent = ground_texts(read_text(args.domain, "domain"), problem_text,
                         domain_name=args.domain, problem_name=args.problem)
    rows = []
    for path, r in zip(args.plans, records, strict=True):
        start = time.perf_counter()
        try:
            labels, info = labeller.label_with_info(r.plan, quiet=args.json)
        except InputError as exc:
            raise InputError(exc.message, path) from None
        except RuntimeError as exc:   # Fast Downward could not answer within its limit
            raise InputError(f"{exc} (a larger --fd-time-limit, --human bounded, or "
                             "--fallback bounded for such plans)", path) from None
        if "fallback" in info:
            sys.stderr.write(f"warning: {path}: judged by the bounded human: "
                             f"{info['fallback']['reason']}\n")
        row = {"id": r.id, "plan_file": str(path), "length": len(r.plan),
               "cost": validate(agent, r.plan).cost, "theta": theta(labels),
               "beta": beta(labels), "human": info["human"]}
        if model is not None:
            pred = model.predict_one(r)
            row.update(theta_pred=theta(pred), beta_pred=beta(pred),
                       label_accuracy=sum(a == b for a, b in zip(pred, labels, strict=True))
                       / len(labels), pairs=len(labels),
                       pairs_equal=sum(a == b for a, b in zip(pred, labels, strict=True)))
        row["time_s"] = round(time.perf_counter() - start, 4)
        rows.append(row)
    summary = summarize(rows)
    out = sys.stdout
    if args.json:
        for row in rows:
            out.write(json.dumps({k: v for k, v in row.items()
                                  if k not in ("pairs", "pairs_equal")}) + "\n")
        out.write(json.dumps({"summary": summary}) + "\n")
        return 0
    width = max([len("plan")] + [len(r["id"]) for r in rows])
    head = f"{'plan':<{width}}  length  cost    theta   beta"
    out.write(head + ("   theta^  beta^   labels" if model else "") + "\n")
    for row in rows:
        line = (f"{row['id']:<{width}}  {row['length']:>6}  {row['cost']:>6g}  "
                f"{row['theta']:.4f}  {row['beta']:.4f}")
        if model:
            line += (f"  {row['theta_pred']:.4f}  {row['beta_pred']:.4f}  "
                     f"{row['label_accuracy']:.3f}")
        out.write(line + "\n")
    s = summary
    text = (f"summary: {s['plans']} plan(s), mean theta {s['mean_theta']:.4f}, beta "
            f"{s['mean_beta']:.4f} (judged by the {args.human} human of {human_path})")
    if model:
        text += (f"; the model: mean theta^ {s['mean_theta_pred']:.4f}, beta^ "
                 f"{s['mean_beta_pred']:.4f}, theta MAE {s['theta_mae']:.4f}, beta MAE "
                 f"{s['beta_mae']:.4f}, label accuracy {s['label_accuracy']:.3f}; first by "
                 f"the model {' '.join(s['best_by_model'])}, by the judge "
                 f"{' '.join(s['best_by_judge'])} (by theta, then beta)")
    else:
        text += f"; first by the judge {' '.join(s['best_by_judge'])} (by theta, then beta)"
    out.write(text + "\n")
    return 0
