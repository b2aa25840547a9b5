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

    def _successors(self, s: int) -> list[int]:
        out = []
        rel = self.relevant
        task = self.task
        for bit, ops in self._triggers:
            if bit == -1 or s & bit:
                for op in ops:
                    if s & op.pre == op.pre:
                        n = (s & ~op.clear) | op.add
                        if self._axioms:
                            n = task.evaluate_axioms(n)
                        out.append(n & rel)
        return out

    def _build(self, root: int) -> None:
        succ: dict[int, list[int]] = {}
        stack = [root]
        seen = {root}
        while stack:
            s = stack.pop()
            out = self._successors(s)
            succ[s] = out
            for n in out:
                if n not in seen and n not in self.dist:
                    seen.add(n)
                    stack.append(n)
            if len(seen) > self.max_states:
                self.failed = True
                return
        pred: dict[int, list[int]] = {}
        for s, out in succ.items():
            for n in out:
                pred.setdefault(n, []).append(s)
        goal = self.goal
        dist: dict[int, int] = {}
        frontier = [s for s in succ if s & goal == goal]
        # states already known from an earlier root seed the sweep with their distances
        known = sorted({(self.dist[n], n) for out in succ.values() for n in out
                        if n in self.dist})
        for s in frontier:
            dist[s] = 0
        d = 0
        ki = 0
        while frontier or ki < len(known):
            while ki < len(known) and known[ki][0] == d:
                if known[ki][1] not in dist:
                    dist[known[ki][1]] = d
                    frontier.append(known[ki][1])
                ki += 1
            if not frontier:
                d += 1
                continue
            nxt = []
            for s in frontier:
                for p in pred.get(s, ()):
                    if p not in dist:
                        dist[p] = d + 1
                        nxt.append(p)
            frontier = nxt
            d += 1
        for s in succ:
            self.dist[s] = dist.get(s, UNSOLVABLE)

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
