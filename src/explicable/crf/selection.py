"""Choosing the feature set, the regularisation and the use of several annotators by
cross-validation on the user's own labels (``LabelModel(features="auto")``).

The data are *plans*, each with one label sequence per annotator (one for a single
annotator). A :class:`Setting` is a feature set (given as key prefixes to drop from the
richest items, so the features are extracted once), ``(c1, c2)`` and how several
annotators are used: ``all`` (every annotator's sequence is a training sequence) or
``majority`` (one sequence per plan: the per-step majority, ties to the label that sorts
first). The score of a setting is the pooled label accuracy of its held-out predictions
against *every* annotator's labels of the held-out plans -- the agreement with a random
person, which the per-step majority maximises, so "predict what most people would say"
is what is rewarded. Folds are seeded and keep all of a plan's sequences together.

:func:`choose_setting` searches in stages, each trying a few settings around the best so
far: the feature sets (at the first regularisation), then the regularisations of the chosen
set, then (with several annotators) the annotator modes; ties go to the earlier setting.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from joblib import Parallel, delayed

from explicable.crf.decode import Item
from explicable.crf.sequence import SequenceCRF
from explicable.crf.tuning import fold_ids

#: the annotator modes
MODES = ("all", "majority")
#: the (c1, c2) points tried for the chosen feature set
REG_GRID: tuple[tuple[float, float], ...] = ((0.05, 0.01), (0.2, 0.01))
#: L-BFGS iterations of each fold's fit
CV_ITERATIONS = 30
#: the most plans the search uses (a seeded sample beyond)
MAX_PLANS = 120


@dataclass(frozen=True)
class Setting:
    """One point of the search (module docstring)."""

    features: str
    drop: tuple[str, ...]
    c1: float
    c2: float
    mode: str = "all"

    def to_json(self) -> dict[str, Any]:
        return {"features": self.features, "c1": self.c1, "c2": self.c2, "mode": self.mode}


@dataclass(frozen=True)
class SettingChoice:
    """The chosen setting and the held-out accuracy of every setting tried."""

    best: Setting
    folds: int
    scores: tuple[tuple[Setting, float], ...]

    def to_json(self) -> dict[str, Any]:
        return {**self.best.to_json(), "folds": self.folds,
                "scores": [{**s.to_json(), "accuracy": a} for s, a in self.scores]}


def filter_items(items: Sequence[Item], drop: tuple[str, ...]) -> list[Item]:
    """``items`` without the features whose key starts with one of ``drop``."""
    if not drop:
        return list(items)
    return [{k: v for k, v in it.items() if not k.startswith(drop)} for it in items]


def majority_labels(seqs: Sequence[Sequence[str]]) -> list[str]:
    """The per-step majority of label sequences of one plan (ties: the key that sorts
    first)."""
    out = []
    for step in zip(*seqs, strict=True):
        votes = Counter(step)
        top = max(votes.values())
        out.append(min(k for k, v in votes.items() if v == top))
    return out


def training_sequences(items: Sequence[Sequence[Item]], labels: Sequence[Sequence[Sequence[str]]],
                       mode: str) -> tuple[list[Sequence[Item]], list[Sequence[str]]]:
    """The CRF's training sequences of plans (``labels[p]``: plan ``p``'s annotators')."""
    xs: list[Sequence[Item]] = []
    ys: list[Sequence[str]] = []
    for x, ls in zip(items, labels, strict=True):
        if mode == "majority" and len(ls) > 1:
            xs.append(x)
            ys.append(majority_labels(ls))
        else:
            for y in ls:
                xs.append(x)
                ys.append(y)
    return xs, ys


def _fold(items, labels, train, test, s: Setting, iterations: int) -> tuple[int, int]:
    """Hits and items of one fold; ``items`` are already filtered for ``s``."""
    xs, ys = training_sequences([items[i] for i in train], [labels[i] for i in train], s.mode)
    crf = SequenceCRF(c1=s.c1, c2=s.c2, max_iterations=iterations).fit(xs, ys)
    dec = crf.decoder_
    hits = total = 0
    for i in test:
        pred = dec.decode(items[i])
        for y in labels[i]:
            hits += sum(p == t for p, t in zip(pred, y, strict=True))
            total += len(y)
    return hits, total


def choose_setting(items: Sequence[Sequence[Item]], labels: Sequence[Sequence[Sequence[str]]],
                   feature_sets: Sequence[tuple[str, tuple[str, ...]]], k: int = 3,
                   seed: int = 0, n_jobs: int = 1, iterations: int = CV_ITERATIONS,
                   max_plans: int | None = MAX_PLANS,
                   reg_grid: Sequence[tuple[float, float]] = REG_GRID,
                   modes: Sequence[str] = MODES) -> SettingChoice:
    """The best :class:`Setting` by ``k``-fold cross-validation (module docstring).

    ``items[p]`` are plan ``p``'s richest items, ``labels[p]`` its annotators' label-key
    sequences; ``feature_sets`` are ``(name, prefixes to drop)`` in order of preference.
    """
    n = len(items)
    if k < 2 or n < k:
        raise ValueError(f"{k}-fold cross-validation needs at least {max(k, 2)} plans, got {n}")
    import numpy as np

    plans = list(range(n))
    if max_plans is not None and n > max_plans:
        rng = np.random.default_rng(seed)
        plans = sorted(rng.choice(n, size=max_plans, replace=False).tolist())
    items = [items[p] for p in plans]
    labels = [labels[p] for p in plans]
    folds = fold_ids(len(items), k, seed + 1)
    members = [[i for i in range(len(items)) if folds[i] == f] for f in range(k)]
    splits = [([i for h in range(k) if h != f for i in members[h]], members[f])
              for f in range(k)]
    several = any(len(ls) > 1 for ls in labels)
    scores: dict[Setting, float] = {}

    filtered: dict[tuple[str, ...], list[list[Item]]] = {}

    def view(drop: tuple[str, ...]) -> list[list[Item]]:
        got = filtered.get(drop)
        if got is None:
            got = filtered[drop] = [filter_items(x, drop) for x in items]
        return got

    def run(settings: list[Setting]) -> None:
        todo = [s for s in settings if s not in scores]
        jobs = [(s, tr, te) for s in todo for tr, te in splits]
        if n_jobs == 1:
            got = [_fold(view(s.drop), labels, tr, te, s, iterations) for s, tr, te in jobs]
        else:
            got = Parallel(n_jobs=n_jobs)(delayed(_fold)(view(s.drop), labels, tr, te, s,
                                                         iterations)
                                          for s, tr, te in jobs)
        for j, s in enumerate(todo):
            part = got[j * k:(j + 1) * k]
            total = sum(t for _, t in part)
            scores[s] = sum(h for h, _ in part) / total if total else 0.0

    def best(settings: list[Setting]) -> Setting:
        return max(settings, key=lambda s: (scores[s], -settings.index(s)))

    c1, c2 = reg_grid[0]
    stage = [Setting(name, drop, c1, c2) for name, drop in feature_sets]
    run(stage)
    chosen = best(stage)
    stage = [replace(chosen, c1=a, c2=b) for a, b in reg_grid]
    run(stage)
    chosen = best(stage)
    if several and len(modes) > 1:
        stage = [replace(chosen, mode=m) for m in modes]
        run(stage)
        chosen = best(stage)
    return SettingChoice(chosen, k, tuple(scores.items()))
