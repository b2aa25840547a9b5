"""Rover datasets: format, determinism, validity of every plan, labels."""

from __future__ import annotations

import pytest

from explicable.datasets.rover import generate, generate_record
from explicable.datasets.rover_human import label_plan
from explicable.domains import domain_text
from explicable.domains.rover.scenario import Scenario, problem_pddl, public_goal
from explicable.domains.rover.solver import optimal_cost
from explicable.errors import InputError
from explicable.labels.records import dumps_dataset, parse_record
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate


def _check(records, planner):
    for r in records:
        assert r.domain == "rover" and r.source == "simulated"
        assert r.tasks == ["COLLECT", "STORE", "OBSERVE"]
        sc = Scenario.from_json(r.scenario)
        assert r.problem == problem_pddl(sc, "agent", name=r.id)
        assert r.public_goal == public_goal(sc)
        task = ground_texts(domain_text("rover"), r.problem)
        v = validate(task, r.plan)
        assert v.valid, (r.id, v.failed_step, v.reason)
        assert r.labels == label_plan(sc, r.plan)
        if planner == "optimal":
            assert len(r.plan) == optimal_cost(sc, "agent")
        else:
            assert len(r.plan) >= optimal_cost(sc, "agent")
        # the line reads back as the same record
        assert parse_record(dumps_dataset([r])) == r


@pytest.mark.parametrize("planner", ["ff", "optimal"])
def test_generated_plans_validate_and_are_labelled(planner):
    _check(generate(25, seed=1, planner=planner), planner)


@pytest.mark.slow
def test_many_generated_plans_validate():
    _check(generate(300, max_hidden=6, seed=2), "ff")


def test_same_seed_same_bytes_and_records_are_independent():
    a = dumps_dataset(generate(12, seed=5))
    assert a == dumps_dataset(generate(12, seed=5))
    assert a != dumps_dataset(generate(12, seed=6))
    # record i depends only on (seed, i): parallel or partial generation agrees
    lines = a.splitlines()
    assert dumps_dataset([generate_record(7, seed=5)]).strip() == lines[7]
    assert [parse_record(x).id for x in lines] == [f"rover-{i:06d}" for i in range(12)]


def test_settings_reach_the_scenarios():
    recs = generate(30, max_hidden=5, min_hidden=4, grid=(5, 4), seed=0)
    assert {len(r.scenario["hidden"]) for r in recs} == {4, 5}
    assert all(r.scenario["grid"] == [5, 4] for r in recs)


def test_bad_settings():
    with pytest.raises(InputError, match="planner"):
        generate(1, planner="astar")
    with pytest.raises(InputError, match="min-hidden"):
        generate(1, max_hidden=1, min_hidden=2)
