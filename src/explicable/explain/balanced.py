"""The balanced planner: act explicably or explain (after Sreedharan et al., "Balancing
explicability and explanation in human-aware planning", IJCAI 2019).

Two candidates: the explicable plan (FF-EXPD, which the human understands without being
told anything) and the optimal plan (Fast Downward) together with its minimally complete
explanation (:mod:`explicable.explain.reconcile`). Each is scored by

    score = plan cost (agent's model) + C × explanation size (edits)

with ``C`` the cost of telling the human one fact (``--explanation-cost``); the explicable
plan's explanation is empty. The lower score wins; on a tie the explicable plan does (no
need to talk). When FF-EXPD's plan is itself optimal, it is chosen outright.

``planner("balanced")`` is registered with ``explicable plan --planner``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from explicable.errors import InputError
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer
from explicable.model.ground import read_text
from explicable.synthesis.planners import PLANNERS, Planner, PlanOutcome, PlanRequest, register


@dataclass(frozen=True)
class Choice:
    """The balanced planner's decision: ``chosen`` is ``"explicable"`` or ``"explain"``."""

    chosen: str
    explicable_cost: float
    optimal_cost: float
    explanation_size: int
    explanation_cost: float
    reason: str

    @property
    def scores(self) -> dict[str, float]:
        return {"explicable": self.explicable_cost,
                "explain": self.optimal_cost + self.explanation_cost * self.explanation_size}


def choose(explicable_cost: float, optimal_cost: float, explanation_size: int,
           explanation_cost: float) -> Choice:
    """Compare ``explicable_cost`` with ``optimal_cost + C × explanation_size``."""
    if not math.isfinite(explanation_cost) or explanation_cost < 0:
        raise InputError("--explanation-cost must be a number >= 0")
    told = optimal_cost + explanation_cost * explanation_size
    if explicable_cost <= optimal_cost:
        return Choice("explicable", explicable_cost, optimal_cost, explanation_size,
                      explanation_cost, f"the explicable plan is optimal too (cost "
                      f"{explicable_cost:g}): nothing to explain")
    c = f"{explanation_cost:g}"
    if explicable_cost <= told:
        return Choice("explicable", explicable_cost, optimal_cost, explanation_size,
                      explanation_cost, f"the explicable plan costs {explicable_cost:g}; the "
                      f"optimal plan costs {optimal_cost:g} plus {c} x {explanation_size} "
                      f"edit(s) of explanation = {told:g}, not less")
    return Choice("explain", explicable_cost, optimal_cost, explanation_size, explanation_cost,
                  f"the optimal plan costs {optimal_cost:g} plus {c} x {explanation_size} "
                  f"edit(s) of explanation = {told:g}, less than the explicable plan's "
                  f"{explicable_cost:g}")


def _balanced(req: PlanRequest) -> PlanOutcome:
    o = req.options
    human = o.get("human_domain")
    if not human:
        raise InputError("--planner balanced needs --human-domain HUMAN.pddl")
    c = o.get("explanation_cost")
    if c is None:
        raise InputError("--planner balanced needs --explanation-cost C")
    expd = PLANNERS["ff-expd"].solve(req)
    opt = PLANNERS["opt"].solve(req)
    if opt.plan is None:
        return opt
    hp = o.get("human_problem")
    models = ModelPair(req.domain_text, req.problem_text, read_text(human, "human domain"),
                       None if hp is None else read_text(hp, "human problem"),
                       o.get("public_goal"), human_domain_name=human, human_problem_name=hp)
    explanation = Explainer(models, opt.plan, req.time_limit,
                            search=o.get("search")).explain(per_action=False)
    if expd.plan is None:   # FF-EXPD found nothing within the limits: explain
        choice = Choice("explain", float("inf"), opt.cost or 0, len(explanation.edits),
                        float(c), "FF-EXPD found no plan within the limits")
    else:
        choice = choose(expd.cost or 0, opt.cost or 0, len(explanation.edits), float(c))
    picked = expd if choice.chosen == "explicable" else opt
    info: dict[str, Any] = {
        "choice": choice.chosen, "reason": choice.reason, "explanation_cost": float(c),
        "scores": choice.scores, "explicable_plan": expd.plan, "explicable_cost": expd.cost,
        "optimal_plan": opt.plan, "optimal_cost": opt.cost,
        "explanation": [e.text() for e in explanation.edits] if choice.chosen == "explain"
        else [], "optimal_explanation": [e.text() for e in explanation.edits]}
    return PlanOutcome(picked.plan, picked.cost, (expd.expanded or 0) + (opt.expanded or 0),
                       expd.time_s + opt.time_s + explanation.time_s, picked.solvable, info)


PLANNER: Planner = register(Planner(
    "balanced", "the explicable plan (FF-EXPD) or the optimal plan plus its explanation, "
    "whichever scores less by cost + C x explanation size (needs --model, --human-domain, "
    "--explanation-cost)", _balanced, needs_model=True))
