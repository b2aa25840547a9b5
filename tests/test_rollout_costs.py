"""Rollouts in a task with action costs (E7's building: the robot's stairs cost 5, the
lift 1): real plans to the agent's goal whose cost FF-EXPD counts in the agent's model
(checked against the simulator), of fewest actions with one hidden errand (checked
against an exhaustive optimal search), and FF-EXPD's plans valid and deterministic."""

from __future__ import annotations

import random

import pytest

from explicable.datasets import errands
from explicable.datasets.optimal import OptimalPlans
from explicable.domains import errands as domains
from explicable.errors import InputError
from explicable.experiments.e1 import train_model
from explicable.model.simulate import validate
from explicable.search import ff
from explicable.search.common import Node
from explicable.synthesis import ff_expd


@pytest.fixture(scope="module")
def model():
    train = errands.generate("building", 40, max_hidden=2, min_hidden=1, seed=5)
    return train_model(train, "plan,progress", 5, cv=False)


def problems(n, seed, hidden):
    rng = random.Random(seed)
    out = []
    for _ in range(n):
        scn = domains.generate("building", rng, hidden)
        out.append((scn, errands.agent_task(scn)))
    return out


def test_building_has_costs_and_gets_rollouts(model):
    (scn, task), = problems(1, 3, 2)
    assert any(op.cost != 1 for op in task.operators)
    ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(list(scn.public)))
    assert ev.suffix == "rollout" and ev.costs
    assert ev.h_cost == "ff"   # the split estimate counts actions: only the rollouts use it
    relaxed = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(list(scn.public)),
                                    suffix="relaxed")
    assert relaxed.suffix == "relaxed" and relaxed.rollouts is None


def test_rollout_cost_is_the_simulated_cost_and_length_is_fewest_actions(model):
    checked = 0
    for scn, task in problems(5, 11, 1):
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(list(scn.public)))
        fewest = OptimalPlans(task, unit=True).cost
        state = task.init
        for step, op in enumerate(ff.solve(task).plan):
            length, _ = ev.rollouts.get(state)
            ops = ev.rollouts.plan(state)
            assert len(ops) == length
            tail = [o.name for o in ops]
            # the rollout from the initial state is a whole plan: the simulator's verdict
            if step == 0:
                check = validate(task, tail)
                assert check.valid, check.reason
                assert check.cost == ev.rollouts.cost(state) == task.plan_cost(ops)
                # one hidden errand: the descent of h*_{G+g} is a plan of fewest actions
                assert length == fewest
                checked += 1
            else:
                assert ev.rollouts.cost(state) == task.plan_cost(ops)
            state = task.apply(state, op)
    assert checked == 5


def test_ff_expd_plans_with_costs_are_valid_priced_and_deterministic(model):
    for scn, task in problems(4, 17, 3):
        public = list(scn.public)
        res = ff_expd.solve(task, model, public, ff_expd.THETA_ONLY, policies=2)
        check = validate(task, res.names)
        assert check.valid, check.reason
        assert res.cost == check.cost == task.plan_cost(res.plan)
        assert res.report.suffix == "rollout"
        again = ff_expd.solve(task, model, public, ff_expd.THETA_ONLY, policies=2)
        assert again.names == res.names


def test_final_choice_respects_the_cost_bound_and_picks_the_best_predicted(model):
    """With alternative weights, the plan returned is the one of highest predicted θ̂ among
    the plans within ``select_ratio`` × the first plan's cost (the predictions recomputed
    here by labelling each plan whole), and the choice is deterministic. The first search
    weighs cost only, so the alternatives (θ weighed) win on some problems."""
    main = {"theta": 0.0}
    alts = [{"theta": 4.0}, {"theta": 40.0, "cost": 0.1}]
    chosen = []
    for scn, task in problems(8, 23, 4):
        public = list(scn.public)
        first = ff_expd.solve(task, model, public, main)
        res = ff_expd.solve(task, model, public, main, alternatives=alts, select_ratio=1.5)
        assert validate(task, res.names).valid
        assert res.cost <= 1.5 * first.cost + 1e-9
        assert res.report.alternatives == 2
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(public))
        plans = [first.plan] + [ff_expd.solve(task, model, public, a).plan for a in alts]
        within = [p for p in plans if task.plan_cost(p) <= 1.5 * first.cost + 1e-9]
        best = max(ff_expd.predicted_measures(ev, p)[0] for p in within)
        assert ff_expd.predicted_measures(ev, res.plan)[0] == pytest.approx(best)
        assert res.report.candidates_predicted[res.report.chosen] == pytest.approx(best, abs=1e-6)
        chosen.append(res.report.chosen)
        again = ff_expd.solve(task, model, public, main, alternatives=alts, select_ratio=1.5)
        assert again.names == res.names
    assert 0 in chosen and any(chosen)
    # a bound of 1: no plan dearer than the first; below 1: an input error
    scn, task = problems(1, 23, 4)[0]
    first = ff_expd.solve(task, model, list(scn.public), main)
    res = ff_expd.solve(task, model, list(scn.public), main, alternatives=alts,
                        select_ratio=1.0)
    assert res.cost <= first.cost
    with pytest.raises(InputError, match="cost bound"):
        ff_expd.solve(task, model, list(scn.public), alternatives=alts, select_ratio=0.9)


def test_predicted_measures_equal_the_models_labelling_of_the_record(model):
    """The final choice's θ̂ of a whole plan is the model's own prediction for the plan's
    record."""
    for scn, task in problems(3, 29, 2):
        plan = ff.solve(task).plan
        ev = ff_expd.ExpdEvaluator(task, model, task.goal_from_atoms(list(scn.public)))
        got = ff_expd.predicted_measures(ev, plan)
        want = model.predict_measures(errands.make_record("x", scn, [op.name for op in plan]))
        assert got[0] == pytest.approx(want[0]) and got[1] == pytest.approx(want[1])


def test_detours_widen_hill_climbing_to_every_applicable_action(model):
    """With detours the evaluator offers every applicable action (not only those that lower
    the rollouts' estimate); plans stay valid; a detour alternative is parsed from a string
    too, and a bad value is an input error."""
    (scn, task), = problems(1, 41, 3)
    goal = task.goal_from_atoms(list(scn.public))
    ev = ff_expd.ExpdEvaluator(task, model, goal)
    root = ev.root_payload(task.init)
    node = Node(task.init, None, None, 0, 0, root)
    _, progress = ev.evaluate(node)
    ev.detours = True
    _, every = ev.evaluate(node)
    applicable = list(task.applicable(task.init))
    assert [op.index for op in every] == [op.index for op in applicable]
    assert set(op.index for op in progress) < set(op.index for op in applicable)
    res = ff_expd.solve(task, model, list(scn.public), ff_expd.THETA_ONLY, detours=True)
    assert validate(task, res.names).valid
    res = ff_expd.solve(task, model, list(scn.public), ff_expd.THETA_ONLY,
                        alternatives=["theta=4,detours=1"])
    assert validate(task, res.names).valid and res.report.alternatives == 1
    with pytest.raises(InputError, match="detours"):
        ff_expd.solve(task, model, list(scn.public), alternatives=["detours=maybe"])
