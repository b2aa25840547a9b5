"""FF-EXPD's final choice: the further searches (detours, other weights), the beam
search's and the near-optimal plans, the improvement of each plan, and the choice of the
plan of highest predicted measure within a cost bound of the first plan's
(:func:`final_choice`); :func:`predicted_measures` labels a whole plan."""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from explicable.heuristics.index import relaxation_index
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import INF
from explicable.model.task import Operator
from explicable.search import ff
from explicable.search.common import SearchResult
from explicable.search.optimal_dag import OptimalDag, TooLarge, optimal_dag
from explicable.synthesis import beam, improve, optimal
from explicable.synthesis.evaluator import ExpdEvaluator


def predicted_measures(evaluator: ExpdEvaluator, plan: Sequence[Operator]
                       ) -> tuple[float, float]:
    """``(θ̂, β̂)`` of a whole plan from the evaluator's initial state, labelled by its
    model with every feature (what the final choice of :func:`solve` compares)."""
    task = evaluator.task
    states = [task.init]
    for op in plan:
        states.append(task.apply(states[-1], op))
    items = evaluator.featurizer.items(list(plan), states)
    return evaluator.decoder.start(items[0]).finish(items[1:])


def choose(evaluator: ExpdEvaluator, plans: Sequence[list[Operator]], by: int,
            ratio: float, base: float | None = None
            ) -> tuple[int, list[tuple[float, float] | None]]:
    """The index of the plan of highest predicted measure ``by`` (0: θ̂, 1: β̂) among
    ``plans`` whose cost is at most ``ratio`` × the first's (ties: the earlier), and each
    plan's measures (None: over the bound, not labelled)."""
    bound = ratio * (evaluator.task.plan_cost(plans[0]) if base is None else base)
    got: list[tuple[float, float] | None] = []
    best = 0
    for i, plan in enumerate(plans):
        if evaluator.task.plan_cost(plan) > bound + 1e-9:
            got.append(None)
            continue
        got.append(predicted_measures(evaluator, plan))
        if got[i][by] > got[best][by]:  # type: ignore[index]
            best = i
    return best, got


def improve_plan(evaluator: ExpdEvaluator, result: SearchResult, bound: float,
              improving: tuple[int, int, tuple[float, ...]], deadline: float | None
              ) -> tuple[SearchResult, dict[str, Any]]:
    """:func:`explicable.synthesis.improve.improve` of the result's plan (its time added;
    ``improving``: the rounds, depth and private weights)."""
    assert evaluator.rollouts is not None and result.plan is not None
    t0 = time.perf_counter()
    w = evaluator.weights
    by = 1 if w["beta"] and not w["theta"] else 0
    rounds, depth, weights = improving
    got = improve.improve(evaluator, evaluator.improvement_policies(weights),
                          list(result.plan), bound, rounds, by, depth, deadline)
    spent = time.perf_counter() - t0
    plan = got.plan
    return replace(result, plan=plan, cost=evaluator.task.plan_cost(plan),
                   time_s=result.time_s + spent), {
        "improved": got.moves, "improve_candidates": got.candidates,
        "stage": "search+improve" if got.plan != list(result.plan) else "search",
        "improve_predicted": (round(got.start, 6), round(got.predicted, 6))}


def optimal_graph(evaluator: ExpdEvaluator, deadline: float | None = None,
                  slack: float = 0) -> OptimalDag | None:
    """The graph of the optimal plans of the evaluator's task, or with ``slack`` of the plans
    within it (:func:`explicable.search.optimal_dag.optimal_dag`), by A* with the exact tables' lower
    bound (:meth:`~explicable.synthesis.estimate.PublicDistance.admissible`, times the cheapest action's cost) on the
    states by their facts relevant to the agent's goal; None without the tables, when a
    table does not know a state or A* gives up (more than
    :data:`~explicable.search.optimal_dag.MAX_EXPANSIONS` expansions, or at ``deadline``,
    a :func:`time.perf_counter` value)."""
    task, public = evaluator.task, evaluator.public
    if public is None or public.private is None:
        return None
    cheapest = min((op.cost for op in task.operators), default=1)

    def lower_bound(state: int, cutoff: float) -> float:
        # with zero-cost actions the actions left say nothing of the cost left, only
        # whether the goal is reachable (the bound 0 or inf; no cutoff then)
        d = public.admissible(state, cutoff if cheapest == 1 else
                              cutoff / cheapest if cheapest > 0 else INF)
        if d is None:
            raise TooLarge("an exact table does not know a state")
        return d if d == INF or cheapest == 1 else d * cheapest

    key = -1 if task.axioms else RelaxedLayers(task, task.goal,
                                                relaxation_index(task)).relevant
    try:
        return optimal_dag(task, lower_bound, key, deadline=deadline, slack=slack,
                           cutoff=True)
    except TooLarge:
        return None


def best_near_optimal(evaluator: ExpdEvaluator, cap: int, slack: float, by: int,
                  deadline: float | None) -> tuple[optimal.OptimalChoice, dict[str, Any]] | None:
    """The plan within ``slack`` of the optimal cost of highest predicted measure
    (:func:`optimal.best_optimal`) and what to report of it, or None when there is no
    graph of those plans."""
    assert evaluator.rollouts is not None
    dag = optimal_graph(evaluator, deadline, slack)
    if dag is None:
        return None
    got = optimal.best_optimal(evaluator, dag, evaluator.rollouts, cap, by, deadline)
    if got is None:
        return None
    return got, {"cost": dag.cost, "bound": dag.bound, "plans": got.plans,
                 "capped": got.capped}






def final_choice(evaluator: ExpdEvaluator, first: SearchResult,
                  others: list[tuple[dict[str, float], int, bool | None]], looks: bool,
                  time_limit: float | None,
                  node_limit: int | None, best_improvement: bool, ratio: float,
                  improving: tuple[int, int, tuple[float, ...]] | None = None,
                  width: int = 0, cap: int = 0, slack: float = 0
                  ) -> tuple[SearchResult, dict[str, Any]]:
    """The further searches of :func:`solve`'s ``alternatives`` and the final choice:
    (the chosen result, its time and node counts those of every search, the info to
    add)."""
    main, main_detours = evaluator.weights, evaluator.detours
    plans: list[list[Operator]] = [list(first.plan or ())]
    kinds = ["search"]  # the stage of each plan
    # (``time_limit`` is already what the set-up left)
    spent, expanded, evaluated = first.time_s, first.expanded, first.evaluated
    for w, detours, look in others:
        left = None if time_limit is None else time_limit - spent
        if left is not None and left <= 0:
            break
        evaluator.weights, evaluator.detours = w, detours
        evaluator.lookahead = looks if look is None else look and looks
        got = ff.solve(evaluator.task, time_limit=left, node_limit=node_limit,
                       evaluator=evaluator, name="ff-expd",
                       first_improvement=not best_improvement)
        spent += got.time_s
        expanded += got.expanded
        evaluated += got.evaluated
        if got.plan is not None:
            plans.append(list(got.plan))
            kinds.append("detours" if detours else "alternative")
    evaluator.weights, evaluator.detours = main, main_detours
    t0 = time.perf_counter()
    by = 1 if main["beta"] and not main["theta"] else 0
    base = evaluator.task.plan_cost(plans[0])
    deadline = None if time_limit is None else t0 + time_limit - spent
    moves = []
    found = None
    if width:
        found = beam.beam_plan(evaluator, [evaluator.rollouts, *evaluator.others], ratio * base,
                               width, by, deadline)
        if found is not None:
            plans.append(found.plan)
            kinds.append("beam")
    best_optimal: dict[str, Any] | None = None
    if cap:
        got_optimal = best_near_optimal(evaluator, cap, slack, by, deadline)
        if got_optimal is not None:
            plans.append(got_optimal[0].plan)
            kinds.append("optimal")
            best_optimal = got_optimal[1]
    if improving is not None:  # each plan improved within the bound before the choice
        policies = evaluator.improvement_policies(improving[2])
        #: a plan found twice (the searches and the optimal plans often agree) is improved
        #: once: the same plan gives the same improvement
        done: dict[tuple[int, ...], improve.Improvement] = {}
        for k, plan in enumerate(plans):
            key = tuple(op.index for op in plan)
            got = done.get(key)
            if got is None:
                got = done[key] = improve.improve(evaluator, policies, plan, ratio * base,
                                                  improving[0], by, improving[1], deadline)
            if got.plan != plan:
                kinds[k] += "+improve"
            plans[k] = got.plan
            moves.append(got.moves)
    best, measures = choose(evaluator, plans, by, ratio, base)
    spent += time.perf_counter() - t0
    plan = plans[best]
    result = replace(first, plan=plan, cost=evaluator.task.plan_cost(plan),
                     expanded=expanded, evaluated=evaluated, time_s=spent)
    more: dict[str, Any] = {"improved": tuple(moves)} if improving is not None else {}
    if width:
        more["beam"] = found is not None
    if cap:
        more["optimal"], more["optimal_ran"] = best_optimal, True
    return result, {**more, "chosen": best, "alternatives": len(plans) - 1, "stage": kinds[best],
                    "select_ratio": ratio, "candidates_predicted": tuple(
                        None if m is None else round(m[by], 6) for m in measures)}
