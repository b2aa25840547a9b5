"""benchmarks/own_domain.py (E10): the public/hidden split rule, a collection folder that is
not there, and one small domain end to end (train on early problems, judge later ones)."""

from __future__ import annotations

import importlib.util
import json
import random
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).parent.parent / "benchmarks" / "own_domain.py"
spec = importlib.util.spec_from_file_location("own_domain", SCRIPT)
own = importlib.util.module_from_spec(spec)
spec.loader.exec_module(own)

sys.path.insert(0, str(Path(__file__).parent))
from test_own_domain import DOMAIN  # noqa: E402  (the courier domain of the walk-through)


def test_the_split_rule():
    # two or more predicates over the domain's problems: the one with the fewest goal
    # atoms over them all is hidden (ties: the alphabetically first), in every problem
    goals = [["(at p1 c1)", "(visited c2)", "(at p2 c3)", "(held p3)"],
             ["(at p1 c2)", "(visited c1)", "(visited c3)"]]
    assert own.hidden_predicate(goals) == "held"
    # at, visited, held: 3 atoms each, a tie: the alphabetically first
    assert own.hidden_predicate(goals + [["(held p1)", "(held p2)"]]) == "at"
    assert own.split_goal(goals[0], "held") == (
        ["(at p1 c1)", "(visited c2)", "(at p2 c3)"], ["(held p3)"])
    assert own.split_goal(goals[1], "held") == (goals[1], [])  # none of it: none hidden
    assert own.split_goal(["(held p1)"], "held") == (["(held p1)"], [])  # all: none
    # one predicate: every third atom is hidden
    on = [f"(on b{i} b{i + 1})" for i in range(7)]
    assert own.hidden_predicate([on, on[:3]]) is None
    assert own.split_goal(on) == ([on[0], on[1], on[3], on[4], on[6]], [on[2], on[5]])
    assert own.split_goal(on[:2]) == (on[:2], [])
    # one task a predicate of the public goal
    assert own.task_specs(["(at p1 c1)", "(visited c2)", "(at p2 c3)"]) == [
        "at=AT", "visited=VISITED"]
    assert own.task_name("communicated_soil-data") == "COMMUNICATED_SOIL_DATA"


def test_a_collection_folder_that_is_not_there_is_one_error_line(tmp_path):
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "nowhere")],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and proc.stderr.startswith("error:")
    assert len(proc.stderr.strip().splitlines()) == 1


def courier_problem(i: int, rng: random.Random) -> str:
    """A 3 x 3 courier problem: two packages to deliver (public) and a cell to visit."""
    adj = []
    for c in range(9):
        x, y = c % 3, c // 3
        for d in (c + 1 if x < 2 else None, c + 3 if y < 2 else None):
            if d is not None:
                adj += [f"(adj c{c} c{d})", f"(adj c{d} c{c})"]
    start, a, b, da, db, v = rng.sample(range(9), 6)
    return f"""(define (problem courier-{i}) (:domain courier)
  (:objects {' '.join(f'c{k}' for k in range(9))} - cell p1 p2 - pkg)
  (:init (at c{start}) (pkg-at p1 c{a}) (pkg-at p2 c{b}) (free) {' '.join(adj)})
  (:goal (and (pkg-at p1 c{da}) (pkg-at p2 c{db}) (visited c{v}))))"""


@pytest.mark.slow
def test_one_domain_end_to_end(tmp_path):
    folder = tmp_path / "collection" / "courier"
    folder.mkdir(parents=True)
    (folder / "domain.pddl").write_text(DOMAIN)
    rng = random.Random(7)
    for i in range(1, 7):
        (folder / f"p{i:02d}.pddl").write_text(courier_problem(i, rng))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "collection"),
                           "--domains", "courier,missing", "--train", "3", "--test", "3",
                           "--plans", "6", "--kstar-plans", "30", "--out", str(out)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    (courier, missing) = json.loads((out / "own_domain.json").read_text())
    assert "no folder" in missing["error"]
    assert courier["human"] == "exact" and courier["train_problems"] == ["p01", "p02", "p03"]
    assert courier["test_problems"] == ["p04", "p05", "p06"]
    assert courier["train_records"] >= 3 * 2 and 0 <= courier["cv_accuracy"] <= 1
    assert courier["summary"]["n"] == len(courier["problems"]) == 3
    for row in courier["problems"]:
        # the split: the visit is the hidden goal (one atom against two deliveries)
        assert (row["public"], row["hidden"]) == (2, 1)
        for name in own.PLANNERS:
            assert 0 <= row[f"{name}_theta"] <= 1 and 0 <= row[f"{name}_beta"] <= 1
            assert row[f"{name}_cost"] == row[f"{name}_steps"] >= 1  # unit costs
        assert row["topk_candidates"] >= 1 and not row["topk_fallback"]
    text = (out / "own_domain.md").read_text()
    assert "| courier | exact |" in text and "* missing: no folder" in text
