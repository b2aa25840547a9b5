"""The results schema checker against interfaces.md's example."""

from __future__ import annotations

import copy

from explicable.experiments.schema import E3_KEYS, check_results

#: the example of interfaces.md ("The results schema"), E4 spelled out like E3
EXAMPLE = {
    "settings": {"quick": True, "seed": 0, "jobs": 2},
    "E1": [{"k": 1, "n": 100, "n_skipped": 0, "theta_ratio_mean": 1.0, "theta_ratio_std": 0.0,
            "beta_ratio_mean": 1.0, "beta_ratio_std": 0.0, "label_accuracy": 1.0}],
    "E2": [{"k": 1, "n_goals": 50, "expd_theta": 0.9, "rand_theta": 0.8, "oracle_theta": 0.95,
            "p_theta": 0.001, "expd_beta": 0.8, "rand_beta": 0.7, "oracle_beta": 0.85,
            "p_beta": 0.01}],
    "E3": [{"trial": 1, "n": 40, "ff_theta": 0.8, "expd_theta": 0.95, "p_theta": 0.001,
            "ff_beta": 0.7, "expd_beta": 0.8, "p_beta": 0.01, "ff_steps": 22.0,
            "expd_steps": 24.0, "ff_time_s": 0.01, "expd_time_s": 0.05, "oracle_theta": 0.85,
            "oracle_beta": 0.8, "opt_theta": 0.83, "opt_beta": 0.75, "p_opt_theta": 0.001,
            "p_opt_beta": 0.02, "oracle_all_theta": 0.86, "oracle_all_beta_lb": 0.81,
            "oracle_all_plans": 24.5, "oracle_all_capped": 0, "oracle_q125_theta": 0.88,
            "oracle_q125_beta_lb": 0.83, "oracle_q125_cost_ratio": 1.04,
            "oracle_q125_plans": 2.1e6, "oracle_q125_capped": 40, "p_all_theta": 0.03,
            "p_q125_theta": 0.2, "kstar_all_theta": 0.86, "kstar_q125_theta": 0.875,
            "kstar_q125_plans": 200.0, "exact_states": 15000.0, "exact_time_s": 0.2,
            "expd_cost_ratio": 1.02, "topk_theta": 0.87,
            "topk_beta": 0.75, "p_topk_theta": 0.01, "p_topk_beta": 0.001, "topk_steps": 23.0,
            "topk_cost_ratio": 1.01, "topk_time_s": 0.9}],
    "E6": {"n_problems": 8, "opt_explicable_share": 0.78, "expd_explicable_share": 0.97,
           "opt_theta": 0.78, "expd_theta": 0.98, "p_theta": 0.001, "opt_cost": 5.0,
           "expd_cost": 6.0, "ff_explicable_share": 1.0, "ff_theta": 1.0, "p_ff_theta": 1.0,
           "ff_cost": 6.0},
}
EXAMPLE["E4"] = copy.deepcopy(EXAMPLE["E3"])


def _e7_example() -> dict:
    """The E7 example of interfaces.md, read from the repository's copy."""
    import json
    import re
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "interfaces.md").read_text(encoding="utf-8")
    block = re.search(r'```json\n\s*(\{"E7_prediction".*?\})\s*```', text, re.S)
    assert block, "interfaces.md has no E7 example"
    return json.loads(re.sub(r"\n\s*", " ", block.group(1)))


def test_the_interfaces_example_conforms():
    assert check_results(EXAMPLE) == []
    assert set(EXAMPLE["E3"][0]) == set(E3_KEYS)


def test_the_e7_example_conforms_and_deviations_are_reported():
    from explicable.experiments.schema import E7_SYNTHESIS_KEYS

    e7 = _e7_example()
    assert set(e7["E7"][0]) == set(E7_SYNTHESIS_KEYS)
    assert check_results({"settings": EXAMPLE["settings"], **e7}) == []
    bad = copy.deepcopy(e7)
    bad["E7"][0]["domain"] = 3
    del bad["E7_prediction"][0]["k"]
    errors = check_results({"settings": EXAMPLE["settings"], **bad})
    assert any("E7[0].domain" in e for e in errors)
    assert any("E7_prediction[0]" in e and "missing ['k']" in e for e in errors)


def test_absent_experiments_and_nulls_are_fine():
    obj = {"settings": EXAMPLE["settings"], "E6": dict(EXAMPLE["E6"], p_theta=None)}
    assert check_results(obj) == []


def test_deviations_are_reported():
    bad = copy.deepcopy(EXAMPLE)
    del bad["E1"][0]["label_accuracy"]
    bad["E2"][0]["extra"] = 1
    bad["E3"][0]["n"] = 4.0
    bad["E4"][0]["p_beta"] = 1.5
    bad["E6"]["opt_cost"] = "5"
    bad["E5"] = []
    bad["settings"]["sizes"] = {}
    errors = "\n".join(check_results(bad))
    for needle in ("E1[0]: keys differ", "missing ['label_accuracy']", "E2[0]: keys differ",
                   "extra ['extra']", "E3[0].n: expected an integer", "E4[0].p_beta",
                   "E6.opt_cost", "unknown top-level keys ['E5']", "settings: expected"):
        assert needle in errors, needle
    assert check_results([]) == ["results: expected an object"]
    assert check_results({"settings": EXAMPLE["settings"], "E3": {}}) == \
        ["E3: expected a list of rows"]


def test_report_renders_targets_and_empty_trials():
    from explicable.experiments.report import render
    from explicable.experiments.reproduce import selected

    res = copy.deepcopy(EXAMPLE)
    res["E3"].append({k: None for k in E3_KEYS} | {"trial": 2, "n": 0})
    res["E3"][0].update(expd_time_s=0.06)
    res["E4"][0].update(p_theta=0.0001, p_beta=0.0002, expd_time_s=0.04, expd_beta=0.79)
    sections = [s for exp, names in selected(("E1", "E2", "E3", "E4", "E5", "E6"))
                for s in exp.sections(res, {}, names)]
    text = render(res, {"plots": {"E2": "e2.png"}}, sections)
    for needle in ("## E1", "## E2", "## E3", "## E4", "## E5", "## E6", "![E2](e2.png)",
                   "| 2 | 0 | – |", "77.8 %", "97.0 %", "21.9 / 23.5"):
        assert needle in text, needle
    e4 = text.split("## E4")[1].split("## E5")[0]
    assert "β above FF with p < 0.001 in every trial: met" in e4
    assert "at most 5× FF's in every trial: met" in e4  # 0.04 <= 5 * 0.01
    # E4 (β only) is held to the oracle's β, E3 to its θ
    assert "FF-EXPD β at or above the oracle's on average (0.7900 vs 0.8000" in e4
    assert "**not met**" in e4.split("oracle's on average")[1].splitlines()[0]
    e3 = text.split("## E3")[1].split("## E4")[0]
    assert "θ above FF with p < 0.001 in every trial: **not met**" in e3  # p = 0.001
    assert "at most 5× FF's in every trial: **not met**" in e3  # 0.06 > 5 * 0.01
    assert "θ at or above the oracle's on average (0.9500 vs 0.8500 over the 40 kept " \
        "problems): met" in e3
    # the oracle ladder: E3 against its targets, E4 reported
    assert "FF-EXPD θ at or above the best of all optimal plans on average (0.9500 vs " \
        "0.8600): met" in e3
    assert "| 1 | 40 | 0.800 | 0.830 | 0.950 |" in e3  # θ: FF, OPT, FF-EXPD
    assert "best within 1.25× (lower bound)" in e4 and "θ's rungs are exact" in e3
    assert "best within 1.25× the optimal cost (0.9500 vs 0.8800) with mean cost at most " \
        "1.25× optimal (1.020): met" in e3
    assert "top-k + EXPD-SELECT vs FF-EXPD: θ 0.8700 vs 0.9500" in e3
    assert "plans (lower bound) on average (0.7900 vs 0.8100): reported" in e4
    e5 = text.split("## E5")[1].split("## E6")[0]
    assert "9.1 % longer" in e5 and "at most 10 % longer: met" in e5  # 24 / 22 - 1
