"""Between unified-planning and the toolkit: a UP ``Problem`` as PDDL texts (UP's own
:class:`~unified_planning.io.PDDLWriter`), grounded by the toolkit's translator; plans in the
plan format back as UP ``SequentialPlan``\\ s of the user's own actions and objects; UP plans
and goal atoms in the plan format; and the problem kinds the toolkit handles.

The writer gives every action, fluent and object a valid PDDL name (lower case, unique);
:class:`Written` keeps the writer, so each name maps back to the user's item.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import cached_property

import unified_planning.model as up_model
import unified_planning.plans as up_plans
from unified_planning.io import PDDLReader, PDDLWriter
from unified_planning.model import FNode, ProblemKind

from explicable import api
from explicable.errors import InputError
from explicable.model.task import Task


def _kind(*, conditional: bool) -> ProblemKind:
    """The classical problems the toolkit's grounding takes: STRIPS with typing, negative,
    disjunctive and existential conditions, equality, action costs (whole numbers or static
    fluents) or plan length as the metric; with ``conditional`` also conditional and
    universal effects and assignments of fluents to Boolean fluents (written as
    conditional effects)."""
    kind = ProblemKind(version=2)
    kind.set_problem_class("ACTION_BASED")
    for typing in ("FLAT_TYPING", "HIERARCHICAL_TYPING"):
        kind.set_typing(typing)
    for cond in ("NEGATIVE_CONDITIONS", "DISJUNCTIVE_CONDITIONS", "EXISTENTIAL_CONDITIONS",
                 "EQUALITIES"):
        kind.set_conditions_kind(cond)
    kind.set_effects_kind("STATIC_FLUENTS_IN_BOOLEAN_ASSIGNMENTS")
    if conditional:
        kind.set_conditions_kind("UNIVERSAL_CONDITIONS")
        for eff in ("CONDITIONAL_EFFECTS", "FLUENTS_IN_BOOLEAN_ASSIGNMENTS", "FORALL_EFFECTS"):
            kind.set_effects_kind(eff)
    kind.set_quality_metrics("ACTIONS_COST")
    kind.set_quality_metrics("PLAN_LENGTH")
    kind.set_actions_cost_kind("STATIC_FLUENTS_IN_ACTIONS_COST")
    kind.set_actions_cost_kind("INT_NUMBERS_IN_ACTIONS_COST")
    # UP's PDDL reader makes every number real: whole ones are written as integers, and
    # the grounding refuses a fractional cost by name
    kind.set_actions_cost_kind("REAL_NUMBERS_IN_ACTIONS_COST")
    return kind


#: what FF, FF-EXPD and the validator take (the toolkit's grounding: ADL without numbers)
PLANNER_KIND = _kind(conditional=True)
#: what K* takes: its admissible heuristic (LM-cut) has no conditional effects and no
#: axioms (which universal conditions become)
KSTAR_KIND = _kind(conditional=False)


def unsupported(kind: ProblemKind, supported: ProblemKind) -> list[str]:
    """The features of ``kind`` outside ``supported`` (UP's names, sorted), e.g.
    ``["NUMERIC_FLUENTS"]``; empty when the problem is supported."""
    return sorted(set(kind.features) - set(supported.features))


def refusal(problem: up_model.AbstractProblem, supported: ProblemKind, engine: str) -> str | None:
    """One sentence naming what of ``problem`` the engine does not take, or None."""
    if not isinstance(problem, up_model.Problem):
        return f"{engine} plans for classical problems (up.model.Problem), not " \
               f"{type(problem).__name__}"
    missing = unsupported(problem.kind, supported)
    if missing:
        named = f" (problem {problem.name!r})" if problem.name else ""
        return f"{engine} does not support {', '.join(missing)}{named}"
    return None


@dataclass
class Written:
    """A UP problem written as PDDL by UP's writer (names mangled to valid PDDL)."""

    problem: up_model.Problem
    writer: PDDLWriter
    domain_text: str
    problem_text: str

    @classmethod
    def of(cls, problem: up_model.Problem) -> Written:
        """Write ``problem`` (non-constant Boolean assignments become conditional effects,
        which the toolkit grounds)."""
        writer = PDDLWriter(problem, needs_requirements=True, rewrite_bool_assignments=True)
        return cls(problem, writer, writer.get_domain(), writer.get_problem())

    @cached_property
    def toolkit(self) -> api.Problem:
        """The written texts as the toolkit's :class:`~explicable.api.Problem`."""
        name = self.problem.name or "problem"
        return api.Problem(self.domain_text, self.problem_text, domain_name=f"{name} (domain)",
                           problem_name=name)

    @property
    def task(self) -> Task:
        """The toolkit's grounding of the written texts (:class:`InputError` or
        :class:`~explicable.errors.UnsupportedFeature` naming what it refuses)."""
        return self.toolkit.task

    def plan(self, actions: Sequence[str]) -> up_plans.SequentialPlan:
        """Ground actions in the plan format (``(move a b)``) as a ``SequentialPlan`` of
        the user's actions and objects."""
        reader = PDDLReader(self.problem.environment)
        plan = reader.parse_plan_string(self.problem, "\n".join(actions),
                                        self.writer.get_item_named)
        assert isinstance(plan, up_plans.SequentialPlan)
        return plan

    def action_names(self, plan: up_plans.SequentialPlan) -> list[str]:
        """The plan's actions in the plan format, with the written PDDL names."""
        name = self.writer.get_pddl_name
        return ["(" + " ".join([name(a.action), *(name(p.object()) for p in a.actual_parameters)])
                + ")" for a in plan.actions]

    def atoms(self, goal: Iterable[str | FNode]) -> list[str]:
        """Goal atoms as PDDL atoms of the written problem: a string is taken as it is (an
        atom of the PDDL problem, e.g. ``"(stored l0)"``); a UP expression may be a fluent
        expression over objects or a conjunction of them."""
        out: list[str] = []
        for item in goal:
            if isinstance(item, str):
                out.append(" ".join(item.lower().split()))
            elif isinstance(item, FNode):
                out += self._fnode_atoms(item)
            else:
                raise InputError(f"a public goal atom is a string or a UP fluent expression, "
                                 f"not {type(item).__name__}")
        return out

    def _fnode_atoms(self, node: FNode) -> list[str]:
        if node.is_and():
            return [a for arg in node.args for a in self._fnode_atoms(arg)]
        if node.is_fluent_exp() and all(a.is_object_exp() for a in node.args):
            name = self.writer.get_pddl_name
            return ["(" + " ".join([name(node.fluent()), *(name(a.object()) for a in node.args)])
                    + ")"]
        raise InputError(f"a public goal atom is a fluent over objects, not {node}")
