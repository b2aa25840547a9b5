"""What the experiments share: shipping a trained model to workers, and the rover steps
(plan a scenario with FF or FF-EXPD, label a plan with the simulated human, predict its
measures with the model).

A :class:`ModelRef` is the bytes of a saved :class:`explicable.crf.estimator.LabelModel`; it pickles
cheaply and each worker process loads it once (cached by its digest), so the same trained
model serves every task of a run on joblib's processes or a Dask cluster alike.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover_human import label_plan
from explicable.domains.rover.scenario import TASKS, problem_pddl, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.features.cache import clear_caches
from explicable.heuristics.exact import forget_axiom_memos
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record
from explicable.search import ff
from explicable.synthesis import ff_expd, improve

#: the features of every model of a reproduce run
FEATURES = ("plan", "progress")

#: loaded models of this process, by digest
_LOADED: dict[str, Any] = {}


@dataclass(frozen=True)
class ModelRef:
    """A trained model as the bytes of its saved file (picklable, loads once a process)."""

    data: bytes
    digest: str

    @classmethod
    def from_model(cls, model: Any) -> ModelRef:
        """Save ``model`` (``model.save(path)``) and keep the file's bytes."""
        with tempfile.TemporaryDirectory(prefix="explicable-model-") as tmp:
            path = Path(tmp) / "model"
            model.save(path)
            data = path.read_bytes()
        ref = cls(data, hashlib.sha256(data).hexdigest())
        _LOADED.setdefault(ref.digest, model)
        return ref

    @classmethod
    def from_file(cls, path: str | Path) -> ModelRef:
        data = Path(path).read_bytes()
        return cls(data, hashlib.sha256(data).hexdigest())

    def get(self) -> Any:
        """The model (``LabelModel.load`` of the bytes, once per process)."""
        model = _LOADED.get(self.digest)
        if model is None:
            fd, tmp = tempfile.mkstemp(prefix="explicable-model-")
            try:
                with os.fdopen(fd, "wb") as fh:
                    fh.write(self.data)
                model = LabelModel.load(tmp)
            finally:
                Path(tmp).unlink(missing_ok=True)
            _LOADED[self.digest] = model
        return model

    def __repr__(self) -> str:  # keep logs short
        return f"ModelRef({self.digest[:12]}, {len(self.data)} bytes)"


def measures(labels: Sequence[LabelPair]) -> tuple[float, float]:
    """``(θ, β)`` of a label sequence."""
    return theta(labels), beta(labels)


def predicted(model: Any, record: Record) -> tuple[float, float]:
    """``(θ̂, β̂)``: the measures of the model's labelling of ``record``'s plan."""
    out = model.predict_measures(record)
    if isinstance(out, dict):
        return float(out["theta"]), float(out["beta"])
    t, b = out[0], out[1]
    return float(t), float(b)


class CachedPredictions:
    """A model whose ``predict_measures`` runs once per record id (EXPD-SELECT by θ̂ and by
    β̂ over the same candidates), timing the model's work in ``time_s``."""

    def __init__(self, model: Any):
        self.model = model
        self.cache: dict[str, tuple[float, float]] = {}
        self.time_s = 0.0

    def predict_measures(self, record: Record) -> tuple[float, float]:
        if record.id not in self.cache:
            t0 = time.perf_counter()
            self.cache[record.id] = predicted(self.model, record)
            self.time_s += time.perf_counter() - t0
        return self.cache[record.id]


def needed_plans(task: Any, plans: Sequence[Sequence[str]]) -> list[int]:
    """The indices of ``plans`` (valid for ``task``) without a removable action
    (:func:`explicable.synthesis.improve.removable`): top-k + EXPD-SELECT's candidates. The
    model is trained on FF's plans, which never hold an action the plan does not need, and
    labels such actions (a second ``observe`` of a cell, a visit of a cell no goal names)
    as explicable: among K*'s plans within 1.25× it would choose them (docs/results.md,
    "Selection").
    A cost-optimal plan has no removable action (actions cost at least 1), so the
    optimal candidates stay."""
    return [i for i, p in enumerate(plans)
            if improve.removable(task, task.plan_operators(p)) is None]


def near_rung(res: Any, optimal: int, candidates: int, best_of: Any, measured: Any
              ) -> dict[str, Any]:
    """The oracle ladder's 1.25× rung of one problem from K*'s plans ``res`` (a
    :class:`~explicable.search.kstar.TopPlans`, cheapest first, its first
    ``optimal`` plans optimal): the best ground truth over the cheapest ``candidates`` plans
    and every optimal one, by θ and by β, each with its cost ratio to the optimal cost, and
    whether K* had more plans than were looked at (``measured(i)``: plan ``i``'s (θ, β);
    ``best_of(indices, m)``: the index best by measure ``m``, ties the cheapest)."""
    near = range(max(optimal, min(candidates, len(res.plans))))
    out: dict[str, Any] = {"oracle_q125_plans": len(near),
                           "oracle_q125_capped": len(near) < len(res.plans) or not res.complete}
    for m, name in ((0, "theta"), (1, "beta")):
        i = best_of(near, m)
        out[f"oracle_q125_{name}"] = measured(i)[m]
        out[f"oracle_q125_{name}_cost_ratio"] = res.costs[i] / res.costs[0]
    return out


def fresh_problem() -> None:
    """Forget what earlier work on the current problem left in the per-problem caches
    (the exact distance tables of its goals, the feature summaries of its states, FF-EXPD's
    split estimators and rollout tables), before a timed planner call: each planner's time
    is then that of a first call on the problem, as ``explicable plan`` makes it, rather
    than of a call after the experiment's keep test, oracle or other planners labelled its
    states (E4's FF-EXPD after E3's took a third of its time on a fresh problem). What
    depends only on the domain's operators stays, as in any run over problems of one
    domain."""
    clear_caches(problems_only=True)
    ff_expd.forget_problems()
    forget_axiom_memos()


# --------------------------------------------------------------------------- rover

def rover_record(scenario: Any, plan: Sequence[str], rid: str) -> Record:
    """An unlabelled dataset record of a rover plan for ``scenario`` (goal ``G'``)."""
    return Record(id=rid, domain="rover", plan=list(plan), tasks=list(TASKS),
                  problem=problem_pddl(scenario), scenario=scenario.to_json(),
                  public_goal=public_goal(scenario), labels=None, source=None)


def rover_truth(scenario: Any, plan: Sequence[str]) -> tuple[float, float]:
    """Ground-truth ``(θ, β)`` of a rover plan: the simulated human's labels (spec 3.2)."""
    return measures(label_plan(scenario, list(plan)))


def rover_task(scenario: Any) -> Any:
    """The grounded task of ``scenario`` with the agent's goal ``G'``."""
    return scenario_task(scenario, "agent")


def ff_plan(task: Any, time_limit: float | None = None) -> Any:
    """FF's :class:`~explicable.search.common.SearchResult` for ``task``."""
    return ff.solve(task, time_limit=time_limit)


def expd_weights(name: str) -> dict[str, float]:
    """FF-EXPD's weights: ``theta`` (θ only, E3), ``beta`` (β only, E4) or ``default``
    (:mod:`explicable.synthesis.ff_expd`'s documented default, E6)."""
    table = {"theta": ff_expd.THETA_ONLY, "beta": ff_expd.BETA_ONLY,
             "default": ff_expd.DEFAULT_WEIGHTS}
    return dict(table[name])


def expd_plan(task: Any, model: Any, public_goal: Sequence[str], weights: dict[str, float],
              time_limit: float | None, node_limit: int | None = None,
              lookahead: bool = True, policies: int = 1, fallback_lookahead: bool = False,
              alternatives: Sequence[Mapping[str, float]] = (), improve_rounds: int = 0,
              beam_width: int = 0, optimal_plans: int = 0, optimal_slack: float = 0) -> Any:
    """FF-EXPD's :class:`~explicable.search.common.SearchResult` for ``task``
    (``alternatives``: :func:`explicable.synthesis.ff_expd.solve`'s final choice;
    ``improve_rounds``: its plan improvement, :mod:`explicable.synthesis.improve`;
    ``beam_width``: its beam search, :mod:`explicable.synthesis.beam`;
    ``optimal_plans``, ``optimal_slack``: its choice among the plans within that slack of
    the optimal cost, :mod:`explicable.synthesis.optimal`)."""
    return ff_expd.solve(task, model, list(public_goal), weights=dict(weights),
                         time_limit=time_limit, node_limit=node_limit, lookahead=lookahead,
                         policies=policies, fallback_lookahead=fallback_lookahead,
                         alternatives=alternatives, improve_rounds=improve_rounds,
                         beam_width=beam_width, optimal_plans=optimal_plans,
                         optimal_slack=optimal_slack)


def plan_names(result: Any) -> list[str] | None:
    """The plan of a search result as PDDL strings (None when there is none)."""
    if result.plan is None:
        return None
    return [op if isinstance(op, str) else op.name for op in result.plan]


def rounded(x: float | None, digits: int = 6) -> float | None:
    """``x`` rounded for the results file (None stays None)."""
    return None if x is None else round(float(x), digits)


def significant(p: float | None, digits: int = 4) -> float | None:
    """``p`` to ``digits`` significant digits (p values: tiny ones stay non-zero)."""
    return None if p is None else float(f"{float(p):.{digits}g}")
