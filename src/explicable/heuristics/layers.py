"""A fast unit-cost relaxed planning graph (h^max layers) for feature extraction.

:class:`RelaxedLayers` precomputes, once per task, the fact-to-operator index of the delete
relaxation; :meth:`RelaxedLayers.explore` then runs the layered fixpoint from a state and
returns :class:`Exploration` -- the first layer of every fact (its unit-cost ``h^max``), the
layer at which every operator becomes applicable, and FF's relaxed plan to a goal, extracted
backwards through the layers (Hoffmann & Nebel 2001). Axioms are zero-cost rules: their
effect joins the layer of their last condition.

This is the human's view of section 4 of the spec (all actions cost 1). It is a breadth-first
sweep with plain lists instead of the Dijkstra queue of :mod:`explicable.heuristics.relaxed`,
which makes one exploration of a 4 x 4 rover task a few tens of microseconds.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from explicable.heuristics.index import RelaxationIndex, relaxation_index
from explicable.model.task import Task, iter_bits

#: the layer of an unreachable fact or operator
UNREACHED = 1 << 30


@dataclass(frozen=True, slots=True)
class Exploration:
    """The relaxed planning graph from one state.

    ``fact_layer[f]`` / ``op_layer[o]`` are the unit-cost ``h^max`` of fact ``f`` and of the
    precondition of operator ``o`` (:data:`UNREACHED` when unreachable); ``plan`` is the
    relaxed plan (operator indices) to the goal the exploration was asked for, ``needed``
    the bit set of facts the relaxed plan needs that do not hold yet (goal facts included);
    ``plan`` is None when the goal is relaxed-unreachable.
    """

    fact_layer: list[int]
    op_layer: list[int]
    plan: tuple[int, ...] | None
    needed: int


def graph_distances(succ: Mapping[Any, Iterable[Any]], source: Any) -> dict[Any, int]:
    """Breadth-first distances from ``source`` in the graph ``succ`` (node -> successors)
    to every node it reaches (``source`` at 0)."""
    dist = {source: 0}
    frontier = [source]
    d = 0
    while frontier:
        d += 1
        nxt = []
        for y in frontier:
            for z in succ.get(y, ()):
                if z not in dist:
                    dist[z] = d
                    nxt.append(z)
        frontier = nxt
    return dist


class _Moves:
    """The distance table of one pure transport variable (its moves and relevant facts)
    and, per value, the starting point of :meth:`RelaxedLayers.explore`: the layers of the
    variable's facts and of the moves from that value."""

    def __init__(self, values: list[int], succ: dict[int, list[int]], relevant: int,
                 moves: tuple[int, ...], pres: list[tuple[int, ...]], n_facts: int,
                 n_acts: int):
        self.table: dict[int, list[tuple[int, int]]] = {}
        for x in values:
            dist = graph_distances(succ, x)
            self.table[x] = sorted((d, f) for f, d in dist.items() if relevant >> f & 1)
        self._moves, self._pres = moves, pres
        self._n_facts, self._n_acts = n_facts, n_acts
        self._starts: dict[int, tuple[list[int], list[int], tuple[int, ...],
                                      dict[int, tuple[int, ...]], int]] = {}
        self._bits: dict[int, dict[int, int]] | None = None

    def bit_table(self) -> dict[int, dict[int, int]]:
        """The table by bits: ``{1 << x: {1 << f: distance}}`` (built once)."""
        if self._bits is None:
            self._bits = {1 << x: {1 << f: d for d, f in reach}
                          for x, reach in self.table.items()}
        return self._bits

    def start(self, x: int) -> tuple[list[int], list[int], tuple[int, ...],
                                     dict[int, tuple[int, ...]], int]:
        """For value ``x`` (-1: none): the fact layers of the variable's facts and the
        operator layers of its moves (to be copied), the facts at layer 0, the later ones
        by layer, and the last such layer."""
        got = self._starts.get(x)
        if got is None:
            reach = self.table.get(x, ())
            facts = [UNREACHED] * self._n_facts
            zero: list[int] = []
            later: dict[int, list[int]] = {}
            for d, f in reach:
                facts[f] = d
                if d == 0:
                    zero.append(f)
                else:
                    later.setdefault(d, []).append(f)
            acts = [UNREACHED] * self._n_acts
            for a in self._moves:
                acts[a] = facts[self._pres[a][0]]
            got = (facts, acts, tuple(zero), {d: tuple(fs) for d, fs in later.items()},
                   max(later, default=0))
            self._starts[x] = got
        return got


class RelaxedLayers:
    """The unit-cost delete relaxation of a task restricted to what is relevant for
    ``goal``: the facts the goal needs (backwards through the achievers' preconditions) and
    the operators and axioms that add one of them. Facts outside are ignored, so a state's
    irrelevant facts (e.g. ``visited`` in the rover for the public goal) cost nothing.

    ``adders[f]`` are the achievers of a relevant fact ``f`` (empty for the others);
    ``pre_of[f]`` the relevant operators other than pure transport moves with ``f`` in
    their precondition."""

    def __init__(self, task: Task, goal: int, index: RelaxationIndex | None = None):
        idx = index or relaxation_index(task)
        self.task = task
        self.goal = goal
        self.n_ops = idx.n_ops
        self.n_facts = n_facts = len(task.facts)
        all_adders, all_pres = idx.adders, idx.pres
        relevant, act_bits = idx.relevance(goal)
        self.relevant = relevant
        acts: list[int] = []
        while act_bits:  # ascending
            low = act_bits & -act_bits
            act_bits ^= low
            acts.append(low.bit_length() - 1)
        self.actions = actions = tuple(acts)
        self.pres = all_pres
        self.costs = idx.costs
        self.always = idx.always
        self.owner = idx.owner
        #: no axioms: every achiever costs 1
        self.unit = not task.axioms
        n = len(all_pres)
        adds: list[tuple[int, ...]] = [()] * n
        n_pre = [1 << 30] * n
        all_adds, add_masks, all_n_pre = idx.adds, idx.add_masks, idx.n_pre
        some_adds = idx.some_adds
        for a in actions:
            m = add_masks[a]
            if m & ~relevant:
                key = (a, m & relevant)
                got = some_adds.get(key)
                if got is None:
                    got = some_adds[key] = tuple(f for f in all_adds[a] if relevant >> f & 1)
                adds[a] = got
            else:
                adds[a] = all_adds[a]
            n_pre[a] = all_n_pre[a]
        self.adds, self.n_pre = adds, n_pre
        self.no_pre = tuple(a for a in actions if not all_pres[a])
        # every achiever of a relevant fact is relevant
        adders: list[tuple[int, ...]] = [()] * n_facts
        for f in iter_bits(relevant):
            adders[f] = all_adders[f]
        self.adders = adders
        self._find_transport(task, idx)
        pure = self.is_pure
        pre_of: list[list[int]] = [[] for _ in range(n_facts)]
        for a in actions:
            if not pure[a]:
                for f in all_pres[a]:
                    pre_of[f].append(a)
        self.pre_of = [tuple(x) for x in pre_of]
        # relevant facts that nothing adds (e.g. the rover's ``resource-at``): an operator
        # needing one that a state lacks is never applicable in the relaxation from it
        fixed = 0
        for f in iter_bits(relevant):
            if not adders[f]:
                fixed |= 1 << f
        self.fixed = fixed
        self._fixed_pre = fixed_pre = [m & fixed for m in idx.pre_masks]
        #: the facts whose ``pre_of`` has an operator needing a fixed fact
        self._gated = tuple(f for f, x in enumerate(self.pre_of)
                            if any(fixed_pre[a] for a in x))
        #: (fixed facts ``k``, ``pre_of`` without the operators needing a fixed fact
        #: outside ``k``): valid for every state whose fixed facts are within ``k``
        self._pre_of_for: list[tuple[int, list[tuple[int, ...]]]] = []

    def _pre_of(self, state: int) -> list[tuple[int, ...]]:
        """``pre_of`` without operators that need a fixed fact ``state`` lacks (some of
        those may remain: the list is shared by the states whose fixed facts are a subset
        of those it was made for). The dropped operators never become applicable, so the
        exploration is the same."""
        have = state & self.fixed
        for k, pre_of in self._pre_of_for:
            if not have & ~k:
                return pre_of
        fixed_pre = self._fixed_pre
        pre_of = self.pre_of[:]
        for f in self._gated:
            pre_of[f] = tuple([a for a in pre_of[f] if not fixed_pre[a] & ~have])
        if len(self._pre_of_for) >= 8:
            self._pre_of_for.clear()
        self._pre_of_for.append((have, pre_of))
        return pre_of

    def _find_transport(self, task: Task, idx: RelaxationIndex) -> None:
        """Find the *pure transport* variables: every relevant fact of the variable is
        added only by operators whose whole precondition is one fact of the same variable
        and whose relevant effects stay on it (e.g. the rover's position, moved by
        ``navigate``). Their facts' layers are the distances in the variable's transition
        graph from its current value, precomputed here (shared through ``idx`` by the goals
        with the same moves), so :meth:`explore` need not push the relaxed graph through
        every move."""
        fv = task.fact_var
        n = len(self.pres)
        self.is_pure = [False] * n
        self.pure_vars: list[tuple[int, dict[int, list[tuple[int, int]]]]] = []
        #: (mask, distance table) of each pure transport variable, as `pure_vars`
        self.moves: list[tuple[int, _Moves]] = []
        relevant = self.relevant
        costs, pres, all_adders = self.costs, self.pres, idx.adders
        add_masks, var_achievers = idx.add_masks, idx.var_achievers
        derived = task.derived_vars
        for v, mask in enumerate(task.var_masks):
            part = relevant & mask
            if not part or v in derived:
                continue
            got = var_achievers.get((v, part))
            if got is None:
                achievers = {a for f in iter_bits(part) for a in all_adders[f]}
                one_pre = all(costs[a] == 1 and len(pres[a]) == 1 and fv[pres[a][0]] == v
                              for a in achievers)
                off = 0
                for a in achievers:
                    off |= add_masks[a] & ~mask
                got = var_achievers[(v, part)] = (tuple(sorted(achievers)), one_pre, off)
            moves, one_pre, off = got
            # every relevant effect of the achievers stays on the variable
            if not moves or not one_pre or off & relevant:
                continue
            key = (v, moves, part)
            mv = idx.moves.get(key)
            if mv is None:
                adds = self.adds
                succ: dict[int, list[int]] = {}
                for a in moves:
                    succ.setdefault(pres[a][0], []).extend(adds[a])
                mv = idx.moves[key] = _Moves(list(iter_bits(mask)), succ, relevant,
                                             moves, pres, self.n_facts, n)
            self.pure_vars.append((mask, mv.table))
            self.moves.append((mask, mv))
            for a in moves:
                self.is_pure[a] = True
        pure = self.is_pure
        self.pure_ops = tuple(a for a, p in enumerate(pure) if p)
        self.pure_mask = 0
        for m, _ in self.pure_vars:
            self.pure_mask |= m

    def explore(self, state: int) -> Exploration:
        """The layered fixpoint from ``state`` and the relaxed plan to the goal."""
        fact_layer, act_layer, chosen, needed = self.explore_raw(state)
        if chosen is None:
            return Exploration(fact_layer, act_layer, None, needed)
        chosen.sort()
        return Exploration(fact_layer, act_layer, tuple([a for _, a in chosen]), needed)

    def explore_raw(self, state: int
                    ) -> tuple[list[int], list[int], list[tuple[int, int]] | None, int]:
        """:meth:`explore`'s fields without building the object, the relaxed plan as an
        unsorted list of ``(layer, operator)`` (its length is ``h^FF``)."""
        state |= self.always  # derived defaults reached in every relaxed state
        fact_layer, act_layer, current, nxt, later, last, moves_done = self._start(state)
        sweep = self._sweep_unit if self.unit else self._sweep
        sweep(self._pre_of(state), self.n_pre[:], fact_layer, act_layer, current, nxt, later,
              last)
        if not moves_done:
            pres = self.pres
            for a in self.pure_ops:
                act_layer[a] = fact_layer[pres[a][0]]
        chosen, needed = self._extract(state, self.goal, fact_layer, act_layer)
        if len(act_layer) != self.n_ops:
            act_layer = act_layer[: self.n_ops]
        return fact_layer, act_layer, chosen, needed

    def _start(self, state: int) -> tuple[list[int], list[int], list[int], list[int],
                                          dict[int, tuple[int, ...]], int, bool]:
        """Layer 0 of the exploration from ``state``: the fact and operator layers known
        before the sweep (the transport variables' distance tables give their facts' layers
        at once), the facts at layer 0 and at layer 1 (effects of operators without a
        precondition), the transport facts of the later layers and the last such layer,
        and whether the transport moves' layers are set already."""
        adds, costs = self.adds, self.costs
        if len(self.moves) == 1:
            # one transport variable: start from its precomputed layers
            m, mv = self.moves[0]
            facts, acts, zero, later, last = mv.start((state & m).bit_length() - 1)
            fact_layer = facts[:]
            act_layer = acts[:]
            current = list(zero)
            moves_done = True
        else:
            fact_layer = [UNREACHED] * self.n_facts
            act_layer = [UNREACHED] * len(self.pres)
            current = []
            lists: dict[int, list[int]] = {}
            for m, table in self.pure_vars:
                x = (state & m).bit_length() - 1
                for d, f in table.get(x, ()):
                    fact_layer[f] = d
                    if d == 0:
                        current.append(f)
                    else:
                        lists.setdefault(d, []).append(f)
            later = {d: tuple(fs) for d, fs in lists.items()}
            last = max(later, default=0)
            moves_done = False
        for f in iter_bits(state & self.relevant & ~self.pure_mask):
            fact_layer[f] = 0
            current.append(f)
        nxt: list[int] = []
        for a in self.no_pre:
            act_layer[a] = 0
            for g in adds[a]:
                if fact_layer[g] == UNREACHED:
                    if costs[a]:
                        fact_layer[g] = 1
                        nxt.append(g)
                    else:
                        fact_layer[g] = 0
                        current.append(g)
        return fact_layer, act_layer, current, nxt, later, last, moves_done

    def _sweep_unit(self, pre_of: list[tuple[int, ...]], remaining: list[int],
                    fact_layer: list[int], act_layer: list[int], current: list[int],
                    nxt: list[int], later: dict[int, tuple[int, ...]], last: int) -> None:
        """The layered fixpoint when every action costs 1 (no axioms): each layer's facts
        make the operators whose last precondition they are applicable at that layer."""
        adds = self.adds
        layer = 0
        while current or nxt or layer < last:
            layer1 = layer + 1
            for f in current:
                for a in pre_of[f]:
                    r = remaining[a] - 1
                    remaining[a] = r
                    if not r:
                        act_layer[a] = layer
                        for g in adds[a]:
                            if fact_layer[g] == UNREACHED:
                                fact_layer[g] = layer1
                                nxt.append(g)
            layer = layer1
            current = nxt
            nxt = []
            if layer in later:
                current.extend(later[layer])

    def _sweep(self, pre_of: list[tuple[int, ...]], remaining: list[int],
               fact_layer: list[int], act_layer: list[int], current: list[int],
               nxt: list[int], later: dict[int, tuple[int, ...]], last: int) -> None:
        """The layered fixpoint with axioms: an axiom's effect joins the layer of its last
        condition (it is appended to the layer being swept)."""
        adds, costs = self.adds, self.costs
        layer = 0
        while current or nxt or layer < last:
            i = 0
            while i < len(current):
                f = current[i]
                i += 1
                for a in pre_of[f]:
                    r = remaining[a] - 1
                    remaining[a] = r
                    if not r:
                        act_layer[a] = layer
                        if costs[a]:
                            for g in adds[a]:
                                if fact_layer[g] == UNREACHED:
                                    fact_layer[g] = layer + 1
                                    nxt.append(g)
                        else:
                            for g in adds[a]:
                                if fact_layer[g] > layer:
                                    fact_layer[g] = layer
                                    current.append(g)
            layer += 1
            current = nxt
            nxt = []
            if layer in later:
                current.extend(later[layer])

    def _extract(self, state: int, goal: int, fact_layer: list[int], act_layer: list[int]
                 ) -> tuple[list[tuple[int, int]] | None, int]:
        """FF's backward extraction: each open goal at layer ``k`` is supported by the
        first achiever applicable at layer ``k - 1`` (``k`` for an axiom). The relaxed
        plan's operators as ``(layer, operator)``, unsorted."""
        open_goals = goal & ~state
        needed = open_goals
        stack = list(iter_bits(open_goals))
        for f in stack:
            if fact_layer[f] == UNREACHED:
                return None, needed
        adders, pres, costs = self.adders, self.pres, self.costs
        chosen: list[tuple[int, int]] = []
        picked: set[int] = set()
        owner = self.owner
        picked_ops: set[int] = set()  # operators (conditional effects share theirs)
        closed = needed | state  # the facts seen so far (the needed ones) and the state's
        unit = self.unit
        while stack:
            f = stack.pop()
            if unit:  # every achiever is an operator of cost 1
                k = fact_layer[f] - 1
                for a in adders[f]:
                    if act_layer[a] == k:
                        break
                else:
                    continue
            else:
                k = fact_layer[f]
                for a in adders[f]:
                    if act_layer[a] + costs[a] == k:
                        break
                else:
                    continue
            if a in picked:
                continue
            picked.add(a)
            o = owner[a]  # the operator of an operator's or a conditional effect's action
            if o >= 0 and o not in picked_ops:
                picked_ops.add(o)
                chosen.append((act_layer[a], o))
            for p in pres[a]:
                if not closed >> p & 1:
                    b = 1 << p
                    closed |= b
                    needed |= b
                    stack.append(p)
        return chosen, needed
