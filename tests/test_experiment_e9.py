"""E9 (other observers) on the tiny sizes: its rows, schema, targets and report."""

from __future__ import annotations

import dataclasses

from explicable.experiments import e9
from explicable.experiments.protocol import Context
from explicable.experiments.runner import TINY, Executor, Settings
from explicable.experiments.schema import E9_KEYS, E9_PLANNING_KEYS


def test_e9_tiny_run():
    settings = Settings(quick=True, seed=0, jobs=1, quiet=True,
                        sizes=dataclasses.replace(TINY, e9_sizes=(8,), e9_test=4))
    out = e9.run(Context(settings, Executor(settings), {}, ("E9",)))
    rows = out.results["E9"]
    # line: one size + the ablation; population: one size at 1 and 2 annotators + ablation
    assert [(r["observer"], r["annotators"], r["features"] == e9.ABLATION) for r in rows] == [
        ("line", 1, False), ("line", 1, True), ("population", 1, False),
        ("population", 2, False), ("population", 1, True)]
    for r in rows:
        assert set(r) == set(E9_KEYS)
        assert 0 <= r["accuracy"] <= 1 and 0 < r["ceiling"] <= 1
    assert rows[0]["ceiling"] == 1.0 and rows[2]["ceiling"] < 1.0
    planning = out.results["E9_planning"]
    assert [p["observer"] for p in planning] == ["line", "population"]
    for p in planning:
        assert set(p) == set(E9_PLANNING_KEYS)
        assert p["rand_theta"] <= p["oracle_theta"] and p["expd_select_theta"] <= p["oracle_theta"]
    lines = e9.report_lines(rows, planning)
    assert any("EXPD-SELECT" in x for x in lines)
    again = e9.run(Context(settings, Executor(settings), {}, ("E9",)))
    strip = [{k: v for k, v in r.items() if k != "train_s"} for r in rows]
    assert [{k: v for k, v in r.items() if k != "train_s"} for r in again.results["E9"]] == strip
