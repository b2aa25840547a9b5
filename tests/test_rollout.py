"""Rollouts, FF-EXPD's default completion of ``π̄``: real plans to the agent's goal down
the exact tables (optimal with one hidden goal, checked against the rover's exact solver),
labelled incrementally with the same result as labelling the whole plan, and helpful
actions that lower the exact estimate."""

from __future__ import annotations

import random

import numpy as np
import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover import generate
from explicable.domains.rover.scenario import generate_scenario, public_goal
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import apply_action, bits, board, initial_state
from explicable.domains.rover.template import scenario_task
from explicable.errors import InputError
from explicable.features import featurizer_for, tail_augmenter
from explicable.search import ff
from explicable.search.common import Node
from explicable.synthesis import ff_expd


@pytest.fixture(scope="module")
def model():
    m = LabelModel(cv=False, seed=0)
    m.fit(generate(150, max_hidden=3, seed=22), augment=tail_augmenter(copies=1))
    return m


def scenarios(n, seed, hidden):
    rng = random.Random(seed)
    return [generate_scenario(rng, max_hidden=hidden[1], min_hidden=hidden[0])
            for _ in range(n)]


def evaluator(model, sc, **kw):
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    return task, goal, ff_expd.ExpdEvaluator(task, model, goal, **kw)


def plan_states(task, sc):
    """(state, rover solver state) after each step of FF's plan, the initial ones first."""
    b = board(sc.grid)
    state, rs = task.init, initial_state(sc)
    out = [(state, rs)]
    for op in ff.solve(task).plan[:-1]:
        state, rs = task.apply(state, op), apply_action(b, rs, op.name)
        out.append((state, rs))
    return out


def checked_rollout(task, rollouts, state):
    """The rollout's operators from ``state``, checked: as many as its length, each
    applicable in turn, ending at a goal state."""
    length, _ = rollouts.get(state)
    ops = rollouts.plan(state)
    assert len(ops) == length
    s = state
    for op in ops:
        assert s & op.pre == op.pre, op.name
        s = task.apply(s, op)
    assert task.is_goal(s)
    return ops


def agent_cost(solver, rs, mask):
    return solver._cost(rs.cell, rs.loaded, rs.resources, rs.empty, rs.unobserved, mask)


def test_rollouts_are_plans_to_the_agents_goal_optimal_with_one_hidden_goal(model):
    for hidden in ((1, 1), (3, 6)):
        for sc in scenarios(4, 30 + hidden[0], hidden):
            task, _, ev = evaluator(model, sc)
            assert ev.suffix == "rollout"
            solver = Solver(sc.grid)
            for state, rs in plan_states(task, sc):
                length = len(checked_rollout(task, ev.rollouts, state))
                best = agent_cost(solver, rs, rs.unvisited)
                if hidden == (1, 1):
                    assert length == best
                else:
                    assert length >= best


def test_estimate_is_the_split_cost_and_helpful_actions_lower_it(model):
    sc = scenarios(1, 40, (3, 5))[0]
    task, _, ev = evaluator(model, sc)
    ro, solver = ev.rollouts, Solver(sc.grid)
    for state, rs in plan_states(task, sc):
        p = solver.public_cost(rs)
        extra = sum(agent_cost(solver, rs, 1 << c) - p for c in bits(rs.unvisited))
        assert ro.estimate(state) == (p + extra, p)
        here = ro.estimate(state)
        for op in ro.helpful(state):
            assert ro.estimate(task.apply(state, op)) < here
        lowering = [op for op in task.applicable(state)
                    if ro.estimate(task.apply(state, op)) < here]
        assert ro.helpful(state) == lowering


def test_rollout_labelling_equals_labelling_the_whole_plan(model):
    """θ̂, β̂ of a node from its prefix state and the rollout's messages equal the model's
    labelling of the complete plan (plan so far + rollout, every feature)."""
    for sc in scenarios(3, 50, (2, 5)):
        task, goal, ev = evaluator(model, sc, lookahead=False, weights="theta=1")
        fz = featurizer_for(task, goal, model.features_)
        node = Node(task.init, None, None, 0, 0, ev.root_payload(task.init))
        checked = 0
        for op in ff.solve(task).plan[:-1]:
            state = task.apply(node.state, op)
            node = Node(state, node, op, node.g + op.cost, node.depth + 1,
                        ev.child_payload(node, op, state))
            _, messages = ev.rollouts.get(state)
            whole = node.plan() + ev.rollouts.plan(state)
            want = model.decoder_.measures(fz.plan_items(whole))
            # θ only: the prefix state keeps no β summary, the messages count θ
            assert node.payload.finish_theta(messages) == pytest.approx(want[0])
            prefix = fz.plan_items(node.plan())  # β too, from a prefix state that has it
            for item in prefix[1:]:
                item.pop("END", None)
            assert np.allclose(model.decoder_.prefix(prefix).finish_messages(messages), want)
            h, _ = ev.evaluate(node)
            n = len(whole)
            assert h == pytest.approx(len(whole) - node.depth + (1 - want[0]) * n)
            checked += 1
        assert checked > 5


def test_lookahead_is_the_best_of_the_node_and_its_helpful_children(model):
    """With the lookahead, a node's ``h`` is the least of its own and, over its helpful
    actions, the step's cost plus the child's ``h`` without lookahead (a child at the goal:
    the plan ending there); it lowers some nodes' ``h``, and the complete fallback search
    turns it off."""
    lowered = 0
    for sc in scenarios(4, 70, (3, 6)):
        task, goal, ev = evaluator(model, sc)
        _, _, plain = evaluator(model, sc, lookahead=False)
        fz = featurizer_for(task, goal, model.features_)
        w = ev.weights["theta"]
        node = Node(task.init, None, None, 0, 0, ev.root_payload(task.init))
        for op in ff.solve(task).plan[:-1]:
            h, helpful_ops = ev.evaluate(node)
            h_plain, plain_ops = plain.evaluate(node)
            assert [o.index for o in helpful_ops] == [o.index for o in plain_ops]
            children = [h_plain]
            for o in helpful_ops:
                state = task.apply(node.state, o)
                if task.is_goal(state):
                    whole = node.plan() + [o]
                    theta_hat = model.decoder_.measures(fz.plan_items(whole))[0]
                    children.append(1 + w * (1 - theta_hat) * len(whole))
                else:
                    child = Node(state, node, o, node.g + 1, node.depth + 1,
                                 plain.child_payload(node, o, state))
                    children.append(1 + plain.evaluate(child)[0])
            assert h == pytest.approx(min(children))
            lowered += h < h_plain - 1e-9
            state = task.apply(node.state, op)
            node = Node(state, node, op, node.g + 1, node.depth + 1,
                        ev.child_payload(node, op, state))
        ev.on_fallback()
        assert ev.evaluate(node)[0] == pytest.approx(plain.evaluate(node)[0])
    assert lowered > 0


def test_two_policies_score_a_node_by_the_better_completion(model):
    """With ``policies=2`` a node's own ``h`` is the least over two rollouts that break the
    last ties in opposite operator orders: both are plans to the agent's goal, they differ
    on some nodes, they share the estimates and label scores; the lookahead's children use
    the first policy. ``fallback_lookahead`` keeps the lookahead past ``on_fallback()``."""
    differ = failed = 0
    for sc in scenarios(4, 71, (3, 6)):
        task, goal, ev = evaluator(model, sc, lookahead=False, policies=2)
        _, _, one = evaluator(model, sc, lookahead=False)
        (rev,) = ev.others
        assert rev.reverse and rev.rows is ev.rollouts.rows
        assert rev._estimates is ev.rollouts._estimates
        node = Node(task.init, None, None, 0, 0, ev.root_payload(task.init))
        for op in ff.solve(task).plan[:-1]:
            h, _ = ev.evaluate(node)
            h_one, _ = one.evaluate(node)
            got, first = rev.get(node.state), ev.rollouts.get(node.state)
            if got is None or first is None:  # a descent failed (no new successor)
                failed += 1
            else:
                assert h == pytest.approx(
                    min(h_one, ev._rollout_h(node.payload, node.depth, got)))
                plan = rev.plan(node.state)
                state = node.state
                for o in plan:
                    assert state & o.pre == o.pre
                    state = task.apply(state, o)
                assert task.is_goal(state)
                differ += [o.index for o in plan] != [o.index for o in
                                                      ev.rollouts.plan(node.state)]
            state = task.apply(node.state, op)
            node = Node(state, node, op, node.g + 1, node.depth + 1,
                        ev.child_payload(node, op, state))
    assert differ > 0 and failed < differ
    task, goal, ev = evaluator(model, sc, policies=2, fallback_lookahead=True)
    ev.on_fallback()
    assert ev.lookahead and ev.policies == 2
    with pytest.raises(InputError, match="policies"):
        evaluator(model, sc, policies=3)


def test_relaxed_suffix_and_fallbacks(model):
    """``suffix="relaxed"`` is the paper's π̄; tasks without the split estimate
    (``h_cost="ff"``) fall back to it; an unknown suffix is an input error."""
    from explicable.datasets.blocks import test_problems
    from explicable.domains.blocks.template import agent_task

    sc = scenarios(1, 60, (2, 4))[0]
    _, _, ev = evaluator(model, sc, suffix="relaxed")
    assert ev.rollouts is None and ev.suffix == "relaxed"
    _, _, ev = evaluator(model, sc, h_cost="ff")
    assert ev.rollouts is None and ev.suffix == "relaxed"
    blocks = agent_task(test_problems()[0].scenario)
    # action costs: rollouts down the unit-cost tables, priced in the agent's costs
    assert ff_expd.ExpdEvaluator(blocks, model, blocks.goal).suffix == "rollout"
    assert ff_expd.ExpdEvaluator(blocks, model, blocks.goal, suffix="relaxed").public is None
    with pytest.raises(InputError, match="unknown suffix"):
        evaluator(model, sc, suffix="magic")
    task = scenario_task(sc)
    res = ff_expd.solve(task, model, public_goal(sc), suffix="relaxed")
    assert res.report.suffix == "relaxed" and res.plan is not None


def test_step_scores_equal_the_scores_of_the_whole_step_item(model, monkeypatch):
    """The per-extractor fast path (kept scores of ``plan.action`` by name, ``plan.state``
    per atom, ``progress`` per step key) gives the label scores of the step's item, also
    when the states are new, and an extractor without a fast path adds its features'."""
    from explicable.features import Featurizer, base

    class Echo:  # a plug-in without ``step_scores``: a feature the model knows from progress
        name = "test.echo"
        needs_state = False

        def extract(self, context):
            return [{"h*=dec": 1.0} for _ in range(len(context.ops) + 1)]

    monkeypatch.setitem(base._REGISTRY, "test.echo", Echo)  # registered for this test
    dec = model.decoder_
    rng = random.Random(4)
    checked = 0
    for sc in scenarios(6, 61, (1, 6)):
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        for config in (model.features_, "plan.action,test.echo"):
            fz = Featurizer(task, goal, config)
            state = task.init
            for _ in range(25):
                op = rng.choice(list(task.applicable(state)))
                after = task.apply(state, op)
                want = dec.item_scores(fz.step(op, state, after))
                assert np.allclose(fz.step_scores(op, state, after, dec), want, atol=1e-9)
                state = after
                checked += 1
    assert checked == 6 * 2 * 25
    assert any(k[0] == "progress" for k in dec.memo if isinstance(k, tuple))


def test_a_private_weight_serves_the_hidden_goal_first_where_the_sum_does_not(model):
    """By hand, a 4 × 1 corridor: the rover at l1, the cell l2 to observe, the hidden cell
    l0. From l1, h*_G = 2 (move, observe) and h*_{G+g} = 4, so both moves have the estimate
    3: to l0 (h*_G 3, no extra left), to l2 (h*_G 1, extra 2). λ = 1 takes the lower h*_G
    (observe first, then l0); λ = 3 weighs the extra at 6 and turns to l0 first. Both are
    optimal 4-action plans."""
    from explicable.domains.rover.scenario import Scenario
    from explicable.synthesis.rollout import Rollouts

    sc = Scenario.from_json({"grid": [4, 1], "rover": [1, 0], "resources": [],
                             "storages": [], "observations": [[2, 0]], "hidden": [[0, 0]]})
    task, _, ev = evaluator(model, sc)
    names = [op.name for op in ev.rollouts.plan(task.init)]
    assert names == ["(navigate l1 l2)", "(observe l2)", "(navigate l2 l1)",
                     "(navigate l1 l0)"]
    heavy = Rollouts(task, ev.public, ev.featurizer, ev.decoder, share=ev.rollouts,
                     private_weight=3.0)
    assert [op.name for op in heavy.plan(task.init)] == [
        "(navigate l1 l0)", "(navigate l0 l1)", "(navigate l1 l2)", "(observe l2)"]
    assert heavy.get(task.init)[0] == 4 == ev.rollouts.get(task.init)[0]
    # the shared tables are the same; each policy keeps its own rollouts
    assert heavy.estimate(task.init) == ev.rollouts.estimate(task.init) == (4, 2)


def test_the_improvements_policies_are_plans_and_differ_in_their_order(model):
    """Every policy of the improvement (the search's two and a λ = 3 pair) gives plans to
    the agent's goal from every state of FF's plan; and on
    problems with several hidden goals some λ = 3 rollout is not the λ = 1 one."""
    differ = 0
    for sc in scenarios(4, 51, (3, 6)):
        task, _, ev = evaluator(model, sc, policies=2)
        policies = ev.improvement_policies((3.0,))
        assert len(policies) == 4 and policies[:2] == [ev.rollouts, *ev.others]
        assert ev.improvement_policies((3.0,))[2:] == policies[2:]  # kept, not rebuilt
        for state, _ in plan_states(task, sc):
            plans = []
            for ro in policies:
                plans.append([op.index for op in checked_rollout(task, ro, state)])
            differ += plans[2] != plans[0]
    assert differ
