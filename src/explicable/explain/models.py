"""The agent's and the human's models, their differences as edits, and the human's model
with some of the edits applied.

Both models are read by Fast Downward's translator: its Lisp reader gives the nested lists
the edits work on, and every model (the two given and each edited one) is checked and
grounded by :func:`explicable.model.ground.ground_texts`. A difference is an :class:`Edit`
at the lifted level where that is natural:

* ``cost``: an action schema's cost expression (``pick-up`` costs ``(lift-cost ?b)``, not 1);
* ``cost-value``: one value of a static cost function (``(lift-cost b3)`` is 5, not 1).
  When the agent's schema costs ``(f ?x ..)`` and the human's a constant ``c`` (for every
  schema using ``f``), the human is taken to believe ``f = c`` everywhere, so the
  differences are the values of ``f`` that are not ``c``;
* ``precondition``, ``add-effect``, ``delete-effect``: one literal of a schema (variables
  named as in the agent's schema); ``precondition-formula`` when a precondition is not a
  conjunction of literals;
* ``init``: one initial atom (only with a human problem);
* ``goal``: one goal atom (the agent's goal against the public goal), ``goal-formula`` when
  a goal is not a conjunction of literals.

Applying every edit gives the agent's model (up to the order of the PDDL text).
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from explicable.errors import InputError, UnsupportedFeature
from explicable.model.ground import ground_texts
from explicable.model.task import Task, normalize_atom

#: the kinds of edit, in the order differences are listed
KINDS = ("goal", "goal-formula", "cost-value", "cost", "precondition",
         "precondition-formula", "add-effect", "delete-effect", "init")

Sexp = Any  # a str or a list of Sexp


def sexp_text(x: Sexp) -> str:
    """A nested list as PDDL text: ``["on", "?b", "?c"]`` -> ``(on ?b ?c)``."""
    if isinstance(x, str):
        return x
    return "(" + " ".join(sexp_text(y) for y in x) + ")"


def _read(text: str, where: str, what: str) -> list:
    from fast_downward.translate.pddl_parser import lisp_parser

    try:
        got = lisp_parser.parse_nested_list(io.StringIO(text))
    except Exception as exc:  # the reader raises several kinds
        raise InputError(f"cannot parse {what} file: {' '.join(str(exc).split())}",
                         where) from None
    if not isinstance(got, list) or len(got) < 2 or got[0] != "define":
        raise InputError(f"not a PDDL {what} (no define)", where)
    return got


@dataclass(frozen=True, order=True)
class Edit:
    """One difference between the models; applying it tells the human the agent's side.

    ``where`` is an action schema (``(pick-up ?b)``), ``init`` or ``goal``; ``item`` the
    literal, atom or function term; ``agent`` and ``human`` each side's value (``yes``/``no``
    for literals and atoms, numbers or expressions for costs).
    """

    kind: str
    where: str
    item: str
    agent: str
    human: str

    def text(self) -> str:
        """The edit in words, e.g. ``(lift-cost b3) is 5, not 1``."""
        yes = self.agent == "yes"
        k, w, it = self.kind, self.where, self.item
        if k == "cost-value":
            return f"{it} is {self.agent}, not {self.human}"
        if k == "cost":
            return f"{w} costs {self.agent}, not {self.human}"
        if k == "precondition":
            return f"{w} requires {it}" if yes else f"{w} does not require {it}"
        if k == "add-effect":
            return f"{w} makes {it} true" if yes else f"{w} does not make {it} true"
        if k == "delete-effect":
            return f"{w} makes {it} false" if yes else f"{w} does not make {it} false"
        if k == "init":
            return f"{it} holds initially" if yes else f"{it} does not hold initially"
        if k == "goal":
            return f"the goal includes {it}" if yes else f"the goal does not include {it}"
        if k == "precondition-formula":
            return f"{w} requires {self.agent}, not {self.human}"
        return f"the goal is {self.agent}, not {self.human}"

    def to_json(self) -> dict[str, str]:
        return {"kind": self.kind, "where": self.where, "item": self.item,
                "agent": self.agent, "human": self.human, "text": self.text()}


@dataclass
class _Schema:
    name: str
    params: Sexp            # the agent's :parameters list
    param_names: tuple[str, ...]
    pre: list[str] | None   # literal texts, None when not a conjunction of literals
    pre_formula: str        # the whole precondition's text
    add: list[str]
    delete: list[str]
    cost: str | None        # the cost expression's text, None without (increase ...)


def _entries(define: list) -> dict[str, list]:
    out: dict[str, list] = {}
    for entry in define[2:]:
        if isinstance(entry, list) and entry and isinstance(entry[0], str):
            out.setdefault(entry[0].lower(), []).append(entry)
    return out


def _keyed(entry: list) -> dict[str, Sexp]:
    out = {}
    for i in range(2, len(entry) - 1, 2):
        if isinstance(entry[i], str):
            out[entry[i].lower()] = entry[i + 1]
    return out


def _rename(x: Sexp, mapping: dict[str, str]) -> Sexp:
    if isinstance(x, str):
        return mapping.get(x, x)
    return [_rename(y, mapping) for y in x]


def _conjuncts(x: Sexp) -> list[Sexp]:
    if isinstance(x, list) and x and x[0] == "and":
        return list(x[1:])
    if isinstance(x, list) and not x:
        return []
    return [x]


def _is_literal(x: Sexp) -> bool:
    if isinstance(x, list) and len(x) == 2 and x[0] == "not":
        x = x[1]
    return isinstance(x, list) and bool(x) and isinstance(x[0], str) \
        and x[0] not in ("and", "or", "not", "imply", "exists", "forall", "when") \
        and all(isinstance(a, str) for a in x)


def _param_names(params: Sexp) -> tuple[str, ...]:
    return tuple(p for p in params if isinstance(p, str) and p.startswith("?"))


def _schema(entry: list, where: str, rename_to: tuple[str, ...] | None = None) -> _Schema:
    name = str(entry[1]).lower()
    keys = _keyed(entry)
    params = keys.get(":parameters", [])
    names = _param_names(params)
    if rename_to is not None:
        mapping = dict(zip(names, rename_to, strict=True))
        keys = {k: _rename(v, mapping) for k, v in keys.items()}
    pre_x = keys.get(":precondition", [])
    parts = _conjuncts(pre_x)
    pre = [sexp_text(p) for p in parts] if all(_is_literal(p) for p in parts) else None
    add, delete, cost = [], [], None
    for eff in _conjuncts(keys.get(":effect", [])):
        if isinstance(eff, list) and eff and eff[0] == "increase":
            cost = sexp_text(eff[2]) if len(eff) == 3 else None
        elif isinstance(eff, list) and len(eff) == 2 and eff[0] == "not":
            delete.append(sexp_text(eff[1]))
        elif _is_literal(eff):
            add.append(sexp_text(eff))
        else:
            raise UnsupportedFeature(f"action {name}: only literal effects and action costs "
                                     "can be compared", where)
    return _Schema(name, params, names, None if pre is None else sorted(set(pre)),
                   sexp_text(pre_x), sorted(set(add)), sorted(set(delete)), cost)


def _typed_pairs(items: Sequence[Sexp]) -> list[tuple[str, str]]:
    """``["?b", "-", "block", "?c"]`` -> ``[("?b", "block"), ("?c", "object")]``."""
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    i = 0
    while i < len(items):
        x = items[i]
        if x == "-" and i + 1 < len(items):
            t = sexp_text(items[i + 1])
            out += [(p, t) for p in pending]
            pending = []
            i += 2
            continue
        pending.append(sexp_text(x))
        i += 1
    return out + [(p, "object") for p in pending]


def _signature(entries: dict[str, list], key: str) -> Any:
    """A comparable form of ``:types``, ``:constants``, ``:predicates``, ``:functions``."""
    got = entries.get(key, [])
    if key in (":types", ":constants"):
        return sorted(pair for e in got for pair in _typed_pairs(e[1:]))
    if key == ":predicates":
        return sorted((p[0], tuple(t for _, t in _typed_pairs(p[1:])))
                      for e in got for p in e[1:] if isinstance(p, list) and p)
    out = []
    for e in got:
        for f in e[1:]:
            if isinstance(f, list) and f:
                out.append((f[0], tuple(t for _, t in _typed_pairs(f[1:]))))
    return sorted(out)


def _number(text: str) -> float | None:
    try:
        return float(text)
    except ValueError:
        return None


def _fmt(value: str) -> str:
    v = _number(value)
    return str(int(v)) if v is not None and v == int(v) else value


class ModelPair:
    """The agent's model (domain + problem) and the human's (human domain, human problem or
    the agent's, public goal), with their differences :attr:`edits`.

    :meth:`render` gives the human's model with a set of edits applied as PDDL texts.
    Raises :class:`InputError` when the models cannot be compared: different types,
    predicates, constants, objects, action schemas or derived predicates, or a function
    both declare with other arguments. The human's domain may declare cost functions of
    its own (an action's cost is then a ``cost`` edit, ``(walk ?a ?b) costs (toll ?a ?b),
    not (effort ?a)``); their values come from the human's problem.
    """

    def __init__(self, domain_text: str, problem_text: str, human_domain_text: str,
                 human_problem_text: str | None = None,
                 public_goal: Sequence[str] | None = None, *, domain_name: str = "domain",
                 problem_name: str = "problem", human_domain_name: str = "human domain",
                 human_problem_name: str | None = None):
        hp_text = problem_text if human_problem_text is None else human_problem_text
        hp_name = human_problem_name or (problem_name if human_problem_text is None
                                         else "human problem")
        # both models must be valid PDDL on their own
        self.agent_task: Task = ground_texts(domain_text, problem_text,
                                             domain_name=domain_name, problem_name=problem_name)
        dom = _read(domain_text, domain_name, "domain")
        hdom = _read(human_domain_text, human_domain_name, "domain")
        prob = _read(problem_text, problem_name, "problem")
        hprob = _read(hp_text, hp_name, "problem")
        de, he = _entries(dom), _entries(hdom)
        #: cost functions only the human's domain declares (their values come from the
        #: human's problem)
        self._human_functions: list[Sexp] = []
        for key, what in ((":types", "types"), (":predicates", "predicates"),
                          (":functions", "functions"), (":constants", "constants")):
            if key == ":functions":
                self._human_functions = self._other_functions(de, he, human_domain_name)
                continue
            if _signature(de, key) != _signature(he, key):
                raise InputError(f"the human domain declares other {what} than the agent's "
                                 f"({domain_name}); models must share their vocabulary",
                                 human_domain_name)
        ground_texts(human_domain_text, hp_text, domain_name=human_domain_name,
                     problem_name=hp_name)
        if sorted(sexp_text(x) for x in de.get(":derived", [])) != \
                sorted(sexp_text(x) for x in he.get(":derived", [])):
            raise UnsupportedFeature("the derived predicates differ between the domains "
                                     "(only actions, costs, initial facts and goals are "
                                     "compared)", human_domain_name)
        self._head = [dom[0], dom[1]] + [e for e in dom[2:] if not (
            isinstance(e, list) and e and str(e[0]).lower() in (":action", ":requirements"))]
        if self._human_functions:   # one :functions block declaring both sides' functions
            agent_fns = [f for e in de.get(":functions", []) for f in e[1:]]
            self._head = [e for e in self._head if not (
                isinstance(e, list) and e and str(e[0]).lower() == ":functions")]
            self._head.append([":functions", *agent_fns, *self._human_functions])
        reqs: list[str] = []
        for e in de.get(":requirements", []) + he.get(":requirements", []):
            reqs += [r for r in e[1:] if r not in reqs]
        self._requirements = [":requirements", *reqs] if reqs else None
        agent = {str(a[1]).lower(): a for a in de.get(":action", [])}
        human = {str(a[1]).lower(): a for a in he.get(":action", [])}
        if sorted(agent) != sorted(human):
            raise InputError("the human domain has other actions than the agent's: "
                             + ", ".join(sorted(set(agent) ^ set(human))), human_domain_name)
        self.agent_schemas: dict[str, _Schema] = {}
        self.human_schemas: dict[str, _Schema] = {}
        for name in agent:
            a = _schema(agent[name], domain_name)
            hp = _typed_pairs(_keyed(human[name]).get(":parameters", []))
            ap = _typed_pairs(_keyed(agent[name]).get(":parameters", []))
            if [t for _, t in hp] != [t for _, t in ap]:
                raise InputError(f"action {name} has other parameters in the human domain",
                                 human_domain_name)
            self.agent_schemas[name] = a
            self.human_schemas[name] = _schema(human[name], human_domain_name, a.param_names)
        # problems
        pe, hpe = _entries(prob), _entries(hprob)
        if sorted(_typed_pairs([x for e in pe.get(":objects", []) for x in e[1:]])) != \
                sorted(_typed_pairs([x for e in hpe.get(":objects", []) for x in e[1:]])):
            raise InputError("the human problem has other objects than the agent's", hp_name)
        self._prob_head = [prob[0], prob[1]] + [e for e in prob[2:] if not (
            isinstance(e, list) and e and str(e[0]).lower() in (":init", ":goal"))]
        self.agent_init, self.agent_values = self._init(pe)
        self.human_init, human_values = self._init(hpe)
        self.agent_goal, self.agent_goal_formula = self._goal(pe)
        if public_goal:
            self.human_goal: list[str] | None = sorted({normalize_atom(a) for a in public_goal})
            self.human_goal_formula = "(and " + " ".join(self.human_goal) + ")"
            for a in self.human_goal:
                if self.agent_task.fact(a) is None and a not in self.agent_task.static_atoms:
                    raise InputError(f"--public-goal {a} is not an atom of the task", hp_name)
        else:
            self.human_goal, self.human_goal_formula = self._goal(hpe)
        self.believed = self._believed_values(human_values)
        names = {str(f[0]).lower() for f in self._human_functions if isinstance(f, list)}
        #: the values of the human-only functions (the human problem's)
        self._human_only_values = {t: v for t, v in human_values.items()
                                   if (t[1:-1].split()[0] if t.startswith("(") else t) in names}
        if names and not self._human_only_values:
            raise InputError(f"the human domain's cost functions {', '.join(sorted(names))} "
                             "have no values; give them in a human problem "
                             "(--human-problem)", human_domain_name)
        #: predicates an action of either model changes, and derived ones
        self._fluents = {lit[1:-1].split()[0] for sch in (*self.agent_schemas.values(),
                                                          *self.human_schemas.values())
                         for lit in (*sch.add, *sch.delete)}
        self._fluents |= {str(d[1][0]).lower() for d in de.get(":derived", [])}
        self.edits: tuple[Edit, ...] = tuple(sorted(self._differences(),
                                                    key=lambda e: (KINDS.index(e.kind), e)))

    @staticmethod
    def _other_functions(de: dict[str, list], he: dict[str, list], where: str) -> list[Sexp]:
        """The function declarations only the human's domain has; :class:`InputError`
        when a function both declare has other argument types. A human domain without
        functions is one in which every action costs the same."""
        def decls(entries: dict[str, list]) -> dict[str, tuple[Sexp, tuple]]:
            out = {}
            items: list[Sexp] = [f for e in entries.get(":functions", []) for f in e[1:]]
            for i, f in enumerate(items):
                if isinstance(f, list) and f:
                    j = i + 1   # an optional "- number" after the declaration
                    tail = items[j:j + 2] if j < len(items) and items[j] == "-" else []
                    out[str(f[0]).lower()] = ([f, *tail], tuple(
                        t for _, t in _typed_pairs(f[1:])))
            return out

        agent, human = decls(de), decls(he)
        for name in set(agent) & set(human):
            if agent[name][1] != human[name][1]:
                raise InputError(f"the human domain declares the function {name} with other "
                                 "arguments than the agent's; models must share their "
                                 "vocabulary", where)
        return [x for name in sorted(set(human) - set(agent)) for x in human[name][0]]

    # -- reading ------------------------------------------------------------------------
    @staticmethod
    def _init(entries: dict[str, list]) -> tuple[set[str], dict[str, str]]:
        atoms: set[str] = set()
        values: dict[str, str] = {}
        for e in entries.get(":init", []):
            for x in e[1:]:
                if isinstance(x, list) and len(x) == 3 and x[0] == "=":
                    values[sexp_text(x[1]).lower()] = _fmt(sexp_text(x[2]))
                else:
                    atoms.add(normalize_atom(sexp_text(x)))
        return atoms, values

    @staticmethod
    def _goal(entries: dict[str, list]) -> tuple[list[str] | None, str]:
        got = entries.get(":goal", [])
        if not got or len(got[0]) < 2:
            return [], "(and)"
        formula = got[0][1]
        parts = _conjuncts(formula)
        if all(_is_literal(p) for p in parts):
            return sorted({normalize_atom(sexp_text(p)) for p in parts}), sexp_text(formula)
        return None, sexp_text(formula)

    def _function_of(self, cost: str | None) -> tuple[str, tuple[str, ...]] | None:
        """``(lift-cost ?b)`` -> ``("lift-cost", ("?b",))``; None for other expressions."""
        if cost is None or not cost.startswith("("):
            return None
        parts = cost[1:-1].split()
        if not parts or any("(" in p or ")" in p for p in parts):
            return None
        return parts[0], tuple(parts[1:])

    def _believed_values(self, human_values: dict[str, str]) -> dict[str, str | None]:
        """Per static cost function: the constant the human believes it has everywhere
        (every schema costing ``(f ..)`` for the agent costs that constant for the human),
        or None (the human's problem's values count)."""
        out: dict[str, str | None] = {}
        users: dict[str, list[str]] = {}
        for name, a in self.agent_schemas.items():
            fn = self._function_of(a.cost)
            if fn is not None:
                users.setdefault(fn[0], []).append(name)
        for f, names in users.items():
            human_costs = {self.human_schemas[n].cost for n in names}
            agent_costs = {self.agent_schemas[n].cost for n in names}
            if len(human_costs) == 1:
                (c,) = human_costs
                c = "1" if c is None else c  # no (increase ...): the human's unit view
                if _number(c) is not None:
                    out[f] = _fmt(c)
                    continue
            out[f] = None if human_costs <= agent_costs else "?"
        self._human_values = human_values
        return out

    def _lifted_cost(self, name: str) -> bool:
        """True when schema ``name``'s cost difference is told by function values."""
        fn = self._function_of(self.agent_schemas[name].cost)
        return fn is not None and self.believed.get(fn[0]) not in (None, "?")

    # -- differences ----------------------------------------------------------------------
    def _where(self, name: str) -> str:
        return "(" + " ".join([name, *self.agent_schemas[name].param_names]) + ")"

    def _differences(self) -> Iterable[Edit]:
        for name in sorted(self.agent_schemas):
            a, h = self.agent_schemas[name], self.human_schemas[name]
            w = self._where(name)
            if a.cost != h.cost and not self._lifted_cost(name):
                yield Edit("cost", w, "", a.cost or "0", h.cost or "0")
            if a.pre is not None and h.pre is not None:
                for lit in sorted(set(a.pre) ^ set(h.pre)):
                    yield Edit("precondition", w, lit, *(("yes", "no") if lit in a.pre
                                                         else ("no", "yes")))
            elif a.pre_formula != h.pre_formula:
                yield Edit("precondition-formula", w, "", a.pre_formula, h.pre_formula)
            for kind, av, hv in (("add-effect", a.add, h.add),
                                 ("delete-effect", a.delete, h.delete)):
                for lit in sorted(set(av) ^ set(hv)):
                    yield Edit(kind, w, lit, *(("yes", "no") if lit in av else ("no", "yes")))
        for term in sorted(self.agent_values):
            f = term[1:-1].split()[0] if term.startswith("(") else term
            if f not in self.believed or self.believed[f] == "?":
                if f == "total-cost":
                    continue
                human = self._human_values.get(term)
            else:
                human = self.believed[f] if self.believed[f] is not None \
                    else self._human_values.get(term)
            if human is not None and human != self.agent_values[term]:
                yield Edit("cost-value", "init", term, self.agent_values[term], human)
        for atom in sorted(self.agent_init ^ self.human_init):
            yield Edit("init", "init", atom, *(("yes", "no") if atom in self.agent_init
                                               else ("no", "yes")))
        if self.agent_goal is not None and self.human_goal is not None:
            for atom in sorted(set(self.agent_goal) ^ set(self.human_goal)):
                yield Edit("goal", "goal", atom, *(("yes", "no") if atom in self.agent_goal
                                                   else ("no", "yes")))
        elif self.agent_goal_formula != self.human_goal_formula:
            yield Edit("goal-formula", "goal", "", self.agent_goal_formula,
                       self.human_goal_formula)

    # -- the edited human model --------------------------------------------------------------
    def render(self, edits: Iterable[Edit], union: bool = False,
               state: Iterable[str] | None = None) -> tuple[str, str]:
        """The human's model with ``edits`` applied: ``(domain text, problem text)``.

        ``union``: instead, the model with every enlarging choice of every difference
        (preconditions of both sides and negative ones dropped, effects and initial atoms
        of both sides kept), whose ground actions include those of every edited model (for
        relevance).
        ``state``: the atoms of a state, which replace the initial atoms of every
        predicate an action changes (the atoms of the others are kept); a state of a
        grounded task is its fluent facts and its
        :attr:`~explicable.model.task.Task.static_atoms`, which include the atoms of
        changed predicates that never become false."""
        chosen = set(edits)
        actions = []
        for name in sorted(self.agent_schemas):
            a, h = self.agent_schemas[name], self.human_schemas[name]
            mine = [e for e in self.edits if e.where == self._where(name)]

            def pick(kind: str, item: str, agent_side: list[str], human_side: list[str],
                     mine: list[Edit] = mine) -> bool:
                for e in mine:
                    if e.kind == kind and e.item == item:
                        if union:
                            return kind != "precondition"
                        return (item in agent_side) if e in chosen else (item in human_side)
                return item in agent_side

            if a.pre is not None and h.pre is not None:
                pre = [lit for lit in sorted(set(a.pre) | set(h.pre))
                       if pick("precondition", lit, a.pre, h.pre)
                       and not (union and lit.startswith("(not "))]
                pre_text = "(and " + " ".join(pre) + ")"
            else:
                formula = [e for e in mine if e.kind == "precondition-formula"]
                pre_text = "(and)" if union and formula else \
                    a.pre_formula if not formula or formula[0] in chosen else h.pre_formula
            effects = [lit for lit in sorted(set(a.add) | set(h.add))
                       if pick("add-effect", lit, a.add, h.add)]
            effects += [f"(not {lit})" for lit in sorted(set(a.delete) | set(h.delete))
                        if pick("delete-effect", lit, a.delete, h.delete)]
            cost_edit = [e for e in mine if e.kind == "cost"]
            cost = a.cost if self._lifted_cost(name) or not cost_edit or cost_edit[0] in chosen \
                else h.cost
            if cost is not None:
                effects.append(f"(increase (total-cost) {cost})")
            actions.append(f"(:action {name}\n  :parameters {sexp_text(a.params)}\n"
                           f"  :precondition {pre_text}\n  :effect (and {' '.join(effects)}))")
        head = list(self._head)
        if self._requirements:
            head.insert(2, self._requirements)
        domain = "(" + "\n".join([sexp_text(x) for x in head] + actions) + ")\n"
        # problem
        init = set(self.agent_init) & set(self.human_init)
        for atom in self.agent_init ^ self.human_init:
            e = Edit("init", "init", atom, *(("yes", "no") if atom in self.agent_init
                                             else ("no", "yes")))
            if union or (atom in self.agent_init) == (e in chosen):
                init.add(atom)
        if state is not None:
            init = {a for a in init if a[1:-1].split()[0] not in self._fluents} \
                | {normalize_atom(a) for a in state}
        values = dict(self._human_only_values)
        for term, value in self.agent_values.items():
            e = next((x for x in self.edits if x.kind == "cost-value" and x.item == term), None)
            values[term] = value if e is None or e in chosen else e.human
        goal_edits = [e for e in self.edits if e.kind in ("goal", "goal-formula")]
        if goal_edits and goal_edits[0].kind == "goal-formula":
            goal = self.agent_goal_formula if goal_edits[0] in chosen or union \
                else self.human_goal_formula
        elif self.agent_goal is not None:
            atoms = set(self.agent_goal)
            for e in goal_edits:
                if (e in chosen or union) != (e.agent == "yes"):
                    atoms.discard(e.item)
                else:
                    atoms.add(e.item)
            goal = "(and " + " ".join(sorted(atoms)) + ")"
        else:
            goal = self.agent_goal_formula
        lines = [sexp_text(x) for x in self._prob_head[:2]]
        lines += [sexp_text(x) for x in self._prob_head[2:]
                  if not (isinstance(x, list) and str(x[0]).lower() == ":metric")]
        lines.append("(:init " + " ".join(sorted(init))
                     + "".join(f" (= {t} {v})" for t, v in sorted(values.items())) + ")")
        lines.append(f"(:goal {goal})")
        lines += [sexp_text(x) for x in self._prob_head[2:]
                  if isinstance(x, list) and str(x[0]).lower() == ":metric"]
        problem = "(" + "\n".join(lines) + ")\n"
        return domain, problem

    def cost_terms(self, schema: str, args: Sequence[str]) -> str | None:
        """The function term the agent's cost of the ground action uses, e.g.
        ``(lift-cost b3)`` for ``pick-up b3``; None for other cost expressions."""
        a = self.agent_schemas.get(schema)
        if a is None:
            return None
        fn = self._function_of(a.cost)
        if fn is None:
            return None
        binding = dict(zip(a.param_names, args, strict=False))
        return "(" + " ".join([fn[0], *(binding.get(x, x) for x in fn[1])]) + ")"

    def literals(self, schema: str, args: Sequence[str]) -> set[str]:
        """Both sides' precondition literals of a ground action, as ground atom texts
        (``(not (p a))`` for negative ones); for relevance."""
        out: set[str] = set()
        a = self.agent_schemas.get(schema)
        if a is None:
            return out
        binding = dict(zip(a.param_names, args, strict=False))
        for s in (a, self.human_schemas[schema]):
            for lit in s.pre or ():
                toks = lit.replace("(", " ( ").replace(")", " ) ").split()
                out.add(normalize_atom(" ".join(binding.get(t, t) for t in toks)
                                       .replace("( ", "(").replace(" )", ")")))
        return out
