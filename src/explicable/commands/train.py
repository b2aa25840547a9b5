"""`explicable train DATA --out MODEL [--features plan,progress] [--seed S] [--no-cv]`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from explicable.console import busy
from explicable.errors import InputError
from explicable.labels.records import Record, iter_dataset_lines


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="fit the CRF labelling model on labelled plans",
                       description="Fit the linear-chain CRF (spec section 5) on the labelled "
                                   "plans of DATA and write the model file.")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines) with labelled plans")
    p.add_argument("--out", required=True, metavar="MODEL", help="model file to write")
    p.add_argument("--features", default="plan,progress",
                   help="feature families or extractors, comma-separated "
                        "(plan, progress, progress.relaxed, plug-ins; default plan,progress)")
    p.add_argument("--seed", type=int, default=0, help="seed of cross-validation folds and "
                   "augmentation (default 0)")
    p.add_argument("--no-cv", action="store_true",
                   help="skip cross-validation of L1/L2 (use the defaults)")
    p.add_argument("--c1", type=float, default=None, help="fix the L1 weight")
    p.add_argument("--c2", type=float, default=None, help="fix the L2 weight")
    p.add_argument("--augment", type=int, default=1, metavar="N",
                   help="extra copies of each plan whose tail has only state-free features, "
                        "so the model can label relaxed-plan suffixes (default 1; 0: none)")
    p.add_argument("--jobs", type=int, default=1, metavar="N",
                   help="worker processes for feature extraction and cross-validation "
                        "(default 1; the model does not depend on it)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing on success (and no progress line)")
    p.set_defaults(func=run)


def load_records(path: str | Path) -> tuple[list[Record], dict[str, int]]:
    """The records of a dataset (domain paths made absolute) and the line of each id."""
    from explicable.domains import BUILTIN, domain_path

    base = Path(path).parent
    records: list[Record] = []
    lines: dict[str, int] = {}
    for line, r in iter_dataset_lines(path):
        if r.domain not in BUILTIN:
            try:
                r.domain = str(domain_path(r.domain, base).resolve())
            except InputError as exc:
                raise InputError(f"record {r.id!r}: {exc.message}", path, line) from None
        records.append(r)
        lines.setdefault(r.id, line)
    return records, lines


def blame(exc: InputError, path: str | Path, lines: dict[str, int]) -> InputError:
    """``exc`` naming the dataset file (and the record's line when the message names it)."""
    if exc.where is not None:
        return exc
    line = None
    for rid, ln in lines.items():
        if exc.message.startswith(f"record {rid!r}"):
            line = ln
            break
    return InputError(exc.message, path, line)


def run(args: argparse.Namespace) -> int:
    from explicable.crf.estimator import LabelModel
    from explicable.features import FeatureConfig, tail_augmenter

    if args.augment < 0:
        raise InputError("--augment must be >= 0")
    config = FeatureConfig.parse(args.features)
    records, lines = load_records(args.data)
    if not records:
        raise InputError("no records (the dataset is empty)", args.data)
    if args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {args.jobs}")
    for name, v in (("c1", args.c1), ("c2", args.c2)):
        if v is not None and v < 0:
            raise InputError(f"--{name} must be a number >= 0, not {v!r}")
    model = LabelModel(features=str(config), c1=args.c1, c2=args.c2, cv=not args.no_cv,
                       n_jobs=args.jobs,
                       seed=args.seed)
    augment = tail_augmenter(config, copies=args.augment, seed=args.seed) if args.augment else None
    try:
        with busy(f"training on {len(records)} plans", args.quiet):
            model.fit(records, augment=augment)
    except InputError as exc:
        raise blame(exc, args.data, lines) from None
    model.save(args.out)
    if not args.quiet:
        crf = model.crf_
        sys.stdout.write(f"trained on {len(records)} plans ({model.n_sequences_} sequences), "
                         f"{len(model.labels_)} label pairs, features {config}, "
                         f"c1={crf.c1:g} c2={crf.c2:g} -> {args.out}\n")
    return 0
