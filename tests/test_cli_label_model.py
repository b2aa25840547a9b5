"""`explicable label model`: several tasks from the command line or the dataset (spec 3.4)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from explicable.labels.records import Record, read_dataset, write_dataset
from test_humans import DOMAIN, problem

EXE = str(Path(sys.executable).with_name("explicable"))
PLAN = ["(move l1 l0)", "(move l0 l1)", "(move l1 l2)", "(move l2 l3)", "(move l3 l4)"]
EXPECTED = ["START/LEFT", "LEFT/RIGHT", "RIGHT/RIGHT", "RIGHT/RIGHT", "RIGHT/RIGHT",
            "RIGHT/-"]


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([EXE, *args], capture_output=True, text=True, timeout=120)


def setup(tmp_path: Path, **extra) -> tuple[str, str]:
    (tmp_path / "corridor.pddl").write_text(DOMAIN)
    text = problem("l1", "(and (visited l0) (visited l4))", jump=False)
    rec = Record(id="r0", domain="corridor.pddl", plan=PLAN, tasks=extra.pop("tasks", []),
                 problem=text, extra=extra)
    write_dataset(tmp_path / "in.jsonl", [rec])
    return str(tmp_path / "in.jsonl"), str(tmp_path / "corridor.pddl")


def keys(path: Path) -> list[str]:
    (rec,) = read_dataset(path)
    return [lp.key() for lp in rec.labels]


def test_tasks_from_the_command_line(tmp_path):
    data, dom = setup(tmp_path)
    out = tmp_path / "out.jsonl"
    for flags in (["--task", "(visited l0)=LEFT", "--task", "(visited l4)=RIGHT"],
                  ["--tasks", "(visited l0)=LEFT,(visited l4)=RIGHT"]):
        proc = run("label", "model", data, "--human-domain", dom, *flags, "--out", str(out))
        assert proc.returncode == 0, proc.stderr
        assert keys(out) == EXPECTED
        assert json.loads(out.read_text())["tasks"] == ["LEFT", "RIGHT"]


def test_tasks_from_the_dataset(tmp_path):
    data, dom = setup(tmp_path, tasks=["LEFT", "RIGHT"],
                      task_goals={"LEFT": ["(visited l0)"], "RIGHT": ["(visited l4)"]})
    out = tmp_path / "out.jsonl"
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert keys(out) == EXPECTED
    # by predicate: one task for both atoms; visiting l0 first lowers d, so VISIT/VISIT
    data, dom = setup(tmp_path, tasks=["VISIT"], task_goals={"VISIT": "visited"})
    assert run("label", "model", data, "--human-domain", dom, "--out", str(out)).returncode == 0
    assert keys(out) == ["START/VISIT"] + ["VISIT/VISIT"] * 4 + ["VISIT/-"]


def test_bad_tasks_are_one_error_line(tmp_path):
    out = tmp_path / "out.jsonl"
    data, dom = setup(tmp_path, tasks=["LEFT", "RIGHT"])
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "no 'task_goals'" in proc.stderr and "in.jsonl:1" in proc.stderr
    proc = run("label", "model", data, "--human-domain", dom, "--task", "holding=X",
               "--out", str(out))
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "predicate 'holding'" in proc.stderr
    data, dom = setup(tmp_path, tasks=["A"], task_goals={"A": 3})
    proc = run("label", "model", data, "--human-domain", dom, "--out", str(out))
    assert proc.returncode == 2 and "'task_goals' of 'A'" in proc.stderr
    assert not out.exists()
