"""The planners of ``explicable plan --planner NAME``, by name.

A :class:`Planner` turns a :class:`PlanRequest` (the grounded task, the PDDL texts, the
limits and the command's planner options) into a :class:`PlanOutcome`. Adding a planner is
one :func:`register` call; ``explicable plan`` offers every registered name.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

from explicable.console import busy
from explicable.errors import InputError
from explicable.heuristics.relaxed import prepare
from explicable.model.task import Task
from explicable.search import astar, fast_downward, ff
from explicable.search.common import SearchResult
from explicable.synthesis.settings import ExpdSettings

#: Fast Downward's exit codes that are answers, not failures (an incomplete search, time or
#: memory)
_FD_ANSWERS = (fast_downward.INCOMPLETE_CODE, *fast_downward.LIMIT_CODES)


@dataclass(frozen=True)
class BalanceSettings:
    """The balanced planner's settings: the human's view of the domain (a file; required),
    of the problem (None: the agent's problem) and the cost of telling the human one fact
    (required)."""

    human_domain: str | None = None
    human_problem: str | None = None
    explanation_cost: float | None = None


@dataclass(frozen=True)
class PlanOptions:
    """A planner's own settings: ``model`` (the labelling model file FF-EXPD needs),
    ``expd`` (FF-EXPD's :class:`~explicable.synthesis.settings.ExpdSettings`), ``search``
    (Fast Downward's search configuration for ``opt``) and ``balance`` (the balanced
    planner's)."""

    model: str | None = None
    expd: ExpdSettings = field(default_factory=ExpdSettings)
    search: str | None = None
    balance: BalanceSettings = field(default_factory=BalanceSettings)


@dataclass(frozen=True)
class PlanRequest:
    """What a planner gets: ``task`` grounded from ``domain_text``/``problem_text``, the
    limits (seconds, expansions), the planners' ``options`` and ``started``: the
    :func:`time.perf_counter` value the time limit counts from (None: when the planner
    starts; ``explicable plan`` counts its grounding too)."""

    task: Task
    domain_text: str
    problem_text: str
    time_limit: float | None = None
    node_limit: int | None = None
    options: PlanOptions = field(default_factory=PlanOptions)
    started: float | None = None


class PlannerReport(Protocol):
    """What a planner says besides its plan (FF-EXPD's
    :class:`~explicable.synthesis.settings.ExpdReport`, the balanced planner's choice)."""

    @property
    def warnings(self) -> tuple[str, ...]:
        """What the user should be told (``explicable plan`` prints each on stderr)."""
        ...

    def to_json(self) -> dict[str, Any]:
        """The keys ``plan --json`` adds."""
        ...

    def comments(self) -> list[str]:
        """Lines ``explicable plan`` prints after the plan, as plan comments."""
        ...


@dataclass(frozen=True)
class PlanOutcome:
    """A planner's answer: the plan (None when there is none), its cost, the expanded
    nodes, the time, whether the task is solvable (False proven, None unknown), the
    search's CPU time where measured, and ``report`` (the planner's own, for ``--json``,
    warnings and comments; None for the plain planners)."""

    plan: list[str] | None
    cost: int | None
    expanded: int | None
    time_s: float
    solvable: bool | None
    cpu_s: float | None = None
    report: PlannerReport | None = None

    def to_json(self) -> dict[str, Any]:
        """The outcome's keys of ``plan --json`` besides the planner's name and plan."""
        out: dict[str, Any] = {"cost": self.cost, "expanded": self.expanded,
                               "time_s": round(self.time_s, 6)}
        if self.cpu_s is not None:
            out["cpu_s"] = round(self.cpu_s, 6)
        if self.report is not None:
            out.update(self.report.to_json())
        return out


@dataclass(frozen=True)
class Planner:
    """A named planner: ``solve(request)``; ``needs_model``: it needs ``options.model``
    (a model file)."""

    name: str
    help: str
    solve: Callable[[PlanRequest], PlanOutcome]
    needs_model: bool = False


PLANNERS: dict[str, Planner] = {}


def register(planner: Planner) -> Planner:
    """Make ``planner`` available by its name (a second one of a name replaces the first)."""
    PLANNERS[planner.name] = planner
    return planner


def get(name: str) -> Planner:
    """The planner called ``name``; :class:`InputError` naming the choices otherwise."""
    try:
        return PLANNERS[name]
    except KeyError:
        raise InputError(f"unknown planner {name!r}; choose from "
                         f"{', '.join(PLANNERS)}") from None


def _outcome(result: SearchResult, cpu_s: float | None = None) -> PlanOutcome:
    plan = result.names if result.plan is not None else None
    return PlanOutcome(plan, result.cost, result.expanded, result.time_s, result.solvable,
                       cpu_s)


def _ff(req: PlanRequest) -> PlanOutcome:
    prepare(req.task)  # numba's start-up (large tasks) before the search's clock starts
    # phases by path cost (as Fast Downward's EHC): on tasks with action costs the
    # cheapest improvement first (transport-sat08: cheaper plans, fewer evaluations)
    start = time.process_time()
    result = ff.solve(req.task, time_limit=req.time_limit, node_limit=req.node_limit,
                      unit_fallback=True, phase_order="cost")
    # the search's CPU time too: what Fast Downward reports as its search time
    return _outcome(result, time.process_time() - start)


def _astar(req: PlanRequest) -> PlanOutcome:
    return _outcome(astar.solve(req.task, time_limit=req.time_limit,
                                node_limit=req.node_limit))


def _ff_expd(req: PlanRequest) -> PlanOutcome:
    # lazy: the learned model brings CRFsuite, joblib and NumPy, which the other planners
    # (and ``explicable plan``'s start-up) do not need
    from explicable.crf.estimator import LabelModel
    from explicable.synthesis import anytime

    if not req.options.model:
        raise InputError("--planner ff-expd needs --model MODEL")
    model = LabelModel.load(req.options.model)
    limit = req.time_limit
    if limit is not None and req.started is not None:
        limit = max(0.01 * limit, limit - (time.perf_counter() - req.started))
    result = anytime.plan(req.task, model, req.options.expd, time_limit=limit,
                          node_limit=req.node_limit, model_name=req.options.model)
    out = _outcome(result)
    return replace(out, report=result.report)


@dataclass(frozen=True)
class OptReport:
    """``opt``'s report: the time limit it searched under and, when it found no plan
    without proving the task unsolvable, what stopped it."""

    time_limit: float
    stopped: str | None = None
    warnings: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"time_limit": self.time_limit}
        if self.stopped is not None:
            out["stopped"] = self.stopped
        return out

    def comments(self) -> list[str]:
        return []


#: ``opt``'s time limit when the request gives none (seconds): an optimal search can run
#: for hours on a mid-size task
OPT_TIME_LIMIT = 300.0


def _opt(req: PlanRequest) -> PlanOutcome:
    limit = OPT_TIME_LIMIT if req.time_limit is None else req.time_limit
    with busy("opt: Fast Downward's optimal search"):
        res = fast_downward.solve(req.domain_text, req.problem_text,
                                  search=req.options.search, time_limit=limit)
    stopped = None
    if res.plan is None and res.solvable is None:
        stopped = (f"the time limit of {limit:g} s" + (" (opt's default; give "
                   "--time-limit S for longer)" if req.time_limit is None else ""))
    if res.plan is None and res.solvable is None and res.exit_code not in _FD_ANSWERS:
        if req.options.search:
            raise InputError(f"Fast Downward failed (exit code {res.exit_code}); check --search")
        # no --search of the user's to blame: Fast Downward refused the task itself
        raise InputError(f"Fast Downward failed (exit code {res.exit_code}) on the task, e.g. "
                         "an action cost too large for it")
    return PlanOutcome(res.plan, res.cost, res.expanded, res.time_s, res.solvable,
                       report=OptReport(limit, stopped))


def _lama(req: PlanRequest) -> PlanOutcome:
    res = fast_downward.solve(req.domain_text, req.problem_text,
                              search=fast_downward.LAMA_FIRST, time_limit=req.time_limit)
    if res.plan is None and res.solvable is None and res.exit_code not in _FD_ANSWERS:
        raise InputError(f"Fast Downward failed (exit code {res.exit_code})")
    return PlanOutcome(res.plan, res.cost, res.expanded, res.time_s, res.solvable)


register(Planner("ff", "FF, enforced hill-climbing with helpful actions and a greedy "
                 "best-first fallback (default)", _ff))
register(Planner("ff-expd", "FF-EXPD, FF with the learned explicability in its heuristic "
                 "(needs --model)", _ff_expd, needs_model=True))
register(Planner("opt", "Fast Downward's A* with an admissible heuristic (--search)", _opt))
register(Planner("astar", "in-process A* with h^max", _astar))
register(Planner("lama", "Fast Downward's lama-first (LAMA's first iteration: greedy search "
                 "with landmarks and h^FF), the field's standard satisficing planner", _lama))
