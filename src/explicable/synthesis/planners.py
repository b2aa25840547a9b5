"""The planners of ``explicable plan --planner NAME``, by name.

A :class:`Planner` turns a :class:`PlanRequest` (the grounded task, the PDDL texts, the
limits and the command's planner options) into a :class:`PlanOutcome`. Adding a planner is
one :func:`register` call; ``explicable plan`` offers every registered name.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from explicable.console import busy
from explicable.errors import InputError
from explicable.heuristics.relaxed import prepare
from explicable.model.task import Task
from explicable.search import astar, fast_downward, ff
from explicable.search.common import SearchResult

#: Fast Downward's exit codes that are answers, not failures (an incomplete search, time or
#: memory)
_FD_ANSWERS = (fast_downward.INCOMPLETE_CODE, *fast_downward.LIMIT_CODES)


@dataclass(frozen=True)
class PlanRequest:
    """What a planner gets: ``task`` grounded from ``domain_text``/``problem_text``, the
    limits, and ``options`` (the planner's own
    settings, e.g. FF-EXPD's ``model``, ``weights``, ``public_goal``; Fast Downward's
    ``search``)."""

    task: Task
    domain_text: str
    problem_text: str
    time_limit: float | None = None
    node_limit: int | None = None
    options: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class PlanOutcome:
    """A planner's answer: the plan (None when there is none), its cost, the expanded
    nodes, the time, whether the task is solvable (False proven, None unknown) and
    ``info`` (the planner's settings, for ``--json``)."""

    plan: list[str] | None
    cost: int | None
    expanded: int | None
    time_s: float
    solvable: bool | None
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Planner:
    """A named planner: ``solve(request)``; ``needs_model``: it needs ``options["model"]``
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


def _outcome(result: SearchResult, info: dict[str, Any] | None = None) -> PlanOutcome:
    plan = result.names if result.plan is not None else None
    return PlanOutcome(plan, result.cost, result.expanded, result.time_s, result.solvable,
                       info or {})


def _ff(req: PlanRequest) -> PlanOutcome:
    prepare(req.task)  # numba's start-up (large tasks) before the search's clock starts
    # phases by path cost (as Fast Downward's EHC): on tasks with action costs the
    # cheapest improvement first (transport-sat08: cheaper plans, fewer evaluations)
    start = time.process_time()
    result = ff.solve(req.task, time_limit=req.time_limit, node_limit=req.node_limit,
                      unit_fallback=True, phase_order="cost")
    # the search's CPU time too: what Fast Downward reports as its search time
    return _outcome(result, {"cpu_s": round(time.process_time() - start, 6)})


def _astar(req: PlanRequest) -> PlanOutcome:
    return _outcome(astar.solve(req.task, time_limit=req.time_limit,
                                node_limit=req.node_limit))


#: the FF-EXPD settings reported with its plan (``--json``)
EXPD_INFO = ("h_cost", "suffix", "lookahead", "policies", "fallback_lookahead", "weights",
             "chosen", "alternatives", "improved", "beam", "optimal")
#: and with the obfuscating objective, its guard
OBFUSCATE_INFO = ("objective", "length_bound", "ff_length", "guard")


def _ff_expd(req: PlanRequest) -> PlanOutcome:
    # lazy: the learned model brings CRFsuite, joblib and NumPy, which the other planners
    # (and ``explicable plan``'s start-up) do not need
    from explicable.crf.estimator import LabelModel
    from explicable.synthesis import beam, ff_expd, improve, optimal

    o = req.options
    model = LabelModel.load(o["model"])
    public: Sequence[str] | None = o.get("public_goal")
    # E3's final choice: a second search with every applicable action a candidate
    detour = ({**ff_expd.parse_weights(o.get("weights")), "detours": 1.0},) \
        if o.get("detours") else ()
    result = ff_expd.solve(req.task, model, public, o.get("weights"),
                           time_limit=req.time_limit, node_limit=req.node_limit,
                           h_cost=o.get("h_cost", "split"), suffix=o.get("suffix", "rollout"),
                           lookahead=o.get("lookahead", True), policies=o.get("policies", 1),
                           fallback_lookahead=o.get("fallback_lookahead", False),
                           objective=o.get("objective") or "explicable",
                           length_ratio=o.get("length_bound") or ff_expd.LENGTH_RATIO,
                           alternatives=detour,
                           improve_rounds=improve.ROUNDS if o.get("improve") else 0,
                           beam_width=beam.WIDTH if o.get("beam") else 0,
                           optimal_plans=optimal.CAP if o.get("optimal") else 0,
                           optimal_slack=optimal.SLACK)
    return _outcome(result, {k: result.info[k] for k in (*EXPD_INFO, *OBFUSCATE_INFO)
                             if k in result.info})


#: ``opt``'s time limit when the request gives none (seconds): an optimal search can run
#: for hours on a mid-size task
OPT_TIME_LIMIT = 300.0


def _opt(req: PlanRequest) -> PlanOutcome:
    limit = OPT_TIME_LIMIT if req.time_limit is None else req.time_limit
    with busy("opt: Fast Downward's optimal search"):
        res = fast_downward.solve(req.domain_text, req.problem_text,
                                  search=req.options.get("search"), time_limit=limit)
    info: dict[str, Any] = {"time_limit": limit}
    if res.plan is None and res.solvable is None:
        info["stopped"] = (f"the time limit of {limit:g} s" + (" (opt's default; give "
                           "--time-limit S for longer)" if req.time_limit is None else ""))
    if res.plan is None and res.solvable is None and res.exit_code not in _FD_ANSWERS:
        if req.options.get("search"):
            raise InputError(f"Fast Downward failed (exit code {res.exit_code}); check --search")
        # no --search of the user's to blame: Fast Downward refused the task itself
        raise InputError(f"Fast Downward failed (exit code {res.exit_code}) on the task, e.g. "
                         "an action cost too large for it")
    return PlanOutcome(res.plan, res.cost, res.expanded, res.time_s, res.solvable, info)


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
