"""E8 (explanations, balancing, obfuscation) in `explicable reproduce`."""

from __future__ import annotations

import json

import pytest

from explicable.cli import main
from explicable.experiments.e8 import COSTS, balanced_rows
from explicable.experiments.registry import schema
from explicable.experiments.schema import check_results


def test_balanced_rows_count_the_choices():
    blocks = [{"expd_cost": 10, "opt_cost": 6, "size": 2},   # explain while 6 + 2C < 10
              {"expd_cost": 6, "opt_cost": 6, "size": 1}]    # FF-EXPD optimal: never explain
    rover = [{"expd_cost": 20, "opt_cost": 18, "size": 1}]   # explain while C < 2
    rows = {r["explanation_cost"]: r for r in balanced_rows(blocks, rover)}
    assert sorted(rows) == sorted(COSTS)
    assert rows[0.0]["blocks_explain"] == 0.5 and rows[0.0]["blocks_score"] == 6.0
    assert rows[1.0]["blocks_explain"] == 0.5 and rows[1.0]["blocks_score"] == 7.0
    assert rows[2.0]["blocks_explain"] == 0.0 and rows[2.0]["rover_explain"] == 0.0
    assert rows[1.0]["rover_explain"] == 1.0 and rows[1.0]["rover_score"] == 19.0
    assert rows[10.0]["rover_score"] == 20.0


@pytest.mark.slow
def test_tiny_e8_run(tmp_path):
    out = tmp_path / "out"
    assert main(["reproduce", "--sizes", "tiny", "--only", "E8", "--out", str(out),
                 "--quiet"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert set(res) == {"settings", "E8", "E8_balanced"}
    assert check_results(res, schema()) == []
    s = res["E8"]
    assert s["blocks_n"] == 2 and s["blocks_verified"] == 2
    assert s["rover_n"] == 1 and s["rover_verified"] == 1
    # E6's first two OPT plans avoid heavy blocks: explained by lift costs, at most 3
    rows = (out / "e8_explanations.csv").read_text().splitlines()
    assert sum("(lift-cost b" in r for r in rows) == 2
    assert 1 <= s["blocks_size_mean"] <= s["blocks_size_max"] <= 3
    assert s["obf_guard_ff"] <= s["obf_n"]
    assert [r["explanation_cost"] for r in res["E8_balanced"]] == list(COSTS)
    assert (out / "e8.png").stat().st_size > 0
    assert "## E8" in (out / "report.md").read_text()
