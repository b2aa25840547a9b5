"""`explicable measure` through the installed console script."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

EXE = Path(sys.executable).parent / "explicable"


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([str(EXE), *args], capture_output=True, text=True, timeout=60)


def rec(rid: str, plan: list[str], keys: list[str] | None) -> dict:
    from explicable.labels.pairs import LabelPair

    obj = {"id": rid, "domain": "rover", "tasks": ["C", "S", "O"], "plan": plan}
    if keys is not None:
        obj["labels"] = [LabelPair.from_key(k).to_json() for k in keys]
    return obj


@pytest.fixture
def data(tmp_path) -> Path:
    p = tmp_path / "d.jsonl"
    lines = [
        # the worked example of spec section 2
        rec("ex", ["(a)", "(b)", "(c)", "(d)"], ["START/C", "C/S", "C/S", "O/S", "-/-"]),
        rec("empty", [], ["START/-"]),
        rec("allbad", ["(a)", "(b)"], ["START/-", "-/-", "-/-"]),
    ]
    p.write_text("".join(json.dumps(x) + "\n" for x in lines))
    return p


def test_json_lines_in_input_order(data):
    res = run("measure", str(data), "--json")
    assert res.returncode == 0, res.stderr
    rows = [json.loads(x) for x in res.stdout.splitlines()]
    assert rows == [{"id": "ex", "theta": 0.75, "beta": 0.2},
                    {"id": "empty", "theta": 1.0, "beta": 1.0},
                    {"id": "allbad", "theta": 0.0, "beta": pytest.approx(1 / 3)}]


def test_table(data):
    res = run("measure", str(data))
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0].split() == ["id", "theta", "beta"]
    assert lines[1].split() == ["ex", "0.7500", "0.2000"]
    assert lines[-1].split()[:3] == ["mean", f"{(0.75 + 1 + 0) / 3:.4f}",
                                     f"{(0.2 + 1 + 1 / 3) / 3:.4f}"]


def _one_error(res: subprocess.CompletedProcess, where: str) -> str:
    assert res.returncode == 2
    err = res.stderr.strip().splitlines()
    assert len(err) == 1, res.stderr
    assert err[0].startswith(f"error: {where}"), err[0]
    assert "Traceback" not in res.stderr
    return err[0]


def test_bad_line_exits_2_naming_file_and_line(data):
    with data.open("a") as fh:
        fh.write(json.dumps(rec("short", ["(a)"], ["START/C"])) + "\n")
    msg = _one_error(run("measure", str(data), "--json"), f"{data}:4: ")
    assert "1 label pairs for 1 actions" in msg


def test_invalid_json_line(data):
    with data.open("a") as fh:
        fh.write("\n{oops\n")
    _one_error(run("measure", str(data)), f"{data}:5: ")


def test_unlabelled_record_is_an_error(data):
    with data.open("a") as fh:
        fh.write(json.dumps(rec("nolab", ["(a)"], None)) + "\n")
    msg = _one_error(run("measure", str(data)), f"{data}:4: ")
    assert "has no labels" in msg


def test_missing_file(tmp_path):
    _one_error(run("measure", str(tmp_path / "none.jsonl")), str(tmp_path / "none.jsonl"))
