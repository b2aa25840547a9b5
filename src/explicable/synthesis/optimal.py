"""The most explicable plan by the model among the optimal ones, or among those within a
small slack of the optimal cost, for FF-EXPD's final choice.

FF-EXPD's searches, its beam and its plan improvement build plans from greedy rollouts and
one-step changes; on E3's rover problems the plans they miss against the best plans within
1.25× the optimal cost are mostly *optimal* plans that serve the public tasks and the
hidden cells in another order from the first step, which the model ranks higher; most of
the rest are plans one or two actions longer than optimal. :func:`best_optimal` enumerates the plans of
a graph of :mod:`explicable.search.optimal_dag` (the optimal plans, or with a slack every
plan within it) instead, depth first, labelling each prefix once (its Viterbi state
extended by one step's label scores, shared by every plan below it), and returns the one
of highest predicted measure. At most ``cap`` plans are labelled (the rover's E3 problems
have a median of 7 optimal plans, and many more within a slack of 2); the enumeration order
is the task's operator order, so the same inputs give the same plan. Walks that come back
to a state of their own (loops) are not followed, and a plan with a removable action
(:func:`~explicable.synthesis.improve.removable`) is skipped.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from explicable.model.task import Operator
from explicable.search.optimal_dag import OptimalDag
from explicable.synthesis.improve import EPS, Labeller, measure, removable
from explicable.synthesis.rollout import Rollouts
from explicable.synthesis.settings import OPTIMAL_CAP, OPTIMAL_SLACK

#: the most plans of each cost FF-EXPD labels
CAP = OPTIMAL_CAP
#: the slack over the optimal cost of the plans FF-EXPD chooses among (E3 and E7; the rover's
#: best plans within 1.25x the optimal cost that FF-EXPD missed were 1 or 2 actions longer)
SLACK = OPTIMAL_SLACK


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
    """The plan of ``dag`` (``labeller.task``'s: its optimal plans, or those within its
    bound) of highest predicted θ̂ (``by`` 0) or β̂ (1) without a removable action, labelled
    with ``rows``' label scores (:meth:`Rollouts.row`; ties: the cheaper, then the first);
    None when none is labelled. At most ``cap`` plans of each cost are labelled (costs are
    integers, the optimal one to the graph's bound), the first of that cost in depth-first
    order. ``deadline`` (a :func:`time.perf_counter` value): no plan is labelled after it.

    One depth-first walk serves every cost: it labels each prefix once, whatever the cost
    of the plans below it, and leaves out a subtree whose plans can only have costs whose
    cap is reached. A plan of cost ``c`` comes in the same order among those of cost ``c``
    as in a walk bounded by ``c`` (the steps come in the task's operator order either way),
    so the plans labelled are the first ``cap`` of each cost, and the choice replays them
    cheapest cost first."""
    if cap < 1:
        raise ValueError(f"the number of optimal plans must be at least 1, not {cap}")
    task = labeller.task
    s0 = task.init
    unit, key, to_goal = dag.unit, dag.key, dag.to_goal
    low, high = int(dag.cost), int(dag.bound)
    #: per cost from ``low`` to ``high``, its plans labelled so far: (predicted measure,
    #: plan)
    found: list[list[tuple[float, list[Operator]]]] = [[] for _ in range(low, high + 1)]
    #: the cheapest cost whose cap is not reached yet (costs below it are all full)
    open_from = low
    stopped = False
    ops: list[Operator] = []
    #: the depth-first stack: (state, its cost, prefix labelling, its steps left), one
    #: entry per action of ``ops`` plus the root
    stack: list[tuple[int, float, Any, Any]] = [(s0, 0, labeller.root_payload(s0),
                                                 dag.steps(s0, 0))]
    on_stack = {s0}
    while stack:
        s, g, payload, steps = stack[-1]
        step = next(steps, None)
        if step is None:
            on_stack.discard(stack.pop()[0])
            if ops:
                ops.pop()
            continue
        if deadline is not None and time.perf_counter() > deadline:
            stopped = True
            break
        op, s1, goal = step
        g1 = g + (1 if unit else op.cost)
        if goal:
            got = found[int(g1) - low]
            if len(got) >= cap:
                stopped = True
                continue
            pay = payload.extend_scores(rows.row(s, op, s1, last=True))
            got.append((measure(pay, None, by), [*ops, op]))
            while open_from <= high and len(found[open_from - low]) >= cap:
                open_from += 1
            if open_from > high:   # every cost's cap reached: capped if a step is left
                stopped = any(next(entry[3], None) is not None for entry in stack)
                break
            continue
        if s1 in on_stack:
            continue   # a loop
        # the plans below cost between g1 + its distance to a goal and the bound
        cheapest = int(g1 + to_goal[s1 & key])
        if all(len(found[c - low]) >= cap for c in range(max(cheapest, open_from), high + 1)):
            stopped = True
            continue
        pay = payload.extend_scores(rows.row(s, op, s1))
        ops.append(op)
        stack.append((s1, g1, pay, dag.steps(s1, g1)))
        on_stack.add(s1)
    best: tuple[float, list[Operator]] | None = None
    for level in found:
        for value, plan in level:
            if (best is None or value > best[0] + EPS) and removable(task, plan) is None:
                best = (value, plan)
    if best is None:
        return None
    return OptimalChoice(best[1], best[0], sum(map(len, found)), stopped)
