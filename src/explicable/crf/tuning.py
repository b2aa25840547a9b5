"""Choosing the CRF's L1/L2 regularisation (``c1``/``c2``) on the training set.

:func:`choose_regularization` tries a small grid by ``k`` seeded folds (sequences of one
record stay in one fold) and scores each point by the exact label accuracy of the
held-out items (the share of items whose predicted label pair equals the true one, pooled
over the folds). Accuracy is the natural target of a CRF and it is what experiment E1
reports; θ and β follow from the labels, and a per-plan θ/β error is too coarse to separate
grid points on small data.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pycrfsuite
from joblib import Parallel, delayed

from explicable.crf.decode import Item
from explicable.crf.sequence import SequenceCRF

#: the default ``(c1, c2)`` grid of :func:`choose_regularization`
DEFAULT_GRID: tuple[tuple[float, float], ...] = (
    (0.0, 0.01), (0.05, 0.01), (0.2, 0.01), (0.05, 0.1),
)
#: L-BFGS iterations of each fold's fit: the grid is ranked on shorter fits than the
#: final model's
CV_MAX_ITERATIONS = 50


@dataclass(frozen=True)
class RegularizationChoice:
    """The outcome of :func:`choose_regularization`: the chosen ``(c1, c2)`` and the pooled
    held-out label accuracy of each grid point (in grid order)."""

    c1: float
    c2: float
    folds: int
    scores: tuple[tuple[float, float, float], ...]

    def to_json(self) -> dict[str, Any]:
        """The model file's ``cross_validation`` entry."""
        return {"c1": self.c1, "c2": self.c2, "folds": self.folds,
                "scores": [{"c1": a, "c2": b, "accuracy": s} for a, b, s in self.scores]}


def fold_ids(n_groups: int, k: int, seed: int) -> np.ndarray:
    """Fold number (``0..k-1``) of each of ``n_groups`` groups: a seeded permutation dealt
    round-robin, so fold sizes differ by at most one."""
    perm = np.random.default_rng(seed).permutation(n_groups)
    folds = np.empty(n_groups, dtype=np.intp)
    folds[perm] = np.arange(n_groups) % k
    return folds


def _fold_score(xseqs: Sequence[Sequence[Item]], yseqs: Sequence[Sequence[str]],
                train_idx: Sequence[int], test_idx: Sequence[int], c1: float, c2: float,
                params: dict[str, Any], packed: Sequence[Any] | None = None
                ) -> tuple[int, int]:
    """The held-out hits and items of one fold's fit (``packed``: the sequences already
    as CRFsuite's ``ItemSequence``, made once for every fit of the serial search)."""
    crf = SequenceCRF(c1=c1, c2=c2, **params)
    train_x = packed if packed is not None else xseqs
    crf.fit([train_x[i] for i in train_idx], [yseqs[i] for i in train_idx])
    dec = crf.decoder_
    hits = total = 0
    for i in test_idx:
        pred = dec.decode(xseqs[i])
        hits += sum(p == t for p, t in zip(pred, yseqs[i], strict=True))
        total += len(pred)
    return hits, total


def choose_regularization(xseqs: Sequence[Sequence[Item]], yseqs: Sequence[Sequence[str]],
                   groups: Sequence[int] | None = None,
                   grid: Sequence[tuple[float, float]] = DEFAULT_GRID, k: int = 3,
                   seed: int = 0, n_jobs: int = 1, max_sequences: int | None = 400,
                   **params: Any) -> RegularizationChoice:
    """Choose ``(c1, c2)`` from ``grid`` by ``k``-fold cross-validation.

    ``groups[i]`` names the group of sequence ``i`` (sequences made from one record stay in
    one fold); by default each sequence is its own group. With more than ``max_sequences``
    groups, a seeded sample of that many groups is used (the grid's ranking is stable well
    before that and CV costs ``len(grid) · k`` trainings). The score is the pooled exact
    label accuracy on the held-out sequences; ties go to the earlier grid point.
    ``n_jobs > 1`` trains the folds in parallel with joblib (default serial). ``params``
    go to :class:`SequenceCRF` (default ``max_iterations=CV_MAX_ITERATIONS``: the grid is
    ranked on shorter fits than the final model's).
    """
    params.setdefault("max_iterations", CV_MAX_ITERATIONS)
    if not grid:
        raise ValueError("empty hyper-parameter grid")
    if groups is None:
        groups = list(range(len(xseqs)))
    names = sorted(set(groups))
    if k < 2 or len(names) < k:
        raise ValueError(f"{k}-fold cross-validation needs at least {max(k, 2)} groups, "
                         f"got {len(names)}")
    rng = np.random.default_rng(seed)
    if max_sequences is not None and len(names) > max_sequences:
        keep = set(rng.choice(len(names), size=max_sequences, replace=False).tolist())
        names = [g for i, g in enumerate(names) if i in keep]
    fold_of_group = dict(zip(names, fold_ids(len(names), k, seed + 1).tolist(), strict=True))
    members: list[list[int]] = [[] for _ in range(k)]
    for i, g in enumerate(groups):
        f = fold_of_group.get(g)
        if f is not None:
            members[f].append(i)
    # only the sampled sequences go to the fits (and to worker processes), re-indexed
    used = sorted(i for m in members for i in m)
    local = {i: j for j, i in enumerate(used)}
    xseqs = [xseqs[i] for i in used]
    yseqs = [yseqs[i] for i in used]
    members = [[local[i] for i in m] for m in members]
    jobs = []
    for c1, c2 in grid:
        for f in range(k):
            train = [i for h in range(k) if h != f for i in members[h]]
            jobs.append((c1, c2, train, members[f]))
    if n_jobs == 1:
        packed = [pycrfsuite.ItemSequence(x) for x in xseqs]  # converted once, not per fit
        results = [_fold_score(xseqs, yseqs, tr, te, c1, c2, params, packed)
                   for c1, c2, tr, te in jobs]
    else:
        results = Parallel(n_jobs=n_jobs)(
            delayed(_fold_score)(xseqs, yseqs, tr, te, c1, c2, params)
            for c1, c2, tr, te in jobs)
    scores = []
    for g, (c1, c2) in enumerate(grid):
        part = results[g * k:(g + 1) * k]
        hits = sum(h for h, _ in part)
        total = sum(t for _, t in part)
        scores.append((float(c1), float(c2), hits / total if total else 0.0))
    best = max(range(len(scores)), key=lambda i: (scores[i][2], -i))
    return RegularizationChoice(scores[best][0], scores[best][1], k, tuple(scores))
