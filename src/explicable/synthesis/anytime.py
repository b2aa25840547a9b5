"""FF-EXPD as an anytime planner (``explicable plan --planner ff-expd``): a plan on time,
every time, and never one the model cannot vouch for.

1. **FF first.** FF plans (as ``--planner ff``, within :data:`FF_SHARE` of the time
   limit); its plan, without loops or removable actions
   (:func:`explicable.synthesis.guards.tidy`), is the answer until a better one comes.
   When FF finds none, FF-EXPD searches alone within what is left of the time, and its
   plan is only tidied (there is no plan to compare it with).
2. **The model's trust.** A model trained on another domain is refused
   (:meth:`~explicable.crf.estimator.LabelModel.check_domain`). A model whose
   cross-validated accuracy is below :attr:`ExpdSettings.min_accuracy`, or that never saw
   most of the features of FF's plan (:func:`explicable.synthesis.guards.unsure`), is not
   trusted: FF's plan is returned, with a warning.
3. **FF-EXPD's search**, then the further stages asked for (detours, beam, optimal plans,
   improvement): its first plan as soon as the first search ends, the final choice at the
   end. With a time limit the search runs in a forked child process that is stopped at
   the deadline, whatever it is doing (building exact tables, labelling optimal plans):
   the last plan it sent stands.
4. **Guards** on every plan from FF-EXPD: loops and removable actions cut; a plan costlier
   than :attr:`ExpdSettings.cost_bound` × FF's plan's cost, or whose predicted measure
   (θ̂; β̂ for β-only weights) is below FF's plan's, is not returned: FF's plan is. (The
   obfuscating objective has its own guard, a length bound, and no other.)

The report (:class:`~explicable.synthesis.settings.ExpdReport`) says which stage produced
the plan, why the call stopped, which stages ran and which could not (a rollout completion
without exact tables, for instance: each such note is also a warning).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from explicable.crf.estimator import LabelModel
from explicable.errors import InputError
from explicable.features import featurizer_for
from explicable.heuristics.relaxed import prepare
from explicable.model.simulate import trajectory
from explicable.model.task import Operator, Task
from explicable.search import ff
from explicable.search.common import SearchResult
from explicable.synthesis import ff_expd, guards
from explicable.synthesis.settings import ExpdReport, ExpdSettings, StageReport

#: the share of the time limit FF gets (FF-EXPD's search, which does not need FF's plan,
#: gets the rest when FF has none by then)
FF_SHARE = 0.5
#: of the time left after FF, the share the search's own limits get (the child is stopped
#: at :data:`HARD_SHARE` of the whole limit in any case)
SEARCH_SHARE = 0.85
#: the share of the time limit at which a search still running is stopped
HARD_SHARE = 0.9


@dataclass
class _Update:
    """One message of the search to the caller (through a pipe from the child)."""

    kind: str                       # "plan", "note", "done", "error"
    stage: str = ""
    plan: list[int] | None = None   # operator indices
    predicted: tuple[float, float] | None = None
    report: ExpdReport | None = None
    notes: list[StageReport] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    guard: str = ""
    error: str = ""
    input_error: bool = False
    expanded: int = 0


def plan(task: Task, model: LabelModel, settings: ExpdSettings,
         time_limit: float | None = None, node_limit: int | None = None,
         model_name: str | None = None, isolate: bool | None = None) -> ff_expd.ExpdResult:
    """Plan for ``task`` with anytime FF-EXPD (module docstring) within ``time_limit``
    seconds (of this call) and ``node_limit`` expansions per search; ``isolate``: run the
    search in a child process stopped at the deadline (default: with a time limit, where
    the system can fork). The result's ``report`` says which stage produced the plan."""
    start = time.perf_counter()
    deadline = None if time_limit is None else start + time_limit
    model.check_domain({op.schema for op in task.operators}, model_name)
    goal = task.goal if settings.public_goal is None \
        else task.goal_from_atoms(list(settings.public_goal))
    prepare(task)  # numba's start-up (large tasks): not in FF's share of the time
    left = None if deadline is None else max(0.0, deadline - time.perf_counter())
    base = ff.solve(task, time_limit=None if left is None else FF_SHARE * left,
                    node_limit=node_limit, unit_fallback=True, phase_order="cost")
    stages = [StageReport("ff", True, f"a plan of cost {base.cost}" if base.plan is not None
                          else "no plan" if base.solvable is False or time_limit is None
                          else "no plan within its share of the time limit")]
    ff_plan = None if base.plan is None else guards.tidy(task, base.plan)
    if base.plan is None and base.solvable is False:
        return _result(task, None, base, settings, stages, "ff", "no plan", start)
    left = None if deadline is None else deadline - time.perf_counter()
    if isolate is None:
        isolate = time_limit is not None and hasattr(os, "fork")
    run = _Search(task, model, settings, goal, ff_plan, node_limit)
    budget = None if left is None else max(0.0, left * SEARCH_SHARE)
    if isolate and deadline is not None:
        updates, killed = _in_child(run, budget, start + HARD_SHARE * (deadline - start))
    else:
        updates, killed = [], False
        run.execute(budget, updates.append)
    return _assemble(task, base, ff_plan, settings, stages, updates, killed, start,
                     deadline)


class _Search:
    """The trust checks, FF-EXPD's search and the guards, reporting through ``emit``."""

    def __init__(self, task: Task, model: LabelModel, settings: ExpdSettings, goal: int,
                 ff_plan: list[Operator] | None, node_limit: int | None):
        self.task, self.model, self.settings, self.goal = task, model, settings, goal
        self.ff_plan, self.node_limit = ff_plan, node_limit
        self.by = 1 if settings.weights["beta"] and not settings.weights["theta"] else 0
        self.ff_predicted: tuple[float, float] | None = None

    def measures(self, plan: Sequence[Operator]) -> tuple[float, float]:
        """``(θ̂, β̂)`` of a whole plan."""
        fz = featurizer_for(self.task, self.goal, self.model.features_)
        items = fz.items(list(plan), trajectory(self.task, plan))
        return self.model.decoder_.start(items[0]).finish(items[1:])

    def execute(self, budget: float | None, emit: Callable[[_Update], None]) -> None:
        s, task = self.settings, self.task
        if self.ff_plan is not None:
            fz = featurizer_for(task, self.goal, self.model.features_)
            items = fz.items(list(self.ff_plan), trajectory(task, self.ff_plan))
            self.ff_predicted = self.model.decoder_.start(items[0]).finish(items[1:])
            emit(_Update("plan", "ff", [op.index for op in self.ff_plan], self.ff_predicted))
            if s.guards and not s.obfuscating:
                why, _ = guards.unsure(self.model, task, items, s.min_accuracy)
                if why is not None:
                    emit(_Update("done", "ff", guard=why, warnings=[f"{why}: FF's plan"],
                                 notes=[StageReport("search", False, why)]))
                    return
        if self.model.cv_accuracy_ is None:
            emit(_Update("note", warnings=["the model file stores no cross-validated "
                                           "accuracy: how sure it is cannot be told"]))

        def first(stage: str, found: Sequence[Operator], ev: Any) -> None:
            self._offer(stage, list(found), None, emit)

        res = ff_expd.solve(task, self.model, self.goal, s.weights, time_limit=budget,
                            node_limit=self.node_limit, on_plan=first,
                            **{k: v for k, v in s.search_options().items()})
        rep = res.report
        assert rep is not None
        notes = _stage_notes(s, rep)
        stopped = "done" if res.plan is not None else (
            "no plan" if res.solvable is False else "limit")
        emit(_Update("note", report=rep, notes=notes, stage=stopped, expanded=res.expanded,
                     warnings=[f"{n.name}: {n.note}" for n in notes if not n.ran]))
        if res.plan is not None:
            self._offer(rep.stage, list(res.plan), rep, emit)
        emit(_Update("done", stage=stopped))

    def _offer(self, stage: str, found: list[Operator], rep: ExpdReport | None,
               emit: Callable[[_Update], None]) -> None:
        """Guard a plan of FF-EXPD's and send it (or say why not)."""
        s, task = self.settings, self.task
        if not s.guards or s.obfuscating or self.ff_plan is None:
            if s.guards and not s.obfuscating:  # no FF plan to compare with: tidy only
                cleaned = guards.tidy(task, found)
                stage += "+tidy" if len(cleaned) < len(found) else ""
                found = cleaned
            emit(_Update("plan", stage, [op.index for op in found], self.measures(found)
                         if found else None, report=rep))
            return
        cleaned = guards.tidy(task, found)
        if len(cleaned) < len(found):
            stage += "+tidy"
        pred = self.measures(cleaned) if cleaned else (0.0, 0.0)
        ff_cost = task.plan_cost(self.ff_plan)
        cost = task.plan_cost(cleaned)
        guard = ""
        if cost > s.cost_bound * ff_cost + 1e-9:
            guard = (f"{stage}'s plan costs {cost:g}, more than {s.cost_bound:g} x FF's "
                     f"{ff_cost:g}")
        elif self.ff_predicted is not None and pred[self.by] < self.ff_predicted[self.by]:
            m = "beta" if self.by else "theta"
            guard = (f"{stage}'s plan's predicted {m} {pred[self.by]:.3f} is below FF's plan's "
                     f"{self.ff_predicted[self.by]:.3f}")
        if guard:
            emit(_Update("note", guard=guard, report=rep))
            return
        emit(_Update("plan", stage, [op.index for op in cleaned], pred, report=rep))


def _stage_notes(s: ExpdSettings, rep: ExpdReport) -> list[StageReport]:
    """Each stage asked for: whether it ran as asked, and why not."""
    no_tables = ("needs the exact distance tables of the public goal and of each private "
                 "goal fact, which this task does not have (too large, or no transport "
                 "variable to compress them)")
    out = [StageReport("search", True, f"h_cost {rep.h_cost}, suffix {rep.suffix}")]
    if s.suffix == "rollout" and rep.suffix != "rollout":
        out.append(StageReport("rollout", False, f"the rollout completion {no_tables}: "
                               "the relaxed completion instead"))
    if s.h_cost == "split" and rep.h_cost != "split" and s.suffix == "relaxed":
        out.append(StageReport("split", False, "the split cost-to-go needs unit action "
                               "costs and the public goal's exact table: h_FF instead"))
    if s.lookahead and not rep.lookahead:
        out.append(StageReport("lookahead", False, "needs the rollout completion"))
    if s.policies == 2 and rep.policies != 2:
        out.append(StageReport("policies", False, "a second rollout policy needs the "
                               "rollout completion: one policy"))
    if s.fallback_lookahead and not rep.fallback_lookahead:
        out.append(StageReport("fallback_lookahead", False, "needs the lookahead"))
    if s.detours:
        ran = rep.alternatives is not None
        out.append(StageReport("detours", ran, "" if ran else "no time left"))
    for name, asked in (("beam", s.beam), ("optimal", s.optimal), ("improve", s.improve)):
        if not asked:
            continue
        if rep.suffix != "rollout":
            out.append(StageReport(name, False, "needs the rollout completion"))
        elif name == "optimal":
            out.append(StageReport(name, rep.optimal is not None, "" if rep.optimal is not None
                                   else "no graph of the near-optimal plans (A* over the "
                                   "exact tables gave up or ran out of time)"))
        elif name == "beam":
            out.append(StageReport(name, rep.beam is not None))
        else:
            out.append(StageReport(name, rep.improved is not None))
    return out


def _in_child(run: _Search, budget: float | None, hard: float
              ) -> tuple[list[_Update], bool]:
    """Run ``run`` in a forked child until it ends or until ``hard`` (a
    :func:`time.perf_counter` value); its updates, and whether it was stopped."""
    rfd, wfd = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: never returns into the caller's code
        code = 0
        try:
            os.close(rfd)
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
            out = os.fdopen(wfd, "wb")

            def emit(u: _Update) -> None:
                data = pickle.dumps(u)
                out.write(len(data).to_bytes(8, "big") + data)
                out.flush()
            try:
                run.execute(budget, emit)
            except InputError as exc:
                emit(_Update("error", error=exc.message, input_error=True))
            except Exception as exc:  # noqa: BLE001  (reported to the parent, re-raised there)
                emit(_Update("error", error=f"{type(exc).__name__}: {exc}"))
            out.close()
        except BaseException:  # noqa: BLE001
            code = 1
        finally:
            os._exit(code)
    os.close(wfd)
    updates: list[_Update] = []
    buf = b""
    killed = False
    try:
        while True:
            wait = hard - time.perf_counter()
            if wait <= 0:
                killed = True
                break
            ready, _, _ = select.select([rfd], [], [], wait)
            if not ready:
                continue
            chunk = os.read(rfd, 1 << 20)
            if not chunk:
                break
            buf += chunk
            while len(buf) >= 8:
                n = int.from_bytes(buf[:8], "big")
                if len(buf) < 8 + n:
                    break
                updates.append(pickle.loads(buf[8:8 + n]))
                buf = buf[8 + n:]
    finally:
        os.close(rfd)
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
    return updates, killed


def _assemble(task: Task, base: SearchResult, ff_plan: list[Operator] | None,
              settings: ExpdSettings, stages: list[StageReport], updates: list[_Update],
              killed: bool, start: float, deadline: float | None) -> ff_expd.ExpdResult:
    """The answer from the search's updates: the last plan sent, FF's when none."""
    for u in updates:
        if u.kind == "error":
            raise InputError(u.error) if u.input_error else RuntimeError(u.error)
    best: _Update | None = None
    report: ExpdReport | None = None
    warnings: list[str] = []
    guard = ""
    stopped = "time limit" if killed else "done"
    ff_predicted = None
    expanded = base.expanded
    for u in updates:
        expanded += u.expanded
        warnings += u.warnings
        stages += u.notes
        if u.report is not None:
            report = u.report
        if u.guard:
            guard = u.guard
            stages.append(StageReport("guard", True, u.guard))
        if u.kind == "plan":
            if u.stage == "ff":
                ff_predicted = u.predicted
            best = u
        if u.kind == "done" and u.stage == "limit":
            stopped = "node limit" if (deadline is None or time.perf_counter() < deadline)\
                else "time limit"
        if u.kind == "done" and u.stage == "no plan":
            stopped = "no plan"
    if killed:
        stages.append(StageReport("search", False, "stopped at the time limit"))
    chosen_stage = "ff" if best is None else best.stage
    if chosen_stage != "ff":
        guard = ""
    elif guard and not any(guard in w for w in warnings):
        warnings.append(f"{guard}: FF's plan instead")
    if best is None or best.plan is None:
        plan_ops = ff_plan
        predicted = ff_predicted
        chosen_stage = "ff"
    else:
        plan_ops = [task.operators[i] for i in best.plan]
        predicted = best.predicted
    if report is None:
        report = ExpdReport(weights=dict(settings.weights), h_cost=settings.h_cost,
                            suffix=settings.suffix, lookahead=settings.lookahead,
                            policies=settings.policies,
                            fallback_lookahead=settings.fallback_lookahead,
                            objective="obfuscate" if settings.obfuscating else "explicable")
    if plan_ops is None and stopped == "done":
        stopped = "no plan"
    report = report.with_(
        settings=settings, stage=chosen_stage, stopped=stopped, stages=tuple(stages),
        warnings=tuple(dict.fromkeys(warnings)), predicted=predicted,
        ff_predicted=ff_predicted, guard=guard,
        ff_cost=None if ff_plan is None else task.plan_cost(ff_plan),
        ff_length=None if ff_plan is None else len(ff_plan))
    elapsed = time.perf_counter() - start
    if plan_ops is None:
        return ff_expd.ExpdResult(None, None, expanded, base.evaluated, elapsed,
                                  base.solvable if stopped == "no plan" else None,
                                  "ff-expd", dict(base.info), report)
    return ff_expd.ExpdResult(plan_ops, task.plan_cost(plan_ops), expanded,
                              base.evaluated, elapsed, True, "ff-expd", dict(base.info),
                              report)


def _result(task: Task, plan_ops: list[Operator] | None, base: SearchResult,
            settings: ExpdSettings, stages: list[StageReport], stage: str, stopped: str,
            start: float) -> ff_expd.ExpdResult:
    return _assemble(task, base, plan_ops, settings, stages, [], False, start, None) \
        if plan_ops is not None else ff_expd.ExpdResult(
            None, None, base.expanded, base.evaluated, time.perf_counter() - start,
            base.solvable, "ff-expd", dict(base.info), ExpdReport(
                weights=dict(settings.weights), h_cost=settings.h_cost,
                suffix=settings.suffix, lookahead=settings.lookahead,
                policies=settings.policies, fallback_lookahead=settings.fallback_lookahead,
                settings=settings, stage=stage, stopped=stopped, stages=tuple(stages)))
