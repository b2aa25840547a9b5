"""Benchmark: generate and label 1,000 rover plans (planning included), on one core.

    .venv/bin/python benchmarks/bench_generate.py [--count 1000] [--planner ff|optimal]

Prints the total time and a per-phase breakdown (scenarios, task building, planning,
labelling, record/PDDL text). Target: under 60 s for 1,000 FF plans.
"""

from __future__ import annotations

import argparse
import time

from explicable.datasets.rover import make_record, plan_for, record_rng
from explicable.datasets.rover_human import Labeller
from explicable.domains.rover.scenario import generate_scenario
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.template import scenario_task, template_task
from explicable.labels.records import dumps_dataset


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--planner", choices=("ff", "optimal"), default="ff")
    ap.add_argument("--max-hidden", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()

    phases = dict.fromkeys(("template", "scenarios", "task", "planning", "labelling",
                            "records"), 0.0)
    t = time.perf_counter()
    template_task((4, 4))
    phases["template"] = time.perf_counter() - t
    start = time.perf_counter()
    records = []
    steps = 0
    for i in range(args.count):
        t0 = time.perf_counter()
        rng = record_rng(args.seed, i)
        sc = generate_scenario(rng, args.max_hidden)
        t1 = time.perf_counter()
        scenario_task(sc)  # timed alone; plan_for builds it again (cheap)
        t2 = time.perf_counter()
        solver = Solver(sc.grid)
        plan = plan_for(sc, args.planner, rng, solver)
        t3 = time.perf_counter()
        labels = Labeller(sc, solver).label(plan)
        t4 = time.perf_counter()
        records.append(make_record(i, sc, plan, labels))
        t5 = time.perf_counter()
        steps += len(plan)
        phases["scenarios"] += t1 - t0
        phases["task"] += t2 - t1
        phases["planning"] += t3 - t2
        phases["labelling"] += t4 - t3
        phases["records"] += t5 - t4
    t = time.perf_counter()
    text = dumps_dataset(records)
    phases["records"] += time.perf_counter() - t
    total = time.perf_counter() - start + phases["template"]
    print(f"{args.count} rover plans ({args.planner}, {steps} actions, {len(text) // 1024} KiB) "
          f"in {total:.2f} s ({1000 * total / max(args.count, 1):.1f} ms/plan)")
    for name, sec in phases.items():
        print(f"  {name:<10} {sec:7.2f} s  {100 * sec / total:5.1f} %")


if __name__ == "__main__":
    main()
