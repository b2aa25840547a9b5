"""The CRF labelling model: CRFsuite training, the numpy Viterbi decoder (full and
incremental), cross-validation and the LabelModel estimator with its model file."""

from __future__ import annotations

import base64
import hashlib
import itertools
import json
import random

import numpy as np
import pycrfsuite
import pytest

from explicable.crf.decode import ModelFormatError, ModelWeights, ViterbiDecoder
from explicable.crf.estimator import LabelModel
from explicable.crf.sequence import SequenceCRF
from explicable.crf.tuning import choose_regularization, fold_ids
from explicable.errors import InputError
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair, pair
from explicable.labels.records import Record

TASKS = ["COLLECT", "OBSERVE", "STORE"]
RULE = {  # action name -> its label pair (a learnable, deterministic labelling scheme)
    "pick": pair("COLLECT", "STORE"),
    "drop": pair("STORE", "COLLECT"),
    "look": pair("OBSERVE", ()),
    "move": pair((), ()),
}


# -- helpers ------------------------------------------------------------------------------

def random_item(rng: random.Random) -> dict:
    """A feature dict with binary and real-valued attributes (some unknown to models)."""
    d = {f"a{rng.randint(0, 40)}": 1.0 for _ in range(rng.randint(0, 6))}
    d[f"v{rng.randint(0, 5)}"] = rng.uniform(-3, 3)
    if rng.random() < 0.2:
        d["kind"] = rng.choice(["x", "y"])          # string value -> "kind:x"
    return d


def structured_data(rng: random.Random, n: int, labels: list[str], chain: bool = True):
    """Sequences whose labels depend on a token and (``chain``) on the previous label, so
    that the trained model has large, varied state and transition weights."""
    xs, ys = [], []
    for _ in range(n):
        m = rng.randint(1, 14)
        x, y = [], []
        prev = 0
        for _ in range(m):
            tok = rng.randint(0, 9)
            item = random_item(rng)
            item[f"tok{tok}"] = 1.0
            lab = (tok + prev * chain) % len(labels) if rng.random() < 0.8 else rng.randrange(len(labels))
            x.append(item)
            y.append(labels[lab])
            prev = lab
        xs.append(x)
        ys.append(y)
    return xs, ys


ALPHABET = ["START/COLLECT", "COLLECT/STORE", "STORE/-", "-/-", "OBSERVE/OBSERVE",
            "COLLECT+STORE/STORE", "STORE/COLLECT", "COLLECT/COLLECT", "OBSERVE/-", "-/STORE",
            "STORE/STORE", "COLLECT/-"]


@pytest.fixture(scope="module")
def trained() -> SequenceCRF:
    rng = random.Random(7)
    xs, ys = structured_data(rng, 300, ALPHABET)
    return SequenceCRF(c1=0.01, c2=0.01, max_iterations=100).fit(xs, ys)


def all_keys() -> list[str]:
    """Every label pair over two tasks plus START: sets of size 0, 1 and 2."""
    sets = [(), ("C",), ("S",), ("C", "S")]
    keys = [pair(c, n).key() for c in sets for n in sets]
    return keys + [pair("START", n).key() for n in sets]


def random_decoder(rng: np.random.Generator, keys: list[str], n_attrs: int = 30,
                   scale: float = 1.0) -> ViterbiDecoder:
    """A decoder with random weights (no training)."""
    L = len(keys)
    state = rng.normal(0, scale, (n_attrs, L)) * (rng.random((n_attrs, L)) < 0.6)
    trans = rng.normal(0, scale, (L, L))
    return ViterbiDecoder(ModelWeights(tuple(keys), {f"f{i}": i for i in range(n_attrs)},
                                       state, trans))


def forcing_decoder(keys: list[str]) -> ViterbiDecoder:
    """A decoder where item ``{"k<i>": 1}`` forces label ``i`` (zero transitions)."""
    L = len(keys)
    return ViterbiDecoder(ModelWeights(tuple(keys), {f"k{i}": i for i in range(L)},
                                       np.eye(L) * 100.0, np.zeros((L, L))))


def measures_of(keys: list[str]) -> tuple[float, float]:
    labs = [LabelPair.from_key(k) for k in keys]
    return theta(labs), beta(labs)


def make_record(rng: random.Random, i: int, tasks=TASKS, labelled: bool = True) -> Record:
    names = list(RULE)
    plan = []
    for _ in range(rng.randint(0, 12)):
        a = rng.choice(names)
        plan.append(f"({a} l{rng.randint(0, 15)})" if a != "move"
                    else f"(move l{rng.randint(0, 15)} l{rng.randint(0, 15)})")
    labels = None
    if labelled:
        labels = [pair("START", "COLLECT")] + [RULE[a[1:].split()[0]] for a in plan]
    return Record(id=f"r{i}", domain="toy", plan=plan, tasks=list(tasks), labels=labels)


def toy_featurizer(record: Record) -> list[dict]:
    """Action name and arguments (the tests' stand-in for explicable.features)."""
    items: list[dict] = [{"start": 1.0}]
    for k, act in enumerate(record.plan):
        name, *args = act.strip("()").split()
        item = {f"name={name}": 1.0, "pos": k / 10}
        for j, a in enumerate(args):
            item[f"arg{j}={a}"] = 1.0
        items.append(item)
    return items


@pytest.fixture(scope="module")
def records() -> list[Record]:
    rng = random.Random(3)
    return [make_record(rng, i) for i in range(60)]


@pytest.fixture(scope="module")
def model(records) -> LabelModel:
    return LabelModel(featurizer=toy_featurizer, seed=0).fit(records)


# -- the decoder reproduces CRFsuite ------------------------------------------------------

def test_weights_read_from_model_file_match_crfsuite_dump(trained):
    tagger = pycrfsuite.Tagger()
    tagger.open_inmemory(trained.to_bytes())
    info = tagger.info()
    w = trained.decoder_.weights
    assert list(w.labels) == tagger.labels()
    assert {a: str(i) for a, i in w.attributes.items()} == info.attributes
    lid = {name: i for i, name in enumerate(w.labels)}
    assert len(info.state_features) > 100
    for (attr, label), value in info.state_features.items():
        assert w.state[w.attributes[attr], lid[label]] == pytest.approx(value, abs=6e-7)
    for (a, b), value in info.transitions.items():
        assert w.trans[lid[a], lid[b]] == pytest.approx(value, abs=6e-7)
    # the dump rounds to 6 decimals; the file holds full doubles
    assert any(abs(v * 1e6 - round(v * 1e6)) > 1e-3 for v in w.state.ravel() if v)
    # entries the dump does not list are zero
    assert np.count_nonzero(w.state) == len(info.state_features)


def test_state_scores_are_bit_identical_to_crfsuite_order(trained):
    dec = trained.decoder_
    rng = random.Random(11)
    for _ in range(200):
        items = [random_item(rng) for _ in range(rng.randint(1, 8))]
        got = dec.state_scores(items)
        for t, item in enumerate(items):
            ref = [0.0] * dec.n_labels
            for key, value in item.items():
                if isinstance(value, str):
                    key, value = f"{key}:{value}", 1.0
                a = dec.attributes.get(key)
                if a is None:
                    continue
                for y in range(dec.n_labels):
                    if dec.state[a, y] != 0.0:
                        ref[y] += dec.state[a, y] * value
            assert got[t].tolist() == ref


def test_viterbi_equals_crfsuite_tagger_on_random_sequences(trained):
    dec = trained.decoder_
    rng = random.Random(5)
    differing_from_argmax = 0
    for _ in range(1500):
        x = [random_item(rng) for _ in range(rng.randint(1, 30))]
        for item in x:
            if rng.random() < 0.5:
                item[f"tok{rng.randint(0, 9)}"] = 1.0
        ours = dec.decode(x)
        assert ours == trained.predict_single(x)
        greedy = [dec.labels[i] for i in dec.state_scores(x).argmax(1)]
        differing_from_argmax += ours != greedy
    assert differing_from_argmax > 100       # the transitions matter in these cases
    assert dec.decode([]) == trained.predict_single([]) == []


def test_viterbi_equals_tagger_for_list_nested_and_empty_items(trained):
    dec = trained.decoder_
    rng = random.Random(2)
    for _ in range(300):
        x = []
        for _ in range(rng.randint(1, 12)):
            form = rng.randrange(4)
            if form == 0:
                x.append([f"tok{rng.randint(0, 9)}", f"a{rng.randint(0, 40)}"])
            elif form == 1:
                x.append({})
            elif form == 2:
                x.append({"kind": rng.choice(["x", "y"]), f"a{rng.randint(0, 40)}": True})
            else:
                x.append({"nest": {f"tok{rng.randint(0, 9)}": 2.0}, "tok3": 0.5})
        assert dec.decode(x) == trained.predict_single(x)


def test_sequence_crf_accepts_any_label_strings():
    xs = [[["w=a"], ["w=b"]], [["w=b"], ["w=a"], ["w=a"]]] * 5
    ys = [["B-X", "I-X"], ["I-X", "B-X", "B-X"]] * 5
    crf = SequenceCRF(c2=0.001).fit(xs, ys)
    assert crf.decoder_.decode([["w=a"], ["w=b"]]) == crf.predict_single([["w=a"], ["w=b"]]) == ["B-X", "I-X"]


def test_sequence_crf_input_checks():
    with pytest.raises(ValueError, match="no training"):
        SequenceCRF().fit([], [])
    with pytest.raises(ValueError, match="2 items but 1 labels"):
        SequenceCRF().fit([[{"a": 1}, {"b": 1}]], [["X"]])
    with pytest.raises(ValueError):
        SequenceCRF(c1=-1).fit([[{"a": 1}]], [["X"]])
    with pytest.raises(ModelFormatError):
        SequenceCRF.from_bytes(b"lCRF" + b"\0" * 60)


def test_training_is_deterministic():
    rng = random.Random(1)
    xs, ys = structured_data(rng, 80, ALPHABET[:5])
    a = SequenceCRF(c1=0.1, c2=0.01, max_iterations=60).fit(xs, ys).to_bytes()
    b = SequenceCRF(c1=0.1, c2=0.01, max_iterations=60).fit(xs, ys).to_bytes()
    c = SequenceCRF(c1=0.0, c2=0.01, max_iterations=60).fit(xs, ys).to_bytes()
    assert a == b
    assert a != c
    again = SequenceCRF.from_bytes(a)
    x = xs[0]
    assert again.predict_single(x) == again.decoder_.decode(x)


# -- incremental decoding: θ and β of prefix + suffix ---------------------------------------

def test_spec_worked_example_through_the_incremental_decoder():
    keys = ["START/C", "C/S", "C/S", "O/S", "-/-"]
    alphabet = sorted(set(keys))
    dec = forcing_decoder(alphabet)
    items = [{f"k{alphabet.index(k)}": 1.0} for k in keys]
    assert dec.decode(items) == keys
    for cut in range(1, 6):
        assert dec.prefix(items[:cut]).finish(items[cut:]) == (3 / 4, 1 / 5)


def test_incremental_equals_measures_on_every_forced_label_sequence_up_to_length_4():
    keys = all_keys()
    dec = forcing_decoder(keys)
    checked = 0
    first = [k for k in keys if k.startswith("START/")]
    for n in range(1, 5):
        for rest in itertools.product(range(len(keys) - len(first)), repeat=n - 1):
            if n == 4 and (sum(rest) % 13):          # a sample of the length-4 sequences
                continue
            for f in range(len(first)):
                seq = [first[f]] + [keys[i] for i in rest]
                items = [{f"k{keys.index(k)}": 1.0} for k in seq]
                want = measures_of(seq)
                for cut in range(1, n + 1):
                    assert dec.prefix(items[:cut]).finish(items[cut:]) == want, (seq, cut)
                checked += 1
    assert checked > 1000


def test_incremental_equals_full_decoding_with_random_weights():
    rng = np.random.default_rng(0)
    prng = random.Random(0)
    keys = all_keys()
    for trial in range(40):
        dec = random_decoder(rng, keys, scale=0.5 + trial % 4)
        for _ in range(25):
            n = prng.randint(1, 25)
            items = [{f"f{prng.randrange(30)}": prng.uniform(0, 2)
                      for _ in range(prng.randint(0, 4))} for _ in range(n)]
            full = dec.decode(items)
            want = measures_of(full)
            assert dec.measures(items) == want
            cut = prng.randint(1, n)
            state = dec.prefix(items[:cut])
            assert state.finish(items[cut:]) == want
            assert dec.decode_with_suffix(state, items[cut:]) == want
            assert state.labels(items[cut:]) == full


def token_sequences(rng, count):
    """``count`` random item sequences of 1-30 items, each with a ``tok0-9`` attribute."""
    for _ in range(count):
        yield [random_item(rng) | {f"tok{rng.randint(0, 9)}": 1.0}
               for _ in range(rng.randint(1, 30))]


def test_incremental_equals_tagger_and_measures_for_a_trained_model(trained):
    dec = trained.decoder_
    rng = random.Random(9)
    for x in token_sequences(rng, 400):
        want = measures_of(trained.predict_single(x))
        cut = rng.randint(1, len(x))
        assert dec.prefix(x[:cut]).finish(x[cut:]) == want


def test_prescored_items_give_the_same_result():
    rng = np.random.default_rng(8)
    dec = random_decoder(rng, all_keys())
    prng = random.Random(8)
    for _ in range(50):
        items = [{f"f{prng.randrange(30)}": 1.0} for _ in range(prng.randint(2, 15))]
        cut = prng.randint(1, len(items) - 1)
        state = dec.prefix(items[:cut])
        want = state.extend(items[cut]).finish(items[cut + 1:])
        rows = dec.state_scores(items[cut:])
        assert state.extend_scores(rows[0]).finish_scores(rows[1:]) == want
        assert want == measures_of(dec.decode(items))


def test_suffix_messages_give_the_forward_result():
    """Joining a prefix with a suffix's backward messages gives the tagger's θ/β, for a
    trained model and for random weights, with one suffix's messages shared by several
    prefixes; an empty suffix too."""
    def check(dec, seqs, rng):
        for x in seqs:
            cut = rng.randint(1, len(x))
            msg = dec.suffix_messages(dec.state_scores(x[cut:]))
            assert msg.n == len(x) - cut
            assert dec.prefix(x[:cut]).finish_messages(msg) == measures_of(dec.decode(x))
            other = x[:1] + list(reversed(x[1:cut]))   # another prefix, the same suffix
            assert dec.prefix(other).finish_messages(msg) == \
                dec.prefix(other).finish(x[cut:])
            # θ alone from the messages' counts: the same θ, without the path
            for prefix in (x[:cut], other):
                state = dec.prefix(prefix)
                assert state.finish_theta(msg) == state.finish_messages(msg)[0]

    prng = random.Random(10)
    rng = np.random.default_rng(10)
    check(random_decoder(rng, all_keys()),
          [[{f"f{prng.randrange(30)}": 1.0} for _ in range(prng.randint(1, 20))]
           for _ in range(200)], prng)


def test_suffix_messages_for_a_trained_model(trained):
    dec = trained.decoder_
    rng = random.Random(11)
    for x in token_sequences(rng, 300):
        cut = rng.randint(1, len(x))
        msg = dec.suffix_messages(dec.state_scores(x[cut:]))
        assert dec.prefix(x[:cut]).finish_messages(msg) == measures_of(trained.predict_single(x))
        assert dec.prefix(x[:cut]).finish_theta(msg) == measures_of(trained.predict_single(x))[0]


def test_prepended_messages_equal_the_suffix_messages():
    """Building a suffix's backward messages one item at a time from its end (rollouts
    that share their ends) gives exactly the messages of the whole stacked suffix."""
    rng = np.random.default_rng(12)
    dec = random_decoder(rng, all_keys())
    for n in (1, 2, 7, 25):
        rows = rng.normal(size=(n, dec.n_labels))
        msg = None
        for row in rows[::-1]:
            msg = dec.prepend_messages(row, msg)
        want = dec.suffix_messages(rows)
        assert msg.n == want.n == n
        assert np.array_equal(msg.best, want.best) and msg.args == want.args
        assert np.array_equal(msg.theta, want.theta)
        assert not msg.best.flags.writeable and not msg.theta.flags.writeable


def test_prefix_states_are_immutable_and_shareable():
    rng = np.random.default_rng(4)
    keys = all_keys()
    dec = random_decoder(rng, keys)
    prng = random.Random(4)
    items = [{f"f{prng.randrange(30)}": 1.0} for _ in range(12)]
    root = dec.prefix(items[:5])
    snapshot = (root.delta.copy(), root.counts.copy(), root.fixed.copy(), root.tail.copy())
    branches = [root.extend({f"f{i}": 1.0}) for i in range(6)]
    for i, b in enumerate(branches):
        assert b.n == 6 and b.parent is root
        full = items[:5] + [{f"f{i}": 1.0}] + items[5:]
        assert b.finish(items[5:]) == measures_of(dec.decode(full))
    assert np.array_equal(root.delta, snapshot[0]) and np.array_equal(root.counts, snapshot[1])
    assert np.array_equal(root.fixed, snapshot[2]) and np.array_equal(root.tail, snapshot[3])
    with pytest.raises(ValueError):
        root.delta[0] = 1.0
    with pytest.raises(ValueError):
        dec.prefix([])
    other = random_decoder(rng, keys)
    with pytest.raises(ValueError, match="another decoder"):
        other.decode_with_suffix(root, [])


# -- cross-validation ---------------------------------------------------------------------

def test_fold_ids_are_balanced_and_seeded():
    f = fold_ids(10, 3, seed=1)
    assert sorted(np.bincount(f).tolist()) == [3, 3, 4]
    assert f.tolist() == fold_ids(10, 3, seed=1).tolist()
    assert f.tolist() != fold_ids(10, 3, seed=2).tolist()


def test_cross_validation_prefers_a_sensible_regularisation():
    rng = random.Random(4)
    xs, ys = structured_data(rng, 90, ALPHABET[:6], chain=False)
    res = choose_regularization(xs, ys, grid=[(50.0, 50.0), (0.01, 0.01)], k=3, seed=0,
                         max_iterations=60)
    assert [(a, b) for a, b, _ in res.scores] == [(50.0, 50.0), (0.01, 0.01)]
    heavy, light = res.scores[0][2], res.scores[1][2]
    assert light > heavy + 0.2           # over-regularised: little better than a constant
    assert (res.c1, res.c2) == (0.01, 0.01)
    again = choose_regularization(xs, ys, grid=[(50.0, 50.0), (0.01, 0.01)], k=3, seed=0,
                           max_iterations=60)
    assert again == res
    with pytest.raises(ValueError, match="needs at least"):
        choose_regularization(xs[:2], ys[:2], k=3)


def test_cross_validation_parallel_equals_serial():
    rng = random.Random(6)
    xs, ys = structured_data(rng, 30, ALPHABET[:4])
    grid = [(0.0, 0.1), (0.1, 0.01)]
    a = choose_regularization(xs, ys, grid=grid, k=2, seed=3, max_iterations=30)
    b = choose_regularization(xs, ys, grid=grid, k=2, seed=3, max_iterations=30, n_jobs=2)
    assert a == b


# -- LabelModel ---------------------------------------------------------------------------

def test_label_model_learns_the_labelling_scheme(model):
    rng = random.Random(99)
    tests = [make_record(rng, 1000 + i) for i in range(30)]
    for r in tests:
        assert model.predict_one(r) == r.labels
        assert model.predict_measures(r) == (theta(r.labels), beta(r.labels))
    assert model.regularization_ is not None
    assert len(model.regularization_.scores) == 4
    assert model.regularization_.c1 == model.crf_.c1 and model.regularization_.c2 == model.crf_.c2
    assert set(model.labels_) == {lp.key() for lp in RULE.values()} | {"START/COLLECT"}
    assert model.tasks_ == tuple(sorted(TASKS))


def test_save_load_gives_the_same_predictions(model, tmp_path):
    path = tmp_path / "m.json"
    model.save(path)
    loaded = LabelModel.load(path, featurizer=toy_featurizer)
    rng = random.Random(5)
    for i in range(30):
        r = make_record(rng, i)
        r.plan.append("(look l99)")               # an argument never seen in training
        r.labels = None
        assert loaded.predict_one(r) == model.predict_one(r)
        assert loaded.predict_measures(r) == model.predict_measures(r)
    head = json.loads(path.read_text())
    assert head["format"] == "explicable-crf-model" and head["version"] == 1
    assert head["tasks"] == sorted(TASKS) and head["features"] == "plan,progress"
    assert head["labels"] == model.labels_ and head["featurizer"] == "custom"
    assert head["hyperparameters"]["c1"] == model.crf_.c1
    assert loaded.crf_.to_bytes() == model.crf_.to_bytes()
    loaded.save(tmp_path / "again.json")
    assert (tmp_path / "again.json").read_bytes() == path.read_bytes()


def test_same_seed_gives_the_same_model_file(records, tmp_path):
    LabelModel(featurizer=toy_featurizer, seed=1).fit(records).save(tmp_path / "a.json")
    LabelModel(featurizer=toy_featurizer, seed=1).fit(records).save(tmp_path / "b.json")
    assert (tmp_path / "a.json").read_bytes() == (tmp_path / "b.json").read_bytes()


def test_fixed_hyperparameters_skip_cross_validation(records):
    m = LabelModel(featurizer=toy_featurizer, c1=0.3, c2=0.02).fit(records[:10])
    assert m.regularization_ is None and (m.crf_.c1, m.crf_.c2) == (0.3, 0.02)
    m = LabelModel(featurizer=toy_featurizer, cv=False).fit(records[:10])
    assert m.regularization_ is None and (m.crf_.c1, m.crf_.c2) == (0.05, 0.01)
    m = LabelModel(featurizer=toy_featurizer, c2=0.01, seed=2).fit(records[:12])
    assert m.regularization_ is not None and len(m.regularization_.scores) == 3
    assert all(b == 0.01 for _, b, _ in m.regularization_.scores)
    m = LabelModel(featurizer=toy_featurizer, c1=0.0, seed=2).fit(records[:12])
    assert m.regularization_ is None and (m.crf_.c1, m.crf_.c2) == (0.0, 0.01)


def test_tasks_mismatch_is_an_input_error(model):
    r = make_record(random.Random(1), 1, tasks=["BUILD"], labelled=False)
    with pytest.raises(InputError, match=r"tasks \['BUILD'\] differ from the model's tasks"):
        model.predict_one(r)
    with pytest.raises(InputError, match="differ"):
        model.predict_measures(r)
    # the order of the task list does not matter
    same = make_record(random.Random(1), 2, tasks=list(reversed(TASKS)), labelled=False)
    assert len(model.predict_one(same)) == len(same.plan) + 1


def test_training_input_errors(records):
    fit = LabelModel(featurizer=toy_featurizer, cv=False).fit
    with pytest.raises(InputError, match="empty"):
        fit([])
    unlabelled = make_record(random.Random(2), 7, labelled=False)
    with pytest.raises(InputError, match="'r7' has no labels"):
        fit(records[:3] + [unlabelled])
    short = make_record(random.Random(2), 8)
    short.plan.append("(look l1)")
    with pytest.raises(InputError, match="'r8'.*label pairs for"):
        fit([short])
    other = make_record(random.Random(2), 9, tasks=["BUILD", "COLLECT", "OBSERVE", "STORE"])
    with pytest.raises(InputError, match="'r9': its tasks"):
        fit(records[:3] + [other])
    bad_feats = LabelModel(featurizer=lambda r: toy_featurizer(r)[:-1], cv=False)
    with pytest.raises(InputError, match="items for"):
        bad_feats.fit(records[:3])
    with pytest.raises(InputError):  # parameters are checked by fit (scikit-learn's way)
        LabelModel(c1=-0.5, featurizer=toy_featurizer).fit(records[:3])
    with pytest.raises(InputError):
        LabelModel(features=" , ").fit(records[:3])


def test_augment_hook_adds_training_sequences(records):
    def state_free(record, items, labels):
        # the same plan with a state-free tail: only the action name survives
        cut = max(1, len(items) // 2)
        tail = [{k: v for k, v in it.items() if k.startswith("name=")} for it in items[cut:]]
        yield list(items[:cut]) + tail, labels

    m = LabelModel(featurizer=toy_featurizer, cv=False).fit(records[:20], augment=state_free)
    assert m.n_sequences_ == 40
    r = make_record(random.Random(8), 50)
    items = toy_featurizer(r)
    bare = items[:1] + [{k: v for k, v in it.items() if k.startswith("name=")}
                        for it in items[1:]]
    assert m.predict_items(bare) == r.labels


def _corrupt(tmp_path, model, name, mutate):
    obj = model.to_json()
    mutate(obj)
    p = tmp_path / name
    p.write_text(json.dumps(obj))
    return p


def test_malformed_model_files_are_input_errors_naming_the_file(model, tmp_path):
    cases = {}
    p = tmp_path / "garbage.json"
    p.write_bytes(b"\x00\xffnot json")
    cases[p] = "not an explicable model file"
    p = tmp_path / "other.json"
    p.write_text('{"format": "something-else"}')
    cases[p] = "not an explicable model file"
    cases[_corrupt(tmp_path, model, "b64.json",
                   lambda o: o.update(crfsuite_model="!!!"))] = "not base64"
    cases[_corrupt(tmp_path, model, "trunc.json",
                   lambda o: o.update(crfsuite_model=o["crfsuite_model"][:200]))] = "checksum"

    def damage(o):  # damaged CRFsuite bytes with a matching checksum
        data = bytearray(base64.b64decode(o["crfsuite_model"]))
        data[4:8] = (len(data) + 5).to_bytes(4, "little")
        o["crfsuite_model"] = base64.b64encode(bytes(data)).decode()
        o["crfsuite_sha256"] = hashlib.sha256(bytes(data)).hexdigest()
    cases[_corrupt(tmp_path, model, "crf.json", damage)] = "bad CRFsuite model"
    cases[_corrupt(tmp_path, model, "newer.json", lambda o: o.update(version=99))] = "newer"
    cases[_corrupt(tmp_path, model, "labels.json",
                   lambda o: o.update(labels=["A/B"]))] = "label alphabet"
    cases[_corrupt(tmp_path, model, "hp.json",
                   lambda o: o["hyperparameters"].pop("c1"))] = "'c1' missing"
    cases[_corrupt(tmp_path, model, "seed.json", lambda o: o.update(seed="x"))] = "integers"
    cases[_corrupt(tmp_path, model, "feat.json", lambda o: o.update(features=" "))] = "no feature"
    cases[_corrupt(tmp_path, model, "c2.json",
                   lambda o: o["hyperparameters"].update(c2="big"))] = "bad hyper-parameters"
    cases[_corrupt(tmp_path, model, "c1.json",
                   lambda o: o["hyperparameters"].update(c1=float("nan")))] = "c1 must be"
    cases[_corrupt(tmp_path, model, "family.json",
                   lambda o: o.update(features="plan,nonsense"))] = "'nonsense'"
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000 + "]" * 100_000)
    cases[p] = "not an explicable model file"
    p = tmp_path / "digits.json"
    p.write_text('{"format": ' + "9" * 5000 + "}")
    cases[p] = "not an explicable model file"
    cases[tmp_path / "missing.json"] = "not found"
    for path, msg in cases.items():
        with pytest.raises(InputError, match=msg) as info:
            LabelModel.load(path)
        assert info.value.where == str(path)
        assert str(path) in info.value.format()


def test_item_scores_fast_path_matches_state_scores():
    import random as _random

    import pycrfsuite  # noqa: F401

    rng = _random.Random(3)
    xs = [[{f"a{rng.randint(0, 9)}": 1.0, f"b{rng.randint(0, 4)}": rng.random()}
           for _ in range(6)] for _ in range(30)]
    ys = [[rng.choice("xyz") for _ in range(6)] for _ in range(30)]
    crf = SequenceCRF(c1=0.0, c2=0.1).fit(xs, ys)
    dec = crf.decoder_
    for item in (x for seq in xs[:10] for x in seq):
        assert np.allclose(dec.item_scores(item), dec.state_scores([item])[0])
    assert np.allclose(dec.item_scores({"unknown": 1.0}), 0.0)


def test_parallel_feature_extraction_gives_the_same_model(tmp_path):
    from explicable.datasets.rover import generate
    from explicable.features import tail_augmenter

    records = generate(210, max_hidden=2, seed=5)
    a = LabelModel(n_jobs=1).fit(records, augment=tail_augmenter(copies=1))
    b = LabelModel(n_jobs=2).fit(records, augment=tail_augmenter(copies=1))
    a.save(tmp_path / "a.model")
    b.save(tmp_path / "b.model")
    assert (tmp_path / "a.model").read_bytes() == (tmp_path / "b.model").read_bytes()
