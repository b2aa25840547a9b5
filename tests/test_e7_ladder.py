"""E7's oracle ladder and top-k + EXPD-SELECT from K* (real K* runs), and the report's
statement of whether the exact tables existed (with the path that declines them)."""

from __future__ import annotations

import random

import pytest

from explicable.datasets import errands as ds
from explicable.datasets.optimal import OptimalPlans, unit_distance_heuristic
from explicable.domains import errands
from explicable.experiments import e7
from explicable.experiments.common import ModelRef, measures
from explicable.experiments.e1 import train_model
from explicable.experiments.runner import TINY


@pytest.fixture(scope="module")
def models():
    return {d: ModelRef.from_model(train_model(ds.generate(d, 12, max_hidden=2, seed=3),
                                               e7.FEATURES, 0, cv=False))
            for d in errands.NAMES}


@pytest.mark.parametrize("domain", errands.NAMES)
def test_kstar_candidates_are_within_the_bound_and_the_ladder_is_ordered(domain, models):
    sizes = TINY
    scn = errands.generate(domain, random.Random(f"ladder-{domain}"), 2)
    res = e7.kstar_plans(scn.to_json(), sizes, f"t-{domain}")
    assert res is not None and res.plans
    # K*'s first plan is optimal: the same cost as the project's optimal-plan search
    task = ds.agent_task(scn)
    opt = OptimalPlans(task, node_limit=100_000, heuristic=unit_distance_heuristic(task))
    assert res.costs[0] == opt.cost
    assert list(res.costs) == sorted(res.costs)
    assert all(c <= 1.25 * res.costs[0] + 1e-9 for c in res.costs)
    assert len(res.plans) <= sizes.e7_kstar_max_plans
    assert res.cap_hit == (len(res.plans) >= sizes.e7_kstar_max_plans)
    row = e7.ladder_task((scn.to_json(), res, sizes, models[domain], "t"), 0)
    assert row["kstar_plans"] == len(res.plans) and row["kstar_optimal_cost"] == opt.cost
    for key in ("oracle_q125_theta_cost_ratio", "oracle_q125_beta_cost_ratio",
                "topk_cost_ratio", "topkb_cost_ratio"):
        assert 1.0 <= row[key] <= 1.25 + 1e-9, key
    assert row["topk_cost"] == pytest.approx(row["topk_cost_ratio"] * opt.cost)
    # the 1.25x rung is over a superset of the candidates and of the optimal plans found
    human = ds.labeller(scn)
    optimal = [p for p, c in zip(res.plans, res.costs, strict=True) if c == res.costs[0]]
    best_opt = max(measures(human.label(list(p)))[0] for p in optimal)
    assert row["oracle_q125_theta"] >= max(best_opt, row["topk_theta"]) - 1e-12
    assert row["oracle_q125_beta"] >= row["topkb_beta"] - 1e-12
    assert row["topk_time_s"] >= row["kstar_time_s"] > 0


def test_no_kstar_plans_is_a_row_without_a_ladder(models):
    row = e7.ladder_task(({}, None, TINY, models["household"], "t"), 0)
    assert row == {"kstar_plans": 0, "kstar_time_limit_hit": True, "kstar_cap_hit": False}


def test_exact_tables_above_the_limit_are_declined_and_the_report_says_so():
    scn = errands.generate("warehouse", random.Random(4), 3)
    task = ds.agent_task(scn)
    ok = e7.exact_info(task, list(scn.public))
    assert ok["exact_table"] and ok["group_tables"] and ok["exact_states"] > 1
    small = e7.exact_info(task, list(scn.public), max_states=1)
    assert small == {"exact_table": False, "exact_compressed": ok["exact_compressed"],
                     "exact_states": None, "group_tables": False, "group_states": None}
    syn = {"domain": "warehouse", "exact_share": 0.5, "group_exact_share": 0.25,
           "exact_states_max": 900, "exact_limit": 1000, "relaxed_theta": 0.6,
           "ff_theta": 0.5, "expd_theta": 0.62, "p_relaxed_theta": 0.01}
    pred = [{"domain": "warehouse", "k": 1, "relaxed_theta_ratio_mean": 0.98,
             "relaxed_theta_ratio_std": 0.05, "relaxed_beta_ratio_mean": 1.1,
             "relaxed_beta_ratio_std": 0.3, "relaxed_label_accuracy": 0.9}]
    (line,) = e7.exact_lines({"synthesis": [syn], "prediction": pred})
    assert "exact tables declined" in line and "50 %" in line and "25 %" in line
    assert "more than 1,000 states" in line and "θ ratio 0.980-0.980" in line
    assert "relaxed-plan completion: θ 0.600" in line
    every = dict(syn, exact_share=1.0, group_exact_share=1.0)
    (line,) = e7.exact_lines({"synthesis": [every], "prediction": []})
    assert "existed on every problem" in line and "900 states" in line
    assert "declined" not in line
