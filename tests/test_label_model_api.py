"""LabelModel's scikit-learn conventions: parameters, fitted attributes, batch predict, score."""

from __future__ import annotations

import inspect
import random

import pytest

from explicable.crf.estimator import LabelModel, clone
from explicable.errors import InputError, NotFittedError
from explicable.labels.pairs import pair
from test_crf import TASKS, make_record, toy_featurizer


@pytest.fixture(scope="module")
def records():
    rng = random.Random(3)
    return [make_record(rng, i) for i in range(40)]


@pytest.fixture(scope="module")
def fitted(records):
    return LabelModel(featurizer=toy_featurizer, c1=0.01, c2=0.01).fit(records)


def test_an_unfitted_model_has_only_its_parameters():
    m = LabelModel(c1=0.5)
    assert sorted(vars(m)) == sorted(m.get_params())
    assert not any(k.endswith("_") for k in vars(m))
    for name in LabelModel.FITTED + ("decoder_", "labels_"):
        assert not hasattr(m, name)
        with pytest.raises(NotFittedError, match="not fitted yet"):
            getattr(m, name)
    r = make_record(random.Random(1), 1)
    for call in (lambda: m.predict([r]), lambda: m.predict_one(r), lambda: m.score([r]),
                 lambda: m.predict_measures(r), lambda: m.save("never.json")):
        with pytest.raises(NotFittedError):
            call()
    assert issubclass(NotFittedError, InputError)   # one error line and exit 2 in the CLI
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        m.nonsense  # noqa: B018


def test_a_failed_fit_leaves_the_model_unfitted(records):
    m = LabelModel(featurizer=toy_featurizer, cv=False)
    with pytest.raises(InputError):
        m.fit([])
    unlabelled = make_record(random.Random(2), 7, labelled=False)
    with pytest.raises(InputError):
        m.fit(records[:3] + [unlabelled])
    assert not hasattr(m, "crf_") and not hasattr(m, "tasks_")


def test_get_params_round_trips_through_set_params_and_clone(records, fitted):
    params = fitted.get_params()
    # every constructor parameter, and only those
    assert set(params) == set(inspect.signature(LabelModel.__init__).parameters) - {"self"}
    assert {"features", "c1", "c2", "cv", "seed", "folds", "grid", "max_iterations",
            "cv_max_iterations", "n_jobs", "featurizer", "base_dir"} <= set(params)
    assert params["c1"] == 0.01 and params["featurizer"] is toy_featurizer
    fresh = LabelModel()
    assert fresh.set_params(**params) is fresh
    assert fresh.get_params() == params
    twin = clone(fitted)
    assert twin.get_params() == params and not hasattr(twin, "crf_")
    # the clone learns the very same model
    assert twin.fit(records).crf_.to_bytes() == fitted.crf_.to_bytes()
    other = clone(fitted).set_params(c1=0.5)
    assert other.c1 == 0.5 and fitted.c1 == 0.01
    assert other.fit(records).crf_.to_bytes() != fitted.crf_.to_bytes()
    with pytest.raises(InputError, match="'C1' is not a parameter of LabelModel"):
        LabelModel().set_params(C1=1.0)
    assert repr(LabelModel(c1=0.5, seed=3)) == "LabelModel(c1=0.5, seed=3)"


def test_batch_predict_equals_one_by_one(fitted):
    rng = random.Random(11)
    batch = [make_record(rng, 100 + i) for i in range(25)]
    predicted = fitted.predict(batch)
    assert len(predicted) == len(batch)
    assert predicted == [fitted.predict_one(r) for r in batch]
    assert [len(p) for p in predicted] == [len(r.plan) + 1 for r in batch]
    assert predicted == [r.labels for r in batch]   # the toy scheme is learnt exactly
    assert fitted.predict([]) == []
    assert fitted.predict(iter(batch[:3])) == predicted[:3]
    with pytest.raises(InputError, match="predict takes a list of records"):
        fitted.predict(batch[0])


def test_score_is_the_pooled_label_accuracy(fitted):
    rng = random.Random(12)
    batch = [make_record(rng, 200 + i) for i in range(10)]
    assert fitted.score(batch) == 1.0
    # wrong true labels on 3 pairs of one record and 2 of another: 5 misses
    wrong = pair("FLY", "SWIM")
    long = [r for r in batch if len(r.labels) >= 3]
    for r, k in ((long[0], 3), (long[1], 2)):
        r.labels[:k] = [wrong] * k
    total = sum(len(r.labels) for r in batch)
    assert fitted.score(batch) == pytest.approx(1 - 5 / total)
    with pytest.raises(InputError, match="has no labels"):
        fitted.score([make_record(rng, 300, labelled=False)])
    with pytest.raises(InputError, match="no records"):
        fitted.score([])


def test_a_loaded_model_is_fitted_and_keeps_the_file_format(fitted, tmp_path):
    fitted.save(tmp_path / "m.json")
    loaded = LabelModel.load(tmp_path / "m.json", featurizer=toy_featurizer)
    assert loaded.tasks_ == tuple(sorted(TASKS)) and loaded.crf_.c1 == 0.01
    loaded.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == (tmp_path / "m.json").read_bytes()
