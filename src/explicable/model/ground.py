"""PDDL in: parse and ground a domain and problem with Fast Downward's translator.

The translator (``fast-downward.translate`` on PyPI) parses, normalizes and grounds the
task into finite-domain (SAS+) form; :func:`ground_texts` turns that into a
:class:`~explicable.model.task.Task`. Its console output is captured. A PDDL feature the
task model cannot represent is refused with :class:`~explicable.errors.UnsupportedFeature`.
"""

from __future__ import annotations

import contextlib
import copy
import io
import re
from collections.abc import Sequence
from functools import lru_cache
from pathlib import Path

from explicable.errors import InputError, UnsupportedFeature
from explicable.model.task import Axiom, Effect, Operator, Task

_SUPPORTED_REQUIREMENTS = {
    ":strips", ":typing", ":negative-preconditions", ":equality", ":action-costs",
    ":existential-preconditions", ":disjunctive-preconditions", ":universal-preconditions",
    ":quantified-preconditions", ":adl", ":derived-predicates", ":conditional-effects", ":negation",
}


def _fd():
    from fast_downward.translate import main as fd_main
    from fast_downward.translate import normalize, options, pddl_parser  # noqa: F401
    from fast_downward.translate.pddl_parser import lisp_parser, parsing_functions

    return options, normalize, fd_main, lisp_parser, parsing_functions


def read_text(path: str | Path, what: str) -> str:
    """The text of a PDDL file, or an :class:`InputError` naming it."""
    p = Path(path)
    try:
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{what} file not found", p) from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"cannot read {what} file: {exc}", p) from None


def ground_files(domain: str | Path, problem: str | Path) -> Task:
    """Parse and ground the PDDL files ``domain`` and ``problem``."""
    return ground_texts(read_text(domain, "domain"), read_text(problem, "problem"),
                        domain_name=str(domain), problem_name=str(problem))


def ground_texts(domain_text: str, problem_text: str, *, domain_name: str = "domain",
                 problem_name: str = "problem", keep_unreachable_facts: bool = False) -> Task:
    """Parse and ground PDDL given as text (results are cached on the texts).
    ``keep_unreachable_facts``: keep the values of variables the translator proves
    unreachable from the initial state (for a template task whose states are set later,
    e.g. :mod:`explicable.domains.rover.template`)."""
    return _ground_cached(domain_text, problem_text, domain_name, problem_name,
                          keep_unreachable_facts)


@lru_cache(maxsize=64)
def _ground_cached(domain_text: str, problem_text: str, domain_name: str,
                   problem_name: str, keep_unreachable_facts: bool = False) -> Task:
    task, sas, schemas = translate(domain_text, problem_text, domain_name, problem_name,
                                   keep_unreachable_facts=keep_unreachable_facts)
    static = _static_atoms(task, sas)
    result = _from_sas(sas, task.problem_name, static, bool(task.use_min_cost_metric),
                       domain_name)
    result.schemas = schemas
    result.objects = {o.name: o.type_name for o in task.objects}
    return result


def sas_text(domain_text: str, problem_text: str, *, domain_name: str = "domain",
             problem_name: str = "problem", full: bool = False) -> str:
    """The task in Fast Downward's SAS+ file format (input of its search binary).

    By default the toolkit's task model (every variable kept, so a state of the
    :class:`~explicable.model.task.Task` maps onto it); ``full=True`` is Fast Downward's own
    translation, which also drops the variables and operators irrelevant for the goal."""
    _, sas, _ = translate(domain_text, problem_text, domain_name, problem_name,
                          keep_unimportant=not full)
    out = io.StringIO()
    sas.output(out)
    return out.getvalue()


@lru_cache(maxsize=4)
def _model_sas(domain_text: str, problem_text: str, domain_name: str, problem_name: str):
    return translate(domain_text, problem_text, domain_name, problem_name)[1]


def sas_for_goal(domain_text: str, problem_text: str, goal: Sequence[tuple[int, int]], *,
                 domain_name: str = "domain", problem_name: str = "problem"
                 ) -> tuple[str, list[int]]:
    """The task model's SAS+ text (:func:`sas_text`) with ``goal`` (``(variable, value)``
    pairs of the task model) as its goal and only the variables that matter for it:
    Fast Downward's own filter (the goal's ancestors in the causal graph), which keeps
    every optimal distance to the goal and spares the search the states that differ in
    the others. Also the kept variables, in their new order (``order[new] = old``)."""
    from fast_downward.translate import variable_order

    sas = copy.deepcopy(_model_sas(domain_text, problem_text, domain_name, problem_name))
    sas.goal.pairs = sorted(goal)
    with contextlib.redirect_stdout(io.StringIO()):
        necessary = variable_order.CausalGraph(sas).calculate_important_vars(sas.goal)
        order = [v for v in range(len(sas.variables.ranges)) if necessary[v]]
        variable_order.VariableOrder(order).apply_to_task(sas)
    out = io.StringIO()
    sas.output(out)
    return out.getvalue(), order


#: the translator options of the task model's calls (variables that matter only to axioms
#: are kept)
_OPTIONS = ["domain.pddl", "problem.pddl", "--keep-unimportant-variables"]


def translate(domain_text: str, problem_text: str, domain_name: str = "domain",
              problem_name: str = "problem", *, keep_unreachable_facts: bool = False,
              keep_unimportant: bool = True):
    """Run Fast Downward's translator: ``(parsed PDDL task, SAS+ task, schemas)``; the
    schemas (see :func:`_schemas`) are taken before normalization.
    ``keep_unreachable_facts``: the translator's ``--keep-unreachable-facts``. The task
    model keeps every variable (``keep_unimportant``) so that states name every fluent
    atom; ``keep_unimportant=False`` is Fast Downward's own full translation."""
    options, normalize, fd_main, lisp_parser, parsing_functions = _fd()
    dom = _parse_lisp(lisp_parser, domain_text, domain_name, "domain")
    prob = _parse_lisp(lisp_parser, problem_text, problem_name, "problem")
    _check_requirements(dom, domain_name)
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
        # the options are global to the translator: every call sets all of them
        extra = ["--keep-unreachable-facts"] if keep_unreachable_facts else []
        base = _OPTIONS if keep_unimportant else _OPTIONS[:2]
        options.set_options(base + extra)
        try:
            task = parsing_functions.parse_task(dom, prob)
        except SystemExit as exc:
            raise InputError(_clean(str(exc)), problem_name) from None
        except Exception as exc:  # the translator's parser raises many kinds
            if _NUMERIC.search(str(exc)):
                raise UnsupportedFeature(
                    "numeric fluents are not supported (only action costs, (increase "
                    "(total-cost) ...)): " + _clean(str(exc)),
                    _blame(str(exc), domain_name, problem_name)) from None
            raise InputError("invalid PDDL: " + _clean(str(exc) or type(exc).__name__),
                             _blame(str(exc), domain_name, problem_name)) from None
        _check_supported(task, domain_name)
        _check_types(task, prob, domain_name, problem_name)
        schemas = _schemas(task)
        try:
            normalize.normalize(task)
            sas = fd_main.pddl_to_sas(task)
        except SystemExit as exc:
            raise UnsupportedFeature(_clean(str(exc)), domain_name) from None
        except Exception as exc:
            raise InputError("cannot ground the task: " + _clean(str(exc) or type(exc).__name__),
                             problem_name) from None
    return task, sas, schemas


def _parse_lisp(lisp_parser, text: str, name: str, what: str):
    try:
        text.encode("ascii")
    except UnicodeEncodeError:
        # the translator accepts non-ASCII only in comments; find the offending line
        for n, line in enumerate(text.splitlines(), 1):
            code = line.split(";", 1)[0]
            if not code.isascii():
                raise InputError(f"non-ASCII character in {what} file", name, n) from None
    try:
        return lisp_parser.parse_nested_list(io.StringIO(text))
    except StopIteration:
        raise InputError(f"empty {what} file", name) from None
    except Exception as exc:
        raise InputError(f"cannot parse {what} file: {_clean(str(exc))}", name) from None


def _check_requirements(dom, name: str) -> None:
    for entry in dom:
        if isinstance(entry, list) and entry and entry[0] == ":requirements":
            for req in entry[1:]:
                if req in (":fluents", ":numeric-fluents"):
                    raise UnsupportedFeature(f"numeric fluents are not supported (requirement "
                                             f"{req}; only action costs, (increase "
                                             "(total-cost) ...))", name)
                if req not in _SUPPORTED_REQUIREMENTS:
                    raise UnsupportedFeature(f"unsupported requirement {req}", name)


def _check_supported(task, name: str) -> None:
    for fn in task.functions:
        if fn.name != "total-cost" and getattr(fn, "type_name", "number") != "number":
            raise UnsupportedFeature(f"object fluent {fn.name} is not supported", name)


def _check_types(task, prob, domain_name: str, problem_name: str) -> None:
    """:class:`InputError` for a type that is used but not declared (the translator takes
    any word as a type and grounds such a parameter over no object, or fails), and for an
    action cost of an undeclared function."""
    known = {"object"}
    for t in task.types:
        known.add(t.name)
        if t.basetype_name:
            known.add(t.basetype_name)

    def check(type_name, what: str, where: str) -> None:
        names = type_name[1:] if isinstance(type_name, list | tuple) else [type_name]
        for name in names:
            if name not in known:
                raise InputError(f"undefined type {name!r} ({what})", where)

    def condition(cond, what: str, where: str) -> None:
        for par in getattr(cond, "parameters", ()):
            check(par.type_name, f"{par.name} in {what}", where)
        for part in getattr(cond, "parts", ()):
            condition(part, what, where)

    functions = {f.name for f in task.functions}
    for action in task.actions:
        symbol = getattr(getattr(action.cost, "expression", None), "symbol", None)
        if symbol is not None and symbol not in functions:
            # the translator drops such an action: the task was "unsolvable"
            raise InputError(f"undefined function {symbol!r} (the cost of action "
                             f"{action.name})", domain_name)
    for pred in task.predicates:
        for arg in pred.arguments:
            check(arg.type_name, f"argument {arg.name} of predicate {pred.name}", domain_name)
    for action in task.actions:
        what = f"action {action.name}"
        for par in action.parameters:
            check(par.type_name, f"parameter {par.name} of {what}", domain_name)
        condition(action.precondition, what, domain_name)
        for eff in action.effects:
            for par in eff.parameters:
                check(par.type_name, f"{par.name} in an effect of {what}", domain_name)
            condition(eff.condition, what, domain_name)
    for axiom in task.axioms:
        what = f"derived predicate {axiom.name}"
        for par in axiom.parameters:
            check(par.type_name, f"parameter {par.name} of {what}", domain_name)
        condition(axiom.condition, what, domain_name)
    objects = set()
    for entry in prob:
        if isinstance(entry, list) and entry and entry[0] == ":objects":
            objects.update(w for w in entry[1:] if isinstance(w, str))
    for obj in task.objects:
        where = problem_name if obj.name in objects else domain_name
        check(obj.type_name, f"object {obj.name}", where)
    condition(task.goal, "the goal", problem_name)


def _schemas(task) -> dict[str, tuple[list[str], list[tuple[bool, str, tuple[str, ...]]] | None]]:
    """Per action schema: parameter names and, for a conjunction of literals, the
    precondition as ``(negated, predicate, args)`` (None for other formulas). Used to say
    why a ground action is not applicable."""
    from fast_downward.translate import pddl

    out = {}
    for action in task.actions:
        params = [p.name for p in action.parameters]
        pre = action.precondition
        parts = pre.parts if isinstance(pre, pddl.Conjunction) else [pre]
        lits: list[tuple[bool, str, tuple[str, ...]]] | None = []
        for part in parts:
            if isinstance(part, pddl.Literal):
                lits.append((part.negated, part.predicate, tuple(part.args)))
            elif not isinstance(part, pddl.Truth):
                lits = None
                break
        out[action.name] = (params, lits)
    return out


#: the translator's parse errors on numeric conditions and effects
_NUMERIC = re.compile(r"\(total-cost\) ASSIGNMENT|Got: [<>=]|Got: \((increase|decrease|assign"
                      r"|scale-up|scale-down)\b")

_ATOM = re.compile(r"^(Atom|NegatedAtom) ([^(]+)\((.*)\)$")


def fd_fact_name(value_name: str, var: int) -> str:
    """Fast Downward's ``Atom at(l1, l2)`` as ``(at l1 l2)``; negated as ``(not (...))``."""
    m = _ATOM.match(value_name)
    if not m:
        return f"(none-of var{var})"
    kind, pred, args = m.groups()
    parts = [pred] + [a.strip() for a in args.split(",") if a.strip()]
    atom = "(" + " ".join(parts) + ")"
    return atom if kind == "Atom" else f"(not {atom})"


def _static_atoms(task, sas) -> frozenset[str]:
    """The initial atoms that hold in every state: those of predicates no action changes,
    and those of changed predicates that the translator proved constant and left out of
    the SAS+ task (rovers' ``(available ?r)``: every action that deletes it adds it back,
    so it is never false)."""
    from fast_downward.translate import pddl

    fluent_preds = {eff.literal.predicate for a in task.actions for eff in a.effects}
    fluent_preds |= {ax.name for ax in task.axioms}
    represented = {fd_fact_name(name, v)
                   for v, names in enumerate(sas.variables.value_names) for name in names}
    out = set()
    for atom in task.init:
        if isinstance(atom, pddl.Atom) and atom.predicate != "=":
            text = "(" + " ".join([atom.predicate, *atom.args]) + ")"
            if atom.predicate not in fluent_preds or text not in represented:
                out.add(text)
    return frozenset(out)


def _from_sas(sas, name: str, static: frozenset[str], uses_costs: bool, where: str) -> Task:
    ranges = sas.variables.ranges
    offsets = []
    total = 0
    for r in ranges:
        offsets.append(total)
        total += r
    facts: list[str] = []
    fact_var: list[int] = []
    var_masks: list[int] = []
    for v, r in enumerate(ranges):
        mask = 0
        for val in range(r):
            facts.append(fd_fact_name(sas.variables.value_names[v][val], v))
            fact_var.append(v)
            mask |= 1 << (offsets[v] + val)
        var_masks.append(mask)
    derived = frozenset(v for v, layer in enumerate(sas.variables.axiom_layers) if layer >= 0)

    def bit(var: int, val: int) -> int:
        return offsets[var] + val

    operators = []
    for op in sas.operators:
        pre_facts = [bit(v, val) for v, val in op.prevail]
        clear = add = 0
        add_facts = []
        effects = []
        for v, pre, post, cond in op.pre_post:
            if pre != -1:
                pre_facts.append(bit(v, pre))
            if cond:
                cond_facts = tuple(sorted(bit(cv, cval) for cv, cval in cond))
                effects.append(Effect(sum(1 << f for f in cond_facts), cond_facts,
                                      var_masks[v], 1 << bit(v, post)))
                continue
            clear |= var_masks[v]
            add |= 1 << bit(v, post)
            add_facts.append(bit(v, post))
        pre = 0
        for f in pre_facts:
            pre |= 1 << f
        cost = int(op.cost) if uses_costs else 1
        operators.append(Operator(len(operators), _op_name(op.name), cost, pre, clear, add,
                                  tuple(sorted(set(pre_facts))), tuple(add_facts),
                                  tuple(effects)))
    axioms = []
    for ax in sas.axioms:
        cond_facts = tuple(bit(v, val) for v, val in ax.condition)
        cond = 0
        for f in cond_facts:
            cond |= 1 << f
        v, val = ax.effect
        axioms.append(Axiom(cond, cond_facts, 1 << bit(v, val), var_masks[v],
                            sas.variables.axiom_layers[v]))
    init = 0
    for v, val in enumerate(sas.init.values):
        init |= 1 << bit(v, val)
    goal = 0
    for v, val in sas.goal.pairs:
        goal |= 1 << bit(v, val)
    task = Task(name, tuple(facts), tuple(fact_var), tuple(var_masks), derived,
                tuple(operators), tuple(axioms), init, goal, static, uses_costs)
    task.init = task.evaluate_axioms(init)
    return task


def _op_name(fd_name: str) -> str:
    body = fd_name.strip()
    if body.startswith("(") and body.endswith(")"):
        body = body[1:-1]
    return "(" + " ".join(body.lower().split()) + ")"


def _clean(msg: str) -> str:
    return " ".join(msg.replace("Error:", "").split())


def _blame(msg: str, domain_name: str, problem_name: str) -> str:
    text = _clean(msg)
    # the translator's context says which file it was reading ("Parsing domain ->...");
    # the text after it may quote the other kind of file's words ("Got: (problem p1)")
    if text.startswith("Parsing domain"):
        return domain_name
    if text.startswith("Parsing problem"):
        return problem_name
    if text.startswith("Found the following duplicate objects"):
        return problem_name
    return problem_name if "problem" in text.lower() else domain_name
