"""How FF-EXPD's cost grows with the problem: FF, FF-EXPD's single search and E3's setting
on rover grids of 4x4 to 12x12 and on IPC problems, in one run (not a test).

Usage::

    .venv/bin/python benchmarks/bench_scale.py BENCH_DIR [--rover-model MODEL]
        [--grids 4x4,6x6,8x8,10x10,12x12] [--hidden 2,4,6,8] [--rover-problems 3]
        [--domains a,b,...] [--first 10] [--time-limit 10] [--out ROWS.jsonl]

``BENCH_DIR`` is a local copy of Fast Downward's benchmark collection (one folder a
domain; the project neither ships nor downloads it). Every call plans one problem fresh
(``experiments.common.fresh_problem``: no exact tables, feature summaries or estimators
left by an earlier call), in one process whose numba kernels are loaded first (as in
``reproduce``'s long runs), with a time limit of ``--time-limit`` seconds:

* ``FF``: :func:`explicable.search.ff.solve` (the planner FF-EXPD is built on);
* ``single``: FF-EXPD's single search (E3's θ-only weights, one rollout policy, the
  lookahead);
* ``E3``: E3's setting (:data:`explicable.experiments.e3_e4.SEARCH`: two policies, the
  detour search, the improvement, the choice among the plans at most 2 costlier than
  optimal).

Rover: ``--rover-problems`` scenarios per grid and number of hidden goals (seeded), the
model of ``--rover-model`` (e.g. a ``reproduce`` run's ``models/rover.crfmodel``; without
it one is trained here on 300 generated 4x4 plans, the quick run's size, without
cross-validation). IPC: the first ``--first`` problems of each domain; the domain's model
is trained here on FF's plans of its next problems (after 0-2 random actions), labelled by
the bounded human (``label model --human bounded``: h^FF in the domain itself, one task
per goal predicate), the public goal being the problem's whole goal.

Printed: per group, the median time of each planner, its median ratio to FF's time on the
same problems (measured in the same run), the median predicted θ of each planner's plan,
the calls over 10 CPU seconds, and the problems where FF-EXPD found no plan though FF did. Times
are CPU seconds of the search (``time.process_time`` around the call), so that other jobs
on a shared machine do not inflate them.
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import sys
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from ipc import problems as ipc_problems  # noqa: E402

#: the IPC domains of the default run: STRIPS, with and without action costs
DOMAINS = ("blocks", "depot", "driverlog", "elevators-sat08-strips", "gripper",
           "logistics00", "miconic", "rovers", "satellite", "zenotravel")
PLANNERS = ("FF", "single", "E3")


def _grid(text: str) -> tuple[int, int]:
    w, h = text.lower().split("x")
    return int(w), int(h)


def rover_model(path: str | None) -> Any:
    from explicable.crf.estimator import LabelModel
    from explicable.datasets import rover
    from explicable.experiments.e1 import train_model

    if path:
        return LabelModel.load(path)
    records = rover.generate(300, max_hidden=3, min_hidden=1, seed=1)
    return train_model(records, "plan,progress", 1, cv=False)


def _varied_plan(task: Any, rng: random.Random, max_prefix: int, limit: float
                 ) -> list[str] | None:
    """FF's plan after ``0..max_prefix`` random actions (None when FF finds none within
    ``limit`` seconds)."""
    from explicable.search import ff

    state, prefix = task.init, []
    for _ in range(rng.randint(0, max_prefix)):
        ops = sorted(task.applicable(state), key=lambda o: o.index)
        if not ops or task.is_goal(state):
            break
        op = rng.choice(ops)
        state = task.apply(state, op)
        prefix.append(op.name)
    res = ff.solve(task.replace(init=state), time_limit=limit)
    if res.plan is None:
        return None
    return prefix + [op.name for op in res.plan]


def goal_predicates(domain: Path, problems: list[Path]) -> list[str]:
    """The predicates of the goal atoms every one of ``problems`` has (the domain's task
    vocabulary: one task per predicate)."""
    from explicable.model.ground import ground_texts

    common: set[str] | None = None
    dtext = domain.read_text()
    for prob in problems:
        task = ground_texts(dtext, prob.read_text(), domain_name=str(domain),
                            problem_name=str(prob))
        preds = {task.facts[f][1:].split(" ", 1)[0].rstrip(")") for f in _bits(task.goal)}
        common = preds if common is None else common & preds
    return sorted(common or ())


def task_specs(preds: list[str]) -> list[str]:
    """One task per goal predicate (``PRED=PRED``), or one task for the whole goal."""
    return [f"{p}={p.upper()}" for p in preds] if preds else ["GOAL"]


def ipc_model(domain: Path, problems: list[Path], seed: int, limit: float,
              tasks: list[str]) -> tuple[Any, int]:
    """A model of the domain trained on FF's plans of ``problems`` (after 0-2 random
    actions, three plans a problem) labelled by the bounded human with the task specs
    ``tasks``; and the number of records."""
    from explicable.datasets.labeller import ModelBasedLabeller
    from explicable.experiments.e1 import train_model
    from explicable.labels.records import Record
    from explicable.model.ground import ground_texts

    rng = random.Random(seed)
    dtext = domain.read_text()
    records = []
    for prob in problems:
        ptext = prob.read_text()
        task = ground_texts(dtext, ptext, domain_name=str(domain), problem_name=str(prob))
        human = ModelBasedLabeller(dtext, ptext, tasks, human="bounded",
                                   domain_name=str(domain), problem_name=str(prob))
        for j in range(3):
            plan = _varied_plan(task, rng, 2, limit)
            if not plan:
                continue
            records.append(Record(id=f"{prob.stem}-{j}", domain=str(domain), problem=ptext,
                                  public_goal=task.atoms(task.goal), tasks=list(human.task_names),
                                  plan=plan, labels=human.label(plan), source="bounded"))
    if not records:
        return None, 0
    return train_model(records, "plan,progress", seed, cv=False), len(records)


def _bits(mask: int) -> list[int]:
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def run_one(task: Any, model: Any, public: list[str], tasks: list[str], domain: str,
            problem_text: str, limit: float) -> dict[str, Any]:
    """FF, the single search and E3's setting on one problem, each fresh."""
    from explicable.experiments.common import expd_plan, expd_weights, fresh_problem, plan_names
    from explicable.experiments.e3_e4 import SEARCH
    from explicable.labels.records import Record
    from explicable.search import ff

    row: dict[str, Any] = {}
    for name in PLANNERS:
        fresh_problem()
        t0 = time.process_time()
        w0 = time.perf_counter()
        try:
            if name == "FF":
                res = ff.solve(task, time_limit=limit)
            else:
                search = SEARCH["E3"] if name == "E3" else {"lookahead": True, "policies": 1}
                res = expd_plan(task, model, public, expd_weights("theta"), limit, None,
                                **search)
            plan = plan_names(res)
            err = None
        except Exception as exc:  # noqa: BLE001 - a benchmark row, not a crash
            plan, err = None, f"{type(exc).__name__}: {exc}"[:200]
        row[f"{name}_cpu_s"] = time.process_time() - t0
        row[f"{name}_wall_s"] = time.perf_counter() - w0
        row[f"{name}_plan"] = plan is not None
        if err:
            row[f"{name}_error"] = err
        if plan is not None:
            rec = Record(id="x", domain=domain, problem=problem_text, public_goal=public,
                         tasks=tasks, plan=plan)
            t_hat, _ = _predicted(model, rec)
            row[f"{name}_theta"] = t_hat
            row[f"{name}_steps"] = len(plan)
    return row


def _predicted(model: Any, rec: Any) -> tuple[float, float]:
    from explicable.experiments.common import predicted

    return predicted(model, rec)


def summary(group: str, rows: list[dict[str, Any]]) -> str:
    """One line of the table: medians over the group's problems."""
    def med(xs: list[float]) -> str:
        return f"{statistics.median(xs):.4g}" if xs else "-"

    ff_ok = [r for r in rows if r["FF_plan"]]
    cells = [group, str(len(rows)), str(len(ff_ok))]
    for name in PLANNERS:
        cells.append(med([r[f"{name}_cpu_s"] for r in rows]))
    for name in PLANNERS[1:]:
        ratios = [r[f"{name}_cpu_s"] / max(r["FF_cpu_s"], 1e-6) for r in ff_ok]
        cells.append(med(ratios) + "x")
    for name in PLANNERS:
        cells.append(med([r[f"{name}_theta"] for r in rows if f"{name}_theta" in r]))
    slow = sum(1 for r in rows for n in PLANNERS if r[f"{n}_cpu_s"] > 10)
    missed = sum(1 for r in ff_ok for n in PLANNERS[1:] if not r[f"{n}_plan"])
    below = sum(1 for r in ff_ok for n in PLANNERS[1:]
                if f"{n}_theta" in r and r[f"{n}_theta"] < r["FF_theta"] - 1e-9)
    cells += [str(slow), str(missed), str(below)]
    return "| " + " | ".join(cells) + " |"


HEADER = ("| group | problems | FF solved | FF (s) | single (s) | E3 (s) | single / FF | "
          "E3 / FF | θ̂ FF | θ̂ single | θ̂ E3 | calls > 10 s | no plan where FF has one | "
          "θ̂ below FF's |\n| --- " * 1 + "| --- " * 13 + "|")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bench", nargs="?", help="the IPC collection (one folder a domain)")
    ap.add_argument("--rover-model")
    ap.add_argument("--grids", default="4x4,6x6,8x8,10x10,12x12")
    ap.add_argument("--hidden", default="2,4,6,8")
    ap.add_argument("--rover-problems", type=int, default=3)
    ap.add_argument("--domains", default=",".join(DOMAINS))
    ap.add_argument("--first", type=int, default=10)
    ap.add_argument("--train-problems", type=int, default=5,
                    help="IPC problems after the first --first ones that train the model")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--skip-rover", action="store_true")
    ap.add_argument("--out", help="write every row as JSON Lines")
    args = ap.parse_args()

    from explicable.domains.rover.scenario import TASKS, generate_scenario, problem_pddl
    from explicable.domains.rover.scenario import public_goal as rover_public
    from explicable.errors import InputError
    from explicable.experiments.common import rover_task
    from explicable.heuristics.relaxed import load_compiled
    from explicable.model.ground import ground_texts

    load_compiled()
    lines = [HEADER]
    every: list[dict[str, Any]] = []

    def emit(group: str, rows: list[dict[str, Any]]) -> None:
        lines.append(summary(group, rows))
        print(lines[-1], flush=True)
        for r in rows:
            every.append({"group": group, **r})

    print(HEADER, flush=True)
    if not args.skip_rover:
        model = rover_model(args.rover_model)
        rng = random.Random(args.seed)
        for grid in [_grid(g) for g in args.grids.split(",")]:
            for k in [int(x) for x in args.hidden.split(",")]:
                rows = []
                for _ in range(args.rover_problems):
                    try:
                        scn = generate_scenario(rng, max_hidden=k, min_hidden=k, grid=grid)
                    except InputError:  # the grid is too small for k hidden goals
                        break
                    task = rover_task(scn)
                    rows.append(run_one(task, model, rover_public(scn), list(TASKS), "rover",
                                        problem_pddl(scn), args.time_limit))
                if rows:
                    emit(f"rover {grid[0]}x{grid[1]}, {k} hidden", rows)
    if args.bench:
        bench = Path(args.bench)
        for dom in [d for d in args.domains.split(",") if d]:
            pairs = ipc_problems(bench, dom, args.first + args.train_problems)
            test, train = pairs[:args.first], pairs[args.first:]
            if not train:  # too few problems: train on the test problems' plans
                train = test
            specs = task_specs(goal_predicates(train[0][0], [p for _, p in pairs]))
            model, n = ipc_model(train[0][0], [p for _, p in train], args.seed,
                                 args.time_limit, specs)
            if model is None:
                print(f"{dom}: no training plans", flush=True)
                continue
            rows = []
            for domain, prob in test:
                ptext = prob.read_text()
                task = ground_texts(domain.read_text(), ptext, domain_name=str(domain),
                                    problem_name=str(prob))
                public = task.atoms(task.goal)
                tasks = list(model.tasks_)
                row = run_one(task, model, public, tasks, str(domain), ptext,
                              args.time_limit)
                row["problem"] = prob.name
                rows.append(row)
            emit(dom, rows)
    if args.out:
        Path(args.out).write_text("".join(json.dumps(r) + "\n" for r in every))


if __name__ == "__main__":
    main()
