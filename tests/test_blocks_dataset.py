"""The blocks-world data sets (spec 3.3): conditions, validity, labels, determinism."""

from __future__ import annotations

import os
import random
import subprocess
import sys
from collections import Counter, defaultdict

import pytest

from explicable.datasets import blocks as dataset
from explicable.datasets import blocks_plans as plans
from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains.blocks import template
from explicable.domains.blocks.scenario import (
    TASK,
    Scenario,
    domain_text,
    human_domain_text,
    problem_pddl,
    public_goal,
    rename_text,
)
from explicable.labels.measures import theta
from explicable.labels.records import dumps_record, parse_record
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import astar, fast_downward


@pytest.fixture(scope="module")
def train():
    return dataset.generate("train", seed=0)


@pytest.fixture(scope="module")
def test_set():
    return dataset.generate("test", seed=0)


def groups(records):
    out = defaultdict(list)
    for r in records:
        out[r.extra["group"]].append(r)
    return out


def test_train_size_and_conditions(train):
    assert len(train) == dataset.TRAIN_SIZE == 15_000
    assert len({r.id for r in train}) == len(train)
    by_group = groups(train)
    assert len(by_group) == 23
    conflicts = 0
    for recs in by_group.values():
        sc = Scenario.from_json(recs[0].scenario)
        assert sc.height == 3 and 3 <= len(sc.blocks) <= 6
        assert sc.max_stack() < 3
        kinds = Counter(r.extra["kind"] for r in recs)
        assert kinds["cost-optimal"] >= 1 and kinds["detour"] >= 1
        assert len({tuple(r.plan) for r in recs}) >= 3  # several plans (and renamings)
        co = [r for r in recs if r.extra["kind"] == "cost-optimal"]
        best_theta = max(theta(r.labels) for r in recs)
        if min(theta(r.labels) for r in co) < 1:
            conflicts += 1
            assert best_theta == 1.0  # the unit-optimal plan is more explicable
    assert conflicts >= 4


def test_train_problems_are_distinct_and_conflicts_exact():
    probs = dataset.train_problems(0)
    assert len({p.scenario.canonical() for p in probs}) == 23
    flags = [dataset.is_conflict(p.scenario) for p in probs]
    assert sum(flags) == dataset.TRAIN_CONFLICTS == 4
    # the spec's example (two light blocks stacked, a heavy one alone) is among them
    example = Scenario((("l2", "l1"), ("h",)), frozenset({"h"}), 3).canonical()
    assert example in {p.scenario.canonical() for p in probs}


def test_test_set_conditions(test_set):
    by_group = groups(test_set)
    assert len(by_group) == 8
    heights = []
    train_shapes = {p.scenario.canonical() for p in dataset.train_problems(0)}
    for recs in by_group.values():
        sc = Scenario.from_json(recs[0].scenario)
        heights.append(sc.height)
        assert 3 <= sc.height <= 5 and len(sc.blocks) <= 6
        assert sc.canonical() not in train_shapes
        kinds = {r.extra["kind"]: r for r in recs}
        assert set(kinds) == {"cost-optimal", "unit-optimal"}
        co, ex = kinds["cost-optimal"], kinds["unit-optimal"]
        assert any(not lp.current for lp in co.labels[1:])  # an inexplicable action
        assert theta(ex.labels) == 1.0
        assert co.extra["cost"] < ex.extra["cost"]
        # every cost-optimal plan is inexplicable somewhere, not just this one
        assert plans.analyse(template.agent_task(sc)).conflict
    assert set(heights) == {4, 5}


def _flat(scenario: dict) -> list[str]:
    return [b for stack in scenario["stacks"] for b in stack]


def test_every_plan_validates_with_its_cost(train, test_set):
    """All 15,000 + 16 records: each copy's problem is its group's problem renamed (a string
    check), and the plan, renamed back, validates there with the recorded cost. A sample
    of renamed problems is also grounded and validated directly."""
    tasks, checked = {}, {}
    first = {}
    for r in [*train, *test_set]:
        base = first.setdefault(r.extra["group"], r)
        mapping = dict(zip(_flat(base.scenario), _flat(r.scenario), strict=True))
        assert rename_text(base.problem, mapping) == r.problem, r.id
        back = {v: k for k, v in mapping.items()}
        plan = tuple(rename_text(a, back) for a in r.plan)
        key = (base.problem, plan)
        if key not in checked:
            task = tasks.get(base.problem) or ground_texts(domain_text(), base.problem)
            tasks[base.problem] = task
            result = validate(task, plan)
            assert result.valid, (r.id, result.reason)
            checked[key] = result.cost
        assert checked[key] == r.extra["cost"], r.id
        assert len(r.labels) == len(r.plan) + 1
        assert r.domain == "blocks" and r.tasks == [TASK] and r.source == "simulated"
        assert r.public_goal == ["(tower-built)"]
    for r in random.Random(2).sample(train, 25):
        result = validate(ground_texts(domain_text(), r.problem), r.plan)
        assert result.valid and result.cost == r.extra["cost"], r.id


def test_cost_optimal_plans_are_optimal(train, test_set):
    for recs in groups([*train, *test_set]).values():
        r = recs[0]
        task = ground_texts(domain_text(), r.problem)
        best = astar.solve(task).cost
        for rec in recs:
            cost = validate(task, rec.plan).cost if rec.problem == r.problem else None
            if cost is not None:
                assert cost >= best
            if rec.extra["kind"] == "cost-optimal":
                assert rec.extra["cost"] == best
            if rec.extra["kind"] == "unit-optimal":
                assert len(rec.plan) == astar.solve(task, unit=True).cost


def test_optimal_costs_agree_with_fast_downward_on_some_problems():
    for p in [dataset.train_problems(0)[0], *dataset.test_problems(0)[:2]]:
        fd = fast_downward.solve(domain_text(), p.problem)
        assert fd.cost == astar.solve(template.agent_task(p.scenario)).cost
        human = fast_downward.solve(human_domain_text(), p.problem)
        assert human.cost == astar.solve(template.agent_task(p.scenario), unit=True).cost


@pytest.mark.slow
def test_optimal_costs_agree_with_fast_downward_on_all_problems():
    for p in dataset.train_problems(0) + dataset.test_problems(0):
        task = ground_texts(domain_text(), p.problem)
        fd = fast_downward.solve(domain_text(), p.problem)
        assert fd.solvable and fd.cost == astar.solve(task).cost, p.group
        assert validate(task, fd.plan).cost == fd.cost
        human = fast_downward.solve(human_domain_text(), p.problem)
        assert human.cost == astar.solve(task, unit=True).cost, p.group


def test_labels_are_those_of_the_simulated_human(train):
    rng = random.Random(5)
    for r in rng.sample(train, 40):
        lab = ModelBasedLabeller(human_domain_text(), r.problem, TASK)
        assert lab.label(r.plan) == r.labels, r.id


def test_labels_do_not_change_under_renaming(train):
    by_group = groups(train)
    for recs in list(by_group.values())[:8]:
        renamed = [r for r in recs if r.scenario != recs[0].scenario][:3]
        assert renamed
        for r in renamed:
            # the renamed problem is the renamed scenario's problem, and relabelling agrees
            sc = Scenario.from_json(r.scenario)
            t1 = ground_texts(domain_text(), r.problem)
            t2 = ground_texts(domain_text(), problem_pddl(sc))
            assert sorted(t1.atoms(t1.init)) == sorted(t2.atoms(t2.init))
            assert ModelBasedLabeller(human_domain_text(), r.problem, TASK).label(r.plan) \
                == r.labels


def test_renamings_are_distinct_and_injective():
    blocks = ["b1", "b2", "b3"]
    maps = dataset.renamings(blocks, 500, random.Random(1))
    assert len(maps) == 8 * 7 * 6  # all of them, capped
    assert maps[0] == {b: b for b in blocks}
    assert len({tuple(m.values()) for m in maps}) == len(maps)
    assert all(len(set(m.values())) == 3 for m in maps)


def test_records_round_trip(test_set):
    for r in test_set:
        line = dumps_record(r)
        back = parse_record(line)
        assert dumps_record(back) == line
        assert Scenario.from_json(back.scenario).to_json() == r.scenario
        assert public_goal(Scenario.from_json(back.scenario)) == back.public_goal


def test_same_seed_same_bytes_other_seed_other_problems(test_set):
    again = dataset.generate("test", seed=0)
    assert [dumps_record(r) for r in again] == [dumps_record(r) for r in test_set]
    one = [p.problem for p in dataset.train_problems(1)]
    assert one == [p.problem for p in dataset.train_problems(1)]
    assert one != [p.problem for p in dataset.train_problems(0)]


@pytest.mark.slow
def test_same_bytes_across_processes_and_hash_seeds(tmp_path):
    code = ("import sys; from explicable.datasets import blocks as dataset; "
            "from explicable.labels.records import write_dataset; "
            "write_dataset(sys.argv[1], dataset.generate('test', seed=3))")
    outs = []
    for hash_seed in ("1", "2"):
        out = tmp_path / f"test-{hash_seed}.jsonl"
        subprocess.run([sys.executable, "-c", code, str(out)], check=True,
                       env={**os.environ, "PYTHONHASHSEED": hash_seed})
        outs.append(out.read_bytes())
    assert outs[0] == outs[1] and outs[0].count(b"\n") == 16


@pytest.mark.slow
def test_train_same_seed_same_bytes(train):
    again = dataset.generate("train", seed=0)
    assert "".join(dumps_record(r) for r in again) == "".join(dumps_record(r) for r in train)


def test_unknown_split_is_an_input_error():
    from explicable.errors import InputError

    with pytest.raises(InputError):
        dataset.generate("dev")


def test_height_three_has_exactly_four_conflict_shapes():
    """The docstring's claim: with heavy_cost 5 and 3..6 blocks, the height-3 conflicts
    are two light blocks stacked with 1..4 heavy blocks alone."""
    rng = random.Random(0)
    found = [s for s in dataset.shapes(3, 3)
             if dataset.is_conflict(dataset.scenario_of_shape(s, 3, rng))]
    assert found == [((False, False), *[(True,)] * k) for k in range(1, 5)]


def test_is_conflict_shortcuts_agree_with_the_full_analysis():
    rng = random.Random(4)
    for shape in rng.sample(dataset.shapes(4, 4), 40):
        sc = dataset.scenario_of_shape(shape, 4, rng)
        assert dataset.is_conflict(sc) == plans.analyse(template.agent_task(sc)).conflict


def test_ff_plans_every_problem():
    from explicable.search import ff

    for p in dataset.train_problems(0) + dataset.test_problems(0):
        task = template.agent_task(p.scenario)
        result = ff.solve(task)
        assert result.plan is not None and validate(task, result.plan).valid, p.group
