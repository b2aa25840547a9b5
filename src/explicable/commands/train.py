"""`explicable train DATA --out MODEL [--features auto|plan,progress,...] [--annotators
auto|all|majority] [--seed S] [--no-cv] [--jobs N]`."""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from explicable.commands.argtypes import whole_number
from explicable.console import busy
from explicable.errors import InputError
from explicable.fileio import refuse_input_as_output
from explicable.labels.records import Record, iter_dataset_lines
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="fit the CRF labelling model on labelled plans",
                       description="Fit the linear-chain CRF (spec section 5) on the labelled "
                                   "plans of DATA and write the model file.")
    p.add_argument("data", metavar="DATA", help="dataset (JSON Lines) with labelled plans")
    p.add_argument("--out", required=True, metavar="MODEL", help="model file to write")
    p.add_argument("--features", default="auto",
                   help="feature families or extractors, comma-separated (plan, progress, "
                        "progress.relaxed, progress.tasks, geometry, progress.groups, history, "
                        "plug-ins), or auto (default): plan,progress (with progress.tasks "
                        "when the records name a goal part per task) or that plus geometry, "
                        "progress.groups and history, chosen by cross-validation")
    p.add_argument("--annotators", choices=("auto", "all", "majority"), default="auto",
                   help="with several records of a plan (annotators, by plan_id): train on "
                        "every annotator's labels (all), on the per-step majority, or choose "
                        "by cross-validation (auto, default)")
    p.add_argument("--iterations", type=whole_number(1, "must be >= 1"), default=None,
                   metavar="N", help="L-BFGS iterations of the final fit (default 50 with "
                                     "--features auto, else 100)")
    # numpy's generators take no negative seed (a traceback)
    p.add_argument("--seed", type=whole_number(0, "must be >= 0"), default=0,
                   help="seed of cross-validation folds and "
                   "augmentation (default 0)")
    p.add_argument("--no-cv", action="store_true",
                   help="skip cross-validation of L1/L2 (use the defaults)")
    p.add_argument("--c1", type=float, default=None, help="fix the L1 weight")
    p.add_argument("--c2", type=float, default=None, help="fix the L2 weight")
    p.add_argument("--augment", type=int, default=0, metavar="N",
                   help="extra copies of each plan whose tail has only state-free features, "
                        "so the model can label relaxed-plan suffixes (default 1; 0: none)")
    p.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1), metavar="N",
                   help="worker processes for feature extraction and cross-validation "
                        "(default 2, or 1 on one core; the model does not depend on it)")
    p.add_argument("--quiet", action="store_true",
                   help="print nothing on success (and no progress line)")
    p.set_defaults(func=run)


def load_records(path: str | Path) -> tuple[list[Record], list[int]]:
    """The records of a dataset (domain paths made absolute) and the line of each."""
    from explicable.domains import BUILTIN, domain_path

    base = Path(path).parent
    records: list[Record] = []
    lines: list[int] = []
    for line, r in iter_dataset_lines(path):
        if r.domain not in BUILTIN:
            try:
                r.domain = str(domain_path(r.domain, base).resolve())
            except InputError as exc:
                raise InputError(f"record {r.id!r}: {exc.message}", path, line) from None
        records.append(r)
        lines.append(line)
    return records, lines


def blame(exc: InputError, path: str | Path, records: Sequence[Record],
          lines: Sequence[int]) -> InputError:
    """``exc`` naming the dataset file, and the line of the record (of ``records``, on
    ``lines``) its message names; when several records have that id (concatenated
    datasets), no line but all of theirs in the message."""
    if exc.where is not None:
        return exc
    by_id: dict[str, list[int]] = {}
    for r, ln in zip(records, lines, strict=True):
        by_id.setdefault(r.id, []).append(ln)
    for rid, found in by_id.items():
        if exc.message.startswith(f"record {rid!r}"):
            if len(found) == 1:
                return InputError(exc.message, path, found[0])
            return InputError(f"{exc.message} (records of this id: lines "
                              f"{', '.join(map(str, found))})", path)
    return InputError(exc.message, path)


def run(args: argparse.Namespace) -> int:
    from explicable.crf.estimator import LabelModel
    from explicable.features import FeatureConfig, tail_augmenter

    if args.augment < 0:
        raise InputError("--augment must be >= 0")
    refuse_input_as_output(args.out, args.data)
    auto = args.features.strip() == "auto"
    config = FeatureConfig.parse("plan,progress" if auto else args.features)
    records, lines = load_records(args.data)
    if not records:
        raise InputError("no records (the dataset is empty)", args.data)
    if args.jobs < 1:
        raise InputError(f"--jobs must be at least 1, not {args.jobs}")
    for name, v in (("c1", args.c1), ("c2", args.c2)):
        if v is not None and not (math.isfinite(v) and v >= 0):
            raise InputError(f"--{name} must be a number >= 0, not {v!r}")
    iterations = args.iterations or (50 if auto else 100)
    model = LabelModel(features="auto" if auto else str(config), c1=args.c1, c2=args.c2,
                       cv=not args.no_cv, n_jobs=args.jobs, seed=args.seed,
                       annotators=args.annotators, max_iterations=iterations)
    augment = tail_augmenter(config, copies=args.augment, seed=args.seed) if args.augment else None
    try:
        with busy(f"training on {plural(len(records), 'plan')}", args.quiet):
            model.fit(records, augment=augment)
    except InputError as exc:
        raise blame(exc, args.data, records, lines) from None
    model.save(args.out)
    if not args.quiet:
        crf = model.crf_
        sys.stdout.write(f"trained on {plural(len(records), 'plan')} "
                         f"({plural(model.n_sequences_, 'sequence')}), "
                         f"{len(model.labels_)} label pairs, features {model.features_}, "
                         f"c1={crf.c1:g} c2={crf.c2:g} -> {args.out}\n")
        if model.selection_ is not None:
            best = model.selection_.best
            sys.stdout.write(f"chosen by {model.selection_.folds}-fold cross-validation: "
                             f"features {best.features}, c1={best.c1:g} c2={best.c2:g}, "
                             f"annotators {best.mode}\n")
        sys.stdout.write(summary_lines(records, model))
    return 0


def summary_lines(records: Sequence[Record], model) -> str:
    """What the training data held and how well the model did in cross-validation: the
    label counts (the most frequent pairs, the share of actions no task explains) and the
    chosen setting's pooled held-out label accuracy, or why there was none."""
    from collections import Counter

    counts: Counter[str] = Counter()
    actions = empty = 0
    for r in records:
        for lp in (r.labels or [])[1:]:
            counts[lp.key()] += 1
            actions += 1
            empty += not lp.current
    total = sum(counts.values())
    top = ", ".join(f"{k} {n} ({n / total:.0%})" for k, n in counts.most_common(5)) \
        if total else "none"
    more = f", {len(counts) - 5} more" if len(counts) > 5 else ""
    lines = [f"labels of {actions} actions: {top}{more}; no task (inexplicable): "
             f"{empty / actions if actions else 0:.1%}"]
    choice, accuracy = model.regularization_, model.cv_accuracy_
    if choice is None or accuracy is None:
        lines.append("cross-validation: none (--no-cv, --c1 and --c2 given, or fewer plans "
                     "than folds); the label accuracy on unseen plans is unknown")
    else:
        lines.append(f"cross-validation: label accuracy {accuracy:.3f} on held-out plans "
                     f"({choice.folds} folds, the best of {len(choice.scores)} settings)")
    return "".join(line + "\n" for line in lines)
