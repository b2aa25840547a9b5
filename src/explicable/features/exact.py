"""Exact unit-cost distances to the public goal, for small tasks (part of ``progress``).

The perfect heuristic ``h*`` in the human's view (every action costs 1): the length of a
shortest plan from a state to the public goal. :class:`ExactDistances` computes it for every
state reachable from a root state by explicit search over the task *projected on the facts
relevant to the goal* (the relevance analysis of
:class:`explicable.features.layers.RelaxedLayers`: facts and actions that cannot contribute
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

When the explored space exceeds ``max_states`` the extractor gives up for that task and
emits no features (the relaxed progress features still apply); the count is of the states
actually explored (compressed ones when there is a transport variable).

Rover tasks of the paper's size (4 x 4) have a few hundred to a few thousand plain
projected states and about a sixth as many compressed ones (median 177 for the test plans
of ``benchmarks/bench_label.py``): building the table for a new problem takes ≈ 0.3 ms
(median; the plain search ≈ 3 ms).
"""

from __future__ import annotations

from dataclasses import dataclass

from explicable.features.layers import RelaxedLayers
from explicable.model.task import Task

#: the distance of a state from which the goal is unreachable
UNSOLVABLE = 1 << 30

#: one operator of a search: (precondition, bits kept, bits added, transport value it
#: needs as a bit or 0)
_Op = tuple[int, int, int, int]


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

    @classmethod
    def find(cls, task: Task, goal: int, layers: RelaxedLayers) -> _Transport | None:
        """The transport variable with the most relevant values among the pure transport
        variables of ``layers`` (:meth:`RelaxedLayers._find_transport`), or None when there
        is none or the compression would not be exact: the task has axioms, a relevant
        non-transport operator changes the variable, a transport operator changes another
        relevant fact, or the goal names two values of the variable."""
        if task.axioms or not layers.moves:
            return None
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
            ops.append((op.pre & ~mask, ~op.clear, op.add, pre_v))
        return cls(mask, mv.bit_table(), tuple(ops), goal & ~mask, goal & mask)

    def reachable_ops(self, root: int) -> list[_Op]:
        """The operators whose precondition (without the variable) is reachable from
        ``root`` in the delete relaxation, in their order (the others are never
        applicable, e.g. ``load`` where there is no resource)."""
        reached = root
        todo = list(self.ops)
        changed = True
        while changed:
            changed = False
            rest = []
            for op in todo:
                if reached & op[0] == op[0]:
                    if op[2] & ~reached:
                        reached |= op[2]
                        changed = True
                else:
                    rest.append(op)
            todo = rest
        return [op for op in self.ops if reached & op[0] == op[0]]


class ExactDistances:
    """``h*`` of the projected states reachable from the roots seen so far.

    ``compress=False`` forces the plain breadth-first search (for tests and comparisons);
    ``transport`` is the compressed search's data, None when it does not apply.
    """

    def __init__(self, task: Task, goal: int, layers: RelaxedLayers,
                 max_states: int = 200_000, compress: bool = True):
        self.task = task
        self.goal = goal
        self.relevant = layers.relevant
        self.max_states = max_states
        self._layers = layers
        self._triggers: tuple[tuple[int, tuple[tuple[int, int, int], ...]], ...] | None = None
        self._axioms = bool(task.axioms)
        self.transport = _Transport.find(task, goal, layers) if compress else None
        self.dist: dict[int, int] = {}
        self.failed = False

    def _build(self, root: int) -> None:
        """Give ``root`` and every new state reachable from it its distance."""
        if self.transport is not None:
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
        seeded with the moves to the goal's value) and the known states."""
        known = self.dist
        keep_rest = self.relevant & ~tr.mask
        mask, moves = tr.mask, tr.moves
        ops = tr.reachable_ops(root)
        goal_rest, goal_value = tr.goal_rest, tr.goal_value
        no_moves: dict[int, int] = {}
        # per value of the variable: (pre, bits kept, bits set, edge weight) of each
        # operator whose value is reachable from there; the successor is (s & kept) | set
        by_value: dict[int, list[tuple[int, int, int, int]]] = {}
        index = {root: 0}
        states = [root]
        preds: list[list[tuple[int, int]]] = [[]]
        limit = self.max_states
        fresh = not known
        i = -1
        for s in states:  # grows while it is read
            i += 1
            if not fresh and s in known:  # known states are not expanded again
                continue
            here = s & mask
            edges = by_value.get(here)
            if edges is None:
                reach = moves.get(here, no_moves)
                edges = by_value[here] = []
                for pre, keep, add, value in ops:
                    if not value:
                        edges.append((pre, keep & keep_rest, (add & keep_rest) | here, 1))
                    elif value in reach:
                        edges.append((pre, keep & keep_rest, (add & keep_rest) | value,
                                      reach[value] + 1))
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
        # seeds: known states at their distance, new goal states at the moves to the
        # goal's value; then Dijkstra with one bucket per distance
        buckets: list[list[int]] = []
        for j, s in enumerate(states):
            d = None if fresh else known.get(s)
            if d is None and s & goal_rest == goal_rest:
                d = moves.get(s & mask, no_moves).get(goal_value) if goal_value else 0
            if d is not None and d < UNSOLVABLE:
                while len(buckets) <= d:
                    buckets.append([])
                buckets[d].append(j)
        dist = [UNSOLVABLE] * len(states)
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
        if fresh:
            known.update(zip(states, dist, strict=True))
        else:
            for j, s in enumerate(states):
                if s not in known:
                    known[s] = dist[j]

    def _lookahead(self, key: int, tr: _Transport) -> int | None:
        """``h*`` of ``key`` from its compressed successors' known distances (a state on
        the way between two non-transport actions), or None when one is unknown."""
        known = self.dist
        keep_rest = self.relevant & ~tr.mask
        here = key & tr.mask
        reach = tr.moves.get(here, {})
        best = UNSOLVABLE
        if key & tr.goal_rest == tr.goal_rest:
            best = reach.get(tr.goal_value, UNSOLVABLE) if tr.goal_value else 0
        for pre, keep, add, value in tr.ops:
            if key & pre == pre:
                if value:
                    d = reach.get(value)
                    if d is None:
                        continue
                    h = known.get((((key & keep) | add) & keep_rest) | value)
                    d += 1
                else:
                    h = known.get((((key & keep) | add) & keep_rest) | here)
                    d = 1
                if h is None:
                    return None
                if d + h < best:
                    best = d + h
        return best

    def __call__(self, state: int) -> int | None:
        """``h*(state)``, or None when the state space is too large."""
        if self.failed:
            return None
        key = state & self.relevant
        d = self.dist.get(key)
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
