"""The learned labelling model: a linear-chain CRF (python-crfsuite), spec section 5.

Three layers:

* :class:`SequenceCRF` -- a thin estimator around ``pycrfsuite.Trainer``/``Tagger``: item
  sequences in, label-key sequences out, the CRFsuite model file kept as bytes.
* :func:`cross_validate` -- picks L1/L2 (``c1``/``c2``) on the training set: a small grid,
  ``k`` seeded folds, scored by the exact label accuracy of the held-out items (the share of
  items whose predicted label pair equals the true one, pooled over the folds). Accuracy is
  the natural target of a CRF and it is what experiment E1 reports; θ and β follow from the
  labels, and a per-plan θ/β error is too coarse to separate grid points on small data.
* :class:`LabelModel` -- what users see: ``fit(records)``, ``predict(record)``,
  ``predict_measures(record)``, ``save(path)``/``LabelModel.load(path)`` (one JSON file that
  also records the task vocabulary, the feature configuration, the label alphabet and the
  hyper-parameters).

Decoding uses :class:`explicable.crf.decode.ViterbiDecoder` (numpy, identical labels to
CRFsuite's own tagger, plus the incremental prefix API that FF-EXPD needs).
"""

from __future__ import annotations

import base64
import hashlib
import json
import os
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pycrfsuite

from explicable.crf.decode import Item, ModelFormatError, ViterbiDecoder
from explicable.errors import InputError
from explicable.fileio import atomic_write_text
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record

#: ``{"format": FORMAT, "version": VERSION, ...}`` identifies a model file
FORMAT = "explicable-crf-model"
VERSION = 1

#: hyper-parameters used when cross-validation is off (or the data are too few for it)
DEFAULT_C1 = 0.05
DEFAULT_C2 = 0.01

#: the default ``(c1, c2)`` grid of :func:`cross_validate`
DEFAULT_GRID: tuple[tuple[float, float], ...] = (
    (0.0, 0.01), (0.05, 0.01), (0.2, 0.01), (0.05, 0.1),
)

#: L-BFGS iterations of the final model and of each cross-validation fit (CRFsuite also
#: stops earlier when the objective improves by less than ``delta`` over 10 iterations)
MAX_ITERATIONS = 100
CV_MAX_ITERATIONS = 50

#: a featurizer turns a record into its items ``F_0 … F_N`` (one per label pair)
Featurizer = Callable[[Record], Sequence[Item]]

#: an augmenter gives extra training sequences for a record: called as
#: ``augment(record, items, labels)`` with the record's items and label pairs, it yields
#: ``(items, labels)`` pairs (labels as :class:`LabelPair` or key strings)
Augmenter = Callable[[Record, Sequence[Item], Sequence[LabelPair]],
                     Iterable[tuple[Sequence[Item], Sequence[LabelPair | str]]]]


# --------------------------------------------------------------------------------------
# SequenceCRF
# --------------------------------------------------------------------------------------

class SequenceCRF:
    """A linear-chain CRF trained by CRFsuite's L-BFGS.

    Items are feature dicts ``{attribute: value}`` or lists of attribute names (value 1);
    labels are strings (``LabelPair.key()``). Training is deterministic: the same
    sequences in the same order give the same model bytes.

    ``possible_transitions`` (default on) gives every label bigram a weight, so the model
    can learn that an unseen bigram is unlikely (with it off, unseen bigrams score 0, more
    than a bigram learnt to be rare). ``possible_states`` (default off) would add a weight
    for every attribute x label pair, which multiplies the model size by the alphabet size
    for little gain with L1/L2 regularisation.
    """

    def __init__(self, c1: float = DEFAULT_C1, c2: float = DEFAULT_C2,
                 max_iterations: int = MAX_ITERATIONS, possible_transitions: bool = True,
                 possible_states: bool = False, epsilon: float = 1e-5):
        if c1 < 0 or c2 < 0:
            raise ValueError("c1 and c2 must be >= 0")
        if max_iterations < 1:
            raise ValueError("max_iterations must be >= 1")
        self.c1 = float(c1)
        self.c2 = float(c2)
        self.max_iterations = int(max_iterations)
        self.possible_transitions = bool(possible_transitions)
        self.possible_states = bool(possible_states)
        self.epsilon = float(epsilon)
        self._model: bytes | None = None
        self._tagger: pycrfsuite.Tagger | None = None
        self._decoder: ViterbiDecoder | None = None

    def params(self) -> dict[str, Any]:
        """The hyper-parameters, JSON-ready."""
        return {"c1": self.c1, "c2": self.c2, "max_iterations": self.max_iterations,
                "possible_transitions": self.possible_transitions,
                "possible_states": self.possible_states, "epsilon": self.epsilon}

    def fit(self, xseqs: Sequence[Sequence[Item]], yseqs: Sequence[Sequence[str]]) -> SequenceCRF:
        """Train on item sequences and their label sequences (equal lengths)."""
        if len(xseqs) != len(yseqs):
            raise ValueError(f"{len(xseqs)} item sequences but {len(yseqs)} label sequences")
        if not xseqs:
            raise ValueError("no training sequences")
        trainer = pycrfsuite.Trainer(algorithm="lbfgs", verbose=False)
        trainer.set_params({
            "c1": self.c1, "c2": self.c2, "max_iterations": self.max_iterations,
            "epsilon": self.epsilon,
            "feature.possible_transitions": self.possible_transitions,
            "feature.possible_states": self.possible_states,
        })
        for i, (x, y) in enumerate(zip(xseqs, yseqs, strict=True)):
            if len(x) != len(y) or not y:
                raise ValueError(f"sequence {i}: {len(x)} items but {len(y)} labels"
                                 if len(x) != len(y) else f"sequence {i} is empty")
            trainer.append(x if isinstance(x, pycrfsuite.ItemSequence)
                           else pycrfsuite.ItemSequence(x), list(y))
        with tempfile.TemporaryDirectory(prefix="explicable-crf-") as tmp:
            path = os.path.join(tmp, "model.crfsuite")
            trainer.train(path)
            data = Path(path).read_bytes()
        self._set_model(data)
        return self

    def _set_model(self, data: bytes) -> None:
        decoder = ViterbiDecoder.from_model_bytes(data)   # checks the bytes first
        tagger = pycrfsuite.Tagger()
        tagger.open_inmemory(data)   # CRFsuite may read ``data`` in place: keep it alive
        self._model, self._tagger, self._decoder = data, tagger, decoder

    def _require(self) -> None:
        if self._model is None:
            raise RuntimeError("the CRF is not trained yet")

    @property
    def labels(self) -> tuple[str, ...]:
        """The label alphabet in CRFsuite's id order."""
        self._require()
        return self._decoder.labels  # type: ignore[union-attr]

    @property
    def decoder(self) -> ViterbiDecoder:
        """The numpy Viterbi decoder of this model."""
        self._require()
        return self._decoder  # type: ignore[return-value]

    def tag(self, xseq: Sequence[Item]) -> list[str]:
        """The Viterbi labels of one item sequence (CRFsuite's own tagger)."""
        self._require()
        return list(self._tagger.tag(xseq))  # type: ignore[union-attr]

    def to_bytes(self) -> bytes:
        """The CRFsuite model file's bytes."""
        self._require()
        return self._model  # type: ignore[return-value]

    @classmethod
    def from_bytes(cls, data: bytes, **params: Any) -> SequenceCRF:
        """A trained CRF from model bytes; :class:`ModelFormatError` when they are not a
        CRFsuite model."""
        crf = cls(**params)
        crf._set_model(bytes(data))
        return crf


# --------------------------------------------------------------------------------------
# Cross-validation
# --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class CVResult:
    """The outcome of :func:`cross_validate`: the chosen ``(c1, c2)`` and the pooled
    held-out label accuracy of each grid point (in grid order)."""

    c1: float
    c2: float
    folds: int
    scores: tuple[tuple[float, float, float], ...]

    def to_json(self) -> dict[str, Any]:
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
                params: dict[str, Any]) -> tuple[int, int]:
    crf = SequenceCRF(c1=c1, c2=c2, **params)
    crf.fit([xseqs[i] for i in train_idx], [yseqs[i] for i in train_idx])
    dec = crf.decoder
    hits = total = 0
    for i in test_idx:
        pred = dec.decode(xseqs[i])
        hits += sum(p == t for p, t in zip(pred, yseqs[i], strict=True))
        total += len(pred)
    return hits, total


def cross_validate(xseqs: Sequence[Sequence[Item]], yseqs: Sequence[Sequence[str]],
                   groups: Sequence[int] | None = None,
                   grid: Sequence[tuple[float, float]] = DEFAULT_GRID, k: int = 3,
                   seed: int = 0, n_jobs: int = 1, max_sequences: int | None = 400,
                   **params: Any) -> CVResult:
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
        results = [_fold_score(xseqs, yseqs, tr, te, c1, c2, params) for c1, c2, tr, te in jobs]
    else:
        from joblib import Parallel, delayed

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
    return CVResult(scores[best][0], scores[best][1], k, tuple(scores))


# --------------------------------------------------------------------------------------
# LabelModel
# --------------------------------------------------------------------------------------

def _canonical_features(features: str | Sequence[str]) -> str:
    parts = features.split(",") if isinstance(features, str) else list(features)
    out: list[str] = []
    for p in parts:
        if not isinstance(p, str):
            raise InputError(f"feature family names must be strings, not {p!r}")
        p = p.strip()
        if p and p not in out:
            out.append(p)
    if not out:
        raise InputError("no feature families given (e.g. --features plan,progress)")
    return ",".join(out)


def _default_featurizer(model: LabelModel) -> Featurizer:
    def featurize(record: Record) -> Sequence[Item]:
        from explicable.features import extract_sequence

        return extract_sequence(record, model.features, base_dir=model.base_dir)

    return featurize


def _extract_chunk(records: Sequence[Record], features: str, base_dir: str | Path | None,
                   augment: Augmenter | None) -> list[tuple[list[Item], list]]:
    """Items of a chunk of records and their augmented sequences (run in a worker process
    by :meth:`LabelModel.fit`)."""
    from explicable.features import extract_sequence

    out = []
    for r in records:
        items = list(extract_sequence(r, features, base_dir=base_dir))
        extra = []
        if augment is not None and r.labels is not None and len(items) == len(r.labels):
            extra = [(list(ax), list(ay)) for ax, ay in augment(r, items, r.labels)]
        out.append((items, extra))
    return out


@lru_cache(maxsize=4096)
def _label_pair(key: str) -> LabelPair:
    """:meth:`LabelPair.from_key`, memoised (label pairs are immutable)."""
    return LabelPair.from_key(key)


class LabelModel:
    """The learned labelling scheme: features of a plan -> label pairs -> θ̂, β̂.

    ``LabelModel(features="plan,progress", c1=None, c2=None, cv=True, seed=0)``: ``c1``/``c2``
    left ``None`` are chosen by :func:`cross_validate` on the training set (``cv=False``:
    :data:`DEFAULT_C1`/:data:`DEFAULT_C2`). ``featurizer`` (record -> items ``F_0 … F_N``)
    defaults to ``explicable.features.extract_sequence(record, features, base_dir=...)``
    (set :attr:`base_dir` to the dataset's folder for records naming their domain file by
    a relative path); a custom one is not saved with the model, so pass it again to
    :meth:`load`.
    """

    def __init__(self, features: str | Sequence[str] = "plan,progress",
                 c1: float | None = None, c2: float | None = None, cv: bool = True,
                 seed: int = 0, folds: int = 3, grid: Sequence[tuple[float, float]] = DEFAULT_GRID,
                 max_iterations: int = MAX_ITERATIONS, cv_max_iterations: int = CV_MAX_ITERATIONS,
                 n_jobs: int = 1,
                 featurizer: Featurizer | None = None):
        for name, v in (("c1", c1), ("c2", c2)):
            if v is not None and (not isinstance(v, int | float) or v < 0):
                raise InputError(f"{name} must be a number >= 0, not {v!r}")
        self.features = _canonical_features(features)
        self.c1, self.c2 = c1, c2
        self.cv = bool(cv)
        self.seed = int(seed)
        self.folds = int(folds)
        self.grid = tuple((float(a), float(b)) for a, b in grid)
        self.max_iterations = int(max_iterations)
        self.cv_max_iterations = int(cv_max_iterations)
        self.n_jobs = int(n_jobs)
        self.custom_featurizer = featurizer is not None
        #: the folder that relative ``domain`` paths of records are relative to (the
        #: dataset file's folder); used by the default featurizer, not saved
        self.base_dir: str | Path | None = None
        self.featurizer: Featurizer = featurizer or _default_featurizer(self)
        self.tasks: tuple[str, ...] | None = None
        self.crf: SequenceCRF | None = None
        self.cv_result: CVResult | None = None
        self.n_sequences = 0

    # -- training -------------------------------------------------------------------------
    def _items(self, record: Record, n_labels: int) -> list[Item]:
        items = list(self.featurizer(record))
        if len(items) != n_labels:
            raise InputError(f"record {record.id!r}: the features give {len(items)} items "
                             f"for {n_labels} label pairs (one per action plus a_0)")
        return items

    def fit(self, records: Iterable[Record], augment: Augmenter | None = None) -> LabelModel:
        """Train on labelled records (all with the same task vocabulary).

        ``augment`` is the hook for extra training sequences: ``augment(record, items,
        labels)`` yields ``(items, labels)`` pairs that are trained on beside the record's
        own sequence (and kept in the record's fold during cross-validation). FF-EXPD needs
        it: the relaxed-plan suffix of a search node has only state-free features, so the
        features module supplies sequences whose tail carries only those.
        """
        records = list(records)
        if not records:
            raise InputError("no training records (the dataset is empty)")
        tasks = frozenset(records[0].tasks)
        precomputed = self._parallel_items(records, augment)
        xseqs: list[list[Item]] = []
        yseqs: list[list[str]] = []
        groups: list[int] = []
        for g, r in enumerate(records):
            if frozenset(r.tasks) != tasks:
                raise InputError(f"record {r.id!r}: its tasks {sorted(r.tasks)} differ from "
                                 f"the first record's {sorted(tasks)}; train one domain's "
                                 "tasks at a time")
            if r.labels is None:
                raise InputError(f"record {r.id!r} has no labels; training needs labelled "
                                 "plans")
            if len(r.labels) != len(r.plan) + 1:
                raise InputError(f"record {r.id!r}: {len(r.labels)} label pairs for "
                                 f"{len(r.plan)} actions (expected {len(r.plan) + 1})")
            extra = None
            if precomputed is not None:
                items, extra = precomputed[g]
                if len(items) != len(r.labels):
                    raise InputError(f"record {r.id!r}: the features give {len(items)} items "
                                     f"for {len(r.labels)} label pairs (one per action plus "
                                     "a_0)")
            else:
                items = self._items(r, len(r.labels))
            xseqs.append(items)
            yseqs.append([lp.key() for lp in r.labels])
            groups.append(g)
            if augment is not None:
                for ax, ay in (extra if extra is not None else augment(r, items, r.labels)):
                    ay = [y if isinstance(y, str) else y.key() for y in ay]
                    if len(ax) != len(ay) or not ay:
                        raise ValueError(f"augmented sequence of {r.id!r}: {len(ax)} items, "
                                         f"{len(ay)} labels")
                    xseqs.append(list(ax))
                    yseqs.append(ay)
                    groups.append(g)
        c1, c2 = self.c1, self.c2
        self.cv_result = None
        if c1 is None or c2 is None:
            grid = [(a, b) for a, b in self.grid
                    if (c1 is None or a == c1) and (c2 is None or b == c2)]
            if self.cv and len(grid) > 1 and len(records) >= max(self.folds, 2):
                self.cv_result = cross_validate(
                    xseqs, yseqs, groups, grid=grid, k=self.folds, seed=self.seed,
                    n_jobs=self.n_jobs, max_iterations=self.cv_max_iterations)
                c1, c2 = self.cv_result.c1, self.cv_result.c2
            else:
                c1 = DEFAULT_C1 if c1 is None else c1
                c2 = DEFAULT_C2 if c2 is None else c2
        self.crf = SequenceCRF(c1=c1, c2=c2, max_iterations=self.max_iterations)
        self.crf.fit(xseqs, yseqs)
        self.tasks = tuple(sorted(tasks))
        self.n_sequences = len(xseqs)
        return self

    def _parallel_items(self, records: list[Record], augment: Augmenter | None
                        ) -> list[tuple[list[Item], list]] | None:
        """With ``n_jobs > 1`` and the default featurizer, the items of all records (and
        their augmented sequences) from worker processes (joblib), in record order;
        otherwise None (computed serially)."""
        if self.n_jobs <= 1 or self.custom_featurizer or len(records) < 200:
            return None
        from joblib import Parallel, delayed

        n = max(1, min(self.n_jobs, len(records)))
        size = -(-len(records) // (4 * n))
        chunks = [records[i:i + size] for i in range(0, len(records), size)]
        out = Parallel(n_jobs=n)(delayed(_extract_chunk)(c, self.features, self.base_dir,
                                                         augment) for c in chunks)
        return [items for chunk in out for items in chunk]

    # -- prediction -----------------------------------------------------------------------
    def _require(self) -> SequenceCRF:
        if self.crf is None:
            raise RuntimeError("the model is not trained (call fit or load)")
        return self.crf

    @property
    def decoder(self) -> ViterbiDecoder:
        """The numpy Viterbi decoder (full and incremental decoding of item sequences)."""
        return self._require().decoder

    @property
    def labels(self) -> list[str]:
        """The label alphabet (label keys, sorted)."""
        return sorted(self._require().labels)

    def check_tasks(self, record: Record) -> None:
        """:class:`InputError` unless ``record`` uses the model's task vocabulary."""
        self._require()
        if frozenset(record.tasks) != frozenset(self.tasks or ()):
            raise InputError(f"record {record.id!r}: its tasks {sorted(record.tasks)} differ "
                             f"from the model's tasks {list(self.tasks or ())}; the model was "
                             "trained for another domain or task vocabulary")

    def featurize(self, record: Record) -> list[Item]:
        """The items ``F_0 … F_N`` of a record (after checking its tasks)."""
        self.check_tasks(record)
        return self._items(record, len(record.plan) + 1)

    def predict_items(self, items: Sequence[Item]) -> list[LabelPair]:
        """The label pairs of an item sequence (CRFsuite's tagger; the numpy
        :attr:`decoder` gives the same labels)."""
        return [_label_pair(k) for k in self._require().tag(items)]

    def predict(self, record: Record) -> list[LabelPair]:
        """The predicted label pairs of a plan: ``N + 1`` pairs, the first for ``a_0``."""
        return self.predict_items(self.featurize(record))

    def predict_measures(self, record: Record) -> tuple[float, float]:
        """``(θ̂, β̂)``: θ and β of the predicted labels."""
        labels = self.predict(record)
        return theta(labels), beta(labels)

    # -- persistence ----------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The model file's content (the CRFsuite model base64-encoded)."""
        crf = self._require()
        data = crf.to_bytes()
        return {
            "format": FORMAT, "version": VERSION,
            "tasks": list(self.tasks or ()),
            "features": self.features,
            "featurizer": "custom" if self.custom_featurizer else "explicable.features",
            "labels": self.labels,
            "hyperparameters": crf.params(),
            "cross_validation": self.cv_result.to_json() if self.cv_result else None,
            "seed": self.seed,
            "n_sequences": self.n_sequences,
            "crfsuite_sha256": hashlib.sha256(data).hexdigest(),
            "crfsuite_model": base64.b64encode(data).decode("ascii"),
        }

    def save(self, path: str | Path) -> None:
        """Write the model to one file (JSON), atomically; same model -> same bytes."""
        atomic_write_text(path, json.dumps(self.to_json(), sort_keys=True, indent=1) + "\n")

    @classmethod
    def load(cls, path: str | Path, featurizer: Featurizer | None = None) -> LabelModel:
        """Read a model file; :class:`InputError` naming the file when it is not one."""
        p = Path(path)
        try:
            raw = p.read_bytes()
        except FileNotFoundError:
            raise InputError("model file not found", p) from None
        except OSError as exc:
            raise InputError(f"cannot read model file: {exc.strerror or exc}", p) from None
        try:
            obj = json.loads(raw.decode("utf-8"))
        except (UnicodeDecodeError, json.JSONDecodeError):
            raise InputError("not an explicable model file (expected JSON written by "
                             "'explicable train')", p) from None
        return cls.from_json(obj, p, featurizer)

    @classmethod
    def from_json(cls, obj: Any, where: str | Path | None = None,
                  featurizer: Featurizer | None = None) -> LabelModel:
        """A model from the content of a model file (see :meth:`to_json`)."""
        def bad(msg: str) -> InputError:
            return InputError(f"malformed model file: {msg}", where)

        if not isinstance(obj, dict) or obj.get("format") != FORMAT:
            raise InputError("not an explicable model file (no "
                             f"\"format\": \"{FORMAT}\")", where)
        version = obj.get("version")
        if not isinstance(version, int) or isinstance(version, bool):
            raise bad("'version' must be an integer")
        if version > VERSION:
            raise InputError(f"model file format version {version} is newer than this "
                             f"program's ({VERSION}); upgrade explicable", where)
        if version < 1:
            raise bad(f"unknown format version {version}")
        tasks, labels = obj.get("tasks"), obj.get("labels")
        if not isinstance(tasks, list) or not all(isinstance(t, str) for t in tasks):
            raise bad("'tasks' must be a list of task names")
        if not isinstance(labels, list) or not all(isinstance(t, str) for t in labels):
            raise bad("'labels' must be a list of label keys")
        features = obj.get("features")
        if not isinstance(features, str):
            raise bad("'features' must be a string")
        hp = obj.get("hyperparameters")
        if not isinstance(hp, dict):
            raise bad("'hyperparameters' must be an object")
        try:
            data = base64.b64decode(obj.get("crfsuite_model", ""), validate=True)
        except (ValueError, TypeError):
            raise bad("'crfsuite_model' is not base64") from None
        if hashlib.sha256(data).hexdigest() != obj.get("crfsuite_sha256"):
            raise bad("the CRFsuite model does not match its checksum (damaged file)")
        try:
            params = {k: hp[k] for k in ("c1", "c2", "max_iterations", "possible_transitions",
                                         "possible_states", "epsilon")}
        except KeyError as exc:
            raise bad(f"hyper-parameter {exc.args[0]!r} missing") from None
        try:
            SequenceCRF(**params)
        except (ValueError, TypeError):
            raise bad(f"bad hyper-parameters {params}") from None
        try:
            crf = SequenceCRF.from_bytes(data, **params)
        except (ModelFormatError, ValueError) as exc:
            raise bad(f"bad CRFsuite model ({exc})") from None
        if sorted(crf.labels) != sorted(labels):
            raise bad("the label alphabet differs from the CRFsuite model's")
        seed, n_seq = obj.get("seed", 0), obj.get("n_sequences", 0)
        if not isinstance(seed, int) or not isinstance(n_seq, int):
            raise bad("'seed' and 'n_sequences' must be integers")
        try:
            model = cls(features=features, c1=crf.c1, c2=crf.c2, cv=False, seed=seed,
                        max_iterations=crf.max_iterations, featurizer=featurizer)
        except InputError as exc:
            raise bad(exc.message) from None
        model.crf = crf
        model.tasks = tuple(tasks)
        model.n_sequences = n_seq
        cvj = obj.get("cross_validation")
        if isinstance(cvj, dict):
            try:
                model.cv_result = CVResult(
                    float(cvj["c1"]), float(cvj["c2"]), int(cvj["folds"]),
                    tuple((float(s["c1"]), float(s["c2"]), float(s["accuracy"]))
                          for s in cvj["scores"]))
            except (KeyError, TypeError, ValueError):
                raise bad("'cross_validation' is malformed") from None
        return model
