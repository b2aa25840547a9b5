"""Exact unit-cost distances to the public goal, for small tasks (part of ``progress``).

The perfect heuristic ``h*`` in the human's view (every action costs 1): the length of a
shortest plan from a state to the public goal. :class:`ExactDistances` computes it for every
state reachable from a root state by explicit search over the task *projected on the facts
relevant to the goal* (the relevance analysis of
:class:`explicable.heuristics.layers.RelaxedLayers`: facts and actions that cannot contribute
to the goal are dropped, e.g. the rover's ``visited`` facts for the public goal), then a
backward sweep from the goal states. The projection keeps every distance exact.

When the projected task has a *transport variable* (:class:`_Transport`: a variable moved
only by actions whose precondition and relevant effect are on it alone, e.g. the rover's
position moved by ``navigate``), the search runs on a compressed space instead: the
variable only takes the values at which some other action is applied (plus the root's),
and moving between them is one edge weighted by the transport graph's distance, so
``h*`` is a Dijkstra distance there (bucketed, the weights are small integers). Every
optimal plan is a sequence of non-transport actions joined by shortest moves, so the
distances are the same as those of the plain breadth-first search (the fallback when there
is no such variable, e.g. with axioms); a state between two non-transport actions (the
rover on its way) gets ``min`` over the next action of ``moves + 1 + h*(after)``.

The moves may also set *marker* facts: relevant facts that only moves add, that no
operator needs or removes, each move into a value adding the same ones, like the rover's
``visited`` facts when a hidden goal is part of the goal (FF-EXPD's private goals). The
compressed search then treats arriving at a marker's value as a stop of its own. Stopping
on a shortest path costs nothing more, so the distances stay exact. For such a goal, a
``base`` table of the goal without its markers answers every state that already has
them, and the search does not enter them. With one marker value ``w`` on top of the public
goal (one hidden goal: FF-EXPD's per-fact tables), the table needs no search of its own:
its distances follow from the public table's graph by one Dijkstra seeded with "go to
``w``, then on as for the public goal" (:meth:`ExactDistances._build_shared`); on the full
run's E3 problems that halves the cost of these tables, FF-EXPD's search time drops by
about 10 %.

When the explored space exceeds ``max_states`` the extractor gives up for that task and
emits no features (the relaxed progress features still apply); the count is of the states
actually explored (compressed ones when there is a transport variable).

Rover tasks of the paper's size (4 x 4) have a few hundred to a few thousand plain
projected states and about a sixth as many compressed ones (median 177 for the test plans
of ``benchmarks/bench_label.py``): building the table for a new problem takes ≈ 0.3 ms
(median; the plain search ≈ 3 ms).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

from explicable.heuristics.layers import RelaxedLayers, graph_distances
from explicable.model.task import Task

#: the distance of a state from which the goal is unreachable
UNSOLVABLE = 1 << 30

_NO_MOVES: dict[int, int] = {}
#: :meth:`ExactDistances._seed`'s answer when the base table does not know a state
_FAILED = object()
#: the most trigger-bit sets a transport keeps the candidates of (:meth:`_Transport.candidates`)
_CANDIDATES_KEPT = 50_000

class _AxiomMemo:
    """:meth:`~explicable.model.task.Task.evaluate_axioms` by state, for the plain
    searches, shared by the tasks whose axioms are the same bit patterns (the problems of
    one domain with the same objects, e.g. the blocks' renamed training copies: their
    tables meet the same states again and again, about 25 times each); at most
    :data:`_AXIOM_MEMO_SIZE` states (then it starts again)."""

    __slots__ = ("memo", "get")

    def __init__(self) -> None:
        self.memo: dict[int, int] = {}
        self.get = self.memo.get

    def put(self, state: int, derived: int) -> int:
        if len(self.memo) >= _AXIOM_MEMO_SIZE:
            self.memo.clear()
        self.memo[state] = derived
        return derived


#: the most states an :class:`_AxiomMemo` keeps
_AXIOM_MEMO_SIZE = 200_000
#: the most axiom structures :func:`_derived_of` keeps memos of
_AXIOM_MEMOS_KEPT = 16
#: the axioms' bit patterns -> their memo (a pure function of the state, whatever task
#: it came from)
_AXIOM_MEMOS: dict[tuple, _AxiomMemo] = {}
#: task -> the key of its axioms in :data:`_AXIOM_MEMOS`
_AXIOM_KEYS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def forget_axiom_memos() -> None:
    """Drop every axiom memo (before a timed call that should start as a first one)."""
    _AXIOM_MEMOS.clear()


def _derived_of(task: Task) -> _AxiomMemo:
    """The axiom memo of ``task``'s axioms (their bit patterns, layers and defaults: what
    :meth:`~explicable.model.task.Task.evaluate_axioms` computes from)."""
    key = _AXIOM_KEYS.get(task)
    if key is None:
        key = _AXIOM_KEYS[task] = (
            task.derived_mask, task.derived_defaults,
            tuple((rec, tuple((ax.condition, ax.clear, ax.effect) for ax in layer))
                  for layer, rec in task.axiom_layers))
    got = _AXIOM_MEMOS.get(key)
    if got is None:
        if len(_AXIOM_MEMOS) >= _AXIOM_MEMOS_KEPT:
            _AXIOM_MEMOS.clear()
        got = _AXIOM_MEMOS[key] = _AxiomMemo()
    return got


def _bits_of(mask: int) -> list[int]:
    """The single bits of ``mask``, lowest first."""
    out = []
    while mask:
        low = mask & -mask
        out.append(low)
        mask ^= low
    return out


@lru_cache(maxsize=256)
def _move_tables(mask: int, edges: frozenset[tuple[int, int]]
                 ) -> tuple[dict[int, dict[int, int]], dict[int, int]]:
    """For a transport variable (value bits of ``mask``) with the moves ``edges`` (from
    bit, to bit): the fewest moves between every two values, and from each value out and
    back (shared by the goals and problems with the same moves)."""
    succ: dict[int, list[int]] = {}
    for a, b in sorted(edges):
        succ.setdefault(a, []).append(b)
    table = {x: graph_distances(succ, x) for x in _bits_of(mask)}
    cycle: dict[int, int] = {}
    for x, reach in table.items():
        best = min((d + table[z].get(x, UNSOLVABLE) for z, d in reach.items() if z != x),
                   default=UNSOLVABLE)
        if best < UNSOLVABLE:
            cycle[x] = best
    return table, cycle


def _proper(moves: dict[int, dict[int, int]]) -> dict[int, dict[int, int]]:
    """A move table without the distances of the values to themselves."""
    return {x: {y: d for y, d in reach.items() if y != x} for x, reach in moves.items()
            if any(y != x for y in reach)}


def _var_masks(bits: int, fv: tuple, vm: tuple) -> int:
    """The union of the variable masks of the facts in ``bits``."""
    out = 0
    for b in _bits_of(bits):
        out |= vm[fv[b.bit_length() - 1]]
    return out


#: one operator of the compressed search: (precondition, bits kept, bits added, transport
#: value it needs as a bit or 0, its own cost: 1, or 0 for the visit of a marker value)
_Op = tuple[int, int, int, int, int]
#: one edge of the compressed search from a value: (precondition, bits kept, bits set,
#: weight); the successor of ``s`` is ``(s & kept) | set``
_Edge = tuple[int, int, int, int]
#: the edges from one value as :meth:`_Transport.indexed_edges` files them: (those without a
#: precondition, precondition bit -> the edges filed under it, the mask of those bits)
_EdgeIndex = tuple[tuple[_Edge, ...], dict[int, tuple[_Edge, ...]], int]


@dataclass(frozen=True, slots=True)
class _Transport:
    """The transport variable of a projected task and the compressed search's operators.

    ``mask`` is the variable's bit mask; ``moves[x]`` maps each value bit ``y`` reachable
    from value bit ``x`` to the number of transport moves from ``x`` to ``y``; ``ops`` are the
    other relevant operators as ``(precondition without the variable, bits kept, bits added,
    value bit needed or 0)``; ``goal_rest`` is the goal without the variable and ``goal_value``
    the value bit the goal needs (0 when the goal does not mention the variable).
    """

    mask: int
    moves: dict[int, dict[int, int]]
    ops: tuple[_Op, ...]
    goal_rest: int
    goal_value: int
    #: value bit -> the marker facts a move into that value adds (see :meth:`_with_markers`)
    markers: dict[int, int]
    #: value bit -> the fewest moves to leave it and come back (for the visit of the
    #: current value's markers)
    cycle: dict[int, int]
    #: ``ops`` for :meth:`candidates`: those without a precondition, and the others by one
    #: precondition bit each (the one the fewest operators share), with those bits' mask
    always: tuple[_Op, ...] = ()
    triggered: dict[int, tuple[_Op, ...]] = field(default_factory=dict)
    trigger_mask: int = 0
    #: :meth:`candidates` by the state's trigger bits (filled in as they come)
    by_triggers: dict[int, tuple[_Op, ...]] = field(default_factory=dict, compare=False,
                                                    repr=False)

    def __post_init__(self) -> None:
        if self.always or self.trigger_mask:
            return  # given (:meth:`ExactDistances.with_marker`)
        counts: dict[int, int] = {}
        for op in self.ops:
            for b in _bits_of(op[0]):
                counts[b] = counts.get(b, 0) + 1
        always = []
        groups: dict[int, list[_Op]] = {}
        for op in self.ops:
            if op[0]:
                b = min(_bits_of(op[0]), key=lambda b: (counts[b], b))
                groups.setdefault(b, []).append(op)
            else:
                always.append(op)
        object.__setattr__(self, "always", tuple(always))
        object.__setattr__(self, "triggered", {b: tuple(g) for b, g in groups.items()})
        object.__setattr__(self, "trigger_mask", sum(groups))

    def candidates(self, key: int) -> tuple[_Op, ...]:
        """The operators that may apply in ``key``: one of their precondition bits holds
        (their whole precondition is still to be checked)."""
        t = key & self.trigger_mask
        if not t:
            return self.always
        got = self.by_triggers.get(t)
        if got is not None:
            return got
        out = list(self.always)
        triggered = self.triggered
        rest = t
        while rest:
            low = rest & -rest
            out.extend(triggered[low])
            rest ^= low
        if len(self.by_triggers) >= _CANDIDATES_KEPT:
            self.by_triggers.clear()
        got = self.by_triggers[t] = tuple(out)
        return got

    @classmethod
    def find(cls, task: Task, goal: int, layers: RelaxedLayers) -> _Transport | None:
        """The transport variable with the most relevant values among the pure transport
        variables of ``layers`` (:meth:`RelaxedLayers._find_transport`), else one whose
        moves also set *marker* facts (:meth:`_with_markers`), or None when there is none
        or the compression would not be exact: the task has axioms, a relevant
        non-transport operator changes the variable, a transport operator changes another
        relevant fact, or the goal names two values of the variable."""
        if task.axioms:
            return None
        if not layers.moves:
            return cls._with_markers(task, goal, layers)
        rel = layers.relevant
        mask, mv = max(layers.moves, key=lambda mt: (mt[0] & rel).bit_count())
        if (goal & mask).bit_count() > 1:
            return None
        ops: list[_Op] = []
        n_ops = len(task.operators)
        for a in layers.actions:
            if a >= n_ops:
                return None
            op = task.operators[a]
            pre_v = op.pre & mask
            if layers.is_pure[a] and pre_v:
                # a move: its precondition and every relevant effect on the variable
                if (op.pre & ~mask) or ((op.clear | op.add) & rel & ~mask):
                    return None
                continue
            if (op.clear | op.add) & mask:
                return None
            ops.append((op.pre & ~mask, ~op.clear, op.add, pre_v, 1))
        return cls(mask, mv.bit_table(), tuple(ops), goal & ~mask, goal & mask, {}, {})

    @classmethod
    def _with_markers(cls, task: Task, goal: int, layers: RelaxedLayers
                      ) -> _Transport | None:
        """A transport variable whose moves may also add *marker* facts: relevant facts
        that no relevant operator needs or removes, added only by moves, each move into a
        value adding the same ones (e.g. the rover's ``visited`` facts of hidden goals).
        A move that passes through a marker value on the way gets the marker only if the
        compressed search stops there, which costs nothing more (the stop splits a shortest
        path), so the distances stay exact. The moves cost 1 and have one precondition,
        on the variable; the variable is the one with the most relevant values."""
        rel = layers.relevant
        n_ops = len(task.operators)
        if any(a >= n_ops for a in layers.actions):
            return None
        ops = [task.operators[a] for a in layers.actions]
        fv, vm = task.fact_var, task.var_masks
        counts: dict[int, int] = {}
        for f in range(len(task.facts)):
            if rel >> f & 1:
                counts[fv[f]] = counts.get(fv[f], 0) + 1
        for v in sorted(counts, key=lambda v: (-counts[v], v)):
            if counts[v] < 2 or v in task.derived_vars:
                continue
            got = cls._markers_of(ops, vm[v], rel, goal, fv, vm)
            if got is not None:
                return got
        return None

    @classmethod
    def _markers_of(cls, ops: list, mask: int, rel: int, goal: int, fv: tuple, vm: tuple
                    ) -> _Transport | None:
        """The transport of the variable with value bits ``mask`` whose moves may set
        markers (:meth:`_with_markers`), or None when its conditions do not hold."""
        if (goal & mask).bit_count() > 1:
            return None
        moves = [op for op in ops if (op.add & mask) and len(op.pre_facts) == 1
                 and (1 << op.pre_facts[0]) & mask]
        if not moves:
            return None
        move_ids = {id(op) for op in moves}
        markers: dict[int, int] = {}
        marker_bits = 0
        for op in moves:
            if op.cost != 1:
                return None
            dest = op.add & mask
            m = op.add & rel & ~mask
            if markers.setdefault(dest, m) != m:
                return None
            marker_bits |= m
        others = [op for op in ops if id(op) not in move_ids]
        marker_vars = _var_masks(marker_bits, fv, vm)
        for op in ops:
            if op.pre & marker_vars:
                return None                 # a marker is needed by some operator
            if (op.clear & marker_vars) and id(op) not in move_ids:
                return None                 # changed by something other than a move
        for op in moves:
            # a move changes no relevant fact but the variable and its markers
            if (op.clear | op.add) & rel & ~mask & ~marker_vars:
                return None
            if (op.clear & marker_vars) & ~_var_masks(op.add & marker_bits, fv, vm):
                return None
        out: list[_Op] = []
        for op in others:
            if (op.clear | op.add) & mask or op.add & marker_bits:
                return None
            out.append((op.pre & ~mask, ~op.clear, op.add, op.pre & mask, 1))
        for dest, m in sorted(markers.items()):
            if m:
                out.append((0, -1, m, dest, 0))
        table, cycle = _move_tables(mask, frozenset((op.pre & mask, op.add & mask)
                                                    for op in moves))
        return cls(mask, table, tuple(out), goal & ~mask, goal & mask,
                   {d: m for d, m in markers.items() if m}, cycle)

    def edges(self, here: int, ops: list[_Op] | tuple[_Op, ...], keep_rest: int
              ) -> list[_Edge]:
        """The compressed search's edges from value bit ``here``: each operator preceded by
        the shortest moves to its value (whose markers it gets); a marker visit of the
        current value leaves and comes back."""
        reach = self.moves.get(here, {})
        markers = self.markers
        out: list[_Edge] = []
        for pre, keep, add, value, cost in ops:
            if not value or value == here:
                if not cost:  # visiting the current value again
                    c = self.cycle.get(here)
                    if c is None:
                        continue
                    out.append((pre, keep & keep_rest, (add & keep_rest) | here, c))
                else:
                    out.append((pre, keep & keep_rest, (add & keep_rest) | here, cost))
            elif value in reach:
                out.append((pre, keep & keep_rest,
                             ((add | markers.get(value, 0)) & keep_rest) | value,
                             reach[value] + cost))
        return out

    def indexed_edges(self, here: int, keep_rest: int) -> _EdgeIndex:
        """:meth:`edges` from ``here`` of every operator, for the searches' inner loop:
        filed as :meth:`candidates` files the operators (those without a precondition, the
        others under one precondition bit each), with those bits' mask, so that a state
        checks only the edges filed under its own bits (on the warehouse a carrier's
        operators need it at some bay, and a state has one bay per carrier). Operators
        that are never applicable from a search's root cost a check at most."""
        always = tuple(self.edges(here, self.always, keep_rest))
        groups: dict[int, tuple[_Edge, ...]] = {}
        mask = 0
        for b, ops in self.triggered.items():
            got = self.edges(here, ops, keep_rest)
            if got:
                groups[b] = tuple(got)
                mask |= b
        return always, groups, mask


def _dijkstra(buckets: list[list[int]], preds: list[list[tuple[int, int]]]) -> list[int]:
    """Backward Dijkstra on a graph given by ``preds`` (state index -> [(predecessor
    index, edge weight)]) from the seeds ``buckets`` (distance -> state indices, extended in
    place): every state's distance, :data:`UNSOLVABLE` when no seed is reached."""
    dist = [UNSOLVABLE] * len(preds)
    d = 0
    while d < len(buckets):
        for j in buckets[d]:
            if dist[j] == UNSOLVABLE:
                dist[j] = d
                for p, w in preds[j]:
                    if dist[p] == UNSOLVABLE:
                        e = d + w
                        while len(buckets) <= e:
                            buckets.append([])
                        buckets[e].append(p)
        d += 1
    return dist


class ExactDistances:
    """``h*`` of the projected states reachable from the roots seen so far.

    ``compress=False`` forces the plain breadth-first search (for tests and comparisons);
    ``transport`` is the compressed search's data, None when it does not apply.
    """

    def __init__(self, task: Task, goal: int, layers: RelaxedLayers | None,
                 max_states: int = 200_000, compress: bool = True,
                 base: ExactDistances | None = None,
                 derived: tuple[int, _Transport, int] | None = None):
        self.task = task
        self.goal = goal
        self.max_states = max_states
        self._layers = layers
        self._triggers: tuple[tuple[int, tuple[tuple[int, int, int], ...]], ...] | None = None
        self._axioms = bool(task.axioms)
        if derived is not None:  # (relevant facts, transport, value) from :meth:`with_marker`
            self.relevant, self.transport = derived[0], derived[1]
        else:
            assert layers is not None
            self.relevant = layers.relevant
            self.transport = _Transport.find(task, goal, layers) if compress else None
        self.dist: dict[int, int] = {}
        #: the projections apply effects directly: not for conditional effects
        self.failed = any(op.effects for op in task.operators)
        #: the compressed graph of the first build (states, predecessors with weights),
        #: while it is the only one: what a marker sub-goal's table reuses
        #: (:meth:`_build_shared`)
        self._graph: tuple[dict[int, int], list[int], list[list[tuple[int, int]]]] | None = None
        #: the marker value bit of a table that can reuse ``base``'s graph, 0: cannot
        self._shared_value = 0
        #: value bit of the transport variable -> the compressed searches' edges from it
        #: (:meth:`_Transport.indexed_edges`), filled in as they need them
        self._edges: dict[int, _EdgeIndex] = {}
        #: ``base``: the distances of a sub-goal whose missing facts are markers (monotone
        #: facts no operator needs, :meth:`_Transport._with_markers`); a state that has them
        #: all is at the sub-goal's distance and is not searched again
        self.base = None
        self._extra = 0
        if base is not None and self.transport is not None:
            extra = goal & ~base.goal
            markers = 0
            for m in self.transport.markers.values():
                markers |= m
            if extra and extra & ~markers == 0 and base.goal & ~goal == 0:
                self.base, self._extra = base, extra
                self._shared_value = derived[2] if derived is not None \
                    else self._shares_graph(base)

    @classmethod
    def with_marker(cls, base: ExactDistances, fact: int, max_states: int = 200_000
                    ) -> ExactDistances | None:
        """The table of ``base``'s goal plus ``fact``, derived from ``base`` without a
        relevance analysis or transport search of its own, when ``fact`` is a marker that
        only moves into one value ``w`` of ``base``'s transport variable add (e.g. a hidden
        goal's ``visited`` fact): no operator needs its variable or sets it otherwise, the
        moves that add it cost 1, need only the variable and set no other relevant fact.
        Then the relevant facts are ``base``'s plus ``fact``, the compressed search is
        ``base``'s plus the visit of ``w``, and the distances come from ``base``'s graph
        (:meth:`_build_shared`). None when a condition fails (construct it the usual way)."""
        btr, task = base.transport, base.task
        if btr is None or btr.markers or task.axioms:
            return None
        bit = 1 << fact
        var = task.var_masks[task.fact_var[fact]]
        if (base.relevant | base.goal) & var:
            return None
        mask, others, dest = btr.mask, var & ~bit, 0
        for op in task.operators:
            if op.pre & var or op.add & others:
                return None
            if op.add & bit:
                d = op.add & mask
                if op.cost != 1 or len(op.pre_facts) != 1 or not op.pre & mask \
                        or op.add & base.relevant & ~mask or not d or dest and d != dest:
                    return None
                dest = d
        if not dest:
            return None
        reach = btr.moves.get(dest, _NO_MOVES)
        cycle = min((d + btr.moves.get(z, _NO_MOVES).get(dest, UNSOLVABLE)
                     for z, d in reach.items() if z != dest), default=UNSOLVABLE)
        visit = (0, -1, bit, dest, 0)
        tr = _Transport(mask, btr.moves, btr.ops + (visit,), btr.goal_rest | bit,
                        btr.goal_value, {dest: bit}, {dest: cycle} if cycle < UNSOLVABLE else {},
                        btr.always + (visit,), btr.triggered, btr.trigger_mask)
        out = cls(task, base.goal | bit, None, max_states, base=base,
                  derived=(base.relevant | bit, tr, dest))
        assert out.base is base
        return out

    def _shares_graph(self, base: ExactDistances) -> int:
        """The value bit whose moves add this table's one marker, when this table's
        compressed search is ``base``'s plus that marker (the same transport variable,
        moves and other operators, the relevant facts ``base``'s plus the marker), so its
        distances follow from ``base``'s graph (:meth:`_build_shared`); else 0."""
        tr, btr = self.transport, base.transport
        if tr is None or btr is None or btr.markers or tr.mask != btr.mask:
            return 0
        values = [v for v, m in tr.markers.items() if m & self._extra]
        if len(values) != 1 or tr.markers[values[0]] != self._extra:
            return 0
        if self.relevant != base.relevant | self._extra or tr.goal_value != btr.goal_value \
                or tr.goal_rest != btr.goal_rest | self._extra:
            return 0
        own = [op for op in tr.ops if op[4]]
        if len(own) + len(tr.markers) != len(tr.ops) or set(own) != set(btr.ops) \
                or _proper(tr.moves) != _proper(btr.moves):
            return 0
        return values[0]

    def _build(self, root: int) -> None:
        """Give ``root`` and every new state reachable from it its distance."""
        if self.transport is not None:
            if not (self._shared_value and self._build_shared(root)):
                self._build_compressed(root, self.transport)
        else:
            self._build_plain(root)

    def _build_plain(self, root: int) -> None:
        """Explore the projected states reachable from ``root`` (stopping at states whose
        distance is already known), then sweep backwards from the goal states and the
        known states, breadth-first, to get every new state's distance."""
        if self._triggers is None:
            self._triggers = self._plain_triggers()
        known = self.dist
        rel = self.relevant
        goal = self.goal
        task = self.task
        axioms = self._axioms
        derive = _derived_of(task) if axioms else None
        triggers = self._triggers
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
                                    m = derive.get(n)
                                    if m is None:
                                        m = derive.put(n, task.evaluate_axioms(n))
                                    n = m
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

    def _plain_triggers(self) -> tuple[tuple[int, tuple[tuple[int, int, int], ...]], ...]:
        """The relevant operators as ``(pre, bits kept, bits added)``, each filed under its
        most selective precondition fact (-1: none) for the plain search."""
        task = self.task
        fv, vm = task.fact_var, task.var_masks
        groups: dict[int, list] = {}
        for a in self._layers.actions:
            if a >= len(task.operators):
                continue
            op = task.operators[a]
            if op.pre_facts:
                f = max(op.pre_facts, key=lambda f: (vm[fv[f]].bit_count(), -f))
                groups.setdefault(f, []).append(op)
            else:
                groups.setdefault(-1, []).append(op)
        return tuple(((1 << f) if f >= 0 else -1,
                      tuple((op.pre, ~op.clear, op.add) for op in ops))
                     for f, ops in sorted(groups.items()))

    def _build_compressed(self, root: int, tr: _Transport) -> None:
        """The compressed search (module docstring): explore from ``root``, where every
        edge is one non-transport operator preceded by the shortest moves to its value of
        the transport variable, then run Dijkstra backwards from the goal states (each
        seeded with the moves to the goal's value) and the known states (a later build:
        :meth:`_build_more`)."""
        if self.dist:
            self._build_more(root, tr)
            return
        known = self.dist
        keep_rest = self.relevant & ~tr.mask
        index = {root: 0}
        states = [root]
        preds: list[list[tuple[int, int]]] = [[]]
        limit = self.max_states
        extra = self._extra
        i = -1
        for s in states:  # grows while it is read
            i += 1
            if extra and s & extra == extra:  # at the base's distance
                continue
            edges = self._edges_of(s, tr, keep_rest)
            for pre, keep, add, w in edges:
                if s & pre == pre:
                    n = (s & keep) | add
                    j = index.get(n)
                    if j is None:
                        index[n] = len(states)
                        states.append(n)
                        preds.append([(i, w)])
                    else:
                        preds[j].append((i, w))
            if len(states) > limit:
                self.failed = True
                return
        # seeds: new goal states at the moves to the goal's value; then Dijkstra with one
        # bucket per distance
        buckets: list[list[int]] = []
        for j, s in enumerate(states):
            d = self._seed(s, tr)
            if d is _FAILED:
                self.failed = True
                return
            if d is not None and d < UNSOLVABLE:
                while len(buckets) <= d:
                    buckets.append([])
                buckets[d].append(j)
        known.update(zip(states, _dijkstra(buckets, preds), strict=True))
        self._graph = (index, states, preds)

    def _edges_of(self, s: int, tr: _Transport, keep_rest: int
                  ) -> tuple[_Edge, ...] | list[_Edge]:
        """The edges a compressed build tries from ``s``: those filed under its
        transport value with no trigger bit, and those of each trigger bit ``s`` holds
        (kept per value across builds, :meth:`_Transport.indexed_edges`)."""
        here = s & tr.mask
        got = self._edges.get(here)
        if got is None:
            got = self._edges[here] = tr.indexed_edges(here, keep_rest)
        edges, groups, t = got
        t &= s
        if t:
            edges = list(edges)
            while t:
                low = t & -t
                edges.extend(groups[low])
                t ^= low
        return edges

    def _seed(self, s: int, tr: _Transport) -> Any:
        """The distance a compressed build's state ``s`` starts its Dijkstra at: the
        base's where the marker holds, the moves to the goal's value where the rest of the
        goal holds, else None; :data:`_FAILED` when the base does not know ``s``."""
        extra = self._extra
        if extra and s & extra == extra:
            d = self.base(s)  # type: ignore[misc]
            return _FAILED if d is None else d
        if s & tr.goal_rest == tr.goal_rest:
            return tr.moves.get(s & tr.mask, _NO_MOVES).get(tr.goal_value) \
                if tr.goal_value else 0
        return None

    def _build_more(self, root: int, tr: _Transport) -> None:
        """A later compressed search (some distances known, ``root`` not): as the first
        (:meth:`_build_compressed`), but the known states it meets are not expanded and
        are no nodes of its graph: an edge of weight ``w`` to a known state at distance
        ``d`` seeds its source at ``w + d``, which is where the backward Dijkstra would
        put it from there (a known state has no successors in the graph, so its distance
        is its own). Every state met counts towards ``max_states``, the known ones too.
        E.g. a warehouse carrier on its way while another moves: the states with the
        first one there are new, their operators' outcomes mostly known."""
        known = self.dist
        self._graph = None
        keep_rest = self.relevant & ~tr.mask
        #: new states -> their index; known ones -> -1
        index = {root: 0}
        states = [root]
        preds: list[list[tuple[int, int]]] = [[]]
        #: per new state, the least ``w + d`` over its edges to known states
        via: list[int] = [UNSOLVABLE]
        limit = self.max_states
        extra = self._extra
        get_known = known.get
        i = -1
        for s in states:  # grows while it is read (new states only)
            i += 1
            if extra and s & extra == extra:  # at the base's distance
                continue
            edges = self._edges_of(s, tr, keep_rest)
            best = UNSOLVABLE
            for pre, keep, add, w in edges:
                if s & pre == pre:
                    n = (s & keep) | add
                    j = index.get(n)
                    if j is None:
                        d = get_known(n)
                        if d is None:
                            index[n] = len(states)
                            states.append(n)
                            preds.append([(i, w)])
                            via.append(UNSOLVABLE)
                            continue
                        index[n] = -1
                    elif j >= 0:
                        preds[j].append((i, w))
                        continue
                    else:
                        d = known[n]
                    if d < UNSOLVABLE and w + d < best:
                        best = w + d
            via[i] = best
            if len(index) > limit:
                self.failed = True
                return
        buckets: list[list[int]] = []
        for j, s in enumerate(states):
            d = self._seed(s, tr)
            if d is _FAILED:
                self.failed = True
                return
            if d is None or d >= UNSOLVABLE or via[j] < d:
                d = via[j]
            if d < UNSOLVABLE:
                while len(buckets) <= d:
                    buckets.append([])
                buckets[d].append(j)
        known.update(zip(states, _dijkstra(buckets, preds), strict=True))

    def _build_shared(self, root: int) -> bool:
        """The first build of a table whose search is ``base``'s plus one marker value
        ``w`` (:meth:`_shares_graph`), from ``base``'s graph; False when it does not apply
        (``base`` was built more than once, or from elsewhere, or ``root`` is at ``w``).

        A state without the marker reaches the sub-goal plus the marker either by going to
        ``w`` first, then on as ``base`` would (``moves(x, w) + h*_base(the state at w)``,
        the seed), or by the next operator of ``base``'s graph: each graph state's distance
        is the least of its seed and, over its edges, the weight plus the next state's
        distance (a state at ``w`` has the marker, so it is at ``base``'s distance, which
        its seed is). One Dijkstra over ``base``'s predecessors, no search."""
        base, tr, w = self.base, self.transport, self._shared_value
        assert base is not None and tr is not None
        graph = base._graph
        if graph is None or self.dist:
            return False
        index, states, preds = graph
        mask = tr.mask
        if root not in index or root & mask == w:
            return False
        moves = tr.moves
        buckets: list[list[int]] = []
        at_w: dict[int, int | None] = {}  # the state's other facts -> h*_base there at w
        for j, s in enumerate(states):
            here = s & mask
            dw = 0 if here == w else moves.get(here, _NO_MOVES).get(w)
            if dw is None:
                continue
            rest = s & ~mask
            h = at_w.get(rest, -1)
            if h == -1:
                h = at_w[rest] = base(rest | w)
            if h is None:
                return False
            if h < UNSOLVABLE:
                d = dw + h
                while len(buckets) <= d:
                    buckets.append([])
                buckets[d].append(j)
        self.dist.update(zip(states, _dijkstra(buckets, preds), strict=True))
        return True

    def _lookahead(self, key: int, tr: _Transport) -> int | None:
        """``h*`` of ``key`` from its compressed successors' known distances (a state on
        the way between two non-transport actions), or None when one is unknown. The
        successors are those of :meth:`_Transport.edges`, computed only for the operators
        whose precondition holds."""
        known = self.dist
        here = key & tr.mask
        keep_rest = self.relevant & ~tr.mask
        reach = tr.moves.get(here, _NO_MOVES)
        best = UNSOLVABLE
        if key & tr.goal_rest == tr.goal_rest:
            best = reach.get(tr.goal_value, UNSOLVABLE) if tr.goal_value else 0
        markers = tr.markers
        for pre, keep, add, value, cost in tr.candidates(key):
            if key & pre != pre:
                continue
            if not value or value == here:
                if not cost:  # visiting the current value again
                    w = tr.cycle.get(here)
                    if w is None:
                        continue
                else:
                    w = cost
                n = (((key & keep) | add) & keep_rest) | here
            elif value in reach:
                w = reach[value] + cost
                n = (((key & keep) | add | markers.get(value, 0)) & keep_rest) | value
            else:
                continue
            h = known.get(n)
            if h is None:
                extra = self._extra
                if not (extra and n & extra == extra):
                    return None
                h = self.base(n)  # type: ignore[misc]
                if h is None:
                    return None
            if w + h < best:
                best = w + h
        return best

    def __call__(self, state: int) -> int | None:
        """``h*(state)``, or None when the state space is too large."""
        if self.failed:
            return None
        key = state & self.relevant
        d = self.dist.get(key)
        if d is None and self._extra and key & self._extra == self._extra:
            d = self.base(key)  # type: ignore[misc]
            if d is None:
                self.failed = True
                return None
            self.dist[key] = d
        if d is None:
            if self.transport is not None:
                d = self._lookahead(key, self.transport)
                if d is not None:
                    self.dist[key] = d
                    return d
            self._build(key)
            if self.failed:
                return None
            d = self.dist[key]
        return d
