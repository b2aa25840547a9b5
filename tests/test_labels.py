"""Label pairs and the dataset format: keys, JSON, reading (bad lines), writing (bytes)."""

from __future__ import annotations

import json

import pytest

from explicable.errors import InputError
from explicable.labels.pairs import START, LabelPair, pair
from explicable.labels.records import (
    Record,
    dumps_record,
    iter_dataset,
    read_dataset,
    write_dataset,
)

TASKS = ["COLLECT", "STORE", "OBSERVE"]


def line(**over) -> dict:
    obj = {"id": "r1", "domain": "rover", "problem": "(define (problem p) (:domain rover))",
           "scenario": {"grid": [2, 1], "rover": [0, 0], "resources": [[1, 0]],
                        "storages": [], "observations": [], "hidden": []},
           "public_goal": ["(stored l0)"], "tasks": TASKS,
           "plan": ["(navigate l0 l1)", "(load l1)"],
           "labels": [{"current": ["START"], "next": ["COLLECT"]},
                      {"current": ["COLLECT"], "next": ["COLLECT"]},
                      {"current": ["COLLECT"], "next": []}],
           "source": "simulated", "score": None}
    obj.update(over)
    return obj


def write_lines(path, *objs) -> None:
    path.write_text("".join((o if isinstance(o, str) else json.dumps(o)) + "\n" for o in objs),
                    encoding="utf-8")


# -- LabelPair -----------------------------------------------------------------------------

@pytest.mark.parametrize(("lp", "key"), [
    (pair(START, "COLLECT"), "START/COLLECT"),
    (pair(), "-/-"),
    (pair("COLLECT", "STORE"), "COLLECT/STORE"),
    (pair(["STORE", "COLLECT"], ()), "COLLECT+STORE/-"),
    (pair((), ["OBSERVE", "COLLECT", "STORE"]), "-/COLLECT+OBSERVE+STORE"),
])
def test_key_is_canonical_and_round_trips(lp, key):
    assert lp.key() == key
    assert LabelPair.from_key(key) == lp
    assert LabelPair.from_json(lp.to_json()) == lp


def test_pair_is_frozen_hashable_and_set_valued():
    a = pair(["A", "B"], "C")
    b = LabelPair(frozenset({"B", "A"}), frozenset({"C"}))
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a.to_json() == {"current": ["A", "B"], "next": ["C"]}
    with pytest.raises(AttributeError):
        a.current = frozenset()  # type: ignore[misc]


@pytest.mark.parametrize("key", ["", "A", "A/B/C", "/A", "A+/B", "A+-/B", "A B/-", "--/-"])
def test_malformed_keys_are_refused(key):
    with pytest.raises(ValueError):
        LabelPair.from_key(key)


@pytest.mark.parametrize("name", ["-", "A/B", "A+B", "", "A B", "+"])
def test_task_names_that_break_keys_are_refused(name):
    with pytest.raises(ValueError):
        pair(name)


# -- Record --------------------------------------------------------------------------------

def test_record_round_trip_keeps_unknown_keys(tmp_path):
    obj = line(zeta={"b": 1, "a": [1, 2]}, alpha="kept")
    r = Record.from_json(obj)
    assert r.labels == [pair(START, "COLLECT"), pair("COLLECT", "COLLECT"), pair("COLLECT")]
    assert r.extra == {"zeta": {"b": 1, "a": [1, 2]}, "alpha": "kept"}
    assert r.n == 2
    back = json.loads(dumps_record(r))
    assert back == obj
    # standard keys first in a fixed order, then unknown keys sorted
    assert list(back) == ["id", "domain", "problem", "scenario", "public_goal", "tasks", "plan",
                          "labels", "source", "score", "alpha", "zeta"]


def test_dumps_is_compact_deterministic_and_utf8():
    a = Record.from_json(line(id="é-1", extra_b=2, extra_a=1))
    b = Record.from_json(dict(reversed(list(line(id="é-1", extra_b=2, extra_a=1).items()))))
    assert dumps_record(a) == dumps_record(b)
    text = dumps_record(a)
    assert "\n" not in text and ": " not in text and ", " not in text.replace("(stored l0)", "")
    assert '"é-1"' in text


def test_unlabelled_record_has_no_labels_key():
    r = Record.from_json(line(labels=None))
    assert r.labels is None
    assert "labels" not in json.loads(dumps_record(r))
    obj = line()
    del obj["labels"]
    assert Record.from_json(obj).labels is None


def test_optional_keys_have_defaults():
    r = Record.from_json({"id": "x", "domain": "d.pddl", "plan": [], "tasks": ["BUILD"],
                          "labels": [{"current": ["START"], "next": []}]})
    assert r.problem is None and r.scenario is None and r.public_goal == []
    assert r.source is None and r.score is None and r.labels == [pair(START)]


# -- reading -------------------------------------------------------------------------------

def test_read_and_write_give_the_same_bytes(tmp_path):
    src = tmp_path / "a.jsonl"
    write_lines(src, line(id="a"), "", line(id="b", labels=None, score=7, source="human:3"))
    records = read_dataset(src)
    assert [r.id for r in records] == ["a", "b"]
    assert records[1].score == 7 and records[1].source == "human:3"
    out = tmp_path / "out" / "b.jsonl"
    write_dataset(out, records)
    first = out.read_bytes()
    write_dataset(out, read_dataset(out))
    assert out.read_bytes() == first
    assert first.count(b"\n") == 2
    assert [r.id for r in iter_dataset(out)] == ["a", "b"]
    assert not list(out.parent.glob(".*.tmp"))


BAD = [
    ("{not json", "not valid JSON"),
    ("[1, 2]", "must be a JSON object"),
    (line(plan="(load l1)"), "'plan' must be a list"),
    (line(labels=line()["labels"][:2]), "2 label pairs for 2 actions (expected 3"),
    (line(labels=line()["labels"] + [{"current": [], "next": []}]), "4 label pairs"),
    (line(labels=[{"current": ["START"], "next": ["FLY"]}, {"current": [], "next": []},
                  {"current": [], "next": []}]), "FLY not in 'tasks'"),
    (line(labels=[{"current": [], "next": []}] * 3), "label 0 (a_0) must have the current"),
    (line(labels=[{"current": ["START"], "next": []}, {"current": ["START"], "next": []},
                  {"current": [], "next": []}]), "START may only be"),
    (line(labels=[{"current": ["START"], "next": []}, {"current": "COLLECT", "next": []},
                  {"current": [], "next": []}]), "must be a list of task names"),
    (line(labels=[{"current": ["START"], "next": []}, {"now": [], "next": []},
                  {"current": [], "next": []}]), "unknown key(s) in a label: now"),
    (line(tasks=["COL/LECT"]), "invalid task name 'COL/LECT'"),
    (line(tasks=["-"]), "invalid task name '-'"),
    (line(tasks=["A", "A"]), "lists a task twice"),
    (line(score=11), "'score' must be a number from 1 to 10"),
    (line(score=True), "'score' must be a number"),
    (line(id=""), "'id' must be a non-empty string"),
    ({"id": "x", "plan": [], "tasks": []}, "missing key 'domain'"),
    ("[" * 100_000 + "]" * 100_000, "not valid JSON: nested too deeply"),
    ('{"id": "x", "score": ' + "9" * 5000 + "}", "not valid JSON: Exceeds the limit"),
]


@pytest.mark.parametrize(("bad", "message"), BAD)
def test_a_bad_line_names_file_and_line(tmp_path, bad, message):
    path = tmp_path / "bad.jsonl"
    write_lines(path, line(id="ok1"), "", bad, line(id="ok2"))
    with pytest.raises(InputError) as info:
        read_dataset(path)
    err = info.value
    assert err.where == str(path) and err.line == 3
    assert message in err.message
    assert str(err).startswith(f"{path}:3: ")


def test_missing_file_and_non_utf8(tmp_path):
    with pytest.raises(InputError, match="not found"):
        read_dataset(tmp_path / "nope.jsonl")
    p = tmp_path / "latin.jsonl"
    p.write_bytes(json.dumps(line()).encode() + b"\n\xff\xfe\n")
    with pytest.raises(InputError) as info:
        read_dataset(p)
    assert info.value.line == 2 and "UTF-8" in info.value.message


def test_iter_dataset_is_lazy(tmp_path):
    path = tmp_path / "lazy.jsonl"
    write_lines(path, line(id="first"), "{broken")
    it = iter_dataset(path)
    assert next(it).id == "first"
    with pytest.raises(InputError):
        next(it)
