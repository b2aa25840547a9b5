"""``explicable records DOMAIN PROBLEM PLAN... --out DATA``: plan files (any planner's,
``sas_plan`` included) as dataset records, with the public goal and the task vocabulary."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from explicable.errors import InputError
from explicable.fileio import refuse_input_as_output


def add_goal_arguments(p: argparse.ArgumentParser) -> None:
    """The options naming the public goal and the tasks (shared with ``judge``)."""
    p.add_argument("--public-goal", action="append", default=[], metavar="ATOM",
                   help="an atom of the goal the human knows, or a pattern of them, "
                        "'(at package* *)'; repeat for several (default, with no --public-*: "
                        "the whole goal)")
    p.add_argument("--public-predicate", action="append", default=[], metavar="PRED",
                   help="every goal atom of this predicate is public (e.g. "
                        "communicated_soil_data); repeat for several")
    p.add_argument("--public-goals", action="append", default=[], metavar="FILE",
                   help="a file of public atoms, '(pred arg ...)' anywhere (a list, or a "
                        "goal copied from a problem)")
    p.add_argument("--task", action="append", default=[], metavar="[PART=]TASK",
                   help="a task and the part of the public goal it names: TASK (all of "
                        "it), PREDICATE=TASK, '(atom) (atom)=TASK', or atom patterns with * "
                        "and ? in arguments, '(at package* *)=DELIVER', which name the "
                        "matching atoms of every problem. Default: one task a predicate of "
                        "the public goal (communicated_soil_data -> COMMUNICATED_SOIL_DATA)")
    p.add_argument("--tasks", action="append", default=[], metavar="SPEC,SPEC",
                   help="several --task values separated by commas")


def add_human_arguments(p: argparse.ArgumentParser) -> None:
    """The options of the model-based human (shared by ``label model`` and ``judge``)."""
    p.add_argument("--human", choices=("exact", "bounded"), default="exact",
                   help="exact: optimal distances in the human's model (default); bounded: "
                        "a different observer who judges progress by the length of FF's "
                        "relaxed plan (h^FF) there")
    p.add_argument("--max-states", type=int, default=50_000, metavar="N",
                   help="largest exact table per goal part before Fast Downward answers "
                        "state by state (default 50000)")
    p.add_argument("--fd-time-limit", type=float, default=300.0, metavar="S",
                   help="seconds for each Fast Downward call (default 300); past it the "
                        "command stops with an error rather than guess a distance")
    p.add_argument("--fallback", choices=("none", "bounded"), default="none",
                   help="where an exact distance is out of reach (--fd-time-limit): stop "
                        "with an error naming the state (none, the default), or label that "
                        "plan with the bounded human instead, with a warning (bounded)")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("records", help="plan files as dataset records (for label model, "
                                       "score, select, judge)",
                       description="Read each PLAN (one ground action a line, ';' comments: "
                                   "Fast Downward's sas_plan files, K*'s, FF's, explicable "
                                   "plan's), check it in DOMAIN/PROBLEM and write one "
                                   "unlabelled record per plan, with the public goal and the "
                                   "task vocabulary (each task's part of the goal as the "
                                   "record's 'task_goals', which 'label model' reads).")
    p.add_argument("domain", metavar="DOMAIN", help="PDDL domain file")
    p.add_argument("problem", metavar="PROBLEM", help="PDDL problem file")
    p.add_argument("plans", nargs="+", metavar="PLAN", help="plan files")
    add_goal_arguments(p)
    p.add_argument("--id-prefix", default=None, metavar="P",
                   help="record ids P-000, P-001, … (default: the plan files' names)")
    p.add_argument("--append", action="store_true",
                   help="add the records to DATA's (for several problems, one call each)")
    p.add_argument("--out", required=True, metavar="DATA", help="the dataset to write")
    p.set_defaults(func=run)


def make_records(domain: str, problem: str, plans: list[str], args: argparse.Namespace,
                 out: str | Path) -> tuple[list[Any], list[str]]:
    """The records of ``plans`` (checked in the agent's model) and the public atoms no
    task names; the options of :func:`add_goal_arguments` in ``args``."""
    from explicable.datasets.labeller import parse_tasks
    from explicable.datasets.vocabulary import (
        infer_tasks,
        plan_records,
        public_goal,
        record_domain,
        task_goals,
    )
    from explicable.model.ground import ground_texts, read_text
    from explicable.model.simulate import validate

    domain_text = read_text(domain, "domain")
    problem_text = read_text(problem, "problem")
    task = ground_texts(domain_text, problem_text, domain_name=domain, problem_name=problem)
    public = public_goal(task, args.public_goal, args.public_predicate, args.public_goals,
                         where=problem)
    specs = parse_tasks([*args.task, *args.tasks]) or infer_tasks(public)
    goals, uncovered = task_goals(specs, public)
    records = plan_records(plans, domain=record_domain(domain, out), problem_text=problem_text,
                           tasks=[s.name for s in specs], public=public, goals=goals,
                           id_prefix=args.id_prefix)
    for path, r in zip(plans, records, strict=True):
        v = validate(task, r.plan)
        if not v.valid:
            step = f"step {v.failed_step}: " if v.failed_step else ""
            raise InputError(f"{step}{v.reason} (in {domain} and {problem})", path)
    return records, uncovered


def warn_uncovered(uncovered: list[str], problem: str) -> None:
    """One warning line for public atoms no task names."""
    if uncovered:
        sys.stderr.write(f"warning: {problem}: no task names the public atom(s) "
                         f"{' '.join(uncovered)}: they count for whether an action is "
                         "explicable, but no action is labelled with a task for them "
                         "(add a --task)\n")


def run(args: argparse.Namespace) -> int:
    from explicable.labels.records import read_dataset, write_dataset

    refuse_input_as_output(args.out, args.domain, args.problem, *args.plans)
    records, uncovered = make_records(args.domain, args.problem, args.plans, args, args.out)
    warn_uncovered(uncovered, args.problem)
    before = read_dataset(args.out) if args.append and Path(args.out).exists() else []
    ids = {r.id for r in before}
    clash = [r.id for r in records if r.id in ids]
    if clash:
        raise InputError(f"record id {clash[0]!r} is in the dataset already (give "
                         "--id-prefix)", args.out)
    write_dataset(args.out, before + records)
    tasks = ", ".join(records[0].tasks)
    sys.stderr.write(f"records: {len(records)} plan(s), public goal of "
                     f"{len(records[0].public_goal)} atom(s), tasks {tasks}; wrote "
                     f"{args.out}\n")
    return 0
