"""FF-EXPD's plan improvement (:mod:`explicable.synthesis.improve`) and beam search
(:mod:`explicable.synthesis.beam`): removable actions found by hand-made plans, and on
rover problems every improved plan valid, within its cost bound, without a removable
action, predicted at least as explicable as the plan it started from (the join of prefix
and rollout labels as the whole plan's labelling), the same on a second run; the beam's
plans likewise, and at least as explicable (predicted) as each policy's rollout from the
initial state (the beam's first layer holds that rollout's first step); a passed deadline
and a bound below every plan give no beam plan."""

from __future__ import annotations

import random
import time

import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate
from explicable.domains.rover.scenario import Scenario, generate_scenario, public_goal
from explicable.domains.rover.solver import random_optimal_plans
from explicable.domains.rover.template import scenario_task
from explicable.features import tail_augmenter
from explicable.synthesis import beam, ff_expd, improve


@pytest.fixture(scope="module")
def model():
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=22), augment=tail_augmenter(copies=1))
    return m


def valid(task, plan):
    s = task.init
    for op in plan:
        if s & op.pre != op.pre:
            return False
        s = task.apply(s, op)
    return task.is_goal(s)


# one scenario checked by hand: the rover at (0, 0), one resource at (1, 0) to store at
# (0, 1), the cell (1, 1) to observe, no hidden goal
HAND = Scenario.from_json({"grid": [2, 2], "rover": [0, 0], "resources": [[1, 0]],
                           "storages": [[0, 1]], "observations": [[1, 1]], "hidden": []})


def test_removable_finds_a_repeated_action_and_a_useless_one_and_none_in_an_optimal_plan():
    task = scenario_task(HAND)
    optimal = random_optimal_plans(HAND, 1, random.Random(0))[0]
    plan = task.plan_operators(optimal)
    # by hand: move to (1, 0), load, move to (1, 1), observe, move to (0, 1), unload (or
    # the same with the store first): six actions
    assert len(plan) == 6 and valid(task, plan)
    assert improve.removable(task, plan) is None
    # observing the same cell twice: the first of the two can go
    k = next(i for i, op in enumerate(plan) if op.name.startswith("(observe"))
    twice = plan[:k + 1] + [plan[k]] + plan[k + 1:]
    assert valid(task, twice)
    assert improve.removable(task, twice) == k
    # observing the start cell (no goal of the agent's) before anything else
    extra = task.operator("(observe l0)")
    assert extra is not None
    useless = [extra] + plan
    assert valid(task, useless)
    assert improve.removable(task, useless) == 0
    # a way there and back after the goal, to a cell already visited: neither move can go
    # alone, the two together can (the state after the plan comes again: a loop)
    end = valid_end(task, plan)
    pairs = [(a, b) for a in task.applicable(end) for b in task.applicable(task.apply(end, a))
             if task.apply(end, a) != end and task.apply(task.apply(end, a), b) == end]
    assert pairs
    looped = plan + list(pairs[0])
    assert valid(task, looped)
    assert improve.removable(task, looped) == len(plan)


def valid_end(task, plan):
    s = task.init
    for op in plan:
        s = task.apply(s, op)
    return s


def problems(n, seed):
    rng = random.Random(seed)
    return [generate_scenario(rng, max_hidden=6, min_hidden=2) for _ in range(n)]


def test_improved_plans_are_valid_within_the_bound_and_no_worse(model):
    moved = 0
    for sc in problems(8, 41):
        task = scenario_task(sc)
        goal = public_goal(sc)
        base = ff_expd.solve(task, model, goal, ff_expd.THETA_ONLY, policies=2)
        got = ff_expd.solve(task, model, goal, ff_expd.THETA_ONLY, policies=2,
                            improve_rounds=improve.ROUNDS)
        assert valid(task, got.plan)
        assert got.cost == task.plan_cost(got.plan)
        assert got.cost <= ff_expd.SELECT_RATIO * base.cost + 1e-9
        start, end = got.report.improve_predicted
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(goal))
        assert start == pytest.approx(ff_expd.predicted_measures(ev, base.plan)[0], abs=1e-6)
        assert end == pytest.approx(ff_expd.predicted_measures(ev, got.plan)[0], abs=1e-6)
        assert end >= start
        if got.report.improved:
            moved += 1
            assert end > start
            assert improve.removable(task, got.plan) is None
        again = ff_expd.solve(task, model, goal, ff_expd.THETA_ONLY, policies=2,
                              improve_rounds=improve.ROUNDS)
        assert again.names == got.names
    assert moved  # the check above is not vacuous


def test_the_bound_holds_even_at_the_plans_own_cost(model):
    for sc in problems(6, 43):
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        ev = ff_expd.ExpdEvaluator(task, model, goal, ff_expd.THETA_ONLY, policies=2)
        plan = random_optimal_plans(sc, 1, random.Random(1))[0]
        ops = task.plan_operators(plan)
        bound = task.plan_cost(ops)
        got = improve.improve(ev, [ev.rollouts, *ev.others], ops, bound)
        assert valid(task, got.plan)
        assert task.plan_cost(got.plan) <= bound
        assert got.predicted >= got.start
        assert got.start == pytest.approx(ff_expd.predicted_measures(ev, ops)[0], abs=1e-9)


def test_alternatives_are_improved_before_the_choice(model):
    sc = problems(1, 47)[0]
    task = scenario_task(sc)
    got = ff_expd.solve(task, model, public_goal(sc), ff_expd.THETA_ONLY, policies=2,
                        alternatives=ff_expd.THETA_DETOURS, improve_rounds=improve.ROUNDS)
    assert valid(task, got.plan)
    assert len(got.report.improved) == 2  # the first plan and the detour search's


def test_a_past_deadline_stops_the_improvement_where_it_would_move(model):
    """The improvement is bounded by time: with its deadline passed it tries nothing and
    returns the plan it was given, on the problems where it moves the plan otherwise."""

    checked = 0
    for sc in problems(8, 41):
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        ev = ff_expd.ExpdEvaluator(task, model, goal, ff_expd.THETA_ONLY, policies=2)
        plan = ff_expd.solve(task, model, public_goal(sc), ff_expd.THETA_ONLY,
                             policies=2).plan
        bound = ff_expd.SELECT_RATIO * task.plan_cost(plan)
        free = improve.improve(ev, [ev.rollouts, *ev.others], plan, bound)
        if not free.moves:
            continue
        late = improve.improve(ev, [ev.rollouts, *ev.others], plan, bound,
                               deadline=time.perf_counter() - 1.0)
        assert late.moves == 0 and late.candidates == 0
        assert [op.index for op in late.plan] == [op.index for op in plan]
        checked += 1
    assert checked


def test_beam_plans_are_valid_bounded_labelled_and_no_worse_than_a_rollout(model):
    beaten = 0
    for sc in problems(6, 61):
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        ev = ff_expd.ExpdEvaluator(task, model, goal, ff_expd.THETA_ONLY, policies=2)
        policies = [ev.rollouts, *ev.others]
        ref = [p.plan(task.init) for p in policies]
        bound = ff_expd.SELECT_RATIO * min(task.plan_cost(p) for p in ref)
        got = beam.beam_plan(ev, policies, bound)
        assert got is not None and got.layers >= 1 and got.candidates > 0
        assert valid(task, got.plan)
        assert task.plan_cost(got.plan) <= bound + 1e-9
        assert improve.removable(task, got.plan) is None
        assert got.predicted == pytest.approx(ff_expd.predicted_measures(ev, got.plan)[0],
                                              abs=1e-6)
        for plan in ref:
            if task.plan_cost(plan) <= bound and improve.removable(task, plan) is None:
                rollout = ff_expd.predicted_measures(ev, plan)[0]
                assert got.predicted >= rollout - 1e-9
                beaten += got.predicted > rollout + 1e-9
        again = beam.beam_plan(ff_expd.ExpdEvaluator(task, model, goal, ff_expd.THETA_ONLY,
                                                     policies=2), policies, bound)
        assert [op.index for op in again.plan] == [op.index for op in got.plan]
    assert beaten  # the beam does better than a rollout somewhere: the check is not vacuous


def test_a_passed_deadline_a_tight_bound_and_a_bad_width(model):
    sc = problems(1, 62)[0]
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    ev = ff_expd.ExpdEvaluator(task, model, goal, ff_expd.THETA_ONLY, policies=2)
    policies = [ev.rollouts, *ev.others]
    assert beam.beam_plan(ev, policies, 1e9, deadline=time.perf_counter() - 1.0) is None
    assert beam.beam_plan(ev, policies, 1.0) is None   # no plan of cost 1
    with pytest.raises(ValueError, match="beam width"):
        beam.beam_plan(ev, policies, 1e9, width=0)


def test_solve_adds_the_beams_plan_to_the_final_choice(model):
    for sc in problems(3, 63):
        task = scenario_task(sc)
        got = ff_expd.solve(task, model, public_goal(sc), ff_expd.THETA_ONLY, policies=2,
                            improve_rounds=improve.ROUNDS, beam_width=beam.WIDTH)
        assert got.report.beam is True and got.report.alternatives == 1
        assert len(got.report.improved) == 2 and valid(task, got.plan)
        # the choice: the improved plan (the search's, the beam's) of highest prediction
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public_goal(sc)))
        first, second = got.report.candidates_predicted
        assert ff_expd.predicted_measures(ev, got.plan)[0] == pytest.approx(
            max(first, second), abs=1e-6)
        assert got.report.chosen == (1 if second > first else 0)
    with pytest.raises(Exception, match="beam width"):
        ff_expd.solve(task, model, public_goal(sc), ff_expd.THETA_ONLY, beam_width=-1)
