"""Rover scenarios, their generator, PDDL text, and the template-based tasks."""

from __future__ import annotations

import random
from collections import Counter

import pytest

from explicable.domains import domain_text
from explicable.domains.rover.scenario import (
    Scenario,
    agent_goal,
    cell_name,
    generate_scenario,
    problem_pddl,
    public_goal,
)
from explicable.domains.rover.state import initial_state, state_atoms
from explicable.domains.rover.template import scenario_task, template_task
from explicable.errors import InputError
from explicable.model.ground import ground_texts

EXAMPLE = Scenario((4, 4), (1, 1), ((0, 1),), ((0, 0),), ((3, 0),), ((2, 2),))


def test_cell_name_is_row_major():
    assert cell_name((0, 0), 4) == "l0"
    assert cell_name((3, 0), 4) == "l3"
    assert cell_name((1, 1), 4) == "l5"
    assert cell_name((2, 3), 3) == "l11"


def test_json_round_trip_matches_interfaces_example():
    obj = {"grid": [4, 4], "rover": [1, 1], "resources": [[0, 1]], "storages": [[0, 0]],
           "observations": [[3, 0]], "hidden": [[2, 2]]}
    sc = Scenario.from_json(obj)
    assert sc == EXAMPLE
    assert sc.to_json() == obj
    assert public_goal(sc) == ["(stored l0)", "(observed l3)"]
    assert agent_goal(sc) == ["(stored l0)", "(observed l3)", "(visited l10)"]


@pytest.mark.parametrize("obj, msg", [
    ({"grid": [4, 4]}, "missing key 'rover'"),
    ({"grid": [4, 4], "rover": [4, 0]}, "outside"),
    ({"grid": [4, 4], "rover": [1, 1], "resources": [[1, 1]], "storages": []}, "distinct"),
    ({"grid": [4, 4], "rover": [1, 1], "resources": [], "storages": [[0, 0]]}, "cannot fill"),
    ({"grid": [4, 4], "rover": "a"}, "expected [x, y]"),
    # its task ran out of memory after minutes (a hang for one dataset line)
    ({"grid": [100_000, 100_000], "rover": [0, 0]}, "grid 100000x100000 has more than 10000"),
])
def test_bad_scenarios_are_input_errors(obj, msg):
    with pytest.raises(InputError, match=msg.replace("[", r"\[").replace("]", r"\]")) as exc:
        Scenario.from_json(obj, "data.jsonl", 3)
    assert exc.value.where == "data.jsonl" and exc.value.line == 3


def test_generator_follows_the_paper_settings():
    rng = random.Random(5)
    counts = Counter()
    hidden = Counter()
    for _ in range(2000):
        sc = generate_scenario(rng, max_hidden=3)
        cells = [sc.rover, *sc.resources, *sc.storages, *sc.observations, *sc.hidden]
        assert len(set(cells)) == len(cells)
        assert all(0 <= x < 4 and 0 <= y < 4 for x, y in cells)
        assert 1 <= len(sc.storages) <= 3 and 1 <= len(sc.observations) <= 3
        assert max(1, len(sc.storages)) <= len(sc.resources) <= 3
        counts[len(sc.storages), len(sc.observations)] += 1
        hidden[len(sc.hidden)] += 1
    assert set(hidden) == {1, 2, 3}
    assert all(550 < hidden[k] < 780 for k in hidden)  # uniform in 1..3
    assert len(counts) == 9  # every (|ST|, |OB|) combination occurs


def test_generator_resource_count_distribution():
    # |RE| = max(U{1..3}, U{1..3}): P(1) = 1/9, P(2) = 3/9, P(3) = 5/9
    rng = random.Random(11)
    n = Counter(len(generate_scenario(rng).resources) for _ in range(3000))
    assert abs(n[1] / 3000 - 1 / 9) < 0.03
    assert abs(n[2] / 3000 - 3 / 9) < 0.04
    assert abs(n[3] / 3000 - 5 / 9) < 0.04


def test_generator_is_seeded_and_checks_room():
    a = [generate_scenario(random.Random(3), max_hidden=6, min_hidden=6) for _ in range(3)]
    assert a[0] == a[1] == a[2]
    assert len(a[0].hidden) == 6
    with pytest.raises(InputError, match="too few for up to 13"):
        generate_scenario(random.Random(0), max_hidden=3, min_hidden=1, grid=(3, 4))


def test_problem_text_is_deterministic_and_grounds():
    text = problem_pddl(EXAMPLE)
    assert text == problem_pddl(Scenario.from_json(EXAMPLE.to_json()))
    assert "(at l5)" in text and "(resource-at l4)" in text and "(storage-empty l0)" in text
    assert "(:goal (and (stored l0) (observed l3) (visited l10)))" in text
    assert "(visited l10)" not in problem_pddl(EXAMPLE, "public")
    task = ground_texts(domain_text("rover"), text)
    assert sorted(task.atoms(task.init)) == ["(at l5)", "(resource-at l4)", "(storage-empty l0)"]
    assert len(task.operators) > 0


def _compare(sc: Scenario, rng: random.Random, steps: int = 40) -> int:
    """Walk randomly in the scenario's own grounded task and in the template-based one;
    both must agree on applicable actions, successor atoms and goals. Returns steps made."""
    direct = ground_texts(domain_text("rover"), problem_pddl(sc))
    fast = scenario_task(sc)
    s_d, s_f = direct.init, fast.init
    assert sorted(direct.atoms(s_d)) == sorted(fast.atoms(s_f))
    for _ in range(steps):
        app_d = sorted(op.name for op in direct.applicable(s_d))
        app_f = sorted(op.name for op in fast.applicable(s_f))
        assert app_d == app_f
        # prefer the rarer actions so the walk loads, stores and observes
        rare = [a for a in app_d if not a.startswith("(navigate")]
        name = rng.choice(rare) if rare and rng.random() < 0.6 else rng.choice(app_d)
        s_d = direct.apply(s_d, direct.operator(name))
        s_f = fast.apply(s_f, fast.operator(name))
        assert sorted(direct.atoms(s_d)) == sorted(fast.atoms(s_f))
        assert direct.is_goal(s_d) == fast.is_goal(s_f)
    return steps


@pytest.mark.parametrize("seed", range(3))
def test_template_task_agrees_with_direct_grounding(seed):
    rng = random.Random(seed)
    for _ in range(8):
        sc = generate_scenario(rng, max_hidden=3, grid=rng.choice([(4, 4), (4, 5), (5, 3)]))
        _compare(sc, rng)


def test_template_handles_edge_scenarios():
    rng = random.Random(0)
    # one resource (the case where the translator would merge loaded/resource/stored),
    # many storages, no observation, no hidden cell
    for sc in [Scenario((4, 4), (0, 0), ((1, 0),), ((2, 0),), ((3, 3),), ()),
               Scenario((4, 4), (0, 0), ((1, 0), (1, 1), (1, 2)), ((2, 0), (2, 1), (2, 2)),
                        (), ()),
               Scenario((2, 2), (0, 0), ((1, 0),), ((0, 1),), ((1, 1),), ())]:
        _compare(sc, rng, 30)


@pytest.mark.slow
def test_template_task_agrees_with_direct_grounding_many():
    rng = random.Random(99)
    for _ in range(200):
        sc = generate_scenario(rng, max_hidden=rng.randint(0, 6), min_hidden=0)
        _compare(sc, rng, 60)


def test_native_state_atoms_match_the_task():
    rng = random.Random(4)
    for _ in range(20):
        sc = generate_scenario(rng)
        task = scenario_task(sc)
        assert sorted(state_atoms(sc, initial_state(sc))) == sorted(task.atoms(task.init))


def test_template_is_cached():
    assert template_task((4, 4)) is template_task((4, 4))
