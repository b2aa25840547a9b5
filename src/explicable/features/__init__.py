"""Feature extraction for the CRF (spec section 4).

A plan ``a_0 … a_N`` becomes ``N + 1`` feature dicts (``{attribute: value}``, the item
format of python-crfsuite). Which extractors run is a :class:`FeatureConfig` -- a list of
families (``plan``, ``progress``, ``action``, ``interaction``) or single extractor names,
written ``"plan,progress"`` and stored in the model file.

Entry points:

* :func:`extract_sequence` -- the items of a dataset record (grounds it, cached);
* :class:`Featurizer` -- the items of any operator sequence of a grounded task, including
  the incremental ``first``/``step`` and the state-free :meth:`Featurizer.suffix` for the
  relaxed-plan suffix of FF-EXPD; :func:`extract_suffix` is its functional form;
* :func:`tail_augmenter` -- the CRF training hook (``LabelModel.fit(records,
  augment=...)``) that adds copies of each plan whose last ``k`` actions carry only the
  state-free features, so the model learns to label such sequences.

The protocol for plug-in extractors is in :mod:`explicable.features.base`.
"""

from __future__ import annotations

import copy
import json
import random
import zlib
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.features.base import (
    FAMILIES,
    Extractor,
    FeatureContext,
    Features,
    Slot,
    TaskCache,
    check_items,
    get_extractor,
    register_extractor,
    registered,
)
from explicable.features.plan import ActionFeatures, StateFeatures
from explicable.features.progress import GOAL_MODELS, ProgressFeatures
from explicable.heuristics import index as relaxation_index_cache
from explicable.model.task import Operator, Task, iter_bits

__all__ = [
    "FAMILIES", "Extractor", "FeatureConfig", "FeatureContext", "Featurizer", "Features",
    "NOSTATE", "clear_caches", "extract_sequence", "extract_suffix", "featurizer_for",
    "ground_record", "register_extractor", "registered", "tail_augmenter",
]

register_extractor("plan.action", ActionFeatures, "plan")
register_extractor("plan.state", StateFeatures, "plan")
register_extractor("progress", ProgressFeatures, "progress")
register_extractor("progress.relaxed", lambda: ProgressFeatures(exact=False))

#: the feature every state-free item carries (a relaxed-plan suffix action)
NOSTATE = "nostate"

DEFAULT = "plan,progress"


@dataclass(frozen=True)
class FeatureConfig:
    """Which extractors run: family or extractor names, in order (duplicates dropped)."""

    families: tuple[str, ...] = ("plan", "progress")

    @classmethod
    def parse(cls, spec: str | Sequence[str] | FeatureConfig) -> FeatureConfig:
        """From ``"plan,progress"``, a list of names, or a config; :class:`InputError` for
        an unknown name."""
        if isinstance(spec, FeatureConfig):
            return spec
        return _parse(spec if isinstance(spec, str) else ",".join(spec))

    def extractor_names(self) -> list[str]:
        """The extractor names of the configuration, in order."""
        out: list[str] = []
        for fam in self.families:
            for name in FAMILIES.get(fam, [fam]):
                if name not in out:
                    out.append(name)
        return out

    def to_json(self) -> dict[str, Any]:
        return {"families": list(self.families)}

    @classmethod
    def from_json(cls, obj: Any) -> FeatureConfig:
        if not isinstance(obj, dict) or not isinstance(obj.get("families"), list):
            raise InputError("a feature configuration must be {\"families\": [names]}")
        return cls.parse(obj["families"])

    def __str__(self) -> str:
        return ",".join(self.families)


@lru_cache(maxsize=64)
def _parse(spec: str) -> FeatureConfig:
    names: list[str] = []
    for part in spec.split(","):
        p = part.strip()
        if p and p not in names:
            names.append(p)
    if not names:
        raise InputError("no feature families given (e.g. --features plan,progress)")
    known = set(FAMILIES) | set(registered())
    for n in names:
        if n not in known:
            raise InputError(f"unknown feature family or extractor {n!r} (known: "
                             + ", ".join(sorted(known)) + ")")
    return FeatureConfig(tuple(names))


# -- grounding --------------------------------------------------------------------------

_TASK_CACHES: dict[int, TaskCache] = {}


def clear_caches(problems_only: bool = False) -> None:
    """Forget the cached tasks and feature precomputation. With ``problems_only``, keep
    what depends only on a task's operators (shared by every problem of a template, like
    the template task itself) and forget everything that depends on a problem's initial
    state or goal: the state of the process when it meets a new problem of a known grid
    (for benchmarks and tests)."""
    _rover_task.cache_clear()
    _blocks_task.cache_clear()
    if not problems_only:
        _TASK_CACHES.clear()
        relaxation_index_cache.clear()
        return
    for cache in _TASK_CACHES.values():
        cache.clear_problems()


def clear_state_caches() -> None:
    """Forget the per-state summaries of the progress features but keep the per-task and
    per-goal precomputation (relevance analysis, exact distances): the state of the process
    when it meets a new plan of a known task (for benchmarks)."""
    for cache in _TASK_CACHES.values():
        if GOAL_MODELS in cache:
            for gm in cache.get(GOAL_MODELS).values():
                gm.cache.clear()


def task_cache(task: Task) -> TaskCache:
    """The :class:`~explicable.features.base.TaskCache` of ``task``: it lives as long as
    the task's operators (shared by tasks that differ only in init/goal, e.g. all rover
    scenarios of one grid)."""
    key = id(task.operators)
    cache = _TASK_CACHES.get(key)
    if cache is None or cache.task.operators is not task.operators:
        if len(_TASK_CACHES) > 256:
            _TASK_CACHES.clear()
        cache = _TASK_CACHES[key] = TaskCache(task)
    return cache


@lru_cache(maxsize=4096)
def _rover_task(scenario_json: str) -> Task:
    """A rover record's task: its grid's template task with the scenario's initial state
    and agent goal (what ``scenario_task(..., goal="agent")`` builds, with the initial
    state from :func:`_fast_state`)."""
    from explicable.domains.rover.scenario import Scenario, agent_goal, init_atoms
    from explicable.domains.rover.template import template_task

    sc = Scenario.from_json(json.loads(scenario_json))
    tpl = template_task(tuple(sc.grid))
    return _with_problem(tpl, _fast_state(tpl, init_atoms(sc)),
                         tpl.goal_from_atoms(agent_goal(sc)))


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
def _blocks_task(scenario_json: str) -> Task:
    """A blocks record's task for features: the template of its block names and height
    with the record's initial state. Features use the human's unit costs, so the agent's
    lifting costs are left out, and all problems with the same names and height share
    the template's operators (and so the per-task caches, e.g. exact distances)."""
    from explicable.domains.blocks.scenario import Scenario, initial_atoms
    from explicable.domains.blocks.template import template_task

    sc = Scenario.from_json(json.loads(scenario_json))
    template = template_task(tuple(sc.blocks), sc.height)
    return template.replace(init=template.state_from_atoms(initial_atoms(sc)))


def ground_record(record: Any, base_dir: str | Path | None = None) -> tuple[Task, int]:
    """The grounded task of a record (its ``problem``, i.e. the agent's goal ``G'``) and the
    public goal's bit set (``record.public_goal``; the problem's goal when it is empty).

    Rover and blocks records with a ``scenario`` use the fast template task of their grid
    (block names and height); others are grounded from ``domain`` + ``problem`` (cached on
    the texts).
    """
    from explicable.domains import domain_text
    from explicable.model.ground import ground_texts

    if record.domain == "rover" and isinstance(record.scenario, dict):
        task = _rover_task(json.dumps(record.scenario, sort_keys=True))
    elif record.domain == "blocks" and isinstance(record.scenario, dict):
        task = _blocks_task(json.dumps(record.scenario, sort_keys=True))
    else:
        if not record.problem:
            raise InputError(f"record {record.id!r} has no 'problem' (PDDL text); features "
                             "need it")
        task = ground_texts(domain_text(record.domain, base_dir), record.problem,
                            domain_name=str(record.domain), problem_name=f"record {record.id}")
    try:
        goal = task.goal_from_atoms(record.public_goal) if record.public_goal else task.goal
    except InputError as exc:
        raise InputError(f"record {record.id!r}: public goal: {exc.message}") from None
    return task, goal


# -- featurizer ---------------------------------------------------------------------------

class Featurizer:
    """The items of operator sequences of one grounded task with one public goal."""

    def __init__(self, task: Task, goal: int, config: str | Sequence[str] | FeatureConfig = DEFAULT):
        self.task = task
        self.goal = goal
        self.config = FeatureConfig.parse(config)
        self.cache = task_cache(task)
        self.extractors: list[Extractor] = []
        for name in self.config.extractor_names():
            try:
                self.extractors.append(get_extractor(name))
            except KeyError:
                raise InputError(f"unknown feature extractor {name!r}") from None
        self.state_free = [e for e in self.extractors if not e.needs_state]
        self.stateful = [e for e in self.extractors if e.needs_state]
        self._step_fast = [(e, getattr(e, "step_scores", None)) for e in self.extractors]

    def states(self, ops: Sequence[Operator], init: int | None = None,
               where: str = "plan") -> list[int]:
        """``s_0 … s_N`` of ``ops`` from ``init`` (default the task's initial state)."""
        task = self.task
        state = task.init if init is None else init
        out = [state]
        for i, op in enumerate(ops, 1):
            if state & op.pre != op.pre:
                raise InputError(f"step {i}: {task.why_not_applicable(op.name, state)}", where)
            state = task.apply(state, op)
            out.append(state)
        return out

    def items(self, ops: Sequence[Operator], states: Sequence[int], record: Any = None
              ) -> list[Features]:
        """The ``len(ops) + 1`` items; ``states`` covers ``a_0 … a_t`` (``t + 1`` states,
        ``t <= len(ops)``): the actions after ``a_t`` get only the state-free features and
        the :data:`NOSTATE` marker."""
        n = len(ops) + 1
        t = len(states)
        if not 1 <= t <= n:
            raise ValueError(f"{t} states for {n} items")
        out: list[Features] = [{} for _ in range(n)]
        ctx = FeatureContext(self.task, self.goal, ops, states, self.cache, record)
        for ex in self.state_free:
            got = ex.extract(ctx)
            check_items(ex, got, n)
            for item, f in zip(out, got, strict=True):
                item.update(f)
        if self.stateful:
            sctx = ctx if t == n else FeatureContext(self.task, self.goal, ops[: t - 1],
                                                     states, self.cache, record)
            for ex in self.stateful:
                got = ex.extract(sctx)
                check_items(ex, got, t)
                for item, f in zip(out, got, strict=False):
                    item.update(f)
        for item in out[t:]:
            item[NOSTATE] = 1.0
        return out

    def step_scores(self, op: Operator, before: int, after: int, decoder: Any) -> Any:
        """The label scores (``decoder``'s :meth:`~ViterbiDecoder.item_scores`) of
        :meth:`step`'s item (not a plan's last action), summed per extractor: an extractor
        with a ``step_scores(context, decoder)`` method gives its own part (e.g. from scores
        it keeps in ``decoder.memo``, as ``progress`` does), the others their features'.
        Equal to the scores of the whole item up to the order of the sum, as long as no two
        extractors emit the same feature (the built-in ones do not)."""
        ctx = FeatureContext(self.task, self.goal, [op], [before, after], self.cache)
        total = None
        for ex, fast in self._step_fast:
            if fast is not None:
                part = fast(ctx, decoder)
            else:
                got = ex.extract(ctx)
                check_items(ex, got, 2)
                item = dict(got[1])
                item.pop("END", None)
                part = decoder.item_scores(item)
            total = part if total is None else total + part
        if total is None:
            return decoder.item_scores({})
        return total

    def plan_items(self, ops: Sequence[Operator], record: Any = None) -> list[Features]:
        """The items of a plan from the initial state (all actions with states)."""
        return self.items(ops, self.states(ops), record)

    def suffix(self, ops: Sequence[Operator], end: bool = True) -> list[Features]:
        """State-free items of ``ops`` (no ``a_0``), e.g. a relaxed plan after the current
        state; ``end`` marks the last one as the plan's last action."""
        if not ops:
            return []
        ctx = FeatureContext(self.task, self.goal, ops, [], self.cache)
        out: list[Features] = [{NOSTATE: 1.0} for _ in ops]
        for ex in self.state_free:
            got = ex.extract(ctx)
            check_items(ex, got, len(ops) + 1)
            for item, f in zip(out, got[1:], strict=True):
                item.update(f)
        if not end:
            for item in out:
                item.pop("END", None)
        return out

    def first(self, state: int | None = None) -> Features:
        """The item of ``a_0`` in ``state`` (default the initial state)."""
        s = self.task.init if state is None else state
        return self.items([], [s])[0]

    def step(self, op: Operator, before: int, after: int, last: bool = False) -> Features:
        """The item of one action from ``before`` to ``after`` (incremental labelling);
        ``last`` marks it as the plan's last action."""
        item = self.items([op], [before, after])[1]
        if not last:
            item.pop("END", None)
        return item


def featurizer_for(task: Task, goal: int, config: str | Sequence[str] | FeatureConfig = DEFAULT
                   ) -> Featurizer:
    """A (cached) :class:`Featurizer` for a task, goal and configuration."""
    featurizers = task_cache(task).get(FEATURIZERS)
    key = (goal, str(FeatureConfig.parse(config)))
    fz = featurizers.get(key)
    if fz is None or fz.task is not task:
        fz = featurizers[key] = Featurizer(task, goal, config)
    return fz


#: the featurizers of a task, by (public goal, configuration)
FEATURIZERS: Slot[dict[tuple[int, str], Featurizer]] = Slot("featurizers", lambda task: {})


def _resolve(task: Task, record: Any) -> list[Operator]:
    ops = []
    for i, (name, op) in enumerate(zip(record.plan, task.plan_operators(record.plan),
                                       strict=True), 1):
        if op is None:
            raise InputError(f"record {record.id!r}: step {i}: "
                             f"{task.why_not_applicable(name, task.init)}")
        ops.append(op)
    return ops


def extract_sequence(record: Any, config: str | Sequence[str] | FeatureConfig = DEFAULT,
                     task: Task | None = None, goal: int | None = None,
                     base_dir: str | Path | None = None) -> list[Features]:
    """The ``N + 1`` items of a record's plan (``a_0`` first).

    ``task``/``goal`` default to :func:`ground_record`'s; an action that is unknown or not
    applicable raises :class:`InputError` naming the record and step.
    """
    if task is None:
        task, g = ground_record(record, base_dir)
        goal = g if goal is None else goal
    elif goal is None:
        goal = task.goal_from_atoms(record.public_goal) if record.public_goal else task.goal
    fz = featurizer_for(task, goal, config)
    ops = _resolve(task, record)
    try:
        states = fz.states(ops)
    except InputError as exc:
        raise InputError(f"record {record.id!r}: {exc.message}") from None
    return fz.items(ops, states, record)


def extract_suffix(ops: Sequence[Operator], config: str | Sequence[str] | FeatureConfig,
                   task: Task, goal: int | None = None, end: bool = True) -> list[Features]:
    """The state-free items of ``ops`` (see :meth:`Featurizer.suffix`)."""
    return featurizer_for(task, task.goal if goal is None else goal, config).suffix(ops, end)


def tail_augmenter(config: str | Sequence[str] | FeatureConfig = DEFAULT, copies: int = 1,
                   seed: int = 0, base_dir: str | Path | None = None
                   ) -> Callable[[Any, Sequence[Features], Sequence[Any]],
                                 Iterator[tuple[list[Features], list[Any]]]]:
    """The training hook of ``LabelModel.fit(records, augment=...)``: for each record,
    ``copies`` extra sequences whose last ``k`` actions (``k`` uniform in ``1..N``, seeded by
    ``seed`` and the record id) carry only the state-free features, with the record's own
    labels."""
    cfg = FeatureConfig.parse(config)

    def augment(record: Any, items: Sequence[Features], labels: Sequence[Any]
                ) -> Iterator[tuple[list[Features], list[Any]]]:
        n = len(items) - 1
        if n < 1 or copies < 1:
            return
        rng = random.Random(seed * 1_000_003 + zlib.crc32(record.id.encode("utf-8")))
        task, goal = ground_record(record, base_dir)
        fz = featurizer_for(task, goal, cfg)
        ops = _resolve(task, record)
        free = fz.suffix(ops)
        for _ in range(copies):
            k = rng.randint(1, n)
            yield list(items[: n + 1 - k]) + free[n - k:], list(labels)

    return augment
