"""The learned labelling model (spec section 5): :class:`LabelModel` turns a plan's
features into label pairs and θ̂, β̂, with scikit-learn's conventions -- ``__init__`` stores
the parameters (:meth:`~LabelModel.get_params`, :meth:`~LabelModel.set_params`,
:func:`clone`), :meth:`~LabelModel.fit` checks them and learns (the fitted attributes end
with ``_`` and exist only after ``fit`` or :meth:`~LabelModel.load`; before, reading one
raises :class:`~explicable.errors.NotFittedError`), :meth:`~LabelModel.predict` labels a
batch of records, :meth:`~LabelModel.score` is the label accuracy on labelled records.

The pieces: the CRF itself (:class:`~explicable.crf.sequence.SequenceCRF`, python-crfsuite),
the choice of its regularisation (:func:`~explicable.crf.tuning.choose_regularization`),
the model file (:mod:`explicable.crf.model_file`) and the numpy Viterbi decoder
(:class:`~explicable.crf.decode.ViterbiDecoder`, identical labels to CRFsuite's own
tagger, plus the incremental prefix API that FF-EXPD needs).
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Callable, Iterable, Sequence
from functools import lru_cache
from pathlib import Path
from typing import Any

from joblib import Parallel, delayed

from explicable.crf import model_file
from explicable.crf.decode import Item, ViterbiDecoder
from explicable.crf.selection import (
    MODES,
    REG_GRID,
    Setting,
    choose_setting,
    filter_items,
    training_sequences,
)
from explicable.crf.sequence import DEFAULT_C1, DEFAULT_C2, MAX_ITERATIONS, SequenceCRF
from explicable.crf.tuning import (
    CV_MAX_ITERATIONS,
    DEFAULT_GRID,
    RegularizationChoice,
    choose_regularization,
)
from explicable.errors import InputError, NotFittedError
from explicable.features import (
    EXTRA_EXTRACTORS,
    EXTRA_PREFIXES,
    FeatureConfig,
    extract_sequence,
)
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record

#: the ``features`` value that chooses the feature set by cross-validation
AUTO = "auto"

#: turns a record into its items ``F_0 … F_N`` (one per label pair)
RecordFeaturizer = Callable[[Record], Sequence[Item]]

#: an augmenter gives extra training sequences for a record: called as
#: ``augment(record, items, labels)`` with the record's items and label pairs, it yields
#: ``(items, labels)`` pairs (labels as :class:`LabelPair` or key strings)
Augmenter = Callable[[Record, Sequence[Item], Sequence[LabelPair]],
                     Iterable[tuple[Sequence[Item], Sequence[LabelPair | str]]]]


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


def _extract_chunk(records: Sequence[Record], features: str, base_dir: str | Path | None,
                   augment: Augmenter | None) -> list[tuple[list[Item], list]]:
    """Items of a chunk of records and their augmented sequences (run in a worker process
    by :meth:`LabelModel.fit`)."""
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

    Parameters (stored as given, checked by :meth:`fit`): ``features`` (the feature
    configuration, e.g. ``"plan,progress"``); ``c1``/``c2`` (L1/L2; those left ``None`` are
    chosen by :func:`~explicable.crf.tuning.choose_regularization` over ``grid`` with
    ``folds`` folds, or are :data:`~explicable.crf.sequence.DEFAULT_C1`/``DEFAULT_C2`` with
    ``cv=False``); ``seed``; ``max_iterations``/``cv_max_iterations`` (L-BFGS iterations of
    the final fit / of each fold's); ``n_jobs`` (worker processes for the features and the
    folds: same model); ``featurizer`` (record -> items ``F_0 … F_N``; default
    ``explicable.features.extract_sequence(record, features_, base_dir=...)``; a custom one
    is not saved with the model, so pass it again to :meth:`load`).

    Fitted attributes: ``crf_`` (the :class:`~explicable.crf.sequence.SequenceCRF`),
    ``features_`` (the canonical configuration), ``tasks_`` (the task vocabulary),
    ``regularization_`` (the search's outcome, None when there was none),
    ``n_sequences_``, ``selection_`` (with ``features="auto"`` or several annotators a
    plan, the :class:`~explicable.crf.selection.SettingChoice` of the search; None
    otherwise and after :meth:`load`); ``decoder_`` and ``labels_`` derive from ``crf_``. They exist only
    after :meth:`fit` (or :meth:`load`): before, reading one raises
    :class:`~explicable.errors.NotFittedError` (an :class:`AttributeError` too, so
    ``hasattr(model, "crf_")`` tells whether the model is fitted).

    ``base_dir`` is the folder that relative ``domain`` paths of records are relative to
    (the dataset file's folder), for the default featurizer; it is not saved.
    """

    #: the attributes that :meth:`fit` (or :meth:`load`) sets
    FITTED = ("crf_", "features_", "tasks_", "regularization_", "n_sequences_", "selection_")

    crf_: SequenceCRF
    features_: str
    tasks_: tuple[str, ...]
    regularization_: RegularizationChoice | None
    n_sequences_: int

    def __init__(self, features: str | Sequence[str] = "plan,progress",
                 c1: float | None = None, c2: float | None = None, cv: bool = True,
                 seed: int = 0, folds: int = 3, grid: Sequence[tuple[float, float]] = DEFAULT_GRID,
                 max_iterations: int = MAX_ITERATIONS, cv_max_iterations: int = CV_MAX_ITERATIONS,
                 n_jobs: int = 1, featurizer: RecordFeaturizer | None = None,
                 base_dir: str | Path | None = None, annotators: str = "auto"):
        self.features = features
        self.annotators = annotators
        self.c1, self.c2 = c1, c2
        self.cv = cv
        self.seed = seed
        self.folds = folds
        self.grid = grid
        self.max_iterations = max_iterations
        self.cv_max_iterations = cv_max_iterations
        self.n_jobs = n_jobs
        self.featurizer = featurizer
        self.base_dir = base_dir

    def __getattr__(self, name: str) -> Any:
        # only reached when normal lookup fails: a fitted attribute of an unfitted model
        # (the properties decoder_ and labels_ also end here when crf_ is missing)
        if name in LabelModel.FITTED or name in ("decoder_", "labels_"):
            raise NotFittedError(f"this {type(self).__name__} is not fitted yet (no {name}): "
                                 "call fit(records) or LabelModel.load(path) first")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    # -- parameters (scikit-learn's estimator API) ----------------------------------------
    @classmethod
    def _param_names(cls) -> list[str]:
        return [p for p in inspect.signature(cls.__init__).parameters if p != "self"]

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's parameters as stored (``deep`` is accepted for scikit-learn's
        :func:`sklearn.base.clone`; there are no nested estimators)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> LabelModel:
        """Set constructor parameters (checked by the next :meth:`fit`); returns the model.
        :class:`~explicable.errors.InputError` for a name that is not a parameter."""
        names = self._param_names()
        for name in params:
            if name not in names:
                raise InputError(f"{name!r} is not a parameter of {type(self).__name__}; "
                                 f"the parameters are {', '.join(names)}")
        for name, value in params.items():
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        defaults = {p.name: p.default for p in
                    inspect.signature(type(self).__init__).parameters.values()}
        shown = [f"{k}={v!r}" for k, v in self.get_params().items() if not _same(v, defaults[k])]
        return f"{type(self).__name__}({', '.join(shown)})"

    def _check_params(self) -> str:
        """The canonical feature configuration; :class:`InputError` for a bad parameter."""
        for name, v in (("c1", self.c1), ("c2", self.c2)):
            if v is not None and (not isinstance(v, int | float) or not math.isfinite(v) or v < 0):
                raise InputError(f"{name} must be a number >= 0, not {v!r}")
        if self.features == AUTO:
            return AUTO
        return _canonical_features(self.features)

    # -- training -------------------------------------------------------------------------
    def _items(self, record: Record, n_labels: int, features: str | None = None) -> list[Item]:
        if self.featurizer is not None:
            items = list(self.featurizer(record))
        else:
            items = list(extract_sequence(record, features or self.features_,
                                          base_dir=self.base_dir))
        if len(items) != n_labels:
            raise InputError(f"record {record.id!r}: the features give {len(items)} items "
                             f"for {n_labels} label pairs (one per action plus a_0)")
        return items

    def fit(self, records: Iterable[Record], augment: Augmenter | None = None) -> LabelModel:
        """Train on labelled records (all with the same task vocabulary); returns the
        model. The fitted attributes are set together at the end (a failed fit leaves
        those of an earlier one).

        ``augment`` is the hook for extra training sequences: ``augment(record, items,
        labels)`` yields ``(items, labels)`` pairs that are trained on beside the record's
        own sequence (and kept in the record's fold during the regularisation search).
        FF-EXPD needs it: the relaxed-plan suffix of a search node has only state-free
        features, so the features module supplies sequences whose tail carries only those.
        """
        features = self._check_params()
        records = list(records)
        if not records:
            raise InputError("no training records (the dataset is empty)")
        if self.annotators not in ("auto", *MODES):
            raise InputError(f"annotators must be auto, {' or '.join(MODES)}, not "
                             f"{self.annotators!r}")
        if features == AUTO or _several_annotators(records):
            return self._fit_plans(records, augment, features)
        xseqs, yseqs, groups = self._sequences(records, augment, features)
        c1, c2, choice = self._regularization(xseqs, yseqs, groups, len(records))
        crf = SequenceCRF(c1=float(c1), c2=float(c2), max_iterations=int(self.max_iterations))
        crf.fit(xseqs, yseqs)
        self.crf_ = crf
        self.features_ = features
        self.tasks_ = tuple(sorted(frozenset(records[0].tasks)))
        self.regularization_ = choice
        self.n_sequences_ = len(xseqs)
        self.selection_ = None
        return self

    def _fit_plans(self, records: list[Record], augment: Augmenter | None,
                   features: str) -> LabelModel:
        """:meth:`fit` by plans (:mod:`explicable.crf.selection`): the records of one plan
        (its annotators, by ``plan_id``) share their items; with ``features="auto"`` the
        feature set, and with several annotators their use, are chosen by
        cross-validation beside ``(c1, c2)``."""
        tasks = frozenset(records[0].tasks)
        plans: dict[str, list[Record]] = {}
        for i, r in enumerate(records):
            _check_record(r, tasks)
            plans.setdefault(_plan_id(r) or f"#{i}", []).append(r)
        groups = list(plans.values())
        for rs in groups:
            if any(r.plan != rs[0].plan for r in rs):
                raise InputError(f"record {rs[-1].id!r}: its plan differs from that of "
                                 f"{rs[0].id!r} (the same plan_id)")
        if features == AUTO:
            base = auto_base(records)
            rich = base + "," + ",".join(EXTRA_EXTRACTORS)
            sets = [(base, EXTRA_PREFIXES), (rich, ())]
            extract = rich
        else:
            sets = [(features, ())]
            extract = features
        reps = [rs[0] for rs in groups]
        pre = self._parallel_items(reps, None, extract)
        items = [pre[i][0] if pre is not None else self._items(r, len(r.labels), extract)
                 for i, r in enumerate(reps)]
        for r, x in zip(reps, items, strict=True):
            if len(x) != len(r.labels):
                raise InputError(f"record {r.id!r}: the features give {len(x)} items for "
                                 f"{len(r.labels)} label pairs (one per action plus a_0)")
        labels = [[[lp.key() for lp in r.labels] for r in rs] for rs in groups]
        c1, c2 = self.c1, self.c2
        modes = MODES if self.annotators == "auto" else (self.annotators,)
        grid = [(float(a), float(b)) for a, b in REG_GRID
                if (c1 is None or a == c1) and (c2 is None or b == c2)] \
            or [(float(DEFAULT_C1 if c1 is None else c1), float(DEFAULT_C2 if c2 is None else c2))]
        choice = None
        folds = int(self.folds)
        if self.cv and len(groups) >= max(folds, 2):
            choice = choose_setting(items, labels, sets, k=folds, seed=int(self.seed),
                                    n_jobs=int(self.n_jobs), reg_grid=grid, modes=modes)
            setting = choice.best
        else:
            name, drop = sets[0]   # without the search, the base set
            setting = Setting(name, drop, grid[0][0], grid[0][1], modes[-1] if len(modes) == 1
                              else "majority")
        kept = [filter_items(x, setting.drop) for x in items]
        xseqs, yseqs = training_sequences(kept, labels, setting.mode)
        xseqs, yseqs = list(xseqs), [list(y) for y in yseqs]
        if augment is not None:
            for r, x in zip(reps, kept, strict=True):
                for ax, ay in augment(r, x, r.labels):
                    xseqs.append(list(ax))
                    yseqs.append([y if isinstance(y, str) else y.key() for y in ay])
        crf = SequenceCRF(c1=setting.c1, c2=setting.c2, max_iterations=int(self.max_iterations))
        crf.fit(xseqs, yseqs)
        self.crf_ = crf
        self.features_ = _canonical_features(setting.features)
        self.tasks_ = tuple(sorted(tasks))
        self.regularization_ = None if choice is None else RegularizationChoice(
            setting.c1, setting.c2, folds,
            tuple((s.c1, s.c2, a) for s, a in choice.scores
                  if s.features == setting.features and s.mode == setting.mode))
        self.selection_ = choice
        self.n_sequences_ = len(xseqs)
        return self

    def _sequences(self, records: list[Record], augment: Augmenter | None, features: str
                   ) -> tuple[list[list[Item]], list[list[str]], list[int]]:
        """The training sequences (each record's and its augmented ones), their label
        keys and each one's group (its record)."""
        tasks = frozenset(records[0].tasks)
        precomputed = self._parallel_items(records, augment, features)
        xseqs: list[list[Item]] = []
        yseqs: list[list[str]] = []
        groups: list[int] = []
        for g, r in enumerate(records):
            _check_record(r, tasks)
            extra = None
            if precomputed is not None:
                items, extra = precomputed[g]
                if len(items) != len(r.labels):
                    raise InputError(f"record {r.id!r}: the features give {len(items)} items "
                                     f"for {len(r.labels)} label pairs (one per action plus "
                                     "a_0)")
            else:
                items = self._items(r, len(r.labels), features)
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
        return xseqs, yseqs, groups

    def _regularization(self, xseqs: list[list[Item]], yseqs: list[list[str]],
                        groups: list[int], n_records: int
                        ) -> tuple[float, float, RegularizationChoice | None]:
        """``(c1, c2, search)``: the given ones, else searched (``cv``; the search's
        outcome), else the defaults (search None)."""
        c1, c2 = self.c1, self.c2
        if c1 is not None and c2 is not None:
            return c1, c2, None
        folds = int(self.folds)
        grid = [(float(a), float(b)) for a, b in self.grid
                if (c1 is None or a == c1) and (c2 is None or b == c2)]
        if self.cv and len(grid) > 1 and n_records >= max(folds, 2):
            choice = choose_regularization(
                xseqs, yseqs, groups, grid=grid, k=folds, seed=int(self.seed),
                n_jobs=int(self.n_jobs), max_iterations=int(self.cv_max_iterations))
            return choice.c1, choice.c2, choice
        return (DEFAULT_C1 if c1 is None else c1), (DEFAULT_C2 if c2 is None else c2), None

    def _parallel_items(self, records: list[Record], augment: Augmenter | None, features: str
                        ) -> list[tuple[list[Item], list]] | None:
        """With ``n_jobs > 1`` and the default featurizer, the items of all records (and
        their augmented sequences) from worker processes (joblib), in record order;
        otherwise None (computed serially)."""
        if int(self.n_jobs) <= 1 or self.featurizer is not None or len(records) < 200:
            return None
        n = max(1, min(int(self.n_jobs), len(records)))
        size = -(-len(records) // (4 * n))
        chunks = [records[i:i + size] for i in range(0, len(records), size)]
        out = Parallel(n_jobs=n)(delayed(_extract_chunk)(c, features, self.base_dir,
                                                         augment) for c in chunks)
        return [items for chunk in out for items in chunk]

    # -- prediction -----------------------------------------------------------------------
    def _require(self) -> SequenceCRF:
        return self.crf_   # NotFittedError before fit or load

    @property
    def decoder_(self) -> ViterbiDecoder:
        """The numpy Viterbi decoder (full and incremental decoding of item sequences)."""
        return self._require().decoder_

    @property
    def labels_(self) -> list[str]:
        """The label alphabet (label keys, sorted)."""
        return sorted(self._require().labels_)

    def check_tasks(self, record: Record) -> None:
        """:class:`InputError` unless ``record`` uses the model's task vocabulary."""
        self._require()
        if frozenset(record.tasks) != frozenset(self.tasks_):
            raise InputError(f"record {record.id!r}: its tasks {sorted(record.tasks)} differ "
                             f"from the model's tasks {list(self.tasks_)}; the model "
                             "was trained for another domain or task vocabulary")

    @property
    def cv_accuracy_(self) -> float | None:
        """The cross-validated label accuracy of the chosen regularisation (stored in the
        model file), None when the model was trained without cross-validation."""
        reg = self.regularization_
        if reg is None:
            return None
        for c1, c2, score in reg.scores:
            if c1 == reg.c1 and c2 == reg.c2:
                return float(score)
        return max((s for _, _, s in reg.scores), default=None)

    def known_actions(self) -> frozenset[str]:
        """The action schemas the model has weights for (its ``plan.action`` features
        ``a=SCHEMA``; empty when the model does not use them)."""
        return frozenset(a[2:] for a in self._require().decoder_.attributes
                         if a.startswith("a="))

    def check_domain(self, schemas: Iterable[str], where: str | None = None) -> None:
        """:class:`InputError` when the model was trained on another domain: it knows
        action schemas (``plan.action`` features) and none of ``schemas`` (the domain's) is
        among them. The one check of a model against a domain (``plan``, ``score``)."""
        known = self.known_actions()
        schemas = frozenset(schemas)
        if known and schemas and not known & schemas:
            raise InputError(f"the model was trained on another domain: it knows the actions "
                             f"{', '.join(sorted(known)[:6])}, the domain has "
                             f"{', '.join(sorted(schemas)[:6])}", where)

    def unseen(self, items: Sequence[Item], skip: Callable[[str], bool] | None = None
               ) -> float:
        """The fraction of the features of ``items`` (dict items, name -> value) that the
        model has no weight for: features never seen in training (or of zero weight),
        which it labels by the rest alone; 0 for no features. ``skip``: features not
        counted (e.g. those that name an object, which a larger problem has more of)."""
        known = self._require().decoder_.attributes
        total = missing = 0
        for item in items:
            for name in item:
                if skip is not None and skip(name):
                    continue
                total += 1
                missing += name not in known
        return missing / total if total else 0.0

    def featurize(self, record: Record) -> list[Item]:
        """The items ``F_0 … F_N`` of a record (after checking its tasks)."""
        self.check_tasks(record)
        return self._items(record, len(record.plan) + 1)

    def predict_items(self, items: Sequence[Item]) -> list[LabelPair]:
        """The label pairs of an item sequence (CRFsuite's tagger; the numpy
        :attr:`decoder_` gives the same labels)."""
        return [_label_pair(k) for k in self._require().predict_single(items)]

    def predict_one(self, record: Record) -> list[LabelPair]:
        """The predicted label pairs of one plan: ``N + 1`` pairs, the first for ``a_0``."""
        return self.predict_items(self.featurize(record))

    def predict(self, records: Iterable[Record]) -> list[list[LabelPair]]:
        """The predicted labelling of each record (in order): for a plan of ``N`` actions
        ``N + 1`` label pairs, the first for ``a_0``; equal to :meth:`predict_one` record
        by record."""
        if isinstance(records, Record):
            raise InputError("predict takes a list of records (one labelling per record); "
                             "for one record use predict_one(record) or predict([record])")
        return [self.predict_one(r) for r in records]

    def predict_measures(self, record: Record) -> tuple[float, float]:
        """``(θ̂, β̂)`` of one plan: θ and β of its predicted labels."""
        labels = self.predict_one(record)
        return theta(labels), beta(labels)

    def score(self, records: Iterable[Record]) -> float:
        """The label accuracy on labelled records: the fraction of their label pairs
        (``a_0``'s included) that :meth:`predict` gets exactly right, pooled over the
        records (the measure the regularisation search ranks by).
        :class:`~explicable.errors.InputError` for an unlabelled record or none."""
        hits = total = 0
        for r in records:
            if r.labels is None:
                raise InputError(f"record {r.id!r} has no labels; score needs labelled plans")
            pred = self.predict_one(r)
            if len(r.labels) != len(pred):
                raise InputError(f"record {r.id!r}: {len(r.labels)} label pairs for "
                                 f"{len(r.plan)} actions (expected {len(r.plan) + 1})")
            hits += sum(p == t for p, t in zip(pred, r.labels, strict=True))
            total += len(pred)
        if not total:
            raise InputError("no records to score")
        return hits / total

    # -- persistence ----------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """The model file's content (:mod:`explicable.crf.model_file`)."""
        return self._content().to_json()

    def _content(self) -> model_file.ModelFile:
        crf = self._require()
        return model_file.ModelFile(
            crf, tuple(self.tasks_), str(self.features_),
            "custom" if self.featurizer is not None else "explicable.features",
            self.labels_, self.regularization_, int(self.seed), self.n_sequences_)

    def save(self, path: str | Path) -> None:
        """Write the model to one file (JSON), atomically; same model -> same bytes."""
        model_file.write(path, self._content())

    @classmethod
    def load(cls, path: str | Path, featurizer: RecordFeaturizer | None = None) -> LabelModel:
        """Read a model file; :class:`InputError` naming the file when it is not one."""
        return cls._from_content(model_file.read(path), Path(path), featurizer)

    @classmethod
    def from_json(cls, obj: Any, where: str | Path | None = None,
                  featurizer: RecordFeaturizer | None = None) -> LabelModel:
        """A model from the content of a model file (see :meth:`to_json`)."""
        return cls._from_content(model_file.parse(obj, where), where, featurizer)

    @classmethod
    def _from_content(cls, content: model_file.ModelFile, where: str | Path | None,
                      featurizer: RecordFeaturizer | None) -> LabelModel:
        crf = content.crf
        model = cls(features=content.features, c1=crf.c1, c2=crf.c2, cv=False,
                    seed=content.seed, max_iterations=crf.max_iterations,
                    featurizer=featurizer)
        try:
            model.features_ = model._check_params()
            if featurizer is None:  # the features module extracts: it must know the names
                FeatureConfig.parse(model.features_)
        except InputError as exc:
            raise InputError(f"malformed model file: {exc.message}", where) from None
        model.crf_ = crf
        model.tasks_ = content.tasks
        model.n_sequences_ = content.n_sequences
        model.selection_ = None
        model.regularization_ = content.regularization
        return model


def clone(model: LabelModel) -> LabelModel:
    """A new, unfitted model with the same parameters (scikit-learn's ``clone``)."""
    return type(model)(**model.get_params(deep=False))


def _same(a: Any, b: Any) -> bool:
    """Whether a parameter value equals its default (for the repr)."""
    try:
        return bool(a is b or a == b)
    except Exception:  # noqa: BLE001 -- a value without a plain equality
        return False


def _plan_id(r: Record) -> str | None:
    """The plan an annotator's record labels (an export's ``plan_id``), else None."""
    pid = r.extra.get("plan_id")
    return pid if isinstance(pid, str) and pid else None


def _several_annotators(records: Sequence[Record]) -> bool:
    """Whether some plan has more than one record (an export's annotators)."""
    seen: set[str] = set()
    for r in records:
        pid = _plan_id(r)
        if pid is None:
            continue
        if pid in seen:
            return True
        seen.add(pid)
    return False


def auto_base(records: Sequence[Record]) -> str:
    """The base feature set of ``features="auto"``: ``plan,progress``, with
    ``progress.tasks`` when the records name a goal part per task (``task_goals``)."""
    if any(len(r.tasks) > 1 and isinstance(r.extra.get("task_goals"), dict) for r in records):
        return "plan,progress,progress.tasks"
    return "plan,progress"


def _check_record(r: Record, tasks: frozenset[str]) -> None:
    """:class:`InputError` unless ``r`` is a labelled plan with the vocabulary ``tasks``."""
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
