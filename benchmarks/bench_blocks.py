"""Benchmark: the blocks-world training set (15,000 labelled plans) in under 60 s.

    .venv/bin/python benchmarks/bench_blocks.py [--seed S] [--out FILE.jsonl]

Times ``dataset.generate("train")`` in a fresh process (cold caches: problem selection,
grounding, planning, labelling, renaming) and writing the JSON Lines file.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from explicable.datasets import blocks as dataset
from explicable.labels.records import write_dataset

TARGET_S = 60.0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    t0 = time.perf_counter()
    records = dataset.generate("train", args.seed)  # cold: nothing grounded or planned yet
    t1 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "blocks-train.jsonl"
        write_dataset(out, records)
        size = out.stat().st_size
    t2 = time.perf_counter()
    total = t2 - t0
    groups = {r.extra["group"] for r in records}
    print(f"generate('train'): {len(records)} records, {len(groups)} problems "
          f"in {t1 - t0:.2f} s")
    print(f"written: {size / 1e6:.1f} MB in {t2 - t1:.2f} s")
    print(f"total: {total:.2f} s (target < {TARGET_S:.0f} s) -> "
          f"{'OK' if total < TARGET_S else 'SLOW'}")
    return 0 if total < TARGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
