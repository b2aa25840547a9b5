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
import time
from dataclasses import dataclass, replace
from typing import Any

from explicable.errors import InputError
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer
from explicable.model.ground import read_text
from explicable.synthesis.planners import PLANNERS, Planner, PlanOutcome, PlanRequest, register
from explicable.synthesis.settings import ExpdReport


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


@dataclass(frozen=True)
class BalanceReport:
    """The balanced planner's report: its :class:`Choice`, both candidates (plans and
    costs), the optimal plan's explanation (``optimal_explanation``; ``explanation``: the
    edits to tell, empty when the explicable plan is chosen) and FF-EXPD's own report."""

    choice: Choice
    explicable_plan: list[str] | None
    explicable_cost: float | None
    optimal_plan: list[str] | None
    optimal_cost: float | None
    optimal_explanation: tuple[str, ...]
    expd: ExpdReport | None = None

    @property
    def explanation(self) -> tuple[str, ...]:
        """The edits to tell the human (none when the explicable plan is chosen)."""
        return self.optimal_explanation if self.choice.chosen == "explain" else ()

    @property
    def warnings(self) -> tuple[str, ...]:
        return () if self.expd is None else self.expd.warnings

    def comments(self) -> list[str]:
        """The choice and its reason, then the edits to tell."""
        return [f"{self.choice.chosen}: {self.choice.reason}",
                *(f"  {text}" for text in self.explanation)]

    def to_json(self) -> dict[str, Any]:
        return {
            "choice": self.choice.chosen, "reason": self.choice.reason,
            "explanation_cost": self.choice.explanation_cost, "scores": self.choice.scores,
            "explicable_plan": self.explicable_plan, "explicable_cost": self.explicable_cost,
            "optimal_plan": self.optimal_plan, "optimal_cost": self.optimal_cost,
            "explanation": list(self.explanation),
            "optimal_explanation": list(self.optimal_explanation),
            "expd": None if self.expd is None else self.expd.to_json()}


#: the share of the balanced planner's time limit FF-EXPD gets (the optimal planner and
#: the explanation share the rest)
EXPD_SHARE = 0.4


def _balanced(req: PlanRequest) -> PlanOutcome:
    b = req.options.balance
    human = b.human_domain
    if not human:
        raise InputError("--planner balanced needs --human-domain HUMAN.pddl")
    c = b.explanation_cost
    if c is None:
        raise InputError("--planner balanced needs --explanation-cost C")
    start = time.perf_counter()
    limit = req.time_limit
    expd = PLANNERS["ff-expd"].solve(
        replace(req, time_limit=None if limit is None else EXPD_SHARE * limit))
    left = None if limit is None else max(0.1, limit - (time.perf_counter() - start))
    opt = PLANNERS["opt"].solve(replace(req, time_limit=None if left is None else left / 2))
    if opt.plan is None:
        return opt
    hp = b.human_problem
    models = ModelPair(req.domain_text, req.problem_text, read_text(human, "human domain"),
                       None if hp is None else read_text(hp, "human problem"),
                       req.options.expd.public_goal, human_domain_name=human,
                       human_problem_name=hp)
    left = None if limit is None else max(0.1, limit - (time.perf_counter() - start))
    explanation = Explainer(models, opt.plan, left,
                            search=req.options.search).explain(per_action=False)
    if expd.plan is None:   # FF-EXPD found nothing within the limits: explain
        choice = Choice("explain", float("inf"), opt.cost or 0, len(explanation.edits),
                        float(c), "FF-EXPD found no plan within the limits")
    else:
        choice = choose(expd.cost or 0, opt.cost or 0, len(explanation.edits), float(c))
    picked = expd if choice.chosen == "explicable" else opt
    expd_report = expd.report if isinstance(expd.report, ExpdReport) else None
    report = BalanceReport(choice, expd.plan, expd.cost, opt.plan, opt.cost,
                           tuple(e.text() for e in explanation.edits), expd_report)
    return PlanOutcome(picked.plan, picked.cost, (expd.expanded or 0) + (opt.expanded or 0),
                       expd.time_s + opt.time_s + explanation.time_s, picked.solvable,
                       report=report)


PLANNER: Planner = register(Planner(
    "balanced", "the explicable plan (FF-EXPD) or the optimal plan plus its explanation, "
    "whichever scores less by cost + C x explanation size (needs --model, --human-domain, "
    "--explanation-cost)", _balanced, needs_model=True))
