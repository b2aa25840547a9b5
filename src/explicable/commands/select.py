"""`explicable select MODEL DATA [--by theta|beta] [--json]`: EXPD-SELECT per problem."""

from __future__ import annotations

import argparse
import json
import sys

from explicable.console import progress
from explicable.errors import InputError
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("select", help="pick the best plan among candidates (EXPD-SELECT)",
                       description="Group the records of DATA into candidate sets (by "
                                   "problem) and print, per group, the record with the "
                                   "highest predicted θ (or β).")
    p.add_argument("model", metavar="MODEL", help="model file written by 'explicable train'")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines) of candidate plans")
    p.add_argument("--by", choices=("theta", "beta"), default="theta",
                   help="the predicted measure to maximise (default theta)")
    p.add_argument("--group", choices=("problem", "public-goal", "all"), default="problem",
                   help="candidate sets: records with the same problem text (default), the "
                        "same public goal and scenario (different hidden goals), or all")
    p.add_argument("--json", action="store_true",
                   help='one JSON object per group: {"group", "chosen", "index", "by", '
                        '"value", "candidates", "tied"} (+ "value_true" when labelled; '
                        '"tied": how many candidates share the value, the first is chosen)')
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from explicable.commands.train import blame, load_records
    from explicable.crf.estimator import LabelModel
    from explicable.synthesis.select import MEASURES, expd_select, group_by_problem

    model = LabelModel.load(args.model)
    records, lines = load_records(args.data)
    if not records:
        raise InputError("no records (the dataset is empty)", args.data)
    out = sys.stdout
    groups = group_by_problem(records, args.group)
    for name, members in progress(groups, len(groups), "selecting", args.quiet,
                                  unit="group"):
        try:
            for r in members:
                model.check_tasks(r)
            choice = expd_select(model, members, args.by)
        except InputError as exc:
            raise blame(exc, args.data, records, lines) from None
        row = {"group": name, "chosen": choice.record.id, "index": choice.index,
               "by": args.by, "value": choice.value, "candidates": len(members),
               "tied": choice.tied}
        if choice.record.labels is not None:
            row["value_true"] = MEASURES[args.by](choice.record.labels)
        if args.json:
            out.write(json.dumps(row) + "\n")
        else:
            tie = (f", {choice.tied} tied at {choice.value:.4f}: the first taken"
                   if choice.tied > 1 else "")
            out.write(f"{name}\t{choice.record.id}\t{args.by}={choice.value:.4f}\t"
                      f"({plural(len(members), 'candidate')}{tie})\n")
    return 0
