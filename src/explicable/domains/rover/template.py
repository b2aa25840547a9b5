"""Fast grounded tasks for rover scenarios: one template task per grid size.

Grounding a problem with Fast Downward's translator takes tens of milliseconds, too slow
for thousands of scenarios. All scenarios of one grid size share the objects, the static
``adj`` atoms and hence the ground actions; they differ only in the initial state and the
goal. So one *template* problem per grid is grounded (and cached) and each scenario's task
is ``template.replace(init=..., goal=...)``.

The template must make every ground action and every value of every finite-domain variable
reachable, or the translator drops it: its initial state has a resource and an empty
storage on every cell (so no invariant merges ``loaded``/``resource-at``/``stored`` the way
a single-resource problem would), and it is translated with ``--keep-unreachable-facts`` so
the "neither empty storage nor stored" value of each cell's storage variable (a cell that is
no storage) is kept.
"""

from __future__ import annotations

from functools import lru_cache

from explicable.domains import domain_text
from explicable.domains.rover.scenario import (
    Scenario,
    agent_goal,
    init_atoms,
    problem_from_atoms,
    public_goal,
)
from explicable.model.ground import ground_texts
from explicable.model.task import Task


def template_problem(grid: tuple[int, int]) -> str:
    """The PDDL text of the template problem of a ``W x H`` grid."""
    w, h = grid
    cells = [f"l{i}" for i in range(w * h)]
    init = (["(at l0)"] + [f"(resource-at {c})" for c in cells]
            + [f"(storage-empty {c})" for c in cells])
    goal = ([f"(stored {c})" for c in cells] + [f"(observed {c})" for c in cells]
            + [f"(visited {c})" for c in cells])
    return problem_from_atoms(grid, init, goal, f"rover-template-{w}x{h}")


@lru_cache(maxsize=16)
def template_task(grid: tuple[int, int]) -> Task:
    """The grounded template task of a grid (cached per grid size)."""
    return ground_texts(domain_text("rover"), template_problem(grid),
                        domain_name="rover domain", problem_name="rover template",
                        keep_unreachable_facts=True)


def scenario_task(scenario: Scenario, goal: str = "agent") -> Task:
    """The grounded task of ``scenario`` with goal ``G'`` (``agent``) or ``G`` (``public``)."""
    if goal not in ("agent", "public"):
        raise ValueError(f"goal must be 'agent' or 'public', not {goal!r}")
    tpl = template_task(tuple(scenario.grid))
    atoms = agent_goal(scenario) if goal == "agent" else public_goal(scenario)
    return tpl.replace(init=tpl.state_from_atoms(init_atoms(scenario)),
                       goal=tpl.goal_from_atoms(atoms))
