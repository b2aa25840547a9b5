"""``--planner opt`` on rover problems with 6 hidden goals against Fast Downward's own
driver (its translator and ``astar(lmcut())``), in one run on the same files.

Times are wall times of everything: ours is ``explicable plan --planner opt`` (Python start-up
and the command line's imports, parsing, the toolkit's grounding, Fast Downward's full
translation in-process and its search binary), and in-process
:func:`explicable.search.fast_downward.solve` alone (translation and search); Fast
Downward's is its driver on the PDDL files. Costs must be equal.
Run: ``.venv/bin/python benchmarks/opt_rover.py [--problems N]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "tests"))

from explicable.search.fast_downward import binary, solve  # noqa: E402
from pddl_cases import ROVER_DOMAIN, rover_problem  # noqa: E402

EXE = str(Path(sys.executable).with_name("explicable"))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problems", type=int, default=10)
    args = ap.parse_args()
    driver = str(binary().parents[3] / "fast-downward.py")
    ratios, inproc = [], []
    for seed in range(args.problems):
        with tempfile.TemporaryDirectory() as tmp:
            d, p = Path(tmp) / "domain.pddl", Path(tmp) / "problem.pddl"
            d.write_text(ROVER_DOMAIN)
            p.write_text(rover_problem(seed, hidden=6))
            t = time.perf_counter()
            ours = subprocess.run([EXE, "plan", str(d), str(p), "--planner", "opt", "--json"],
                                  capture_output=True, text=True, check=True)
            t_ours = time.perf_counter() - t
            t = time.perf_counter()
            solve(ROVER_DOMAIN, p.read_text())
            t_in = time.perf_counter() - t
            t = time.perf_counter()
            subprocess.run([sys.executable, driver, str(d), str(p), "--search", "astar(lmcut())"],
                           capture_output=True, text=True, cwd=tmp, check=True)
            t_fd = time.perf_counter() - t
            fd_cost = int((Path(tmp) / "sas_plan").read_text().split("cost = ")[1].split()[0])
        cost = json.loads(ours.stdout)["cost"]
        ratios.append(t_ours / t_fd)
        inproc.append(t_in / t_fd)
        print(f"seed {seed}: cost {cost} (Fast Downward {fd_cost}), command {t_ours:.2f} s, "
              f"in-process {t_in:.2f} s, Fast Downward {t_fd:.2f} s"
              + ("" if cost == fd_cost else "  DIFFER"))
    print(f"command / Fast Downward: median ratio {statistics.median(ratios):.2f}, max "
          f"{max(ratios):.2f}; in-process / Fast Downward: median "
          f"{statistics.median(inproc):.2f}, max {max(inproc):.2f} ({len(ratios)} problems)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
