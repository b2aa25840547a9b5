"""`explicable reproduce` end to end on tiny sizes: the files, the schema, determinism."""

from __future__ import annotations

import json
import sys
import types

import pytest

from explicable.cli import main
from explicable.experiments.schema import check_results
from explicable.labels import pair


class _FakeModel:
    """Stand-in for LabelModel until it can train on rover data: θ̂ from the plan."""

    def predict_measures(self, record):
        n = len(record.plan)
        nav = sum(1 for a in record.plan if a.startswith("(navigate"))
        return (1.0 - nav / (2 * n) if n else 1.0, 0.5)

    def save(self, path):
        open(path, "w").write("fake")


def _fake_label_plan(scenario, plan):
    out = [pair("START", "COLLECT")]
    for i, a in enumerate(plan):
        out.append(pair("COLLECT" if (i % 3) else (), ()))
    return out


@pytest.fixture
def standins(monkeypatch):
    """Stand-ins for pieces not landed yet (removed as they land)."""
    from explicable.experiments import reproduce

    monkeypatch.setattr(reproduce, "train_model", lambda records, seed, jobs=1: _FakeModel())
    mods = {
        "explicable.domains.rover.dataset": {"generate": lambda *a, **k: []},
        "explicable.domains.rover.human": {"label_plan": _fake_label_plan},
        "explicable.search.ff_expd": {"solve": lambda task, *a, **k: __import__(
            "explicable.search.ff", fromlist=["solve"]).solve(task)},
        "explicable.experiments.e1": {"run_e1": lambda train_n, test_n, ks, features, seed: [
            {"k": k, "n": test_n, "n_skipped": 0, "theta_ratio_mean": 1.0,
             "theta_ratio_std": 0.1, "beta_ratio_mean": 0.9, "beta_ratio_std": 0.2,
             "label_accuracy": 0.8} for k in ks]},
    }
    for name, attrs in mods.items():
        try:
            __import__(name)
            continue
        except ImportError:
            pass
        m = types.ModuleType(name)
        for k, v in attrs.items():
            setattr(m, k, v)
        monkeypatch.setitem(sys.modules, name, m)


def _strip_times(obj):
    if isinstance(obj, dict):
        return {k: _strip_times(v) for k, v in obj.items() if not k.endswith("time_s")}
    if isinstance(obj, list):
        return [_strip_times(v) for v in obj]
    return obj


def test_tiny_run_writes_every_file(tmp_path, standins, capsys):
    out = tmp_path / "out"
    rc = main(["reproduce", "--sizes", "tiny", "--only", "E1,E2,E5", "--out", str(out),
               "--seed", "3", "--quiet"])
    assert rc == 0
    res = json.loads((out / "results.json").read_text())
    assert check_results(res) == []
    assert set(res) == {"settings", "E1", "E2", "E4"}  # E5 is E4's plan lengths
    assert res["settings"] == {"quick": False, "seed": 3, "jobs": 1}
    assert [r["k"] for r in res["E2"]] == [1, 3]
    for name in ("report.md", "e1.png", "e2.png", "e4.png", "e5.png", "e1.csv", "e2.csv",
                 "e2_goals.csv", "e2_candidates.csv", "e4.csv", "e5.csv",
                 "e3_e4_problems.csv"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "e1.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    for needle in ("## E1", "## E2", "## E4", "## E5", "![E2](e2.png)", "21.9", "Paper:"):
        assert needle in report, needle
    assert "## E3" not in report and "## E6" not in report
    assert capsys.readouterr().err == ""  # --quiet


def test_same_seed_same_results(tmp_path, standins):
    runs = []
    for name in ("a", "b"):
        main(["reproduce", "--sizes", "tiny", "--only", "E2,E3", "--out",
              str(tmp_path / name), "--quiet"])
        runs.append(json.loads((tmp_path / name / "results.json").read_text()))
    assert _strip_times(runs[0]) == _strip_times(runs[1])
    assert (tmp_path / "a" / "e2.csv").read_bytes() == (tmp_path / "b" / "e2.csv").read_bytes()


def test_bad_flags_are_one_line_errors(tmp_path, capsys):
    assert main(["reproduce", "--only", "E9", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "E9" in err and err.count("\n") == 1
    assert main(["reproduce", "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert main(["reproduce", "--sizes", '{"bogus": 1}', "--out", str(tmp_path)]) == 2
