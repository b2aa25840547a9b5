"""FF-EXPD: FF's search with a heuristic that includes the predicted explicability and
predictability of the plan (spec 6, paper Alg. 1).

:func:`solve` is one call: the evaluator (:mod:`explicable.synthesis.evaluator`: the
combination of θ̂, β̂ and the cost-to-go, the completions, the lookahead, the rollout
policies) over the split cost-to-go (:mod:`explicable.synthesis.estimate`), FF's search
(:mod:`explicable.search.ff`), then the final choice among further plans
(:mod:`explicable.synthesis.choice`: detours, beam search, near-optimal plans, each
improved by :mod:`explicable.synthesis.improve`), or the obfuscating objective's guarded
search (:mod:`explicable.synthesis.obfuscate`). The settings are typed in
:mod:`explicable.synthesis.settings`; the anytime planner with its guards is
:mod:`explicable.synthesis.anytime`. FF-EXPD still achieves the agent's full goal ``G'``:
the completions and the goal test use it.

**Shared work.** The searches of one problem (the alternatives of :func:`solve`, and the
calls that follow each other on the same task and goals) share the split estimator (its
exact tables) and the rollouts' per-state tables: successors, estimates and each step's
label scores, which depend on the state alone; each search keeps its own rollouts, whose
tie-breaks depend on what it met, so every search finds the plan it finds alone
(``tests/test_expd_sharing.py``). To time a search on its own, :func:`forget_problems`
before it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from explicable.crf.estimator import LabelModel
from explicable.errors import InputError
from explicable.model.task import Operator, Task
from explicable.search import ff
from explicable.search.common import SearchResult, collector_paused
from explicable.synthesis import improve
from explicable.synthesis.choice import (
    final_choice,
    improve_plan,
    optimal_graph,
    predicted_measures,
)
from explicable.synthesis.estimate import forget_problems
from explicable.synthesis.evaluator import ExpdEvaluator
from explicable.synthesis.obfuscate import ObfuscatingEvaluator
from explicable.synthesis.settings import (
    BETA_ONLY,
    DEFAULT_WEIGHTS,
    DETOURS,
    H_COSTS,
    LENGTH_RATIO,
    OBJECTIVES,
    SELECT_RATIO,
    SUFFIXES,
    THETA_DETOURS,
    THETA_ONLY,
    ExpdReport,
    parse_alternative,
    parse_weights,
)

__all__ = ["BETA_ONLY", "DEFAULT_WEIGHTS", "DETOURS", "H_COSTS", "LENGTH_RATIO", "OBJECTIVES",
           "SELECT_RATIO", "SUFFIXES", "THETA_DETOURS", "THETA_ONLY", "ExpdEvaluator",
           "ExpdResult", "forget_problems", "optimal_graph", "parse_weights",
           "predicted_measures", "solve"]


@dataclass(frozen=True)
class ExpdResult(SearchResult):
    """FF-EXPD's :class:`~explicable.search.common.SearchResult` with its typed
    ``report`` (the settings it searched with, the final choice's numbers); ``info`` holds
    the underlying search's own (hill-climbing, fallback)."""

    report: ExpdReport | None = None


@collector_paused
def solve(task: Task, model: LabelModel, public_goal: int | Sequence[str] | None = None,
          weights: Mapping[str, float] | str | None = None, time_limit: float | None = None,
          node_limit: int | None = None, best_improvement: bool = True,
          h_cost: str = "split", suffix: str = "rollout", lookahead: bool = True,
          policies: int = 1, fallback_lookahead: bool = False, objective: str = "explicable",
          length_ratio: float = LENGTH_RATIO,
          alternatives: Sequence[Mapping[str, float] | str] = (),
          select_ratio: float = SELECT_RATIO, detours: int | str = 0,
          improve_rounds: int = 0, improve_depth: int = 1,
          improve_weights: Sequence[float] = improve.PRIVATE_WEIGHTS,
          beam_width: int = 0, optimal_plans: int = 0,
          optimal_slack: float = 0,
          on_plan: Callable[[str, Sequence[Operator], ExpdEvaluator], None] | None = None
          ) -> ExpdResult:
    """Plan with FF-EXPD for the task's (agent's) goal; ``public_goal`` (a bit set or atoms,
    default the task's goal) is what the human knows and what the features use.
    ``best_improvement``: hill-climbing takes the best improving child of a node rather
    than the first (more explicable plans for a few more evaluations). ``h_cost``:
    ``"split"`` or ``"ff"``; ``suffix``: ``"rollout"`` or ``"relaxed"``; ``lookahead``:
    score a node by its best helpful child's rollout too (:mod:`explicable.synthesis.evaluator`).

    ``objective="obfuscate"`` (or a negative ``theta``/``beta`` weight) minimizes the
    predicted θ and/or β instead: the weights of θ and β turn negative (θ only when both
    are 0). Guard: FF plans first, and no plan longer than ``length_ratio`` × FF's is
    searched (nodes whose depth plus completion exceed it are dead ends); when the search
    finds none, FF's plan is returned (``report.obfuscation_guard == "ff"``). Plans reach the agent's
    whole goal either way.

    ``alternatives``: further weight settings (as ``weights``) searched after the first,
    with the same evaluator (its rollouts and label scores are kept, so a further search
    costs far less than the first); the plan returned is the one of highest predicted θ̂
    (β̂ when the main weights weigh β only) among those whose cost is at most
    ``select_ratio`` × the first plan's, the first on ties (``report.chosen``: its index,
    0 the first). Not with the obfuscating objective. Every search counts in ``time_s``.

    ``improve_rounds`` > 0: then improve the plan by one-step deviations completed by the
    rollouts, for at most that many rounds, within ``select_ratio`` × the first plan's
    cost (:func:`explicable.synthesis.improve.improve`; rollout completions only, the
    explicable objective only; ``report.improved``: the rounds that changed the plan);
    ``improve_weights``: the private weights of its further rollout policies (each with both
    tie-breaks; empty: the search's policies only).

    ``beam_width`` > 0: a beam search of that width adds its plan to the final choice
    (:mod:`explicable.synthesis.beam`; rollout completions only, the explicable objective
    only; ``report.beam``: whether it found a plan within the bound).

    ``optimal_plans`` > 0: the plan of highest predicted measure among at most that many
    optimal plans, or with ``optimal_slack`` plans of cost at most the optimal plus it,
    joins the final choice (:mod:`explicable.synthesis.choice`; with the exact tables only, the explicable
    objective only; ``report.optimal``: the optimal cost, the bound, the plans labelled
    and whether the cap stopped them, or None when there is no graph of those plans: no
    exact tables, or A* gave up).

    ``on_plan``: called with ``("search", plan, evaluator)`` once the first search has a
    plan, before the final choice's further work (the anytime planner's first answer)."""
    if public_goal is None:
        goal = task.goal
    elif isinstance(public_goal, int):
        goal = public_goal
    else:
        goal = task.goal_from_atoms(public_goal)
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (known: {', '.join(OBJECTIVES)})")
    w = parse_weights(weights)
    if objective == "obfuscate":
        w["theta"], w["beta"] = -abs(w["theta"]), -abs(w["beta"])
        if not (w["theta"] or w["beta"]):
            w["theta"] = -1.0
    obfuscate = w["theta"] < 0 or w["beta"] < 0
    start = time.perf_counter()
    base = None
    if obfuscate:
        if not math.isfinite(length_ratio) or length_ratio < 1:
            raise InputError(f"the length bound must be a number at least 1 (x FF's plan "
                             f"length), not {length_ratio:g}")
        base = ff.solve(task, time_limit=time_limit, node_limit=node_limit)
        if base.plan is None:
            return ExpdResult(None, None, base.expanded, base.evaluated, base.time_s,
                          base.solvable, "ff-expd", dict(base.info), ExpdReport(
                              weights=w, h_cost=h_cost, suffix=suffix, lookahead=lookahead,
                              policies=policies, fallback_lookahead=fallback_lookahead,
                              objective="obfuscate"))
    cls = ObfuscatingEvaluator if obfuscate else ExpdEvaluator
    evaluator = cls(task, model, goal, w, h_cost, suffix, lookahead, policies,
                    fallback_lookahead)
    if base is not None:
        evaluator.max_length = max(len(base.plan or ()), int(length_ratio * len(base.plan or ())))
    evaluator.detours = parse_alternative({"detours": detours})[1]
    looks = evaluator.lookahead  # before the fallback search turns it off
    setup = time.perf_counter() - start
    if time_limit is not None:
        time_limit = max(0.0, time_limit - setup)
    if alternatives and obfuscate:
        raise InputError("alternative weights apply to the explicable objective only")
    if select_ratio < 1:
        raise InputError("the final choice's cost bound must be at least 1 (x the first "
                         "plan's cost)")
    others = [parse_alternative(a) for a in alternatives]
    if beam_width < 0:
        raise InputError(f"the beam width must be at least 0, not {beam_width}")
    width = beam_width if not obfuscate and evaluator.rollouts is not None else 0
    if optimal_plans < 0:
        raise InputError(f"the number of optimal plans must be at least 0, not {optimal_plans}")
    if optimal_slack < 0:
        raise InputError(f"the slack over the optimal cost must be at least 0, not "
                         f"{optimal_slack}")
    cap = optimal_plans if not obfuscate and evaluator.rollouts is not None else 0
    result = ff.solve(task, time_limit=time_limit, node_limit=node_limit, evaluator=evaluator,
                      name="ff-expd", first_improvement=not best_improvement)
    chosen: dict[str, Any] = {}
    first_cost = result.cost
    if on_plan is not None and result.plan is not None:
        on_plan("search", result.plan, evaluator)
    improving = (improve_rounds, improve_depth, tuple(improve_weights)) \
        if improve_rounds and not obfuscate and evaluator.rollouts is not None else None
    if (others or width or cap) and result.plan is not None:
        result, chosen = final_choice(evaluator, result, others, looks, time_limit,
                                       node_limit, best_improvement, select_ratio, improving,
                                       width, cap, optimal_slack)
    elif improving is not None and result.plan is not None:
        deadline = None if time_limit is None else start + setup + time_limit
        result, more = improve_plan(evaluator, result, select_ratio * first_cost, improving,
                                 deadline)
        chosen.update(more)
    report = ExpdReport(
        weights=dict(evaluator.weights), h_cost=evaluator.h_cost, suffix=evaluator.suffix,
        lookahead=looks, policies=evaluator.policies,
        fallback_lookahead=evaluator.fallback_lookahead,
        objective="obfuscate" if obfuscate else "explicable", setup_s=setup,
        fallback=bool(result.info.get("fallback")), **chosen)
    if base is not None:
        bound = evaluator.max_length
        report = report.with_(length_bound=bound, ff_length=len(base.plan or ()),
                              obfuscation_guard="kept")
        if result.plan is None or len(result.plan) > bound:
            report = report.with_(obfuscation_guard="ff", stage="ff")
            result = replace(base, planner="ff-expd", expanded=base.expanded + result.expanded)
    # the evaluator's set-up (features, exact tables) is part of FF-EXPD's search time
    return ExpdResult(result.plan, result.cost, result.expanded, result.evaluated,
                      result.time_s + setup, result.solvable, "ff-expd", dict(result.info),
                      report)
