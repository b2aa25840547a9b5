"""Delete-relaxation heuristics: h^max, h^add and FF's relaxed plans (Hoffmann & Nebel 2001).

Axioms count as zero-cost relaxed actions; an operator's conditional effect is one more
relaxed action (the operator's precondition and the effect's condition), as in FF, and a
relaxed plan counts each operator's cost once. A derived fact's default value (e.g. a negated
axiom head) is reached through the negated axioms of
:func:`explicable.heuristics.index.negated_axioms`, or in every state where those would be
cyclic or too many, so the heuristics never call a solvable state a dead end.
:class:`Relaxation` uses the task's shared
fact-to-action index (:func:`explicable.heuristics.index.relaxation_index`); each evaluation is a Dijkstra-style propagation
that stops once every goal fact is reached.
"""

from __future__ import annotations

from heapq import heappop, heappush

import numpy as np

from explicable.heuristics.index import relaxation_index
from explicable.model.task import Operator, Task, iter_bits

INF = float("inf")
#: integer action costs up to this use the bucket queue, larger ones a binary heap
LARGE_COST = 100
#: relaxed actions + facts from which the compiled kernels are used (below it the Python
#: loops are as fast, and numba's import is not paid)
COMPILED_SIZE = 2000


class Relaxation:
    """The delete relaxation of a task, evaluated in any state.

    ``unit=True`` treats every action as cost 1 (the human's view, or FF's classic
    relaxed planning graph); otherwise actions keep their costs, plus 1 with ``plus_one``
    (Fast Downward's ``plusone`` cost type: zero-cost actions still count, so the
    heuristic sees progress that costs nothing).
    """

    def __init__(self, task: Task, unit: bool = False, plus_one: bool = False,
                 compiled: bool | None = None):
        self.task = task
        n_facts = len(task.facts)
        idx = relaxation_index(task)
        pres = idx.pres
        self.pres = pres
        self.adds = idx.adds
        ops = task.operators
        # the operator of each relaxed action (None: an axiom or a negated axiom)
        self.ops: list[Operator | None] = [ops[o] if o >= 0 else None for o in idx.owner]
        extra = 1 if plus_one else 0
        costs = idx.costs if unit else [0 if op is None else op.cost + extra for op in self.ops]
        self.costs: list[int] = costs
        self.n_pre = idx.n_pre
        self.pre_of = idx.pre_of
        self.no_pre = idx.no_pre
        self.goal_facts = tuple(iter_bits(task.goal))
        self._n_facts = n_facts
        self._inf = [INF] * n_facts
        self._nosup = [-1] * n_facts
        self._zeros = [0] * len(pres)
        relevant = task.goal | idx.pre_union
        #: facts that some precondition or the goal mentions; the others never matter
        self._relevant = relevant
        self._large_costs = max(costs, default=0) > LARGE_COST \
            or any(c != int(c) for c in costs)
        #: the derived defaults reached in every relaxed state
        self._defaults = idx.always
        if compiled is None:
            compiled = len(pres) + n_facts >= COMPILED_SIZE
        #: the numba kernels (:mod:`explicable.heuristics.compiled`), or None: pure Python
        self.kernels = None
        if compiled and all(c == int(c) for c in costs):
            self.kernels = _kernels(idx, costs, relevant, self._large_costs)
            self._goal_array = self._array(self.goal_facts)

    def _bits(self, state: int) -> np.ndarray:
        """``state`` as one uint8 a fact (the kernels' form)."""
        n = self._n_facts
        raw = np.frombuffer(state.to_bytes((n + 7) // 8 or 1, "little"), dtype=np.uint8)
        return np.unpackbits(raw, count=n, bitorder="little")

    @staticmethod
    def _array(facts: tuple[int, ...]) -> np.ndarray:
        return np.array(facts, dtype=np.int64)

    def _explore(self, state: int, goal_facts: tuple[int, ...], use_max: bool):
        """Fact costs and best supporters of the facts reached from ``state``; stops once
        every goal fact is reached. A bucket queue over the integer costs when action
        costs are small, a binary heap otherwise."""
        state |= self._defaults
        if self._large_costs:
            return self._explore_heap(state, goal_facts, use_max)
        cost = self._inf[:]
        sup = self._nosup[:]
        first: list[int] = []
        state &= self._relevant if goal_facts is self.goal_facts else \
            self._relevant | goal_mask(goal_facts)
        while state:  # the relevant facts of the state, inlined iter_bits
            low = state & -state
            f = low.bit_length() - 1
            cost[f] = 0
            first.append(f)
            state ^= low
        need, left = self._needed(cost, goal_facts)
        buckets: list[list[int]] = [first]
        remaining = self.n_pre[:]
        acc = self._zeros[:]
        acts = self.costs
        adds = self.adds
        pre_of = self.pre_of
        for a in self.no_pre:
            c = acts[a]
            for g in adds[a]:
                if c < cost[g]:
                    cost[g] = c
                    sup[g] = a
                    while len(buckets) <= c:
                        buckets.append([])
                    buckets[c].append(g)
        c = 0
        while left and c < len(buckets):
            bucket = buckets[c]
            for f in bucket:  # the bucket grows while iterated (zero-cost actions)
                if cost[f] != c:
                    continue
                if need[f]:
                    left -= 1
                    if not left:
                        break
                for a in pre_of[f]:
                    r = remaining[a] - 1
                    remaining[a] = r
                    if use_max:
                        if c > acc[a]:
                            acc[a] = c
                    else:
                        acc[a] += c
                    if not r:
                        nc = acc[a] + acts[a]
                        for g in adds[a]:
                            if nc < cost[g]:
                                cost[g] = nc
                                sup[g] = a
                                if nc == c:
                                    bucket.append(g)
                                else:
                                    while len(buckets) <= nc:
                                        buckets.append([])
                                    buckets[nc].append(g)
            c += 1
        return cost, sup, left == 0

    def _needed(self, cost: list, goal_facts: tuple[int, ...]) -> tuple[bytearray, int]:
        """Flags of the goal facts not yet reached (``cost`` not 0) and their number."""
        need = bytearray(self._n_facts)
        left = 0
        for f in goal_facts:
            if cost[f]:
                need[f] = 1
                left += 1
        return need, left

    def _explore_heap(self, state: int, goal_facts: tuple[int, ...], use_max: bool):
        """:meth:`_explore` with a binary heap (for large or non-integer costs)."""
        cost = self._inf[:]
        sup = self._nosup[:]
        heap: list[tuple[float, int]] = []
        for f in iter_bits(state & (self._relevant | goal_mask(goal_facts))):
            cost[f] = 0
            heap.append((0, f))
        need, left = self._needed(cost, goal_facts)
        remaining = self.n_pre[:]
        acc = self._zeros[:]
        acts, adds, pre_of = self.costs, self.adds, self.pre_of
        for a in self.no_pre:
            c = acts[a]
            for g in adds[a]:
                if c < cost[g]:
                    cost[g] = c
                    sup[g] = a
                    heappush(heap, (c, g))
        while heap and left:
            c, f = heappop(heap)
            if cost[f] != c or need[f] == 2:
                continue
            if need[f]:
                need[f] = 2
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
                        if nc < cost[g]:
                            cost[g] = nc
                            sup[g] = a
                            heappush(heap, (nc, g))
        return cost, sup, left == 0

    def hmax(self, state: int, goal: int | None = None) -> float:
        """h^max of ``state`` (admissible); ``inf`` when the goal is relaxed-unreachable."""
        gf = self.goal_facts if goal is None else tuple(iter_bits(goal))
        if self.kernels is not None:
            g = self._goal_array if goal is None else self._array(gf)
            cost, _, ok = self.kernels.explore(self._bits(state), g, True)
            return int(cost[g].max(initial=0)) if ok else INF
        cost, _, ok = self._explore(state, gf, use_max=True)
        if not ok:
            return INF
        return max((cost[f] for f in gf), default=0)

    def hadd(self, state: int) -> float:
        """h^add of ``state``; ``inf`` when the goal is relaxed-unreachable."""
        if self.kernels is not None:
            g = self._goal_array
            cost, _, ok = self.kernels.explore(self._bits(state), g, False)
            return int(cost[g].sum()) if ok else INF
        cost, _, ok = self._explore(state, self.goal_facts, use_max=False)
        return sum(cost[f] for f in self.goal_facts) if ok else INF

    def relaxed_plan(self, state: int, goal: int | None = None
                     ) -> tuple[float, list[Operator]] | None:
        """FF's relaxed plan from ``state``: ``(cost, actions in order)``, or None when the
        goal is relaxed-unreachable. Supporters are chosen by h^add; the actions are
        ordered by the h^add cost at which they became applicable."""
        gf = self.goal_facts if goal is None else tuple(iter_bits(goal))
        if self.kernels is not None:
            g = self._goal_array if goal is None else self._array(gf)
            ok, total, order = self.kernels.relaxed_plan(self._bits(state), g)
            if not ok:
                return None
            ops = self.task.operators
            return float(total), [ops[o] for o in order.tolist()]
        cost, sup, ok = self._explore(state, gf, use_max=False)
        if not ok:
            return None
        chosen, total = self._extract(state, gf, cost, sup)
        return total, self._ordered(chosen)

    def relaxed_plan_split(self, state: int, part: int
                           ) -> tuple[float, list[Operator], float] | None:
        """The relaxed plan of the task's goal (as :meth:`relaxed_plan`) and the cost of its
        part that supports the facts of ``part`` (a bit set of goal facts), extracted from
        the same exploration: ``(cost, actions, cost of the part)``; the part is a subset
        of the plan, so its cost is at most the whole's. None when unreachable."""
        gf = self.goal_facts
        if self.kernels is not None:
            flags = np.array([part >> f & 1 for f in gf], dtype=np.uint8)
            ok, total, part_cost, order = self.kernels.relaxed_plan_split(
                self._bits(state), self._goal_array, flags)
            if not ok:
                return None
            ops = self.task.operators
            return float(total), [ops[o] for o in order.tolist()], float(part_cost)
        cost, sup, ok = self._explore(state, gf, use_max=False)
        if not ok:
            return None
        sub = tuple(f for f in gf if part >> f & 1)
        chosen, part_cost = self._extract(state, sub, cost, sup)
        rest = tuple(f for f in gf if not part >> f & 1)
        chosen, total = self._extract(state, rest, cost, sup, chosen, part_cost)
        return total, self._ordered(chosen), part_cost

    def _extract(self, state: int, goal_facts: tuple[int, ...], cost: list, sup: list[int],
                 chosen: dict[int, float] | None = None, total: float = 0
                 ) -> tuple[dict[int, float], float]:
        """Backchain from ``goal_facts`` through the supporters, adding to ``chosen``
        (action -> the h^add level at which it became applicable) and its cost ``total``."""
        chosen = {} if chosen is None else dict(chosen)
        state |= self._defaults
        stack = [f for f in goal_facts if not state >> f & 1]
        seen: set[int] = set(stack)
        pres = self.pres
        costs = self.costs
        ops = self.ops
        counted = {id(ops[a]) for a in chosen if ops[a] is not None}  # conditional effects
        while stack:
            f = stack.pop()
            a = sup[f]
            if a in chosen:
                continue
            ca = costs[a]
            chosen[a] = cost[f] - ca
            op = ops[a]
            if op is not None:
                if id(op) in counted:
                    ca = 0  # another effect of an operator already counted
                else:
                    counted.add(id(op))
            total += ca
            for p in pres[a]:
                if p not in seen and not state >> p & 1:
                    seen.add(p)
                    stack.append(p)
        return chosen, float(total)

    def _ordered(self, chosen: dict[int, float]) -> list[Operator]:
        ops = self.ops
        out: list[Operator] = []
        seen: set[int] = set()
        for _, a in sorted([(lvl, a) for a, lvl in chosen.items()]):
            op = ops[a]
            if op is not None and op.index not in seen:
                seen.add(op.index)
                out.append(op)
        return out


def _kernels(idx, costs: list, relevant: int, use_heap: bool):
    """The compiled kernels of an index with these action costs (numba imported here)."""
    from explicable.heuristics import compiled  # lazy: numba's import costs ~0.5 s

    arrays = compiled.build(idx.pre_of, idx.adds, idx.pres, costs, idx.no_pre, idx.owner,
                            list(iter_bits(relevant)), list(iter_bits(idx.always)),
                            idx.n_ops)
    return compiled.Kernels(arrays, use_heap)


def goal_mask(facts: tuple[int, ...]) -> int:
    """The bit set of ``facts``."""
    m = 0
    for f in facts:
        m |= 1 << f
    return m


def helpful(state: int, relaxed_plan: list[Operator]) -> list[Operator]:
    """FF's helpful actions: the relaxed plan's actions applicable in ``state``."""
    return [op for op in relaxed_plan if state & op.pre == op.pre]
