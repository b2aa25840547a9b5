"""The rover's simulated human (spec 3.2) on hand-made cases and over many generated plans."""

from __future__ import annotations

import random
from collections import deque

import pytest

from explicable.datasets.rover import generate_record
from explicable.datasets.rover_human import Labeller, label_plan, open_targets
from explicable.domains.rover.scenario import Scenario, generate_scenario
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import RoverState, apply_action, board, initial_state
from explicable.errors import InputError
from explicable.labels.measures import beta, theta
from explicable.labels.pairs import LabelPair


def keys(sc: Scenario, plan: list[str]) -> list[str]:
    return [p.key() for p in label_plan(sc, plan)]


def nav(a: int, b: int) -> str:
    return f"(navigate l{a} l{b})"


def test_paper_figure_example():
    # the paper's 3x3 figure: rover at l5, resources at l2 and l4, storage at l3,
    # observations at l0 and l6 (the second eye placed where the spec's labels hold)
    sc = Scenario((3, 3), (2, 1), ((2, 0), (1, 1)), ((0, 1),), ((0, 0), (0, 2)), ())
    labels = label_plan(sc, [nav(5, 4), "(load l4)", nav(4, 1), nav(1, 4)])
    assert [p.key() for p in labels] == ["START/COLLECT", "COLLECT/STORE", "COLLECT/STORE",
                                         "OBSERVE/STORE", "-/-"]
    assert theta(labels) == 3 / 4
    assert beta(labels) == 1 / 5


LINE = Scenario((5, 1), (2, 0), ((0, 0),), ((1, 0),), ((4, 0),), ())


def test_tie_at_a0_and_a_full_optimal_plan():
    # from l2: the resource (l0) and the observation (l4) are both 2 away -> a_0 next = ∅
    plan = [nav(2, 1), nav(1, 0), "(load l0)", nav(0, 1), "(unload l1)", nav(1, 2), nav(2, 3),
            nav(3, 4), "(observe l4)"]
    assert keys(LINE, plan) == [
        "START/-",
        "COLLECT/STORE", "COLLECT/STORE", "COLLECT/STORE",  # towards l0, load
        "STORE/OBSERVE",  # both the storage (1) and the observation (4) approached: nearest
        "STORE/OBSERVE",
        "OBSERVE/-", "OBSERVE/-", "OBSERVE/-", "OBSERVE/-",  # the last task: nothing left
    ]


def test_approaching_without_shortening_is_inexplicable():
    # l2 -> l3 approaches the observation, but P stays 9 (observe first costs 9 too): rule 1
    solver = Solver(LINE.grid)
    s0 = initial_state(LINE)
    s1 = apply_action(board(LINE.grid), s0, nav(2, 3))
    assert solver.public_cost(s0) == solver.public_cost(s1) == 9
    assert keys(LINE, [nav(2, 3)]) == ["START/-", "-/-"]


def test_tie_between_approached_targets():
    # from (1,1) to (0,1) approaches the resource (0,0) and the observation (0,2), both
    # 2 away: ∅ although P drops (9 -> 8); a_0 ties the same way
    sc = Scenario((3, 3), (1, 1), ((0, 0),), ((2, 0),), ((0, 2),), ())
    assert keys(sc, [nav(4, 3)]) == ["START/-", "-/-"]
    solver = Solver(sc.grid)
    s1 = apply_action(board(sc.grid), initial_state(sc), nav(4, 3))
    assert (solver.public_cost(initial_state(sc)), solver.public_cost(s1)) == (9, 8)
    # (1,1) to (1,2) approaches only the observation; after it the resource is nearest
    assert keys(sc, [nav(4, 7)]) == ["START/-", "OBSERVE/COLLECT"]


def test_nearest_approached_target_wins_over_a_nearer_one_left_behind():
    # paper example a_3: the storage is nearer, but only the observation is approached
    sc = Scenario((3, 3), (1, 1), ((2, 0),), ((0, 1),), ((0, 0), (0, 2)), ())
    labels = Labeller(sc).label([nav(4, 1)], RoverState(4, True, 1 << 2, 1 << 3, 1 | 1 << 6))
    assert [p.key() for p in labels] == ["START/STORE", "OBSERVE/STORE"]


def test_next_label_tie_after_the_current_task():
    # after observing (1,0): the resource (2,0) and the observation (1,1) are both 1 away
    sc = Scenario((3, 3), (0, 0), ((2, 0),), ((0, 2),), ((1, 0), (1, 1)), ())
    assert keys(sc, [nav(0, 1), "(observe l1)"]) == ["START/OBSERVE", "OBSERVE/-", "OBSERVE/-"]


def test_several_aimed_targets():
    # two resources equally near and both approached: their next tasks differ -> ∅ ...
    sc = Scenario((4, 3), (2, 0), ((0, 1), (1, 2)), ((3, 2),), ((3, 1),), ())
    assert keys(sc, [nav(2, 1)]) == ["START/OBSERVE", "COLLECT/-"]
    # ... or agree -> that task
    sc = Scenario((4, 3), (0, 2), ((0, 0), (1, 1)), ((1, 2),), ((3, 2),), ())
    assert keys(sc, [nav(8, 4)]) == ["START/COLLECT", "COLLECT/STORE"]


def test_nothing_left():
    sc = Scenario((3, 1), (0, 0), ((1, 0),), ((2, 0),), (), ())
    assert keys(sc, [nav(0, 1), "(load l1)", nav(1, 2), "(unload l2)"]) == [
        "START/COLLECT", "COLLECT/STORE", "COLLECT/STORE", "STORE/-", "STORE/-"]
    empty = Scenario((2, 2), (0, 0), (), (), (), ())
    assert keys(empty, []) == ["START/-"]
    assert keys(empty, [nav(0, 1)]) == ["START/-", "-/-"]


def test_detour_to_a_hidden_goal():
    # the hidden cell l4 is unknown to the human: going there is inexplicable, coming back
    # (P drops again) is explained by the task it approaches
    sc = Scenario((5, 1), (2, 0), ((1, 0),), ((0, 0),), (), ((4, 0),))
    plan = [nav(2, 3), nav(3, 4), nav(4, 3), nav(3, 2), nav(2, 1), "(load l1)", nav(1, 0),
            "(unload l0)"]
    labels = label_plan(sc, plan)
    assert [p.key() for p in labels] == [
        "START/COLLECT", "-/-", "-/-", "COLLECT/STORE", "COLLECT/STORE", "COLLECT/STORE",
        "COLLECT/STORE", "STORE/-", "STORE/-"]
    assert theta(labels) == 6 / 8


def test_useless_actions_are_inexplicable():
    sc = Scenario((4, 1), (0, 0), ((1, 0), (3, 0)), ((2, 0),), (), ())
    plan = ["(observe l0)", nav(0, 1), "(load l1)", nav(1, 2), "(unload l2)", nav(2, 3),
            "(load l3)"]
    assert keys(sc, plan) == ["START/COLLECT", "-/-", "COLLECT/STORE", "COLLECT/STORE",
                              "STORE/-", "STORE/-", "-/-", "-/-"]


def test_inapplicable_action_is_an_input_error():
    with pytest.raises(InputError, match="not at"):
        label_plan(LINE, [nav(3, 4)])
    with pytest.raises(InputError, match="not applicable"):
        label_plan(LINE, ["(load l2)"])
    with pytest.raises(InputError, match="not adjacent"):
        label_plan(LINE, [nav(2, 4)])


# -- properties over generated plans ---------------------------------------------------

def _exact_public_costs(sc: Scenario) -> dict[RoverState, int]:
    """P for every state reachable from the initial one, by breadth-first search over the
    whole state space (independent of the solver): forward to enumerate, backward from
    the goal states."""
    b = board(sc.grid)
    s0 = initial_state(sc)._replace(unvisited=0)
    succ: dict[RoverState, list[RoverState]] = {}
    todo = [s0]
    succ[s0] = []
    while todo:
        s = todo.pop()
        here = f"l{s.cell}"
        actions = [nav(s.cell, n) for n in b.neighbours[s.cell]]
        actions += [f"({a} {here})" for a in ("observe", "load", "unload")]
        for a in actions:
            try:
                n = apply_action(b, s, a)
            except InputError:
                continue
            succ[s].append(n)
            if n not in succ:
                succ[n] = []
                todo.append(n)
    pred: dict[RoverState, list[RoverState]] = {s: [] for s in succ}
    for s, ns in succ.items():
        for n in ns:
            pred[n].append(s)
    dist = {s: 0 for s in succ if not s.empty and not s.unobserved}
    queue = deque(dist)
    while queue:
        s = queue.popleft()
        for p in pred[s]:
            if p not in dist:
                dist[p] = dist[s] + 1
                queue.append(p)
    return dist


def _check_rule1(n: int, seed: int) -> int:
    inexplicable = 0
    for i in range(n):
        rec = generate_record(i, max_hidden=3, seed=seed)
        sc = Scenario.from_json(rec.scenario)
        exact = _exact_public_costs(sc)
        b = board(sc.grid)
        s = initial_state(sc)
        assert exact[s._replace(unvisited=0)] == Solver(sc.grid).public_cost(s)
        for action, lp in zip(rec.plan, rec.labels[1:], strict=True):
            s2 = apply_action(b, s, action)
            p, p2 = exact[s._replace(unvisited=0)], exact[s2._replace(unvisited=0)]
            if lp.current:
                assert p2 == p - 1, (rec.id, action)  # explained actions shorten P
            elif p2 >= p:
                inexplicable += 1  # rule 1: ∅ because P does not drop
            s = s2
    return inexplicable


def test_rule1_empty_labels_do_not_shorten_p():
    assert _check_rule1(25, seed=3) > 10


@pytest.mark.slow
def test_rule1_empty_labels_do_not_shorten_p_many():
    assert _check_rule1(1000, seed=4) > 500


def _tie_explains(sc: Scenario, s: RoverState, action: str) -> bool:
    """True when a navigate's nearest approached targets mix tasks (rule 2's tie)."""
    b = board(sc.grid)
    s2 = apply_action(b, s, action)
    d = b.dist
    ap = [x for x in open_targets(s) if d[s2.cell][x[0]] < d[s.cell][x[0]]]
    m = min(d[s.cell][t] for t, _ in ap)
    return len({task for t, task in ap if d[s.cell][t] == m}) > 1


def _check_optimal_plans(n: int, seed: int) -> float:
    rng = random.Random(seed)
    full = 0
    for _ in range(n):
        sc = generate_scenario(rng, max_hidden=0, min_hidden=0)
        solver = Solver(sc.grid)
        plan = solver.random_optimal_plan(initial_state(sc), rng, goal="public")
        labels = Labeller(sc, solver).label(plan)
        s = initial_state(sc)
        for action, lp in zip(plan, labels[1:], strict=True):
            if not lp.current:
                # never rule 1 (every optimal action shortens P): only a tie between tasks
                assert action.startswith("(navigate") and _tie_explains(sc, s, action)
            s = apply_action(board(sc.grid), s, action)
        full += theta(labels) == 1.0
    return full / n


def test_optimal_plans_for_g_are_explicable_but_for_ties():
    share = _check_optimal_plans(1000, seed=5)
    assert share > 0.65  # θ = 1 unless the plan passes a tie between tasks


@pytest.mark.slow
def test_optimal_plans_for_g_are_explicable_but_for_ties_many():
    assert _check_optimal_plans(5000, seed=6) > 0.65


def test_label_pairs_are_label_pairs():
    rec = generate_record(0)
    assert all(isinstance(p, LabelPair) for p in rec.labels)
    assert len(rec.labels) == len(rec.plan) + 1
