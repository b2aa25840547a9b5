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
from time import process_time
from typing import Any

from explicable.heuristics.index import relaxation_index
from explicable.model.task import Operator, Task, iter_bits

INF = float("inf")
#: integer action costs up to this use the bucket queue, larger ones a binary heap
LARGE_COST = 100
#: relaxed actions + facts from which the compiled kernels are faster than the Python
#: loops (their call costs a few microseconds; measured: see benchmarks/README.md)
COMPILED_MIN_SIZE = 60
#: the CPU seconds a process spends in the Python explorations (of relaxations that may
#: switch) before it loads the kernels: about what loading numba and the cached kernels
#: costs (~1 s of CPU), so that a process never spends much more than twice the better
#: choice's time (the ski-rental rule) and short runs never pay for numba; CPU time, as
#: the load's cost, so that a busy machine does not make the switch early
SWITCH_SECONDS = 1.0

#: relaxed actions + facts from which :func:`prepare` loads the kernels before a search
#: (the rover's 4 x 4 grid has 150-260, philosophers p07-p10 1,099-1,510, IPC tasks whose
#: searches take seconds several thousand; negated axioms and conditional effects count)
PRELOAD_SIZE = 1000

_python_s = 0.0            # the process's CPU time in the Python explorations so far
_compiled: Any = None      # the kernels' module, once loaded


def load_compiled() -> Any:
    """Import (and compile or load from the disk cache) the numba kernels; the module."""
    global _compiled
    if _compiled is None:
        from explicable.heuristics import compiled  # lazy: numba's import costs ~1 s

        compiled.warm()
        _compiled = compiled
    return _compiled


def _large(task: Task) -> bool:
    """Whether ``task`` reaches :data:`PRELOAD_SIZE` (facts + relaxed actions)."""
    return len(task.facts) + len(relaxation_index(task).pres) >= PRELOAD_SIZE


def prepare(task: Task) -> bool:
    """Load the kernels now (before a search, so that its time does not count numba's
    start-up, as a compiled planner's would not count loading its binary) when ``task`` is
    large enough for searches on it to use them from the start; whether it did."""
    if not _large(task):
        return False
    load_compiled()
    return True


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
        #: the numba kernels (:mod:`explicable.heuristics.compiled`), None while pure Python
        self.kernels: Any = None
        self._size = len(pres) + n_facts
        self._goal_array: Any = None   # the goal facts as the kernels' array
        self._n_bytes = max(1, (n_facts + 7) // 8)
        integral = all(c == int(c) for c in costs)
        #: whether to switch to the kernels on their own (``compiled=None``)
        self._auto = compiled is None and integral and self._size >= COMPILED_MIN_SIZE
        self._key = (unit, extra)
        self._successors: Any = None
        if compiled and integral:
            self.kernels = self._build_kernels()

    def _build_kernels(self) -> Any:
        module = load_compiled()
        idx = relaxation_index(self.task)
        key = (*self._key, self._relevant)
        data = idx.packed.get(key)
        if data is None:
            if len(idx.packed) >= 64:
                idx.packed.clear()
            data = idx.packed[key] = module.pack(
                idx.pre_of, idx.adds, idx.pres, self.costs, idx.no_pre, idx.owner,
                list(iter_bits(self._relevant)), list(iter_bits(self._defaults)), idx.n_ops)
        kernels = module.Kernels(data, self._large_costs)
        self._goal_array = kernels.facts(self.goal_facts)
        return kernels

    def _kernels(self) -> Any:
        """The kernels, or None for the Python loops (switching when the process has spent
        :data:`SWITCH_SECONDS` in them, or the kernels are loaded anyway)."""
        k = self.kernels
        if k is not None or not self._auto:
            return k
        if _compiled is None and _python_s < SWITCH_SECONDS:
            return None
        self.kernels = k = self._build_kernels()
        return k

    def successors(self) -> Any:
        """The compiled successor generation and FF evaluation of the task's successors
        (:class:`explicable.heuristics.compiled.Successors`) on this relaxation's kernels,
        or None while this relaxation runs its Python loops, and (unless the kernels were
        asked for) on tasks below :data:`PRELOAD_SIZE`, where packing each task costs more
        than the kernels save (built once)."""
        if self._successors is None and self._auto and not _large(self.task):
            return None
        k = self._kernels()
        if k is None:
            return None
        if self._successors is None or self._successors.kernels is not k:
            idx = relaxation_index(self.task)
            key = ("successors", self.task.derived_defaults)
            data = idx.packed.get(key)
            if data is None:
                data = idx.packed[key] = _compiled.pack_task(self.task)
            self._successors = _compiled.Successors(self.task, k, self._goal_array, data)
        return self._successors

    def _bytes(self, state: int) -> bytes:
        return state.to_bytes(self._n_bytes, "little")

    def _explore(self, state: int, goal_facts: tuple[int, ...], use_max: bool):
        """:meth:`_explore_py`, timed (towards :data:`SWITCH_SECONDS`) when this relaxation
        may switch to the kernels."""
        if not self._auto:
            return self._explore_py(state, goal_facts, use_max)
        global _python_s
        start = process_time()
        got = self._explore_py(state, goal_facts, use_max)
        _python_s += process_time() - start
        return got

    def _explore_py(self, state: int, goal_facts: tuple[int, ...], use_max: bool):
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
        k = self._kernels()
        if k is not None:
            g = self._goal_array if goal is None else k.facts(gf)
            ok, value, _, _, _ = k(self._bytes(state), g, k.HMAX)
            return int(value) if ok else INF
        cost, _, ok = self._explore(state, gf, use_max=True)
        if not ok:
            return INF
        return max((cost[f] for f in gf), default=0)

    def hadd(self, state: int) -> float:
        """h^add of ``state``; ``inf`` when the goal is relaxed-unreachable."""
        k = self._kernels()
        if k is not None:
            ok, value, _, _, _ = k(self._bytes(state), self._goal_array, k.HADD)
            return int(value) if ok else INF
        cost, _, ok = self._explore(state, self.goal_facts, use_max=False)
        return sum(cost[f] for f in self.goal_facts) if ok else INF

    def relaxed_plan(self, state: int, goal: int | None = None
                     ) -> tuple[float, list[Operator]] | None:
        """FF's relaxed plan from ``state``: ``(cost, actions in order)``, or None when the
        goal is relaxed-unreachable. Supporters are chosen by h^add; the actions are
        ordered by the h^add cost at which they became applicable."""
        gf = self.goal_facts if goal is None else tuple(iter_bits(goal))
        k = self._kernels()
        if k is not None:
            g = self._goal_array if goal is None else k.facts(gf)
            ok, total, _, order, _ = k(self._bytes(state), g, k.PLAN)
            if not ok:
                return None
            ops = self.task.operators
            return float(total), [ops[o] for o in order.tolist()]
        cost, sup, ok = self._explore(state, gf, use_max=False)
        if not ok:
            return None
        chosen, total = self._extract(state, gf, cost, sup)
        return total, self._ordered(chosen)

    def relaxed_plan_helpful(self, state: int
                             ) -> tuple[float, list[Operator], list[Operator]] | None:
        """:meth:`relaxed_plan` of the task's goal and its :func:`helpful` actions in
        ``state``: ``(cost, actions, helpful actions)``, or None when unreachable."""
        k = self._kernels()
        if k is None:
            rp = self.relaxed_plan(state)
            return None if rp is None else (rp[0], rp[1], helpful(state, rp[1]))
        ok, total, _, order, usable = k(self._bytes(state), self._goal_array, k.PLAN)
        if not ok:
            return None
        ops = self.task.operators
        plan = [ops[o] for o in order.tolist()]
        return float(total), plan, [op for op, u in zip(plan, usable.tolist(), strict=True) if u]

    def relaxed_plan_split(self, state: int, part: int
                           ) -> tuple[float, list[Operator], float] | None:
        """The relaxed plan of the task's goal (as :meth:`relaxed_plan`) and the cost of its
        part that supports the facts of ``part`` (a bit set of goal facts), extracted from
        the same exploration: ``(cost, actions, cost of the part)``; the part is a subset
        of the plan, so its cost is at most the whole's. None when unreachable."""
        gf = self.goal_facts
        k = self._kernels()
        if k is not None:
            flags = k.flags([part >> f & 1 for f in gf])
            ok, total, part_cost, order, _ = k(self._bytes(state), self._goal_array,
                                               k.SPLIT, flags)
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


def goal_mask(facts: tuple[int, ...]) -> int:
    """The bit set of ``facts``."""
    m = 0
    for f in facts:
        m |= 1 << f
    return m


def helpful(state: int, relaxed_plan: list[Operator]) -> list[Operator]:
    """FF's helpful actions: the relaxed plan's actions applicable in ``state``."""
    return [op for op in relaxed_plan if state & op.pre == op.pre]
