"""E10, a user's own domain: the README's own-domain walk-through run on IPC domains of the
benchmark collection, judged by the human the model learned from.

    .venv/bin/python benchmarks/own_domain.py IPC_PATH [--domains blocks,gripper,...]
        [--train 6] [--test 8] [--plans 20] [--human auto|exact|bounded] [--out DIR]

``IPC_PATH`` is a copy of the Fast Downward benchmark collection (one folder a domain);
nothing of it is copied into the output. Per domain:

* **Problems.** The folder's problems in natural order; the first ``--train`` are the
  training problems, the next ``--test`` the held-out test problems.
* **The public/hidden split (the rule).** The goal atoms of the domain's problems (those
  used, training and test) are grouped by predicate. With two or more predicates, the
  predicate with the fewest goal atoms over them all (ties: the alphabetically first) is
  the hidden goal of every problem, the rest public. With one predicate, every third atom
  in each problem's goal order (the 3rd, 6th, ...) is hidden. A problem whose whole goal
  would be hidden (or of one or two atoms of the one predicate) has no hidden part. The
  human knows the public goal; the agent plans for the whole goal.
* **Tasks.** One task a public goal predicate of the domain (``on`` -> ``ON``), naming
  that predicate's public atoms of a problem (the labeller's ``PREDICATE=TASK`` parts).
* **The human (labels and judge).** The model-based human of spec 3.4 with the domain as
  its model (unit costs): exact optimal distances, or, where they are out of reach, the
  bounded observer (h^FF in the human's model). ``--human auto`` (the default) tries the
  exact human on FF's plan of the largest test problem within ``--probe-s`` seconds and
  takes the bounded one for the whole domain when it does not finish; the report names
  the human of each domain. The same human labels the training plans and judges every
  test plan.
* **Training.** K*'s ``--plans`` cheapest plans of each training problem (for the whole
  goal) and FF's plan, labelled by the human; the CRF (features
  ``plan,progress,progress.tasks``, L1/L2 by 3-fold cross-validation, whose held-out
  label accuracy is reported as the model's confidence).
* **Test.** On each held-out problem: FF; FF-EXPD with one search (the θ-only weights);
  FF-EXPD with E3's setting (``--weights theta=4,beta=0 --policies 2 --detours --improve
  --optimal``); top-k + EXPD-SELECT (K*'s plans within 1.25x the optimal cost, at most
  ``--kstar-plans``, without a removable action, the one of highest θ̂). Where FF-EXPD
  finds no plan within its limits, FF's plan stands in (counted). Each plan is judged:
  θ, β, cost in the agent's model, length, planning time.

Reported per domain: means, paired two-sided t-tests (scipy) of each planner against FF,
the problems where FF-EXPD's θ is more than 0.05 below FF's, and the domains or problems
that could not be run, with the reason. The targets (issue): FF-EXPD's judged θ above FF's
with p < 0.01 pooled over the held-out problems of each domain whose cross-validation
accuracy is at least 0.9, and on no problem more than 0.05 below FF's.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import signal
import sys
import time
import traceback
from collections import OrderedDict
from collections.abc import Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from explicable import api
from explicable.datasets.labeller import ModelBasedLabeller
from explicable.errors import InputError, NoPlanError
from explicable.experiments.common import fresh_problem, needed_plans
from explicable.experiments.e1 import train_model
from explicable.experiments.stats import mean, paired_t
from explicable.fileio import atomic_write_text
from explicable.labels.measures import beta, theta
from explicable.labels.records import Record
from explicable.model.task import normalize_atom
from explicable.search import ff
from explicable.synthesis.select import expd_select
from ipc import problem_files

DEFAULT_DOMAINS = ("blocks", "gripper", "logistics00", "miconic", "satellite", "driverlog",
                   "rovers", "zenotravel", "depot", "elevators-sat08-strips")
FEATURES = "plan,progress,progress.tasks"
PLANNERS = ("ff", "single", "e3", "topk")
NAMES = {"ff": "FF", "single": "FF-EXPD (one search)", "e3": "FF-EXPD (E3's setting)",
         "topk": "top-k + EXPD-SELECT"}


class Budget(Exception):
    """A step ran past its time budget."""


@contextmanager
def budget(seconds: float | None):
    """Raise :class:`Budget` in the block after ``seconds`` (SIGALRM; None: no limit)."""
    if not seconds:
        yield
        return

    def _raise(signum, frame):
        raise Budget(f"over {seconds:g} s")

    old = signal.signal(signal.SIGALRM, _raise)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def predicate(atom: str) -> str:
    return atom.strip("()").split()[0]


def hidden_predicate(goals: Sequence[Sequence[str]]) -> str | None:
    """The domain's hidden goal predicate: of the predicates in the goals of the problems
    used, the one with the fewest goal atoms over them all (ties: the alphabetically
    first); None when every goal has one predicate, the same."""
    counts: dict[str, int] = {}
    for goal in goals:
        for a in goal:
            counts[predicate(a)] = counts.get(predicate(a), 0) + 1
    if len(counts) < 2:
        return None
    return min(counts, key=lambda p: (counts[p], p))


def split_goal(goal: Sequence[str], hide: str | None = None) -> tuple[list[str], list[str]]:
    """``(public, hidden)`` by the module's rule: the atoms of the domain's hidden
    predicate ``hide``, or with None every third atom; nothing hidden where that would
    leave no public goal."""
    if hide is not None:
        hidden = [a for a in goal if predicate(a) == hide]
    else:
        hidden = [a for i, a in enumerate(goal) if i % 3 == 2]
    if len(hidden) == len(goal):
        return list(goal), []
    return [a for a in goal if a not in hidden], hidden


def task_name(pred: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]", "_", pred).upper()


def task_specs(public: Sequence[str]) -> list[str]:
    """One ``PREDICATE=TASK`` spec per predicate of the public goal."""
    preds = list(OrderedDict.fromkeys(predicate(a) for a in public))
    return [f"{p}={task_name(p)}" for p in preds]


class Setup:
    """One problem of a domain: the agent's problem, its split, the human."""

    def __init__(self, domain: Path, prob: Path, human: str, max_states: int,
                 fd_time_limit: float):
        self.problem = api.load_problem(domain, prob)
        self.name = prob.stem
        self.goal = [normalize_atom(a) for a in self.problem.goal]
        self.split(None, [])
        self.human_kind = human
        self._human: ModelBasedLabeller | None = None
        self.max_states, self.fd_time_limit = max_states, fd_time_limit

    def split(self, hide: str | None, tasks: Sequence[str]) -> None:
        """The public/hidden split by the domain's hidden predicate, and the domain's task
        vocabulary ``tasks`` (every record of a domain has the same)."""
        self.public, self.hidden = split_goal(self.goal, hide)
        self.specs = task_specs(self.public)
        self.tasks = sorted(tasks) or sorted(s.split("=")[1] for s in self.specs)
        self.task_goals = {s.split("=")[1]: s.split("=")[0] for s in self.specs}
        self._human = None


    @property
    def human(self) -> ModelBasedLabeller:
        if self._human is None:
            p = self.problem
            self._human = ModelBasedLabeller(
                p.domain_text, p.problem_text, self.specs, goal_atoms=self.public,
                human=self.human_kind, max_states=self.max_states,
                fd_time_limit=self.fd_time_limit, domain_name=p.domain_name,
                problem_name=p.problem_name)
        return self._human

    def record(self, rid: str, plan: Sequence[str], labels: Any = None) -> Record:
        return Record(id=rid, domain=str(Path(self.problem.domain_file).resolve()),
                      plan=list(plan), tasks=list(self.tasks),
                      problem=self.problem.problem_text, public_goal=list(self.public),
                      labels=None if labels is None else list(labels),
                      extra={"task_goals": dict(self.task_goals)})

    def judge(self, plan: Sequence[str]) -> tuple[float, float]:
        labels = self.human.label(list(plan))
        return theta(labels), beta(labels)

    def cost(self, plan: Sequence[str]) -> float:
        task = self.problem.task
        return float(task.plan_cost(task.plan_operators(list(plan))))


def cv_accuracy(model: Any) -> float | None:
    """The held-out label accuracy of the chosen regularisation (3-fold)."""
    choice = model.regularization_
    if choice is None:
        return None
    return max(s for c1, c2, s in choice.scores if (c1, c2) == (choice.c1, choice.c2))


def run_domain(bench: Path, name: str, args: argparse.Namespace) -> dict[str, Any]:
    """One domain's rows (see the module); ``error`` names why it could not run."""
    t_start = time.perf_counter()
    out: dict[str, Any] = {"domain": name, "problems": [], "skipped": []}
    folder = bench / name
    if not folder.is_dir():
        return {**out, "error": f"no folder {folder}"}
    files = problem_files(folder)
    need = args.train + args.test
    if len(files) < args.train + 2:
        return {**out, "error": f"{len(files)} problems, fewer than {args.train + 2}"}
    train_files, test_files = files[:args.train], files[args.train:need]
    out["train_problems"] = [p.stem for _, p in train_files]
    out["test_problems"] = [p.stem for _, p in test_files]
    try:
        setups = [Setup(d, p, "exact", args.max_states, args.fd_time_limit)
                  for d, p in train_files + test_files]
    except (InputError, NoPlanError) as exc:
        return {**out, "error": f"grounding: {exc}"}
    hide = hidden_predicate([s.goal for s in setups])
    for s in setups:
        s.split(hide, [])
    tasks = sorted({t for s in setups for t in s.task_goals})
    for s in setups:
        s.split(hide, tasks)
    out["hidden_predicate"] = hide or "every third goal atom"
    out["tasks"] = tasks
    # which human: exact where it labels FF's plan of the largest test problem in time
    kind = args.human
    if kind == "auto":
        probe = setups[-1]
        kind = "exact"
        try:
            with budget(args.probe_s):
                plan = ff.solve(probe.problem.task, time_limit=args.probe_s).names
                probe.human.label(plan)
        except (Budget, RuntimeError) as exc:
            kind = "bounded"
            out["probe"] = f"exact human on {probe.name}: {exc}"
        except (InputError, NoPlanError) as exc:
            return {**out, "error": f"probe on {probe.name}: {exc}"}
    out["human"] = kind
    for s in setups:
        if s.human_kind != kind:
            s.human_kind, s._human = kind, None
    # training data: K*'s cheapest plans and FF's, labelled
    records: list[Record] = []
    t0 = time.perf_counter()
    for s in setups[:args.train]:
        try:
            with budget(args.problem_s):
                plans = [list(p.actions) for p in api.candidates(
                    s.problem, k=args.plans, time_limit=args.kstar_s)]
                ffp = ff.solve(s.problem.task, time_limit=args.kstar_s).names
                if ffp is not None and ffp not in plans:
                    plans.append(ffp)
                for i, p in enumerate(plans):
                    records.append(s.record(f"{name}-{s.name}-{i}", p, s.human.label(p)))
        except (Budget, RuntimeError, NoPlanError, InputError) as exc:
            out["skipped"].append({"problem": s.name, "stage": "training", "why": str(exc)})
    out["train_records"] = len(records)
    out["label_time_s"] = time.perf_counter() - t0
    if len(records) < 6:
        return {**out, "error": f"only {len(records)} labelled training plans"}
    t0 = time.perf_counter()
    try:
        model = train_model(records, FEATURES, args.seed, cv=True)
    except (InputError, ValueError) as exc:
        return {**out, "error": f"training: {exc}"}
    out["train_time_s"] = time.perf_counter() - t0
    out["cv_accuracy"] = cv_accuracy(model)
    for s in setups[args.train:]:
        try:
            with budget(args.problem_s):
                out["problems"].append(test_problem(s, model, args))
        except (Budget, RuntimeError, NoPlanError, InputError) as exc:
            out["skipped"].append({"problem": s.name, "stage": "test", "why": str(exc)})
    out["summary"] = summarize(out["problems"])
    out["time_s"] = time.perf_counter() - t_start
    return out


def test_problem(s: Setup, model: Any, args: argparse.Namespace) -> dict[str, Any]:
    """One held-out problem: every planner's plan, judged."""
    row: dict[str, Any] = {"problem": s.name, "public": len(s.public), "hidden": len(s.hidden)}
    plans: dict[str, list[str]] = {}
    fresh_problem()  # each planner meets the problem fresh (no tables of another's)
    t0 = time.perf_counter()
    res = ff.solve(s.problem.task, time_limit=args.plan_s)
    if res.plan is None:
        raise NoPlanError(f"FF found no plan for {s.name}")
    plans["ff"], row["ff_time_s"] = res.names, time.perf_counter() - t0
    for name in ("single", "e3"):
        fresh_problem()
        t0 = time.perf_counter()
        try:
            p = api.plan(s.problem, "ff-expd", model=model, settings=name,
                         public_goal=s.public, time_limit=args.plan_s)
            plans[name] = list(p.actions)
            row[f"{name}_fallback"] = False
            row[f"{name}_theta_hat"] = p.theta_hat
            # which of FF-EXPD's stages ran (a stage that cannot run is said there)
            row[f"{name}_info"] = {k: v for k, v in p.info.items()
                                   if isinstance(v, str | int | float | bool | type(None))}
        except NoPlanError:
            plans[name] = plans["ff"]
            row[f"{name}_fallback"] = True
        row[f"{name}_time_s"] = time.perf_counter() - t0
    fresh_problem()
    t0 = time.perf_counter()
    try:
        cands = api.candidates(s.problem, quality=1.25, max_plans=args.kstar_plans,
                               time_limit=args.kstar_s)
        acts = [list(c.actions) for c in cands]
        keep = needed_plans(s.problem.task, acts) or list(range(len(acts)))
        recs = [s.record(f"{s.name}-cand-{i}", acts[i]) for i in keep]
        choice = expd_select(model, recs, "theta")
        plans["topk"] = acts[keep[choice.index]]
        row["topk_candidates"], row["topk_fallback"] = len(acts), False
    except NoPlanError:
        plans["topk"], row["topk_candidates"], row["topk_fallback"] = plans["ff"], 0, True
    row["topk_time_s"] = time.perf_counter() - t0
    fresh_problem()
    for name, p in plans.items():
        row[f"{name}_theta"], row[f"{name}_beta"] = s.judge(p)
        row[f"{name}_cost"] = s.cost(p)
        row[f"{name}_steps"] = len(p)
    return row


def summarize(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Means, paired tests against FF, the worst per-problem differences."""
    out: dict[str, Any] = {"n": len(rows)}
    if not rows:
        return out
    for name in PLANNERS:
        for key in ("theta", "beta", "cost", "steps", "time_s"):
            out[f"{name}_{key}"] = mean([r[f"{name}_{key}"] for r in rows])
        if name != "ff":
            for m in ("theta", "beta"):
                out[f"p_{name}_{m}"] = paired_t([r[f"{name}_{m}"] for r in rows],
                                                [r[f"ff_{m}"] for r in rows]).p
            diffs = [r[f"{name}_theta"] - r["ff_theta"] for r in rows]
            out[f"{name}_worst"] = min(diffs)
            out[f"{name}_below"] = sum(1 for d in diffs if d < -0.05 - 1e-12)
            out[f"{name}_longer"] = sum(
                1 for r in rows if r[f"{name}_steps"] > 1.5 * r["ff_steps"]
                and r[f"{name}_theta"] <= r["ff_theta"])
            out[f"{name}_fallbacks"] = sum(1 for r in rows if r.get(f"{name}_fallback"))
    return out


def f(x: Any, d: int = 3) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    if isinstance(x, float):
        return f"{x:.{d}f}"
    return str(x)


def fp(p: float | None) -> str:
    return "–" if p is None else (f"{p:.2g}" if p >= 1e-3 else f"{p:.1e}")


def report(results: list[dict[str, Any]], args: argparse.Namespace) -> str:
    lines = ["# E10: a user's own domain, on IPC domains", "",
             f"Train on the first {args.train} problems of each domain, test on the next "
             f"{args.test}; the model-based human (labels and judge) named per domain; "
             "p values: paired two-sided t-tests against FF over the domain's test problems.",
             "",
             "| domain | human | train plans | CV accuracy | test problems | θ FF | θ FF-EXPD one search (p) "
             "| θ FF-EXPD E3 (p) | θ top-k + select (p) | β FF | β one search (p) | β E3 (p) | "
             "β top-k (p) | cost FF / one / E3 / top-k | time (s) FF / one / E3 / top-k | "
             "E3 below FF by > 0.05 | E3 fallbacks |",
             "| --- " * 17 + "|"]
    for r in results:
        if "error" in r:
            continue
        s = r["summary"]
        if not s.get("n"):
            lines.append(f"| {r['domain']} | {r['human']} | {r['train_records']} | "
                         f"{f(r['cv_accuracy'])} | 0 |" + " – |" * 12)
            continue
        lines.append(
            f"| {r['domain']} | {r['human']} | {r['train_records']} | {f(r['cv_accuracy'])} "
            f"| {s['n']} | {f(s['ff_theta'])} | {f(s['single_theta'])} ({fp(s['p_single_theta'])}) "
            f"| {f(s['e3_theta'])} ({fp(s['p_e3_theta'])}) | {f(s['topk_theta'])} "
            f"({fp(s['p_topk_theta'])}) | {f(s['ff_beta'])} | {f(s['single_beta'])} "
            f"({fp(s['p_single_beta'])}) | {f(s['e3_beta'])} ({fp(s['p_e3_beta'])}) | "
            f"{f(s['topk_beta'])} ({fp(s['p_topk_beta'])}) | {f(s['ff_cost'], 1)} / "
            f"{f(s['single_cost'], 1)} / {f(s['e3_cost'], 1)} / {f(s['topk_cost'], 1)} | "
            f"{f(s['ff_time_s'], 3)} / {f(s['single_time_s'], 3)} / {f(s['e3_time_s'], 3)} / "
            f"{f(s['topk_time_s'], 3)} | {s['e3_below']} (worst {f(s['e3_worst'])}) | "
            f"{s['e3_fallbacks']} |")
    lines += ["", "## Targets", ""]
    for r in results:
        if "error" in r or not r["summary"].get("n"):
            continue
        s, cv = r["summary"], r["cv_accuracy"]
        for name in ("single", "e3"):
            p = s[f"p_{name}_theta"]
            above = p is not None and p < 0.01 and s[f"{name}_theta"] > s["ff_theta"]
            held = "" if cv is not None and cv >= 0.9 else " (CV accuracy below 0.9: not held to it)"
            lines.append(f"* {r['domain']}, {NAMES[name]}: θ above FF with p < 0.01: "
                         f"{'met' if above else 'not met'}{held}; no problem more than 0.05 "
                         f"below FF: {'met' if s[f'{name}_below'] == 0 else 'not met'}")
    bad = [r for r in results if "error" in r]
    skipped = [(r["domain"], x) for r in results for x in r.get("skipped", [])]
    if bad or skipped:
        lines += ["", "## Not run", ""]
        lines += [f"* {r['domain']}: {r['error']}" for r in bad]
        lines += [f"* {d} {x['problem']} ({x['stage']}): {x['why']}" for d, x in skipped]
    probes = [r for r in results if r.get("probe")]
    if probes:
        lines += ["", "Bounded human where the exact one was out of reach:", ""]
        lines += [f"* {r['domain']}: {r['probe']}" for r in probes]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("bench", type=Path, help="the IPC collection's folder")
    ap.add_argument("--domains", default=",".join(DEFAULT_DOMAINS))
    ap.add_argument("--train", type=int, default=6)
    ap.add_argument("--test", type=int, default=8)
    ap.add_argument("--plans", type=int, default=20, help="K* plans a training problem")
    ap.add_argument("--kstar-plans", type=int, default=100)
    ap.add_argument("--human", choices=("auto", "exact", "bounded"), default="auto")
    ap.add_argument("--probe-s", type=float, default=30.0)
    ap.add_argument("--problem-s", type=float, default=240.0,
                    help="wall budget of one problem's work (training or test)")
    ap.add_argument("--plan-s", type=float, default=60.0, help="each planner's time limit")
    ap.add_argument("--kstar-s", type=float, default=20.0)
    ap.add_argument("--fd-time-limit", type=float, default=30.0)
    ap.add_argument("--max-states", type=int, default=200_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("own-domain-out"))
    args = ap.parse_args(argv)
    if not args.bench.is_dir():
        print(f"error: {args.bench}: no such folder", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    results = []
    for name in [d.strip() for d in args.domains.split(",") if d.strip()]:
        print(f"{name} ...", file=sys.stderr, flush=True)
        try:
            r = run_domain(args.bench, name, args)
        except Exception as exc:  # a domain that breaks the pipeline: named, not fatal
            r = {"domain": name, "error": f"{type(exc).__name__}: {exc}",
                 "traceback": traceback.format_exc(limit=3)}
        results.append(r)
        atomic_write_text(args.out / "own_domain.json", json.dumps(results, indent=1) + "\n")
        atomic_write_text(args.out / "own_domain.md", report(results, args))
        print(f"{name}: " + (r.get("error") or f"{r['summary'].get('n', 0)} test problems, "
                             f"{r.get('time_s', 0):.0f} s"), file=sys.stderr, flush=True)
    print(report(results, args))
    return 0


if __name__ == "__main__":
    sys.exit(main())
