"""From plan files to dataset records: the public goal, the task vocabulary and the records.

A user with a PDDL domain and plans from any planner (``sas_plan`` files included) needs
records (:class:`~explicable.labels.records.Record`) to label, train on and score. This
module makes them:

* :func:`public_goal`: the atoms of the problem's goal the human knows, given as atoms, by
  predicate (every goal atom of ``communicated_soil_data``) or in a file; the whole goal by
  default;
* :func:`infer_tasks`: a task vocabulary when none is given, one task a predicate of the
  public goal (``communicated_soil_data`` -> ``COMMUNICATED_SOIL_DATA``);
* :func:`task_goals`: what each task names, as a record's ``task_goals`` (read by ``label
  model``), and the public atoms no task names;
* :func:`plan_records`: one record a plan file.
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from explicable.datasets.labeller import TaskSpec
from explicable.errors import InputError
from explicable.labels.pairs import START, valid_task_name
from explicable.labels.records import Record
from explicable.model.ground import read_text
from explicable.model.plan_io import read_plan
from explicable.model.task import Task, normalize_atom

#: the ``source`` of records made from plan files
SOURCE = "plan-file"


def _predicate(atom: str) -> str:
    return atom[1:].split(" ", 1)[0].rstrip(")")


def read_atoms(path: str | Path) -> list[str]:
    """The atoms of a file: ``(pred arg ...)`` anywhere, ``;`` comments ignored (a plain
    list, or a PDDL ``(:goal (and ...))`` copied from a problem)."""
    text = read_text(path, "public goal")
    text = "\n".join(line.split(";", 1)[0] for line in text.splitlines())
    atoms = [normalize_atom(a) for a in re.findall(r"\([^()]*\)", text)]
    atoms = [a for a in atoms if a not in ("(and)",) and _predicate(a) not in ("and", "")]
    if not atoms:
        raise InputError("no atom like (at truck1 s0) in the file", path)
    return atoms


def public_goal(task: Task, atoms: Sequence[str] = (), predicates: Sequence[str] = (),
                files: Sequence[str | Path] = (), where: str | Path | None = None
                ) -> list[str]:
    """The public goal: the given ``atoms`` (or atom patterns, ``(at package* *)``: ``*``
    any text and ``?`` one character of an argument), the goal atoms of each of
    ``predicates`` and the atoms of ``files``, in the goal's order; the whole goal when none is given.
    :class:`InputError` (naming ``where``, the problem) for an atom that is not in the
    goal, or a predicate no goal atom has."""
    goal = task.fact_names(task.goal)
    if not (atoms or predicates or files):
        return goal
    wanted: set[str] = set()
    for f in files:
        for a in read_atoms(f):
            if a not in goal:
                raise InputError(f"{a} (in {f}) is not an atom of the problem's goal",
                                 where)
            wanted.add(a)
    for a in atoms:
        a = normalize_atom(a)
        if "*" in a or "?" in a:   # a pattern: the goal atoms it matches
            got = {g for g in goal if TaskSpec("PATTERN", (a,)).matches(g)}
            if not got:
                raise InputError(f"--public-goal {a}: no atom of the problem's goal matches",
                                 where)
            wanted |= got
            continue
        if a not in goal:
            raise InputError(f"--public-goal {a} is not an atom of the problem's goal",
                             where)
        wanted.add(a)
    for p in predicates:
        got = {a for a in goal if _predicate(a) == p.lower()}
        if not got:
            have = ", ".join(sorted({_predicate(a) for a in goal})) or "none"
            raise InputError(f"--public-predicate {p}: no atom of the goal has it (the "
                             f"goal's predicates: {have})", where)
        wanted |= got
    return [a for a in goal if a in wanted]


def task_name(predicate: str) -> str:
    """The task a goal predicate names: upper case, other characters as ``_``."""
    name = re.sub(r"[^A-Za-z0-9_.\-]", "_", predicate).upper()
    return name if valid_task_name(name) and name != START else f"T_{name}"


def infer_tasks(public: Sequence[str]) -> list[TaskSpec]:
    """One task a predicate of the public goal, in the order of their first atoms."""
    out: list[TaskSpec] = []
    for a in public:
        p = _predicate(a)
        if all(s.selector != p for s in out):
            out.append(TaskSpec(task_name(p), p))
    return out


def task_goals(specs: Sequence[TaskSpec], public: Sequence[str]
               ) -> tuple[dict[str, Any] | None, list[str]]:
    """``(task_goals, uncovered)``: a record's ``task_goals`` for ``specs`` (None for one
    task naming all of the goal) and the public atoms no spec names."""
    uncovered = [a for a in public if not any(s.matches(a) for s in specs)]
    if len(specs) == 1 and specs[0].selector is None:
        return None, uncovered
    goals: dict[str, Any] = {}
    for s in specs:
        if s.selector is None:
            goals[s.name] = list(public)
        elif isinstance(s.selector, str):
            goals[s.name] = s.selector
        else:
            goals[s.name] = list(s.selector)
    return goals, uncovered


def record_domain(domain: str | Path, out: str | Path) -> str:
    """A record's ``domain``: the domain file's path relative to the dataset's folder."""
    folder = (Path(out).parent if str(Path(out).parent) else Path(".")).resolve()
    return Path(os.path.relpath(Path(domain).resolve(), folder)).as_posix()


def plan_records(plans: Sequence[str | Path], *, domain: str, problem_text: str,
                 tasks: Sequence[str], public: Sequence[str],
                 goals: dict[str, Any] | None, id_prefix: str | None = None
                 ) -> list[Record]:
    """One unlabelled record a plan file (``source: "plan-file"``, the file's name kept
    as ``plan_file``); ids are ``PREFIX-000``, … or, without ``id_prefix``, the files'
    names (with their folder's when two are alike, ``lama/sas_plan``)."""
    out: list[Record] = []
    width = max(3, len(str(len(plans) - 1)))
    ids = [Path(p).name for p in plans]
    if len(set(ids)) < len(ids):   # e.g. lama/sas_plan and ff/sas_plan
        ids = [f"{Path(p).parent.name}/{Path(p).name}" for p in plans]
    seen: set[str] = set()
    for i, path in enumerate(plans):
        actions = [a for _, a in read_plan(path)]
        if not actions:
            raise InputError("the plan has no action", path)
        rid = f"{id_prefix}-{i:0{width}d}" if id_prefix is not None else ids[i]
        base, k = rid, 1
        while rid in seen:
            k += 1
            rid = f"{base}#{k}"
        seen.add(rid)
        extra: dict[str, Any] = {"plan_file": str(path)}
        if goals is not None:
            extra["task_goals"] = goals
        out.append(Record(id=rid, domain=domain, plan=actions, tasks=list(tasks),
                          problem=problem_text, public_goal=list(public), source=SOURCE,
                          extra=extra))
    return out


def task_specs(record: Record) -> list[TaskSpec]:
    """The task specs of a record: its ``task_goals`` (task -> predicate, atoms or atom
    patterns), else its one task (naming the whole public goal); :class:`InputError`
    (naming the record) when it has neither."""
    goals = record.extra.get("task_goals")
    if goals is None:
        if len(record.tasks) != 1:
            raise InputError(f"record {record.id!r}: {len(record.tasks)} tasks and no "
                             "'task_goals'; give --task PART=TASK")
        return [TaskSpec(record.tasks[0])]
    if not isinstance(goals, dict) or not goals:
        raise InputError(f"record {record.id!r}: 'task_goals' must be an object "
                         "TASK -> predicate or list of atoms")
    out = []
    for name, sel in goals.items():
        if isinstance(sel, str) and not sel.startswith("("):
            text = f"{sel}={name}"
        elif isinstance(sel, list) and sel and all(isinstance(a, str) for a in sel):
            text = " ".join(sel) + f"={name}"
        else:
            raise InputError(f"record {record.id!r}: 'task_goals' of {name!r} must be a "
                             "predicate name or a list of atoms")
        try:
            out.append(TaskSpec.parse(text))
        except InputError as exc:
            raise InputError(f"record {record.id!r}: {exc.message}") from None
    return out
