"""Learning labels of other observers: the feature templates (geometry, goal groups,
history), the search over feature sets / annotator use (crf/selection.py), the sampled
interval of θ̂/β̂ (crf/sampling.py), and a model fitting an observer's labels."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest

from explicable.crf.estimator import LabelModel
from explicable.crf.sampling import measure_interval, sample_paths
from explicable.crf.selection import majority_labels, training_sequences
from explicable.datasets import observers as O
from explicable.datasets import rover
from explicable.domains.rover.scenario import Scenario
from explicable.features import extract_sequence
from explicable.features.history import History

# 3x2 grid as in test_observers: rover l0, resource l4, storage l5, observation l2
SC = Scenario((3, 2), (0, 0), ((1, 1),), ((2, 1),), ((2, 0),))


def _record(plan):
    return rover.make_record(0, SC, plan)


def test_geometry_sees_the_diagonal_target_nearer():
    items = extract_sequence(_record(["(navigate l0 l1)"]), "plan,geometry")
    # from l0 the resource (1, 1) is sqrt(2) away in a straight line, the observation 2;
    # the unload is not ready (nothing loaded) and does not count
    assert items[0]["geo:near1=load"] == 1.0
    # l0 -> l1 gets nearer both; the nearer of them before the move is the resource; once
    # it is loaded the storage (1 away) is the nearest ready target
    assert items[1]["geo:appr=load"] == 1.0 and items[1]["geo:aim=unload"] == 1.0


def test_goal_groups_count_the_open_atoms():
    items = extract_sequence(_record(["(navigate l0 l1)", "(navigate l1 l2)", "(observe l2)"]),
                             "plan,progress.groups")
    assert items[0]["gn:observed=1"] == 1.0 and items[0]["gn:stored=1"] == 1.0
    assert items[3]["gn:observed=0"] == 1.0 and items[3]["gopen=stored"] == 1.0


def test_history_window_by_hand():
    items = [{"START": 1.0}, {"h*=dec": 1.0, "appr=load": 1.0}, {"h*=inc": 1.0},
             {"h*=same": 1.0}, {"h*=dec": 1.0}]
    History().window(items)
    assert items[1]["p1:START"] == 1.0 and items[1]["run=0"] == 1.0
    assert items[2]["w:h*=inc|p1:appr=load"] == 1.0 and items[2]["lp:appr=load"] == 1.0
    assert items[3]["run=1"] == 1.0 and items[3]["w:h*=same|lp:appr=load"] == 1.0
    assert items[4]["run=2"] == 1.0


def test_majority_and_training_sequences():
    seqs = [["a", "b", "c"], ["a", "c", "b"], ["x", "c", "c"]]
    assert majority_labels(seqs) == ["a", "c", "c"]
    # a tie goes to the label that sorts first
    assert majority_labels([["b"], ["a"]]) == ["a"]
    xs, ys = training_sequences([["i1", "i2", "i3"]], [seqs], "all")
    assert len(xs) == 3 and ys == seqs
    xs, ys = training_sequences([["i1", "i2", "i3"]], [seqs], "majority")
    assert ys == [["a", "c", "c"]]


@pytest.fixture(scope="module")
def plans():
    return rover.generate(60, seed=4)


def test_sampled_labellings_follow_the_crf(plans):
    model = LabelModel(features="plan,progress", cv=False).fit(plans[:30])
    items = model.featurize(plans[40])[:3]
    dec = model.decoder_
    st = dec.state_scores(items)
    n = st.shape[1]
    logp = {ys: sum(st[t, y] for t, y in enumerate(ys)) + dec.trans[ys[0], ys[1]]
            + dec.trans[ys[1], ys[2]] for ys in itertools.product(range(n), repeat=3)}
    z = np.logaddexp.reduce(list(logp.values()))
    draws = Counter(map(tuple, sample_paths(dec, items, 4000, np.random.default_rng(0))))
    for ys, count in draws.most_common(2):
        assert abs(count / 4000 - np.exp(logp[ys] - z)) < 0.03
    iv = measure_interval(dec, model.featurize(plans[40]), 100, seed=3)
    assert iv == measure_interval(dec, model.featurize(plans[40]), 100, seed=3)
    assert 0 <= iv.theta[0] <= iv.theta[1] <= 1


def test_auto_features_fit_a_straight_line_observer(plans):
    train = O.relabel(plans[:45], "line", 1, seed=1)
    test = O.relabel(plans[45:], "line", 1, seed=2)
    model = LabelModel(features="auto").fit(train)
    assert model.selection_ is not None
    names = {s.features for s, _ in model.selection_.scores}
    assert names == {"plan,progress", "plan,progress,geometry,progress.groups,history"}
    hits = sum(p == t for r in test for p, t in zip(model.predict_one(r), r.labels,
                                                    strict=True))
    assert hits / sum(len(r.labels) for r in test) > 0.9


def test_several_annotators_share_a_plan_and_the_mode_is_chosen(plans):
    crowd = O.relabel(plans[:30], "boltzmann:temperature=1", 3, seed=1)
    model = LabelModel(features="plan,progress").fit(crowd)
    modes = {s.mode for s, _ in model.selection_.scores}
    assert modes == {"all", "majority"}
    assert model.n_sequences_ in (30, 90)
