"""The E7 domains (household, warehouse, building): generated problems checked against
Fast Downward, the optimal-plan sampler, the datasets' labels, the drawings."""

from __future__ import annotations

import json
import random

import pytest

from explicable.datasets import errands as ds
from explicable.datasets.optimal import OptimalPlans, TooLarge, unit_distance_heuristic
from explicable.domains import errands
from explicable.domains.errands import Scenario
from explicable.errors import InputError
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import pair
from explicable.labels.records import dumps_record, parse_record
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import fast_downward

DOMAINS = errands.NAMES


def _scenarios(domain: str, seeds=range(3), hidden=(1, 2, 3)):
    for seed in seeds:
        for k in hidden:
            yield seed, k, errands.generate(domain, random.Random(f"{domain}-{seed}"), k)


@pytest.mark.parametrize("domain", DOMAINS)
def test_generated_problems_are_solvable_and_the_optimal_costs_agree_with_fast_downward(
        domain):
    for _, k, sc in _scenarios(domain, seeds=range(2), hidden=(1, 3)):
        assert len(sc.hidden) == k and sc.public and not set(sc.public) & set(sc.hidden)
        text = errands.problem_pddl(sc)
        fd = fast_downward.solve(errands.domain_text(domain), text)
        assert fd.plan is not None and fd.cost is not None
        task = ds.agent_task(sc)
        assert validate(task, list(fd.plan)).valid
        # the uniform sampler of optimal plans finds the same cost, with h^max and with
        # the exact unit-cost table as its heuristic, and every sampled plan is optimal
        counts = set()
        # (h^max's search is slow on the larger problems: checked on the smaller ones)
        for h in ((None,) if k == 1 else ()) + (unit_distance_heuristic(task),):
            opt = OptimalPlans(task, heuristic=h)
            assert opt.cost == fd.cost
            counts.add(opt.count)
            rng = random.Random(0)
            for _ in range(3):
                plan = opt.sample(rng)
                assert validate(task, plan).valid
                assert task.plan_cost([task.operator(a) for a in plan]) == fd.cost
        assert len(counts) == 1  # both searches count the same optimal plans
        # the public goal alone is never harder than the agent's
        pub = fast_downward.solve(errands.domain_text(domain),
                                  errands.problem_pddl(sc, goal="public"))
        assert pub.cost is not None and pub.cost <= fd.cost


def test_building_human_view_is_the_unit_cost_domain():
    sc = errands.generate("building", random.Random(4), 2)
    text = errands.problem_pddl(sc)
    human = fast_downward.solve(errands.domain_text("building", human=True), text)
    agent = fast_downward.solve(errands.domain_text("building"), text)
    unit = OptimalPlans(ds.agent_task(sc), unit=True)
    assert human.cost == unit.cost == len(human.plan)
    assert agent.cost >= human.cost
    htask = ground_texts(errands.domain_text("building", human=True), text)
    assert {op.cost for op in htask.operators} == {1}
    assert 5 in {op.cost for op in ds.agent_task(sc).operators if op.schema == "climb"}


def test_optimal_plans_are_enumerated_and_sampled_uniformly():
    # household: robot in a, items to deliver; a 2x1 count check by hand
    sc = Scenario("household", {"room": ("a", "b"), "item": ("cup", "book")},
                  ("(robot-at a)", "(obj-at cup a)", "(obj-at book a)"),
                  ("(door a b)", "(door b a)"), ("(obj-at cup b)",), ("(obj-at book b)",),
                  {"a": (0, 0), "b": (1, 0)})
    opt = OptimalPlans(ds.agent_task(sc))
    # pick both (2 orders), move, place both (2 orders): 4 optimal plans of cost 5
    assert opt.cost == 5 and opt.count == 4
    plans = opt.plans(10)
    assert len(plans) == 4 and len({tuple(p) for p in plans}) == 4
    assert opt.plans(3) is None
    rng = random.Random(1)
    seen = {}
    for _ in range(400):
        p = tuple(opt.sample(rng))
        seen[p] = seen.get(p, 0) + 1
    assert set(seen) == {tuple(p) for p in plans}
    assert min(seen.values()) > 60  # about 100 each


def test_the_labels_follow_the_public_goal_and_its_tasks():
    sc = Scenario("household", {"room": ("a", "b", "c"), "item": ("cup",)},
                  ("(robot-at a)", "(obj-at cup b)", "(dirty a)", "(dirty c)"),
                  ("(door a b)", "(door b a)", "(door b c)", "(door c b)"),
                  ("(obj-at cup c)", "(clean c)"), ("(clean a)",),
                  {"a": (0, 0), "b": (1, 0), "c": (2, 0)})
    plan = ["(wipe a)", "(move a b)", "(pick cup b)", "(move b c)", "(place cup c)",
            "(wipe c)"]
    labels = ds.labeller(sc).label(plan)
    # by hand: d_DELIVER, d_CLEAN = 4, 3 at the start; the hidden wipe changes neither;
    # moving to b lowers both (3, 2: wiping c is nearer); picking the cup lowers the
    # delivery's (2, 2: a tie); moving to c both (1, 1: a tie); placing the cup leaves the
    # wiping
    assert labels[0] == pair("START", "CLEAN")
    assert labels[1] == pair()
    assert labels[2] == pair(("DELIVER", "CLEAN"), "CLEAN")
    assert labels[3] == pair("DELIVER", ())
    assert labels[4] == pair(("DELIVER", "CLEAN"), ())
    assert labels[5] == pair("DELIVER", "CLEAN")
    assert labels[6] == pair("CLEAN", ())
    assert theta(labels) == pytest.approx(5 / 6)
    assert 0 < beta(labels) < 1


@pytest.mark.parametrize("domain", DOMAINS)
def test_datasets_are_seeded_valid_and_round_trip(domain):
    a = ds.generate(domain, 4, max_hidden=3, seed=2)
    b = ds.generate(domain, 4, max_hidden=3, seed=2)
    assert [dumps_record(r) for r in a] == [dumps_record(r) for r in b]
    assert [r.plan for r in ds.generate(domain, 4, max_hidden=3, seed=3)] != [r.plan for r in a]
    mod = errands.domain_module(domain)
    for r in a:
        sc = Scenario.from_json(r.scenario)
        assert validate(ds.agent_task(sc), r.plan).valid
        assert len(r.labels) == len(r.plan) + 1
        assert r.tasks == list(mod.TASKS)
        assert set(r.extra["task_goals"]) == set(mod.TASKS)
        assert {t for lp in r.labels for t in lp.current} <= {"START", *mod.TASKS}
        back = parse_record(dumps_record(r))
        assert back.labels == r.labels and back.extra == r.extra


def test_scenarios_reject_bad_input():
    sc = errands.generate("warehouse", random.Random(0), 2)
    obj = json.loads(json.dumps(sc.to_json()))
    assert Scenario.from_json(obj) == sc
    for bad in ({**obj, "domain": "kitchen"}, {**obj, "init": "x"}, {**obj, "layout": {"a": 1}},
                {**obj, "hidden": list(obj["public"])}, [1]):
        with pytest.raises(InputError):
            Scenario.from_json(bad, "data.jsonl", 3)
    for domain in DOMAINS:
        with pytest.raises(InputError):
            errands.generate(domain, random.Random(0), 99)


@pytest.mark.parametrize("domain", DOMAINS)
def test_drawings(domain, tmp_path):
    from explicable.cli import main
    from explicable.labels.records import write_dataset

    data = tmp_path / "d.jsonl"
    write_dataset(data, ds.generate(domain, 1, max_hidden=2, seed=1))
    for ext in ("png", "svg"):
        out = tmp_path / f"plan.{ext}"
        assert main(["render", str(data), "--out", str(out)]) == 0
        assert out.stat().st_size > 1000
    assert (tmp_path / "plan.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_generate_and_relabel_with_label_model(tmp_path, capsys):
    from explicable.cli import main
    from explicable.labels.records import read_dataset

    data, again = tmp_path / "w.jsonl", tmp_path / "w2.jsonl"
    assert main(["generate", "warehouse", "--count", "3", "--seed", "2", "--quiet",
                 "--out", str(data)]) == 0
    human = errands.domain_file("warehouse", human=True)
    # the records' task_goals give label model the same tasks, so the same labels
    assert main(["label", "model", str(data), "--human-domain", str(human),
                 "--out", str(again)]) == 0
    a, b = read_dataset(data), read_dataset(again)
    assert len(a) == 3 and [r.labels for r in a] == [r.labels for r in b]
    capsys.readouterr()
    assert main(["generate", "household", "--count", "1", "--max-hidden", "9",
                 "--out", str(tmp_path / "x.jsonl")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and err.count("\n") == 1


@pytest.mark.slow
@pytest.mark.parametrize("domain", DOMAINS)
def test_more_generated_problems_against_fast_downward(domain):
    checked = total = 0
    for _, _, sc in _scenarios(domain, seeds=range(10, 14), hidden=(1, 2, 3, 4)):
        text = errands.problem_pddl(sc)
        fd = fast_downward.solve(errands.domain_text(domain), text)
        assert fd.cost is not None
        task = ds.agent_task(sc)
        total += 1
        try:
            opt = OptimalPlans(task, heuristic=unit_distance_heuristic(task))
        except TooLarge:  # E7 then has no oracle for the problem (and says so)
            continue
        checked += 1
        assert opt.cost == fd.cost
        plan = opt.sample(random.Random(0))
        assert task.plan_cost([task.operator(a) for a in plan]) == fd.cost
    assert checked >= 0.75 * total


def test_render_errors_name_the_dataset_line_or_the_picture(tmp_path, capsys):
    """A record the drawing cannot use is an error at its line of the dataset (it named
    the record id as if it were a file); a folder as the picture is one error line (it was
    a traceback: the E7 drawings wrote the file directly)."""
    from explicable.cli import main
    from explicable.labels.records import write_dataset

    recs = ds.generate("household", 2, max_hidden=2, seed=1)
    recs[1].scenario = {**recs[1].scenario, "objects": "x"}
    data = tmp_path / "d.jsonl"
    write_dataset(data, recs)
    capsys.readouterr()
    assert main(["render", str(data), "--index", "1", "--out", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {data}:2: record {recs[1].id!r}: ")
    folder = tmp_path / "pic.png"
    folder.mkdir()
    assert main(["render", str(data), "--out", str(folder)]) == 2
    assert capsys.readouterr().err == f"error: {folder}: cannot write: it is a directory\n"
    assert list(folder.iterdir()) == [] and not (tmp_path / "p.png").exists()
