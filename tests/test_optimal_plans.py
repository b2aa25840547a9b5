"""The graph of a task's optimal plans (:mod:`explicable.search.optimal_dag`) and FF-EXPD's
choice among them (:mod:`explicable.synthesis.optimal`).

The graph FF-EXPD builds (A* with the exact tables' lower bound, states by their facts
relevant to the goal) holds exactly the optimal plans: a hand-counted grid, the rover
solver's own count and K*'s plan set on rover problems, and the h^max graph on full states
(a different heuristic and no abstraction) on E7's domains, action costs included. The
choice: its predicted measure is the best of every optimal plan labelled on its own, the
cap and a passed deadline stop it, and FF-EXPD's final plan is predicted at least as
explicable as it."""

from __future__ import annotations

import itertools
import random
import time

import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets import errands as ds
from explicable.datasets.optimal import OptimalPlans
from explicable.datasets.rover import generate
from explicable.domains import BUILTIN, errands
from explicable.domains.rover.scenario import Scenario, generate_scenario, problem_pddl, public_goal
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import initial_state
from explicable.domains.rover.template import scenario_task
from explicable.features import tail_augmenter
from explicable.model.simulate import validate
from explicable.search.kstar import top_plans
from explicable.search.optimal_dag import INF, TooLarge, optimal_dag
from explicable.synthesis import ff_expd, improve, optimal


@pytest.fixture(scope="module")
def model():
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=22), augment=tail_augmenter(copies=1))
    return m


def every_plan(dag, limit=100_000):
    """Every plan of ``dag`` as operator-name tuples, by a plain walk of its steps."""
    out = []

    def walk(s, g, prefix):
        assert len(out) < limit
        for op, s1, goal in dag.steps(s, g):
            cost = 1 if dag.unit else op.cost
            if goal:
                out.append((*prefix, op.name))
            else:
                walk(s1, g + cost, (*prefix, op.name))

    walk(dag.task.init, 0, ())
    return out


def rover_graph(model, scn):
    task = scenario_task(scn)
    ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public_goal(scn)),
                               ff_expd.THETA_ONLY, policies=2)
    return task, ev, ff_expd.optimal_graph(ev)


def test_a_hand_counted_grid_has_its_two_optimal_plans(model):
    # the rover at (0, 0) of a 2 x 2 grid, one cell to observe at (1, 1): two shortest
    # ways there (by (1, 0) or by (0, 1)), then the observation
    scn = Scenario.from_json({"grid": [2, 2], "rover": [0, 0], "resources": [],
                              "storages": [], "observations": [[1, 1]], "hidden": []})
    task, _, dag = rover_graph(model, scn)
    assert dag is not None and dag.cost == 3
    plans = every_plan(dag)
    assert len(plans) == 2 and len(set(plans)) == 2
    assert {p[-1] for p in plans} == {plans[0][-1]} and "observe" in plans[0][-1]
    assert {p[0] for p in plans} == {"(navigate l0 l1)", "(navigate l0 l2)"}
    assert all(validate(task, list(p)).valid for p in plans)


@pytest.mark.parametrize("seed", range(6))
def test_the_rover_graph_holds_the_solvers_count_of_optimal_plans(model, seed):
    scn = generate_scenario(random.Random(300 + seed), max_hidden=5, min_hidden=1)
    task, _, dag = rover_graph(model, scn)
    solver = Solver(scn.grid)
    s0 = initial_state(scn)
    assert dag is not None and dag.cost == solver.agent_cost(s0)
    plans = every_plan(dag)
    assert len(plans) == len(set(plans)) == solver.count_optimal_plans(s0)
    assert all(validate(task, list(p)).valid and len(p) == dag.cost for p in plans[:50])


@pytest.mark.parametrize("seed", range(2))
def test_the_rover_graph_holds_kstars_optimal_plans(model, seed):
    scn = generate_scenario(random.Random(400 + seed), max_hidden=3, min_hidden=2)
    _, _, dag = rover_graph(model, scn)
    res = top_plans(BUILTIN["rover"].read_text(), problem_pddl(scn), quality=1.0,
                    max_plans=5000)
    assert res.complete
    assert set(every_plan(dag)) == set(res.plans)


def loop_free_plans(dag, bound):
    """Every plan of ``dag`` of cost at most ``bound`` that never comes back to a state."""
    out = []

    def walk(s, g, prefix, seen):
        for op, s1, goal in dag.steps(s, g, bound):
            if goal:
                out.append((*prefix, op.name))
            elif s1 not in seen:
                walk(s1, g + op.cost, (*prefix, op.name), seen | {s1})

    walk(dag.task.init, 0, (), {dag.task.init})
    return out


@pytest.mark.parametrize("seed", range(2))
def test_a_slack_holds_kstars_plans_within_it(model, seed):
    # with a slack of 2: every plan K* finds within C* + 2 and nothing else, among the
    # plans without a removable action (what the choice keeps; K*'s translation drops
    # actions no goal needs, e.g. observing a cell no goal names, which such a plan would
    # hold); the plans of one cost, as the choice walks them
    scn = generate_scenario(random.Random(450 + seed), max_hidden=2, min_hidden=1)
    task, ev, _ = rover_graph(model, scn)
    dag = ff_expd.optimal_graph(ev, slack=2)
    assert dag is not None and dag.bound == dag.cost + 2
    res = top_plans(BUILTIN["rover"].read_text(), problem_pddl(scn),
                    quality=(dag.cost + 2.5) / dag.cost, max_plans=20_000)
    assert res.complete

    def needed(names):
        return improve.removable(task, task.plan_operators(names)) is None

    expected = {p for p in res.plans if needed(p)}
    got = loop_free_plans(dag, dag.bound)
    assert len(got) == len(set(got)) and {p for p in got if needed(p)} == expected
    assert {len(p) for p in expected} > {dag.cost}   # longer plans too: not vacuous
    assert set(loop_free_plans(dag, dag.cost)) == set(every_plan(ff_expd.optimal_graph(ev)))
    # the choice labels the cheaper plans first: with a cap of 1 a plan of each cost
    got = optimal.best_optimal(ev, dag, ev.rollouts, cap=1)
    assert got.plans == 3 and got.capped


@pytest.fixture(scope="module")
def errand_models():
    return {d: LabelModel(cv=False, seed=0).fit(ds.generate(d, 20, max_hidden=2, seed=5))
            for d in errands.NAMES}


@pytest.mark.parametrize("domain", errands.NAMES)
def test_e7_graphs_match_hmax_on_full_states(domain, errand_models):
    checked = 0
    for k in range(3):
        scn = errands.generate(domain, random.Random(f"dag-{domain}-{k}"), 1 + k % 2)
        task = ds.agent_task(scn)
        ev = ff_expd.ExpdEvaluator(task, errand_models[domain],
                                   task.goal_from_atoms(scn.public), ff_expd.THETA_ONLY,
                                   policies=2)
        dag = ff_expd.optimal_graph(ev)
        if dag is None:
            continue   # no exact tables for this problem: FF-EXPD then has no graph
        try:
            ref = OptimalPlans(task, node_limit=100_000)
        except TooLarge:
            continue
        assert dag.cost == ref.cost
        plans = every_plan(dag)
        assert len(plans) == len(set(plans)) == ref.count
        assert all(task.plan_cost(task.plan_operators(p)) == ref.cost for p in plans[:50])
        checked += 1
    assert checked   # not vacuous


def test_limits_and_a_dead_end(model):
    scn = generate_scenario(random.Random(7), max_hidden=2, min_hidden=2)
    task, ev, dag = rover_graph(model, scn)
    assert dag is not None
    with pytest.raises(TooLarge):
        optimal_dag(task, lambda s: 0, max_expansions=3)
    assert optimal_dag(task, lambda s: INF) is None
    with pytest.raises(TooLarge, match="time limit"):
        optimal_dag(task, lambda s: 0, deadline=time.perf_counter() - 1.0)
    assert ff_expd.optimal_graph(ev, deadline=time.perf_counter() - 1.0) is None
    # the blind heuristic on the same states: the same optimal plans, more expansions
    blind = optimal_dag(task, lambda s: 0 if task.is_goal(s) else 1, key=dag.key,
                        max_expansions=200_000)
    assert blind.cost == dag.cost and blind.expanded > dag.expanded
    assert set(every_plan(blind)) == set(every_plan(dag))


def test_the_choice_is_the_best_optimal_plan_labelled_on_its_own(model):
    chose_other = 0
    for seed in range(20):
        scn = generate_scenario(random.Random(500 + seed), max_hidden=6, min_hidden=3)
        task, ev, dag = rover_graph(model, scn)
        plans = every_plan(dag)
        scores = [ff_expd.predicted_measures(ev, task.plan_operators(p))[0] for p in plans]
        got = optimal.best_optimal(ev, dag, ev.rollouts, cap=len(plans) + 1)
        assert got is not None and not got.capped and got.plans == len(plans)
        assert got.predicted == pytest.approx(max(scores), abs=1e-6)
        assert got.predicted == pytest.approx(ff_expd.predicted_measures(ev, got.plan)[0],
                                              abs=1e-6)
        assert tuple(op.name for op in got.plan) in set(plans)
        # the first plan in depth-first order with a cap of 1
        first = optimal.best_optimal(ev, dag, ev.rollouts, cap=1)
        assert tuple(op.name for op in first.plan) == plans[0]
        assert first.capped == (len(plans) > 1)
        chose_other += scores[0] < max(scores) - 1e-9
    assert chose_other   # the labelling decides somewhere
    assert optimal.best_optimal(ev, dag, ev.rollouts, deadline=time.perf_counter() - 1) is None
    with pytest.raises(ValueError, match="at least 1"):
        optimal.best_optimal(ev, dag, ev.rollouts, cap=0)


def test_solve_adds_the_best_optimal_plan_to_the_final_choice(model):
    for seed in range(3):
        scn = generate_scenario(random.Random(600 + seed), max_hidden=5, min_hidden=3)
        task = scenario_task(scn)
        got = ff_expd.solve(task, model, public_goal(scn), ff_expd.THETA_ONLY, policies=2,
                            improve_rounds=improve.ROUNDS, optimal_plans=optimal.CAP)
        info = got.report.optimal
        _, ev, dag = rover_graph(model, scn)
        assert info is not None and info["cost"] == dag.cost and info["plans"] >= 1
        assert got.report.alternatives == 1 and validate(task, got.plan).valid
        best = optimal.best_optimal(ev, dag, ev.rollouts)
        assert ff_expd.predicted_measures(ev, got.plan)[0] >= best.predicted - 1e-9
    with pytest.raises(Exception, match="optimal plans"):
        ff_expd.solve(task, model, public_goal(scn), ff_expd.THETA_ONLY, optimal_plans=-1)


def test_the_cutoff_gives_the_same_graph(model, errand_models):
    # the lower bound told the largest value that matters (and skipping the rest of its
    # tables above it) gives the graph of the full lower bound: the same states, distances
    # and bound, and the same expansions
    cases = []
    for k in range(3):
        scn = generate_scenario(random.Random(500 + k), max_hidden=4, min_hidden=2)
        cases.append((model, scenario_task(scn), public_goal(scn)))
    for domain in errands.NAMES:
        scn = errands.generate(domain, random.Random(f"cut-{domain}"), 2)
        cases.append((errand_models[domain], ds.agent_task(scn), scn.public))
    calls = {"skipped": 0, "graphs": 0}
    for (m, task, public), slack in itertools.product(cases, (0, 2)):
        ev = ff_expd.ExpdEvaluator(task, m, task.goal_from_atoms(public), ff_expd.THETA_ONLY)
        cut = ff_expd.optimal_graph(ev, slack=slack)
        if cut is None:
            continue
        cheapest = min(op.cost for op in task.operators)

        def full(state, ev=ev, cheapest=cheapest):
            return ev.public.admissible(state) * cheapest

        def counted(state, cutoff, ev=ev, cheapest=cheapest, calls=calls):
            value = ev.public.admissible(state, cutoff / cheapest) * cheapest
            calls["skipped"] += value > cutoff
            return value

        ref = optimal_dag(task, full, cut.key, slack=slack)
        again = optimal_dag(task, counted, cut.key, slack=slack, cutoff=True)
        for dag in (cut, again):
            assert (dag.cost, dag.bound, dag.expanded) == (ref.cost, ref.bound, ref.expanded)
            assert dag.to_goal == ref.to_goal and dag.alive == ref.alive
            assert {k: dag.g[k] for k in dag.alive} == {k: ref.g[k] for k in ref.alive}
        calls["graphs"] += 1
    assert calls["graphs"] >= 8 and calls["skipped"]   # the cutoff did cut: not vacuous


ZERO_COST_DOMAIN = """(define (domain zero-cost)
  (:requirements :strips :typing :action-costs)
  (:types cell thing)
  (:predicates (at ?c - cell) (adj ?a ?b - cell) (on ?t - thing ?c - cell) (held ?t - thing))
  (:functions (total-cost) - number)
  (:action move :parameters (?a ?b - cell)
    :precondition (and (at ?a) (adj ?a ?b))
    :effect (and (not (at ?a)) (at ?b) (increase (total-cost) 1)))
  (:action pick :parameters (?t - thing ?c - cell)
    :precondition (and (at ?c) (on ?t ?c))
    :effect (and (not (on ?t ?c)) (held ?t) (increase (total-cost) 0)))
  (:action drop :parameters (?t - thing ?c - cell)
    :precondition (and (at ?c) (held ?t))
    :effect (and (not (held ?t)) (on ?t ?c) (increase (total-cost) 0))))
"""
ZERO_COST_PROBLEM = """(define (problem line) (:domain zero-cost)
  (:objects c0 c1 c2 c3 - cell t1 t2 - thing)
  (:init (at c0) (on t1 c1) (on t2 c3)
         (adj c0 c1) (adj c1 c0) (adj c1 c2) (adj c2 c1) (adj c2 c3) (adj c3 c2)
         (= (total-cost) 0))
  (:goal (and (on t1 c2) (on t2 c0)))
  (:metric minimize (total-cost)))
"""


def test_zero_cost_actions_in_the_choice_among_optimal_plans(model):
    """Picking and dropping cost nothing (a loop of them costs nothing too): the A* of the
    plans within the slack uses the exact tables only to spot dead ends, and the hand-counted
    optimal cost is 6 moves (c0 -> c1, pick t1, c2, drop, c3, pick t2, back to c0, drop)."""
    from explicable.model.ground import ground_texts

    task = ground_texts(ZERO_COST_DOMAIN, ZERO_COST_PROBLEM)
    public = ["(on t1 c2)"]
    ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public), ff_expd.THETA_ONLY)
    for slack in (0, 2):
        dag = ff_expd.optimal_graph(ev, slack=slack)
        assert dag is not None and dag.cost == 6 and dag.bound == 6 + slack
    got = ff_expd.solve(task, model, public, ff_expd.THETA_ONLY, policies=2,
                        improve_rounds=improve.ROUNDS, optimal_plans=optimal.CAP,
                        optimal_slack=2)
    assert validate(task, got.plan).valid and got.report.optimal["cost"] == 6
    assert got.cost >= 6
