"""FF-EXPD's search time against FF's, on E3's rover problems and E7's domains (not a test).

Draws problems as E3 (rover, 1-6 hidden goals, kept when FF's plan is predicted below
0.85) and E7 (``household``, ``warehouse``, ``building``, 1-4 hidden errands) draw theirs,
solves each with FF and with FF-EXPD as the experiments search (E3's θ-only setting with
the detour search, :data:`explicable.experiments.e3_e4.SEARCH`), and prints per domain the
mean times a problem (FF-EXPD's set-up and search apart), their ratio to FF's measured in
the same run, the mean predicted θ̂ of FF-EXPD's plans and FF-EXPD's mean CPU time (less
disturbed than the wall time by other work on the machine). With ``--repeat`` the times are
each problem's least over the repeats, except the last column, ``mean CPU``: the mean over
every run, as a long run (``reproduce``) spends it, the garbage collector's pauses
included (the least of a few runs mostly misses them; FF-EXPD pauses the collector,
:func:`explicable.search.common.collector_paused`, and before it did that column was
about 45 % above the least on the rover). Every planner call meets its problem fresh (the
per-problem caches cleared, as the experiments do), and FF runs on the compiled relaxed
plans, as it does in a ``reproduce`` run once the kernels are loaded.

    .venv/bin/python benchmarks/bench_expd.py --models reproduce-out/models \\
        --domain rover household warehouse building --problems 20

``--variant E3-first E3-detours E3-optimal E3 E4``: E3's setting cut after each of its
stages too (the first search alone; with the detour search; with the choice among the plans
within the slack; ``E3`` adds the plan improvement), for what each stage costs and gives.

``--models DIR``: the ``models/`` folder of a ``reproduce`` run (``rover.crfmodel``,
``household.crfmodel``, ...). ``--dump FILE`` writes every problem's plans and times as
JSON (to compare two versions of the code: same plans?). ``--profile``: a pyinstrument
profile of the FF-EXPD calls only, and its time per component (pyinstrument must be
installed): each sample goes to the innermost of the exact distance tables
(``heuristics/exact.py``), the features (``features/``, the relaxed explorations of the
progress features included), the CRF's scores (``crf/``), the relaxed plans
(``heuristics/``: the relaxed completion's) and the rest (the rollouts' and the search's own
work: successors, their states, the combination function).
"""

from __future__ import annotations

import argparse
import json
import random
import statistics
import time
from pathlib import Path


def _problems(domain: str, n: int, seed: int, model, max_hidden: int):
    """``(task, public goal atoms)`` of ``n`` problems of ``domain``."""
    from explicable.experiments.common import plan_names, predicted, rover_record, rover_task

    rng = random.Random(seed)
    out = []
    while len(out) < n:
        if domain == "rover":
            from explicable.domains.rover.scenario import generate_scenario, public_goal
            from explicable.experiments.common import ff_plan

            scn = generate_scenario(rng, max_hidden=max_hidden, min_hidden=1)
            task = rover_task(scn)
            plan = plan_names(ff_plan(task)) or []
            t_hat, _ = predicted(model, rover_record(scn, plan, "bench"))
            if t_hat < 0.85:
                out.append((task, list(public_goal(scn))))
        else:
            from explicable.datasets import errands
            from explicable.domains import errands as domains

            scn = domains.generate(domain, rng, rng.randint(1, max_hidden))
            out.append((errands.agent_task(scn), list(scn.public)))
    return out


#: E3's setting cut after each of its stages (``--variant``): the first search alone, then
#: with the detour search, then with the choice among the plans within the slack; ``E3``
#: adds the plan improvement
STAGES = {"E3-first": ("lookahead", "policies", "fallback_lookahead"),
          "E3-detours": ("lookahead", "policies", "fallback_lookahead", "alternatives"),
          "E3-optimal": ("lookahead", "policies", "fallback_lookahead", "alternatives",
                         "optimal_plans", "optimal_slack")}


def _setting(variant: str) -> dict:
    """The search settings of ``variant`` (E3, E4 or a :data:`STAGES` cut of E3)."""
    from explicable.experiments.e3_e4 import SEARCH

    if variant in SEARCH:
        return SEARCH[variant]
    return {k: SEARCH["E3"][k] for k in STAGES[variant]}


def _solve(task, model, public, variant, search, profiler) -> dict:
    """One FF-EXPD run: its times, plan and the plan's predicted θ̂."""
    from explicable.experiments.common import expd_weights
    from explicable.synthesis import ff_expd

    weights = expd_weights("beta" if variant == "E4" else "theta")
    if profiler is not None:
        profiler.start()
    t0, c0 = time.perf_counter(), time.process_time()
    res = ff_expd.solve(task, model, public, weights=weights, node_limit=20_000, **search)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    if profiler is not None:
        profiler.stop()
    ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public), weights)
    theta = ff_expd.predicted_measures(ev, list(res.plan or ()))[0]
    return {"expd_s": res.time_s, "wall_s": wall, "cpu_s": cpu,
            "setup_s": res.report.setup_s, "plan": [op.name for op in res.plan or ()],
            "theta_hat": theta, "expanded": res.expanded}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", required=True, help="a reproduce run's models/ folder")
    ap.add_argument("--domain", nargs="+", default=["rover", "household", "warehouse",
                                                    "building"])
    ap.add_argument("--problems", type=int, default=20)
    ap.add_argument("--seed", type=int, default=101)
    ap.add_argument("--variant", nargs="+", choices=("E3", "E4", *STAGES), default=["E3"],
                    help="the experiments' settings, run in this order on each problem; "
                         "E3-first, E3-detours, E3-optimal: E3's cut after that stage")
    ap.add_argument("--repeat", type=int, default=1,
                    help="solve each problem this many times and keep the least time "
                         "(steadier on a loaded machine)")
    ap.add_argument("--dump", help="write the plans and times as JSON here")
    ap.add_argument("--profile", action="store_true", help="pyinstrument profile of FF-EXPD")
    args = ap.parse_args()

    from explicable.crf.estimator import LabelModel
    from explicable.experiments.common import ff_plan, fresh_problem
    from explicable.heuristics.relaxed import load_compiled

    load_compiled()  # FF's relaxed plans compiled, as in a reproduce run (after its first second)

    profiler = None
    if args.profile:
        from pyinstrument import Profiler
        profiler = Profiler(interval=0.0005)
    dump: dict[str, list] = {}
    print(f"{'domain':10} {'variant':10} {'n':>3} {'FF ms':>8} {'EXPD ms':>9} {'set-up':>8} "
          f"{'search':>8} {'ratio':>7} {'θ̂':>7} {'CPU ms':>8} {'mean CPU':>8}")
    for domain in args.domain:
        model = LabelModel.load(str(Path(args.models) / f"{domain}.crfmodel"))
        problems = _problems(domain, args.problems, args.seed,
                             model, 6 if domain == "rover" else 4)
        rows: dict[str, list] = {v: [] for v in args.variant}
        for task, public in problems:
            fresh_problem()
            ff = ff_plan(task)
            best: dict[str, dict] = {}
            every: dict[str, list[float]] = {v: [] for v in args.variant}
            for _ in range(args.repeat):
                for variant in args.variant:
                    # each planner meets the problem fresh, as the experiments' planners do
                    # (:func:`explicable.experiments.common.fresh_problem`)
                    fresh_problem()
                    got = _solve(task, model, public, variant, _setting(variant), profiler)
                    every[variant].append(got["cpu_s"])
                    if variant not in best or got["cpu_s"] < best[variant]["cpu_s"]:
                        best[variant] = got
            for variant in args.variant:
                rows[variant].append({"ff_s": ff.time_s, **best[variant],
                                      "mean_cpu_s": statistics.mean(every[variant])})
        for variant, got in rows.items():
            dump[f"{domain} {variant}"] = got
            ff_ms = statistics.mean(r["ff_s"] for r in got) * 1e3
            ex_ms = statistics.mean(r["expd_s"] for r in got) * 1e3
            su_ms = statistics.mean(r["setup_s"] for r in got) * 1e3
            cpu_ms = statistics.mean(r["cpu_s"] for r in got) * 1e3
            mean_ms = statistics.mean(r["mean_cpu_s"] for r in got) * 1e3
            th = statistics.mean(r["theta_hat"] for r in got)
            print(f"{domain:10} {variant:10} {len(got):3} {ff_ms:8.2f} {ex_ms:9.2f} "
                  f"{su_ms:8.2f} {ex_ms - su_ms:8.2f} {ex_ms / ff_ms:6.1f}x {th:7.4f} "
                  f"{cpu_ms:8.2f} {mean_ms:8.2f}", flush=True)
    if args.dump:
        Path(args.dump).write_text(json.dumps(dump, indent=1))
    if profiler is not None:
        print(profiler.output_text(unicode=True, color=False, show_all=False))
        shares = _components(profiler.last_session.root_frame())
        total = sum(shares.values()) or 1.0
        print("time per component: " + ", ".join(
            f"{k} {v / total:.0%}" for k, v in sorted(shares.items(), key=lambda kv: -kv[1])))


#: (component, a path fragment of its files), innermost wins
COMPONENTS = (("exact tables", "heuristics/exact.py"), ("features", "explicable/features/"),
              ("CRF", "explicable/crf/"), ("relaxed plans", "explicable/heuristics/"))


def _components(root) -> dict[str, float]:
    """Sampled time per :data:`COMPONENTS` entry (innermost on the stack), the rest as
    ``search and rollouts``."""
    out: dict[str, float] = {}
    todo = [(root, "search and rollouts")]
    while todo:
        frame, comp = todo.pop()
        path = (frame.file_path or "").replace("\\", "/")
        for name, part in COMPONENTS:
            if part in path:
                # (a feature's relaxed exploration is the features' work)
                if not (name == "relaxed plans" and comp == "features"):
                    comp = name
                break
        out[comp] = out.get(comp, 0.0) + frame.total_self_time
        todo.extend((c, comp) for c in frame.children)
    return out


if __name__ == "__main__":
    main()
