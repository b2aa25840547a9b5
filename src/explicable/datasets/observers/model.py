"""Observers of the blocks world and the E7 domains: spec 3.4's model-based human with
other rules (:mod:`.spec`).

Distances come from :class:`explicable.datasets.labeller.ModelBasedLabeller` in the
domain's human view: ``exact`` (optimal, the spec) or, for the ``greedy`` judge, FF's
relaxed plan length (``human="bounded"``). A merged vocabulary makes one task part of the
union of the goal parts it joins. Priorities: an action is explained only when the
distance of the highest-priority unfinished task falls, and that task is the next label.
Noise: the next label is a Boltzmann draw over the unfinished tasks' distances.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

from explicable.datasets.labeller import ModelBasedLabeller, TaskSpec
from explicable.heuristics.relaxed import INF
from explicable.labels.pairs import START, LabelPair, pair

from .spec import ObserverSpec


def task_specs(tasks: Sequence[str], task_goals: dict | None, public_goal: Sequence[str],
               spec: ObserverSpec) -> list[TaskSpec]:
    """The observer's task parts: the record's tasks (``task_goals``: task -> goal
    predicate or atoms; one task without it names the whole goal), merged by ``spec``."""
    rename = {old: new for new, olds in (spec.merge or ()) for old in olds}
    if not task_goals:
        names = sorted({rename.get(t, t) for t in tasks})
        return [TaskSpec(n) for n in names]
    atoms: dict[str, list[str]] = {}
    for task, sel in task_goals.items():
        new = rename.get(task, task)
        if isinstance(sel, str) and not sel.startswith("("):
            got = [a for a in public_goal if a.lstrip("(").split()[0].rstrip(")") == sel]
        else:
            got = list(sel) if isinstance(sel, list) else [sel]
        atoms.setdefault(new, []).extend(got)
    return [TaskSpec(n, tuple(sorted(set(a)))) for n, a in sorted(atoms.items()) if a]


class ModelObserver:
    """Labels plans of one problem by ``spec`` with ``labeller``'s distances."""

    def __init__(self, labeller: ModelBasedLabeller, spec: ObserverSpec):
        self.lab = labeller
        self.spec = spec
        self.order = tuple(spec.order or ())

    def _unfinished(self, state: int) -> list[int]:
        return [j for j, p in enumerate(self.lab.parts) if state & p.goal != p.goal]

    def _focus(self, state: int) -> list[int]:
        """The unfinished parts the observer attends to: all, or the highest-priority's."""
        open_ = self._unfinished(state)
        if self.order:
            names = [self.lab.parts[j].name for j in open_]
            for task in self.order:
                if task in names:
                    return [open_[names.index(task)]]
        return open_

    def _next(self, state: int, dj: list[float], rng: random.Random) -> tuple[str, ...]:
        focus = [j for j in self._focus(state) if dj[j] < INF]
        if not focus:
            return ()
        low = min(dj[j] for j in focus)
        temp = self.spec.temperature
        if temp > 0:
            weights = [math.exp(-(dj[j] - low) / temp) for j in focus]
            return (self.lab.parts[rng.choices(focus, weights)[0]].name,)
        best = [j for j in focus if dj[j] == low]
        return (self.lab.parts[best[0]].name,) if len(best) == 1 else ()

    def label(self, plan: Sequence[str], rng: random.Random) -> list[LabelPair]:
        """The ``N + 1`` label pairs of ``plan``."""
        lab = self.lab
        states = lab.states(plan)
        parts = range(len(lab.parts))
        before = lab.distance(states[0])
        dj = [lab.part_distance(j, states[0]) for j in parts]
        out = [pair(START, self._next(states[0], dj, rng))]
        prev = states[0]
        for state in states[1:]:
            after = lab.distance(state)
            dj2 = [lab.part_distance(j, state) for j in parts]
            if after < before:
                fell = [j for j in parts if dj2[j] < dj[j]]
                if self.order:
                    focus = set(self._focus(prev))
                    fell = [j for j in fell if j in focus]
                if fell:
                    out.append(pair([lab.parts[j].name for j in fell],
                                    self._next(state, dj2, rng)))
                else:
                    out.append(pair())
            else:
                out.append(pair())
            dj, before, prev = dj2, after, state
        return out
