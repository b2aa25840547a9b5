"""The delete relaxation's hot loops compiled with numba: the exploration (h^max / h^add
costs and best supporters) and FF's relaxed-plan extraction.

:class:`explicable.heuristics.relaxed.Relaxation` switches to these kernels once a process
has spent a while in its pure-Python loops (or once they are loaded anyway); both give the
same values, supporters and relaxed plans: the same queue discipline and the same tie
breaking (a bucket queue whose buckets are taken in insertion order, or a heap ordered by
``(cost, fact)``). The kernels are compiled once a machine (``cache=True`` keeps them on
disk) and numba is imported only when this module is, so small tasks and the command
line's start-up never pay for it.

A relaxation index is one ``int64`` array (:func:`pack`: a header of offsets, then the CSR
arrays: the users of each fact, the effects and the preconditions of each relaxed action,
costs, precondition counts, actions without preconditions, owners, relevant facts, derived
defaults), so that a call passes few arguments: numba's dispatch costs about half a
microsecond an argument. States come in as the bytes of their bit set.
"""

from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np

#: the cost of an unreached fact
UNREACHED = np.int64(1) << 62
#: the index of the bit ``b`` (a power of 2 below 256): ``_LOW_BIT[b]``
_LOW_BIT = np.array([max(b.bit_length() - 1, 0) for b in range(256)], dtype=np.int64)

#: what :func:`evaluate` computes
HMAX, HADD, PLAN, SPLIT = 0, 1, 2, 3
#: :func:`evaluate`'s status
UNREACHABLE, OK, OVERFLOW = 0, 1, 2

# the header of a packed index: counts, then the start of each part
_N_FACTS, _N_ACT, _N_OPS, _N_NOPRE = 0, 1, 2, 3
_PRE_OF_PTR, _PRE_OF_IDX, _ADD_PTR, _ADD_IDX, _PRES_PTR, _PRES_IDX = 4, 5, 6, 7, 8, 9
_COSTS, _N_PRE, _NO_PRE, _OWNER, _RELEVANT, _DEFAULTS, _N_ADDS = 10, 11, 12, 13, 14, 15, 16
_N_DEFAULT_LIST, _DEFAULT_LIST = 17, 18
_HEADER = 19


def _csr(rows: list) -> tuple[list[int], list[int]]:
    ptr = [0]
    idx: list[int] = []
    for r in rows:
        idx.extend(r)
        ptr.append(len(idx))
    return ptr, idx


def pack(pre_of: list, adds: list, pres: list, costs: list, no_pre: list, owner: list,
         relevant: list[int], defaults: list[int], n_ops: int) -> np.ndarray:
    """One relaxation index as a packed ``int64`` array (``relevant``/``defaults``: lists
    of facts)."""
    n_facts, n_act = len(pre_of), len(pres)
    rel = [0] * n_facts
    for f in relevant:
        rel[f] = 1
    dflt = [0] * n_facts
    for f in defaults:
        dflt[f] = 1
    pre_of_ptr, pre_of_idx = _csr(pre_of)
    add_ptr, add_idx = _csr(adds)
    pres_ptr, pres_idx = _csr(pres)
    parts = [pre_of_ptr, pre_of_idx, add_ptr, add_idx, pres_ptr, pres_idx, list(costs),
             [len(p) for p in pres], list(no_pre), list(owner), rel, dflt]
    default_list = sorted(set(defaults))
    header = [n_facts, n_act, n_ops, len(no_pre)] + [0] * (len(parts) + 1) \
        + [len(default_list), 0]
    header[_N_ADDS] = len(add_idx)
    at = _HEADER
    starts = []
    for part in [*parts, default_list]:
        starts.append(at)
        at += len(part)
    for i in range(len(parts)):
        header[_PRE_OF_PTR + i] = starts[i]
    header[_DEFAULT_LIST] = starts[-1]
    data = np.empty(at, dtype=np.int64)
    data[:_HEADER] = header
    for start, part in zip(starts, [*parts, default_list], strict=True):
        data[start:start + len(part)] = part
    return data


@numba.njit(cache=True, nogil=True, inline="always")
def _push(heap, n, key):
    """Push ``key`` onto the binary min-heap ``heap[:n]`` (room for it assumed); the new
    size."""
    i = n
    while i > 0:
        parent = (i - 1) >> 1
        if heap[parent] <= key:
            break
        heap[i] = heap[parent]
        i = parent
    heap[i] = key
    return n + 1


@numba.njit(cache=True, nogil=True, inline="always")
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
def _explore(state, goal, use_max, use_heap, n_slots, d, cost, sup):
    """Fill ``cost`` and ``sup`` (the best supporter) of the facts reached from ``state``
    (the bytes of its bit set), stopping once every ``goal`` fact is reached; unreached
    facts cost :data:`UNREACHED`. Returns :data:`OK`, :data:`UNREACHABLE` or
    :data:`OVERFLOW` (a cost beyond the bucket queue's ``n_slots``: call again with more).
    The same propagation as ``Relaxation._explore`` (bucket queue) or, with ``use_heap``,
    ``Relaxation._explore_heap``. (The queues never grow inside the loops: arrays
    reassigned there would slow every access.)"""
    n_facts = d[_N_FACTS]
    n_act = d[_N_ACT]
    pre_of_ptr = d[_PRE_OF_PTR]
    pre_of_idx = d[_PRE_OF_IDX]
    add_ptr = d[_ADD_PTR]
    add_idx = d[_ADD_IDX]
    costs = d[_COSTS]
    rel = d[_RELEVANT]
    cost[:] = UNREACHED
    sup[:] = -1
    is_goal = np.zeros(n_facts, dtype=np.uint8)
    for g in goal:
        is_goal[g] = 1
    n_bytes = min(len(state), (n_facts + 7) >> 3)
    for byte in range(n_bytes):   # the facts of the state (its set bits)
        bits = np.int64(state[byte])
        while bits:
            low = bits & -bits
            f = (byte << 3) + _LOW_BIT[low]
            bits ^= low
            if f < n_facts and (d[rel + f] or is_goal[f]):
                cost[f] = 0
    for i in range(d[_N_DEFAULT_LIST]):   # and the derived defaults
        f = d[d[_DEFAULT_LIST] + i]
        if d[rel + f] or is_goal[f]:
            cost[f] = 0
    need = np.zeros(n_facts, dtype=np.uint8)
    left = 0
    for g in goal:
        if cost[g] != 0:
            need[g] = 1
            left += 1
    remaining = d[d[_N_PRE]:d[_N_PRE] + n_act].copy()
    acc = np.zeros(n_act, dtype=np.int64)
    no_pre = d[d[_NO_PRE]:d[_NO_PRE] + d[_N_NOPRE]]
    # every queue entry is a fact of the state or a strict improvement made by one
    # action's only firing
    cap = n_facts + d[_N_ADDS]
    if use_heap:
        heap = np.empty(cap, dtype=np.int64)
        n = 0
        for f in range(n_facts):
            if cost[f] == 0:
                n = _push(heap, n, f)
        for a in no_pre:
            c = d[costs + a]
            for j in range(d[add_ptr + a], d[add_ptr + a + 1]):
                g = d[add_idx + j]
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
            for j in range(d[pre_of_ptr + f], d[pre_of_ptr + f + 1]):
                a = d[pre_of_idx + j]
                remaining[a] -= 1
                if use_max:
                    if c > acc[a]:
                        acc[a] = c
                else:
                    acc[a] += c
                if remaining[a] == 0:
                    nc = acc[a] + d[costs + a]
                    for k in range(d[add_ptr + a], d[add_ptr + a + 1]):
                        g = d[add_idx + k]
                        if nc < cost[g]:
                            cost[g] = nc
                            sup[g] = a
                            n = _push(heap, n, nc * n_facts + g)
        return OK if left == 0 else UNREACHABLE
    # bucket queue: the entries in one array, each bucket a linked list in insertion order
    # (the append is written out at its three places: an inlined helper measured 25 %
    # slower on transport p06)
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
        c = d[costs + a]
        for j in range(d[add_ptr + a], d[add_ptr + a + 1]):
            g = d[add_idx + j]
            if c < cost[g]:
                cost[g] = c
                sup[g] = a
                if c >= n_slots:
                    return OVERFLOW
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
                for j in range(d[pre_of_ptr + f], d[pre_of_ptr + f + 1]):
                    a = d[pre_of_idx + j]
                    r = remaining[a] - 1
                    remaining[a] = r
                    if use_max:
                        if c > acc[a]:
                            acc[a] = c
                    else:
                        acc[a] += c
                    if r == 0:
                        nc = acc[a] + d[costs + a]
                        for k in range(d[add_ptr + a], d[add_ptr + a + 1]):
                            g = d[add_idx + k]
                            if nc < cost[g]:
                                cost[g] = nc
                                sup[g] = a
                                if nc >= n_slots:
                                    return OVERFLOW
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
    return OK if left == 0 else UNREACHABLE


@numba.njit(cache=True, nogil=True)
def _extract(state, goal, d, cost, sup, level, counted, total, chosen, n_chosen):
    """FF's backchaining from the ``goal`` facts through the supporters, as
    ``Relaxation._extract``: marks each chosen action's level (``level[a]``: the h^add
    cost at which it became applicable; -1 not chosen) and each counted operator
    (``counted``), and lists the chosen actions in ``chosen[n_chosen:]``, all updated in
    place; returns ``total`` plus the chosen actions' cost (each operator counted once)
    and the new ``n_chosen``."""
    n_facts = d[_N_FACTS]
    pres_ptr = d[_PRES_PTR]
    pres_idx = d[_PRES_IDX]
    costs = d[_COSTS]
    owner = d[_OWNER]
    dflt = d[_DEFAULTS]
    n_bytes = len(state)
    # facts of the state (and the defaults) are never chased
    seen = np.zeros(n_facts, dtype=np.uint8)
    stack = np.empty(n_facts, dtype=np.int64)
    top = 0
    for g in goal:
        if not seen[g]:
            seen[g] = 1
            byte = g >> 3
            if not ((byte < n_bytes and (state[byte] >> (g & 7)) & 1) or d[dflt + g]):
                stack[top] = g
                top += 1
    while top > 0:
        top -= 1
        f = stack[top]
        a = sup[f]
        if level[a] >= 0:
            continue
        ca = d[costs + a]
        level[a] = cost[f] - ca
        chosen[n_chosen] = a
        n_chosen += 1
        op = d[owner + a]
        if op >= 0:
            if counted[op]:
                ca = 0  # another effect of an operator already counted
            else:
                counted[op] = 1
        total += ca
        for j in range(d[pres_ptr + a], d[pres_ptr + a + 1]):
            p = d[pres_idx + j]
            if not seen[p]:
                seen[p] = 1
                byte = p >> 3
                if not ((byte < n_bytes and (state[byte] >> (p & 7)) & 1) or d[dflt + p]):
                    stack[top] = p
                    top += 1
    return total, n_chosen


@numba.njit(cache=True, nogil=True)
def _ordered(level, chosen, d):
    """The ``chosen`` actions' operators by (level, action), each operator once."""
    n_act = d[_N_ACT]
    owner = d[_OWNER]
    k = chosen.shape[0]
    keys = np.empty(k, dtype=np.int64)
    for i in range(k):
        a = chosen[i]
        keys[i] = level[a] * n_act + a
    keys.sort()
    out = np.empty(k, dtype=np.int64)
    taken = np.zeros(d[_N_OPS], dtype=np.uint8)
    m = 0
    for i in range(k):
        a = keys[i] % n_act
        op = d[owner + a]
        if op >= 0 and not taken[op]:
            taken[op] = 1
            out[m] = op
            m += 1
    return out[:m]


@numba.njit(cache=True, nogil=True)
def _applicable(state, order, d):
    """Per operator of ``order``, whether its precondition holds in ``state`` (FF's
    helpful actions among a relaxed plan's operators)."""
    pres_ptr = d[_PRES_PTR]
    pres_idx = d[_PRES_IDX]
    n_bytes = len(state)
    out = np.zeros(order.shape[0], dtype=np.uint8)
    for i in range(order.shape[0]):
        op = order[i]
        ok = 1
        for j in range(d[pres_ptr + op], d[pres_ptr + op + 1]):
            f = d[pres_idx + j]
            byte = f >> 3
            if byte >= n_bytes or not (state[byte] >> (f & 7)) & 1:
                ok = 0
                break
        out[i] = ok
    return out


@numba.njit(cache=True, nogil=True)
def evaluate(state, goal, part, d, mode, use_heap, n_slots):
    """One relaxed evaluation of ``state`` (bytes of its bit set) for the ``goal`` facts
    (``int64``) on the packed index ``d``: ``(status, value, part's value, operators)``.

    ``mode`` :data:`HMAX` / :data:`HADD`: the value is h^max / h^add. :data:`PLAN`: FF's
    relaxed plan (h^add supporters), its cost and its operators in order (by the level at
    which each action became applicable, each operator once). :data:`SPLIT`: as
    :data:`PLAN`, and the cost of the part that supports the goal facts flagged in
    ``part`` (``uint8`` per goal fact), extracted first. ``status`` is :data:`OK`,
    :data:`UNREACHABLE` or :data:`OVERFLOW` (call again with more ``n_slots``). With
    :data:`PLAN` a last array flags the operators applicable in ``state`` (FF's helpful
    actions); empty otherwise."""
    n_facts = d[_N_FACTS]
    cost = np.empty(n_facts, dtype=np.int64)
    sup = np.empty(n_facts, dtype=np.int64)
    none = np.empty(0, dtype=np.int64)
    no_flags = np.empty(0, dtype=np.uint8)
    status = _explore(state, goal, mode == HMAX, use_heap, n_slots, d, cost, sup)
    if status != OK:
        return status, 0, 0, none, no_flags
    if mode == HMAX:
        best = 0
        for g in goal:
            if cost[g] > best:
                best = cost[g]
        return OK, best, 0, none, no_flags
    if mode == HADD:
        total = 0
        for g in goal:
            total += cost[g]
        return OK, total, 0, none, no_flags
    level = np.full(d[_N_ACT], -1, dtype=np.int64)
    counted = np.zeros(d[_N_OPS], dtype=np.uint8)
    chosen = np.empty(d[_N_ACT], dtype=np.int64)
    if mode == PLAN:
        total, k = _extract(state, goal, d, cost, sup, level, counted, 0, chosen, 0)
        order = _ordered(level, chosen[:k], d)
        return OK, total, 0, order, _applicable(state, order, d)
    part_cost, k = _extract(state, goal[part != 0], d, cost, sup, level, counted, 0,
                            chosen, 0)
    total, k = _extract(state, goal[part == 0], d, cost, sup, level, counted, part_cost,
                        chosen, k)
    return OK, total, part_cost, _ordered(level, chosen[:k], d), no_flags


class Kernels:
    """The compiled relaxation of one packed index; the bucket queue's size doubles
    whenever a cost overflows it (the call is then repeated)."""

    HMAX, HADD, PLAN, SPLIT = HMAX, HADD, PLAN, SPLIT

    def __init__(self, data: np.ndarray, use_heap: bool):
        self.data = data
        self.use_heap = use_heap
        self.n_slots = 256
        self._no_part = np.empty(0, dtype=np.uint8)

    @staticmethod
    def facts(facts: tuple[int, ...] | list[int]) -> np.ndarray:
        """Fact indices as the kernels' ``goal`` array."""
        return np.array(facts, dtype=np.int64)

    @staticmethod
    def flags(flags: list[int]) -> np.ndarray:
        """0/1 flags as the kernels' ``part`` array."""
        return np.array(flags, dtype=np.uint8)

    def __call__(self, state: bytes, goal: np.ndarray, mode: int,
                 part: np.ndarray | None = None
                 ) -> tuple[bool, int, int, np.ndarray, np.ndarray]:
        """``(reached, value, part's value, operator indices, their applicability)`` (see
        :func:`evaluate`)."""
        part = self._no_part if part is None else part
        while True:
            got = evaluate(state, goal, part, self.data, mode, self.use_heap, self.n_slots)
            if got[0] != OVERFLOW:
                return got[0] == OK, got[1], got[2], got[3], got[4]
            self.n_slots *= 2


def warm() -> None:
    """Compile (or load from the disk cache) the kernels, on a two-fact index."""
    data = pack(pre_of=[[0], []], adds=[[1]], pres=[[0]], costs=[1], no_pre=[], owner=[0],
                relevant=[0, 1], defaults=[], n_ops=1)
    goal = np.array([1], dtype=np.int64)
    kernels = Kernels(data, False)
    kernels(b"\x01", goal, SPLIT, np.array([1], dtype=np.uint8))
    # and the successor kernels with the argument types FF's search passes
    op = SimpleNamespace(index=0, pre_facts=(0,), clear=1, add=2, effects=())
    task = SimpleNamespace(operators=(op,), successor_order=(op,), axiom_layers=(),
                           facts=("a", "b"), derived_mask=0, derived_defaults=0)
    succ = Successors(task, kernels, goal)
    _, _, kids = succ.successors(1, succ.indices([0]), True)
    succ.evaluate(kids, [0], 1.0, True)
    succ.apply(1, 0)
    succ.applicable(1)


# -- successors: a task's transitions and axioms over states as bytes ------------------

# the header of a packed task: counts, then the start of each part
_T_N_FACTS, _T_N_OPS, _T_N_LAYERS, _T_N_DERIVED, _T_N_DEFAULTS = 0, 1, 2, 3, 4
(_T_ORDER, _T_PRE_PTR, _T_PRE_IDX, _T_CLR_PTR, _T_CLR_IDX, _T_ADD_PTR, _T_ADD_IDX,
 _T_EFF_PTR, _T_ECOND_PTR, _T_ECOND_IDX, _T_ECLR_PTR, _T_ECLR_IDX, _T_EADD, _T_LAYER_PTR,
 _T_LAYER_REC, _T_AX_COND_PTR, _T_AX_COND_IDX, _T_AX_CLR_PTR, _T_AX_CLR_IDX, _T_AX_EFF,
 _T_DERIVED, _T_DEFAULTS) = range(5, 27)
_T_HEADER = 27


def _bits(mask: int) -> list[int]:
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def _byte_csr(masks: list[int], n_bytes: int) -> tuple[list[int], list[int]]:
    """Bit sets as, per set, its nonzero bytes ``index << 8 | value`` (CSR)."""
    if not masks:
        return [0], []
    raw = np.frombuffer(b"".join(m.to_bytes(n_bytes, "little") for m in masks),
                        dtype=np.uint8).reshape(len(masks), n_bytes)
    rows, cols = np.nonzero(raw)
    ptr = np.zeros(len(masks) + 1, dtype=np.int64)
    np.add.at(ptr, rows + 1, 1)
    return np.cumsum(ptr).tolist(), ((cols << 8) | raw[rows, cols]).tolist()


def pack_task(task) -> np.ndarray:
    """A task's operators (their successor order, preconditions, effects and conditional
    effects) and axioms (by layer, with the derived facts and their defaults) as one packed
    ``int64`` array for :func:`successor` and :func:`successors`. The facts an effect
    clears (whole variables) are stored as bytes: ``index << 8 | the byte's bits``."""
    ops = task.operators
    n_bytes = max(1, (len(task.facts) + 7) // 8)
    pre_ptr, pre_idx = _csr([op.pre_facts for op in ops])
    clr_ptr, clr_idx = _byte_csr([op.clear for op in ops], n_bytes)
    add_ptr, add_idx = _csr([_bits(op.add) for op in ops])
    effects = [e for op in ops for e in op.effects]
    eff_ptr, _ = _csr([[0] * len(op.effects) for op in ops])
    econd_ptr, econd_idx = _csr([e.cond_facts for e in effects])
    eclr_ptr, eclr_idx = _byte_csr([e.clear for e in effects], n_bytes)
    eadd = [e.add_fact for e in effects]
    layers = task.axiom_layers
    layer_ptr, _ = _csr([[0] * len(axs) for axs, _ in layers])
    layer_rec = [int(rec) for _, rec in layers]
    axioms = [ax for axs, _ in layers for ax in axs]
    ax_cond_ptr, ax_cond_idx = _csr([ax.condition_facts for ax in axioms])
    ax_clr_ptr, ax_clr_idx = _byte_csr([ax.clear for ax in axioms], n_bytes)
    ax_eff = [ax.effect.bit_length() - 1 for ax in axioms]
    derived = _bits(task.derived_mask)
    defaults = _bits(task.derived_defaults)
    parts = [[op.index for op in task.successor_order], pre_ptr, pre_idx, clr_ptr, clr_idx,
             add_ptr, add_idx, eff_ptr, econd_ptr, econd_idx, eclr_ptr, eclr_idx, eadd,
             layer_ptr, layer_rec, ax_cond_ptr, ax_cond_idx, ax_clr_ptr, ax_clr_idx, ax_eff,
             derived, defaults]
    header = [len(task.facts), len(ops), len(layers), len(derived), len(defaults)]
    header += [0] * len(parts)
    at = _T_HEADER
    for i, part in enumerate(parts):
        header[_T_ORDER + i] = at
        at += len(part)
    data = np.empty(at, dtype=np.int64)
    data[:_T_HEADER] = header
    for i, part in enumerate(parts):
        start = header[_T_ORDER + i]
        data[start:start + len(part)] = part
    return data


@numba.njit(cache=True, nogil=True, inline="always")
def _holds(state, f):
    return (state[f >> 3] >> (f & 7)) & 1


@numba.njit(cache=True, nogil=True)
def _applies(state, op, t):
    """Whether operator ``op``'s precondition holds in ``state``."""
    pre_ptr = t[_T_PRE_PTR]
    pre_idx = t[_T_PRE_IDX]
    for j in range(t[pre_ptr + op], t[pre_ptr + op + 1]):  # noqa: SIM110 (numba: no generators)
        if not _holds(state, t[pre_idx + j]):
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _evaluate_axioms(state, t):
    """``Task.evaluate_axioms`` in place: the derived facts reset to their defaults, then
    each layer's axioms in order (a recursive layer to a fixpoint, another in one pass)."""
    for i in range(t[_T_N_DERIVED]):
        f = t[t[_T_DERIVED] + i]
        state[f >> 3] &= 255 - (1 << (f & 7))
    for i in range(t[_T_N_DEFAULTS]):
        f = t[t[_T_DEFAULTS] + i]
        state[f >> 3] |= 1 << (f & 7)
    layer_ptr = t[_T_LAYER_PTR]
    cond_ptr = t[_T_AX_COND_PTR]
    cond_idx = t[_T_AX_COND_IDX]
    clr_ptr = t[_T_AX_CLR_PTR]
    clr_idx = t[_T_AX_CLR_IDX]
    ax_eff = t[_T_AX_EFF]
    for layer in range(t[_T_N_LAYERS]):
        recursive = t[t[_T_LAYER_REC] + layer]
        changed = True
        while changed:
            changed = False
            for a in range(t[layer_ptr + layer], t[layer_ptr + layer + 1]):
                e = t[ax_eff + a]
                if _holds(state, e):
                    continue
                ok = True
                for j in range(t[cond_ptr + a], t[cond_ptr + a + 1]):
                    if not _holds(state, t[cond_idx + j]):
                        ok = False
                        break
                if not ok:
                    continue
                for j in range(t[clr_ptr + a], t[clr_ptr + a + 1]):
                    x = t[clr_idx + j]
                    state[x >> 8] &= 255 ^ (x & 255)
                state[e >> 3] |= 1 << (e & 7)
                changed = True
            if not recursive:
                break


@numba.njit(cache=True, nogil=True)
def _successor(state, op, t, out, axioms=True):
    """``Task.apply``: the successor of ``state`` under ``op`` (applicable) into ``out``
    (conditional effects tested in ``state``, then the axioms; without ``axioms`` the
    derived facts are cleared instead)."""
    out[:] = state
    clr_ptr = t[_T_CLR_PTR]
    clr_idx = t[_T_CLR_IDX]
    add_ptr = t[_T_ADD_PTR]
    add_idx = t[_T_ADD_IDX]
    for j in range(t[clr_ptr + op], t[clr_ptr + op + 1]):
        x = t[clr_idx + j]
        out[x >> 8] &= 255 ^ (x & 255)
    for j in range(t[add_ptr + op], t[add_ptr + op + 1]):
        f = t[add_idx + j]
        out[f >> 3] |= 1 << (f & 7)
    eff_ptr = t[_T_EFF_PTR]
    econd_ptr = t[_T_ECOND_PTR]
    econd_idx = t[_T_ECOND_IDX]
    eclr_ptr = t[_T_ECLR_PTR]
    eclr_idx = t[_T_ECLR_IDX]
    eadd = t[_T_EADD]
    for e in range(t[eff_ptr + op], t[eff_ptr + op + 1]):
        ok = True
        for j in range(t[econd_ptr + e], t[econd_ptr + e + 1]):
            if not _holds(state, t[econd_idx + j]):
                ok = False
                break
        if ok:
            for j in range(t[eclr_ptr + e], t[eclr_ptr + e + 1]):
                x = t[eclr_idx + j]
                out[x >> 8] &= 255 ^ (x & 255)
            f = t[eadd + e]
            out[f >> 3] |= 1 << (f & 7)
    if axioms:
        _evaluate_axioms(out, t)
    else:
        _reset_derived(out, t)


@numba.njit(cache=True, nogil=True)
def _reset_derived(state, t):
    """Clear the derived facts of ``state`` (the part axioms do not depend on stays)."""
    for i in range(t[_T_N_DERIVED]):
        f = t[t[_T_DERIVED] + i]
        state[f >> 3] &= 255 - (1 << (f & 7))


@numba.njit(cache=True, nogil=True)
def successor(state, op, t):
    """The successor of ``state`` (``uint8`` bytes of its bit set) under operator ``op``
    on the packed task ``t`` (:func:`pack_task`), as a new array."""
    out = np.empty(len(state), dtype=np.uint8)
    _successor(state, op, t, out)
    return out


@numba.njit(cache=True, nogil=True)
def applicable(state, t):
    """The operators applicable in ``state``, in ``Task.applicable``'s order."""
    n_ops = t[_T_N_OPS]
    out = np.empty(n_ops, dtype=np.int64)
    k = 0
    for i in range(n_ops):
        op = t[t[_T_ORDER] + i]
        if _applies(state, op, t):
            out[k] = op
            k += 1
    return out[:k]


@numba.njit(cache=True, nogil=True)
def successors(state, helpful, widen, t):
    """The successors of ``state`` (``uint8`` bytes) by the ``helpful`` operators (in their
    order) and, with ``widen``, by the other applicable operators (in ``Task.applicable``'s
    order), with their derived facts cleared (axioms depend on the other facts only, so
    two successors with the same other facts are the same state; :func:`evaluate_rows`
    derives them): ``(operators, successor states: a row each)``."""
    n_ops = t[_T_N_OPS]
    ops = np.empty(n_ops, dtype=np.int64)
    mark = np.zeros(n_ops, dtype=np.uint8)
    k = 0
    for op in helpful:
        ops[k] = op
        mark[op] = 1
        k += 1
    if widen:
        for i in range(n_ops):
            op = t[t[_T_ORDER] + i]
            if not mark[op] and _applies(state, op, t):
                ops[k] = op
                k += 1
    kids = np.empty((k, len(state)), dtype=np.uint8)
    for i in range(k):
        _successor(state, ops[i], t, kids[i], False)
    return ops[:k], kids


#: :func:`evaluate_rows` met a goal state
GOAL = 3


@numba.njit(cache=True, nogil=True)
def evaluate_rows(states, rows, h_best, first, t, goal, d, use_heap, n_slots):
    """The ``rows`` of ``states`` (from :func:`successors`), in order: their derived facts
    (in place), then, unless the state is a goal, FF's relaxed plan (:func:`evaluate` in
    :data:`PLAN` mode on the packed index ``d`` for ``goal``); stopping at a goal state
    and, with ``first``, after the first ``h`` below ``h_best`` (hill-climbing's first
    improvement). Returns ``(status, h of each row evaluated (-1: relaxed-unreachable),
    their helpful actions: pointers, indices)``; ``status`` is :data:`OK`, :data:`GOAL`
    (the row after the evaluated ones is a goal) or :data:`OVERFLOW` (call again with more
    ``n_slots``)."""
    k = rows.shape[0]
    hs = np.empty(k, dtype=np.int64)
    hptr = np.zeros(k + 1, dtype=np.int64)
    cap = 64
    hidx = np.empty(cap, dtype=np.int64)
    m = 0
    part = np.empty(0, dtype=np.uint8)
    axioms = t[_T_N_LAYERS] > 0 or t[_T_N_DERIVED] > 0
    for i in range(k):
        state = states[rows[i]]
        if axioms:
            _evaluate_axioms(state, t)
        reached = True
        for g in goal:
            if not _holds(state, g):
                reached = False
                break
        if reached:
            return GOAL, hs[:i], hptr[:i + 1], hidx[:m]
        status, value, _, order, usable = evaluate(state, goal, part, d, PLAN, use_heap,
                                                   n_slots)
        if status == OVERFLOW:
            return OVERFLOW, hs[:0], hptr[:1], hidx[:0]
        hptr[i + 1] = m
        if status == UNREACHABLE:
            hs[i] = -1
            continue
        hs[i] = value
        for j in range(order.shape[0]):
            if usable[j]:
                if m == cap:
                    grown = np.empty(2 * cap, dtype=np.int64)
                    grown[:m] = hidx[:m]
                    hidx = grown
                    cap *= 2
                hidx[m] = order[j]
                m += 1
        hptr[i + 1] = m
        if first and value < h_best:
            return OK, hs[:i + 1], hptr[:i + 2], hidx[:m]
    return OK, hs, hptr, hidx[:m]


class Successors:
    """The compiled successor generation of one task (:func:`pack_task`) and FF's
    evaluation of successors by the relaxation ``kernels`` for the ``goal`` facts."""

    def __init__(self, task, kernels: Kernels | None = None, goal: np.ndarray | None = None,
                 data: np.ndarray | None = None):
        self.data = pack_task(task) if data is None else data
        self.kernels = kernels
        self.goal = goal
        self.n_bytes = max(1, (len(task.facts) + 7) // 8)

    def state(self, state: int) -> np.ndarray:
        """A state (bit set) as the kernels' ``uint8`` array."""
        return np.frombuffer(state.to_bytes(self.n_bytes, "little"), dtype=np.uint8)

    @staticmethod
    def indices(ops: list[int]) -> np.ndarray:
        """Operator indices as :meth:`successors`' ``helpful`` array."""
        return np.array(ops, dtype=np.int64)

    def apply(self, state: int, op: int) -> int:
        """``Task.apply`` of operator index ``op``."""
        return int.from_bytes(successor(self.state(state), op, self.data).tobytes(),
                              "little")

    def applicable(self, state: int) -> list[int]:
        """``Task.applicable``'s operator indices."""
        return applicable(self.state(state), self.data).tolist()

    def successors(self, state: int, helpful: np.ndarray, widen: bool
                   ) -> tuple[list[int], list[int], np.ndarray]:
        """The successors of ``state`` (see :func:`successors`): ``(operators, their
        states without the derived facts, the states as the kernels' rows)``."""
        ops, kids = successors(self.state(state), helpful, widen, self.data)
        nb = self.n_bytes
        buf = kids.tobytes()
        return (ops.tolist(), [int.from_bytes(buf[i:i + nb], "little")
                               for i in range(0, len(buf), nb)], kids)

    def evaluate(self, kids: np.ndarray, rows: list[int], h_best: float, first: bool
                 ) -> tuple[list[int], list[int], np.ndarray, list[int], bool]:
        """The ``rows`` of ``kids`` (see :func:`evaluate_rows`): ``(h of each evaluated
        row, -1 for relaxed-unreachable; pointers into the helpful actions, the helpful
        actions' indices; the states of the evaluated rows and, when a goal stopped the
        evaluation, of the goal row after them, derived facts included; whether it did)``."""
        k = self.kernels
        rows_a = np.array(rows, dtype=np.int64)
        best = float(h_best)
        while True:
            got = evaluate_rows(kids, rows_a, best, first, self.data, self.goal, k.data,
                                k.use_heap, k.n_slots)
            if got[0] != OVERFLOW:
                break
            k.n_slots *= 2
        status, hs, hptr, hidx = got
        n = len(hs) + (status == GOAL)
        nb = self.n_bytes
        buf = kids[rows_a[:n]].tobytes()
        states = [int.from_bytes(buf[i:i + nb], "little") for i in range(0, len(buf), nb)]
        return hs.tolist(), hptr.tolist(), hidx, states, status == GOAL
