"""Sweep of FF-EXPD's combination function on rover problems (not a test).

Draws ``--problems`` rover scenarios with 1-6 hidden goals (seed ``--seed``, apart from the
experiments' seeds), solves each with FF and with FF-EXPD for every weight setting given,
and prints the ground-truth θ and β (the simulated human of spec 3.2), plan length, CPU
search time and its ratio to FF's measured in the same run, beside the oracle reference of
E3/E4: the best θ (and β) among 20 random optimal plans for ``G'``.

    .venv/bin/python benchmarks/sweep_expd.py --model MODEL \\
        "theta=1" "theta=1,suffix=relaxed" "h_cost=ff,theta=1" "theta=0,beta=1"

``--bound`` also prints an upper bound on θ for the same problems: an exact search (uniform
cost over the agent's states, rover solver) for the plan with the fewest steps that do not
shorten the optimal distance to the public goal (the simulated human's first rule; ties
between tasks, its second source of ∅, are not counted), shortest among those.

``--ladder`` adds E3's oracle ladder from K*'s plans of cost at most 1.25 × optimal (up to
1,000 plans, 20 s each): the best of all optimal plans and the best of the cheapest 200
within 1.25×, with the mean cost ratio of FF-EXPD's plans to the optimal cost beside.

``--keep-below T`` keeps only the problems whose FF plan has a predicted θ below ``T``, as
E3/E4 do (``--keep-below 0.85``; more scenarios are drawn until ``--problems`` are kept).

A setting is ``NAME=VALUE`` pairs: the weights of :mod:`explicable.synthesis.ff_expd`, plus
``h_cost=split|ff``, ``suffix=rollout|relaxed``, ``lookahead=1|0``, ``policies=1|2``,
``fallback_lookahead=0|1``, ``best=1|0``
(best- or first-improvement hill-climbing), ``improve=N`` (then the plan improvement of
:mod:`explicable.synthesis.improve`, at most N rounds; ``depth=2``: two-step deviations
too), ``alt=theta:8|theta:16;cost:0.5`` (further
weight settings searched after the first, ``|`` between them, ``;`` between a setting's
weights; the plan of highest predicted θ̂ within ``select_ratio`` × the first plan's cost is
kept, default 1.25), ``beam=W`` (a beam search of width W adds its plan to the final choice,
:mod:`explicable.synthesis.beam`), ``optimal=N`` (the plan of highest predicted θ̂ among at
most N optimal plans joins it, :mod:`explicable.synthesis.optimal`; ``slack=S``: among plans
at most S costlier than optimal). E3's setting:
``theta=4,policies=2,alt=theta:4;detours:1,improve=4,optimal=50,slack=2``.
Settings run one after the other on the same tasks, whose caches (exact tables, label
scores) the later ones inherit: compare times of settings run in separate processes.
Without ``--model`` a model is trained on 1,000
generated plans first (about a minute).

``--domain household|warehouse|building`` sweeps one of E7's domains instead, as E7 draws
its problems (1-4 hidden errands, the model-based human as ground truth): the reference is
then the best of *all* cost-optimal plans (``datasets/optimal.py``, capped at 200), and
``cost`` is the plan's cost in the agent's model over the optimal cost. Without ``--model``
a model is trained on 300 generated plans (no cross-validation); ``--save-model`` keeps it.
"""

from __future__ import annotations

import argparse
import random
import statistics
import time
from functools import partial


def _model(path: str | None, save: str | None = None):
    from explicable.crf.estimator import LabelModel
    from explicable.datasets.rover import generate
    from explicable.features import tail_augmenter

    if path:
        return LabelModel.load(path)
    model = LabelModel()
    model.fit(generate(1000, max_hidden=3, min_hidden=1, seed=7), augment=tail_augmenter())
    if save:
        model.save(save)
    return model


def _domain_model(domain: str, path: str | None, save: str | None):
    from explicable.crf.estimator import LabelModel
    from explicable.datasets import errands
    from explicable.experiments.e1 import train_model

    if path:
        return LabelModel.load(path)
    model = train_model(errands.generate(domain, 300, max_hidden=3, min_hidden=1, seed=7),
                        "plan,progress", 7, cv=False)
    if save:
        model.save(save)
    return model


def _parse(setting: str) -> tuple[dict, dict]:
    """(solve's keyword options, the weights) of a setting."""
    opts = dict(part.split("=", 1) for part in setting.split(",") if part)
    kw = {"h_cost": opts.pop("h_cost", "split"),
          "best_improvement": opts.pop("best", "1") == "1",
          "suffix": opts.pop("suffix", "rollout"),
          "lookahead": opts.pop("lookahead", "1") == "1",
          "policies": int(opts.pop("policies", "1")),
          "fallback_lookahead": opts.pop("fallback_lookahead", "0") == "1",
          "detours": opts.pop("detours", "0")}
    if "improve" in opts:  # (only when given: a sweep of older code has no improvement)
        kw["improve_rounds"] = int(opts.pop("improve"))
        kw["improve_depth"] = int(opts.pop("depth", "1"))
    if "beam" in opts:
        kw["beam_width"] = int(opts.pop("beam"))
    if "optimal" in opts:
        kw["optimal_plans"] = int(opts.pop("optimal"))
    if "slack" in opts:
        kw["optimal_slack"] = float(opts.pop("slack"))
    for name in EXTRA_OPTIONS:
        if name in opts:
            kw[name] = float(opts.pop(name))
    if "alt" in opts:
        kw["alternatives"] = [dict(kv.split(":", 1) for kv in alt.split(";"))
                              for alt in opts.pop("alt").split("|")]
    return kw, opts


#: further numeric options of ff_expd.solve a setting may name
EXTRA_OPTIONS = ("select_ratio",)


def _sweep_domain(args) -> None:
    """The sweep on one of E7's domains (module docstring)."""
    from explicable.datasets import errands
    from explicable.datasets.optimal import OptimalPlans, TooLarge, unit_distance_heuristic
    from explicable.domains import errands as domains
    from explicable.experiments.common import measures
    from explicable.search import ff
    from explicable.synthesis import ff_expd

    model = _domain_model(args.domain, args.model, args.save_model)
    rng = random.Random(args.seed)
    problems = []
    while len(problems) < args.problems:
        scn = domains.generate(args.domain, rng, rng.randint(1, 4))
        task = errands.agent_task(scn)
        try:
            opt = OptimalPlans(task, node_limit=30_000, heuristic=unit_distance_heuristic(task))
        except TooLarge:
            continue
        if not opt.count:
            continue
        human = errands.labeller(scn)
        every = opt.plans(200) or [opt.sample(rng) for _ in range(20)]
        best = max(measures(human.label(p))[0] for p in every)
        problems.append((scn, task, human, opt.cost, best))

    def report(name: str, results: list) -> None:
        th, co, ln, tm = [], [], [], []
        for (_, task, human, cost, _), (res, t) in zip(problems, results, strict=True):
            names = [op.name for op in res.plan]
            th.append(measures(human.label(names))[0])
            co.append(task.plan_cost(res.plan) / cost)
            ln.append(len(names))
            tm.append(t)
        extra = ""
        if name != "FF":
            from explicable.experiments.stats import paired_t
            extra = f" p(vs FF) {paired_t(th, ff_theta).p:.2g} ({statistics.fmean(tm) / ff_time:4.1f}x FF)"
        print(f"{name:34s} θ {statistics.fmean(th):.4f} cost {statistics.fmean(co):.3f}x len "
              f"{statistics.fmean(ln):5.1f} time {statistics.fmean(tm) * 1e3:6.1f} ms{extra}",
              flush=True)
        return th, tm

    print(f"{args.domain}: {len(problems)} problems; all-optimal oracle θ "
          f"{statistics.fmean(p[4] for p in problems):.4f}")
    ff_runs = [_cpu(lambda t=p[1]: ff.solve(t)) for p in problems]
    ff_time = statistics.fmean(t for _, t in ff_runs)
    ff_theta: list = []
    ff_theta.extend(report("FF", ff_runs)[0])
    for setting in args.settings:
        kw, weights = _parse(setting)
        runs = [_cpu(partial(ff_expd.solve, task, model, list(scn.public),
                             ff_expd.parse_weights(weights), **kw))
                for scn, task, *_ in problems]
        report(setting, runs)


def _ladder(scenarios, label_plan, theta) -> None:
    """Print the all-optimal and 1.25x oracles' mean θ from K*'s plans (as E3's ladder)."""
    from explicable.domains import BUILTIN
    from explicable.domains.rover.scenario import problem_pddl
    from explicable.errors import NoPlanError
    from explicable.search.kstar import top_plans

    every, near, ratio = [], [], []
    domain = BUILTIN["rover"].read_text()
    for i, sc in enumerate(scenarios):
        try:
            res = top_plans(domain, problem_pddl(sc), quality=1.25, max_plans=1000,
                            time_limit=20.0, domain_name="rover", problem_name=f"p{i}")
        except NoPlanError:
            continue
        best = res.costs[0]
        values = [theta(label_plan(sc, p)) for p in res.plans[:max(200, sum(
            1 for c in res.costs if c == best))]]
        n_opt = sum(1 for c in res.costs if c == best)
        every.append(max(values[:n_opt]))
        j = max(range(len(values)), key=lambda k: (values[k], -k))
        near.append(values[j])
        ratio.append(res.costs[j] / best)
    print(f"{'all optimal (K*)':34s} θ {statistics.fmean(every):.4f} ({len(every)} problems)")
    print(f"{'within 1.25x (K*, cheapest 200)':34s} θ {statistics.fmean(near):.4f} cost "
          f"{statistics.fmean(ratio):.3f}x", flush=True)


def _fewest_null_theta(scenario) -> float:
    """θ of the plan with the fewest steps that do not shorten ``P`` (ties not counted):
    uniform-cost search on (such steps, length) over the agent's rover states."""
    import heapq

    from explicable.domains.rover.solver import Solver
    from explicable.domains.rover.state import initial_state

    solver = Solver(scenario.grid)
    s0 = initial_state(scenario)
    best = {s0: (0, 0)}
    heap = [(0, 0, 0, s0)]
    count = 1
    while heap:
        z, n, _, s = heapq.heappop(heap)
        if best[s] < (z, n):
            continue
        if solver.agent_cost(s) == 0:
            return (n - z) / n if n else 1.0
        p = solver.public_cost(s)
        for _, s2 in solver.successors(s):
            key = (z + (solver.public_cost(s2) >= p), n + 1)
            if s2 not in best or key < best[s2]:
                best[s2] = key
                heapq.heappush(heap, (*key, count, s2))
                count += 1
    raise ValueError("unsolvable scenario")


def _cpu(fn):
    t = time.process_time()
    out = fn()
    return out, time.process_time() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("settings", nargs="*", default=["theta=1"])
    ap.add_argument("--model", help="a rover model file (default: train one)")
    ap.add_argument("--problems", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--keep-below", type=float, default=None, metavar="T",
                    help="keep problems whose FF plan has a predicted θ below T (E3's 0.85)")
    ap.add_argument("--bound", action="store_true",
                    help="also the θ upper bound of the fewest-∅ plans")
    ap.add_argument("--ladder", action="store_true",
                    help="also the all-optimal and 1.25x oracles from K*'s plans")
    ap.add_argument("--domain", choices=("household", "warehouse", "building"),
                    help="sweep one of E7's domains instead of the rover")
    ap.add_argument("--save-model", help="save the trained model here")
    args = ap.parse_args()
    if args.domain:
        _sweep_domain(args)
        return

    from explicable.datasets.rover_human import label_plan
    from explicable.domains.rover.scenario import generate_scenario, public_goal
    from explicable.domains.rover.solver import random_optimal_plans
    from explicable.domains.rover.template import scenario_task
    from explicable.experiments.common import rover_record
    from explicable.labels.measures import beta, theta
    from explicable.search import ff
    from explicable.synthesis import ff_expd

    model = _model(args.model, args.save_model)
    rng = random.Random(args.seed)
    scenarios = []
    while len(scenarios) < args.problems:
        sc = generate_scenario(rng, max_hidden=6, min_hidden=1)
        if args.keep_below is not None:
            names = ff.solve(scenario_task(sc)).names
            if model.predict_measures(rover_record(sc, names, "sweep"))[0] >= args.keep_below:
                continue
        scenarios.append(sc)
    tasks = [scenario_task(sc) for sc in scenarios]

    def measure(plans: list[list[str]]) -> tuple[float, float]:
        labels = [label_plan(sc, p) for sc, p in zip(scenarios, plans, strict=True)]
        return (statistics.fmean(theta(x) for x in labels),
                statistics.fmean(beta(x) for x in labels))

    oracle_t, oracle_b = [], []
    for sc in scenarios:
        labels = [label_plan(sc, p) for p in random_optimal_plans(sc, 20, random.Random(1))]
        oracle_t.append(max(theta(x) for x in labels))
        oracle_b.append(max(beta(x) for x in labels))
    optimal = [len(random_optimal_plans(sc, 1, random.Random(1))[0]) for sc in scenarios]
    if args.ladder:
        _ladder(scenarios, label_plan, theta)
    runs = [_cpu(lambda t=t: ff.solve(t)) for t in tasks]
    ff_time = statistics.fmean(t for _, t in runs)
    th, be = measure([r.names for r, _ in runs])
    print(f"{'oracle':34s} θ {statistics.fmean(oracle_t):.3f} β {statistics.fmean(oracle_b):.3f}")
    if args.bound:
        bound = statistics.fmean(_fewest_null_theta(sc) for sc in scenarios)
        print(f"{'fewest-∅ bound (rule 1 only)':34s} θ {bound:.3f}")
    print(f"{'FF':34s} θ {th:.3f} β {be:.3f} len "
          f"{statistics.fmean(len(r.plan) for r, _ in runs):5.1f} time {ff_time * 1e3:6.1f} ms")
    for setting in args.settings:
        kw, opts = _parse(setting)
        weights = ff_expd.parse_weights(opts)
        runs = [_cpu(partial(ff_expd.solve, task, model, public_goal(sc), weights, **kw))
                for sc, task in zip(scenarios, tasks, strict=True)]
        th, be = measure([r.names for r, _ in runs])
        t = statistics.fmean(t for _, t in runs)
        ratio = statistics.fmean(len(r.plan) / n for (r, _), n in zip(runs, optimal,
                                                                       strict=True))
        print(f"{setting:34s} θ {th:.4f} β {be:.4f} len "
              f"{statistics.fmean(len(r.plan) for r, _ in runs):5.1f} cost {ratio:.3f}x "
              f"time {t * 1e3:6.1f} ms ({t / ff_time:4.1f}x FF)", flush=True)


if __name__ == "__main__":
    main()
