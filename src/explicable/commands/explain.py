"""``explicable explain DOMAIN PROBLEM PLAN --human-domain HUMAN``: why the plan is right, as
the fewest facts about the agent's model the human must be told (model reconciliation)."""

from __future__ import annotations

import argparse
import json
import math
import sys

from explicable.errors import InputError
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer
from explicable.model.ground import read_text
from explicable.model.plan_io import read_plan
from explicable.wording import plural

KINDS = {"mce": "minimally complete", "minimal": "minimal (no edit can be dropped)",
         "mme": "minimally monotone"}


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("explain", help="explain a plan by the differences between the "
                       "agent's model and the human's",
                       description="List the differences between the agent's model (DOMAIN, "
                       "PROBLEM) and the human's (--human-domain, --human-problem, "
                       "--public-goal) and the fewest of them after which PLAN is optimal "
                       "in the human's updated model (verified with Fast Downward), and per "
                       "action the human cannot explain, the edits that make it explicable.")
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file (the agent's)")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("plan", metavar="PLAN",
                   help="plan file to explain (optimal in the agent's model)")
    p.add_argument("--human-domain", required=True, metavar="HUMAN.pddl",
                   help="the human's view of the domain (same types and predicates)")
    p.add_argument("--human-problem", metavar="HP.pddl",
                   help="the human's view of the problem (default: PROBLEM)")
    p.add_argument("--public-goal", action="append", default=None, metavar="ATOM",
                   help="an atom of the goal the human knows (default: the human problem's "
                        "goal); repeat for several")
    group = p.add_mutually_exclusive_group()
    group.add_argument("--minimal", action="store_true",
                       help="a minimal explanation (no edit can be dropped), found greedily: "
                            "cheap with many differences, not always the fewest edits")
    group.add_argument("--monotone", action="store_true",
                       help="the minimally monotone explanation: the plan stays optimal "
                            "whatever else the human is told (few differences only)")
    p.add_argument("--no-actions", action="store_true",
                   help="skip the per-action explanations")
    p.add_argument("--search", metavar="CONFIG", default=None,
                   help="Fast Downward's optimal search for the checks (default "
                        "astar(lmcut()), or astar(blind()) with axioms; e.g. "
                        "'astar(ipdb(max_time=1))')")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="stop the search after S seconds (the per-action explanations "
                        "after 30 s at most)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.time_limit is not None and not 0 < args.time_limit < math.inf:  # NaN too
        raise InputError(f"--time-limit must be a positive number of seconds, not "
                         f"{args.time_limit:g}")
    explanation = explain_files(args.domain, args.problem, args.plan, args.human_domain,
                                args.human_problem, args.public_goal,
                                kind="minimal" if args.minimal else
                                "mme" if args.monotone else "mce",
                                per_action=not args.no_actions, time_limit=args.time_limit,
                                search=args.search)
    if args.json:
        print(json.dumps(explanation.to_json()))
        return 0
    sys.stdout.write(format_explanation(explanation))
    return 0


def explain_files(domain: str, problem: str, plan: str, human_domain: str,
                  human_problem: str | None = None, public_goal: list[str] | None = None,
                  kind: str = "mce", per_action: bool = True,
                  time_limit: float | None = None, search: str | None = None):
    """Read the files and explain the plan (:meth:`Explainer.explain`)."""
    models = ModelPair(read_text(domain, "domain"), read_text(problem, "problem"),
                       read_text(human_domain, "human domain"),
                       None if human_problem is None else read_text(human_problem,
                                                                    "human problem"),
                       public_goal, domain_name=domain, problem_name=problem,
                       human_domain_name=human_domain, human_problem_name=human_problem)
    actions = [a for _, a in read_plan(plan)]
    return Explainer(models, actions, time_limit, plan_name=plan,
                     search=search).explain(kind, per_action)


def format_explanation(x) -> str:
    """The explanation as text for the terminal."""
    lines = [f"the plan costs {x.plan_cost} in the agent's model; the human's own model "
             + (f"expects {x.human_optimal_cost}" if x.human_optimal_cost is not None
                else "has no plan")]
    lines.append(f"model differences: {len(x.differences)} ({len(x.relevant)} relevant to "
                 "the goal)")
    for e in x.differences:
        lines.append(f"  {e.text()}")
    v = x.verified
    lines.append(f"explanation, {KINDS[x.kind]}: {plural(len(x.edits), 'edit')}; verified with Fast "
                 f"Downward: the plan is optimal (cost {v.optimal_cost}) in the updated model")
    for e in x.edits:
        lines.append(f"  {e.text()}")
    if not x.edits:
        lines.append("  (none: the plan is already optimal in the human's model)")
    if x.actions:
        lines.append("actions the human cannot explain, and what makes each explicable:")
        for a in x.actions:
            what = "(not finished: the time limit)" if a.get("stopped") else \
                "no set of edits" if a["edits"] is None else \
                "; ".join(e["text"] for e in a["edits"])
            lines.append(f"  step {a['step']} {a['action']}: {what}")
    if not x.actions_done:
        lines.append("(the per-action explanations stopped at the time limit)")
    lines.append(f"({x.checked} edit sets checked in {x.time_s:.2f} s)")
    return "\n".join(lines) + "\n"
