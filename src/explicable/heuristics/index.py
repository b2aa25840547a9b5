"""The delete relaxation's index of a task: one per task's operators, shared by h^max,
h^add and FF's relaxed plans (:mod:`explicable.heuristics.relaxed`), the unit-cost layers
(:mod:`explicable.heuristics.layers`) and the features built on them.

:func:`relaxation_index` keeps one :class:`RelaxationIndex` per operator and axiom tuple
(tasks that differ only in the initial state or goal share it, e.g. all rover scenarios of
a grid); :func:`clear` forgets them.
"""

from __future__ import annotations

from functools import cached_property
from typing import Any

from explicable.model.task import Task, iter_bits

#: the most indexes kept (then all are forgotten)
_MAX_KEPT = 32
_KEPT: dict[tuple[int, int], tuple[Task, RelaxationIndex]] = {}


def relaxation_index(task: Task) -> RelaxationIndex:
    """The (kept) :class:`RelaxationIndex` of ``task``'s operators and axioms."""
    key = (id(task.operators), id(task.axioms))
    got = _KEPT.get(key)
    if got is None or got[0].operators is not task.operators \
            or got[0].axioms is not task.axioms:
        if len(_KEPT) >= _MAX_KEPT:
            _KEPT.clear()
        got = _KEPT[key] = (task, RelaxationIndex(task))
    return got[1]


def clear() -> None:
    """Forget the kept indexes."""
    _KEPT.clear()


class RelaxationIndex:
    """The delete relaxation's structure of a task, shared by every goal and every
    heuristic: the relaxed actions (the operators, then the axioms and the negated axioms
    of :func:`negated_axioms` as zero-cost actions, then one action a conditional effect:
    its operator's precondition and the effect's condition, as in FF; ``owner`` maps each to
    its operator; ``always``: the derived defaults reached in every state),
    their preconditions ``pres`` and effects ``adds`` (fact indices), ``n_pre``, the
    achievers ``adders[f]`` and the users ``pre_of[f]`` of each fact, ``no_pre``, unit
    ``costs`` (1 per operator, 0 per axiom), each operator's schema and whether it is a
    *transport* operator (its whole precondition is on one variable that it changes, e.g.
    ``navigate``); and memo tables of the unit-cost layers (relevance closures, transport
    graphs' distance tables) that :mod:`explicable.heuristics.layers` fills."""

    def __init__(self, task: Task):
        self._task = task
        pres: list[tuple[int, ...]] = [op.pre_facts for op in task.operators]
        adds: list[tuple[int, ...]] = [op.add_facts for op in task.operators]
        costs = [1] * len(pres)
        for ax in task.axioms:
            pres.append(ax.condition_facts)
            adds.append((ax.effect.bit_length() - 1,))
            costs.append(0)
        negated, self.always = negated_axioms(task)
        #: whether a derived default is reached by negated axioms (or in every state)
        self.negated = bool(negated) or bool(self.always)
        for body, head in negated:
            pres.append(body)
            adds.append((head,))
            costs.append(0)
        #: the operator (index) of each relaxed action; -1 for axioms and negated axioms
        self.owner = list(range(len(task.operators))) + [-1] * (len(pres) - len(task.operators))
        for op in task.operators:  # conditional effects: relaxed actions of their operator
            for e in op.effects:
                pres.append(tuple(sorted(set(op.pre_facts) | set(e.cond_facts))))
                adds.append((e.add_fact,))
                costs.append(1)
                self.owner.append(op.index)
        self.pres, self.adds, self.costs = pres, adds, costs
        self.n_ops = len(task.operators)
        self.n_pre = [len(pre) for pre in pres]
        pre_of: list[list[int]] = [[] for _ in task.facts]
        #: the facts some precondition mentions
        pre_union = 0
        for a, pre in enumerate(pres):
            for f in pre:
                pre_of[f].append(a)
                pre_union |= 1 << f
        self.pre_of = pre_of
        self.pre_union = pre_union
        self.no_pre = [a for a, p in enumerate(pres) if not p]
        #: (unit, extra cost, relevant facts) -> the index packed for the numba kernels
        #: (:func:`explicable.heuristics.compiled.pack`), and ("successors", derived
        #: defaults) -> the packed task (:func:`~explicable.heuristics.compiled.pack_task`),
        #: filled by ``Relaxation``
        self.packed: dict[tuple, Any] = {}
        #: (operator, the relevant part of its effect) -> those facts, in effect order
        self.some_adds: dict[tuple[int, int], tuple[int, ...]] = {}
        #: (variable, its moves, its relevant facts) -> :class:`~.layers.Moves`
        self.moves: dict[tuple[int, tuple[int, ...], int], Any] = {}
        #: fact -> (the facts relevant for it, the bit set of the achievers of those)
        self._closures: dict[int, tuple[int, int]] = {}
        #: (variable, its relevant facts) -> the achievers of those facts (sorted), whether
        #: each has one precondition fact, on the variable, and costs 1, and the facts
        #: they add off the variable (see :meth:`RelaxedLayers._find_transport`)
        self.var_achievers: dict[tuple[int, int], tuple[tuple[int, ...], bool, int]] = {}

    # the parts only the unit-cost layers need are built on first use: h^FF of a task
    # seen once (e.g. a blocks problem with its own lifting costs) does not pay for them

    @cached_property
    def adders(self) -> list[tuple[int, ...]]:
        """Per fact, the actions that add it."""
        adders: list[list[int]] = [[] for _ in self._task.facts]
        for a, add in enumerate(self.adds):
            for f in add:
                adders[f].append(a)
        return [tuple(x) for x in adders]

    @cached_property
    def schemas(self) -> tuple[str, ...]:
        """Each operator's schema name."""
        return tuple(op.schema for op in self._task.operators)

    @cached_property
    def transport(self) -> tuple[bool, ...]:
        """Per operator, whether it is a transport operator (see the class docstring)."""
        fv = self._task.fact_var
        transport = []
        for op in self._task.operators:
            pre = op.pre_facts
            if len(pre) == 1:
                v = fv[pre[0]]
                transport.append(any(fv[f] == v for f in op.add_facts))
            else:
                pre_vars = {fv[f] for f in pre}
                transport.append(len(pre_vars) == 1
                                 and pre_vars <= {fv[f] for f in op.add_facts})
        return tuple(transport)

    @cached_property
    def add_masks(self) -> list[int]:
        """The bit set of each action's added facts."""
        return [sum(1 << f for f in add) for add in self.adds]

    @cached_property
    def pre_masks(self) -> list[int]:
        """The bit set of each action's precondition facts."""
        return [sum(1 << f for f in pre) for pre in self.pres]

    def relevance(self, goal: int) -> tuple[int, int]:
        """The facts relevant for ``goal`` (backwards through the achievers'
        preconditions) and the bit set of their achievers: the union over the goal's facts
        of each fact's own (memoised) closure."""
        relevant = goal
        acts = 0
        closures = self._closures
        while goal:
            low = goal & -goal
            goal ^= low
            f = low.bit_length() - 1
            got = closures.get(f)
            if got is None:
                got = closures[f] = self._closure(f)
            relevant |= got[0]
            acts |= got[1]
        return relevant, acts

    def _closure(self, fact: int) -> tuple[int, int]:
        all_adders, all_pres = self.adders, self.pres
        relevant = 1 << fact
        stack = [fact]
        acts = 0
        while stack:
            f = stack.pop()
            for a in all_adders[f]:
                if acts >> a & 1:
                    continue
                acts |= 1 << a
                for p in all_pres[a]:
                    if not relevant >> p & 1:
                        relevant |= 1 << p
                        stack.append(p)
        return relevant, acts


def negated_axioms(task: Task, limit: int = 64
                   ) -> tuple[list[tuple[tuple[int, ...], int]], int]:
    """Relaxed rules for the derived facts' default values: ``(rules, always)``.

    A derived variable takes its default value (e.g. ``(not (new-axiom@1 o1))``, which the
    translator makes from ``forall``/``imply`` preconditions) when no axiom for the other
    value fires, i.e. when every axiom body has a false condition. Each rule ``(body,
    head)`` is one way of falsifying every body (one condition a body, replaced by another
    value of its variable), so ``head`` is reached when ``body`` is. Where that is cyclic
    (a body mentions a derived variable of the same layer) or needs more than ``limit``
    rules, the default value is reached in every state instead (Fast Downward's
    ``approximate_negative_cycles``): ``always`` is the bit set of those facts. Either way
    the relaxation never calls a solvable state a dead end."""
    defaults = task.derived_defaults
    fact_var, var_masks, derived = task.fact_var, task.var_masks, task.derived_vars
    bodies: dict[int, list[tuple[int, ...]]] = {}
    layer_of: dict[int, int] = {}
    for ax in task.axioms:
        v = fact_var[ax.effect.bit_length() - 1]
        bodies.setdefault(v, []).append(ax.condition_facts)
        layer_of[v] = ax.layer
    rules: list[tuple[tuple[int, ...], int]] = []
    always = 0
    for v in sorted(derived):
        head_bits = defaults & var_masks[v]
        if not head_bits:
            continue
        head = head_bits.bit_length() - 1
        options: list[list[int]] = []
        exact = True
        for body in bodies.get(v, ()):
            if any(fact_var[f] in derived and layer_of.get(fact_var[f]) == layer_of[v]
                   for f in body):
                exact = False
                break
            # the body is false when one of its conditions is: its variable has another value
            options.append(sorted({g for f in body for g in iter_bits(var_masks[fact_var[f]])
                                   if g != f}))
        conj: set[frozenset[int]] = {frozenset()}
        if exact:
            for opts in options:
                conj = {c | {g} for c in conj for g in opts
                        if not any(fact_var[x] == fact_var[g] and x != g for x in c)}
                conj = {c for c in conj if not any(o < c for o in conj)}  # minimal ones
                if len(conj) > limit:
                    exact = False
                    break
        if not exact:
            always |= head_bits
            continue
        rules.extend((tuple(sorted(c)), head) for c in conj)
    return rules, always
