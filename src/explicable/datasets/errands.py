"""Datasets of the E7 domains (``household``, ``warehouse``, ``building``): random
scenarios, varied plans for the agent's goal ``G'``, labels of the model-based human.

A record's plan is FF's plan for ``G'`` after a short random prefix (0, 1 or 2 random
applicable actions, uniformly), so the data hold both FF's interleavings of the hidden
errands and a few plain detours. The labels are the model-based human's (spec 3.4,
:class:`explicable.datasets.labeller.ModelBasedLabeller`) in the domain's human view, with
one task per goal predicate (the domain's ``TASK_OF``); the record keeps that mapping as
``task_goals``, so ``explicable label model`` relabels it the same way.

Record ``i`` of a dataset with seed ``S`` depends only on ``(domain, S, i)``.
"""

from __future__ import annotations

import random
from collections.abc import Sequence

from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains import errands
from explicable.domains.errands import Scenario
from explicable.errors import InputError, NoPlanError
from explicable.labels.records import Record
from explicable.model.ground import ground_texts
from explicable.model.task import Task
from explicable.search import ff

#: the most random actions before FF's plan
MAX_PREFIX = 2


def agent_task(scenario: Scenario) -> Task:
    """The grounded task of ``scenario`` with the agent's goal ``G'`` (agent's costs)."""
    return ground_texts(errands.domain_text(scenario.domain), errands.problem_pddl(scenario),
                        domain_name=scenario.domain, problem_name=f"{scenario.domain} problem")


def task_goals(domain: str) -> dict[str, str]:
    """Task -> the goal predicate it names (the records' ``task_goals``)."""
    mod = errands.domain_module(domain)
    return {task: pred for pred, task in mod.TASK_OF.items()}


def labeller(scenario: Scenario) -> ModelBasedLabeller:
    """The model-based human of ``scenario``: the domain's human view, the public goal,
    one task per goal predicate."""
    specs = [f"{pred}={task}" for task, pred in task_goals(scenario.domain).items()]
    return ModelBasedLabeller(errands.domain_text(scenario.domain, human=True),
                              errands.problem_pddl(scenario), specs,
                              goal_atoms=list(scenario.public),
                              domain_name=f"{scenario.domain} (human's view)",
                              problem_name=f"{scenario.domain} problem")


def make_record(rid: str, scenario: Scenario, plan: Sequence[str], labels=None,
                source: str = "simulated") -> Record:
    """The dataset record of a plan for ``scenario`` (goal ``G'``)."""
    mod = errands.domain_module(scenario.domain)
    return Record(id=rid, domain=scenario.domain, plan=list(plan), tasks=list(mod.TASKS),
                  problem=errands.problem_pddl(scenario),
                  scenario=scenario.to_json(), public_goal=list(scenario.public),
                  labels=None if labels is None else list(labels), source=source,
                  score=None, extra={"task_goals": task_goals(scenario.domain)})


def varied_plan(task: Task, rng: random.Random, max_prefix: int = MAX_PREFIX) -> list[str]:
    """FF's plan for ``task`` after ``0..max_prefix`` random applicable actions (a prefix
    from which FF finds no plan is dropped)."""
    n = rng.randint(0, max_prefix)
    state, prefix = task.init, []
    for _ in range(n):
        ops = sorted(task.applicable(state), key=lambda o: o.index)
        if not ops or task.is_goal(state):
            break
        op = rng.choice(ops)
        state = task.apply(state, op)
        prefix.append(op.name)
    if prefix:
        result = ff.solve(task.replace(init=state))
        if result.plan is not None:
            return prefix + [op.name for op in result.plan]
    result = ff.solve(task)
    if result.plan is None:
        raise NoPlanError("FF found no plan for an E7 scenario")
    return [op.name for op in result.plan]


def record_rng(domain: str, seed: int, index: int) -> random.Random:
    return random.Random(f"explicable-e7/{domain}/{seed}/{index}")


def generate_record(domain: str, index: int, max_hidden: int, min_hidden: int = 1,
                    seed: int = 0) -> Record:
    """Record ``index`` of the ``domain`` dataset with these settings."""
    most = errands.domain_module(domain).MAX_HIDDEN
    if not 0 <= min_hidden <= max_hidden <= most:
        raise InputError(f"{domain}: need 0 <= min-hidden <= max-hidden <= {most}, not "
                         f"{min_hidden}..{max_hidden}")
    rng = record_rng(domain, seed, index)
    scenario = errands.generate(domain, rng, rng.randint(min_hidden, max_hidden))
    plan = varied_plan(agent_task(scenario), rng)
    labels = labeller(scenario).label(plan)
    return make_record(f"{domain}-{seed}-{index:06d}", scenario, plan, labels)


def generate(domain: str, count: int, max_hidden: int = 3, min_hidden: int = 1,
             seed: int = 0) -> list[Record]:
    """``count`` labelled plans of ``domain`` with ``min_hidden..max_hidden`` hidden
    errands each."""
    return [generate_record(domain, i, max_hidden, min_hidden, seed) for i in range(count)]
