"""FF-EXPD's settings and reports, typed: what a caller asks of the planner
(:class:`ExpdSettings`, with the experiments' named :data:`PRESETS`) and what it answers
besides the plan (:class:`ExpdReport`, :class:`StageReport`).

This module is light (no NumPy, no CRFsuite): ``explicable plan`` builds the settings
before it knows whether the learned model is needed.

The weights of the combination function (:mod:`explicable.synthesis.ff_expd`)

    h(n) = w_cost · h_cost(n) + w_θ · (1 − θ̂) · N̄ + w_β · (1 − β̂) · (N̄ + 1)

are ``cost``, ``theta``, ``beta`` and ``private`` (the weight of the private goal facts in
the split cost-to-go where no rollout is made). :data:`DEFAULT_WEIGHTS` is the command
line's; :data:`THETA_ONLY` is E3's (θ only: above a θ weight of 1 the cost term mostly
breaks ties), :data:`BETA_ONLY` E4's.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields, replace
from typing import Any

from explicable.errors import InputError

DEFAULT_WEIGHTS: dict[str, float] = {"cost": 1.0, "private": 1.5, "theta": 1.0, "beta": 0.0}
THETA_ONLY: dict[str, float] = {**DEFAULT_WEIGHTS, "theta": 4.0}
BETA_ONLY: dict[str, float] = {"cost": 1.0, "private": 1.5, "theta": 0.0, "beta": 2.0}

#: E3's further search (:func:`explicable.synthesis.ff_expd.solve`'s ``alternatives``):
#: the θ-only weights with detours (every applicable action a candidate in hill-climbing)
THETA_DETOURS: tuple[dict[str, float], ...] = ({**THETA_ONLY, "detours": 1.0},)

#: the cost-to-go estimates ``h_cost`` (:mod:`explicable.synthesis.ff_expd`)
H_COSTS = ("split", "ff")
#: the completions of the plan so far when a node is labelled
SUFFIXES = ("rollout", "relaxed")
#: plans people understand, or (the adversarial use) plans they do not
OBJECTIVES = ("explicable", "obfuscate")
#: the obfuscating objective's default length bound, relative to FF's plan length
LENGTH_RATIO = 1.5
#: the final choice's default cost bound, relative to the first plan's cost
SELECT_RATIO = 1.25
#: the guard's default cost bound: a plan costlier than this times FF's plan is not
#: returned unless the model predicts it more explicable (:attr:`ExpdSettings.cost_bound`)
COST_BOUND = 1.5
#: the plan improvement's rounds (``--improve``), and the private weights of its further
#: rollout policies
IMPROVE_ROUNDS = 4
IMPROVE_WEIGHTS: tuple[float, ...] = (3.0,)
#: the beam search's width (``--beam``)
BEAM_WIDTH = 4
#: the most plans within the slack of the optimal cost labelled (``--optimal``), and the
#: slack (in cost units)
OPTIMAL_CAP = 50
OPTIMAL_SLACK = 2

#: the detour modes of hill-climbing's candidates: none (the actions that lower the
#: rollouts' estimate), every applicable action, or the sideways ones too (those that
#: raise the estimate by less than 1)
DETOURS = {"0": 0, "none": 0, "false": 0, "1": 1, "all": 1, "true": 1, "2": 2,
           "sideways": 2}


def parse_weights(spec: str | Mapping[str, float] | None) -> dict[str, float]:
    """Weights from ``"theta=2,beta=0,cost=1"`` or a mapping; missing ones default
    (:data:`DEFAULT_WEIGHTS`). Only ``theta`` and ``beta`` may be negative (the obfuscating
    objective). :class:`InputError` for an unknown name or a value that is not a finite
    number."""
    out = dict(DEFAULT_WEIGHTS)
    if spec is None:
        return out
    items: Iterable[tuple[str, Any]]
    if isinstance(spec, str):
        items = []
        for part in filter(str.strip, spec.split(",")):
            if "=" not in part:
                raise InputError(f"--weights: expected NAME=VALUE, got {part.strip()!r}")
            k, v = part.split("=", 1)
            items.append((k.strip(), v.strip()))
    else:
        items = spec.items()
    for k, v in items:
        if k not in DEFAULT_WEIGHTS:
            raise InputError(f"unknown weight {k!r} (known: {', '.join(DEFAULT_WEIGHTS)})")
        try:
            value = float(v)
        except (TypeError, ValueError):
            raise InputError(f"weight {k} must be a number, not {v!r}") from None
        if not math.isfinite(value):
            raise InputError(f"weight {k} must be a finite number, not {v!r}")
        if value < 0 and k not in ("theta", "beta"):
            raise InputError(f"weight {k} must be >= 0 (only theta and beta may be "
                             "negative: the obfuscating objective)")
        out[k] = value
    return out


def parse_alternative(spec: Mapping[str, Any] | str
                      ) -> tuple[dict[str, float], int, bool | None]:
    """``(weights, detours, lookahead)`` of one further search: weights as
    :func:`parse_weights` takes them, plus ``detours`` (a :data:`DETOURS` mode) and
    ``lookahead`` (1/0; None: the first search's)."""
    if isinstance(spec, str):
        items: dict[str, Any] = dict(part.split("=", 1) if "=" in part else (part, "")
                                     for part in filter(str.strip, spec.split(",")))
    else:
        items = dict(spec)
    detours = str(items.pop("detours", 0)).strip().lower()
    if detours.endswith(".0"):
        detours = detours[:-2]
    if detours not in DETOURS:
        raise InputError(f"detours must be one of {', '.join(DETOURS)}, not {detours!r}")
    look = items.pop("lookahead", None)
    if look is not None:
        text = str(look).strip().lower().removesuffix(".0")
        if text not in ("0", "1", "true", "false"):
            raise InputError(f"lookahead must be 0 or 1, not {look!r}")
        look = text in ("1", "true")
    return parse_weights(items), DETOURS[detours], look


@dataclass(frozen=True)
class ExpdSettings:
    """How FF-EXPD plans (``explicable plan --planner ff-expd``'s flags, one field each).

    ``weights``: the combination weights (a mapping or ``"theta=4,beta=0"``; normalised by
    :func:`parse_weights`, missing ones default). ``public_goal``: the goal atoms the human
    knows (None: the problem's whole goal). ``h_cost``: ``"split"`` or ``"ff"``;
    ``suffix``: ``"rollout"`` or ``"relaxed"``; ``lookahead``: score a node by its best
    helpful child's rollout too; ``policies``: rollout policies per node (1 or 2);
    ``fallback_lookahead``: keep the lookahead in the complete fallback search.
    ``detours``: one more search with every applicable action a candidate, the final
    choice among both plans; ``improve``: improve each plan by one-step deviations;
    ``beam``: a beam search's plan joins the final choice; ``optimal``: the best predicted
    plan within :data:`OPTIMAL_SLACK` of the optimal cost joins it (these three need the
    rollout completion). ``objective``: ``"explicable"`` or ``"obfuscate"``;
    ``length_bound``: the obfuscating plans' length bound × FF's (None:
    :data:`LENGTH_RATIO`). ``best_improvement``: hill-climbing takes the best improving
    child; ``select_ratio``: the final choice's cost bound × the first plan's cost.

    The guards (:func:`explicable.synthesis.anytime.plan`): ``cost_bound``: a plan costlier
    than this × FF's plan's cost is returned only when its predicted θ̂ is higher than FF's
    plan's; ``min_accuracy``: below this cross-validation accuracy (stored in the model
    file) the model is not trusted and FF's plan is returned; ``guards``: False turns the
    fallbacks off (the plan of the search, whatever it is).

    Frozen: derive a variant with :meth:`with_`. :data:`PRESETS` holds the experiments'.
    """

    weights: Mapping[str, float] = field(default_factory=lambda: dict(DEFAULT_WEIGHTS))
    public_goal: tuple[str, ...] | None = None
    h_cost: str = "split"
    suffix: str = "rollout"
    lookahead: bool = True
    policies: int = 1
    fallback_lookahead: bool = False
    detours: bool = False
    improve: bool = False
    beam: bool = False
    optimal: bool = False
    objective: str = "explicable"
    length_bound: float | None = None
    best_improvement: bool = True
    select_ratio: float = SELECT_RATIO
    cost_bound: float = COST_BOUND
    min_accuracy: float = 0.7
    guards: bool = True

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "weights", parse_weights(self.weights))  # type: ignore[arg-type]
        if self.public_goal is not None:
            set_(self, "public_goal", tuple(self.public_goal))
        if self.h_cost not in H_COSTS:
            raise InputError(f"unknown h_cost {self.h_cost!r} (known: {', '.join(H_COSTS)})")
        if self.suffix not in SUFFIXES:
            raise InputError(f"unknown suffix {self.suffix!r} (known: {', '.join(SUFFIXES)})")
        if self.policies not in (1, 2):
            raise InputError(f"policies must be 1 or 2, not {self.policies!r}")
        if self.objective not in OBJECTIVES:
            raise InputError(f"unknown objective {self.objective!r} (known: "
                             f"{', '.join(OBJECTIVES)})")
        ratio = self.length_ratio
        if not math.isfinite(ratio) or ratio < 1:
            raise InputError(f"the length bound must be a number at least 1 (x FF's plan "
                             f"length), not {ratio:g}")
        if not self.select_ratio >= 1:
            raise InputError("the final choice's cost bound must be at least 1 (x the first "
                             "plan's cost)")
        if not (self.cost_bound >= 1 and math.isfinite(self.cost_bound)):
            raise InputError(f"the cost bound must be a number at least 1 (x FF's plan "
                             f"cost), not {self.cost_bound:g}")
        if not 0 <= self.min_accuracy <= 1:
            raise InputError(f"the least model accuracy must be within 0-1, not "
                             f"{self.min_accuracy:g}")

    @property
    def length_ratio(self) -> float:
        """The obfuscating objective's length bound (× FF's plan length)."""
        return LENGTH_RATIO if self.length_bound is None else float(self.length_bound)

    @property
    def obfuscating(self) -> bool:
        """Whether the search minimises the predicted measures (the objective, or a
        negative θ or β weight)."""
        return (self.objective == "obfuscate" or self.weights["theta"] < 0
                or self.weights["beta"] < 0)

    def with_(self, **changes: Any) -> ExpdSettings:
        """A copy with ``changes`` (field names), checked as a new one."""
        return replace(self, **changes)

    def alternatives(self) -> tuple[dict[str, float], ...]:
        """The further searches of the final choice: with ``detours``, the same weights
        with every applicable action a candidate."""
        return ({**self.weights, "detours": 1.0},) if self.detours else ()

    def search_options(self) -> dict[str, Any]:
        """The keyword arguments of :func:`explicable.synthesis.ff_expd.solve` besides the
        task, model, public goal, weights and limits, those that differ from its defaults
        only (what the experiments record as their search)."""
        out: dict[str, Any] = {"lookahead": self.lookahead, "policies": self.policies,
                               "fallback_lookahead": self.fallback_lookahead}
        if self.h_cost != "split":
            out["h_cost"] = self.h_cost
        if self.suffix != "rollout":
            out["suffix"] = self.suffix
        if self.objective != "explicable":
            out["objective"] = self.objective
        if self.length_bound is not None:
            out["length_ratio"] = self.length_ratio
        if not self.best_improvement:
            out["best_improvement"] = False
        if self.select_ratio != SELECT_RATIO:
            out["select_ratio"] = self.select_ratio
        if self.detours:
            out["alternatives"] = self.alternatives()
        if self.improve:
            out["improve_rounds"] = IMPROVE_ROUNDS
        if self.beam:
            out["beam_width"] = BEAM_WIDTH
        if self.optimal:
            out["optimal_plans"] = OPTIMAL_CAP
            out["optimal_slack"] = OPTIMAL_SLACK
        return out

    def to_json(self) -> dict[str, Any]:
        """The settings as a JSON object (field name -> value)."""
        out = asdict(self)
        out["weights"] = dict(self.weights)
        out["public_goal"] = None if self.public_goal is None else list(self.public_goal)
        return out


#: the field names of :class:`ExpdSettings`
SETTING_NAMES: tuple[str, ...] = tuple(f.name for f in fields(ExpdSettings))

#: named settings: ``e3`` is E3's (θ only; ``--policies 2 --detours --improve --optimal``
#: with ``--weights theta=4``), ``e4`` E4's (β only, one policy), ``single`` FF-EXPD's
#: single search with the θ-only weights, ``default`` the command line's defaults
PRESETS: dict[str, ExpdSettings] = {
    "default": ExpdSettings(),
    "single": ExpdSettings(weights=THETA_ONLY),
    "e3": ExpdSettings(weights=THETA_ONLY, policies=2, detours=True, improve=True,
                       optimal=True),
    "e4": ExpdSettings(weights=BETA_ONLY, policies=1),
}


def preset(name: str) -> ExpdSettings:
    """The settings called ``name`` (:data:`PRESETS`); :class:`InputError` naming the
    choices otherwise."""
    try:
        return PRESETS[name]
    except KeyError:
        raise InputError(f"unknown preset {name!r}; choose from {', '.join(PRESETS)}") \
            from None


@dataclass(frozen=True)
class StageReport:
    """One stage of an FF-EXPD call: ``name`` (``ff``, ``search``, ``detours``, ``beam``,
    ``optimal``, ``improve``, ``guard``), whether it ``ran``, and ``note``: why it did not
    run or what it found (empty when there is nothing to say)."""

    name: str
    ran: bool
    note: str = ""

    def to_json(self) -> dict[str, Any]:
        return {"name": self.name, "ran": self.ran, "note": self.note}


#: why a call stopped (:attr:`ExpdReport.stopped`)
STOPPED = ("done", "time limit", "node limit", "no plan")


@dataclass(frozen=True)
class ExpdReport:
    """What FF-EXPD says besides its plan.

    What the search used: ``weights`` (negated for the obfuscating objective),
    ``h_cost``, ``suffix``, ``lookahead``, ``policies``, ``fallback_lookahead`` (a
    completion the task cannot have falls back to the relaxed one; the anytime planner
    reports that as a stage note) and ``objective``; ``settings``: the settings asked for
    (None for a direct :func:`explicable.synthesis.ff_expd.solve` call).

    The anytime planner's (:func:`explicable.synthesis.anytime.plan`): ``stage``: which
    stage produced the returned plan (``ff``: FF's plan, the first answer or a guard's
    fallback; ``search``: FF-EXPD's first search; ``detours``, ``beam``, ``optimal``: a
    plan of the final choice); ``stopped``: why the call stopped (one of
    :data:`STOPPED`); ``stages``: every stage asked for, run or not, with notes;
    ``warnings``: what the user should know (a model unsure of the task, a stage that could
    not run); ``predicted``: the returned plan's ``(θ̂, β̂)``, ``ff_predicted``: FF's
    plan's; ``guard``: why FF's plan replaced the search's (empty: it did not);
    ``ff_cost``, ``ff_length``: FF's plan's.

    The search's: ``chosen`` (the final choice's index, 0 the first search),
    ``alternatives`` (its further plans), ``candidates_predicted`` (each plan's predicted
    measure, None when over the bound), ``select_ratio``, ``improved`` (per plan, or for the
    one plan, the improvement's rounds that changed it), ``improve_candidates``,
    ``improve_predicted`` (the improvement's candidates and predicted measure before and
    after), ``beam`` (whether the beam found a plan within the bound), ``optimal`` (the
    optimal cost, bound, plans labelled and whether the cap stopped them; None when there
    is no graph of those plans), ``optimal_ran``; the obfuscating guard's ``length_bound``
    and ``obfuscation_guard`` (``kept`` or ``ff``); ``setup_s`` (the evaluator's set-up) and
    ``fallback`` (whether FF's complete fallback search ran)."""

    weights: Mapping[str, float]
    h_cost: str
    suffix: str
    lookahead: bool
    policies: int
    fallback_lookahead: bool
    objective: str = "explicable"
    settings: ExpdSettings | None = None
    stage: str = "search"
    stopped: str = "done"
    stages: tuple[StageReport, ...] = ()
    warnings: tuple[str, ...] = ()
    predicted: tuple[float, float] | None = None
    ff_predicted: tuple[float, float] | None = None
    guard: str = ""
    ff_cost: float | None = None
    ff_length: int | None = None
    chosen: int | None = None
    alternatives: int | None = None
    candidates_predicted: tuple[float | None, ...] | None = None
    select_ratio: float | None = None
    improved: tuple[int, ...] | int | None = None
    improve_candidates: int | None = None
    improve_predicted: tuple[float, float] | None = None
    beam: bool | None = None
    optimal: Mapping[str, Any] | None = None
    optimal_ran: bool = False
    length_bound: int | None = None
    obfuscation_guard: str | None = None
    setup_s: float = 0.0
    fallback: bool = False

    def with_(self, **changes: Any) -> ExpdReport:
        """A copy with ``changes``."""
        return replace(self, **changes)

    def comments(self) -> list[str]:
        """Nothing: FF-EXPD's plan needs no comment lines (its warnings go to stderr)."""
        return []

    def to_json(self) -> dict[str, Any]:
        """What ``plan --json`` prints of the report: the settings used, ``stage``,
        ``stopped``, ``stages``, ``warnings``, ``predicted_theta``/``predicted_beta`` (and
        FF's plan's), the guard, and the search's numbers that apply."""
        def r(x: float | None) -> float | None:
            return None if x is None else round(x, 6)

        out: dict[str, Any] = {
            "weights": dict(self.weights), "h_cost": self.h_cost, "suffix": self.suffix,
            "lookahead": self.lookahead, "policies": self.policies,
            "fallback_lookahead": self.fallback_lookahead, "objective": self.objective,
            "stage": self.stage, "stopped": self.stopped,
            "stages": [s.to_json() for s in self.stages], "warnings": list(self.warnings),
            "predicted_theta": r(self.predicted[0]) if self.predicted else None,
            "predicted_beta": r(self.predicted[1]) if self.predicted else None,
            "ff_predicted_theta": r(self.ff_predicted[0]) if self.ff_predicted else None,
            "ff_predicted_beta": r(self.ff_predicted[1]) if self.ff_predicted else None,
            "guard": self.guard or None, "ff_cost": self.ff_cost, "ff_length": self.ff_length,
        }
        for key in ("chosen", "alternatives", "improved", "beam", "length_bound"):
            value = getattr(self, key)
            if value is not None:
                out[key] = list(value) if isinstance(value, tuple) else value
        if self.optimal_ran:
            out["optimal"] = None if self.optimal is None else dict(self.optimal)
        if self.obfuscation_guard is not None:
            out["obfuscation_guard"] = self.obfuscation_guard
        return out


def stage_names(stages: Sequence[StageReport], ran: bool) -> list[str]:
    """The names of ``stages`` that ran (``ran=True``) or did not."""
    return [s.name for s in stages if s.ran == ran]
