"""The grounded planning task: facts, operators, states as bit sets.

A state is a Python ``int`` whose bit ``f`` is set when fact ``f`` holds. Facts are the
values of Fast Downward's finite-domain variables (exactly one fact of each variable holds
in a state), so a state hashes and compares as fast as an integer. Preconditions are sets
of facts (``state & pre == pre``) and an operator's effect clears the facts of the
variables it changes and sets the new ones.

Derived facts (axioms, e.g. from existential or disjunctive goals) are evaluated after
every transition by :meth:`Task.evaluate_axioms`. Conditional effects (also the translator's
ground form of universal effects) are :class:`Effect` objects of their operator.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

from explicable.errors import InputError


@dataclass(frozen=True, slots=True)
class Effect:
    """A conditional effect: when every ``cond`` fact holds in the state the operator is
    applied in, the variable of ``clear`` (its value bits) takes the value ``add``."""

    cond: int
    cond_facts: tuple[int, ...]
    clear: int
    add: int

    @property
    def add_fact(self) -> int:
        return self.add.bit_length() - 1


@dataclass(frozen=True, slots=True)
class Operator:
    """A ground action.

    ``name`` is the PDDL form, lower case: ``(navigate l1 l2)``. ``pre`` is the bit set of
    its precondition facts, ``clear``/``add`` the bits its unconditional effect removes and
    sets; ``effects`` its conditional effects (conditions on the state before the action).
    """

    index: int
    name: str
    cost: int
    pre: int
    clear: int
    add: int
    pre_facts: tuple[int, ...]
    add_facts: tuple[int, ...]
    effects: tuple[Effect, ...] = ()

    @property
    def schema(self) -> str:
        """The action schema's name: ``navigate`` for ``(navigate l1 l2)``."""
        return self.name[1:-1].split(" ", 1)[0]

    @property
    def args(self) -> tuple[str, ...]:
        """The action's arguments: ``("l1", "l2")`` for ``(navigate l1 l2)``."""
        return tuple(self.name[1:-1].split(" ")[1:])


@dataclass(frozen=True, slots=True)
class Axiom:
    """A derived-fact rule: when all ``condition`` facts hold, ``effect`` holds."""

    condition: int
    condition_facts: tuple[int, ...]
    effect: int
    clear: int
    layer: int


@dataclass(eq=False)
class Task:
    """A grounded task (agent model ``M_R`` plus one problem).

    Build one with :func:`explicable.model.ground.ground_files` or ``ground_texts``.
    """

    name: str
    facts: tuple[str, ...]
    fact_var: tuple[int, ...]
    var_masks: tuple[int, ...]
    derived_vars: frozenset[int]
    operators: tuple[Operator, ...]
    axioms: tuple[Axiom, ...]
    init: int
    goal: int
    #: the initial atoms true in every state, which are no facts of the task: those of
    #: predicates no action changes and those the translator proved constant
    static_atoms: frozenset[str] = frozenset()
    #: False when the problem declared no metric (all operators then cost 1)
    uses_costs: bool = False
    _by_name: dict[str, tuple[Operator, ...]] = field(default_factory=dict, repr=False)
    _always: tuple[Operator, ...] = field(default=(), repr=False)
    _by_trigger: tuple[tuple[Operator, ...], ...] = field(default=(), repr=False)
    _trigger_mask: int = field(default=0, repr=False)
    _atom_bits: tuple[tuple[int, str], ...] = field(default=(), repr=False)
    _derived_default: int = field(default=0, repr=False)
    _derived_mask: int = field(default=0, repr=False)
    _axiom_layers: tuple[tuple[Axiom, ...], ...] = field(default=(), repr=False)
    _layer_recursive: tuple[bool, ...] = field(default=(), repr=False)
    _fact_index: dict[str, int] = field(default_factory=dict, repr=False)
    #: action schema -> (parameter names, precondition literals or None); for diagnostics
    schemas: dict = field(default_factory=dict, repr=False)
    #: object name -> type name
    objects: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        by_name: dict[str, list[Operator]] = {}
        for op in self.operators:  # the translator splits `or` preconditions: same names
            by_name.setdefault(op.name, []).append(op)
        self._by_name = {name: tuple(ops) for name, ops in by_name.items()}
        self._fact_index = {name: i for i, name in enumerate(self.facts)}
        # successor generator: each operator is filed under its most selective
        # precondition fact (the one whose variable has the most values)
        groups: dict[int, list[Operator]] = {}
        always: list[Operator] = []
        for op in self.operators:
            if not op.pre_facts:
                always.append(op)
                continue
            trigger = max(op.pre_facts, key=lambda f: (self.var_masks[self.fact_var[f]].bit_count(), -f))
            groups.setdefault(trigger, []).append(op)
        self._always = tuple(always)
        by_trigger: list[tuple[Operator, ...]] = [()] * len(self.facts)
        trigger_mask = 0
        for f, ops in groups.items():
            by_trigger[f] = tuple(ops)
            trigger_mask |= 1 << f
        self._by_trigger = tuple(by_trigger)
        self._trigger_mask = trigger_mask
        self._atom_bits = tuple(
            (1 << i, name) for i, name in enumerate(self.facts) if not name.startswith("(not ")
            and not name.startswith("(none-of ")
        )
        derived_mask = 0
        for v in self.derived_vars:
            derived_mask |= self.var_masks[v]
        self._derived_mask = derived_mask
        self._derived_default = self.init & derived_mask
        layers: dict[int, list[Axiom]] = {}
        for ax in self.axioms:
            layers.setdefault(ax.layer, []).append(ax)
        self._axiom_layers = tuple(tuple(layers[k]) for k in sorted(layers))
        # a layer none of whose bodies mentions a variable its own axioms derive reaches
        # its fixpoint in one pass (the translator's layers usually are such)
        recursive = []
        for layer in self._axiom_layers:
            heads = 0
            for ax in layer:
                heads |= self.var_masks[self.fact_var[ax.effect.bit_length() - 1]]
            recursive.append(any(ax.condition & heads for ax in layer))
        self._layer_recursive = tuple(recursive)

    # -- states ----------------------------------------------------------------------
    def applicable(self, state: int) -> Iterator[Operator]:
        """The operators applicable in ``state`` (by trigger fact, then operator order)."""
        by_trigger = self._by_trigger
        triggered = state & self._trigger_mask
        while triggered:  # the state's trigger facts, lowest first
            low = triggered & -triggered
            triggered ^= low
            for op in by_trigger[low.bit_length() - 1]:
                if state & op.pre == op.pre:
                    yield op
        for op in self._always:
            if state & op.pre == op.pre:
                yield op

    def apply(self, state: int, op: Operator) -> int:
        """The successor of ``state`` under ``op`` (assumed applicable)."""
        nxt = (state & ~op.clear) | op.add
        if op.effects:
            for e in op.effects:
                if state & e.cond == e.cond:
                    nxt = (nxt & ~e.clear) | e.add
        if self.axioms:
            nxt = self.evaluate_axioms(nxt)
        return nxt

    def evaluate_axioms(self, state: int) -> int:
        """Recompute the derived facts of ``state`` (layer by layer, to a fixpoint)."""
        state = (state & ~self._derived_mask) | self._derived_default
        for layer, recursive in zip(self._axiom_layers, self._layer_recursive, strict=True):
            if not recursive:
                for ax in layer:
                    cond = ax.condition
                    if state & cond == cond and not state & ax.effect:
                        state = (state & ~ax.clear) | ax.effect
                continue
            changed = True
            while changed:
                changed = False
                for ax in layer:
                    if state & ax.condition == ax.condition and not state & ax.effect:
                        state = (state & ~ax.clear) | ax.effect
                        changed = True
        return state

    @property
    def successor_order(self) -> tuple[Operator, ...]:
        """Every operator in the order :meth:`applicable` yields the applicable ones (by
        trigger fact, then operator order; those without a precondition last)."""
        out = [op for ops in self._by_trigger for op in ops]
        out.extend(self._always)
        return tuple(out)

    @property
    def axiom_layers(self) -> tuple[tuple[tuple[Axiom, ...], bool], ...]:
        """The axioms by layer, in evaluation order, each layer with whether it is
        recursive (a body mentions a variable the layer derives: evaluated to a fixpoint;
        otherwise one pass), as :meth:`evaluate_axioms` evaluates them."""
        return tuple(zip(self._axiom_layers, self._layer_recursive, strict=True))

    @property
    def derived_mask(self) -> int:
        """The bit set of every derived fact."""
        return self._derived_mask

    @property
    def derived_defaults(self) -> int:
        """The bit set of the derived facts' default values (what holds unless an axiom
        derives otherwise, e.g. ``(not (new-axiom@1 o1))``). Delete relaxations treat them
        as reachable in every state: a negated derived fact can always become true again by
        deleting what supports the axiom, which the relaxation cannot see."""
        return self._derived_default

    def is_goal(self, state: int) -> bool:
        return state & self.goal == self.goal

    @property
    def atom_bits(self) -> tuple[tuple[int, str], ...]:
        """``(bit, name)`` of each positive fluent atom (not ``(not …)``/``(none-of …)``),
        in fact order."""
        return self._atom_bits

    def atoms(self, state: int) -> list[str]:
        """The positive PDDL atoms that hold in ``state`` (fluents only), e.g. ``(at l1)``."""
        return [name for bit, name in self._atom_bits if state & bit]

    def fact_names(self, mask: int) -> list[str]:
        """The names of the facts in a bit set."""
        return [self.facts[i] for i in iter_bits(mask)]

    # -- lookup ----------------------------------------------------------------------
    def operator(self, name: str, state: int | None = None) -> Operator | None:
        """The operator called ``name`` (``(navigate l1 l2)``, any spacing/case), or None.

        Several operators can share a name (the translator splits an ``or`` precondition
        into one operator a disjunct); given ``state``, the first of them applicable in it
        is returned (the first of them when none is)."""
        ops = self._by_name.get(normalize_action(name))
        if not ops:
            return None
        if state is not None and len(ops) > 1:
            for op in ops:
                if state & op.pre == op.pre:
                    return op
        return ops[0]

    def operators_named(self, name: str) -> tuple[Operator, ...]:
        """Every operator called ``name`` (usually one)."""
        return self._by_name.get(normalize_action(name), ())

    def plan_operators(self, names: Iterable[str]) -> list[Operator | None]:
        """The operators of a plan given by names, following the states from the initial
        one so that each step takes the same-name operator applicable there (None for an
        unknown name; after an unknown or inapplicable step the later steps resolve in the
        last state reached)."""
        state = self.init
        ok = True
        out: list[Operator | None] = []
        for name in names:
            op = self.operator(name, state)
            out.append(op)
            if ok and op is not None and state & op.pre == op.pre:
                state = self.apply(state, op)
            else:
                ok = False
        return out

    def fact(self, name: str) -> int | None:
        """The index of fact ``name`` (``(at l1)``), or None when it is not a fluent fact."""
        return self._fact_index.get(normalize_atom(name))

    def state_from_atoms(self, atoms: Iterable[str]) -> int:
        """The state in which exactly the given fluent atoms hold.

        Atoms must be fluents of this task; static atoms must agree with the task's own.
        Raises :class:`InputError` when the atoms cannot form a state of this task.
        """
        wanted = {normalize_atom(a) for a in atoms}
        state = 0
        for v, mask in enumerate(self.var_masks):
            if v in self.derived_vars:
                continue
            chosen = [i for i in iter_bits(mask) if self.facts[i] in wanted]
            if len(chosen) > 1:
                raise InputError("atoms " + ", ".join(self.facts[i] for i in chosen)
                                 + " cannot hold together in this task")
            if not chosen:
                chosen = [i for i in iter_bits(mask)
                          if self.facts[i].startswith(("(not ", "(none-of "))]
                if not chosen:
                    raise InputError("one of " + ", ".join(self.fact_names(mask))
                                     + " must hold in this task")
            state |= 1 << chosen[0]
        unknown = wanted - set(self.facts) - self.static_atoms
        if unknown:
            raise InputError("unknown atom(s) for this task: " + ", ".join(sorted(unknown)))
        return self.evaluate_axioms(state)

    def goal_from_atoms(self, atoms: Iterable[str]) -> int:
        """A conjunctive goal (bit set) over fluent atoms of this task."""
        goal = 0
        for a in atoms:
            f = self.fact(a)
            if f is None:
                if normalize_atom(a) in self.static_atoms:
                    continue
                raise InputError(f"goal atom {a} is not a fact of this task")
            goal |= 1 << f
        return goal

    def replace(self, *, init: int | None = None, goal: int | None = None,
                operators: Sequence[Operator] | None = None) -> Task:
        """This task with another initial state, goal or operators (same facts; operators
        given here must keep their indices)."""
        t = Task(self.name, self.facts, self.fact_var, self.var_masks, self.derived_vars,
                 self.operators if operators is None else tuple(operators), self.axioms,
                 self.init if init is None else init,
                 self.goal if goal is None else goal, self.static_atoms, self.uses_costs)
        t.schemas, t.objects = self.schemas, self.objects
        # derived facts restart from this task's default values, not from the new init's
        t._derived_default = self._derived_default
        return t

    def why_not_applicable(self, name: str, state: int) -> str:
        """Why the ground action ``name``, which is not an operator of this task, cannot be
        applied in ``state``: an unknown schema or object, a wrong arity, or the first
        precondition literal that does not hold."""
        parts = normalize_action(name)[1:-1].split()
        if not parts:
            return "empty action"
        schema, args = parts[0], parts[1:]
        if schema not in self.schemas:
            known = ", ".join(sorted(self.schemas)) or "none"
            return f"unknown action {schema!r} (actions: {known})"
        params, lits = self.schemas[schema]
        if len(args) != len(params):
            return f"{schema} takes {len(params)} argument(s), got {len(args)}"
        for a in args:
            if self.objects and a not in self.objects:
                return f"unknown object {a!r}"
        if lits is None:
            return f"{normalize_action(name)}: precondition does not hold"
        binding = dict(zip(params, args, strict=True))
        true = set(self.atoms(state)) | self.static_atoms
        for negated, pred, largs in lits:
            ground = [binding.get(x, x) for x in largs]
            if pred == "=":
                holds = ground[0] == ground[1]
                text = f"(= {' '.join(ground)})"
            else:
                text = "(" + " ".join([pred, *ground]) + ")"
                holds = text in true
            if holds == negated:
                shown = f"(not {text})" if negated else text
                return f"{normalize_action(name)}: precondition {shown} does not hold"
        return f"{normalize_action(name)}: not applicable"

    def plan_cost(self, plan: Sequence[Operator]) -> int:
        return sum(op.cost for op in plan)


def iter_bits(mask: int) -> Iterator[int]:
    """The indices of the set bits of ``mask``, ascending."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


@lru_cache(maxsize=1 << 16)
def normalize_action(text: str) -> str:
    """``( Navigate  L1 l2 )`` -> ``(navigate l1 l2)`` (memoised: plans name the same
    actions again and again)."""
    body = text.strip().lower()
    if body.startswith("(") and body.endswith(")"):
        body = body[1:-1]
    return "(" + " ".join(body.split()) + ")"


normalize_atom = normalize_action
