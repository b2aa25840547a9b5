"""The toolkit's planners as unified-planning engines.

* :class:`FFPlanner` (``explicable-ff``), a ``OneshotPlanner``: FF (enforced hill-climbing
  with helpful actions, then a complete greedy best-first search).
* :class:`FFExpdPlanner` (``explicable-ff-expd``), a ``OneshotPlanner``: FF-EXPD, FF with
  a learned labelling model's explicability in its heuristic; parameters ``model`` (a model
  file, or a fitted :class:`~explicable.api.LabelModel`), ``public_goal`` (the goal atoms
  the human knows) and ``settings`` (:class:`~explicable.api.ExpdSettings` or a preset's
  name, such as ``"e3"``).
* :class:`KStarPlanner` (``explicable-kstar``), an ``AnytimePlanner``: the K* planner's
  ``k`` cheapest plans (or every plan within ``quality`` × the optimal cost), cheapest first.
* :class:`PlanValidator` (``explicable-validator``), a ``PlanValidator``: the toolkit's
  validation of a sequential plan.

Each writes the UP problem as PDDL with UP's own writer, grounds it with the toolkit's
translator, plans through the toolkit's Python API (:mod:`explicable.api`; K* through
:func:`explicable.search.kstar.top_plans`, whose result says which limit stopped it)
and answers with the user's own actions and objects. The statuses:
``SOLVED_SATISFICING`` for a plan (``SOLVED_OPTIMALLY`` where optimality is proved: K*'s
plans of the optimal cost, an empty plan); ``UNSOLVABLE_PROVEN`` only when a complete search
proved that no plan exists (FF's complete fallback search or K*'s A* exhausted the task, or
its goal is unreachable even in the relaxation); ``TIMEOUT`` when the time limit
(``timeout``, seconds of the whole call) came first; ``UNSOLVABLE_INCOMPLETELY`` when a node
limit did; ``UNSUPPORTED_PROBLEM`` with a message naming what the toolkit does not take
(numeric fluents, time, ...: see :data:`~explicable.up.bridge.PLANNER_KIND`).
"""

from __future__ import annotations

import math
import time
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import IO, Any

import unified_planning.model as up_model
from unified_planning.engines import (
    AnytimeGuarantee,
    Credits,
    Engine,
    FailedValidationReason,
    LogLevel,
    LogMessage,
    OptimalityGuarantee,
    PlanGenerationResult,
    PlanGenerationResultStatus,
    ValidationResult,
    ValidationResultStatus,
)
from unified_planning.engines.mixins import (
    AnytimePlannerMixin,
    OneshotPlannerMixin,
    PlanValidatorMixin,
)
from unified_planning.exceptions import UPException, UPUsageError
from unified_planning.model import FNode, ProblemKind
from unified_planning.model.metrics import MinimizeActionCosts, MinimizeSequentialPlanLength
from unified_planning.plans import PlanKind, SequentialPlan

from explicable import api
from explicable.errors import InputError, NoPlanError
from explicable.heuristics.relaxed import Relaxation
from explicable.model.simulate import validate
from explicable.search import kstar as candidates
from explicable.search.fast_downward import MAX_WAIT_S
from explicable.up.bridge import KSTAR_KIND, PLANNER_KIND, Written, refusal

Status = PlanGenerationResultStatus

_CREDITS = dict(author="explicable developers", contact="the explicable project",
                website="the explicable package (README.md)", license="GPL-3.0-or-later")


def _credits(name: str, short: str, long: str) -> Credits:
    return Credits(name=name, short_description=short, long_description=long, **_CREDITS)


class _Prepared:
    """A problem written and grounded, or the result that says why not."""

    def __init__(self, engine: Engine, problem: up_model.AbstractProblem,
                 supported: ProblemKind, timeout: float | None):
        self.start = time.perf_counter()
        self.engine, self.timeout = engine, timeout
        self.written: Written | None = None
        self.refused: PlanGenerationResult | None = None
        why = refusal(problem, supported, engine.name)
        if why is None:
            assert isinstance(problem, up_model.Problem)
            try:
                self.written = Written.of(problem)
                self.written.task  # noqa: B018 (grounds now: its errors are the problem's)
            except (InputError, UPException) as exc:
                why = f"{engine.name}: {exc}"
        if why is not None:
            self.written = None
            self.refused = self.result(Status.UNSUPPORTED_PROBLEM, message=why)

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def left(self) -> float | None:
        """Seconds left of the time limit (None: no limit)."""
        return None if self.timeout is None else self.timeout - self.elapsed()

    def result(self, status: Status, plan: SequentialPlan | None = None,
               message: str | None = None, metrics: Mapping[str, Any] | None = None
               ) -> PlanGenerationResult:
        logs = [LogMessage(LogLevel.INFO if status in (Status.SOLVED_SATISFICING,
                                                       Status.SOLVED_OPTIMALLY,
                                                       Status.INTERMEDIATE)
                           else LogLevel.ERROR, message)] if message else []
        out = {"engine_internal_time": f"{self.elapsed():.6f}"}
        out.update({k: str(v) for k, v in (metrics or {}).items()})
        return PlanGenerationResult(status, plan, engine_name=self.engine.name,
                                    metrics=out, log_messages=logs)


def _internal_error(prepared: _Prepared, exc: BaseException) -> PlanGenerationResult:
    return prepared.result(Status.INTERNAL_ERROR, message=(
        f"{prepared.engine.name}: internal error: {type(exc).__name__}: {exc}\n"
        + traceback.format_exc()))


def _warn_ignored(engine: Engine, heuristic: Any) -> None:
    if heuristic is not None:
        warnings.warn(f"{engine.name} does not use a custom heuristic", stacklevel=3)


def _proved_unsolvable(exc: NoPlanError) -> bool:
    """Whether the toolkit's "no plan" is a proof (its message says the task is unsolvable,
    which it says only when a complete search or the translator proved it) rather than a
    limit."""
    return "unsolvable" in str(exc)


#: what a result's message says of the statuses without a plan
_NO_PLAN = {Status.UNSOLVABLE_PROVEN: "the problem is unsolvable (proved: a complete search "
                                      "exhausted it, or its goal is out of reach even "
                                      "without delete effects)",
            Status.UNSOLVABLE_INCOMPLETELY: "no plan within the node limit"}


def _oneshot(engine: Engine, problem: up_model.AbstractProblem, timeout: float | None,
             output_stream: IO[str] | None,
             search: Callable[[Written, float | None], api.Plan]) -> PlanGenerationResult:
    if timeout is not None and not timeout > 0:
        raise UPUsageError(f"{engine.name}: the timeout must be a positive number of "
                           f"seconds, not {timeout!r}")
    prepared = _Prepared(engine, problem, PLANNER_KIND, timeout)
    if prepared.refused is not None:
        return prepared.refused
    written = prepared.written
    assert written is not None
    left = prepared.left()
    if left is not None and left <= 0:
        return prepared.result(Status.TIMEOUT, message=f"{engine.name}: the time limit of "
                               f"{timeout:g} s was spent grounding the problem")
    try:
        found = search(written, left)
    except NoPlanError as exc:
        if _proved_unsolvable(exc):
            status = Status.UNSOLVABLE_PROVEN
        elif timeout is not None and (prepared.left() or 0) <= 0.01 * timeout:
            status = Status.TIMEOUT
        else:
            status = Status.UNSOLVABLE_INCOMPLETELY  # a node limit, not a proof
        why = _NO_PLAN.get(status, f"no plan within the time limit of {timeout} s")
        result = prepared.result(status, message=f"{engine.name}: {why}")
    except InputError as exc:  # a setting the task does not fit (e.g. a public goal atom)
        return prepared.result(Status.UNSUPPORTED_PROBLEM, message=f"{engine.name}: {exc}")
    except Exception as exc:  # noqa: BLE001 (an engine answers with a status)
        return _internal_error(prepared, exc)
    else:
        metrics: dict[str, Any] = {"expanded": found.expanded,
                                   "search_time": f"{found.time_s:.6f}", "cost": found.cost}
        if found.theta_hat is not None:
            metrics.update(theta_hat=f"{found.theta_hat:.6f}", beta_hat=f"{found.beta_hat:.6f}")
        status = Status.SOLVED_OPTIMALLY if not found.actions else Status.SOLVED_SATISFICING
        result = prepared.result(status, written.plan(found.actions), metrics=metrics)
    if output_stream is not None:
        cost = result.metrics.get("cost") if result.metrics else None
        output_stream.write(f"{engine.name}: {result.status.name}"
                            + (f", cost {cost}\n" if result.plan is not None else "\n"))
    return result


def _labelling_model(model: str | Path | api.LabelModel | None) -> api.LabelModel:
    """A fitted labelling model from a model file or a :class:`~explicable.api.LabelModel`;
    :class:`InputError` otherwise."""
    if model is None:
        raise InputError("needs a labelling model: params={'model': FILE or LabelModel}")
    if isinstance(model, api.LabelModel):
        if not hasattr(model, "crf_"):
            raise InputError("the LabelModel is not fitted (fit or load it first)")
        return model
    if isinstance(model, str | Path):
        return api.load_model(model)
    raise InputError(f"model is a labelling model file or a LabelModel, not "
                     f"{type(model).__name__}")


def _goal_list(goal: Sequence[str | FNode] | str | FNode | None) -> list[str | FNode] | None:
    if goal is None:
        return None
    return [goal] if isinstance(goal, str | FNode) else list(goal)


class _Classical(Engine):
    """What the toolkit's planners share: the kinds of problem they take."""

    _KIND: ProblemKind = PLANNER_KIND

    @classmethod
    def supported_kind(cls) -> ProblemKind:
        return cls._KIND

    @classmethod
    def supports(cls, problem_kind: ProblemKind) -> bool:
        return problem_kind <= cls._KIND


class _Oneshot(_Classical, OneshotPlannerMixin):
    """A satisficing ``OneshotPlanner`` of the toolkit: ``_search(written, left)`` plans the
    written problem within ``left`` seconds."""

    @staticmethod
    def satisfies(optimality_guarantee: OptimalityGuarantee) -> bool:
        return optimality_guarantee == OptimalityGuarantee.SATISFICING

    def _search(self, written: Written, left: float | None) -> api.Plan:
        raise NotImplementedError

    def _solve(self, problem: up_model.AbstractProblem,
               heuristic: Callable[[up_model.State], float | None] | None = None,
               timeout: float | None = None, output_stream: IO[str] | None = None
               ) -> PlanGenerationResult:
        _warn_ignored(self, heuristic)
        return _oneshot(self, problem, timeout, output_stream, self._search)


class FFPlanner(_Oneshot):
    """FF as a UP ``OneshotPlanner`` (``OneshotPlanner(name="explicable-ff")``); ``params``:
    ``node_limit`` (the most expansions; None: none)."""

    def __init__(self, node_limit: int | None = None):
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        if node_limit is not None and (isinstance(node_limit, bool) or node_limit < 1):
            raise UPUsageError(f"explicable-ff: node_limit must be a whole number >= 1, not "
                               f"{node_limit!r}")
        self.node_limit = node_limit

    @property
    def name(self) -> str:
        return "explicable-ff"

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return _credits("explicable FF", "FF: enforced hill-climbing with helpful actions and "
                        "a complete greedy best-first fallback.",
                        "The explicable toolkit's FF (Hoffmann & Nebel 2001): enforced "
                        "hill-climbing on the FF heuristic with helpful actions; when it "
                        "fails, a complete lazy greedy best-first search.")

    def _search(self, written: Written, left: float | None) -> api.Plan:
        return api.plan(written.toolkit, "ff", time_limit=left, node_limit=self.node_limit)


class FFExpdPlanner(_Oneshot):
    """FF-EXPD as a UP ``OneshotPlanner``::

        OneshotPlanner(name="explicable-ff-expd",
                       params={"model": "rover.model", "public_goal": [...], "settings": "e3"})

    ``model``: a labelling model (a file from ``explicable train``, or a fitted
    :class:`~explicable.api.LabelModel`). ``public_goal``: the goal atoms the human knows,
    as UP fluent expressions of the problem (``stored(l0)``) or PDDL atoms
    (``"(stored l0)"``); None: the settings' public goal, else the problem's whole goal.
    ``settings``: FF-EXPD's settings: an :class:`~explicable.api.ExpdSettings`, a preset's
    name (:data:`~explicable.api.PRESETS`: ``"e3"`` is E3's setting) or a mapping of
    :class:`~explicable.api.ExpdSettings`' fields (``{"weights": "theta=4,beta=0",
    "policies": 2}``); None: the command line's defaults. ``node_limit``: the most
    expansions. A plan's result carries the model's ``theta_hat`` and ``beta_hat`` in its
    ``metrics``.
    """

    def __init__(self, model: str | Path | api.LabelModel | None = None,
                 public_goal: Sequence[str | FNode] | None = None,
                 settings: api.ExpdSettings | str | Mapping[str, Any] | None = None,
                 node_limit: int | None = None):
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        try:
            self.model = _labelling_model(model)
            if settings is None or isinstance(settings, api.ExpdSettings):
                self.settings = settings or api.ExpdSettings()
            elif isinstance(settings, str):
                self.settings = api.preset(settings)
            elif isinstance(settings, Mapping):
                self.settings = api.ExpdSettings(**settings)
            else:
                raise InputError("settings are ExpdSettings, a preset's name or a mapping, "
                                 f"not {type(settings).__name__}")
        except (InputError, TypeError) as exc:
            raise UPUsageError(f"explicable-ff-expd: {exc}") from None
        self.public_goal = _goal_list(public_goal)
        self.node_limit = node_limit

    @property
    def name(self) -> str:
        return "explicable-ff-expd"

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return _credits("explicable FF-EXPD", "FF with a learned model of how people label "
                        "plans in its heuristic: plans people can explain.",
                        "FF-EXPD (Zhang et al., Plan Explicability and Predictability for "
                        "Robot Task Planning): FF's search with the predicted explicability "
                        "and predictability of the plan so far and its completion in the "
                        "heuristic; a CRF (CRFsuite) labels the plans.")

    def _search(self, written: Written, left: float | None) -> api.Plan:
        if Relaxation(written.task).relaxed_plan(written.task.init) is None:
            # the goal is out of reach even relaxed (or the translator proved the task
            # unsolvable and left no facts to name the public goal with)
            raise NoPlanError(f"{written.toolkit.problem_name}: no plan found: the task "
                              "is unsolvable")
        public = None if self.public_goal is None else written.atoms(self.public_goal)
        return api.plan(written.toolkit, "ff-expd", model=self.model,
                        settings=self.settings, public_goal=public, time_limit=left,
                        node_limit=self.node_limit)


class KStarPlanner(_Classical, AnytimePlannerMixin):
    """K* top-k (or top-quality) plans as a UP ``AnytimePlanner``::

        AnytimePlanner(name="explicable-kstar", params={"k": 5})

    ``get_solutions`` yields one result a plan, cheapest first (costs never decrease): each
    ``INTERMEDIATE`` but the last, which carries the final status (``SOLVED_OPTIMALLY`` when
    its cost is the optimum, ``SOLVED_SATISFICING`` otherwise, ``TIMEOUT`` when the time
    limit stopped K*). The first plan is optimal. ``params``: ``k`` (the number of plans;
    default 10) or ``quality`` (every plan of cost at most that times the optimal cost, at
    most ``max_plans``), ``unordered`` (with ``quality``: one plan per set of actions).
    Each result's ``metrics`` hold its ``cost`` and ``rank`` (0 = cheapest); with ``model``
    (a labelling model file or a fitted :class:`~explicable.api.LabelModel`) also the
    plan's predicted ``theta_hat`` and ``beta_hat`` for ``public_goal`` (as FF-EXPD's;
    default the whole goal): the candidates of top-k + EXPD-SELECT.
    """

    _KIND = KSTAR_KIND

    def __init__(self, k: int | None = None, quality: float | None = None,
                 unordered: bool = False, max_plans: int = candidates.DEFAULT_MAX_PLANS,
                 model: str | Path | api.LabelModel | None = None,
                 public_goal: Sequence[str | FNode] | None = None):
        Engine.__init__(self)
        AnytimePlannerMixin.__init__(self)
        try:
            self.model = None if model is None else _labelling_model(model)
        except InputError as exc:
            raise UPUsageError(f"explicable-kstar: {exc}") from None
        self.public_goal = _goal_list(public_goal)
        if k is None and quality is None:
            k = 10
        if k is not None and quality is not None:
            raise UPUsageError("explicable-kstar: give k (top-k) or quality (top-quality), "
                               "not both")
        if k is not None and (isinstance(k, bool) or not isinstance(k, int) or k < 1):
            raise UPUsageError(f"explicable-kstar: k must be a whole number >= 1, not {k!r}")
        if quality is not None and not (isinstance(quality, (int, float))
                                        and math.isfinite(quality) and quality >= 1):
            raise UPUsageError("explicable-kstar: quality must be a number >= 1 (a multiple "
                               f"of the optimal cost), not {quality!r}")
        if unordered and quality is None:
            raise UPUsageError("explicable-kstar: unordered needs quality (K*'s unordered "
                               "planner is top-quality only)")
        if isinstance(max_plans, bool) or not isinstance(max_plans, int) or max_plans < 1:
            raise UPUsageError(f"explicable-kstar: max_plans must be a whole number >= 1, "
                               f"not {max_plans!r}")
        self.k, self.quality, self.unordered, self.max_plans = k, quality, unordered, max_plans

    @property
    def name(self) -> str:
        return "explicable-kstar"

    @staticmethod
    def ensures(anytime_guarantee: AnytimeGuarantee) -> bool:
        # the k cheapest plans come cheapest first: neither improving nor all optimal
        return False

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return _credits("explicable K*", "The K* planner's top-k and top-quality plans.",
                        "K* (Katz et al.): A* with LM-cut and Eppstein's k shortest paths "
                        "algorithm, through the kstar-planner package: the k cheapest plans, "
                        "or every plan within a factor of the optimal cost.")

    def _get_solutions(self, problem: up_model.AbstractProblem, timeout: float | None = None,
                       output_stream: IO[str] | None = None
                       ) -> Iterator[PlanGenerationResult]:
        if timeout is not None and not timeout > 0:
            raise UPUsageError(f"{self.name}: the timeout must be a positive number of "
                               f"seconds, not {timeout!r}")
        prepared = _Prepared(self, problem, KSTAR_KIND, timeout)
        if prepared.refused is not None:
            yield prepared.refused
            return
        written = prepared.written
        assert written is not None
        left = prepared.left()
        limit = MAX_WAIT_S if left is None else max(left, 1e-3)
        try:
            top = candidates.top_plans(written.domain_text, written.problem_text, k=self.k,
                                       quality=self.quality, unordered=self.unordered,
                                       time_limit=limit, max_plans=self.max_plans,
                                       problem_name=problem.name or "problem")
        except NoPlanError as exc:
            status = Status.UNSOLVABLE_PROVEN if "unsolvable" in str(exc) else Status.TIMEOUT
            yield prepared.result(status, message=f"{self.name}: {exc}")
            return
        except InputError as exc:
            yield prepared.result(Status.UNSUPPORTED_PROBLEM, message=f"{self.name}: {exc}")
            return
        except Exception as exc:  # noqa: BLE001 (an engine answers with a status)
            yield _internal_error(prepared, exc)
            return
        try:
            public = written.toolkit.public_goal(
                None if self.public_goal is None else written.atoms(self.public_goal))
        except InputError as exc:
            yield prepared.result(Status.UNSUPPORTED_PROBLEM, message=f"{self.name}: {exc}")
            return
        best = top.costs[0]
        for rank, (actions, cost) in enumerate(zip(top.plans, top.costs, strict=True)):
            metrics: dict[str, Any] = {"cost": cost, "rank": rank}
            if self.model is not None:
                found = api.Plan(tuple(actions), cost, written.toolkit, "kstar",
                                 public_goal=public).with_measures(self.model)
                metrics.update(theta_hat=f"{found.theta_hat:.6f}",
                               beta_hat=f"{found.beta_hat:.6f}")
            last = rank == len(top.plans) - 1
            if not last:
                status = Status.INTERMEDIATE
            elif top.time_limit_hit:
                status = Status.TIMEOUT
            else:
                status = Status.SOLVED_OPTIMALLY if cost == best else Status.SOLVED_SATISFICING
            if output_stream is not None:
                output_stream.write(f"{self.name}: plan {rank + 1}, cost {cost}\n")
            yield prepared.result(status, written.plan(actions),
                                  message=top.summary() if last else None, metrics=metrics)


class PlanValidator(_Classical, PlanValidatorMixin):
    """The toolkit's plan validation as a UP ``PlanValidator``
    (``PlanValidator(name="explicable-validator")``): sequential plans; an invalid plan's
    result names the first inapplicable action (and the precondition that does not hold, in
    its log message) or the goal atoms not reached."""

    def __init__(self) -> None:
        Engine.__init__(self)
        PlanValidatorMixin.__init__(self)

    @property
    def name(self) -> str:
        return "explicable-validator"

    @staticmethod
    def supports_plan(plan_kind: PlanKind) -> bool:
        return plan_kind == PlanKind.SEQUENTIAL_PLAN

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return _credits("explicable validator", "The toolkit's validation of sequential "
                        "plans on its grounding of the problem.",
                        "Applies the plan from the initial state on the toolkit's grounding "
                        "(Fast Downward's translator) and names the first failing step.")

    def _validate(self, problem: up_model.AbstractProblem, plan: Any) -> ValidationResult:
        why = refusal(problem, PLANNER_KIND, self.name)
        if why is None and not isinstance(plan, SequentialPlan):
            why = f"{self.name} validates sequential plans, not {type(plan).__name__}"
        written = None
        if why is None:
            assert isinstance(problem, up_model.Problem)
            try:
                written = Written.of(problem)
                check = validate(written.task, written.action_names(plan))
            except (InputError, UPException) as exc:
                why = f"{self.name}: {exc}"
        if why is not None or written is None:
            return ValidationResult(ValidationResultStatus.UNKNOWN, self.name,
                                    [LogMessage(LogLevel.ERROR, why or "")])
        if check.valid:
            assert check.cost is not None
            metrics: dict[Any, Any] = {}
            for metric in problem.quality_metrics:
                if isinstance(metric, MinimizeActionCosts):
                    metrics[metric] = check.cost
                elif isinstance(metric, MinimizeSequentialPlanLength):
                    metrics[metric] = len(plan.actions)
            return ValidationResult(ValidationResultStatus.VALID, self.name,
                                    metric_evaluations=metrics or None)
        logs = [LogMessage(LogLevel.INFO, f"step {check.failed_step}: {check.reason}"
                           if check.failed_step else str(check.reason))]
        if check.failed_step is None:
            return ValidationResult(ValidationResultStatus.INVALID, self.name, logs,
                                    reason=FailedValidationReason.UNSATISFIED_GOALS)
        return ValidationResult(ValidationResultStatus.INVALID, self.name, logs,
                                reason=FailedValidationReason.INAPPLICABLE_ACTION,
                                inapplicable_action=plan.actions[check.failed_step - 1])


#: the engines by their names in UP's factory
ENGINES: dict[str, type[Engine]] = {"explicable-ff": FFPlanner,
                                     "explicable-ff-expd": FFExpdPlanner,
                                     "explicable-kstar": KStarPlanner,
                                     "explicable-validator": PlanValidator}

