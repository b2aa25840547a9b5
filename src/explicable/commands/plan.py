"""``explicable plan DOMAIN PROBLEM``: plan with FF, FF-EXPD or an optimal planner."""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

from explicable.errors import InputError, NoPlanError
from explicable.explain import balanced  # noqa: F401  (registers --planner balanced)
from explicable.fileio import refuse_input_as_output
from explicable.model.ground import ground_files, read_text
from explicable.model.plan_io import format_plan, write_plan
from explicable.synthesis.planners import (
    PLANNERS,
    BalanceSettings,
    OptReport,
    PlanOptions,
    PlanRequest,
    get,
)
from explicable.synthesis.settings import PRESETS, ExpdSettings, preset


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan for a PDDL problem",
                       description="Plan for DOMAIN/PROBLEM and print the plan (plan format).")
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("--planner", choices=list(PLANNERS), default="ff",
                   help="; ".join(f"{p.name}: {p.help}" for p in PLANNERS.values()))
    p.add_argument("--model", help="labelling model file (for ff-expd)")
    p.add_argument("--weights", help="ff-expd combination weights: cost, private, theta, "
                   "beta (default 'cost=1,private=1.5,theta=1,beta=0'), e.g. 'theta=0,beta=1'")
    p.add_argument("--h-cost", choices=("split", "ff"), default=None,
                   help="ff-expd's cost-to-go: split (default; exact distance to the public "
                        "goal plus each private goal fact's exact extra, where the task is "
                        "small) or ff (FF's relaxed plan cost)")
    p.add_argument("--suffix", choices=("rollout", "relaxed"), default=None,
                   help="ff-expd's completion of the plan so far when labelling a node: "
                        "rollout (default; a real plan down the exact distances of --h-cost "
                        "split, where they exist) or relaxed (FF's relaxed plan, the "
                        "paper's)")
    p.add_argument("--no-lookahead", action="store_true",
                   help="ff-expd: score a node by its own rollout only, not also by its best "
                        "helpful child's (faster, less explicable plans)")
    p.add_argument("--policies", type=int, choices=(1, 2), default=None,
                   help="ff-expd: rollout policies per node, 1 (default) or 2 (also the "
                        "reverse tie-break; a node's completion is the better one: more "
                        "explicable plans with several hidden goals, slower). E3's setting "
                        "is --weights theta=4,beta=0 --policies 2 --detours --improve "
                        "--optimal")
    p.add_argument("--fallback-lookahead", action="store_true",
                   help="ff-expd: keep the lookahead in the complete fallback search too "
                        "(slower; not part of E3's setting)")
    p.add_argument("--detours", action="store_true",
                   help="ff-expd: one more search in which every applicable action is a "
                        "candidate step; the plan of highest predicted theta (beta for "
                        "beta-only weights) within 1.25x the first plan's cost is kept "
                        "(E3's setting; about 3x the search time)")
    p.add_argument("--improve", action="store_true",
                   help="ff-expd: then improve the plan by one-step deviations completed "
                        "by rollouts while its predicted theta rises, within 1.25x the "
                        "first plan's cost (E3's setting; needs the rollout completion; "
                        "within --time-limit)")
    p.add_argument("--beam", action="store_true",
                   help="ff-expd: a beam search over plan prefixes scored by the predicted "
                        "theta of prefix + rollout adds its plan to the final choice, "
                        "improved like the others with --improve (not part of E3's "
                        "setting: about 40%% more search time for little gain; needs the "
                        "rollout completion; within --time-limit)")
    p.add_argument("--optimal", action="store_true",
                   help="ff-expd: the plan of highest predicted theta among those at most "
                        "2 costlier than optimal (the first 50 of each cost, from an A* "
                        "over the exact distance tables) joins the final choice, improved "
                        "like the others with --improve (E3's setting; needs the rollout "
                        "completion; within --time-limit)")
    p.add_argument("--public-goal", action="append", default=None, metavar="ATOM",
                   help="an atom of the goal the human knows (ff-expd; default: the "
                        "problem's goal); repeat for several")
    p.add_argument("--search", metavar="CONFIG", default=None,
                   help="Fast Downward search configuration for --planner opt (default "
                        "astar(lmcut()), or astar(blind()) with axioms; e.g. astar(ipdb()))")
    p.add_argument("--objective", choices=("explicable", "obfuscate"), default=None,
                   help="ff-expd: explicable plans (default) or obfuscate: minimize the "
                        "predicted theta/beta (the adversarial use; negative theta/beta "
                        "weights do the same), plans still reach the whole goal")
    p.add_argument("--length-bound", type=float, default=None, metavar="X",
                   help="obfuscate: plans at most X times FF's plan length (default 1.5)")
    p.add_argument("--preset", choices=list(PRESETS), default=None,
                   help="ff-expd: named settings the other flags add to: "
                        "single (--weights theta=4), e3 (E3's: --weights theta=4 "
                        "--policies 2 --detours --improve --optimal), e4 (E4's: "
                        "--weights theta=0,beta=2), default")
    p.add_argument("--cost-bound", type=float, default=None, metavar="X",
                   help="ff-expd: never a plan costlier than X times FF's plan (default "
                        "1.5); FF's plan instead")
    p.add_argument("--no-guards", action="store_true",
                   help="ff-expd: return the search's plan as it is: no loop or removable-"
                        "action cut, no cost bound, no fallback to FF's plan when the "
                        "model is unsure or predicts FF's plan more explicable")
    p.add_argument("--human-domain", metavar="HUMAN.pddl",
                   help="balanced: the human's view of the domain (for the explanation)")
    p.add_argument("--human-problem", metavar="HP.pddl",
                   help="balanced: the human's view of the problem (default: PROBLEM)")
    p.add_argument("--explanation-cost", type=float, default=None, metavar="C",
                   help="balanced: the cost of telling the human one fact (an edit of their "
                        "model), in the unit of action costs")
    p.add_argument("--time-limit", type=float, default=None, metavar="S",
                   help="stop the search after S seconds (default: no limit, opt 300 s); "
                        "no plan found by then ends with exit code 1")
    p.add_argument("--node-limit", type=int, default=None, metavar="N",
                   help="stop the search after N expanded nodes (default: no limit; the "
                        "in-process planners ff, ff-expd and astar)")
    p.add_argument("--out", metavar="PLAN", help="write the plan here instead of stdout")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.time_limit is not None and not 0 < args.time_limit < math.inf:  # NaN too
        raise InputError(f"--time-limit must be a positive number of seconds, not "
                         f"{args.time_limit:g}")
    if args.node_limit is not None and args.node_limit <= 0:
        raise InputError("--node-limit must be positive")
    planner = get(args.planner)
    if planner.needs_model and not args.model:
        raise InputError(f"--planner {planner.name} needs --model MODEL")
    refuse_input_as_output(args.out, args.domain, args.problem, args.model, args.human_domain,
                           args.human_problem)
    # the command's parsing, the grounding and the model's loading count in --time-limit
    started = getattr(args, "started", None) or time.perf_counter()
    task = ground_files(args.domain, args.problem)
    res = planner.solve(PlanRequest(task, read_text(args.domain, "domain"),
                                    read_text(args.problem, "problem"),
                                    args.time_limit, args.node_limit, options(args),
                                    started=started))
    report = res.report
    for text in () if report is None else report.warnings:
        print(f"warning: {text}", file=sys.stderr)
    plan = res.plan
    if plan is None:
        why = ("the task is unsolvable" if res.solvable is False
               else f"stopped at {report.stopped}"
               if isinstance(report, OptReport) and report.stopped
               else "a time or node limit was reached")
        raise NoPlanError(f"{args.problem}: no plan found: {why}")
    if args.out:
        write_plan(args.out, plan, res.cost, unit=not task.uses_costs)
    if args.json:
        print(json.dumps({"planner": args.planner, "plan": plan, "length": len(plan),
                          **res.to_json()}))
    elif not args.out:
        sys.stdout.write(format_plan(plan, res.cost, unit=not task.uses_costs))
        for text in () if report is None else report.comments():
            sys.stdout.write(f"; {text}\n")
    return 0


def options(args: argparse.Namespace) -> PlanOptions:
    """The planners' settings from the command line: ``--preset``'s FF-EXPD settings (or
    the defaults), each flag given on top of them."""
    base = preset(args.preset) if args.preset else ExpdSettings()
    given = {
        "weights": args.weights, "public_goal": args.public_goal, "h_cost": args.h_cost,
        "suffix": args.suffix, "lookahead": False if args.no_lookahead else None,
        "policies": args.policies, "fallback_lookahead": args.fallback_lookahead or None,
        "detours": args.detours or None, "improve": args.improve or None,
        "beam": args.beam or None, "optimal": args.optimal or None,
        "objective": args.objective, "length_bound": args.length_bound,
        "cost_bound": args.cost_bound, "guards": False if args.no_guards else None}
    expd = base.with_(**{k: v for k, v in given.items() if v is not None})
    return PlanOptions(model=args.model, expd=expd, search=args.search,
                       balance=BalanceSettings(args.human_domain, args.human_problem,
                                               args.explanation_cost))

