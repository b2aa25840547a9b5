"""Exact unit-cost distances to the public goal, for small tasks (part of ``progress``).

The perfect heuristic ``h*`` in the human's view (every action costs 1): the length of a
shortest plan from a state to the public goal. :class:`ExactDistances` computes it for every
state reachable from a root state by explicit breadth-first search over the task *projected
on the facts relevant to the goal* (the relevance analysis of
:class:`explicable.features.layers.RelaxedLayers`: facts and actions that cannot contribute
to the goal are dropped, e.g. the rover's ``visited`` facts for the public goal), then a
backward breadth-first sweep from the goal states. The projection keeps every distance
exact. When the projected state space exceeds ``max_states`` the extractor gives up for that
task and emits no features (the relaxed progress features still apply).

Rover tasks of the paper's size have about a thousand projected states (≈ 10 ms).
"""

from __future__ import annotations

from explicable.features.layers import RelaxedLayers
from explicable.model.task import Task

#: the distance of a state from which the goal is unreachable
UNSOLVABLE = 1 << 30


class ExactDistances:
    """``h*`` of the projected states reachable from the roots seen so far."""

    def __init__(self, task: Task, goal: int, layers: RelaxedLayers,
                 max_states: int = 200_000):
        self.task = task
        self.goal = goal
        self.relevant = layers.relevant
        self.max_states = max_states
        fv, vm = task.fact_var, task.var_masks
        groups: dict[int, list] = {}
        for a in layers.actions:
            if a >= len(task.operators):
                continue
            op = task.operators[a]
            if op.pre_facts:
                f = max(op.pre_facts, key=lambda f: (vm[fv[f]].bit_count(), -f))
                groups.setdefault(f, []).append(op)
            else:
                groups.setdefault(-1, []).append(op)
        self._triggers = tuple(((1 << f) if f >= 0 else -1, tuple(ops))
                               for f, ops in sorted(groups.items()))
        self._axioms = bool(task.axioms)
        self.dist: dict[int, int] = {}
        self.failed = False

    def _build(self, root: int) -> None:
        """Explore the projected states reachable from ``root`` (stopping at states whose
        distance is already known), then sweep backwards from the goal states and the
        known states, breadth-first, to get every new state's distance."""
        known = self.dist
        rel = self.relevant
        goal = self.goal
        task = self.task
        axioms = self._axioms
        triggers = [(bit, [(op.pre, ~op.clear, op.add) for op in ops])
                    for bit, ops in self._triggers]
        index = {root: 0}
        states = [root]
        preds: list[list[int]] = [[]]
        limit = self.max_states
        i = 0
        while i < len(states):
            s = states[i]
            if s not in known:  # known states are not expanded again
                for bit, ops in triggers:
                    if bit == -1 or s & bit:
                        for pre, keep, add in ops:
                            if s & pre == pre:
                                n = (s & keep) | add
                                if axioms:
                                    n = task.evaluate_axioms(n)
                                n &= rel
                                j = index.get(n)
                                if j is None:
                                    index[n] = len(states)
                                    states.append(n)
                                    preds.append([i])
                                else:
                                    preds[j].append(i)
                if len(states) > limit:
                    self.failed = True
                    return
            i += 1
        # seeds: new goal states at 0, known states at their distance (bucketed)
        dist = [-1] * len(states)
        buckets: dict[int, list[int]] = {}
        for j, s in enumerate(states):
            d = known.get(s)
            if d is None and s & goal == goal:
                d = 0
            if d is not None and d < UNSOLVABLE:
                buckets.setdefault(d, []).append(j)
        if buckets:
            d = min(buckets)
            top = max(buckets)
            frontier: list[int] = []
            while frontier or d <= top:
                for j in buckets.pop(d, ()):
                    if dist[j] < 0:
                        dist[j] = d
                        frontier.append(j)
                nxt = []
                for j in frontier:
                    for p in preds[j]:
                        if dist[p] < 0:
                            dist[p] = d + 1
                            nxt.append(p)
                frontier = nxt
                d += 1
        for j, s in enumerate(states):
            if s not in known:
                known[s] = dist[j] if dist[j] >= 0 else UNSOLVABLE

    def __call__(self, state: int) -> int | None:
        """``h*(state)``, or None when the state space is too large."""
        if self.failed:
            return None
        key = state & self.relevant
        d = self.dist.get(key)
        if d is None:
            self._build(key)
            if self.failed:
                return None
            d = self.dist[key]
        return d
