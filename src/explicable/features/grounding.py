"""A dataset record's grounded task and public goal (:func:`ground_record`), fast for the
built-in domains: all rover scenarios of a grid share one template task, all blocks
problems with the same block names and height another, so they also share the per-task
feature caches."""

from __future__ import annotations

import copy
import json
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from explicable.domains import domain_text
from explicable.domains.blocks import scenario as blocks_scenario
from explicable.domains.blocks import template as blocks_template
from explicable.domains.rover import scenario as rover_scenario
from explicable.domains.rover import template as rover_template
from explicable.errors import InputError
from explicable.model.ground import ground_texts
from explicable.model.task import Task, iter_bits


@lru_cache(maxsize=4096)
def rover_task(scenario_json: str) -> Task:
    """A rover record's task: its grid's template task with the scenario's initial state
    and agent goal (what ``scenario_task(..., goal="agent")`` builds, with the initial
    state from :func:`_fast_state`)."""
    sc = rover_scenario.Scenario.from_json(json.loads(scenario_json))
    tpl = rover_template.template_task(tuple(sc.grid))
    return _with_problem(tpl, _fast_state(tpl, rover_scenario.init_atoms(sc)),
                         tpl.goal_from_atoms(rover_scenario.agent_goal(sc)))


def _with_problem(tpl: Task, init: int, goal: int) -> Task:
    """``tpl.replace(init=init, goal=goal)`` without rebuilding the lookup tables that
    ``Task`` derives from its facts and operators (they are the template's, so the copy
    shares them; a test checks every field against ``replace``)."""
    task = copy.copy(tpl)
    task.init, task.goal = init, goal
    return task


@lru_cache(maxsize=16)
def _state_table(tpl: Task) -> tuple[dict[str, int], int]:
    """For :func:`_fast_state`: each fluent fact's index by name and the state of the
    default facts (each variable's first ``(not …)``/``(none-of …)`` value), or -1 when a
    variable has no default value."""
    index = {name: f for f, name in enumerate(tpl.facts)}
    default = 0
    for v, mask in enumerate(tpl.var_masks):
        if v in tpl.derived_vars:
            continue
        values = [f for f in iter_bits(mask)
                  if tpl.facts[f].startswith(("(not ", "(none-of "))]
        if not values:
            return index, -1
        default |= 1 << values[0]
    return index, default


def _fast_state(tpl: Task, atoms: Sequence[str]) -> int:
    """``tpl.state_from_atoms(atoms)`` for atoms written as the template's facts are
    (``(at l0)``), from a table built once per template; anything else -- another
    spelling, a static atom, two values of one variable -- goes to ``state_from_atoms``,
    which also reports the errors."""
    index, state = _state_table(tpl)
    if state < 0:
        return tpl.state_from_atoms(atoms)
    fv, vm = tpl.fact_var, tpl.var_masks
    seen = 0
    for a in atoms:
        f = index.get(a)
        if f is None:
            return tpl.state_from_atoms(atoms)
        m = vm[fv[f]]
        if seen & m and not state >> f & 1:
            return tpl.state_from_atoms(atoms)
        seen |= m
        state = (state & ~m) | (1 << f)
    return tpl.evaluate_axioms(state)


@lru_cache(maxsize=4096)
def blocks_task(scenario_json: str) -> Task:
    """A blocks record's task for features: the template of its block names and height
    with the record's initial state. Features use the human's unit costs, so the agent's
    lifting costs are left out, and all problems with the same names and height share
    the template's operators (and so the per-task caches, e.g. exact distances)."""
    sc = blocks_scenario.Scenario.from_json(json.loads(scenario_json))
    template = blocks_template.template_task(tuple(sc.blocks), sc.height)
    return template.replace(init=template.state_from_atoms(blocks_scenario.initial_atoms(sc)))


#: the problem name under which records' problems are grounded (errors name the record)
_PROBLEM = "record problem"


def ground_record(record: Any, base_dir: str | Path | None = None) -> tuple[Task, int]:
    """The grounded task of a record (its ``problem``, i.e. the agent's goal ``G'``) and the
    public goal's bit set (``record.public_goal``; the problem's goal when it is empty).

    Records of a domain in :data:`SCENARIO_TASKS` with a ``scenario`` use that domain's
    fast template task (rover: of the grid; blocks: of the block names and height); others
    are grounded from ``domain`` + ``problem`` (cached on the texts).
    """
    fast = SCENARIO_TASKS.get(record.domain)
    if fast is not None and isinstance(record.scenario, dict):
        try:
            task = fast(json.dumps(record.scenario, sort_keys=True))
        except InputError as exc:
            if exc.where is not None:
                raise
            raise type(exc)(f"record {record.id!r}: {exc.message}") from None
    else:
        if not record.problem:
            raise InputError(f"record {record.id!r} has no 'problem' (PDDL text); features "
                             "need it")
        # one name for every record's problem, so the records of one problem (candidate
        # plans, a dataset's plans) share one grounding (cached on the texts and names) and
        # so the per-task caches of the features; errors name the record
        try:
            task = ground_texts(domain_text(record.domain, base_dir), record.problem,
                                domain_name=str(record.domain), problem_name=_PROBLEM)
        except InputError as exc:
            if exc.where != _PROBLEM:
                raise
            # no file of its own: the dataset's reader names its file and line
            at = f" line {exc.line}" if exc.line is not None else ""
            raise type(exc)(f"record {record.id!r}: problem{at}: {exc.message}") from None
    try:
        goal = task.goal_from_atoms(record.public_goal) if record.public_goal else task.goal
    except InputError as exc:
        raise InputError(f"record {record.id!r}: public goal: {exc.message}") from None
    return task, goal


#: domain name -> the task of a record's scenario (its JSON, keys sorted): the built-in
#: domains' template tasks
SCENARIO_TASKS: dict[str, Callable[[str], Task]] = {"rover": rover_task, "blocks": blocks_task}


def clear() -> None:
    """Forget the records' tasks."""
    rover_task.cache_clear()
    blocks_task.cache_clear()
