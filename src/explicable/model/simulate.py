"""Simulation and validation: apply a plan, get the states, find the first failing step."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from explicable.errors import InputError
from explicable.model.task import Operator, Task


@dataclass(frozen=True)
class Validation:
    """Outcome of :func:`validate`. ``failed_step`` counts from 1; None when valid."""

    valid: bool
    cost: int | None
    failed_step: int | None
    reason: str | None
    states: tuple[int, ...]


def resolve(task: Task, actions: Sequence[str], where: str = "plan",
            lines: Sequence[int] | None = None) -> list[Operator]:
    """The operators named by ``actions``; :class:`InputError` for an unknown one."""
    ops = []
    for i, (name, op) in enumerate(zip(actions, task.plan_operators(actions), strict=True)):
        if op is None:
            line = lines[i] if lines is not None else None
            raise InputError(f"step {i + 1}: {task.why_not_applicable(name, task.init)}",
                             where, line)
        ops.append(op)
    return ops


def trajectory(task: Task, plan: Sequence[Operator | str], where: str = "plan") -> list[int]:
    """The states ``s_0 .. s_N`` the plan passes through (``s_0`` = the initial state).

    Raises :class:`InputError` at the first unknown or inapplicable action.
    """
    result = validate(task, plan, require_goal=False)
    if not result.valid:
        raise InputError(f"step {result.failed_step}: {result.reason}", where)
    return list(result.states)


def validate(task: Task, plan: Sequence[Operator | str | None], require_goal: bool = True
             ) -> Validation:
    """Apply ``plan`` from the initial state; report the first failing step.

    ``None`` entries (or unknown names) in ``plan`` are unknown actions. A name shared by
    several operators (an ``or`` precondition split by the translator) stands for the one
    applicable in the step's state.
    """
    state = task.init
    states = [state]
    cost = 0
    for i, item in enumerate(plan, 1):
        op = task.operator(item, state) if isinstance(item, str) else item
        if op is None:
            reason = task.why_not_applicable(item, state) if isinstance(item, str) \
                else "unknown action"
            return Validation(False, None, i, reason, tuple(states))
        missing = op.pre & ~state
        if missing:
            unmet = ", ".join(task.fact_names(missing))
            return Validation(False, None, i, f"{op.name}: precondition {unmet} does not hold",
                              tuple(states))
        state = task.apply(state, op)
        states.append(state)
        cost += op.cost
    if require_goal and not task.is_goal(state):
        unmet = ", ".join(task.fact_names(task.goal & ~state))
        return Validation(False, None, None, f"the goal is not reached: {unmet} does not hold",
                          tuple(states))
    return Validation(True, cost, None, None, tuple(states))
