"""FF search speed and plan length against pyperplan's EHC with h^FF and Fast Downward's
``ehc(ff())`` (both with helpful actions), in one run on the same problems.

All three planners get the same positive-STRIPS files (pyperplan supports nothing else):
rover problems of spec 3.1 (4x4 grid, 1-6 hidden goals) and blocks problems (up to 6
blocks, towers of height 3-5 as concrete goals). Times are search only (parsing and
grounding excluded): ours and pyperplan's as CPU time of this process (robust to other
load on the machine), Fast Downward's its own "Search time". Run: ``.venv/bin/python benchmarks/bench_planners.py [--rover N] [--blocks N]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import logging
import random
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "tests"))

from explicable.model.ground import ground_texts, sas_text  # noqa: E402
from explicable.model.simulate import validate  # noqa: E402
from explicable.search import fast_downward, ff  # noqa: E402
from pddl_cases import rover_problem  # noqa: E402

ROVER = (HERE / "data" / "rover-strips.pddl").read_text()
BLOCKS = (HERE / "data" / "blocks-strips.pddl").read_text()
FD_EHC = "let(hff, ff(), ehc(hff, preferred=[hff]))"


def rover_strips(seed: int) -> str:
    text = rover_problem(seed, hidden=1 + seed % 6)
    return text.replace("(:init ", "(:init (empty) ")


def blocks_problem(seed: int) -> str:
    rng = random.Random(seed)
    n = rng.randint(4, 6)
    names = [f"b{i}" for i in range(1, n + 1)]
    rng.shuffle(names)
    stacks: list[list[str]] = []
    for b in names:
        if stacks and rng.random() < 0.5:
            rng.choice(stacks).append(b)
        else:
            stacks.append([b])
    init = ["(handempty)"]
    for st in stacks:
        init.append(f"(ontable {st[0]})")
        init += [f"(on {a} {b})" for b, a in zip(st, st[1:], strict=False)]
        init.append(f"(clear {st[-1]})")
    height = rng.randint(3, min(5, n))
    tower = rng.sample(names, height)
    goal = [f"(on {a} {b})" for b, a in zip(tower, tower[1:], strict=False)]
    return (f"(define (problem b{seed}) (:domain blocks) (:objects {' '.join(sorted(names))} "
            f"- block) (:init {' '.join(init)}) (:goal (and {' '.join(goal)})))")


def run_ours(domain: str, problem: str):
    task = ground_texts(domain, problem)
    start = time.process_time()
    res = ff.solve(task)
    elapsed = time.process_time() - start
    assert res.plan is not None and validate(task, res.plan).valid
    return elapsed, res.expanded, len(res.plan)


def run_pyperplan(domain: str, problem: str):
    from pyperplan import grounding
    from pyperplan.heuristics.relaxation import hFFHeuristic
    from pyperplan.pddl.parser import Parser
    from pyperplan.search.enforced_hillclimbing_search import enforced_hillclimbing_search

    logging.disable(logging.CRITICAL)
    with tempfile.TemporaryDirectory() as tmp:
        d, p = Path(tmp, "d.pddl"), Path(tmp, "p.pddl")
        d.write_text(domain)
        p.write_text(problem)
        with contextlib.redirect_stdout(io.StringIO()):
            parser = Parser(str(d), str(p))
            task = grounding.ground(parser.parse_problem(parser.parse_domain()))
    expanded = [0]
    original = task.get_successor_states

    def counting(state):
        expanded[0] += 1
        return original(state)

    task.get_successor_states = counting
    start = time.process_time()
    plan = enforced_hillclimbing_search(task, hFFHeuristic(task), use_preferred_ops=True)
    elapsed = time.process_time() - start
    return elapsed, expanded[0], (len(plan) if plan is not None else None)


def run_fd(domain: str, problem: str):
    res = fast_downward.solve_sas(sas_text(domain, problem), FD_EHC)
    return res.search_time_s, res.expanded, (len(res.plan) if res.plan else None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rover", type=int, default=30)
    ap.add_argument("--blocks", type=int, default=20)
    args = ap.parse_args()
    suites = {"rover": [(ROVER, rover_strips(s)) for s in range(args.rover)],
              "blocks": [(BLOCKS, blocks_problem(s)) for s in range(args.blocks)]}
    print(f"{'suite':8} {'planner':11} {'solved':>6} {'time ms':>9} {'expanded':>9} "
          f"{'length':>7}")
    for suite, problems in suites.items():
        rows = {"explicable": [], "pyperplan": [], "fd": []}
        for domain, problem in problems:
            rows["explicable"].append(run_ours(domain, problem))
            rows["pyperplan"].append(run_pyperplan(domain, problem))
            rows["fd"].append(run_fd(domain, problem))
        both = [i for i in range(len(problems))
                if all(rows[k][i][2] is not None for k in rows)]
        means = {}
        for name, rs in rows.items():
            solved = sum(r[2] is not None for r in rs)
            t = statistics.mean(rs[i][0] for i in both) * 1000
            e = statistics.mean(rs[i][1] for i in both)
            n = statistics.mean(rs[i][2] for i in both)
            means[name] = (t, e, n)
            print(f"{suite:8} {name:11} {solved:>4}/{len(rs):<2}{t:>9.2f} {e:>9.1f} {n:>7.2f}")
        ours, pyp, fd = means["explicable"], means["pyperplan"], means["fd"]
        print(f"{suite:8} ratios: pyperplan/explicable search time {pyp[0] / ours[0]:.1f}x, "
              f"explicable/FD {ours[0] / max(fd[0], 1e-9):.1f}x; mean length explicable "
              f"{ours[2]:.2f} vs pyperplan {pyp[2]:.2f} vs FD {fd[2]:.2f} "
              f"(over {len(both)} problems all solved)")


if __name__ == "__main__":
    main()
