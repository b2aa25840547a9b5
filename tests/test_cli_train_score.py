"""End to end through the console script: train, score, select; bad inputs exit 2."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from explicable.labels.measures import beta, theta
from explicable.labels.records import read_dataset, write_dataset

EXE = str(Path(sys.executable).with_name("explicable"))


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    from explicable.datasets.rover import generate

    d = tmp_path_factory.mktemp("cli")
    write_dataset(d / "train.jsonl", generate(40, max_hidden=3, min_hidden=1, seed=1))
    write_dataset(d / "test.jsonl", generate(8, max_hidden=3, min_hidden=1, seed=2))
    r = run("train", str(d / "train.jsonl"), "--out", str(d / "model.json"), "--no-cv")
    assert r.returncode == 0, r.stderr
    assert "trained on 40 plans (40 sequences)" in r.stdout
    assert "cross-validation: none" in r.stdout
    return d


def test_train_says_its_label_counts_and_cross_validation_accuracy(data, tmp_path):
    import re
    from collections import Counter

    r = run("train", str(data / "train.jsonl"), "--out", str(tmp_path / "m.json"))
    assert r.returncode == 0, r.stderr
    saved = json.loads((tmp_path / "m.json").read_text())["cross_validation"]
    best = next(s["accuracy"] for s in saved["scores"]
                if (s["c1"], s["c2"]) == (saved["c1"], saved["c2"]))
    assert f"cross-validation: label accuracy {best:.3f} on held-out plans " \
        f"({saved['folds']} folds, the best of {len(saved['scores'])} settings)" in r.stdout
    counts = Counter(lp.key() for rec in read_dataset(data / "train.jsonl")
                     for lp in rec.labels[1:])
    (key, n), = counts.most_common(1)
    assert re.search(rf"labels of {sum(counts.values())} actions: {re.escape(key)} {n} ",
                     r.stdout)


def test_train_is_deterministic(data):
    r = run("train", str(data / "train.jsonl"), "--out", str(data / "again.json"), "--no-cv",
            "--quiet")
    assert r.returncode == 0 and r.stdout == ""
    assert (data / "again.json").read_bytes() == (data / "model.json").read_bytes()
    saved = json.loads((data / "model.json").read_text())
    assert saved["features"] == "plan,progress"
    assert saved["tasks"] == ["COLLECT", "OBSERVE", "STORE"]


def test_score_json_lines(data):
    r = run("score", str(data / "model.json"), str(data / "test.jsonl"), "--json")
    assert r.returncode == 0, r.stderr
    rows = [json.loads(x) for x in r.stdout.splitlines()]
    recs = read_dataset(data / "test.jsonl")
    assert [row["id"] for row in rows] == [x.id for x in recs]
    hits = total = 0
    for row, rec in zip(rows, recs, strict=True):
        assert set(row) == {"id", "predicted", "theta", "beta", "theta_true", "beta_true",
                            "theta_interval", "beta_interval"}
        # the sampled labellings' interval holds the Viterbi labelling's value or lies
        # within [0, 1] around it
        lo, hi = row["theta_interval"]
        assert 0 <= lo <= hi <= 1 and lo - 0.2 <= row["theta"] <= hi + 0.2
        assert len(row["predicted"]) == len(rec.plan) + 1
        assert row["predicted"][0]["current"] == ["START"]
        assert row["theta_true"] == theta(rec.labels) and row["beta_true"] == beta(rec.labels)
        from explicable.labels.pairs import LabelPair

        pred = [LabelPair.from_json(p) for p in row["predicted"]]
        assert row["theta"] == pytest.approx(theta(pred))
        hits += sum(p == t for p, t in zip(pred, rec.labels, strict=True))
        total += len(pred)
    # 40 training plans with the progress features already label held-out plans well
    assert hits / total > 0.9
    # the summary goes to stderr, so that stdout stays JSON Lines
    mae = sum(abs(row["theta"] - row["theta_true"]) for row in rows) / len(rows)
    assert f"theta MAE {mae:.4f}" in r.stderr and f"label accuracy {hits / total:.3f}" \
        in r.stderr and r.stderr.startswith("summary: 8 plan(s)")
    text = run("score", str(data / "model.json"), str(data / "test.jsonl"))
    assert text.returncode == 0 and text.stdout.splitlines()[0].split()[:3] == ["id", "theta",
                                                                                "beta"]
    assert text.stdout.splitlines()[-1] == r.stderr.strip()


def test_select_picks_the_highest_predicted_theta(data):
    r = run("select", str(data / "model.json"), str(data / "test.jsonl"), "--group", "all",
            "--json")
    assert r.returncode == 0, r.stderr
    (row,) = [json.loads(x) for x in r.stdout.splitlines()]
    scores = [json.loads(x) for x in run("score", str(data / "model.json"),
                                         str(data / "test.jsonl"), "--json").stdout.splitlines()]
    best = max(range(len(scores)), key=lambda i: (scores[i]["theta"], -i))
    assert row["chosen"] == scores[best]["id"] and row["candidates"] == 8
    assert row["value"] == pytest.approx(scores[best]["theta"])
    # grouped by problem text: each record is its own problem here
    r = run("select", str(data / "model.json"), str(data / "test.jsonl"), "--by", "beta")
    assert r.returncode == 0 and len(r.stdout.splitlines()) == 8


def _one_error(r: subprocess.CompletedProcess) -> str:
    assert r.returncode == 2, (r.stdout, r.stderr)
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), r.stderr
    assert "Traceback" not in r.stderr
    return lines[0]


def test_bad_inputs_exit_2(data, tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert "not an explicable model file" in _one_error(
        run("score", str(bad), str(data / "test.jsonl")))
    model = json.loads((data / "model.json").read_text())
    model["crfsuite_sha256"] = "0" * 64
    damaged = tmp_path / "damaged.json"
    damaged.write_text(json.dumps(model))
    assert "malformed model file" in _one_error(
        run("score", str(damaged), str(data / "test.jsonl")))
    # another domain's tasks
    other = tmp_path / "other.jsonl"
    recs = read_dataset(data / "test.jsonl")
    recs[1].tasks = ["BUILD"]
    recs[1].labels = None
    write_dataset(other, recs)
    msg = _one_error(run("score", str(data / "model.json"), str(other)))
    assert f"{other}:2:" in msg and "differ from the model's tasks" in msg
    msg = _one_error(run("select", str(data / "model.json"), str(other)))
    assert "differ from the model's tasks" in msg
    assert "unknown feature family" in _one_error(
        run("train", str(data / "train.jsonl"), "--out", str(tmp_path / "m"), "--features",
            "plan,bogus"))
    assert "not found" in _one_error(run("score", str(tmp_path / "none"), str(other)))
    # an inapplicable action
    recs = read_dataset(data / "train.jsonl")[:3]
    recs[2].plan[0] = "(unload l0)"
    broken = tmp_path / "broken.jsonl"
    write_dataset(broken, recs)
    msg = _one_error(run("train", str(broken), "--out", str(tmp_path / "m"), "--no-cv"))
    assert f"{broken}:3:" in msg and "step 1" in msg


def test_errors_in_a_record_name_the_dataset_line(data, tmp_path):
    """A record's bad scenario or problem text is an error at the record's line of the
    dataset (it named no file, or a pseudo-file "record ID"); of two records with one id
    (concatenated datasets) the second's error named the first's line."""
    from explicable.domains import BUILTIN

    recs = read_dataset(data / "test.jsonl")[:3]
    recs[1].scenario = {"grid": "x", "rover": [0, 0]}
    path = tmp_path / "scenario.jsonl"
    write_dataset(path, recs)
    msg = _one_error(run("score", str(data / "model.json"), str(path)))
    assert msg.startswith(f"error: {path}:2: record {recs[1].id!r}: scenario")
    (tmp_path / "domain.pddl").write_text(BUILTIN["rover"].read_text())
    recs = read_dataset(data / "test.jsonl")[:2]
    recs[1].domain, recs[1].scenario, recs[1].problem = "domain.pddl", None, "(define ((("
    path = tmp_path / "problem.jsonl"
    write_dataset(path, recs)
    for args in (["score", str(data / "model.json"), str(path)],
                 ["train", str(path), "--no-cv", "--out", str(tmp_path / "m")]):
        msg = _one_error(run(*args))
        assert msg.startswith(f"error: {path}:2: record {recs[1].id!r}: problem: cannot parse")
    (first,) = read_dataset(data / "test.jsonl")[:1]
    recs = [first, dataclasses.replace(first, plan=["(fly l0 l1)", *first.plan[1:]])]
    twice = tmp_path / "twice.jsonl"
    write_dataset(twice, recs)
    msg = _one_error(run("score", str(data / "model.json"), str(twice)))
    assert msg.startswith(f"error: {twice}:2: record {first.id!r}: step 1: unknown action")
    msg = _one_error(run("train", str(twice), "--no-cv", "--out", str(tmp_path / "m")))
    assert msg.startswith(f"error: {twice}: record {first.id!r}: step 1: unknown action")
    assert msg.endswith("(records of this id: lines 1, 2)")
    assert not (tmp_path / "m").exists()


def test_bad_model_files_flags_and_outputs(data, tmp_path):
    """A model file naming an unknown feature extractor is the model file's error (it was
    blamed on the dataset); NaN or infinite L1/L2 weights and a negative seed are refused
    (a NaN model; numpy's traceback); the model is never written over its dataset."""
    model = json.loads((data / "model.json").read_text())
    model["features"] = "plan,bogus"
    odd = tmp_path / "odd.json"
    odd.write_text(json.dumps(model))
    msg = _one_error(run("score", str(odd), str(data / "test.jsonl")))
    assert msg.startswith(f"error: {odd}: malformed model file: unknown feature family")
    train = ["train", str(data / "train.jsonl"), "--out", str(tmp_path / "m")]
    for value in ("nan", "inf"):
        msg = _one_error(run(*train, "--c1", value))
        assert f"--c1 must be a number >= 0, not {value}" in msg
    assert "argument --seed: must be >= 0, not -1" in _one_error(run(*train, "--seed", "-1"))
    assert not (tmp_path / "m").exists()
    path = tmp_path / "copy.jsonl"
    path.write_bytes((data / "test.jsonl").read_bytes())
    msg = _one_error(run("train", str(path), "--no-cv", "--out", str(path)))
    assert "cannot write: it is the input file" in msg
    assert path.read_bytes() == (data / "test.jsonl").read_bytes()


def test_select_says_when_candidates_tie(data, tmp_path):
    rec = read_dataset(data / "test.jsonl")[0]
    twins = [dataclasses.replace(rec, id=i) for i in ("first", "second")]
    write_dataset(tmp_path / "twins.jsonl", twins)
    r = run("select", str(data / "model.json"), str(tmp_path / "twins.jsonl"), "--json")
    (row,) = [json.loads(x) for x in r.stdout.splitlines()]
    assert row["tied"] == 2 and row["chosen"] == "first" and row["candidates"] == 2
    r = run("select", str(data / "model.json"), str(tmp_path / "twins.jsonl"))
    assert f"(2 candidates, 2 tied at {row['value']:.4f}: the first taken)" in r.stdout
