"""The items of a plan: :class:`Featurizer` runs a configuration's extractors over any
operator sequence of a grounded task (including the incremental ``first``/``step``, the
state-free :meth:`Featurizer.suffix` of FF-EXPD's completions and the per-step label scores
of :meth:`Featurizer.step_scores`); :func:`extract_sequence` gives a dataset record's."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.features.base import (
    Extractor,
    FeatureContext,
    Features,
    Slot,
    check_items,
    get_extractor,
)
from explicable.features.cache import task_cache
from explicable.features.config import DEFAULT, FeatureConfig
from explicable.features.grounding import ground_record
from explicable.model.task import Operator, Task

#: the feature every state-free item carries (a relaxed-plan suffix action)
NOSTATE = "nostate"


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
        #: extractors that add features from the others' items (``window(items)``)
        self._windows = [e for e in self.extractors if hasattr(e, "window")]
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
        for ex in self._windows:
            ex.window(out[:t])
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
        ctx = FeatureContext(self.task, self.goal, (op,), (before, after), self.cache)
        total = None
        owned = False  # whether ``total`` is a sum of this call's (the parts are kept ones)
        for ex, fast in self._step_fast:
            if fast is not None:
                part = fast(ctx, decoder)
            else:
                got = ex.extract(ctx)
                check_items(ex, got, 2)
                item = dict(got[1])
                item.pop("END", None)
                part = decoder.item_scores(item)
            if total is None:
                total = part
            elif owned:
                total += part
            else:
                total = total + part
                owned = True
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


def resolve_plan(task: Task, record: Any) -> list[Operator]:
    """The operators of a record's plan; :class:`InputError` naming the record and step
    for an unknown action."""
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
    ops = resolve_plan(task, record)
    try:
        states = fz.states(ops)
    except InputError as exc:
        raise InputError(f"record {record.id!r}: {exc.message}") from None
    return fz.items(ops, states, record)


def extract_suffix(ops: Sequence[Operator], config: str | Sequence[str] | FeatureConfig,
                   task: Task, goal: int | None = None, end: bool = True) -> list[Features]:
    """The state-free items of ``ops`` (see :meth:`Featurizer.suffix`)."""
    return featurizer_for(task, task.goal if goal is None else goal, config).suffix(ops, end)
