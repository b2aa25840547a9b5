"""`explicable reproduce` end to end on tiny sizes: the files, the schema, determinism,
joblib and a local Dask cluster giving the same numbers."""

from __future__ import annotations

import json

import pytest

from explicable.cli import main
from explicable.experiments.schema import check_results

PNG = b"\x89PNG\r\n\x1a\n"


def _strip_times(obj):
    if isinstance(obj, dict):
        return {k: _strip_times(v) for k, v in obj.items()
                if not k.endswith("time_s") and k != "settings"}
    if isinstance(obj, list):
        return [_strip_times(v) for v in obj]
    return obj


def _run(out, *flags):
    rc = main(["reproduce", "--sizes", "tiny", "--out", str(out), "--quiet", *flags])
    assert rc == 0
    res = json.loads((out / "results.json").read_text())
    assert check_results(res) == []
    return res


def test_tiny_e3_run(tmp_path, capsys):
    out = tmp_path / "out"
    rc = main(["reproduce", "--sizes", '{"preset": "tiny", "model_train": 12, "e3_problems": 3}',
               "--only", "E3", "--seed", "3", "--jobs", "1", "--out", str(out), "--quiet"])
    assert rc == 0
    res = json.loads((out / "results.json").read_text())
    assert check_results(res) == []
    assert set(res) == {"settings", "E3"}
    assert res["settings"] == {"quick": False, "seed": 3, "jobs": 1}
    (row,) = res["E3"]
    assert row["trial"] == 1 and row["n"] == 3  # tiny keeps every problem
    for k in ("ff_theta", "expd_theta", "ff_beta", "expd_beta", "oracle_theta", "oracle_beta"):
        assert 0.0 <= row[k] <= 1.0, k
    # the oracle is the best of random optimal plans: never worse than their mean, and FF's
    # plans are never shorter than an optimal plan
    problems = (out / "e3_e4_problems.csv").read_text().splitlines()
    head = problems[0].split(",")
    for line in problems[1:]:
        r = dict(zip(head, line.split(","), strict=True))
        assert int(r["ff_steps"]) >= int(r["optimal_steps"])
        # the oracle ladder: the random optimal plans are some of all optimal plans (K*
        # finds them all here, as many as the rover's exact count), which are some of the
        # plans within 1.25x; top-k + EXPD-SELECT chooses among those plans
        assert r["oracle_all_capped"] == "False" and r["kstar_time_limit_hit"] == "False"
        assert int(r["kstar_optimal_cost"]) == int(r["optimal_steps"])
        for m, lb in (("theta", ""), ("beta", "_lb")):
            # OPT is one of the random optimal plans, the oracle the best of them
            assert float(r[f"opt_{m}"]) <= float(r[f"oracle_{m}"]) + 1e-12
            assert float(r[f"oracle_{m}"]) <= float(r[f"oracle_all_{m}{lb}"]) + 1e-12
            assert float(r[f"oracle_all_{m}{lb}"]) <= float(r[f"oracle_q125_{m}{lb}"]) + 1e-12
            assert float(r[f"topk_e3_{m}"]) <= float(r[f"oracle_q125_{m}{lb}"]) + 1e-12
            assert 1.0 <= float(r[f"oracle_q125_{m}_cost_ratio"]) <= 1.25
        # θ's exact rungs are at least K*'s lower bounds, and equal K*'s all-optimal rung
        # where K* listed every optimal plan; the exact count of optimal plans is K*'s
        assert float(r["oracle_q125_theta"]) >= float(r["kstar_q125_theta"]) - 1e-12
        assert float(r["oracle_all_theta"]) == pytest.approx(float(r["kstar_all_theta"]))
        assert int(r["oracle_all_plans"]) == int(r["kstar_optimal_plans"])
        assert int(r["oracle_q125_plans"]) >= int(r["kstar_q125_plans"])
        assert float(r["e3_theta"]) <= float(r["oracle_q125_theta"]) + 1e-12 or \
            float(r["e3_cost_ratio"]) > 1.25
        assert 1.0 <= float(r["topk_e3_cost_ratio"]) <= 1.25
        assert int(r["topk_candidates"]) == 20 and float(r["topk_time_s"]) > 0
    assert row["oracle_all_theta"] >= row["oracle_theta"] - 1e-9
    assert row["oracle_q125_theta"] >= row["oracle_all_theta"] - 1e-9
    assert row["oracle_all_capped"] == 0 and row["oracle_all_plans"] >= 1
    assert row["opt_theta"] <= row["oracle_theta"] + 1e-9
    assert 0.0 <= row["p_opt_theta"] <= 1.0 and 0.0 <= row["p_q125_theta"] <= 1.0
    pooled = (out / "e3_pooled.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in pooled[1:]] == [
        "FF", "OPT", "best of all optimal", "best within 1.25×", "top-k + EXPD-SELECT"]
    assert 0.0 <= row["p_topk_theta"] <= 1.0 and row["topk_time_s"] > 0
    for name in ("report.md", "e3.png", "e3.csv", "e3_e4_problems.csv"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "e3.png").read_bytes()[:8] == PNG
    report = (out / "report.md").read_text()
    assert "## E3" in report and "![E3](e3.png)" in report and "## E1" not in report
    assert "Oracle ladder" in report and "top-k + EXPD-SELECT vs FF-EXPD" in report
    assert capsys.readouterr().err == ""  # --quiet


@pytest.mark.slow
def test_tiny_run_of_everything_writes_every_file(tmp_path):
    out = tmp_path / "out"
    res = _run(out)
    assert set(res) == {"settings", "E1", "E2", "E3", "E4", "E6", "E7", "E7_prediction", "E8",
                        "E8_balanced", "E9", "E9_planning"}
    assert [r["k"] for r in res["E1"]] == [1, 3] and [r["k"] for r in res["E2"]] == [1, 3]
    assert res["E6"]["n_problems"] == 2
    for r in res["E2"]:  # ORACLE-SELECT bounds both others
        assert r["oracle_theta"] >= max(r["expd_theta"], r["rand_theta"]) - 1e-9
        assert r["oracle_beta"] >= max(r["expd_beta"], r["rand_beta"]) - 1e-9
    for e in ("e1", "e2", "e3", "e4", "e5", "e6", "e8"):
        assert (out / f"{e}.png").read_bytes()[:8] == PNG, e
        assert (out / f"{e}.csv").stat().st_size > 0, e
    for name in ("e2_goals.csv", "e2_candidates.csv", "e3_e4_problems.csv",
                 "e6_problems.csv", "models/rover.crfmodel", "models/blocks.crfmodel"):
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    for n in range(1, 8):
        assert f"## E{n}" in report and f"![E{n}](e{n}.png)" in report
    for paper in ("77.8 %", "21.9", "50-150 %"):
        assert paper in report


@pytest.mark.slow
def test_same_seed_same_results_serial_and_joblib(tmp_path):
    a = _run(tmp_path / "a", "--only", "E2,E3", "--jobs", "1")
    b = _run(tmp_path / "b", "--only", "E2,E3", "--jobs", "1")
    c = _run(tmp_path / "c", "--only", "E2,E3", "--jobs", "2")
    assert _strip_times(a) == _strip_times(b) == _strip_times(c)
    assert c["settings"]["jobs"] == 2
    for name in ("e2.csv", "e2_candidates.csv", "e2.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    d = _run(tmp_path / "d", "--only", "E2", "--seed", "1")
    assert _strip_times(d)["E2"] != _strip_times(a)["E2"]


@pytest.mark.slow
def test_local_dask_cluster_gives_the_same_results(tmp_path):
    pytest.importorskip("distributed")
    serial = _run(tmp_path / "s", "--only", "E2", "--jobs", "1")
    dask = _run(tmp_path / "d", "--only", "E2", "--jobs", "2", "--dask", "local")
    assert _strip_times(serial) == _strip_times(dask)
    assert "(dask)" in (tmp_path / "d" / "report.md").read_text()


def test_tiny_e7_run(tmp_path):
    out = tmp_path / "out"
    res = _run(out, "--only", "E7")
    assert set(res) == {"settings", "E7", "E7_prediction"}
    pred, syn = res["E7_prediction"], res["E7"]
    assert [(r["domain"], r["k"]) for r in pred] == [
        (d, k) for d in ("household", "warehouse", "building") for k in (1, 2)]
    assert [r["domain"] for r in syn] == ["household", "warehouse", "building"]
    for r in syn:
        assert r["n"] == 2
        for k in ("ff_theta", "expd_theta", "relaxed_theta", "oracle_theta"):
            assert 0.0 <= r[k] <= 1.0, k
        # the all-optimal oracle is at least the best random optimal plan, and no plan is
        # cheaper than an optimal one
        assert r["oracle_all_theta"] >= r["oracle_theta"] - 1e-9
        assert min(r["ff_cost"], r["expd_cost"]) >= r["optimal_cost"] - 1e-9
    assert syn[2]["rollout_share"] == 1.0  # the building's costs: rollouts priced in them
    for r in syn:  # the 1.25x rung and top-k + EXPD-SELECT from K*, the exact tables
        assert r["n_kstar"] == 2 and r["kstar_timeouts"] == 0
        assert 0 < r["kstar_plans"] <= 50 and 0 <= r["kstar_capped"] <= 2
        assert 1.0 <= r["oracle_q125_cost_ratio"] <= 1.25 and 1.0 <= r["topk_cost_ratio"] <= 1.25
        assert r["expd_cost_ratio"] >= 1.0 - 1e-9
        assert r["oracle_q125_theta_lb"] >= r["topk_theta"] - 1e-9
        assert 0.0 <= r["p_topk_theta"] <= 1.0 or r["p_topk_theta"] is None
        assert r["exact_share"] == r["group_exact_share"] == 1.0
        assert 0 < r["exact_states_max"] <= r["exact_limit"]
    for name in ("e7.png", "e7.csv", "e7_prediction.csv", "e7_problems.csv",
                 "models/household.crfmodel", "models/building.crfmodel"):
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    assert "## E7" in report and "![E7](e7.png)" in report and "## E1" not in report
    assert "### Oracle ladder and top-k + EXPD-SELECT (K*)" in report
    assert report.count("exact tables existed on every problem") == 3


def test_bad_flags_are_one_line_errors(tmp_path, capsys):
    assert main(["reproduce", "--only", "E99", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and "E99" in err and err.count("\n") == 1
    assert main(["reproduce", "--jobs", "0", "--out", str(tmp_path)]) == 2
    assert main(["reproduce", "--sizes", '{"bogus": 1}', "--out", str(tmp_path)]) == 2
    assert not (tmp_path / "results.json").exists()


def test_jobs_default_to_the_cores_this_process_may_use():
    """``--jobs`` defaults to ``os.sched_getaffinity``'s cores (the settings record it)."""
    import os

    from explicable.commands.reproduce import default_jobs

    assert default_jobs() == len(os.sched_getaffinity(0))


def test_quick_e1_measures_the_shared_rover_model(tmp_path):
    """With ``e1_shared_model`` (the quick run) E1 trains no model of its own: its rows are
    the saved rover model's numbers on E1's test plans (recomputed here from the file),
    and the report says which model it measured; the full run keeps its own training."""
    from explicable.crf.estimator import LabelModel
    from explicable.experiments import e1
    from explicable.experiments.runner import FULL, QUICK, Settings, task_seed

    assert e1.shares_model(Settings(sizes=QUICK)) and not e1.shares_model(Settings(sizes=FULL))
    out = tmp_path / "o"
    sizes = '{"preset": "tiny", "e1_shared_model": true}'
    assert main(["reproduce", "--sizes", sizes, "--only", "E1", "--out", str(out), "--quiet",
                 "--jobs", "1"]) == 0
    res = json.loads((out / "results.json").read_text())
    model = LabelModel.load(out / "models" / "rover.crfmodel")
    base = task_seed(0, "E1", 0)
    for row in res["E1"]:
        tests = e1._rover_generate(4, max_hidden=row["k"], min_hidden=1,
                                   seed=base + 1000 + row["k"])
        want = e1.evaluate(model, tests)
        assert row["label_accuracy"] == want["label_accuracy"]
        assert row["theta_ratio_mean"] == want["theta_ratio_mean"]
    assert "E2-E5's rover model" in (out / "report.md").read_text()
