"""benchmarks/compare_results.py: two reproduce folders agree except for times."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).parent.parent / "benchmarks" / "compare_results.py"


def _folder(path: Path, theta: float, time_s: float, plan: str) -> Path:
    path.mkdir()
    results = {"settings": {"quick": True, "seed": 0, "jobs": 1},
               "E3": [{"trial": 1, "expd_theta": theta, "expd_time_s": time_s}]}
    (path / "results.json").write_text(json.dumps(results))
    (path / "e6_problems.csv").write_text(f"problem,opt_plan,opt_time_s\np0,{plan},{time_s}\n")
    return path


def _compare(a: Path, b: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), str(a), str(b)], capture_output=True,
                          text=True, check=False)


def test_times_aside_identical_runs_agree(tmp_path):
    a = _folder(tmp_path / "a", 0.9, 0.01, "(pick-up b1)")
    b = _folder(tmp_path / "b", 0.9, 0.07, "(pick-up b1)")
    out = _compare(a, b)
    assert out.returncode == 0 and out.stdout.startswith("identical"), out.stdout


def test_a_changed_value_or_plan_is_reported(tmp_path):
    a = _folder(tmp_path / "a", 0.9, 0.01, "(pick-up b1)")
    b = _folder(tmp_path / "b", 0.900001, 0.01, "(pick-up b2)")
    out = _compare(a, b)
    assert out.returncode == 1
    assert "results.json: E3[0].expd_theta: 0.9 -> 0.900001" in out.stdout
    assert "e6_problems.csv: rows[0].opt_plan: '(pick-up b1)' -> '(pick-up b2)'" in out.stdout


def test_not_a_reproduce_folder(tmp_path):
    a = _folder(tmp_path / "a", 0.9, 0.01, "(pick-up b1)")
    out = _compare(a, tmp_path)
    assert out.returncode == 2 and out.stderr.startswith("error:")
