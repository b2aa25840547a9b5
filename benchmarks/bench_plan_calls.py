"""What one ``explicable plan`` call costs on a rover problem: FF, FF-EXPD's single search and
E3's setting, each in a process of its own (not a test).

A user who plans one problem runs one short process. There FF's relaxed plans run as Python
loops (the numba kernels load only once a process has spent a second in them, or for large
tasks: :data:`explicable.heuristics.relaxed.SWITCH_SECONDS`), while ``reproduce``'s long
runs time FF on the kernels. This prints the median search time (``time_s`` of ``--json``)
of each planner over the problems, and its ratio to FF's measured in the same run:

    .venv/bin/python benchmarks/bench_plan_calls.py --model OUT/models/rover.crfmodel \\
        --problems 12

The rover scenarios are E3's kind (1-6 hidden goals, not filtered by the keep test); the
single search uses E4's weights (β only, one rollout policy), E3's setting its weights and
flags (``--policies 2 --detours --improve --optimal``).
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

EXE = str(Path(sys.executable).with_name("explicable"))

#: (name, arguments after the model and public goal; None: FF, without them)
PLANNERS = (
    ("FF", None),
    ("FF-EXPD, one search", ["--weights", "theta=0,beta=2,private=1.5"]),
    ("FF-EXPD, E3's setting", ["--weights", "theta=4,beta=0", "--policies", "2",
                               "--detours", "--improve", "--optimal"]),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--model", required=True, help="a rover model (reproduce's models/)")
    ap.add_argument("--problems", type=int, default=12)
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()

    from explicable.domains import BUILTIN
    from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal

    rng = random.Random(args.seed)
    times: dict[str, list[float]] = {name: [] for name, _ in PLANNERS}
    with tempfile.TemporaryDirectory(prefix="bench-plan-") as tmp:
        problem = Path(tmp) / "problem.pddl"
        for _ in range(args.problems):
            scn = generate_scenario(rng, max_hidden=6, min_hidden=1)
            problem.write_text(problem_pddl(scn))
            goal = [x for atom in public_goal(scn) for x in ("--public-goal", atom)]
            for name, extra in PLANNERS:
                cmd = [EXE, "plan", str(BUILTIN["rover"]), str(problem), "--json"]
                cmd += ["--planner", "ff"] if extra is None else \
                    ["--planner", "ff-expd", "--model", args.model, *goal, *extra]
                out = subprocess.run(cmd, capture_output=True, text=True, check=True)
                times[name].append(json.loads(out.stdout)["time_s"])
    ff = statistics.median(times["FF"])
    print(f"{'planner':24} {'median ms':>10} {'x FF':>6}   ({args.problems} rover problems, "
          "one process a call)")
    for name, got in times.items():
        med = statistics.median(got)
        print(f"{name:24} {med * 1e3:10.2f} {med / ff:6.1f}")


if __name__ == "__main__":
    main()
