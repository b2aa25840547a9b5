"""``explicable validate DOMAIN PROBLEM PLAN``: check a plan, name the first failing step."""

from __future__ import annotations

import argparse
import json

from explicable.model.ground import ground_files
from explicable.model.plan_io import read_plan
from explicable.model.simulate import validate
from explicable.wording import plural


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("validate", help="check a plan against a PDDL problem",
                       description="Apply PLAN to PROBLEM; exit 0 when valid, 1 when not.")
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("plan", metavar="PLAN",
                   help="plan file: one action a line, as explicable plan writes it")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    task = ground_files(args.domain, args.problem)
    steps = read_plan(args.plan)
    result = validate(task, [name for _, name in steps])
    if args.json:
        print(json.dumps({"valid": result.valid, "cost": result.cost,
                          "failed_step": result.failed_step, "reason": result.reason}))
    elif result.valid:
        print(f"plan valid: {plural(len(steps), 'step')}, cost {result.cost}")
    else:
        where = args.plan
        if result.failed_step is not None:
            line = steps[result.failed_step - 1][0]
            print(f"plan invalid: {where}:{line}: step {result.failed_step}: {result.reason}")
        else:
            print(f"plan invalid: {where}: {result.reason}")
    return 0 if result.valid else 1
