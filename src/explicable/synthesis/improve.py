"""Plan improvement after FF-EXPD's search: one-step deviations completed by rollouts.

FF-EXPD's hill-climbing scores a node by ``w_cost · h_cost + w_θ · (1 − θ̂) · N̄``, the
predicted *number* of inexplicable actions plus the cost to go, so it takes no step that
makes the plan longer without making it explain better. The measure people are judged by,
``θ``, is a fraction: a plan one or two actions longer whose extra actions the human
explains (visiting a place on the way rather than after, serving the tasks in another
order) has the same number of inexplicable actions and a higher ``θ``. Most of the best
plans within 1.25× the optimal cost on E3's rover problems are of that kind.

:func:`improve` searches for them in plan space, as a rollout algorithm improves its base
policy: for every position ``i`` of the plan and every applicable action ``a`` other than
the plan's own, the candidate is the plan's first ``i`` actions, ``a``, and the rollout
(:mod:`explicable.synthesis.rollout`, each given policy) from the state after ``a``; and
for every position ``i`` and every policy but the first, the plan's first ``i`` actions and
that policy's rollout from there. Each candidate is labelled with the model in one join of
the prefix's Viterbi state and the rollout's backward messages (the label scores FF-EXPD's
search cached are reused).

**Policies.** FF-EXPD passes its search's rollout policies and, for each weight of
:data:`PRIVATE_WEIGHTS`, two more whose descent weighs the private goal facts' extra cost
by it (:class:`~explicable.synthesis.rollout.Rollouts` ``private_weight``, both
tie-breaks): greedy tours that serve the private goals in another order. The plan
improvement climbs one step at a time, so a plan that serves the hidden goals in a worse
order is a local optimum for completions of one kind (docs/results.md measures what these
completions add). Candidates
costlier than ``bound`` are skipped, and so are actions that change nothing (a no-op is
never part of a sensible plan) and actions that lead back to a state of the prefix (a
loop). Each round moves to the candidate of highest predicted measure (ties: the cheaper,
then the earlier deviation) that beats the current plan's and has no removable action
(:func:`removable`: an action whose removal leaves a plan, or a loop back to a state of
the plan), for at most ``rounds`` rounds.
The filter matters: a model trained on plans without removable actions has never seen
one, and may label such actions (observing a cell no goal names, a second ``observe``) as
explicable with confidence; the improvement would choose them while the true θ falls.

Every plan it returns is applicable and reaches the task's goal (each candidate is a real
prefix plus a real rollout to the goal), and the same inputs give the same plan.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from explicable.model.simulate import trajectory
from explicable.model.task import Operator, Task
from explicable.synthesis.rollout import Rollouts
from explicable.synthesis.settings import IMPROVE_ROUNDS, IMPROVE_WEIGHTS

#: the rounds of improvement E3 uses (a plan rarely moves more than twice)
ROUNDS = IMPROVE_ROUNDS
#: the private weights of the further rollout policies FF-EXPD's improvement completes
#: with (module docstring)
PRIVATE_WEIGHTS: tuple[float, ...] = IMPROVE_WEIGHTS
#: a candidate must beat the current plan's predicted measure by more than this
EPS = 1e-9


class Labeller(Protocol):
    """What :func:`improve` needs of FF-EXPD's evaluator: the task, the labelling of the
    plan's first item, and the rollout policies whose label scores it shares."""

    task: Task

    def root_payload(self, state: int) -> Any:
        """The model's Viterbi prefix state of the plan's first item in ``state``."""
        ...


@dataclass(frozen=True)
class Improvement:
    """What :func:`improve` found: the plan, its predicted measure, the rounds that moved
    it and the candidates labelled."""

    plan: list[Operator]
    predicted: float
    start: float
    moves: int
    candidates: int


def measure(payload: Any, messages: Any, by: int) -> float:
    """θ̂ (``by`` 0) or β̂ (1) of the prefix ``payload`` followed by a rollout's messages
    (None: the prefix is the whole plan)."""
    if by == 0:
        return payload.finish_theta(messages)
    if messages is None:
        return payload.finish(())[1]
    return payload.finish_messages(messages)[1]


def improve(labeller: Labeller, policies: Sequence[Rollouts], plan: Sequence[Operator],
            bound: float, rounds: int = ROUNDS, by: int = 0, depth: int = 1,
            deadline: float | None = None) -> Improvement:
    """Improve ``plan`` (valid for ``labeller.task``) by one-step deviations completed by
    the rollouts of ``policies``, and by the completions of ``policies[1:]`` from its own
    states (see the module docstring), keeping its cost at most
    ``bound``; ``by``: 0 θ̂, 1 β̂ (the labeller's prefix states must then track β).
    ``deadline`` (a :func:`time.perf_counter` value): no position of the plan is tried
    after it; the round under way moves to the best candidate found so far, and no
    further round starts (an anytime improvement: the plan never gets worse)."""
    task = labeller.task
    current = list(plan)
    first = policies[0]
    states = trajectory(task, current)
    score = _whole(labeller, first, current, states, by)
    start, moves, labelled = score, 0, 0
    late = False
    for _ in range(rounds):
        #: (measure, -cost, -position, position, action, policy) of every candidate
        found: list[tuple[float, float, int, int, tuple[Operator, ...], Rollouts]] = []
        payload = labeller.root_payload(states[0])
        cost = 0
        seen: set[int] = set()
        for i, own in enumerate(current):
            if deadline is not None and time.perf_counter() > deadline:
                late = True
                break
            s = states[i]
            seen.add(s)
            for policy in policies[1:]:   # another policy's completion from here
                got = policy.get(s)
                if got is None or got[0] == 0:
                    continue
                total = cost + (policy.cost(s) or 0)
                if total > bound + EPS:
                    continue
                value = measure(payload, got[1], by)
                labelled += 1
                if value > score + EPS:
                    found.append((value, -total, -i, i, (), policy))
            for op in task.applicable(s):
                if op.index == own.index:
                    continue
                s1 = task.apply(s, op)
                if s1 == s or s1 in seen:
                    continue
                steps = [((op,), s1, payload, cost)]
                if depth > 1:
                    after = payload.extend_scores(first.row(s, op, s1)) \
                        if not task.is_goal(s1) else None
                    if after is not None:
                        for op2 in task.applicable(s1):
                            s2 = task.apply(s1, op2)
                            if s2 != s1 and s2 != s and s2 not in seen:
                                steps.append(((op, op2), s2, after, cost + op.cost))
                for ops, s2, pay, spent in steps:
                    last_op, last_from = ops[-1], s if len(ops) == 1 else s1
                    extended = None   # the prefix and the step, the same for every policy
                    for policy in policies:
                        got = policy.get(s2)
                        if got is None:
                            continue
                        total = spent + last_op.cost + (policy.cost(s2) or 0)
                        if total > bound + EPS:
                            continue
                        if extended is None:  # (the step is the last one at a goal state)
                            extended = pay.extend_scores(
                                first.row(last_from, last_op, s2, last=got[0] == 0))
                        value = measure(extended, got[1], by)
                        labelled += 1
                        if value > score + EPS:
                            found.append((value, -total, -i, i, ops, policy))
            payload = payload.extend_scores(first.row(s, own, states[i + 1]))
            cost += own.cost
        found.sort(key=lambda c: c[:3], reverse=True)
        for value, _, _, i, ops, policy in found:
            end = states[i]
            for op in ops:
                end = task.apply(end, op)
            plan2 = current[:i] + list(ops) + (policy.plan(end) or [])
            if removable(task, plan2) is None:
                current, score, moves = plan2, value, moves + 1
                break
        else:
            break
        if late:
            break
        states = trajectory(task, current)
    return Improvement(current, score, start, moves, labelled)


def removable(task: Task, plan: Sequence[Operator]) -> int | None:
    """The first position ``i`` such that ``plan`` without its action ``i`` is still a plan
    for ``task`` (applicable, reaching the goal), or that starts a loop (the state before
    action ``i`` comes again later: the actions in between can go, e.g. a drop and a pick
    of the same parcel), or None when every action is needed."""
    states = trajectory(task, plan)
    n = len(plan)
    first: dict[int, int] = {}
    loop = None
    for j, s in enumerate(states):
        i = first.setdefault(s, j)
        if i != j and (loop is None or i < loop):
            loop = i
    for i in range(n if loop is None else loop):
        s = states[i]
        for j in range(i + 1, n + 1):
            if s == states[j]:  # the rest of the plan runs as before
                return i
            if j == n:
                if task.is_goal(s):
                    return i
                break
            op = plan[j]
            if s & op.pre != op.pre:
                break
            s = task.apply(s, op)
    return loop


def _whole(labeller: Labeller, rollouts: Rollouts, plan: Sequence[Operator],
           states: Sequence[int], by: int) -> float:
    """The predicted measure of the whole ``plan`` (its rows as the candidates' are)."""
    payload = labeller.root_payload(states[0])
    n = len(plan)
    for i, op in enumerate(plan):
        payload = payload.extend_scores(rollouts.row(states[i], op, states[i + 1],
                                                     last=i == n - 1))
    return measure(payload, None, by)
