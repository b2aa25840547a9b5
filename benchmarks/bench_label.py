"""Benchmark: labelling a rover plan (features included) and training the model.

    .venv/bin/python benchmarks/bench_label.py [--data TRAIN.jsonl] [--train-n 1900]
                                               [--plans 50] [--repeat 20]

* **Labelling**: for test plans of about 30 actions, the time of ``LabelModel.predict``
  (features + decoding) in four regimes -- *cold* (the first plan of a new problem: every
  cache that depends on the problem's initial state or goal emptied before each plan, as
  ``features.clear_caches(problems_only=True)`` does; what depends only on the grid's
  operators is kept, like the grounded template task), *first problem of its grid* (every
  feature cache emptied), *known task, new states* (the task's precomputation kept, the
  per-state caches emptied: FF-EXPD's regime) and *warm* (the same plan again) -- against
  CRFsuite's own tagging time (``pycrfsuite.Tagger.tag``) on the same item sequences, and
  the feature extraction alone (cold).
* **Training**: ``LabelModel.fit`` (features, cross-validation of L1/L2, the state-free tail
  augmentation, final training) on ``--train-n`` plans (default 1,900, the paper's E2
  model), read from ``--data`` or generated with the rover generator.

Targets: labelling a 30-action plan < 2 ms; training on 1,900 plans < 30 s.
"""

from __future__ import annotations

import argparse
import statistics
import time


def _records(args: argparse.Namespace, count: int, seed: int, max_hidden: int = 3):
    from explicable.labels.records import read_dataset

    if args.data and seed == 0:
        return read_dataset(args.data)[:count]
    from explicable.datasets.rover import generate

    return generate(count, max_hidden=max_hidden, min_hidden=1, seed=seed)


def _clear_caches() -> None:
    """Forget every cached task and all feature precomputation."""
    from explicable.features import clear_caches

    clear_caches()


def _clear_problem_caches() -> None:
    """Forget what depends on a problem (its task, goal models, exact distances, relaxed
    summaries); keep what depends only on the grid's operators: a new problem."""
    from explicable.features import clear_caches

    clear_caches(problems_only=True)


def _clear_state_caches() -> None:
    """Forget the per-state relaxed summaries but keep the per-task precomputation (the
    relevance analysis and the exact-distance table): a new plan of a known task."""
    from explicable.features import clear_state_caches

    clear_state_caches()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--data", help="training data (JSON Lines); default: generate")
    ap.add_argument("--test", help="test data (JSON Lines); default: generate")
    ap.add_argument("--train-n", type=int, default=1900)
    ap.add_argument("--plans", type=int, default=50, help="test plans of 25-35 actions")
    ap.add_argument("--repeat", type=int, default=20)
    ap.add_argument("--no-train", action="store_true", help="skip the training benchmark")
    ap.add_argument("--jobs", type=int, default=2,
                    help="worker processes for training (default 2, as train --jobs 2)")
    args = ap.parse_args()

    from explicable.crf.estimator import LabelModel
    from explicable.features import extract_sequence, tail_augmenter
    from explicable.labels.records import read_dataset

    train = _records(args, args.train_n, 0)
    t0 = time.perf_counter()
    model = LabelModel(features="plan,progress", seed=0, n_jobs=args.jobs).fit(
        train if not args.no_train else train[:200],
        augment=tail_augmenter("plan,progress", copies=1, seed=0))
    train_s = time.perf_counter() - t0
    if not args.no_train:
        print(f"training on {len(train)} plans (+1 augmented copy each, CV of c1/c2, "
              f"{args.jobs} job(s)): {train_s:.1f} s  (target < 30 s)")

    pool = read_dataset(args.test) if args.test else _records(args, 400, 99, max_hidden=6)
    tests = [r for r in pool if 25 <= len(r.plan) <= 35][: args.plans]
    if not tests:
        raise SystemExit("no test plans of 25-35 actions")
    n_actions = statistics.mean(len(r.plan) for r in tests)
    tagger = model.crf_.tagger_  # CRFsuite's own tagger of the same model

    cold, first, warm, task_warm, feat, tag = [], [], [], [], [], []
    for r in tests:
        _clear_caches()
        t0 = time.perf_counter()
        model.predict_one(r)
        first.append(time.perf_counter() - t0)
        _clear_problem_caches()
        t0 = time.perf_counter()
        model.predict_one(r)
        cold.append(time.perf_counter() - t0)
        items = extract_sequence(r, model.features_)
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            model.predict_one(r)
            warm.append(time.perf_counter() - t0)
            _clear_state_caches()
            t0 = time.perf_counter()
            model.predict_one(r)
            task_warm.append(time.perf_counter() - t0)
            _clear_problem_caches()
            t0 = time.perf_counter()
            extract_sequence(r, model.features_)
            feat.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            tagger.tag(items)
            tag.append(time.perf_counter() - t0)

    def ms(xs: list[float]) -> str:
        return f"{1e3 * statistics.median(xs):.3f} ms"

    print(f"labelling {len(tests)} plans of {n_actions:.1f} actions on average (medians):")
    print(f"  predict, cold caches (new problem): {ms(cold)}  (target < 2 ms)")
    print(f"  predict, first problem of its grid: {ms(first)}")
    print(f"  predict, known task, new states:    {ms(task_warm)}  (FF-EXPD's regime)")
    print(f"  predict, warm caches (seen plan):   {ms(warm)}")
    print(f"  features alone, cold:               {ms(feat)}")
    print(f"  CRFsuite Tagger.tag on the items:   {ms(tag)}")
    print(f"  ratio predict(cold) / CRFsuite tag: {statistics.median(cold) / statistics.median(tag):.1f}x;"
          f"  predict(warm) / tag: {statistics.median(warm) / statistics.median(tag):.1f}x")


if __name__ == "__main__":
    main()
