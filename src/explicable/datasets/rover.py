"""Simulated rover datasets: random scenarios, plans for ``G'``, ground-truth labels.

Record ``i`` of a dataset with seed ``S`` depends only on ``(S, i)`` (its own random
generator), so records can be made in any order or in parallel and the same seed always
gives the same bytes.
"""

from __future__ import annotations

import random
from collections.abc import Iterator

from explicable.datasets.rover_human import Labeller
from explicable.domains.rover.scenario import (
    TASKS,
    Scenario,
    generate_scenario,
    problem_pddl,
    public_goal,
)
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import initial_state
from explicable.domains.rover.template import scenario_task
from explicable.errors import InputError, NoPlanError
from explicable.labels.records import Record
from explicable.search import ff

PLANNERS = ("ff", "optimal")


def record_rng(seed: int, index: int) -> random.Random:
    """The random generator of record ``index`` of a dataset with ``seed``."""
    return random.Random(f"explicable-rover/{seed}/{index}")


def plan_for(scenario: Scenario, planner: str = "ff", rng: random.Random | None = None,
             solver: Solver | None = None) -> list[str]:
    """A plan for the agent goal ``G'``: the project's FF, or (``optimal``) an optimal plan
    drawn uniformly at random with ``rng``."""
    if planner == "ff":
        result = ff.solve(scenario_task(scenario, "agent"))
        if result.plan is None:
            raise NoPlanError(f"FF found no plan for the scenario {scenario.to_json()}")
        return [op.name for op in result.plan]
    if planner == "optimal":
        solver = solver or Solver(scenario.grid)
        return solver.random_optimal_plan(initial_state(scenario), rng or random.Random(0),
                                          "agent")
    raise InputError(f"unknown planner {planner!r} (choose from {', '.join(PLANNERS)})")


def make_record(index: int, scenario: Scenario, plan: list[str], labels=None,
                source: str = "simulated") -> Record:
    """The dataset record of a labelled rover plan."""
    rid = f"rover-{index:06d}"
    return Record(id=rid, domain="rover", plan=list(plan), tasks=list(TASKS),
                  problem=problem_pddl(scenario, "agent", name=rid),
                  scenario=scenario.to_json(), public_goal=public_goal(scenario),
                  labels=labels, source=source, score=None)


def generate_record(index: int, max_hidden: int = 3, min_hidden: int = 1, seed: int = 0,
                    grid: tuple[int, int] = (4, 4), planner: str = "ff") -> Record:
    """Record ``index`` of the dataset with these settings."""
    rng = record_rng(seed, index)
    scenario = generate_scenario(rng, max_hidden, min_hidden, grid)
    solver = Solver(scenario.grid)
    plan = plan_for(scenario, planner, rng, solver)
    labels = Labeller(scenario, solver).label(plan)
    return make_record(index, scenario, plan, labels)


def iter_records(count: int, max_hidden: int = 3, min_hidden: int = 1, seed: int = 0,
                 grid: tuple[int, int] = (4, 4), planner: str = "ff", start: int = 0
                 ) -> Iterator[Record]:
    """Records ``start .. start+count-1``, one at a time."""
    if count < 0:
        raise InputError(f"--count must be >= 0, not {count}")
    if planner not in PLANNERS:
        raise InputError(f"unknown planner {planner!r} (choose from {', '.join(PLANNERS)})")
    for i in range(start, start + count):
        yield generate_record(i, max_hidden, min_hidden, seed, grid, planner)


def generate(count: int, max_hidden: int = 3, min_hidden: int = 1, seed: int = 0,
             grid: tuple[int, int] = (4, 4), planner: str = "ff") -> list[Record]:
    """``count`` labelled rover plans (spec 3.1, 3.2): ids ``rover-000000`` on."""
    return list(iter_records(count, max_hidden, min_hidden, seed, grid, planner))
