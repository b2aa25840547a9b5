"""A fast unit-cost relaxed planning graph (h^max layers) for feature extraction.

:class:`RelaxedLayers` precomputes, once per task, the fact-to-operator index of the delete
relaxation; :meth:`RelaxedLayers.explore` then runs the layered fixpoint from a state and
returns :class:`Exploration` -- the first layer of every fact (its unit-cost ``h^max``), the
layer at which every operator becomes applicable, and FF's relaxed plan to a goal, extracted
backwards through the layers (Hoffmann & Nebel 2001). Axioms are zero-cost rules: their
effect joins the layer of their last condition.

This is the human's view of section 4 of the spec (all actions cost 1). It is a breadth-first
sweep with plain lists instead of the Dijkstra queue of :mod:`explicable.search.relaxed`,
which makes one exploration of a 4 x 4 rover task a few tens of microseconds.
"""

from __future__ import annotations

from dataclasses import dataclass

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


class _Index:
    """Per-task precomputation shared by every goal: preconditions, effects and the
    achievers of each fact (operators first, then axioms)."""

    def __init__(self, task: Task):
        pres: list[tuple[int, ...]] = [op.pre_facts for op in task.operators]
        adds: list[tuple[int, ...]] = [op.add_facts for op in task.operators]
        costs = [1] * len(pres)
        for ax in task.axioms:
            pres.append(ax.condition_facts)
            adds.append((ax.effect.bit_length() - 1,))
            costs.append(0)
        self.pres, self.adds, self.costs = pres, adds, costs
        self.n_ops = len(task.operators)
        adders: list[list[int]] = [[] for _ in task.facts]
        for a, add in enumerate(adds):
            for f in add:
                adders[f].append(a)
        self.adders = [tuple(x) for x in adders]


class RelaxedLayers:
    """The unit-cost delete relaxation of a task restricted to what is relevant for
    ``goal``: the facts the goal needs (backwards through the achievers' preconditions) and
    the operators and axioms that add one of them. Facts outside are ignored, so a state's
    irrelevant facts (e.g. ``visited`` in the rover for the public goal) cost nothing."""

    def __init__(self, task: Task, goal: int, index: _Index | None = None):
        idx = index or _Index(task)
        self.task = task
        self.goal = goal
        self.n_ops = idx.n_ops
        self.n_facts = n_facts = len(task.facts)
        relevant = goal
        stack = list(iter_bits(goal))
        acts: set[int] = set()
        while stack:
            f = stack.pop()
            for a in idx.adders[f]:
                if a in acts:
                    continue
                acts.add(a)
                for p in idx.pres[a]:
                    if not relevant >> p & 1:
                        relevant |= 1 << p
                        stack.append(p)
        self.relevant = relevant
        self.actions = tuple(sorted(acts))
        self.pres = idx.pres
        self.costs = idx.costs
        self.adds = [()] * len(idx.pres)
        self.n_pre = [1 << 30] * len(idx.pres)
        tmp: list[list[int]] = [[] for _ in range(n_facts)]
        no_pre = []
        for a in self.actions:
            self.adds[a] = tuple(f for f in idx.adds[a] if relevant >> f & 1)
            self.n_pre[a] = len(idx.pres[a])
            if not idx.pres[a]:
                no_pre.append(a)
            for f in idx.pres[a]:
                tmp[f].append(a)
        self.pre_of = [tuple(x) for x in tmp]
        self.adders = [tuple(a for a in x if a in acts) for x in idx.adders]
        self.no_pre = tuple(no_pre)
        self._find_transport(task)

    def _find_transport(self, task: Task) -> None:
        """Find the *pure transport* variables: every relevant fact of the variable is
        added only by operators whose whole precondition is one fact of the same variable
        and whose relevant effects stay on it (e.g. the rover's position, moved by
        ``navigate``). Their facts' layers are the distances in the variable's transition
        graph from its current value, precomputed here, so :meth:`explore` need not push
        the relaxed graph through every move."""
        fv = task.fact_var
        var_facts: dict[int, list[int]] = {}
        for f in iter_bits(self.relevant):
            var_facts.setdefault(fv[f], []).append(f)
        self.is_pure = [False] * len(self.pres)
        self.pure_vars: list[tuple[int, dict[int, list[tuple[int, int]]]]] = []
        for v, facts in sorted(var_facts.items()):
            if v in task.derived_vars:
                continue
            achievers = {a for f in facts for a in self.adders[f]}
            if not achievers:
                continue
            ok = all(self.costs[a] == 1 and len(self.pres[a]) == 1 and fv[self.pres[a][0]] == v
                     and all(fv[g] == v for g in self.adds[a]) for a in achievers)
            if not ok:
                continue
            succ: dict[int, list[int]] = {}
            for a in achievers:
                succ.setdefault(self.pres[a][0], []).extend(self.adds[a])
            values = [i for i in iter_bits(task.var_masks[v])]
            table: dict[int, list[tuple[int, int]]] = {}
            for x in values:
                dist = {x: 0}
                frontier = [x]
                while frontier:
                    nxt = []
                    for y in frontier:
                        for z in succ.get(y, ()):
                            if z not in dist:
                                dist[z] = dist[y] + 1
                                nxt.append(z)
                    frontier = nxt
                table[x] = sorted(((d, f) for f, d in dist.items()
                                   if self.relevant >> f & 1), key=lambda t: t)
            self.pure_vars.append((task.var_masks[v], table))
            for a in achievers:
                self.is_pure[a] = True
        pure = self.is_pure
        self.pre_of = [tuple(a for a in x if not pure[a]) for x in self.pre_of]
        self.pure_ops = tuple(a for a, p in enumerate(pure) if p)
        self.pure_mask = 0
        for m, _ in self.pure_vars:
            self.pure_mask |= m

    def explore(self, state: int) -> Exploration:
        """The layered fixpoint from ``state`` and the relaxed plan to the goal."""
        goal = self.goal
        n_facts = self.n_facts
        fact_layer = [UNREACHED] * n_facts
        act_layer = [UNREACHED] * len(self.pres)
        remaining = self.n_pre[:]
        pre_of, adds, costs = self.pre_of, self.adds, self.costs
        current: list[int] = []
        later: dict[int, list[int]] = {}
        for m, table in self.pure_vars:
            x = (state & m).bit_length() - 1
            for d, f in table.get(x, ()):
                fact_layer[f] = d
                if d == 0:
                    current.append(f)
                else:
                    later.setdefault(d, []).append(f)
        for f in iter_bits(state & self.relevant & ~self.pure_mask):
            fact_layer[f] = 0
            current.append(f)
        layer = 0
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
        last = max(later, default=0)
        while current or layer < last:
            i = 0
            while i < len(current):
                f = current[i]
                i += 1
                for a in pre_of[f]:
                    remaining[a] -= 1
                    if remaining[a] == 0:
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
        pres = self.pres
        for a in self.pure_ops:
            act_layer[a] = fact_layer[pres[a][0]]
        plan, needed = self._extract(state, goal, fact_layer, act_layer)
        return Exploration(fact_layer, act_layer[: self.n_ops], plan, needed)

    def _extract(self, state: int, goal: int, fact_layer: list[int], act_layer: list[int]
                 ) -> tuple[tuple[int, ...] | None, int]:
        """FF's backward extraction: each open goal at layer ``k`` is supported by the
        first achiever applicable at layer ``k - 1`` (``k`` for an axiom)."""
        open_goals = goal & ~state
        needed = open_goals
        chosen: list[int] = []
        picked: set[int] = set()
        stack = list(iter_bits(open_goals))
        for f in stack:
            if fact_layer[f] == UNREACHED:
                return None, needed
        adders, pres, costs = self.adders, self.pres, self.costs
        seen = set(stack)
        while stack:
            f = stack.pop()
            k = fact_layer[f]
            best = -1
            for a in adders[f]:
                if act_layer[a] + costs[a] == k:
                    best = a
                    break
            if best < 0 or best in picked:
                continue
            picked.add(best)
            chosen.append(best)
            for p in pres[best]:
                if p not in seen and not state >> p & 1:
                    seen.add(p)
                    needed |= 1 << p
                    stack.append(p)
        n_ops = self.n_ops
        plan = tuple(sorted((a for a in chosen if a < n_ops), key=lambda a: (act_layer[a], a)))
        return plan, needed
