"""FF-EXPD's shared work: the searches of one problem share the split estimator
(its exact tables) and the rollouts' successors, estimates and step scores; a search after
another finds the same plan as on a fresh process, and the backward messages that share
their tail give the same labelling as those built from the stacked rows."""

from __future__ import annotations

import dataclasses
import random

import numpy as np
import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets import errands
from explicable.datasets.rover import generate
from explicable.domains import errands as domains
from explicable.domains.rover.scenario import generate_scenario, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.features import tail_augmenter
from explicable.features.cache import clear_caches
from explicable.synthesis import ff_expd

E3 = {"weights": ff_expd.THETA_ONLY, "lookahead": True, "policies": 2,
      "alternatives": ff_expd.THETA_DETOURS}
E4 = {"weights": ff_expd.BETA_ONLY, "lookahead": True, "policies": 1}


@pytest.fixture(scope="module")
def rover_model():
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=22), augment=tail_augmenter(copies=1))
    return m


@pytest.fixture(scope="module")
def warehouse_model():
    m = LabelModel(features="plan,progress,progress.tasks", cv=False, seed=0)
    m.fit(errands.generate("warehouse", 40, max_hidden=2, min_hidden=1, seed=5))
    return m


def _names(result):
    return None if result.plan is None else [op.name for op in result.plan]


def _fresh(task, model, goal, setting):
    clear_caches()
    return ff_expd.solve(task, model, goal, node_limit=5_000, **setting)


def test_a_search_after_another_finds_the_plan_of_a_fresh_one(rover_model):
    rng = random.Random(41)
    for _ in range(6):
        sc = generate_scenario(rng, max_hidden=4, min_hidden=1)
        task, goal = scenario_task(sc), public_goal(sc)
        alone = {name: _fresh(task, rover_model, goal, s) for name, s in
                 (("E3", E3), ("E4", E4))}
        clear_caches()
        after = {}
        for name, s in (("E3", E3), ("E4", E4), ("E3 again", E3)):
            after[name] = ff_expd.solve(task, rover_model, goal, node_limit=5_000, **s)
        assert _names(after["E3"]) == _names(alone["E3"])
        assert _names(after["E4"]) == _names(alone["E4"])   # E3's tables and rows reused
        assert _names(after["E3 again"]) == _names(alone["E3"])


def test_problems_of_one_grid_share_without_changing_plans(rover_model):
    # the rover's scenarios share their operators, hence their task cache: estimators and
    # rollout tables are kept per (public goal, agent's goal) across problems
    rng = random.Random(5)
    scs = [generate_scenario(rng, max_hidden=5, min_hidden=1) for _ in range(8)]
    # the same public goal with different hidden goals, and the same problems again
    scs += [dataclasses.replace(sc, hidden=sc.hidden[:1]) for sc in scs[:3]] + scs[:2]
    tasks = [scenario_task(sc) for sc in scs]
    assert all(t.operators is tasks[0].operators for t in tasks)
    alone = [_names(_fresh(t, rover_model, public_goal(sc), E3)) for t, sc in
             zip(tasks, scs, strict=True)]
    clear_caches()
    together = [_names(ff_expd.solve(t, rover_model, public_goal(sc), node_limit=5_000, **E3))
                for t, sc in zip(tasks, scs, strict=True)]
    assert together == alone


def test_shared_estimator_is_the_tasks_and_not_shared_once_it_gave_up(rover_model):
    rng = random.Random(3)
    sc = generate_scenario(rng, max_hidden=3, min_hidden=2)
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    clear_caches()
    a = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.THETA_ONLY)
    b = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.BETA_ONLY)
    assert a.public is b.public
    # the rollouts' state tables are shared, the rollouts themselves are each search's own
    assert a.rollouts.rows is b.rollouts.rows and a.rollouts is not b.rollouts
    # another problem of the grid with the same public goal, fewer hidden goals: its own
    # estimator, whose private tables are its private goal facts
    sc1 = dataclasses.replace(sc, hidden=sc.hidden[:1])
    task1 = scenario_task(sc1)
    assert task1.operators is task.operators and task1.goal != task.goal
    d = ff_expd.ExpdEvaluator(task1, rover_model, goal, ff_expd.THETA_ONLY)
    for ev, t in ((a, task), (d, task1)):
        assert {bit for bit, _ in ev.public.private} == \
            {1 << f for f in range(len(t.facts)) if (t.goal & ~goal) >> f & 1}
    a.public.gave_up = True
    c = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.THETA_ONLY)
    assert c.public is not a.public and c.rollouts.rows is not a.rollouts.rows


def test_fresh_problem_forgets_what_a_search_left(rover_model):
    # the experiments time each search on its problem fresh: after fresh_problem a second
    # search builds its own estimator (exact tables, rollout tables), as a first one does,
    # and finds the same plan; what depends on the operators alone stays
    from explicable.experiments.common import fresh_problem
    from explicable.features.cache import task_cache

    sc = generate_scenario(random.Random(8), max_hidden=3, min_hidden=2)
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    clear_caches()
    first = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.BETA_ONLY)
    cache = task_cache(task)
    plan = _names(ff_expd.solve(task, rover_model, goal, node_limit=5_000, **E4))
    assert ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.BETA_ONLY).public \
        is first.public   # shared until then
    fresh_problem()
    again = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.BETA_ONLY)
    assert again.public is not first.public and again.rollouts.rows is not first.rollouts.rows
    assert not again.public.exact.dist   # its tables start empty
    assert task_cache(task) is cache     # the operators' cache stays
    assert _names(ff_expd.solve(task, rover_model, goal, node_limit=5_000, **E4)) == plan


def test_e7_searches_share_without_changing_plans(warehouse_model):
    rng = random.Random(17)
    for _ in range(3):
        scn = domains.generate("warehouse", rng, rng.randint(1, 3))
        task, public = errands.agent_task(scn), list(scn.public)
        relaxed = {"weights": ff_expd.DEFAULT_WEIGHTS, "suffix": "relaxed"}
        alone = {name: _fresh(task, warehouse_model, public, s)
                 for name, s in (("expd", E3), ("relaxed", relaxed))}
        clear_caches()
        got = {name: ff_expd.solve(task, warehouse_model, public, node_limit=5_000, **s)
               for name, s in (("expd", E3), ("relaxed", relaxed))}
        for name in alone:
            assert _names(got[name]) == _names(alone[name])
            assert got[name].plan is not None


def test_prepended_messages_equal_the_stacked_rows_ones(rover_model):
    dec = rover_model.decoder_
    rng = np.random.default_rng(7)
    for n in (1, 2, 5, 9):
        rows = rng.normal(size=(n, dec.n_labels))
        whole = dec.suffix_messages(rows)
        built = None
        for row in rows[::-1]:
            built = dec.prepend_messages(row, built)
        assert built.n == whole.n == n
        assert np.array_equal(built.best, whole.best)
        assert np.array_equal(built.theta, whole.theta)
        assert built.args == whole.args
        assert all(isinstance(y, int) for a in built.args for y in a)
        for y in range(dec.n_labels):
            assert built.path(y) == whole.path(y)
        # a prefix joined with either gives the same measures
        start = dec.start({"START": 1.0})
        assert start.finish_messages(built) == start.finish_messages(whole)
        assert start.finish_theta(built) == start.finish_theta(whole)


def test_reverse_rollouts_taken_over_from_the_forward_ones_are_its_own(rover_model):
    """A reverse policy reuses the forward policy's rollout where both take the same steps;
    its rollouts, lengths, costs and messages are those it computes alone."""
    from explicable.synthesis.rollout import Rollouts

    rng = random.Random(11)
    shared = 0
    for _ in range(5):
        sc = generate_scenario(rng, max_hidden=5, min_hidden=2)
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        clear_caches()
        ev = ff_expd.ExpdEvaluator(task, rover_model, goal, ff_expd.THETA_ONLY, policies=2)
        fwd, rev = ev.rollouts, ev.others[0]
        alone = Rollouts(task, ev.public, ev.featurizer, ev.decoder, reverse=True)
        states, state = [], task.init
        for _ in range(12):   # a random walk's states, queried in the same order
            states.append(state)
            ops = list(task.applicable(state))
            if not ops:
                break
            state = task.apply(state, rng.choice(ops))
        for s in states:
            fwd.get(s)
            a, b = rev.get(s), alone.get(s)
            assert (a is None) == (b is None)
            if a is None:
                continue
            shared += a is fwd.get(s)
            assert a[0] == b[0] and rev.plan(s) == alone.plan(s) and rev.cost(s) == alone.cost(s)
            if a[1] is not None:
                assert np.array_equal(a[1].best, b[1].best)
                assert np.array_equal(a[1].theta, b[1].theta)
                assert a[1].args == b[1].args
    assert shared  # the take-over happened
