"""`explicable reproduce` end to end on tiny sizes: the files, the schema, determinism."""

from __future__ import annotations

import json
import sys
import types

import pytest

from explicable.cli import main
from explicable.experiments.schema import check_results


def _standin_generate(count, max_hidden=3, min_hidden=1, seed=0):
    """Stand-in for explicable.domains.rover.dataset.generate until it lands."""
    import random

    from explicable.domains.rover.human import label_plan
    from explicable.domains.rover.scenario import generate_scenario
    from explicable.experiments.common import ff_plan, plan_names, rover_record, rover_task

    rng = random.Random(seed)
    out = []
    for i in range(count):
        scn = generate_scenario(rng, max_hidden, min_hidden)
        plan = plan_names(ff_plan(rover_task(scn)))
        r = rover_record(scn, plan, f"rover-{i:06d}")
        r.labels = label_plan(scn, plan)
        out.append(r)
    return out


def _standin_expd(task, model, public_goal, weights=None, time_limit=None):
    from explicable.search import ff

    return ff.solve(task, time_limit=time_limit)


@pytest.fixture
def standins(monkeypatch):
    """Stand-ins for pieces not landed yet (removed as they land)."""
    mods = {
        "explicable.domains.rover.dataset": {"generate": _standin_generate},
        "explicable.search.ff_expd": {"solve": _standin_expd},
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
