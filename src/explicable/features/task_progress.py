"""Task-progress features (``progress.tasks``): the exact unit-cost distance to each goal
group, the relaxed progress features' per-group counterpart (spec section 4).

The ``progress`` extractor sees, per goal group (the public goal's atoms of one predicate,
e.g. every ``shipped`` atom), only the relaxed distance to the group's *nearest* open atom,
and the exact distance ``h*`` to the *whole* public goal. Which task a step serves and which
task comes next depend on the exact distance to each group as a whole: a carrier driving
towards a dock serves SHIP only if that shortens the shortest plan to ship every package,
and the task foreseen next is the unfinished group nearest in that sense (with a tie, none).
On the warehouse, where two carriers share the orders, the nearest-atom distances tie or
mislead often, and one wrong next label moves a small β a long way.

This extractor adds, for each group ``g`` with exact distance ``d_g`` (the shortest plan,
counting actions, from the state to every atom of ``g``; :mod:`explicable.heuristics.exact`
on the task projected on ``g``'s relevant facts):

* ``tg:<g>=dec|inc|same`` -- the sign of the change of ``d_g`` over the action;
* ``tfell=<groups>`` -- the groups whose ``d_g`` fell (``none``), and the same conjoined with
  the sign of the change of the whole goal's ``h*`` (``x:h*=..|fell=..``);
* ``tnear0=`` / ``tnear1=`` -- the unfinished group of smallest ``d_g`` before / after the
  action (``tie`` when several share it, ``none`` when every group holds), with the item
  ``a_0`` getting ``tnear1=`` of the initial state, and the conjunctions
  ``x:h*=..|fell=..|tnear1=..`` and ``x:fell=..|tnear1=..``.

Everything needs only the grounded task and the public goal (domain-independent). A group
whose table does not exist (its projection has more than ``max_states`` states, or the task
has conditional effects) contributes no features, and when the whole goal's table does not
exist the ``h*`` conjunctions are left out; the model then relies on the other extractors.
:func:`table_sizes` reports the tables' sizes (or that they were declined).
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from explicable.features.base import FeatureContext, Features, Slot
from explicable.features.progress import goal_model
from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
from explicable.heuristics.layers import RelaxedLayers
from explicable.model.task import Task, iter_bits

#: the default limit on a group table's explored states (as ``progress``'s)
MAX_STATES = 200_000
_MAX_GOALS = 64
_MAX_ROWS = 200_000


class GroupTables:
    """The exact distance tables of one public goal's groups (built on first use)."""

    def __init__(self, task: Task, goal: int, max_states: int):
        self.task = task
        self.goal = goal
        self.max_states = max_states
        parts: dict[str, int] = {}
        for f in iter_bits(goal):
            name = task.facts[f][1:].split(" ", 1)[0].rstrip(")")
            parts[name] = parts.get(name, 0) | (1 << f)
        #: (group name, its goal bits), sorted by name
        self.groups: tuple[tuple[str, int], ...] = tuple(sorted(parts.items()))
        self.tables: list[ExactDistances] = [
            ExactDistances(task, bits, RelaxedLayers(task, bits), max_states)
            for _, bits in self.groups]
        #: projected state -> the step key's group part (:meth:`distances`)
        self.rows: tuple[Any, dict[tuple[int, int], Any]] | None = None

    def distances(self, state: int) -> tuple[int | None, ...]:
        """``d_g(state)`` per group (None where the group's table does not exist)."""
        return tuple(t(state) for t in self.tables)

    def sizes(self) -> tuple[int | None, ...]:
        """The states each group's table holds, None where it was declined."""
        return tuple(None if t.failed else len(t.dist) for t in self.tables)


def _nearest(groups: tuple[tuple[str, int], ...], dist: tuple[int | None, ...]) -> str:
    best, names = UNSOLVABLE, []
    for (name, _), d in zip(groups, dist, strict=True):
        if d is None:
            return "unknown"
        if d == 0 or d >= UNSOLVABLE:
            continue
        if d < best:
            best, names = d, [name]
        elif d == best:
            names.append(name)
    if not names:
        return "none"
    return names[0] if len(names) == 1 else "tie"


def _sign(b: int | None, a: int | None) -> str | None:
    if b is None or a is None:
        return None
    if b >= UNSOLVABLE or a >= UNSOLVABLE:
        return "inf"
    return "dec" if a < b else ("inc" if a > b else "same")


@dataclass(frozen=True)
class _Key:
    signs: tuple[tuple[str, str], ...]
    fell: str
    near0: str
    near1: str
    whole: str | None


def _features(key: _Key) -> Features:
    f: Features = {f"tg:{g}={s}": 1.0 for g, s in key.signs}
    f["tfell=" + key.fell] = 1.0
    f["tnear0=" + key.near0] = 1.0
    f["tnear1=" + key.near1] = 1.0
    f[f"x:fell={key.fell}|tnear1={key.near1}"] = 1.0
    if key.whole is not None:
        f[f"x:h*={key.whole}|fell={key.fell}"] = 1.0
        f[f"x:h*={key.whole}|fell={key.fell}|tnear1={key.near1}"] = 1.0
    return f


#: the group tables of a task, by (public goal, limit), least recently used first
GROUP_TABLES: Slot[OrderedDict[tuple[int, int], GroupTables]] = Slot(
    "task-progress group tables", lambda task: OrderedDict())


def group_tables(context: FeatureContext, max_states: int = MAX_STATES) -> GroupTables:
    """The (cached) group tables of a context's task and public goal."""
    tables = context.cache.get(GROUP_TABLES)
    key = (context.goal, max_states)
    got = tables.get(key)
    if got is None:
        got = tables[key] = GroupTables(context.task, context.goal, max_states)
        if len(tables) > _MAX_GOALS:
            tables.popitem(last=False)
    else:
        tables.move_to_end(key)
    return got


def table_sizes(task: Task, goal: int, max_states: int = MAX_STATES
                ) -> dict[str, int | None]:
    """Group name -> the states of its exact table from ``task``'s initial state (None: the
    table was declined, more than ``max_states`` states or conditional effects)."""
    gt = GroupTables(task, goal, max_states)
    gt.distances(task.init)
    return {name: size for (name, _), size in zip(gt.groups, gt.sizes(), strict=True)}


class TaskProgressFeatures:
    """The ``progress.tasks`` extractor (module docstring); needs states."""

    name = "progress.tasks"
    needs_state = True

    def __init__(self, max_states: int = MAX_STATES):
        self.max_states = max_states

    def _key(self, gt: GroupTables, whole: ExactDistances, before: int, after: int,
             db: tuple[int | None, ...], da: tuple[int | None, ...]) -> _Key:
        signs = []
        fell = []
        for (name, _), b, a in zip(gt.groups, db, da, strict=True):
            s = _sign(b, a)
            if s is None:
                continue
            signs.append((name, s))
            if s == "dec":
                fell.append(name)
        return _Key(tuple(signs), "+".join(fell) or "none", _nearest(gt.groups, db),
                    _nearest(gt.groups, da), _sign(whole(before), whole(after)))

    def extract(self, context: FeatureContext) -> list[Features]:
        gt = group_tables(context, self.max_states)
        whole = goal_model(context).exact_distances(self.max_states)
        states = context.states
        dist = [gt.distances(s) for s in states]
        items: list[Features] = [{"tnear1=" + _nearest(gt.groups, dist[0]): 1.0}]
        for i in range(1, len(states)):
            items.append(_features(self._key(gt, whole, states[i - 1], states[i],
                                             dist[i - 1], dist[i])))
        return items

    def step_scores(self, context: FeatureContext, decoder: Any) -> Any:
        """The label scores of a one-action context's features, kept per step key in
        ``decoder.memo`` (FF-EXPD's fast path, as ``progress``'s)."""
        gt = group_tables(context, self.max_states)
        before, after = context.states[0], context.states[1]
        rows = gt.rows
        if rows is None or rows[0] is not decoder:
            rows = gt.rows = (decoder, {})
        near = (before, context.ops[0].index)
        got = rows[1].get(near)
        if got is not None:
            return got
        whole = goal_model(context).exact_distances(self.max_states)
        key = (self.name, self._key(gt, whole, before, after, gt.distances(before),
                                    gt.distances(after)))
        memo = decoder.memo
        got = memo.get(key)
        if got is None:
            got = memo[key] = decoder.item_scores(_features(key[1]))
        if len(rows[1]) > _MAX_ROWS:
            rows[1].clear()
        rows[1][near] = got
        return got
