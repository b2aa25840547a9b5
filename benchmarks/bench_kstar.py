"""K* candidate plans (``explicable.search.kstar``) on E3's kind of rover problems:
wall time per call one at a time and four at a time, against the rover's exact solver
drawing E3's 20 random optimal plans on the same problems (the peer, measured in the same
run; Fast Downward's A* on the project's translation, which keeps every variable, takes
minutes on some of these problems).

The call is E3/E4's: every plan of cost at most 1.25 x optimal, cheapest first, at most
1,000. K*'s searches spend most of their wall time in system calls (timers, log lines, the
memory read from /proc per step) rather than computing, so several calls at once overlap
almost fully; the second ratio shows how much. Run:
``.venv/bin/python benchmarks/bench_kstar.py [--problems N]``.
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from concurrent.futures import ThreadPoolExecutor

from explicable.domains import BUILTIN
from explicable.domains.rover.scenario import generate_scenario, problem_pddl
from explicable.domains.rover.solver import Solver, random_optimal_plans
from explicable.domains.rover.state import initial_state
from explicable.search import kstar as candidates


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", type=int, default=12)
    ap.add_argument("--threads", type=int, default=4)
    args = ap.parse_args()
    domain = BUILTIN["rover"].read_text()
    scenarios = [generate_scenario(random.Random(1000 + i), max_hidden=6, min_hidden=1)
                 for i in range(args.problems)]
    problems = [problem_pddl(scn) for scn in scenarios]

    def call(text: str) -> candidates.TopPlans:
        return candidates.top_plans(domain, text, quality=1.25, max_plans=1000)

    t0 = time.perf_counter()
    sampled = [random_optimal_plans(scn, 20, random.Random(0)) for scn in scenarios]
    peer_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    serial = [call(text) for text in problems]
    serial_s = time.perf_counter() - t0
    candidates.clear_cache()  # the module caches results per task and settings
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=args.threads) as pool:
        parallel = list(pool.map(call, problems))
    parallel_s = time.perf_counter() - t0
    assert [r.plans for r in serial] == [r.plans for r in parallel]
    assert all(r.costs[0] == len(p[0]) for r, p in zip(serial, sampled, strict=True))
    counts = [Solver(scn.grid).count_optimal_plans(initial_state(scn)) for scn in scenarios]
    n = len(problems)
    print(f"{n} rover problems (4x4, 1-6 hidden goals)")
    print(f"rover solver, 20 random optimal plans: {1000 * peer_s / n:.1f} ms a problem")
    print(f"K* (<= 1.25 x optimal, <= 1000 plans), one at a time: {1000 * serial_s / n:.0f} ms "
          f"a problem ({serial_s / peer_s:.0f}x the solver's)")
    print(f"K*, {args.threads} at a time: {1000 * parallel_s / n:.0f} ms a problem "
          f"({serial_s / parallel_s:.1f}x faster than one at a time)")
    opt = [sum(c == r.costs[0] for c in r.costs) for r in serial]
    print(f"optimal plans a problem: median {statistics.median(counts):.0f}, at most "
          f"{max(counts)} (exact count); K* found them all on "
          f"{sum(o == c for o, c in zip(opt, counts, strict=True))} of {n} "
          f"(the cap of 1000 plans cuts the rest)")


if __name__ == "__main__":
    main()
