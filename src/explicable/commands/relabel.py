"""`explicable relabel DATA --observer NAME[:key=value,...] [--annotators K] [--seed S]
--out DATA`: label a dataset's plans by simulated observers other than the spec's human."""

from __future__ import annotations

import argparse
import sys

from explicable.commands.argtypes import whole_number
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "relabel", help="label plans by other simulated observers (several annotators)",
        description="Label the plans of DATA (rover, blocks, household, warehouse, "
                    "building) by a simulated observer that follows another rule than the "
                    "spec's human, with K annotators per plan, written as `label export` "
                    "writes people's labels (one record per annotator and plan). "
                    "Observers: spec, line, greedy, priority, forgiving, boltzmann, coarse, "
                    "population; parameters as NAME:key=value,... (docs/observers.md).")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines) with the plans")
    p.add_argument("--observer", required=True, metavar="NAME[:key=value,...]",
                   help="the observer, e.g. priority:order=COLLECT>STORE>OBSERVE, "
                        "boltzmann:temperature=0.5, population:size=20")
    p.add_argument("--annotators", type=whole_number(1, "must be >= 1"), default=1,
                   metavar="K", help="annotators per plan (default 1)")
    p.add_argument("--seed", type=whole_number(0, "must be >= 0"), default=0,
                   help="seed of the population's people and the noisy choices (default 0)")
    p.add_argument("--out", required=True, metavar="DATA",
                   help="dataset to write (may be DATA itself)")
    p.add_argument("--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from explicable.datasets import observers
    from explicable.errors import InputError
    from explicable.labels.records import read_dataset, write_dataset

    spec = observers.parse(args.observer)
    records = read_dataset(args.data)
    if not records:
        raise InputError("no records (the dataset is empty)", args.data)
    try:
        out = observers.relabel(records, spec, args.annotators, args.seed)
    except InputError as exc:
        raise InputError(exc.message, args.data) from None
    write_dataset(args.out, out)
    if not args.quiet:
        plans = len({observers.plan_id(r) for r in out})
        sys.stdout.write(f"{plural(plans, 'plan')}, {plural(len(out), 'record')} by {spec.describe()} "
                         f"({args.annotators} annotator(s) a plan) -> {args.out}\n")
    return 0
