"""Delete-relaxation heuristics: h^max, h^add and FF's relaxed plans (Hoffmann & Nebel 2001).

Axioms count as zero-cost relaxed actions. :class:`Relaxation` precomputes the
fact-to-action index once per task; each evaluation is a Dijkstra-style propagation
that stops once every goal fact is reached.
"""

from __future__ import annotations

from heapq import heappop, heappush

from explicable.model.task import Operator, Task, iter_bits

INF = float("inf")


class Relaxation:
    """The delete relaxation of a task, evaluated in any state.

    ``unit=True`` treats every action as cost 1 (the human's view, or FF's classic
    relaxed planning graph); otherwise actions keep their costs.
    """

    def __init__(self, task: Task, unit: bool = False):
        self.task = task
        n_facts = len(task.facts)
        pres: list[tuple[int, ...]] = []
        adds: list[tuple[int, ...]] = []
        costs: list[int] = []
        ops: list[Operator | None] = []
        for op in task.operators:
            pres.append(op.pre_facts)
            adds.append(op.add_facts)
            costs.append(1 if unit else op.cost)
            ops.append(op)
        for ax in task.axioms:
            pres.append(ax.condition_facts)
            adds.append((ax.effect.bit_length() - 1,))
            costs.append(0)
            ops.append(None)
        self.pres = pres
        self.adds = adds
        self.costs = costs
        self.ops = ops
        self.n_pre = [len(p) for p in pres]
        self.pre_of: list[list[int]] = [[] for _ in range(n_facts)]
        for a, pre in enumerate(pres):
            for f in pre:
                self.pre_of[f].append(a)
        self.no_pre = [a for a, p in enumerate(pres) if not p]
        self.goal_facts = tuple(iter_bits(task.goal))

    def _explore(self, state: int, goal_facts: tuple[int, ...], use_max: bool):
        """Fact costs and best supporters of the facts reached from ``state``."""
        cost: dict[int, float] = {}
        sup: dict[int, int] = {}
        heap: list[tuple[float, int]] = []
        for f in iter_bits(state):
            cost[f] = 0
            heap.append((0, f))
        remaining = self.n_pre[:]
        acc = [0] * len(remaining)
        acts = self.costs
        adds = self.adds
        pre_of = self.pre_of
        for a in self.no_pre:
            c = acts[a]
            for g in adds[a]:
                if c < cost.get(g, INF):
                    cost[g] = c
                    sup[g] = a
                    heappush(heap, (c, g))
        goals = set(goal_facts)
        goals.difference_update(f for f in goal_facts if state >> f & 1)
        left = len(goals)
        done: set[int] = set()
        while heap and left:
            c, f = heappop(heap)
            if f in done:
                continue
            done.add(f)
            if f in goals:
                left -= 1
                if not left:
                    break
            for a in pre_of[f]:
                remaining[a] -= 1
                if use_max:
                    if c > acc[a]:
                        acc[a] = c
                else:
                    acc[a] += c
                if not remaining[a]:
                    nc = acc[a] + acts[a]
                    for g in adds[a]:
                        if nc < cost.get(g, INF):
                            cost[g] = nc
                            sup[g] = a
                            heappush(heap, (nc, g))
        return cost, sup, left == 0

    def hmax(self, state: int, goal: int | None = None) -> float:
        """h^max of ``state`` (admissible); ``inf`` when the goal is relaxed-unreachable."""
        gf = self.goal_facts if goal is None else tuple(iter_bits(goal))
        cost, _, ok = self._explore(state, gf, use_max=True)
        if not ok:
            return INF
        return max((cost[f] for f in gf), default=0)

    def hadd(self, state: int) -> float:
        """h^add of ``state``; ``inf`` when the goal is relaxed-unreachable."""
        cost, _, ok = self._explore(state, self.goal_facts, use_max=False)
        return sum(cost[f] for f in self.goal_facts) if ok else INF

    def relaxed_plan(self, state: int, goal: int | None = None
                     ) -> tuple[float, list[Operator]] | None:
        """FF's relaxed plan from ``state``: ``(cost, actions in order)``, or None when the
        goal is relaxed-unreachable. Supporters are chosen by h^add; the actions are
        ordered by the h^add cost at which they became applicable."""
        gf = self.goal_facts if goal is None else tuple(iter_bits(goal))
        cost, sup, ok = self._explore(state, gf, use_max=False)
        if not ok:
            return None
        chosen: dict[int, float] = {}
        stack = [f for f in gf if not state >> f & 1]
        seen: set[int] = set(stack)
        pres = self.pres
        while stack:
            f = stack.pop()
            a = sup[f]
            if a in chosen:
                continue
            chosen[a] = cost[f] - self.costs[a]
            for p in pres[a]:
                if p not in seen and not state >> p & 1:
                    seen.add(p)
                    stack.append(p)
        order = sorted(chosen, key=lambda a: (chosen[a], a))
        plan = [self.ops[a] for a in order if self.ops[a] is not None]
        return float(sum(self.costs[a] for a in chosen)), plan  # type: ignore[misc]


def helpful(state: int, relaxed_plan: list[Operator]) -> list[Operator]:
    """FF's helpful actions: the relaxed plan's actions applicable in ``state``."""
    return [op for op in relaxed_plan if state & op.pre == op.pre]
