"""Benchmark: the model-based human (spec 3.4) at the size of users' domains.

    .venv/bin/python benchmarks/bench_human.py [--rover 200] [--seed 5]

* **Rover agreement** (``--rover N``): the model-based human with two tasks
  (``stored=STORE``, ``observed=OBSERVE``, ``ties="none"``) against the rover's own
  simulated human (spec 3.2) on ``N`` generated plans: the share of label pairs that agree,
  per action schema, as they are and with the rover's ``COLLECT`` read as ``STORE`` (no
  part of the public goal names collecting, so loading serves ``STORE``), and of the
  current labels' explicable/inexplicable verdicts.
"""

from __future__ import annotations

import argparse
import collections
import time


def rover_agreement(n: int, seed: int) -> None:
    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.datasets.rover import generate
    from explicable.domains import BUILTIN

    domain = BUILTIN["rover"].read_text()
    records = generate(n, max_hidden=3, seed=seed)
    total: collections.Counter = collections.Counter()
    same: collections.Counter = collections.Counter()
    merged: collections.Counter = collections.Counter()
    verdict: collections.Counter = collections.Counter()

    def collect_as_store(s: frozenset[str]) -> frozenset[str]:
        return frozenset("STORE" if x == "COLLECT" else x for x in s)

    start = time.perf_counter()
    for rec in records:
        lab = ModelBasedLabeller(domain, rec.problem, ["stored=STORE", "observed=OBSERVE"],
                                 goal_atoms=rec.public_goal, ties="none")
        for i, (theirs, mine) in enumerate(zip(rec.labels, lab.label(rec.plan), strict=True)):
            schema = "a_0" if i == 0 else rec.plan[i - 1][1:].split()[0]
            for key in (schema, "all"):
                total[key] += 1
                same[key] += theirs == mine
                merged[key] += (collect_as_store(theirs.current),
                                collect_as_store(theirs.next)) == (mine.current, mine.next)
                verdict[key] += bool(theirs.current) == bool(mine.current)
    elapsed = time.perf_counter() - start
    print(f"rover agreement, spec 3.4 (two tasks, ties=none) vs spec 3.2, {n} plans "
          f"(seed {seed}), labelled in {elapsed:.2f} s:")
    print(f"  {'action':10s} {'n':>6s} {'pairs':>7s} {'COLLECT=STORE':>14s} {'verdict':>8s}")
    for key in sorted(total, key=lambda k: (k == "all", k)):
        t = total[key]
        print(f"  {key:10s} {t:6d} {same[key] / t:7.3f} {merged[key] / t:14.3f} "
              f"{verdict[key] / t:8.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--rover", type=int, default=200, help="rover plans to compare")
    ap.add_argument("--seed", type=int, default=5)
    args = ap.parse_args()
    if args.rover:
        rover_agreement(args.rover, args.seed)


if __name__ == "__main__":
    main()
