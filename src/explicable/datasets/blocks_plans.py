"""Candidate plans for one blocks problem: cost-optimal, unit-cost-optimal, detours.

All plans are made with the project's in-process A* (:mod:`explicable.search.astar`) in the
agent's model (``domain.pddl``). Under the simulated human of spec 3.3 a plan is fully
explicable (``θ = 1``) exactly when each action lowers the unit-cost distance to the goal,
i.e. when it is a unit-cost-optimal plan; so the most explicable plan of least cost is the
cheapest unit-cost-optimal plan, found by A* on lexicographic costs
(``LEX · 1 + cost`` per action). A problem is a *conflict* (its cost-optimal plans are not
the most explicable) when every cost-optimal plan costs less than that plan.
"""

from __future__ import annotations

import dataclasses
import random
from dataclasses import dataclass
from functools import lru_cache

from explicable.domains.blocks.scenario import Scenario
from explicable.domains.blocks.template import agent_task
from explicable.model.task import Operator, Task
from explicable.search import astar

#: the weight of one action in the lexicographic cost (larger than any plan's cost)
LEX = 10_000


@dataclass(frozen=True)
class Candidate:
    """One plan: its kind (``cost-optimal``, ``unit-optimal``, ``detour``), its actions and
    its cost in the agent's model."""

    kind: str
    plan: tuple[str, ...]
    cost: int


@dataclass(frozen=True)
class Analysis:
    """Optimal plans of a problem: ``cost_optimal`` (least cost), ``explicable`` (cheapest of
    the fewest-action plans) and whether the problem is a conflict."""

    cost_optimal: Candidate
    explicable: Candidate

    @property
    def conflict(self) -> bool:
        """True when every cost-optimal plan has an action the human cannot explain."""
        return self.cost_optimal.cost < self.explicable.cost


@lru_cache(maxsize=64)
def _lex_task(task: Task) -> Task:
    ops = tuple(dataclasses.replace(op, cost=LEX + op.cost) for op in task.operators)
    return task.replace(operators=ops)


def _names(plan: list[Operator] | None) -> tuple[str, ...]:
    if plan is None:
        raise ValueError("the blocks problem has no plan")
    return tuple(op.name for op in plan)


def cost_optimal(task: Task, state: int | None = None) -> tuple[str, ...]:
    """A cost-optimal plan from ``state`` (default: the initial state)."""
    t = task if state is None else task.replace(init=state)
    return _names(astar.solve(t).plan)


def explicable_optimal(task: Task, state: int | None = None) -> tuple[str, ...]:
    """The cheapest plan among the plans with fewest actions, from ``state``."""
    lex = _lex_task(task)
    t = lex if state is None else lex.replace(init=state)
    return _names(astar.solve(t).plan)


def plan_cost(task: Task, plan: tuple[str, ...]) -> int:
    return sum(op.cost for op in task.plan_operators(plan))  # type: ignore[union-attr]


def analyse(task: Task) -> Analysis:
    """The cost-optimal and the explicable-optimal plan of ``task``."""
    co = cost_optimal(task)
    ex = explicable_optimal(task)
    return Analysis(Candidate("cost-optimal", co, plan_cost(task, co)),
                    Candidate("unit-optimal", ex, plan_cost(task, ex)))


@lru_cache(maxsize=256)
def analyse_scenario(scenario: Scenario) -> Analysis:
    """:func:`analyse` of the agent task of ``scenario`` (memoized)."""
    return analyse(agent_task(scenario))


def is_conflict(scenario: Scenario) -> bool:
    """True when every cost-optimal plan of ``scenario`` has an inexplicable action.

    Shortcuts: without heavy blocks costs are unit costs; and when the cheapest
    unit-cost-optimal plan lifts no heavy block, its cost (= its length) is a lower bound of
    every plan's cost, so it is cost-optimal too.
    """
    if not scenario.heavy:
        return False
    task = agent_task(scenario)
    ex = explicable_optimal(task)
    if plan_cost(task, ex) == len(ex):
        return False
    return analyse_scenario(scenario).conflict


def detours(task: Task, bases: list[tuple[str, ...]], rng: random.Random, count: int,
            max_steps: int = 2, attempts: int = 40) -> list[Candidate]:
    """Up to ``count`` valid plans with detours: follow a base plan for a random number of
    steps, take 1..``max_steps`` random applicable actions, then finish with a cost-optimal
    or an explicable-optimal plan from there. Distinct from each other and from ``bases``."""
    seen = set(bases)
    out: list[Candidate] = []
    for _ in range(attempts):
        if len(out) >= count:
            break
        base = bases[rng.randrange(len(bases))]
        cut = rng.randrange(len(base))
        state = task.init
        prefix = list(base[:cut])
        for op in task.plan_operators(prefix):
            state = task.apply(state, op)  # type: ignore[arg-type]
        for _ in range(rng.randint(1, max_steps)):
            ops = sorted(task.applicable(state), key=lambda o: o.name)
            op = ops[rng.randrange(len(ops))]
            prefix.append(op.name)
            state = task.apply(state, op)
            if task.is_goal(state):
                break
        if task.is_goal(state):
            rest: tuple[str, ...] = ()
        elif rng.random() < 0.5:
            rest = cost_optimal(task, state)
        else:
            rest = explicable_optimal(task, state)
        plan = tuple(prefix) + rest
        if plan in seen:
            continue
        seen.add(plan)
        out.append(Candidate("detour", plan, plan_cost(task, plan)))
    return out


def candidates(task: Task, rng: random.Random, n_detours: int = 4) -> list[Candidate]:
    """The labelled plans of one training problem: the cost-optimal plan, the cheapest
    unit-cost-optimal plan, A*'s unit-cost plan when it differs, and detours."""
    info = analyse(task)
    out = [info.cost_optimal]
    if info.explicable.plan != info.cost_optimal.plan:
        out.append(info.explicable)
    unit = _names(astar.solve(task, unit=True).plan)
    if unit not in {c.plan for c in out}:
        out.append(Candidate("unit-optimal", unit, plan_cost(task, unit)))
    out.extend(detours(task, [c.plan for c in out], rng, n_detours))
    return out
