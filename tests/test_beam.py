"""FF-EXPD's beam search over plan prefixes (:mod:`explicable.synthesis.beam`): on rover
problems every plan it returns is valid, within its cost bound, without a removable
action, labelled as the whole plan is, at least as explicable (predicted) as each policy's
rollout from the initial state (the beam's first layer holds that rollout's first step),
and the same on a second run; a passed deadline and a bound below every plan give no plan."""

from __future__ import annotations

import random
import time

import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate
from explicable.domains.rover.scenario import generate_scenario, public_goal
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


def problems(n, seed):
    rng = random.Random(seed)
    return [generate_scenario(rng, max_hidden=6, min_hidden=2) for _ in range(n)]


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
        assert got.info["beam"] is True and got.info["alternatives"] == 1
        assert len(got.info["improved"]) == 2 and valid(task, got.plan)
        # the choice: the improved plan (the search's, the beam's) of highest prediction
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public_goal(sc)))
        first, second = got.info["predicted"]
        assert ff_expd.predicted_measures(ev, got.plan)[0] == pytest.approx(
            max(first, second), abs=1e-6)
        assert got.info["chosen"] == (1 if second > first else 0)
    with pytest.raises(Exception, match="beam width"):
        ff_expd.solve(task, model, public_goal(sc), ff_expd.THETA_ONLY, beam_width=-1)
