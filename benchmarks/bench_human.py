"""Benchmark: the model-based human (spec 3.4) at the size of users' domains.

    .venv/bin/python benchmarks/bench_human.py [--balls 4,8,12,16,20] [--packages 2,4,6,8,10]
        [--steps 50] [--check 3] [--fd-limit 60] [--old-limit 30] [--rover 200] [--seed 0]

Problems come from the toolkit's own generators (:mod:`explicable.domains.transport`):
gripper-like (``B`` balls in one room, the agent's goal all of them in the other, the public
goal half of them) and logistics-like (3 cities of 3 places, a truck each, one airplane,
``P`` packages, the public goal all of them). The plan is the project's FF plan for the
agent's goal, cut to ``--steps`` actions. Per problem:

* **exact**: a new labeller (grounding aside: ``ground``), ``setup`` (the labeller: goal
  parts, symmetry, tables' set-up) and ``label`` (the plan's distances and labels: the
  first plan of the problem, tables built), then ``2nd`` (another plan of the same
  problem: FF's plan for the public goal alone), and the methods that gave the distances.
  With ``--fd-limit`` per Fast Downward call; ``limit`` when one was hit.
* **bounded**: the same plan with ``--human bounded`` (h^FF; ``b.setup`` the labeller,
  ``bounded`` the plan), and its agreement with the
  exact human where both exist: label pairs equal, ``θ_bounded/θ_exact`` and
  ``β_bounded/β_exact``.
* **peer**: a plain labeller (A* with h^max per state, memoized) on the same
  plan, where it finishes within ``--old-limit`` seconds: the ratio old/new.
* **check**: ``--check`` states sampled from the plan, the exact distance against Fast
  Downward's A* (LM-cut) on a PDDL problem written from the state (another path than the
  labeller's own Fast Downward fallback); ``equal/checked``, FD time-outs apart.

Then the rover agreement (``--rover N``): the model-based human with two tasks
(``stored=STORE``, ``observed=OBSERVE``, ``ties="none"``) against the rover's own simulated
human (spec 3.2): label pairs that agree per action, as they are and with ``COLLECT`` read
as ``STORE`` (no part of the public goal names collecting, so loading serves ``STORE``),
and the current labels' explicable/inexplicable verdicts; and the bounded human against
the exact one on the same rover plans.
"""

from __future__ import annotations

import argparse
import collections
import random
import signal
import statistics
import time
from contextlib import contextmanager


def _ints(text: str) -> list[int]:
    return [int(x) for x in text.split(",") if x.strip()]


class _Timeout(Exception):
    pass


@contextmanager
def _alarm(seconds: float):
    """Raise :class:`_Timeout` after ``seconds`` (wall clock) inside the block."""
    def handler(signum, frame):
        raise _Timeout
    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _old_labeller_time(task, states, limit: float) -> float | None:
    """A plain labeller: A* with h^max per state (memoized), or None past
    ``limit`` seconds."""
    from explicable.heuristics.relaxed import Relaxation
    from explicable.search import astar

    rel = Relaxation(task, unit=True)
    memo: dict[int, float] = {}
    start = time.perf_counter()
    try:
        with _alarm(limit):
            for s in states:
                if s not in memo:
                    memo[s] = astar.distance(task, s, unit=True, relaxation=rel)
    except _Timeout:
        return None
    return time.perf_counter() - start


def _fd_distance(domain: str, task, state: int, goal_atoms: list[str], limit: float):
    """Fast Downward's optimal cost from ``state`` on a PDDL problem written from the
    state's atoms; None on a time-out."""
    from explicable.search import fast_downward

    objects = " ".join(f"{o} - {t}" for o, t in task.objects.items())
    init = " ".join(task.atoms(state) + sorted(task.static_atoms))
    name = domain.split("(domain", 1)[1].split(")", 1)[0].strip()
    text = (f"(define (problem s) (:domain {name}) (:objects {objects}) (:init {init}) "
            f"(:goal (and {' '.join(goal_atoms)})))")
    result = fast_downward.solve(domain, text, time_limit=limit)
    if result.cost is not None:
        return float(result.cost)
    return float("inf") if result.solvable is False else None


def _ratio(a: float, b: float) -> float | None:
    return None if b == 0 else a / b


def problem_row(kind: str, size: int, args: argparse.Namespace) -> dict:
    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.domains.transport import (
        GRIPPER_DOMAIN,
        LOGISTICS_DOMAIN,
        gripper_problem,
        logistics_problem,
    )
    from explicable.labels.measures import beta, theta
    from explicable.model.ground import ground_texts
    from explicable.search import ff

    if kind == "gripper":
        gen, domain = gripper_problem(size, size // 2, seed=args.seed), GRIPPER_DOMAIN
    else:
        gen, domain = logistics_problem(size, seed=args.seed), LOGISTICS_DOMAIN
    t0 = time.perf_counter()
    task = ground_texts(domain, gen.problem)
    row: dict = {"kind": kind, "size": size, "objects": gen.n_objects,
                 "public": len(gen.public_goal), "ground_s": time.perf_counter() - t0}
    plan = ff.solve(task).names[:args.steps]
    public = task.replace(goal=task.goal_from_atoms(gen.public_goal))
    second = ff.solve(public).names[:args.steps]
    row["steps"] = len(plan)

    t0 = time.perf_counter()
    bounded = ModelBasedLabeller(domain, gen.problem, "DELIVER", goal_atoms=gen.public_goal,
                                 human="bounded")
    row["b_setup_s"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    b_labels = bounded.label(plan)
    row["bounded_s"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    exact = ModelBasedLabeller(domain, gen.problem, "DELIVER", goal_atoms=gen.public_goal,
                               fd_time_limit=args.fd_limit)
    row["setup_s"] = time.perf_counter() - t0
    try:
        t0 = time.perf_counter()
        labels, info = exact.label_with_info(plan)
        row["label_s"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        exact.label(second)
        row["second_s"] = time.perf_counter() - t0
    except RuntimeError:
        row["limit"] = True
        return row
    row["methods"] = dict(collections.Counter(info["method"]))
    row["agree"] = sum(a == b for a, b in zip(labels, b_labels, strict=True)) / len(labels)
    row["theta_ratio"] = _ratio(theta(b_labels), theta(labels))
    row["beta_ratio"] = _ratio(beta(b_labels), beta(labels))
    states = exact.states(plan)
    if size <= args.old_max:
        old = _old_labeller_time(task.replace(goal=task.goal_from_atoms(gen.public_goal)),
                                 states, args.old_limit)
        row["old_s"] = old
    rng = random.Random(f"bench-human/{kind}/{size}/{args.seed}")
    checked = equal = timeouts = 0
    for s in rng.sample(states, min(args.check, len(states))):
        fd = _fd_distance(domain, task, s, gen.public_goal, args.fd_limit)
        if fd is None:
            timeouts += 1
            continue
        checked += 1
        equal += fd == exact.distance(s)
    row["check"] = (equal, checked, timeouts)
    return row


def print_rows(rows: list[dict], header: bool = True) -> None:
    if header:
            print(f"{'problem':14s} {'obj':>4s} {'pub':>4s} {'steps':>5s} {'ground':>7s} "
              f"{'setup':>7s} {'label':>7s} {'2nd':>7s} {'b.setup':>7s} {'bounded':>8s} "
              f"{'old/new':>8s} "
              f"{'agree':>6s} {'θ b/e':>6s} {'β b/e':>6s} {'FD=':>7s}  methods")
    for r in rows:
        name = f"{r['kind']}-{r['size']}"
        head = (f"{name:14s} {r['objects']:4d} {r['public']:4d} {r['steps']:5d} "
                f"{r['ground_s']:7.3f} {r['setup_s']:7.3f} ")
        if r.get("limit"):
            print(head + f"{'limit':>7s} {'-':>7s} {r['b_setup_s']:7.4f} {r['bounded_s']:8.4f}"
                  "   (a Fast Downward call hit its time limit: no exact distance)")
            continue
        new = r["setup_s"] + r["label_s"]
        old = r.get("old_s")
        ratio = "-" if "old_s" not in r else ("timeout" if old is None else f"{old / new:.1f}x")
        eq, n, to = r["check"]
        fmt = lambda x: "-" if x is None else f"{x:.3f}"  # noqa: E731
        methods = ", ".join(f"{k} {v}" for k, v in sorted(r["methods"].items()))
        print(head + f"{r['label_s']:7.3f} {r['second_s']:7.3f} {r['b_setup_s']:7.4f} "
              f"{r['bounded_s']:8.4f} "
              f"{ratio:>8s} {r['agree']:6.3f} {fmt(r['theta_ratio']):>6s} "
              f"{fmt(r['beta_ratio']):>6s} {eq:>3d}/{n:<3d}"
              + (f" ({to} FD time-outs)" if to else "") + f"  {methods}")


def rover_agreement(n: int, seed: int) -> None:
    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.datasets.rover import generate
    from explicable.domains import BUILTIN
    from explicable.labels.measures import beta, theta

    domain = BUILTIN["rover"].read_text()
    records = generate(n, max_hidden=3, seed=seed)
    total: collections.Counter = collections.Counter()
    same: collections.Counter = collections.Counter()
    merged: collections.Counter = collections.Counter()
    verdict: collections.Counter = collections.Counter()
    b_same = b_n = 0
    t_ratios, b_ratios = [], []

    def collect_as_store(s: frozenset[str]) -> frozenset[str]:
        return frozenset("STORE" if x == "COLLECT" else x for x in s)

    start = time.perf_counter()
    for rec in records:
        lab = ModelBasedLabeller(domain, rec.problem, ["stored=STORE", "observed=OBSERVE"],
                                 goal_atoms=rec.public_goal, ties="none")
        mine = lab.label(rec.plan)
        for i, (theirs, m) in enumerate(zip(rec.labels, mine, strict=True)):
            schema = "a_0" if i == 0 else rec.plan[i - 1][1:].split()[0]
            for key in (schema, "all"):
                total[key] += 1
                same[key] += theirs == m
                merged[key] += (collect_as_store(theirs.current),
                                collect_as_store(theirs.next)) == (m.current, m.next)
                verdict[key] += bool(theirs.current) == bool(m.current)
        bounded = ModelBasedLabeller(domain, rec.problem, ["stored=STORE", "observed=OBSERVE"],
                                     goal_atoms=rec.public_goal, ties="none",
                                     human="bounded").label(rec.plan)
        b_same += sum(a == b for a, b in zip(mine, bounded, strict=True))
        b_n += len(mine)
        if theta(mine):
            t_ratios.append(theta(bounded) / theta(mine))
        if beta(mine):
            b_ratios.append(beta(bounded) / beta(mine))
    elapsed = time.perf_counter() - start
    print(f"\nrover, spec 3.4 (two tasks, ties=none) vs spec 3.2, {n} plans (seed {seed}), "
          f"{elapsed:.2f} s for both humans:")
    print(f"  {'action':10s} {'n':>6s} {'pairs':>7s} {'COLLECT=STORE':>14s} {'verdict':>8s}")
    for key in sorted(total, key=lambda k: (k == "all", k)):
        t = total[key]
        print(f"  {key:10s} {t:6d} {same[key] / t:7.3f} {merged[key] / t:14.3f} "
              f"{verdict[key] / t:8.3f}")
    print(f"  bounded vs exact (spec 3.4) on the same plans: label pairs {b_same / b_n:.3f}, "
          f"θ ratio {statistics.mean(t_ratios):.3f} ± {statistics.pstdev(t_ratios):.3f}, "
          f"β ratio {statistics.mean(b_ratios):.3f} ± {statistics.pstdev(b_ratios):.3f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--balls", type=_ints, default=[4, 8, 12, 16, 20])
    ap.add_argument("--packages", type=_ints, default=[2, 4, 6, 8, 10])
    ap.add_argument("--steps", type=int, default=50, help="plan length (FF's plan, cut)")
    ap.add_argument("--check", type=int, default=3, help="states checked against FD each")
    ap.add_argument("--fd-limit", type=float, default=60.0,
                    help="seconds per Fast Downward call (labeller and check)")
    ap.add_argument("--old-limit", type=float, default=30.0,
                    help="seconds for the old labeller (A* per state) before giving up")
    ap.add_argument("--old-max", type=int, default=8,
                    help="largest size the old labeller is tried on")
    ap.add_argument("--rover", type=int, default=200, help="rover plans to compare (0: none)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows = []
    for kind, sizes in (("gripper", args.balls), ("logistics", args.packages)):
        for size in sizes:
            rows.append(problem_row(kind, size, args))
            print_rows(rows[-1:], header=len(rows) == 1)
    if args.rover:
        rover_agreement(args.rover, args.seed + 5)


if __name__ == "__main__":
    main()
