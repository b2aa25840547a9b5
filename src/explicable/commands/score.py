"""`explicable score MODEL DATA [--json]`: label each plan with the model; θ̂ and β̂."""

from __future__ import annotations

import argparse
import json
import math
import sys

from explicable.commands.argtypes import whole_number
from explicable.console import progress
from explicable.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("score", help="label plans with a trained model; predicted θ and β",
                       description="Label each record's plan with MODEL and print the "
                                   "predicted θ and β (and the record's own, when labelled).")
    p.add_argument("model", metavar="MODEL", help="model file written by 'explicable train'")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines)")
    p.add_argument("--json", action="store_true",
                   help='one JSON object per record: {"id", "predicted", "theta", "beta", '
                        '"theta_true", "beta_true"}')
    p.add_argument("--samples", type=whole_number(0, "must be >= 0"), default=200,
                   metavar="N", help="label sequences drawn from the model per plan for the "
                   "95%% interval of theta^ and beta^ (default 200; 0: no interval)")
    p.add_argument("--seed", type=whole_number(0, "must be >= 0"), default=0,
                   help="seed of the sampled label sequences (default 0)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from explicable.commands.train import blame, load_records
    from explicable.crf.estimator import LabelModel
    from explicable.crf.sampling import measure_interval
    from explicable.labels.measures import beta, theta

    model = LabelModel.load(args.model)
    records, lines = load_records(args.data)
    out = sys.stdout
    rows = []
    hits = pairs = 0
    for r, line in progress(list(zip(records, lines, strict=True)), len(records), "scoring",
                            args.quiet, unit="plan"):
        try:
            items = model.featurize(r)
            pred = model.predict_items(items)
        except InputError as exc:
            raise blame(exc, args.data, [r], [line]) from None
        row = {"id": r.id, "predicted": [p.to_json() for p in pred],
               "theta": theta(pred), "beta": beta(pred)}
        if args.samples:
            iv = measure_interval(model.decoder_, items, args.samples, args.seed)
            row["theta_interval"] = [round(x, 6) for x in iv.theta]
            row["beta_interval"] = [round(x, 6) for x in iv.beta]
        if r.labels is not None:
            row["theta_true"] = theta(r.labels)
            row["beta_true"] = beta(r.labels)
            hits += sum(p == t for p, t in zip(pred, r.labels, strict=True))
            pairs += len(pred)
        if args.json:
            out.write(json.dumps(row) + "\n")
            rows.append({k: v for k, v in row.items() if k != "predicted"})
        else:
            rows.append(row)
    summary = summary_line(rows, hits, pairs)
    if args.json:   # stdout stays JSON Lines
        if not args.quiet and summary:
            sys.stderr.write(summary + "\n")
        return 0
    width = max([len("id")] + [len(r["id"]) for r in rows])
    out.write(f"{'id':<{width}}  theta   beta    theta*  beta*\n")
    for row in rows:
        tt = f"{row['theta_true']:.4f}" if "theta_true" in row else "  -   "
        bt = f"{row['beta_true']:.4f}" if "beta_true" in row else "  -   "
        out.write(f"{row['id']:<{width}}  {row['theta']:.4f}  {row['beta']:.4f}  "
                  f"{tt}  {bt}\n")
    if summary:
        out.write(summary + "\n")
    return 0


def summary_line(rows: list[dict], hits: int, pairs: int) -> str:
    """``summary: N plans, mean θ̂ …, β̂ …`` and, over the labelled ones, the mean true θ
    and β, the mean absolute errors of θ̂ and β̂ and the label accuracy (the share of
    label pairs predicted exactly, a_0's included); empty without rows."""
    if not rows:
        return ""

    def mean(xs: list[float]) -> float:
        return math.fsum(xs) / len(xs)

    text = (f"summary: {len(rows)} plan(s), mean theta^ {mean([r['theta'] for r in rows]):.4f}"
            f", beta^ {mean([r['beta'] for r in rows]):.4f}")
    true = [r for r in rows if "theta_true" in r]
    if true:
        text += (f"; {len(true)} labelled: mean theta {mean([r['theta_true'] for r in true]):.4f}"
                 f", beta {mean([r['beta_true'] for r in true]):.4f}, theta MAE "
                 f"{mean([abs(r['theta'] - r['theta_true']) for r in true]):.4f}, beta MAE "
                 f"{mean([abs(r['beta'] - r['beta_true']) for r in true]):.4f}, label "
                 f"accuracy {hits / pairs:.3f}")
    ranged = [r for r in rows if "theta_interval" in r]
    if ranged:
        width_t = mean([r["theta_interval"][1] - r["theta_interval"][0] for r in ranged])
        width_b = mean([r["beta_interval"][1] - r["beta_interval"][0] for r in ranged])
        text += (f"; 95% intervals from the model's sampled labellings: mean width theta^ "
                 f"{width_t:.4f}, beta^ {width_b:.4f}")
        known = [r for r in ranged if "theta_true" in r]
        if known:
            inside_t = mean([float(r["theta_interval"][0] - 1e-9 <= r["theta_true"]
                                   <= r["theta_interval"][1] + 1e-9) for r in known])
            inside_b = mean([float(r["beta_interval"][0] - 1e-9 <= r["beta_true"]
                                   <= r["beta_interval"][1] + 1e-9) for r in known])
            text += f", true theta inside {inside_t:.1%}, beta {inside_b:.1%} of plans"
    return text
