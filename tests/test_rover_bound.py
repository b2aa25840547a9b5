"""The exact 1.25x rung of the rover (explicable.datasets.rover_bound): checked against
K*'s complete lists of plans, a hand-counted grid and the simulated human's labels."""

from __future__ import annotations

import random

import pytest

from explicable.datasets.rover_bound import best_within
from explicable.datasets.rover_human import label_plan
from explicable.domains import BUILTIN
from explicable.domains.rover.scenario import Scenario, generate_scenario, problem_pddl
from explicable.labels.measures import theta
from explicable.search.kstar import top_plans


def small_scenarios(seed: int, count: int, max_plans: int) -> list[Scenario]:
    """Random E3-like scenarios whose plans within 1.25x K* can list in full."""
    rng = random.Random(seed)
    out: list[Scenario] = []
    while len(out) < count:
        scn = generate_scenario(rng, max_hidden=2, min_hidden=1)
        if best_within(scn, 1.25, observe_anywhere=False).plans <= max_plans:
            out.append(scn)
    return out


@pytest.mark.parametrize("scn", small_scenarios(5, 3, 800))
def test_the_search_finds_the_best_of_k_stars_complete_list_and_counts_its_plans(scn):
    res = top_plans(BUILTIN["rover"].read_text(), problem_pddl(scn), quality=1.25,
                    max_plans=5000, time_limit=60)
    assert res.complete and not res.cap_hit
    truths = [theta(label_plan(scn, p)) for p in res.plans]
    got = best_within(scn, 1.25, observe_anywhere=False)
    # the same set of plans: K* (Fast Downward's translation) has no observe of a cell
    # that no goal names
    assert got.plans == len(res.plans)
    assert got.theta == pytest.approx(max(truths))
    assert got.optimal_cost == res.costs[0] and got.bound == int(1.25 * res.costs[0])
    n_opt = sum(1 for c in res.costs if c == res.costs[0])
    assert got.optimal_plans == n_opt
    assert got.optimal_theta == pytest.approx(max(truths[:n_opt]))
    # every plan of the domain: more plans (observe anywhere), the same best θ
    every = best_within(scn, 1.25)
    assert every.plans > got.plans and every.theta == pytest.approx(got.theta)
    assert every.optimal_plans == got.optimal_plans


def test_the_plan_it_returns_has_the_theta_it_reports_and_lies_within_the_bound():
    rng = random.Random(3)
    for _ in range(3):
        scn = generate_scenario(rng, max_hidden=3, min_hidden=1)
        got = best_within(scn, 1.25)
        assert got.optimal_cost <= got.cost <= got.bound
        assert theta(label_plan(scn, list(got.plan))) == pytest.approx(got.theta)
        assert got.theta >= got.optimal_theta


def test_a_hand_counted_corridor():
    # a 3x1 corridor: the rover at x=0 observes x=2. Optimal: navigate, navigate,
    # observe (cost 3); bound floor(1.25 * 3) = 3, so only optimal plans, and there is
    # one. With quality 2 (bound 6) the plans of 4..6 actions add detours and observes.
    scn = Scenario(grid=(3, 1), rover=(0, 0), resources=(), storages=(),
                   observations=((2, 0),))
    one = best_within(scn, 1.25)
    assert one.optimal_cost == 3 and one.bound == 3 and one.plans == 1
    assert one.plan == ("(navigate l0 l1)", "(navigate l1 l2)", "(observe l2)")
    assert one.theta == 1.0 and one.optimal_theta == 1.0
    # plans of 4 actions: one extra observe, at l0 or l1 before reaching l2 or at l2
    # before its observe, and not after the goal's observe (then it is the last action:
    # "observe l2" twice, also a plan). Inserting one observe into the 3 slots before or
    # after each action: positions 0, 1, 2, 3 -> 4 plans; no 4-step detour exists
    # (a detour costs 2 navigations).
    four = best_within(scn, 4 / 3)
    assert four.bound == 4 and four.plans == 1 + 4
    assert four.theta == 1.0 and four.cost == 3


def test_quality_below_one_is_refused():
    scn = Scenario(grid=(2, 1), rover=(0, 0), resources=(), storages=(),
                   observations=((1, 0),))
    with pytest.raises(ValueError):
        best_within(scn, 0.5)
