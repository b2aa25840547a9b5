"""The Python API: from a PDDL domain and problem to explicable plans, in a few calls.

Everything a user needs is here (and at the package top, ``import explicable``), in the
style of scikit-learn and unified-planning::

    import explicable as ex

    problem = ex.load_problem("domain.pddl", "problem.pddl")   # paths or PDDL texts
    plan = ex.plan(problem)                                     # FF
    ex.validate(problem, plan).valid                            # True
    plans = ex.candidates(problem, k=20)                        # K*'s 20 cheapest
    records = ex.label(problem, plans, tasks="DELIVER")         # a model-based human
    model = ex.LabelModel().fit(records)                        # the CRF
    model.score(records), model.predict(records)
    best = ex.select(model, plans)                              # EXPD-SELECT
    ex.plan(problem, "ff-expd", model=model, settings="e3")     # FF-EXPD, E3's setting

Conventions, the same in every function:

* A domain, a problem or a human's domain is a path (``str`` or :class:`~pathlib.Path`)
  or a PDDL text (a string whose first non-blank character is ``(`` or ``;``).
* A plan is a :class:`Plan` (what the planners return: actions, cost, θ̂/β̂) or a
  sequence of action strings in PDDL form, ``"(move c0 c1)"``.
* Labelled plans are dataset records (:class:`~explicable.labels.records.Record`, the
  lines of ``explicable``'s JSON Lines datasets: :func:`read_records`,
  :func:`write_records`); :meth:`Plan.to_record` and :func:`label` make them.
* Errors a user can cause are the project's exceptions (:mod:`explicable.errors`):
  :class:`~explicable.errors.InputError` for bad input (a file, a PDDL text, a value),
  :class:`~explicable.errors.NoPlanError` when no plan is found (the message says whether
  the task is unsolvable or a limit was reached), :class:`~explicable.errors.NotFittedError`
  for a model used before ``fit``.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from pathlib import Path
from typing import Any, Protocol

from explicable.crf.estimator import LabelModel, clone
from explicable.datasets import blocks as blocks_data
from explicable.datasets import errands as errands_data
from explicable.datasets import observers
from explicable.datasets import rover as rover_data
from explicable.datasets.labeller import ModelBasedLabeller, TaskSpec
from explicable.errors import InputError, NoPlanError, NotFittedError, UnsupportedFeature
from explicable.explain import balanced  # noqa: F401  (registers the balanced planner)
from explicable.explain.models import ModelPair
from explicable.explain.reconcile import Explainer, Explanation
from explicable.fileio import atomic_write_text
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record, read_dataset, write_dataset
from explicable.model.ground import ground_texts, read_text
from explicable.model.plan_io import format_plan, write_plan
from explicable.model.simulate import Validation
from explicable.model.simulate import validate as _validate
from explicable.model.task import Task, normalize_atom
from explicable.search import kstar
from explicable.synthesis import anytime, planners
from explicable.synthesis import settings as _expd_settings
from explicable.synthesis.select import Choice, expd_select
from explicable.synthesis.settings import ExpdSettings, preset

__all__ = [
    "Problem", "load_problem", "Plan", "planners_available", "plan", "candidates",
    "validate", "ExpdSettings", "PRESETS", "preset", "Human", "model_human", "label",
    "generate", "relabel", "LabelModel", "clone", "load_model", "select", "explain_plan", "Explanation",
    "Record", "LabelPair", "read_records", "write_records", "theta", "beta", "Validation",
    "Choice", "InputError", "NoPlanError", "NotFittedError", "UnsupportedFeature",
]

#: a path or a PDDL text (see the module's conventions)
PathOrText = str | os.PathLike[str]


# -- problems --------------------------------------------------------------------------------

def _is_text(value: PathOrText) -> bool:
    """Whether ``value`` is PDDL text rather than a path."""
    return isinstance(value, str) and value.lstrip()[:1] in ("(", ";")


def _read(value: PathOrText, what: str) -> tuple[str, str, str | None]:
    """``(text, name, file)`` of a path or a PDDL text (file None for a text)."""
    if isinstance(value, str | os.PathLike) and not _is_text(value):
        path = os.fspath(value)
        return read_text(path, what), path, path
    if isinstance(value, str):
        return value, what, None
    raise InputError(f"the {what} must be a path or a PDDL text, not {type(value).__name__}")


def _domain_file(text: str) -> str:
    """A file holding the domain ``text`` (records name their domain by a file): under the
    temporary folder, named by the text's hash, written once."""
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / "explicable-domains" / f"{digest}.pddl"
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, text)
    return str(path)


@dataclass(frozen=True)
class Problem:
    """A planning problem: the PDDL texts of a domain and a problem, with the names they
    were read under (the paths, or ``"domain"``/``"problem"`` for texts). Made by
    :func:`load_problem`; grounded once, on first use (:attr:`task`)."""

    domain_text: str
    problem_text: str
    domain_name: str = "domain"
    problem_name: str = "problem"
    domain_path: str | None = None

    @cached_property
    def task(self) -> Task:
        """The grounded task (Fast Downward's translator); :class:`InputError` naming the
        file and line for bad PDDL."""
        return ground_texts(self.domain_text, self.problem_text, domain_name=self.domain_name,
                            problem_name=self.problem_name)

    @property
    def goal(self) -> tuple[str, ...]:
        """The problem's goal as atoms (``"(pkg-at p1 c4)"``)."""
        return tuple(self.task.atoms(self.task.goal))

    @property
    def domain_file(self) -> str:
        """The domain's file, as dataset records name it: the path it was read from, or for
        a text, a file named by its content in the temporary folder."""
        return self.domain_path if self.domain_path is not None else _domain_file(self.domain_text)

    def public_goal(self, public_goal: Sequence[str] | None = None) -> tuple[str, ...]:
        """``public_goal``'s atoms normalised (checked against the task), or the whole goal
        when None."""
        if public_goal is None:
            return self.goal
        if isinstance(public_goal, str):
            public_goal = [public_goal]
        public_goal = list(public_goal) if isinstance(public_goal, Iterable) else None
        if public_goal is None or not all(isinstance(a, str) for a in public_goal):
            raise InputError("a public goal is a sequence of atoms such as "
                             "'(pkg-at p1 c8)'")
        atoms = tuple(normalize_atom(a) for a in public_goal)
        self.task.goal_from_atoms(atoms)   # InputError for an unknown atom
        return atoms


def load_problem(domain: PathOrText, problem: PathOrText) -> Problem:
    """The problem of ``domain`` and ``problem``, each a path or a PDDL text; grounded here,
    so bad PDDL raises :class:`InputError` (naming the file and line) at once."""
    dtext, dname, dpath = _read(domain, "domain")
    ptext, pname, _ = _read(problem, "problem")
    out = Problem(dtext, ptext, dname, pname, dpath)
    out.task  # noqa: B018 -- ground now: errors belong to this call
    return out


# -- plans -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Plan:
    """A plan of a :class:`Problem`: ``actions`` (PDDL action strings), ``cost`` (in the
    problem's action costs; its length without them), the ``planner`` that made it and its
    ``time_s``/``expanded``; ``theta_hat``/``beta_hat``: the predicted θ̂ and β̂ of a
    labelling model (None when no model was given); ``public_goal``: the goal the human
    knows (what the model's features use); ``info``: what the planner says besides (for
    FF-EXPD its settings and stages). Iterating a plan gives its actions."""

    actions: tuple[str, ...]
    cost: int | None
    problem: Problem = field(repr=False, compare=False)
    planner: str = "given"
    time_s: float = 0.0
    expanded: int | None = None
    theta_hat: float | None = None
    beta_hat: float | None = None
    public_goal: tuple[str, ...] = ()
    info: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __len__(self) -> int:
        return len(self.actions)

    def __iter__(self) -> Iterator[str]:
        return iter(self.actions)

    def __getitem__(self, i: int) -> str:
        return self.actions[i]

    def text(self) -> str:
        """The plan in the plan format (one action a line, then ``; cost = C``)."""
        return format_plan(list(self.actions), self.cost, unit=not self.problem.task.uses_costs)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the plan file (atomically), as ``explicable plan --out`` does."""
        write_plan(path, list(self.actions), self.cost, unit=not self.problem.task.uses_costs)

    def to_record(self, tasks: str | Sequence[str], id: str = "plan",
                  labels: Sequence[LabelPair] | None = None) -> Record:
        """The plan as a dataset record with the task vocabulary ``tasks`` (one name or
        several) and, when given, its labels."""
        return _record(self.problem, self.actions, tasks, self.public_goal, id, labels)

    def with_measures(self, model: LabelModel) -> Plan:
        """This plan with ``model``'s θ̂ and β̂."""
        t, b = model.predict_measures(self.to_record(model.tasks_))
        return replace(self, theta_hat=t, beta_hat=b)


def _record(problem: Problem, actions: Sequence[str], tasks: str | Sequence[str],
            public_goal: Sequence[str], rid: str,
            labels: Sequence[LabelPair] | None = None) -> Record:
    names = [tasks] if isinstance(tasks, str) else list(tasks)
    return Record(id=rid, domain=problem.domain_file, plan=list(actions), tasks=names,
                  problem=problem.problem_text, public_goal=list(public_goal),
                  labels=None if labels is None else list(labels))


def _actions(plan: Plan | Sequence[str]) -> list[str]:
    if isinstance(plan, Plan):
        return list(plan.actions)
    if isinstance(plan, str):
        raise InputError("a plan is a sequence of action strings, not one string "
                         "(split a plan file with explicable.model.plan_io.parse_plan)")
    return [str(a) for a in plan]


def planners_available() -> dict[str, str]:
    """The registered planners' names and what each does (``plan``'s ``planner``)."""
    return {p.name: p.help for p in planners.PLANNERS.values()}


# -- FF-EXPD's settings ------------------------------------------------------------------------

#: named FF-EXPD settings (:data:`explicable.synthesis.settings.PRESETS`): ``"e3"`` is
#: E3's, ``"e4"`` E4's, ``"single"`` the θ-only single search, ``"default"`` the command
#: line's
PRESETS: dict[str, ExpdSettings] = _expd_settings.PRESETS


def _settings(settings: ExpdSettings | str | None) -> ExpdSettings:
    if settings is None:
        return PRESETS["default"]
    if isinstance(settings, str):
        return preset(settings)
    if not isinstance(settings, ExpdSettings):
        raise InputError(f"settings must be ExpdSettings or a preset name, not "
                         f"{type(settings).__name__}")
    return settings


def _model(model: LabelModel | PathOrText | None, what: str) -> LabelModel | None:
    if model is None or isinstance(model, LabelModel):
        return model
    if isinstance(model, str | os.PathLike):
        return LabelModel.load(model)
    raise InputError(f"{what} must be a LabelModel or a model file, not "
                     f"{type(model).__name__}")


def _expd(problem: Problem, model: LabelModel, settings: ExpdSettings,
          public: tuple[str, ...], time_limit: float | None, node_limit: int | None
          ) -> planners.PlanOutcome:
    """Anytime FF-EXPD (:func:`explicable.synthesis.anytime.plan`) with an in-memory model
    and typed settings."""
    result = anytime.plan(problem.task, model, settings.with_(public_goal=tuple(public)),
                          time_limit=time_limit, node_limit=node_limit)
    plan = result.names if result.plan is not None else None
    return planners.PlanOutcome(plan, result.cost, result.expanded, result.time_s,
                                result.solvable, report=result.report)


def plan(problem: Problem, planner: str = "ff", *, model: LabelModel | PathOrText | None = None,
         settings: ExpdSettings | str | None = None, public_goal: Sequence[str] | None = None,
         time_limit: float | None = None, node_limit: int | None = None,
         search: str | None = None, human_domain: PathOrText | None = None,
         explanation_cost: float | None = None) -> Plan:
    """A plan of ``problem`` by the registered planner ``planner``
    (:func:`planners_available`: ``ff``, ``ff-expd``, ``opt``, ``lama``, ``astar``,
    ``balanced``).

    ``model`` (a :class:`LabelModel` or a model file) is needed by ``ff-expd`` and
    ``balanced``; with any planner it gives the plan's θ̂ and β̂. ``settings``: FF-EXPD's
    (:class:`ExpdSettings` or a preset name such as ``"e3"``). ``public_goal``: the goal
    atoms the human knows (default: the problem's goal, or the settings'). ``time_limit``
    (seconds) and ``node_limit`` (expansions) bound the search; ``search``: Fast
    Downward's search for ``opt`` (default A* with LM-cut). ``human_domain`` and
    ``explanation_cost``: the balanced planner's human and the cost of one explained fact.

    Raises :class:`NoPlanError` when no plan is found (unsolvable, or a limit reached),
    :class:`InputError` for a bad argument.
    """
    if not isinstance(problem, Problem):
        raise InputError("plan takes a Problem (from load_problem)")
    _check_limits(time_limit, node_limit)
    chosen = planners.get(planner)
    labels_model = _model(model, "model")
    s = _settings(settings)
    if public_goal is None and s.public_goal is not None:
        public_goal = s.public_goal
    public = problem.public_goal(public_goal)
    if chosen.needs_model and labels_model is None:
        raise InputError(f"planner {chosen.name} needs a model (model=LabelModel or a file)")
    if chosen.name == "ff-expd":
        out = _expd(problem, labels_model, s, public, time_limit, node_limit)
    else:
        options = planners.PlanOptions(
            search=search, expd=s.with_(public_goal=tuple(public)
                                        if public_goal is not None else None))
        tmp: list[str] = []
        try:
            if chosen.name == "balanced":
                options, tmp = _balanced_options(labels_model, options, human_domain,
                                                 explanation_cost, model)
            out = chosen.solve(planners.PlanRequest(problem.task, problem.domain_text,
                                                    problem.problem_text, time_limit,
                                                    node_limit, options))
        finally:
            for path in tmp or ():
                Path(path).unlink(missing_ok=True)
    if out.plan is None:
        why = ("the task is unsolvable" if out.solvable is False
               else "a time or node limit was reached")
        raise NoPlanError(f"{problem.problem_name}: no plan found: {why}")
    result = Plan(tuple(out.plan), out.cost, problem, chosen.name, out.time_s, out.expanded,
                  public_goal=public,
                  info={} if out.report is None else out.report.to_json())
    return result.with_measures(labels_model) if labels_model is not None else result


def _check_limits(time_limit: float | None, node_limit: int | None) -> None:
    """:class:`InputError` unless the limits are None or a positive number of seconds and
    a positive whole number of expansions."""
    if time_limit is not None and (isinstance(time_limit, bool)
                                   or not isinstance(time_limit, int | float)
                                   or not 0 < time_limit < float("inf")):
        raise InputError(f"time_limit must be a positive number of seconds, not {time_limit!r}")
    if node_limit is not None and (isinstance(node_limit, bool) or not isinstance(node_limit, int)
                                   or node_limit <= 0):
        raise InputError(f"node_limit must be a positive whole number, not {node_limit!r}")


def _balanced_options(model: LabelModel, options: planners.PlanOptions,
                      human_domain: PathOrText | None, explanation_cost: float | None,
                      given: Any) -> tuple[planners.PlanOptions, list[str]]:
    """The balanced planner's options (files for the model and a human domain given as a
    text) and the temporary files to remove after the call."""
    if human_domain is None:
        raise InputError("planner balanced needs human_domain (a path or a PDDL text)")
    if explanation_cost is None:
        raise InputError("planner balanced needs explanation_cost")
    tmp: list[str] = []
    if isinstance(given, str | os.PathLike) and not _is_text(given):
        model_path = os.fspath(given)
    else:
        fd, model_path = tempfile.mkstemp(prefix="explicable-model-", suffix=".json")
        os.close(fd)
        tmp.append(model_path)
        model.save(model_path)
    htext, _, hpath = _read(human_domain, "human domain")
    if hpath is None:
        hpath = _domain_file(htext)
    return replace(options, model=model_path, balance=planners.BalanceSettings(
        hpath, None, float(explanation_cost))), tmp


def candidates(problem: Problem, k: int | None = 10, *, quality: float | None = None,
               time_limit: float = kstar.DEFAULT_TIME_LIMIT,
               max_plans: int = kstar.DEFAULT_MAX_PLANS,
               model: LabelModel | PathOrText | None = None,
               public_goal: Sequence[str] | None = None) -> list[Plan]:
    """K*'s cheapest plans of ``problem``, cheapest first: the ``k`` best, or (``k=None``)
    every plan within ``quality`` × the optimal cost (at most ``max_plans``), within
    ``time_limit`` seconds. With ``model`` each plan gets its θ̂ and β̂. Raises
    :class:`NoPlanError` when K* finds no plan."""
    if quality is not None:
        k = None
    top = kstar.top_plans(problem.domain_text, problem.problem_text, k=k, quality=quality,
                          time_limit=time_limit, max_plans=max_plans,
                          domain_name=problem.domain_name, problem_name=problem.problem_name)
    labels_model = _model(model, "model")
    public = problem.public_goal(public_goal)
    out = []
    for rank, (actions, cost) in enumerate(zip(top.plans, top.costs, strict=True)):
        p = Plan(tuple(actions), cost, problem, "kstar", top.time_s,
                 public_goal=public, info={"rank": rank})
        out.append(p.with_measures(labels_model) if labels_model is not None else p)
    return out


def validate(problem: Problem, plan: Plan | Sequence[str]) -> Validation:
    """Whether ``plan`` is valid for ``problem`` (each action applicable in turn, the goal
    reached at the end): a :class:`~explicable.model.simulate.Validation` with ``valid``,
    ``cost``, the first ``failed_step`` (from 1) and its ``reason``."""
    return _validate(problem.task, _actions(plan))


# -- humans and labels ------------------------------------------------------------------------

class Human(Protocol):
    """Anything that labels a plan: ``label(actions)`` gives its ``N + 1`` label pairs
    (the first for ``a_0``), as the model-based humans (:func:`model_human`) and the
    built-in domains' simulated humans do."""

    def label(self, plan: Sequence[str]) -> list[LabelPair]:
        """The label pairs of a plan (action strings)."""
        ...


def model_human(problem: Problem, tasks: str | Sequence[str], *,
                human_domain: PathOrText | None = None, kind: str = "exact",
                public_goal: Sequence[str] | None = None, ties: str = "all"
                ) -> ModelBasedLabeller:
    """A simulated human who labels plans of ``problem`` by distances in their own model
    (spec 3.4): ``human_domain`` (a path or a PDDL text; default the problem's domain,
    with unit costs). ``tasks``: one task name (the whole public goal) or several specs
    ``PREDICATE=TASK`` / ``"(atom) (atom)=TASK"`` naming parts of it. ``kind``:
    ``"exact"`` (optimal distances) or ``"bounded"`` (FF's relaxed-plan length, a less
    careful observer). ``ties``: ``"all"`` or ``"none"`` (see
    :class:`~explicable.datasets.labeller.ModelBasedLabeller`)."""
    htext, hname, _ = _read(human_domain, "human domain") if human_domain is not None \
        else (problem.domain_text, problem.domain_name, None)
    specs: list[str | TaskSpec] = [tasks] if isinstance(tasks, str) else list(tasks)
    goal = None if public_goal is None else problem.public_goal(public_goal)
    return ModelBasedLabeller(htext, problem.problem_text, specs, goal_atoms=goal, ties=ties,
                              human=kind, domain_name=hname, problem_name=problem.problem_name)


def label(problem: Problem, plans: Iterable[Plan | Sequence[str]],
          tasks: str | Sequence[str] | None = None, *, human: Human | str = "exact",
          human_domain: PathOrText | None = None, public_goal: Sequence[str] | None = None,
          ties: str = "all", id_prefix: str = "plan") -> list[Record]:
    """Labelled dataset records of ``plans`` (one each, ids ``<id_prefix>-<i>``).

    ``human``: ``"exact"`` or ``"bounded"`` for a model-based human
    (:func:`model_human` with ``tasks``, ``human_domain``, ``ties``), or any
    :class:`Human` (then ``tasks`` names the records' task vocabulary; default the
    human's ``task_names``). ``public_goal``: the goal the human knows (default: each
    :class:`Plan`'s, else the problem's goal)."""
    if isinstance(human, str):
        if tasks is None:
            raise InputError("label needs tasks (a task name, or PREDICATE=TASK specs)")
        who: Human = model_human(problem, tasks, human_domain=human_domain, kind=human,
                                 public_goal=public_goal, ties=ties)
    else:
        who = human
    names = list(getattr(who, "task_names", ()) or ([tasks] if isinstance(tasks, str)
                                                    else list(tasks or ())))
    if not names:
        raise InputError("label needs tasks: the human names none")
    out = []
    for i, p in enumerate(plans):
        actions = _actions(p)
        goal = problem.public_goal(public_goal) if public_goal is not None or \
            not isinstance(p, Plan) or not p.public_goal else p.public_goal
        out.append(_record(problem, actions, names, goal, f"{id_prefix}-{i}",
                           who.label(actions)))
    return out


#: the built-in domains whose labelled datasets :func:`generate` makes
DATASETS = ("rover", "blocks", *errands_data.errands.NAMES)


def generate(domain: str, count: int = 100, *, seed: int = 0, max_hidden: int = 3,
             min_hidden: int = 1, grid: tuple[int, int] = (4, 4), split: str = "train"
             ) -> list[Record]:
    """Labelled plans of a built-in domain (:data:`DATASETS`), each labelled by the
    domain's simulated human, as ``explicable generate`` writes them: ``rover`` (spec
    3.1-3.2: ``count`` scenarios on a ``grid`` with ``min_hidden``-``max_hidden`` hidden
    goals, FF's plans), ``blocks`` (spec 3.3: the fixed training or test set, ``split``;
    ``count`` is not used) or an E7 domain (``household``, ``warehouse``, ``building``).
    Same seed, same records."""
    if domain == "rover":
        return rover_data.generate(count, max_hidden, min_hidden, seed, tuple(grid))
    if domain == "blocks":
        if split not in ("train", "test"):
            raise InputError(f"split must be train or test, not {split!r}")
        return blocks_data.generate(split, seed)
    if domain in DATASETS:
        if count < 0:
            raise InputError(f"count must be >= 0, not {count}")
        return [errands_data.generate_record(domain, i, max_hidden, min_hidden, seed)
                for i in range(count)]
    raise InputError(f"unknown dataset domain {domain!r} (known: {', '.join(DATASETS)})")


def relabel(records: Iterable[Record], observer: str = "spec", annotators: int = 1,
            seed: int = 0) -> list[Record]:
    """The plans of built-in domains' records labelled again by ``annotators`` simulated
    observers of the kind ``observer`` each (``"spec"``, the spec's human; ``"greedy"``,
    ``"line"``, ``"priority"``, ``"forgiving"``, ``"boltzmann"``, ``"coarse"``,
    ``"population"``; see :mod:`explicable.datasets.observers`): one record per plan and
    annotator, seeded."""
    return observers.relabel(records, observer, annotators, seed)


def load_model(path: str | os.PathLike[str]) -> LabelModel:
    """A labelling model saved by :meth:`LabelModel.save` or ``explicable train``."""
    return LabelModel.load(path)


def read_records(path: str | os.PathLike[str]) -> list[Record]:
    """The records of a dataset file (JSON Lines); :class:`InputError` naming the line of a
    bad one."""
    return read_dataset(path)


def write_records(path: str | os.PathLike[str], records: Iterable[Record]) -> None:
    """Write records as a dataset file (JSON Lines, atomically)."""
    write_dataset(path, list(records))


# -- selection and explanation ---------------------------------------------------------------

def select(model: LabelModel, candidates: Sequence[Plan | Record] | tuple[str, Sequence[Record]],
           by: str = "theta") -> Choice:
    """EXPD-SELECT: the candidate of highest predicted θ̂ (``by="theta"``) or β̂, the
    first on ties. ``candidates``: plans (:class:`Plan`) or records, or one
    ``(name, records)`` group of :func:`~explicable.synthesis.select.group_by_problem`.
    The :class:`~explicable.synthesis.select.Choice` has the ``index``, the ``record`` and
    the predicted ``value``."""
    if isinstance(candidates, tuple) and len(candidates) == 2 \
            and isinstance(candidates[0], str):
        candidates = candidates[1]
    records = [c.to_record(model.tasks_, id=f"candidate-{i}") if isinstance(c, Plan) else c
               for i, c in enumerate(candidates)]
    return expd_select(model, records, by)


def explain_plan(problem: Problem, plan: Plan | Sequence[str], human_domain: PathOrText, *,
                 human_problem: PathOrText | None = None,
                 public_goal: Sequence[str] | None = None, kind: str = "mce",
                 per_action: bool = True, time_limit: float | None = None,
                 search: str | None = None) -> Explanation:
    """Why ``plan`` is right, as the fewest facts of the agent's model the human must be
    told (model reconciliation): the differences between ``problem``'s model and the
    human's (``human_domain``, ``human_problem`` -- default the problem -- and
    ``public_goal``), and the ``kind`` of explanation (``"mce"`` minimally complete,
    ``"minimal"``, ``"mme"`` minimally monotone) after which the plan is optimal in the
    human's updated model, verified with Fast Downward. The plan must be optimal in the
    agent's model (:class:`NoPlanError` otherwise)."""
    htext, hname, _ = _read(human_domain, "human domain")
    hp = None if human_problem is None else _read(human_problem, "human problem")
    models = ModelPair(problem.domain_text, problem.problem_text, htext,
                       None if hp is None else hp[0],
                       None if public_goal is None else list(public_goal),
                       domain_name=problem.domain_name, problem_name=problem.problem_name,
                       human_domain_name=hname, human_problem_name=None if hp is None else hp[1])
    return Explainer(models, _actions(plan), time_limit, search=search).explain(kind, per_action)
