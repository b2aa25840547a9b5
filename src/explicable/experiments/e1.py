"""E1: how well the learned model predicts θ and β (spec section 7).

Train on ``train_n`` rover plans with 1-3 hidden goals; for each maximum number of hidden
goals ``k`` test on ``test_n`` fresh plans with 1..k hidden goals. Per ``k``: the mean and
standard deviation (sample, ``ddof=1``) over the test plans of the ratios ``θ̂/θ*`` and
``β̂/β*`` (a plan whose ground-truth value is 0 is left out of that ratio and counted in
``n_skipped``) and the exact label-pair accuracy (share of the items ``a_0 … a_N`` whose
predicted pair equals the true one).

The ablation trains the same data with other feature configurations (default: the paper's
plan features alone, and plan + the relaxed-only progress features) and adds their numbers
to each row as ``ablation_<name>_<key>``.

:func:`run_e1` is pure: data in (a generator function, seeded), rows out.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate as rover_generate
from explicable.experiments import plots
from explicable.experiments.common import FEATURES
from explicable.experiments.protocol import Context, Outcome, Row, Section
from explicable.experiments.report import fmt, table
from explicable.experiments.runner import Settings, task_seed
from explicable.experiments.schema import E1_KEYS
from explicable.features import tail_augmenter
from explicable.labels.measures import beta, theta
from explicable.labels.records import Record

#: the keys of one E1 row of the results schema (interfaces.md)
KEYS = E1_KEYS
#: the paper's result (spec section 7)
PAPER = ("ratios θ_CRF/θ* and β_CRF/β* generally within 50-150 %, flat in k "
         "(train 1,000 plans with 1-3 hidden goals; 100 test plans per k = 1..6).")

Generator = Callable[..., list[Record]]


def _rover_generate(count: int, max_hidden: int, min_hidden: int, seed: int) -> list[Record]:
    return rover_generate(count, max_hidden=max_hidden, min_hidden=min_hidden, seed=seed)


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    a = np.asarray(values, dtype=float)
    return float(a.mean()), float(a.std(ddof=1)) if len(a) > 1 else 0.0


def evaluate(model: Any, records: Sequence[Record]) -> dict[str, Any]:
    """E1's numbers of one model on labelled test records (``k`` not included)."""
    t_ratios: list[float] = []
    b_ratios: list[float] = []
    skipped = hits = total = 0
    for r in records:
        pred = model.predict_one(r)
        truth = r.labels
        hits += sum(p == t for p, t in zip(pred, truth, strict=True))
        total += len(truth)
        t_true, b_true = theta(truth), beta(truth)
        skip = False
        if t_true > 0:
            t_ratios.append(theta(pred) / t_true)
        else:
            skip = True
        if b_true > 0:
            b_ratios.append(beta(pred) / b_true)
        else:
            skip = True
        skipped += skip
    tm, ts = _stats(t_ratios)
    bm, bs = _stats(b_ratios)
    return {"n": len(records), "n_skipped": skipped, "theta_ratio_mean": tm,
            "theta_ratio_std": ts, "beta_ratio_mean": bm, "beta_ratio_std": bs,
            "label_accuracy": hits / total if total else None}


def _slug(config: str) -> str:
    return config.replace(",", "_").replace(".", "_")


def train_model(records: Sequence[Record], features: str, seed: int, cv: bool = True,
                augment: int = 1) -> LabelModel:
    """A :class:`~explicable.crf.estimator.LabelModel` fitted on ``records`` (with the
    state-free tail augmentation of :func:`explicable.features.tail_augmenter`)."""
    model = LabelModel(features=features, cv=cv, seed=seed)
    aug = tail_augmenter(features, copies=augment, seed=seed) if augment else None
    return model.fit(records, augment=aug)


def run_e1(train_n: int = 1000, test_n: int = 100, ks: Iterable[int] = range(1, 7),
           features: str | Sequence[str] = "plan,progress", seed: int = 0,
           ablation: Sequence[str] = ("plan", "plan,progress.relaxed"),
           generate: Generator | None = None, cv: bool = True, augment: int = 1
           ) -> list[dict[str, Any]]:
    """The rows of E1, one per ``k`` (keys :data:`KEYS`, plus ``features`` and the
    ablation's ``ablation_<config>_<key>``). ``generate(count, max_hidden, min_hidden,
    seed)`` makes labelled plans (default: the rover generator)."""
    gen = generate or _rover_generate
    feats = features if isinstance(features, str) else ",".join(features)
    ks = list(ks)
    train = gen(train_n, max_hidden=3, min_hidden=1, seed=seed)
    tests = {k: gen(test_n, max_hidden=k, min_hidden=1, seed=seed + 1000 + k) for k in ks}
    configs = [feats] + [c for c in ablation if c != feats]
    results: dict[str, dict[int, dict[str, Any]]] = {}
    for cfg in configs:
        model = train_model(train, cfg, seed, cv=cv, augment=augment)
        results[cfg] = {k: evaluate(model, tests[k]) for k in ks}
    rows = []
    for k in ks:
        row: dict[str, Any] = {"k": k, **results[feats][k], "features": feats}
        for cfg in configs[1:]:
            for key, v in results[cfg][k].items():
                if key not in ("n",):
                    row[f"ablation_{_slug(cfg)}_{key}"] = v
        rows.append(row)
    return rows


def e1_rows(settings: Settings) -> list[Row]:
    """E1's preparation: :func:`run_e1` at the run's sizes (it trains its own models)."""
    sz = settings.sizes
    kw = {} if sz.e1_ablation else {"ablation": ()}
    return run_e1(sz.e1_train, sz.e1_test, list(sz.ks), ",".join(FEATURES),
                  task_seed(settings.seed, "E1", 0), cv=sz.cv, **kw)


def shares_model(settings: Settings) -> bool:
    """Whether E1 measures the rover model of E2-E5 instead of training its own: when
    ``e1_shared_model`` is set (the quick run) and that model is trained as E1's would be
    (as many plans, 1-3 hidden goals, the same features and cross-validation), without
    the ablation (which trains on E1's own plans)."""
    sz = settings.sizes
    return (sz.e1_shared_model and sz.model_train == sz.e1_train
            and sz.model_max_hidden == sz.e1_train_max_hidden == 3 and not sz.e1_ablation)


def shared_row(item: tuple[int, Settings, Any], seed: int) -> Row:
    """One ``k`` of E1 with a given model (:func:`shares_model`): its test plans as
    :func:`run_e1` draws them."""
    k, settings, ref = item
    sz = settings.sizes
    base = task_seed(settings.seed, "E1", 0)
    tests = _rover_generate(sz.e1_test, max_hidden=k, min_hidden=1, seed=base + 1000 + k)
    return {"k": k, **evaluate(ref.get(), tests), "features": ",".join(FEATURES)}


def report_lines(rows: Sequence[Row]) -> list[str]:
    """E1's report: the table of rows and how many mean ratios are within 50-150 %."""
    out = table(["k", "n", "skipped", "θ ratio (mean ± std)", "β ratio (mean ± std)",
                  "label accuracy"],
                 [[str(r["k"]), str(r["n"]), str(r["n_skipped"]),
                   f"{fmt(r['theta_ratio_mean'])} ± {fmt(r['theta_ratio_std'])}",
                   f"{fmt(r['beta_ratio_mean'])} ± {fmt(r['beta_ratio_std'])}",
                   fmt(r["label_accuracy"])] for r in rows])
    inside = [r for r in rows if all(
        r[f"{m}_ratio_mean"] is not None and 0.5 <= r[f"{m}_ratio_mean"] <= 1.5
        for m in ("theta", "beta"))]
    out += ["", f"Mean ratios within 50-150 % at {len(inside)} of {len(rows)} values of k."]
    return out


class E1:
    """E1 in ``explicable reproduce`` (:class:`~explicable.experiments.protocol.Experiment`):
    the long part runs as the preparation ``E1``, beside the models."""

    names = ("E1",)
    description = "prediction"
    schema = {"E1": (KEYS, True)}
    implies: Mapping[str, str] = {}
    preparations = {"E1": e1_rows}

    def needs(self, names: tuple[str, ...]) -> tuple[str, ...]:
        return ("E1",)

    def needs_for(self, names: tuple[str, ...], settings: Settings) -> tuple[str, ...]:
        """:meth:`needs` at these settings: the rover model instead of E1's own
        training when :func:`shares_model`."""
        return ("rover model",) if shares_model(settings) else ("E1",)

    def run(self, ctx: Context) -> Outcome:
        if "E1" in ctx.prepared:
            rows = ctx.prepared["E1"]
        else:
            ref = ctx.prepared["rover model"]
            rows = ctx.executor.map(shared_row, [(k, ctx.settings, ref)
                                                 for k in ctx.settings.sizes.ks],
                                    "E1-shared", "E1")
        info = {"E1": {"model": "own" if "E1" in ctx.prepared else "rover model"}}
        return Outcome(results={"E1": [{k: r.get(k) for k in KEYS} for r in rows]},
                       tables={"e1": [dict(r) for r in rows]}, info=info)

    def plots(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
              names: tuple[str, ...], out: Path) -> dict[str, str]:
        plots.plot_e1(results["E1"], out / "e1.png")
        return {"E1": "e1.png"}

    def sections(self, results: Mapping[str, Any], info: Mapping[str, Mapping[str, Any]],
                 names: tuple[str, ...]) -> list[Section]:
        lines = report_lines(results["E1"])
        if info.get("E1", {}).get("model") == "rover model":
            lines += ["", "The model is E2-E5's rover model (trained the same way as E1's "
                      "own: as many plans with 1-3 hidden goals, the same features), not "
                      "one trained for E1 alone (`e1_shared_model`, the quick run)."]
        return [Section("E1", "E1 — prediction of θ and β by the learned model", PAPER,
                        lines)]


EXPERIMENT = E1()
