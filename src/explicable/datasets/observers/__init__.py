"""Simulated observers that label by rules other than the spec's human (spec 3.2-3.4).

A study's people do not label by the spec's rule. These observers do not either, in
documented ways (:mod:`.spec`: straight-line distances, a greedy judge, task priorities,
forgiveness of hesitation, Boltzmann noise, a coarser vocabulary, and populations of
people with parameters of their own, :mod:`.population`), for the rover
(:mod:`.rover`), the blocks world and the E7 domains (:mod:`.model`).

:func:`relabel` writes several annotators per plan as ``explicable label export`` does:
one record per annotator and plan, ``id`` ``<plan id>:human:<annotator>``, ``source``
``human:<annotator>``, the extra keys ``plan_id`` and ``annotator``, plus ``observer``
(the annotator's rule as :func:`parse` reads it). Everything is seeded: annotator ``k``'s
draws on a plan come from ``random.Random("explicable-observers/S/<plan id>/<k>")``.
"""

from __future__ import annotations

import dataclasses
import random
from collections import Counter
from collections.abc import Iterable, Sequence

from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains import errands
from explicable.domains.blocks.scenario import human_domain_text
from explicable.domains.rover.scenario import Scenario as RoverScenario
from explicable.domains.rover.solver import Solver
from explicable.errors import InputError
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record

from .model import ModelObserver, task_specs
from .population import assignment, person
from .rover import RoverObserver
from .spec import PRESETS, ObserverSpec, parse

__all__ = ["PRESETS", "ObserverSpec", "forgive", "majority", "parse", "plan_id",
           "relabel", "Annotator"]

#: the domains the observers know
DOMAINS = ("rover", "blocks", *errands.NAMES)


def forgive(labels: Sequence[LabelPair], patience: int) -> list[LabelPair]:
    """Forgiveness of hesitation: an unexplained action right after an explained one
    (a real action: ``a_0`` explains nothing) keeps the previous pair, up to ``patience``
    consecutive actions."""
    out = list(labels)
    run = 0
    for i in range(2, len(out)):
        if not out[i].current and out[i - 1].current and run < patience:
            out[i] = out[i - 1]
            run += 1
        elif out[i].current:
            run = 0
    return out


def plan_id(record: Record) -> str:
    """The plan a record labels: its ``plan_id`` (an export's record), else its id."""
    pid = record.extra.get("plan_id")
    return pid if isinstance(pid, str) and pid else record.id


@dataclasses.dataclass(frozen=True)
class Annotator:
    """One annotator of a plan: its id and rule."""

    id: str
    spec: ObserverSpec


class _Labellers:
    """The per-problem labelling machinery, shared across plans and annotators."""

    def __init__(self) -> None:
        self.solvers: dict[tuple[int, int], Solver] = {}
        self.models: dict[tuple, ModelBasedLabeller] = {}

    def label(self, record: Record, spec: ObserverSpec, rng: random.Random) -> list[LabelPair]:
        if record.domain == "rover":
            scenario = RoverScenario.from_json(record.scenario)
            solver = self.solvers.setdefault(tuple(scenario.grid), Solver(scenario.grid))
            labels = RoverObserver(scenario, spec, solver).label(record.plan, rng)
        else:
            labels = ModelObserver(self.model(record, spec), spec).label(record.plan, rng)
        return forgive(labels, spec.patience) if spec.patience else labels

    def model(self, record: Record, spec: ObserverSpec) -> ModelBasedLabeller:
        goals = record.extra.get("task_goals")
        specs = task_specs(record.tasks, goals if isinstance(goals, dict) else None,
                           record.public_goal, spec)
        human = "bounded" if spec.judge == "greedy" else "exact"
        key = (record.domain, record.problem, tuple(record.public_goal), tuple(specs), human)
        lab = self.models.get(key)
        if lab is None:
            if record.domain == "blocks":
                text, atoms = human_domain_text(), None
            else:
                text, atoms = errands.domain_text(record.domain, human=True), record.public_goal
            lab = self.models[key] = ModelBasedLabeller(
                text, record.problem or "", specs, goal_atoms=atoms, human=human,
                domain_name=f"{record.domain} (human's view)", problem_name=record.id)
        return lab


def annotators(spec: ObserverSpec, record: Record, count: int, seed: int) -> list[Annotator]:
    """The ``count`` annotators of a record's plan."""
    domain = record.domain
    if spec.name == "population":
        people = assignment(spec, plan_id(record), count, seed)
        tasks = tuple(sorted(record.tasks))
        return [Annotator(f"p{j:02d}", person(spec, j, seed, domain, tasks)) for j in people]
    concrete = spec.for_domain(domain)
    unknown = [t for t in concrete.order or () if t not in vocabulary(concrete, record.tasks)]
    if unknown:
        raise InputError(f"observer {spec.describe()!r}: the order names {', '.join(unknown)}, "
                         f"not a task of {record.domain!r} ({', '.join(record.tasks)})")
    return [Annotator(f"{spec.name}-{k + 1}", concrete) for k in range(count)]


def vocabulary(spec: ObserverSpec, tasks: Sequence[str]) -> list[str]:
    """The task names an annotator with ``spec`` uses."""
    rename = {old: new for new, olds in (spec.merge or ()) for old in olds}
    return sorted({rename.get(t, t) for t in tasks})


def relabel(records: Iterable[Record], spec: ObserverSpec | str, annotators_per_plan: int = 1,
            seed: int = 0) -> list[Record]:
    """Each plan of ``records`` labelled by ``annotators_per_plan`` annotators of ``spec``
    (module docstring); a plan given several times (an export) is labelled once."""
    if isinstance(spec, str):
        spec = parse(spec)
    if annotators_per_plan < 1:
        raise InputError(f"need at least one annotator per plan, not {annotators_per_plan}")
    machinery = _Labellers()
    out: list[Record] = []
    seen: set[str] = set()
    for record in records:
        if record.domain not in DOMAINS:
            raise InputError(f"record {record.id!r}: the observers know the domains "
                             f"{', '.join(DOMAINS)}, not {record.domain!r}")
        pid = plan_id(record)
        if pid in seen:
            continue
        seen.add(pid)
        people = annotators(spec, record, annotators_per_plan, seed)
        merged = {tuple(vocabulary(a.spec, record.tasks)) for a in people}
        for k, ann in enumerate(people):
            rng = random.Random(f"explicable-observers/{seed}/{pid}/{k}")
            try:
                labels = machinery.label(record, ann.spec, rng)
            except InputError as exc:
                raise InputError(f"record {record.id!r}: {exc.message}") from None
            tasks = vocabulary(ann.spec, record.tasks) if len(merged) == 1 else \
                sorted({t for m in merged for t in m})
            extra = {k2: v for k2, v in record.extra.items()
                     if k2 not in ("plan_id", "annotator", "observer")}
            extra.update(plan_id=pid, annotator=ann.id, observer=ann.spec.describe())
            goals = record.extra.get("task_goals")
            if ann.spec.merge and isinstance(goals, dict):
                extra["task_goals"] = {t.name: list(t.selector) for t in task_specs(
                    record.tasks, goals, record.public_goal, ann.spec)}
            out.append(dataclasses.replace(record, id=f"{pid}:human:{ann.id}", labels=labels,
                                           tasks=tasks, source=f"human:{ann.id}", extra=extra))
    return out


def majority(records: Sequence[Record]) -> list[Record]:
    """One record per plan with the per-step majority of its annotators' label pairs
    (ties to the pair that sorts first); records without ``plan_id`` stand alone."""
    groups: dict[str, list[Record]] = {}
    for r in records:
        groups.setdefault(plan_id(r), []).append(r)
    out = []
    for pid, rs in groups.items():
        if len(rs) == 1:
            out.append(rs[0])
            continue
        labels = []
        for i in range(len(rs[0].plan) + 1):
            votes = Counter(r.labels[i].key() for r in rs if r.labels is not None)
            top = max(votes.values())
            labels.append(LabelPair.from_key(min(k for k, v in votes.items() if v == top)))
        out.append(dataclasses.replace(rs[0], id=pid, labels=labels, source="majority"))
    return out
