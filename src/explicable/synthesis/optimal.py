"""The most explicable optimal plan by the model, for FF-EXPD's final choice.

FF-EXPD's searches, its beam and its plan improvement build plans from greedy rollouts and
one-step changes; on E3's rover problems the plans they miss against the best plans within
1.25× the optimal cost are mostly *optimal* plans that serve the public tasks and the
hidden cells in another order from the first step, which the model ranks higher (16 of 18
such problems on 150 E3-like problems, docs/results.md, session 10). :func:`best_optimal`
enumerates the optimal plans instead, along the graph of states on an optimal plan
(:mod:`explicable.search.optimal_dag`), depth first, labelling each prefix once (its
Viterbi state extended by one step's label scores, shared by every plan below it), and
returns the one of highest predicted measure. At most ``cap`` plans are labelled (the
rover's E3 problems have a median of 7 optimal plans; a few have thousands); the
enumeration order is the task's operator order, so the same inputs give the same plan.
A plan with a removable action (:func:`~explicable.synthesis.improve.removable`, possible
only with actions of cost 0) is skipped.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from explicable.model.task import Operator
from explicable.search.optimal_dag import OptimalDag
from explicable.synthesis.improve import EPS, Labeller, measure, removable
from explicable.synthesis.rollout import Rollouts

#: the most optimal plans FF-EXPD labels (1,000 chose as 200 on 150 rover problems)
CAP = 200


@dataclass(frozen=True)
class OptimalChoice:
    """What :func:`best_optimal` found: the plan, its predicted measure, the plans
    labelled and whether ``cap`` (or the deadline) stopped the enumeration."""

    plan: list[Operator]
    predicted: float
    plans: int
    capped: bool


def best_optimal(labeller: Labeller, dag: OptimalDag, rows: Rollouts, cap: int = CAP,
                 by: int = 0, deadline: float | None = None) -> OptimalChoice | None:
    """The optimal plan of ``dag`` (``labeller.task``'s) of highest predicted θ̂ (``by``
    0) or β̂ (1) among the first ``cap`` in depth-first order, labelled with ``rows``' label
    scores (:meth:`Rollouts.row`; ties: the first); None when none is labelled.
    ``deadline`` (a :func:`time.perf_counter` value): no plan is labelled after it."""
    if cap < 1:
        raise ValueError(f"the number of optimal plans must be at least 1, not {cap}")
    task = labeller.task
    s0 = task.init
    best: tuple[float, list[Operator]] | None = None
    plans = 0
    ops: list[Operator] = []
    #: the depth-first stack: (state, its cost, prefix labelling, its steps left), one
    #: entry per action of ``ops`` plus the root
    stack: list[tuple[int, float, Any, Any]] = [
        (s0, 0, labeller.root_payload(s0), dag.steps(s0, 0))]
    stopped = False
    while stack:
        s, g, payload, steps = stack[-1]
        step = next(steps, None)
        if step is None:
            stack.pop()
            if ops:
                ops.pop()
            continue
        if plans >= cap or deadline is not None and time.perf_counter() > deadline:
            stopped = True
            break
        op, s1, goal = step
        pay = payload.extend_scores(rows.row(s, op, s1, last=goal))
        if goal:
            plans += 1
            value = measure(pay, None, by)
            if best is None or value > best[0] + EPS:
                plan = [*ops, op]
                if removable(task, plan) is None:
                    best = (value, plan)
            continue
        if any(s1 == entry[0] for entry in stack):
            continue   # a loop of actions of cost 0
        ops.append(op)
        stack.append((s1, g + op.cost, pay, dag.steps(s1, g + op.cost)))
    if best is None:
        return None
    return OptimalChoice(best[1], best[0], plans, stopped)
