"""The simulated observers (datasets/observers): hand-computed labels on a small rover
scenario for each rule, the spec observer equal to the spec's human, the model-based
domains' observers, the export format and determinism by seed."""

from __future__ import annotations

import random
from collections import Counter

import pytest

from explicable.cli import main
from explicable.datasets import errands as e7
from explicable.datasets import observers as O
from explicable.datasets import rover
from explicable.datasets.observers.rover import RoverObserver
from explicable.domains.rover.scenario import Scenario
from explicable.domains.rover.state import initial_state
from explicable.errors import InputError
from explicable.labels.records import read_dataset, write_dataset

# 3x2 grid: l0 l1 l2 / l3 l4 l5; rover at l0, resource l4, storage l5, observation l2.
# P(s0) = 7 (collect, store, observe); from l0 the observation (l2) and the resource (l4)
# are both 2 grid steps away, the resource only sqrt(2) in a straight line.
SC = Scenario((3, 2), (0, 0), ((1, 1),), ((2, 1),), ((2, 0),))


def nav(a: int, b: int) -> str:
    return f"(navigate l{a} l{b})"


def keys(spec: str, plan: list[str], seed: int = 0) -> list[str]:
    obs = RoverObserver(SC, O.parse(spec).for_domain("rover"))
    labels = obs.label(plan, random.Random(seed))
    if obs.spec.patience:
        labels = O.forgive(labels, obs.spec.patience)
    return [lp.key() for lp in labels]


def test_spec_observer_on_the_small_scenario():
    # a1: both targets approached at distance 2 (a tie between tasks); a2: P stays 6
    assert keys("spec", [nav(0, 1), nav(1, 2)]) == ["START/-", "-/-", "-/-"]


def test_straight_line_observer_sees_the_resource_nearer():
    assert keys("line", [nav(0, 1), nav(1, 2)]) == ["START/COLLECT", "COLLECT/STORE", "-/-"]


def test_greedy_judge_counts_the_nearest_first_tour():
    obs = RoverObserver(SC, O.parse("greedy"))
    s0 = initial_state(SC)
    # nearest first from l0, ties to the lower cell: observe l2 (2+1), collect l4 (2+1),
    # store l5 (1+1) = 8, against the optimal 7
    assert obs.greedy_cost(s0) == 8 and obs.solver.public_cost(s0) == 7
    # l1 -> l2 keeps P at 6 but shortens the greedy tour 7 -> 6: explained as OBSERVE
    assert keys("greedy", [nav(0, 1), nav(1, 2)]) == ["START/-", "-/-", "OBSERVE/COLLECT"]


def test_priority_observer_expects_the_first_task_of_its_order():
    assert keys("priority", [nav(0, 1), nav(1, 2)]) == ["START/OBSERVE", "OBSERVE/COLLECT",
                                                       "-/-"]
    # with COLLECT first, the move towards l4 is COLLECT, then STORE is expected
    assert keys("priority:order=COLLECT>STORE>OBSERVE", [nav(0, 3)]) == [
        "START/COLLECT", "COLLECT/STORE"]


def test_forgiving_observer_keeps_the_label_of_one_hesitation():
    plan = [nav(0, 3), nav(3, 0), nav(0, 3), nav(3, 0), nav(0, 1), nav(1, 2)]
    spec = keys("spec", plan)
    assert spec == ["START/-", "COLLECT/STORE", "-/-", "COLLECT/STORE", "-/-", "-/-", "-/-"]
    assert keys("forgiving", plan) == ["START/-", "COLLECT/STORE", "COLLECT/STORE",
                                       "COLLECT/STORE", "COLLECT/STORE", "-/-", "-/-"]
    assert keys("forgiving:patience=2", plan)[5] == "COLLECT/STORE"


def test_coarse_observer_merges_collect_and_store():
    # after the resource, the storage (DELIVER, 1 step) is nearer than l2 (2 steps)
    assert keys("coarse", [nav(0, 3)]) == ["START/-", "DELIVER/DELIVER"]


def test_boltzmann_observer_draws_ties_evenly_and_is_seeded():
    firsts = Counter(keys("boltzmann", [nav(0, 3)], seed)[0] for seed in range(400))
    assert set(firsts) == {"START/COLLECT", "START/OBSERVE"}
    assert abs(firsts["START/COLLECT"] / 400 - 0.5) < 0.1
    # after the resource the storage is 1 step away, the observation 2: the next label
    # is STORE with p = 1/(1+e^-1) = 0.73 at temperature 1
    a1 = Counter(keys("boltzmann", [nav(0, 3)], seed)[1] for seed in range(400))
    assert abs(a1["COLLECT/STORE"] / 400 - 1 / (1 + 2.718281828 ** -1)) < 0.08
    assert keys("boltzmann", [nav(0, 3)], 7) == keys("boltzmann", [nav(0, 3)], 7)


def test_parse_and_describe_round_trip_and_errors():
    for text in ("spec", "line", "greedy", "priority:order=STORE>COLLECT>OBSERVE",
                 "forgiving:patience=2", "boltzmann:temperature=0.5",
                 "coarse:merge=DELIVER=COLLECT+STORE", "population:size=5,kinds=line+greedy"):
        assert O.parse(O.parse(text).describe()) == O.parse(text)
    for bad in ("nobody", "boltzmann:temperature=-1", "forgiving:patience=x", "spec:foo=1",
                "spec:judge"):
        with pytest.raises(InputError):
            O.parse(bad)


@pytest.fixture(scope="module")
def rover_records():
    return rover.generate(12, seed=3)


def test_spec_observer_equals_the_spec_human(rover_records):
    out = O.relabel(rover_records, "spec")
    assert [r.labels for r in out] == [r.labels for r in rover_records]


def test_export_format_and_determinism(rover_records):
    out = O.relabel(rover_records, "population:size=6", 3, seed=5)
    assert len(out) == 3 * len(rover_records)
    first = out[:3]
    assert {r.extra["plan_id"] for r in first} == {rover_records[0].id}
    assert len({r.extra["annotator"] for r in first}) == 3
    for r in first:
        assert r.source == f"human:{r.extra['annotator']}"
        assert r.id == f"{rover_records[0].id}:human:{r.extra['annotator']}"
        assert O.parse(r.extra["observer"]).name != "population"
    again = O.relabel(rover_records, "population:size=6", 3, seed=5)
    assert [r.to_json() for r in again] == [r.to_json() for r in out]
    other = O.relabel(rover_records, "population:size=6", 3, seed=6)
    assert [r.to_json() for r in other] != [r.to_json() for r in out]
    # relabelling an export labels each plan once
    assert len(O.relabel(out, "spec", 2)) == 2 * len(rover_records)


def test_majority_of_three(rover_records):
    out = O.relabel(rover_records[:4], "boltzmann:temperature=2", 3, seed=1)
    maj = O.majority(out)
    assert len(maj) == 4
    for m in maj:
        group = [r for r in out if r.extra["plan_id"] == m.id]
        for i, lp in enumerate(m.labels):
            votes = Counter(r.labels[i].key() for r in group)
            assert votes[lp.key()] == max(votes.values())


def test_model_based_domains():
    recs = e7.generate("household", 3, seed=1)
    assert [r.labels for r in O.relabel(recs, "spec")] == [r.labels for r in recs]
    for r in O.relabel(recs, "priority:order=CLEAN>DELIVER"):
        # DELIVER is explained only once no CLEAN is left: after the last CLEAN label
        cleans = [i for i, lp in enumerate(r.labels) if "CLEAN" in lp.current]
        delivers = [i for i, lp in enumerate(r.labels) if "DELIVER" in lp.current]
        if cleans and delivers:
            assert min(delivers) > max(cleans)
    coarse = O.relabel(recs, "coarse")
    assert all(r.tasks == ["WORK"] for r in coarse)
    assert all(lp.current <= {"WORK"} for r in coarse for lp in r.labels[1:])
    with pytest.raises(InputError):
        O.relabel(recs, "line")
    with pytest.raises(InputError):
        O.relabel(recs, "priority:order=FOO>BAR")


def test_relabel_command(tmp_path, rover_records, capsys):
    data = tmp_path / "d.jsonl"
    write_dataset(data, rover_records)
    assert main(["relabel", str(data), "--observer", "boltzmann", "--annotators", "3",
                 "--seed", "2", "--out", str(data), "--quiet"]) == 0
    out = read_dataset(data)
    assert len(out) == 3 * len(rover_records)
    assert main(["relabel", str(data), "--observer", "nobody", "--out", str(data)]) == 2
    assert "error: unknown observer" in capsys.readouterr().err
