"""Agreement statistics (hand-computed), the drawing models, `label export|stats|serve`."""

from __future__ import annotations

import json
import subprocess

import pytest

from explicable.labelling.agreement import cronbach_alpha, fleiss_kappa
from explicable.labelling.states import drawing
from explicable.labelling.storage import Storage
from explicable.labels.pairs import START, pair
from explicable.labels.records import Record, read_dataset
from test_labelling_support import EXE, rover_record, write_dataset

# Fleiss (1971) style example (10 items, 14 raters, 5 categories): kappa = 0.20993
FLEISS_EXAMPLE = [[0, 0, 0, 0, 14], [0, 2, 6, 4, 2], [0, 0, 3, 5, 6], [0, 3, 9, 2, 0],
                  [2, 2, 8, 1, 1], [7, 7, 0, 0, 0], [3, 2, 6, 3, 0], [2, 5, 3, 2, 2],
                  [6, 5, 2, 1, 0], [0, 2, 2, 3, 7]]


def test_fleiss_kappa_known_values():
    assert fleiss_kappa(FLEISS_EXAMPLE) == pytest.approx(0.20993, abs=1e-5)
    assert fleiss_kappa([[3, 0], [0, 3]]) == pytest.approx(1.0)
    assert fleiss_kappa([[2, 0], [1, 1], [0, 0], [1, 0]]) == pytest.approx(
        (0.5 - (3 / 4) ** 2 - (1 / 4) ** 2) / (1 - (3 / 4) ** 2 - (1 / 4) ** 2))
    assert fleiss_kappa([[2, 0], [2, 0]]) is None          # one category only
    assert fleiss_kappa([[1, 0]]) is None                  # no item with 2 ratings


def test_cronbach_alpha_known_values():
    assert cronbach_alpha([[0.75, 0.5], [1.0, 1.0], [0.5, 0.0]]) == pytest.approx(8 / 9)
    assert cronbach_alpha([[1, 1], [0.5, 0.5], [0, 0]]) == pytest.approx(1.0)
    assert cronbach_alpha([[1, 0], [0, 1]]) is None         # total has no variance
    assert cronbach_alpha([[1, 0]]) is None


def study_db(tmp_path) -> tuple:
    """3 annotators, one plan of 3 actions; hand-computed kappa 1/46 and alpha 12/19."""
    rec = Record.from_json({"id": "q", "domain": "rover", "tasks": ["C", "S"],
                            "plan": ["(a)", "(b)", "(c)"]})
    st = Storage(tmp_path / "study.sqlite")
    st.bind([rec])
    pid = st.plans()[0].id
    rows = {"A": (["C", "C", ""], 10), "B": (["C", "S", ""], 1), "C": (["", "", ""], 1)}
    ids = {}
    for name, (cur, score) in rows.items():
        a = st.add_participant(name, {}, [pid])
        ids[name] = a.pseudonym
        st.add_answer(a.id, pid, 0, pair(START, "C"))
        for i, c in enumerate(cur, 1):
            st.add_answer(a.id, pid, i, pair(c or (), ()))
        st.save_score(a.id, pid, score)
    b = st.add_participant("partial", {}, [pid])
    st.add_answer(b.id, pid, 0, pair(START))
    st.close()
    return tmp_path / "study.sqlite", ids


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=60)


def test_stats_json_and_text(tmp_path):
    db, ids = study_db(tmp_path)
    res = run("label", "stats", "--db", str(db), "--json")
    assert res.returncode == 0, res.stderr
    s = json.loads(res.stdout)
    assert s["plans"] == 1 and s["answers"] == 13
    assert s["fleiss_kappa"]["kappa"] == pytest.approx(1 / 46)
    assert s["fleiss_kappa"]["items"] == 3
    assert s["cronbach_alpha"]["alpha"] == pytest.approx(12 / 19)
    assert s["cronbach_alpha"]["pairs"] == 3
    assert s["cronbach_alpha"]["mean_score"] == pytest.approx(4.0)
    per = {a["name"]: a for a in s["annotators"]}
    assert per["A"]["plans_labelled"] == 1 and per["A"]["plans_scored"] == 1
    assert per["partial"]["plans_labelled"] == 0 and per["partial"]["steps_answered"] == 1
    text = run("label", "stats", "--db", str(db))
    assert text.returncode == 0
    assert "Fleiss' kappa (current labels): 0.022 over 3 steps" in text.stdout
    assert "Cronbach's alpha (θ vs score): 0.632 over 3 scored plans" in text.stdout


def test_export_writes_the_dataset_format(tmp_path):
    db, ids = study_db(tmp_path)
    out = tmp_path / "out" / "human.jsonl"
    res = run("label", "export", "--db", str(db), "--out", str(out))
    assert res.returncode == 0, res.stderr
    recs = read_dataset(out)
    assert [r.source for r in recs] == [f"human:{ids[n]}" for n in "ABC"]
    assert [r.score for r in recs] == [10, 1, 1]
    assert recs[1].labels == [pair(START, "C"), pair("C"), pair("S"), pair()]
    assert recs[1].id == f"q:human:{ids['B']}" and recs[1].extra["annotator"] == ids["B"]
    assert "name" not in recs[1].extra
    first = out.read_bytes()
    assert run("label", "export", "--db", str(db), "--out", str(out)).returncode == 0
    assert out.read_bytes() == first
    m = run("measure", str(out), "--json")
    assert [json.loads(x)["theta"] for x in m.stdout.splitlines()] == \
        pytest.approx([2 / 3, 2 / 3, 0.0])


def _one_error(res: subprocess.CompletedProcess, start: str) -> str:
    assert res.returncode == 2, res
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: " + start), res.stderr
    return lines[0]


def test_cli_errors(tmp_path):
    _one_error(run("label", "stats", "--db", str(tmp_path / "no.sqlite")), str(tmp_path))
    _one_error(run("label", "export", "--db", str(tmp_path / "no.sqlite"), "--out",
                   str(tmp_path / "x.jsonl")), str(tmp_path))
    bad = tmp_path / "bad.jsonl"
    write_dataset(bad, [rover_record("ok"), {**rover_record("ok")}])
    msg = _one_error(run("label", "serve", str(bad), "--db", str(tmp_path / "d.sqlite")),
                     f"{bad}:2: ")
    assert "duplicate record id" in msg
    write_dataset(bad, [rover_record("ok"), rover_record("bad", ["(load l1)"])])
    msg = _one_error(run("label", "serve", str(bad), "--db", str(tmp_path / "d.sqlite")),
                     f"{bad}:2: ")
    assert "step 1" in msg
    _one_error(run("label", "serve", str(tmp_path / "none.jsonl"), "--db",
                   str(tmp_path / "d.sqlite")), str(tmp_path / "none.jsonl"))
    assert run("label").returncode == 2


def test_drawings_from_atoms():
    rover = Record.from_json(rover_record("r"))
    d = drawing(rover, ["(at l4)", "(loaded)", "(stored l2)", "(observed l3)", "(visited l4)"])
    assert d == {"kind": "rover", "width": 3, "height": 2, "rover": [1, 1], "loaded": True,
                 "resources": [], "storages": [{"cell": [2, 0], "full": True}],
                 "observations": [{"cell": [0, 1], "done": True}], "visited": [[1, 1]]}
    blocks = Record.from_json({"id": "b", "domain": "blocks", "tasks": ["BUILD"], "plan": []})
    d = drawing(blocks, ["(on l1 h)", "(ontable h)", "(ontable l2)", "(on l3 l1)",
                         "(holding l4)", "(clear l3)", "(clear l2)"])
    assert d == {"kind": "blocks", "stacks": [["h", "l1", "l3"], ["l2"]], "holding": "l4"}
    other = Record.from_json({"id": "o", "domain": "x.pddl", "tasks": ["T"], "plan": []})
    assert drawing(other, ["(at a)"]) == {"kind": "atoms"}
    assert drawing(other, None) == {"kind": "none"}
