"""``explicable plan DOMAIN PROBLEM``: plan with FF, FF-EXPD or an optimal planner."""

from __future__ import annotations

import argparse
import json
import sys

from explicable.errors import InputError, NoPlanError
from explicable.model.ground import ground_files, read_text
from explicable.model.plan_io import format_plan, write_plan

PLANNERS = ("ff", "ff-expd", "opt", "astar")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan for a PDDL problem",
                       description="Plan for DOMAIN/PROBLEM and print the plan (plan format).")
    p.add_argument("domain", metavar="DOMAIN")
    p.add_argument("problem", metavar="PROBLEM")
    p.add_argument("--planner", choices=PLANNERS, default="ff",
                   help="ff (default); ff-expd (needs --model); opt: Fast Downward A* with "
                        "an admissible heuristic; astar: in-process A* with h^max")
    p.add_argument("--model", help="labelling model file (for ff-expd)")
    p.add_argument("--weights", help="ff-expd combination weights: cost, private, theta, "
                   "beta (default 'cost=1,private=1.5,theta=1,beta=0'), e.g. 'theta=0,beta=1'")
    p.add_argument("--h-cost", choices=("split", "ff"), default="split",
                   help="ff-expd's cost-to-go: split (default; exact distance to the public "
                        "goal plus each private goal fact's exact extra, where the task is "
                        "small) or ff (FF's relaxed plan cost)")
    p.add_argument("--suffix", choices=("rollout", "relaxed"), default="rollout",
                   help="ff-expd's completion of the plan so far when labelling a node: "
                        "rollout (default; a real plan down the exact distances of --h-cost "
                        "split, where they exist) or relaxed (FF's relaxed plan, the "
                        "paper's)")
    p.add_argument("--no-lookahead", action="store_true",
                   help="ff-expd: score a node by its own rollout only, not also by its best "
                        "helpful child's (faster, less explicable plans)")
    p.add_argument("--policies", type=int, choices=(1, 2), default=1,
                   help="ff-expd: rollout policies per node, 1 (default) or 2 (also the "
                        "reverse tie-break; a node's completion is the better one: more "
                        "explicable plans with several hidden goals, slower)")
    p.add_argument("--fallback-lookahead", action="store_true",
                   help="ff-expd: keep the lookahead in the complete fallback search too "
                        "(E3's setting, with --policies 2)")
    p.add_argument("--public-goal", action="append", default=None, metavar="ATOM",
                   help="an atom of the goal the human knows (ff-expd; default: the "
                        "problem's goal); repeat for several")
    p.add_argument("--search", metavar="CONFIG", default=None,
                   help="Fast Downward search configuration for --planner opt (default "
                        "astar(lmcut()), or astar(blind()) with axioms; e.g. astar(ipdb()))")
    p.add_argument("--time-limit", type=float, default=None, metavar="S")
    p.add_argument("--node-limit", type=int, default=None, metavar="N")
    p.add_argument("--out", metavar="PLAN", help="write the plan here instead of stdout")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.time_limit is not None and args.time_limit <= 0:
        raise InputError("--time-limit must be positive")
    if args.node_limit is not None and args.node_limit <= 0:
        raise InputError("--node-limit must be positive")
    if args.planner == "ff-expd" and not args.model:
        raise InputError("--planner ff-expd needs --model MODEL")
    task = ground_files(args.domain, args.problem)
    extra: dict = {}
    if args.planner == "opt":
        from explicable.search import fast_downward

        res = fast_downward.solve(read_text(args.domain, "domain"),
                                  read_text(args.problem, "problem"),
                                  search=args.search, time_limit=args.time_limit)
        if res.plan is None and res.solvable is None and res.exit_code not in (12, 22, 23):
            raise InputError(f"Fast Downward failed (exit code {res.exit_code}); check "
                             "--search")
        plan = res.plan
        cost, expanded, time_s = res.cost, res.expanded, res.time_s
        solvable = res.solvable
    else:
        if args.planner == "ff":
            from explicable.search import ff

            result = ff.solve(task, time_limit=args.time_limit, node_limit=args.node_limit)
        elif args.planner == "astar":
            from explicable.search import astar

            result = astar.solve(task, time_limit=args.time_limit, node_limit=args.node_limit)
        else:
            from explicable.synthesis import ff_expd

            result = ff_expd.solve_files(task, args.domain, args.problem, args.model,
                                         weights=args.weights, public_goal=args.public_goal,
                                         time_limit=args.time_limit,
                                         node_limit=args.node_limit, h_cost=args.h_cost,
                                         suffix=args.suffix,
                                         lookahead=not args.no_lookahead,
                                         policies=args.policies,
                                         fallback_lookahead=args.fallback_lookahead)
        if args.planner == "ff-expd":
            extra = {"h_cost": result.info["h_cost"], "suffix": result.info["suffix"],
                     "lookahead": result.info["lookahead"],
                     "policies": result.info["policies"],
                     "fallback_lookahead": result.info["fallback_lookahead"],
                     "weights": result.info["weights"]}
        plan = result.names if result.plan is not None else None
        cost, expanded, time_s, solvable = result.cost, result.expanded, result.time_s, \
            result.solvable
    if plan is None:
        why = "the task is unsolvable" if solvable is False else "a time or node limit was reached"
        raise NoPlanError(f"{args.problem}: no plan found: {why}")
    if args.out:
        write_plan(args.out, plan, cost, unit=not task.uses_costs)
    if args.json:
        print(json.dumps({"planner": args.planner, "plan": plan, "length": len(plan),
                          "cost": cost, "expanded": expanded, "time_s": round(time_s, 6),
                          **extra}))
    elif not args.out:
        sys.stdout.write(format_plan(plan, cost, unit=not task.uses_costs))
    return 0
