"""A beam search in plan space for FF-EXPD's final choice: plan prefixes, each scored by
the predicted measure of the prefix completed by a rollout.

FF-EXPD's hill-climbing and the plan improvement (:mod:`explicable.synthesis.improve`)
move one step at a time from one plan, so they keep the order in which the search's first
steps serve the tasks. On E3's rover problems most of what FF-EXPD misses against the best
plans within 1.25× the optimal cost is of that kind: a plan that serves the public tasks
and the hidden cells in another order from its first step, which the model would rank
higher. :func:`beam_plan` keeps several prefixes instead.

From the initial state, each layer extends every prefix of the beam by every applicable
action (no no-op, no return to a state of the prefix); each extension is completed by each
given rollout policy (:mod:`explicable.synthesis.rollout`) and labelled in one join of the
prefix's Viterbi state and the rollout's backward messages, as the improvement's
candidates are. Every such completion is a whole plan: the best one within ``bound``
without a removable action (:func:`~explicable.synthesis.improve.removable`) is the
result. The next layer is the ``width`` extensions of highest predicted measure (ties: the
cheaper completion, then the earlier), one per state. Deterministic: the same inputs give
the same plan.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from explicable.model.task import Operator
from explicable.synthesis.improve import EPS, Labeller, measure, removable
from explicable.synthesis.rollout import Rollouts
from explicable.synthesis.settings import BEAM_WIDTH

#: the beam width of ``plan --beam``
WIDTH = BEAM_WIDTH


@dataclass(frozen=True)
class BeamResult:
    """What :func:`beam_plan` found: the plan, its predicted measure, the layers searched
    and the completions labelled."""

    plan: list[Operator]
    predicted: float
    layers: int
    candidates: int


def beam_plan(labeller: Labeller, policies: Sequence[Rollouts], bound: float,
              width: int = WIDTH, by: int = 0, deadline: float | None = None
              ) -> BeamResult | None:
    """The best plan the beam search finds for ``labeller.task`` (module docstring), of
    cost at most ``bound``, by predicted θ̂ (``by`` 0) or β̂ (1); None when no completion
    fits the bound. ``deadline`` (a :func:`time.perf_counter` value): no layer starts
    after it (the best plan so far is returned)."""
    if width < 1:
        raise ValueError(f"the beam width must be at least 1, not {width}")
    task = labeller.task
    first = policies[0]
    s0 = task.init
    #: the beam: (state, labelling of the prefix, its cost, its actions, its states)
    layer: list[tuple[int, Any, float, tuple[Operator, ...], frozenset[int]]] = [
        (s0, labeller.root_payload(s0), 0, (), frozenset((s0,)))]
    best: tuple[float, float, list[Operator]] | None = None
    layers = labelled = 0
    while layer:
        if deadline is not None and time.perf_counter() > deadline:
            break
        layers += 1
        #: (measure, -cost, state, labelling, prefix cost, actions, states) of each
        #: extension that is not yet a whole plan
        grown: list[tuple[float, float, int, Any, float, tuple[Operator, ...],
                          frozenset[int]]] = []
        for s, payload, cost, ops, seen in layer:
            for op in task.applicable(s):
                s1 = task.apply(s, op)
                if s1 == s or s1 in seen:
                    continue
                spent = cost + op.cost
                last = task.is_goal(s1)
                pay = grow = None
                for policy in policies:
                    got = policy.get(s1)
                    if got is None:
                        continue
                    total = spent + (policy.cost(s1) or 0)
                    if total > bound + EPS:
                        continue
                    if pay is None:
                        pay = payload.extend_scores(first.row(s, op, s1, last=last))
                    value = measure(pay, got[1], by)
                    labelled += 1
                    if best is None or (value, -total) > best[:2]:
                        plan = [*ops, op, *(policy.plan(s1) or ())]
                        if removable(task, plan) is None:
                            best = (value, -total, plan)
                    if not last:
                        if grow is None:
                            grow = ((*ops, op), seen | {s1})
                        grown.append((value, -total, s1, pay, spent, *grow))
        grown.sort(key=lambda g: g[:2], reverse=True)
        layer, taken = [], set()
        for _, _, s1, pay, spent, ops1, seen1 in grown:
            if s1 in taken:
                continue
            taken.add(s1)
            layer.append((s1, pay, spent, ops1, seen1))
            if len(layer) == width:
                break
    if best is None:
        return None
    return BeamResult(best[2], best[0], layers, labelled)
