"""``explicable candidates DOMAIN PROBLEM (--k N | --quality Q) --out DATA``: K*'s top-k or
top-quality plans as dataset records, ready for ``score`` and ``select``."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

from explicable.commands.argtypes import whole_number
from explicable.errors import InputError
from explicable.fileio import refuse_input_as_output

_positive_int = whole_number(1, "must be at least 1")


def _number(low: float, what: str):
    def parse(text: str) -> float:
        try:
            x = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, not {text!r}") from None
        if not math.isfinite(x) or x < low or (low == 0 and x == 0):
            raise argparse.ArgumentTypeError(f"{what}, not {text}")
        return x
    return parse


def register(sub: argparse._SubParsersAction) -> None:
    from explicable.search.kstar import DEFAULT_MAX_PLANS, DEFAULT_TIME_LIMIT

    p = sub.add_parser("candidates", help="candidate plans from the K* planner (top-k, "
                                          "top-quality) as a dataset",
                       description="Run the K* planner on DOMAIN/PROBLEM and write its plans, "
                                   "cheapest first, as unlabelled dataset records (source "
                                   "'kstar') for 'explicable score' and 'explicable select'. "
                                   "The search stops at --time-limit and at --max-plans plans; "
                                   "either is reported when reached.")
    p.add_argument("domain", metavar="DOMAIN",
                   help="PDDL domain file, or a built-in domain (rover, blocks)")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file (the agent's goal)")
    how = p.add_mutually_exclusive_group(required=True)
    how.add_argument("--k", type=_positive_int, metavar="N", help="the N cheapest plans")
    how.add_argument("--quality", type=_number(1.0, "must be a number >= 1"), metavar="Q",
                     help="every plan of cost at most Q x the optimal cost (1 = every "
                          "optimal plan), up to --max-plans")
    p.add_argument("--unordered", action="store_true",
                   help="with --quality: one plan per set of actions (orderings of the same "
                        "actions count once)")
    p.add_argument("--public-goal", action="append", default=None, metavar="ATOM",
                   help="an atom of the goal the human knows (default: the problem's goal); "
                        "repeat for several")
    p.add_argument("--task", action="append", default=None, metavar="NAME",
                   help="a task name of the records' vocabulary; repeat for several (default: the "
                        "built-in domains' own; for a PDDL domain file one task a predicate of "
                        "the public goal, as 'explicable records' infers them)")
    p.add_argument("--time-limit", type=_number(0.0, "must be a positive number of seconds"),
                   default=DEFAULT_TIME_LIMIT, metavar="S",
                   help=f"K*'s search time limit in seconds (default {DEFAULT_TIME_LIMIT:g})")
    p.add_argument("--max-plans", type=_positive_int, default=DEFAULT_MAX_PLANS, metavar="M",
                   help=f"the most plans to write (default {DEFAULT_MAX_PLANS})")
    p.add_argument("--id-prefix", default=None, metavar="P",
                   help="record ids are P-000, P-001, … (default: the problem file's name)")
    p.add_argument("--out", required=True, metavar="DATA", help="the dataset to write (.jsonl)")
    p.add_argument("--json", action="store_true",
                   help='print one JSON object: {"plans", "optimal_cost", "max_cost", '
                        '"time_s", "time_limit_hit", "cap_hit", "complete", "out"}')
    p.set_defaults(func=run)


def _builtin_tasks(name: str) -> list[str]:
    if name == "rover":
        from explicable.domains.rover.scenario import TASKS

        return list(TASKS)
    from explicable.domains.blocks.scenario import TASK

    return [TASK]


def run(args: argparse.Namespace) -> int:
    from explicable.datasets.candidates import candidate_records
    from explicable.domains import BUILTIN
    from explicable.labels.pairs import valid_task_name
    from explicable.labels.records import write_dataset
    from explicable.model.ground import ground_texts, read_text
    from explicable.search.kstar import top_plans

    if args.unordered and args.quality is None:
        raise InputError("--unordered needs --quality Q (K*'s unordered planner is "
                         "top-quality only)")
    refuse_input_as_output(args.out, args.domain, args.problem)
    builtin = args.domain in BUILTIN and not Path(args.domain).exists()
    domain_file = BUILTIN[args.domain] if builtin else Path(args.domain)
    domain_text = read_text(domain_file, "domain")
    problem_text = read_text(args.problem, "problem")
    task = ground_texts(domain_text, problem_text, domain_name=str(domain_file),
                        problem_name=str(args.problem))
    tasks = list(args.task) if args.task else (_builtin_tasks(args.domain) if builtin else [])
    bad = [t for t in tasks if not valid_task_name(t) or t == "START"]
    if bad:
        raise InputError(f"--task: invalid task name {bad[0]!r} (letters, digits, '_', '.', "
                         "'-'; not START)")
    twice = sorted({t for t in tasks if tasks.count(t) > 1})
    if twice:  # the dataset format allows each task once
        raise InputError(f"--task: {twice[0]!r} is given twice")
    if args.public_goal:
        try:
            task.goal_from_atoms(args.public_goal)
        except InputError as exc:
            raise InputError(f"--public-goal: {exc.message}", args.problem) from None
        public = list(args.public_goal)
    else:
        public = task.fact_names(task.goal)
    goals = None
    if not tasks:   # one task a predicate of the public goal, as 'explicable records'
        from explicable.datasets.vocabulary import infer_tasks, task_goals

        specs = infer_tasks(public)
        tasks = [s.name for s in specs]
        goals = task_goals(specs, public)[0]
    result = top_plans(domain_text, problem_text, k=args.k, quality=args.quality,
                       unordered=args.unordered, time_limit=args.time_limit,
                       max_plans=args.max_plans, domain_name=str(domain_file),
                       problem_name=str(args.problem))
    out = Path(args.out)
    if builtin:
        domain = args.domain
    else:  # a path relative to the dataset's folder (the dataset format)
        folder = (out.parent if str(out.parent) else Path(".")).resolve()
        domain = Path(os.path.relpath(domain_file.resolve(), folder)).as_posix()
    prefix = args.id_prefix or Path(args.problem).stem
    records = candidate_records(result, domain=domain, problem_text=problem_text,
                                tasks=tasks, public_goal=public, id_prefix=prefix)
    if goals is not None:
        for r in records:
            r.extra["task_goals"] = goals
    write_dataset(out, records)
    if args.json:
        print(json.dumps({"plans": len(records), "optimal_cost": result.optimal_cost,
                          "max_cost": result.costs[-1], "time_s": round(result.time_s, 3),
                          "time_limit_hit": result.time_limit_hit, "cap_hit": result.cap_hit,
                          "complete": result.complete, "out": str(out)}))
    else:
        sys.stderr.write(f"candidates: {result.summary()}; wrote {out}\n")
    return 0
