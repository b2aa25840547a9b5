"""Template grounding of the blocks world: one grounded task per set of block names and
height, reused by every scenario with those names (the blocks analogue of
:mod:`explicable.domains.rover.template`)."""

from __future__ import annotations

import dataclasses
from functools import lru_cache

from explicable.domains.blocks.scenario import (
    Scenario,
    domain_text,
    initial_atoms,
    problem_pddl,
)
from explicable.model.ground import ground_texts
from explicable.model.task import Task


def agent_task(scenario: Scenario) -> Task:
    """The grounded agent task of ``scenario`` (the same task as grounding
    ``problem_pddl(scenario)`` with ``domain.pddl``, but faster).

    Grounding takes most of the time of analysing a small problem, so one template per set
    of block names and height is grounded (all blocks light, on the table) and reused: the
    lifting costs are set per block and the initial state is made from the scenario's
    atoms. Tests check this against direct grounding.
    """
    template = template_task(tuple(scenario.blocks), scenario.height)
    ops = tuple(
        dataclasses.replace(op, cost=scenario.lift_cost(op.args[0]))
        if op.schema in ("pick-up", "unstack") else op
        for op in template.operators)
    return template.replace(init=template.state_from_atoms(initial_atoms(scenario)),
                            operators=ops)


@lru_cache(maxsize=32)
def template_task(blocks: tuple[str, ...], height: int) -> Task:
    """The grounded task of ``blocks`` (all light, on the table) with stacks of at most
    ``height``: the operators every scenario with these names and height shares."""
    flat = Scenario(tuple((b,) for b in blocks), frozenset(), height)
    return ground_texts(domain_text(), problem_pddl(flat))
