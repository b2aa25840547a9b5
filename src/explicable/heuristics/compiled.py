"""The delete relaxation's hot loops compiled with numba: the exploration (h^max / h^add
costs and best supporters) and FF's relaxed-plan extraction.

:class:`explicable.heuristics.relaxed.Relaxation` uses these kernels on tasks large enough
for the compiled path to pay off, and its pure-Python loops on the others; both give the
same values, supporters and relaxed plans (the same queue discipline and the same tie
breaking: a bucket queue whose buckets are taken in insertion order, or a heap ordered by
``(cost, fact)``). The kernels are compiled once a machine (``cache=True`` keeps them on
disk) and numba is imported only when this module is, so small tasks and the command
line's start-up never pay for it.

The relaxation's index is passed as flat arrays (:class:`Arrays`, CSR form: the users of
each fact, the preconditions and the effects of each relaxed action).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

#: the cost of an unreached fact
UNREACHED = np.int64(1) << 62


@dataclass(frozen=True)
class Arrays:
    """A relaxation index as arrays (every array ``int64`` unless said)."""

    pre_of_ptr: np.ndarray   # per fact f: users pre_of_idx[pre_of_ptr[f]:pre_of_ptr[f+1]]
    pre_of_idx: np.ndarray
    add_ptr: np.ndarray      # per action a: its effects
    add_idx: np.ndarray
    pres_ptr: np.ndarray     # per action a: its precondition facts
    pres_idx: np.ndarray
    costs: np.ndarray
    n_pre: np.ndarray
    no_pre: np.ndarray
    owner: np.ndarray        # the operator of each action, -1 for (negated) axioms
    relevant: np.ndarray     # uint8 per fact: some precondition or the goal mentions it
    defaults: np.ndarray     # uint8 per fact: the derived defaults reached in every state
    n_ops: int


def csr(rows: list) -> tuple[np.ndarray, np.ndarray]:
    """``(ptr, idx)`` of a list of integer sequences."""
    ptr = np.zeros(len(rows) + 1, dtype=np.int64)
    ptr[1:] = np.cumsum([len(r) for r in rows])
    idx = np.fromiter((x for r in rows for x in r), dtype=np.int64, count=int(ptr[-1]))
    return ptr, idx


def state_bits(state: int, n_facts: int) -> np.ndarray:
    """The ``uint8`` per-fact array of a bit-set state."""
    raw = np.frombuffer(state.to_bytes((n_facts + 7) // 8, "little"), dtype=np.uint8)
    return np.unpackbits(raw, count=n_facts, bitorder="little")


@numba.njit(cache=True, nogil=True)
def _push(heap, n, key):
    """Push ``key`` onto the binary min-heap ``heap[:n]`` (room for it assumed); the new
    size."""
    i = n
    heap[i] = key
    while i > 0:
        parent = (i - 1) >> 1
        if heap[parent] <= key:
            break
        heap[i] = heap[parent]
        i = parent
    heap[i] = key
    return n + 1


@numba.njit(cache=True, nogil=True)
def _pop(heap, n):
    """Pop the smallest key of ``heap[:n]``: ``(key, new n)``."""
    top = heap[0]
    n -= 1
    last = heap[n]
    i = 0
    while True:
        child = 2 * i + 1
        if child >= n:
            break
        if child + 1 < n and heap[child + 1] < heap[child]:
            child += 1
        if heap[child] >= last:
            break
        heap[i] = heap[child]
        i = child
    if n > 0:
        heap[i] = last
    return top, n


@numba.njit(cache=True, nogil=True)
def explore(bits, goal, use_max, use_heap, n_slots, pre_of_ptr, pre_of_idx, add_ptr, add_idx,
            costs, n_pre, no_pre, relevant, defaults):
    """Fact costs and best supporters from the state ``bits`` (uint8 per fact), stopping
    once every ``goal`` fact is reached: ``(cost, sup, reached, overflow)``; unreached
    facts cost :data:`UNREACHED`. The same propagation as ``Relaxation._explore`` (bucket
    queue of ``n_slots`` buckets; ``overflow`` when a cost needs more: call again with
    more) or, with ``use_heap``, ``Relaxation._explore_heap``. (The queues never grow
    inside the loop: arrays reassigned there would slow every access.)"""
    n_facts = bits.shape[0]
    n_act = costs.shape[0]
    cost = np.full(n_facts, UNREACHED, dtype=np.int64)
    sup = np.full(n_facts, -1, dtype=np.int64)
    is_goal = np.zeros(n_facts, dtype=np.uint8)
    for g in goal:
        is_goal[g] = 1
    for f in range(n_facts):
        if (bits[f] or defaults[f]) and (relevant[f] or is_goal[f]):
            cost[f] = 0
    need = np.zeros(n_facts, dtype=np.uint8)
    left = 0
    for g in goal:
        if cost[g] != 0:
            need[g] = 1
            left += 1
    remaining = n_pre.copy()
    acc = np.zeros(n_act, dtype=np.int64)
    if use_heap:
        heap = np.empty(n_facts + add_idx.shape[0], dtype=np.int64)
        n = 0
        for f in range(n_facts):
            if cost[f] == 0:
                n = _push(heap, n, f)
        for a in no_pre:
            c = costs[a]
            for j in range(add_ptr[a], add_ptr[a + 1]):
                g = add_idx[j]
                if c < cost[g]:
                    cost[g] = c
                    sup[g] = a
                    n = _push(heap, n, c * n_facts + g)
        while n > 0 and left > 0:
            key, n = _pop(heap, n)
            c = key // n_facts
            f = key - c * n_facts
            if cost[f] != c or need[f] == 2:
                continue
            if need[f]:
                need[f] = 2
                left -= 1
                if left == 0:
                    break
            for j in range(pre_of_ptr[f], pre_of_ptr[f + 1]):
                a = pre_of_idx[j]
                remaining[a] -= 1
                if use_max:
                    if c > acc[a]:
                        acc[a] = c
                else:
                    acc[a] += c
                if remaining[a] == 0:
                    nc = acc[a] + costs[a]
                    for k in range(add_ptr[a], add_ptr[a + 1]):
                        g = add_idx[k]
                        if nc < cost[g]:
                            cost[g] = nc
                            sup[g] = a
                            n = _push(heap, n, nc * n_facts + g)
        return cost, sup, left == 0, False
    # bucket queue: entries in one array, each bucket a linked list in insertion order
    # (each entry is a fact of the state or a strict improvement by an action's one firing)
    cap = n_facts + add_idx.shape[0]
    q_fact = np.empty(cap, dtype=np.int64)
    q_next = np.empty(cap, dtype=np.int64)
    head = np.full(n_slots, -1, dtype=np.int64)
    tail = np.full(n_slots, -1, dtype=np.int64)
    n_buckets = 1   # len(buckets) of the Python version
    n = 0
    for f in range(n_facts):
        if cost[f] == 0:
            q_fact[n] = f
            q_next[n] = -1
            if tail[0] == -1:
                head[0] = n
            else:
                q_next[tail[0]] = n
            tail[0] = n
            n += 1
    for a in no_pre:
        c = costs[a]
        for j in range(add_ptr[a], add_ptr[a + 1]):
            g = add_idx[j]
            if c < cost[g]:
                cost[g] = c
                sup[g] = a
                if c >= n_slots:
                    return cost, sup, False, True
                if c + 1 > n_buckets:
                    n_buckets = c + 1
                q_fact[n] = g
                q_next[n] = -1
                if tail[c] == -1:
                    head[c] = n
                else:
                    q_next[tail[c]] = n
                tail[c] = n
                n += 1
    c = 0
    while left > 0 and c < n_buckets:
        i = head[c]
        while i != -1:  # the bucket grows while taken (zero-cost actions)
            f = q_fact[i]
            if cost[f] == c:
                if need[f]:
                    left -= 1
                    if left == 0:
                        break
                for j in range(pre_of_ptr[f], pre_of_ptr[f + 1]):
                    a = pre_of_idx[j]
                    r = remaining[a] - 1
                    remaining[a] = r
                    if use_max:
                        if c > acc[a]:
                            acc[a] = c
                    else:
                        acc[a] += c
                    if r == 0:
                        nc = acc[a] + costs[a]
                        for k in range(add_ptr[a], add_ptr[a + 1]):
                            g = add_idx[k]
                            if nc < cost[g]:
                                cost[g] = nc
                                sup[g] = a
                                if nc >= n_slots:
                                    return cost, sup, False, True
                                if nc + 1 > n_buckets:
                                    n_buckets = nc + 1
                                q_fact[n] = g
                                q_next[n] = -1
                                if tail[nc] == -1:
                                    head[nc] = n
                                else:
                                    q_next[tail[nc]] = n
                                tail[nc] = n
                                n += 1
            i = q_next[i]
        c += 1
    return cost, sup, left == 0, False


@numba.njit(cache=True, nogil=True)
def extract(bits, defaults, goal, cost, sup, pres_ptr, pres_idx, costs, owner, level, counted,
            total):
    """FF's backchaining from the ``goal`` facts through the supporters, as
    ``Relaxation._extract``: marks each chosen action's level (``level[a]``: the h^add
    cost at which it became applicable; -1 not chosen) and each counted operator
    (``counted``), both updated in place; returns ``total`` plus the chosen actions'
    cost (each operator counted once)."""
    n_facts = bits.shape[0]
    seen = np.zeros(n_facts, dtype=np.uint8)
    stack = np.empty(n_facts, dtype=np.int64)
    top = 0
    for g in goal:
        if not (bits[g] or defaults[g]) and not seen[g]:
            seen[g] = 1
            stack[top] = g
            top += 1
    while top > 0:
        top -= 1
        f = stack[top]
        a = sup[f]
        if level[a] >= 0:
            continue
        ca = costs[a]
        level[a] = cost[f] - ca
        op = owner[a]
        if op >= 0:
            if counted[op]:
                ca = 0  # another effect of an operator already counted
            else:
                counted[op] = 1
        total += ca
        for j in range(pres_ptr[a], pres_ptr[a + 1]):
            p = pres_idx[j]
            if not seen[p] and not (bits[p] or defaults[p]):
                seen[p] = 1
                stack[top] = p
                top += 1
    return total


@numba.njit(cache=True, nogil=True)
def ordered(level, owner, n_ops):
    """The chosen actions' operators by (level, action), each operator once."""
    n_act = level.shape[0]
    k = 0
    for a in range(n_act):
        if level[a] >= 0:
            k += 1
    keys = np.empty(k, dtype=np.int64)
    k = 0
    for a in range(n_act):
        if level[a] >= 0:
            keys[k] = level[a] * n_act + a
            k += 1
    keys.sort()
    out = np.empty(k, dtype=np.int64)
    taken = np.zeros(n_ops, dtype=np.uint8)
    m = 0
    for i in range(k):
        a = keys[i] % n_act
        op = owner[a]
        if op >= 0 and not taken[op]:
            taken[op] = 1
            out[m] = op
            m += 1
    return out[:m]


@numba.njit(cache=True, nogil=True)
def relaxed_plan(bits, goal, use_heap, n_slots, pre_of_ptr, pre_of_idx, add_ptr, add_idx, pres_ptr,
                 pres_idx, costs, n_pre, no_pre, owner, relevant, defaults, n_ops):
    """Exploration (h^add), extraction and ordering in one call: ``(reached, overflow,
    cost, operator indices in order)``."""
    cost, sup, ok, over = explore(bits, goal, False, use_heap, n_slots, pre_of_ptr,
                                  pre_of_idx, add_ptr, add_idx, costs, n_pre, no_pre,
                                  relevant, defaults)
    if not ok:
        return False, over, 0, np.empty(0, dtype=np.int64)
    level = np.full(costs.shape[0], -1, dtype=np.int64)
    counted = np.zeros(n_ops, dtype=np.uint8)
    total = extract(bits, defaults, goal, cost, sup, pres_ptr, pres_idx, costs, owner, level,
                    counted, 0)
    return True, False, total, ordered(level, owner, n_ops)


@numba.njit(cache=True, nogil=True)
def relaxed_plan_split(bits, goal, part, use_heap, n_slots, pre_of_ptr, pre_of_idx, add_ptr, add_idx,
                       pres_ptr, pres_idx, costs, n_pre, no_pre, owner, relevant, defaults,
                       n_ops):
    """The relaxed plan of ``goal`` with the cost of its part supporting the goal facts
    flagged in ``part`` (uint8 per goal fact): ``(reached, overflow, cost, part's cost,
    operator indices in order)``."""
    cost, sup, ok, over = explore(bits, goal, False, use_heap, n_slots, pre_of_ptr,
                                  pre_of_idx, add_ptr, add_idx, costs, n_pre, no_pre,
                                  relevant, defaults)
    if not ok:
        return False, over, 0, 0, np.empty(0, dtype=np.int64)
    level = np.full(costs.shape[0], -1, dtype=np.int64)
    counted = np.zeros(n_ops, dtype=np.uint8)
    sub = goal[part != 0]
    rest = goal[part == 0]
    part_cost = extract(bits, defaults, sub, cost, sup, pres_ptr, pres_idx, costs, owner,
                        level, counted, 0)
    total = extract(bits, defaults, rest, cost, sup, pres_ptr, pres_idx, costs, owner, level,
                    counted, part_cost)
    return True, False, total, part_cost, ordered(level, owner, n_ops)


class Kernels:
    """The compiled relaxation of one index (:class:`Arrays`); the bucket queue's size
    doubles whenever a cost overflows it (the call is then repeated)."""

    def __init__(self, arrays: Arrays, use_heap: bool):
        self.a = arrays
        self.use_heap = use_heap
        self.n_slots = 256

    def explore(self, bits: np.ndarray, goal: np.ndarray, use_max: bool):
        """``(cost, sup, reached)`` (see :func:`explore`)."""
        a = self.a
        while True:
            cost, sup, ok, over = explore(bits, goal, use_max, self.use_heap, self.n_slots,
                                          a.pre_of_ptr, a.pre_of_idx, a.add_ptr, a.add_idx,
                                          a.costs, a.n_pre, a.no_pre, a.relevant, a.defaults)
            if not over:
                return cost, sup, ok
            self.n_slots *= 2

    def relaxed_plan(self, bits: np.ndarray, goal: np.ndarray):
        """``(reached, cost, operator indices)`` (see :func:`relaxed_plan`)."""
        a = self.a
        while True:
            ok, over, total, order = relaxed_plan(
                bits, goal, self.use_heap, self.n_slots, a.pre_of_ptr, a.pre_of_idx,
                a.add_ptr, a.add_idx, a.pres_ptr, a.pres_idx, a.costs, a.n_pre, a.no_pre,
                a.owner, a.relevant, a.defaults, a.n_ops)
            if not over:
                return ok, total, order
            self.n_slots *= 2

    def relaxed_plan_split(self, bits: np.ndarray, goal: np.ndarray, part: np.ndarray):
        """``(reached, cost, part's cost, operator indices)``."""
        a = self.a
        while True:
            ok, over, total, part_cost, order = relaxed_plan_split(
                bits, goal, part, self.use_heap, self.n_slots, a.pre_of_ptr, a.pre_of_idx,
                a.add_ptr, a.add_idx, a.pres_ptr, a.pres_idx, a.costs, a.n_pre, a.no_pre,
                a.owner, a.relevant, a.defaults, a.n_ops)
            if not over:
                return ok, total, part_cost, order
            self.n_slots *= 2


def build(pre_of: list, adds: list, pres: list, costs: list, no_pre: list, owner: list,
          relevant: list[int], defaults: list[int], n_ops: int) -> Arrays:
    """:class:`Arrays` of an index given as lists (``relevant``/``defaults``: fact lists)."""
    n_facts = len(pre_of)
    pre_of_ptr, pre_of_idx = csr(pre_of)
    add_ptr, add_idx = csr(adds)
    pres_ptr, pres_idx = csr(pres)
    rel = np.zeros(n_facts, dtype=np.uint8)
    rel[list(relevant)] = 1
    dflt = np.zeros(n_facts, dtype=np.uint8)
    dflt[list(defaults)] = 1
    return Arrays(pre_of_ptr, pre_of_idx, add_ptr, add_idx, pres_ptr, pres_idx,
                  np.asarray(costs, dtype=np.int64),
                  np.asarray([len(p) for p in pres], dtype=np.int64),
                  np.asarray(no_pre, dtype=np.int64), np.asarray(owner, dtype=np.int64),
                  rel, dflt, n_ops)


def warm() -> None:
    """Compile (or load from the disk cache) every kernel, on a two-fact index."""
    arrays = build(pre_of=[[0], []], adds=[[1]], pres=[[0]], costs=[1], no_pre=[], owner=[0],
                   relevant=[0, 1], defaults=[], n_ops=1)
    bits = np.array([1, 0], dtype=np.uint8)
    goal = np.array([1], dtype=np.int64)
    for heap in (False, True):
        k = Kernels(arrays, heap)
        for use_max in (False, True):
            k.explore(bits, goal, use_max)
        k.relaxed_plan(bits, goal)
        k.relaxed_plan_split(bits, goal, np.array([1], dtype=np.uint8))
