"""FF-EXPD: plans reach the agent's full goal, the cached prefix labelling equals labelling
the whole sequence, and the θ weight makes plans more explicable than FF's."""

from __future__ import annotations

import gc
import json
import random
import subprocess
import sys
from contextlib import nullcontext
from pathlib import Path

import numpy as np
import pytest

from explicable.crf.estimator import LabelModel
from explicable.datasets.rover_human import label_plan
from explicable.domains.rover.scenario import generate_scenario, problem_pddl, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.features import featurizer_for
from explicable.labels.measures import theta
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.search import ff
from explicable.search.common import Node
from explicable.synthesis import beam, estimate, ff_expd, improve, optimal

EXE = str(Path(sys.executable).with_name("explicable"))


@pytest.fixture(scope="module")
def model(rover_model):
    return rover_model


def scenarios(n, seed, max_hidden=6):
    rng = random.Random(seed)
    return [generate_scenario(rng, max_hidden=max_hidden, min_hidden=4) for _ in range(n)]


def test_plans_reach_the_agents_goal(model):
    m, _ = model
    domain = Path(__file__).parents[1] / "src/explicable/domains/rover/domain.pddl"
    for sc in scenarios(6, 1):
        task = scenario_task(sc)
        for weights in (ff_expd.THETA_ONLY, ff_expd.BETA_ONLY):
            res = ff_expd.solve(task, m, public_goal(sc), weights)
            # validated against the scenario's own PDDL problem, goal G' (hidden goals too)
            own = ground_texts(domain.read_text(), problem_pddl(sc, goal="agent"))
            check = validate(own, res.names)
            assert check.valid, check.reason


def test_cached_prefix_scores_equal_labelling_the_whole_sequence(model):
    m, _ = model
    sc = scenarios(1, 2)[0]
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    fz = featurizer_for(task, goal, m.features_)
    plan = ff.solve(task).plan
    # with β in the weights the prefix states keep β's summary; θ only: θ̂ alone
    for weights, measured in (("theta=1,beta=1", 2), ("theta=1", 1)):
        ev = ff_expd.ExpdEvaluator(task, m, goal, weights)
        node = Node(task.init, None, None, 0, 0, ev.root_payload(task.init))
        assert (node.payload.counts is None) == (measured == 1)
        for op in plan[:-1]:
            state = task.apply(node.state, op)
            node = Node(state, node, op, node.g + op.cost, node.depth + 1,
                        ev.child_payload(node, op, state))
            relaxed = ev.relaxation.relaxed_plan(node.state)[1]
            done = node.plan()
            states = fz.states(done)
            items = fz.items(done, states)
            for item in items[1:]:
                item.pop("END", None)
            items += fz.suffix(relaxed)
            full = m.decoder_.measures(items)
            assert np.allclose(ev.measures(node, relaxed)[:measured], full[:measured])
        with pytest.raises(ValueError, match="θ-only") if measured == 1 else nullcontext():
            node.payload.finish(())


@pytest.mark.slow
def test_theta_weight_gives_more_explicable_plans_than_ff(model):
    m, _ = model
    ff_theta, expd_theta = [], []
    for sc in scenarios(20, 3):
        task = scenario_task(sc)
        ff_theta.append(theta(label_plan(sc, ff.solve(task).names)))
        res = ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
        expd_theta.append(theta(label_plan(sc, res.names)))
    assert np.mean(expd_theta) > np.mean(ff_theta) + 0.03


def test_cli_ff_expd(tmp_path, model):
    _, path = model
    sc = scenarios(1, 4)[0]
    domain = Path(__file__).parents[1] / "src/explicable/domains/rover/domain.pddl"
    prob = tmp_path / "p.pddl"
    prob.write_text(problem_pddl(sc, goal="agent"))
    args = [EXE, "plan", str(domain), str(prob), "--planner", "ff-expd", "--model", str(path),
            "--json"]
    for atom in public_goal(sc):
        args += ["--public-goal", atom]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["planner"] == "ff-expd" and out["length"] == len(out["plan"]) > 0
    assert out["h_cost"] == "split" and out["weights"] == ff_expd.DEFAULT_WEIGHTS
    assert out["suffix"] == "rollout" and out["lookahead"] is True
    assert out["policies"] == 1 and out["fallback_lookahead"] is False
    e3 = subprocess.run(args + ["--policies", "2", "--fallback-lookahead"],
                        capture_output=True, text=True, timeout=120)
    assert e3.returncode == 0, e3.stderr
    got = json.loads(e3.stdout)
    assert got["policies"] == 2 and got["fallback_lookahead"] is True
    # E3's whole setting (--detours --improve --optimal) and the beam from the command line:
    # the same plan as the library call
    full = subprocess.run(args + ["--weights", "theta=4,beta=0", "--policies", "2",
                                  "--detours", "--improve", "--beam", "--optimal"],
                          capture_output=True, text=True, timeout=120)
    assert full.returncode == 0, full.stderr
    got = json.loads(full.stdout)
    more = got["beam"] + (got["optimal"] is not None)
    assert got["alternatives"] == 1 + more and len(got["improved"]) == 2 + more
    task = ground_texts(domain.read_text(), prob.read_text())
    lib = ff_expd.solve(task, LabelModel.load(path), public_goal(sc), "theta=4,beta=0", policies=2,
                        alternatives=({**ff_expd.parse_weights("theta=4,beta=0"),
                                       "detours": 1.0},),
                        improve_rounds=improve.ROUNDS, beam_width=beam.WIDTH,
                        optimal_plans=optimal.CAP, optimal_slack=optimal.SLACK)
    assert got["optimal"] == lib.report.optimal
    # the command's guards keep the library's plan unless it has a loop or a removable
    # action, costs too much, or is predicted less explicable than FF's (then FF's plan)
    assert got["plan"] == lib.names or got["stage"] == "ff" or "+tidy" in got["stage"]
    bad = subprocess.run(args + ["--policies", "3"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and "--policies" in bad.stderr
    quick = subprocess.run(args + ["--no-lookahead"], capture_output=True, text=True,
                           timeout=120)
    assert quick.returncode == 0, quick.stderr
    assert json.loads(quick.stdout)["lookahead"] is False
    relaxed = subprocess.run(args + ["--h-cost", "ff"], capture_output=True, text=True,
                             timeout=120)
    assert relaxed.returncode == 0, relaxed.stderr
    got = json.loads(relaxed.stdout)
    assert got["h_cost"] == "ff" and got["suffix"] == "relaxed"  # rollouts need the tables
    assert got["lookahead"] is False
    paper = subprocess.run(args + ["--suffix", "relaxed"], capture_output=True, text=True,
                           timeout=120)
    assert paper.returncode == 0, paper.stderr
    got = json.loads(paper.stdout)
    assert got["h_cost"] == "split" and got["suffix"] == "relaxed"
    bad = subprocess.run(args[:-1] + ["--weights", "theta=x"], capture_output=True, text=True,
                         timeout=120)
    assert bad.returncode == 2 and bad.stderr.startswith("error: ")


def test_split_cost_is_the_exact_public_distance_plus_each_private_goals_exact_extra(model):
    """h_cost = h*_G + w_private · Σ_g (h*_{G+g} − h*_G), checked against the rover's exact
    solver on the states of a plan: ``h*_G`` is the optimal plan length to the public goal,
    ``h*_{G+g}`` to the public goal plus a visit of hidden cell ``g``."""
    from explicable.domains.rover.solver import Solver
    from explicable.domains.rover.state import apply_action, bits, board, initial_state

    m, _ = model
    sc = scenarios(1, 5)[0]
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    ev = ff_expd.ExpdEvaluator(task, m, goal)
    assert ev.h_cost == "split" and ev.public.goal == goal
    assert len(ev.public.private) == len(sc.hidden)
    solver, b = Solver(sc.grid), board(sc.grid)
    plan = ff.solve(task).plan
    state, rs = task.init, initial_state(sc)
    for op in plan:
        h_ff, _, h_ff_public = ev.relaxation.relaxed_plan_split(state, goal)
        p = solver.public_cost(rs)
        assert ev.public.hstar(state) == p
        extra = sum(solver._cost(rs.cell, rs.loaded, rs.resources, rs.empty, rs.unobserved,
                                 1 << c) - p for c in bits(rs.unvisited))
        assert ev.public.cost(state, h_ff, h_ff_public, 1.5) == pytest.approx(p + 1.5 * extra)
        state, rs = task.apply(state, op), apply_action(b, rs, op.name)


def test_split_cost_falls_back_to_the_relaxed_extra():
    """With too many private facts for their own projections, the private part is the
    relaxed plan's extra cost (never negative)."""
    from explicable.heuristics.relaxed import Relaxation

    sc = scenarios(1, 6)[0]
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    old = estimate.MAX_PRIVATE
    try:
        estimate.MAX_PRIVATE = 0
        from explicable.features import featurizer_for
        est = estimate.PublicDistance.create(task, goal, featurizer_for(task, goal).cache)
    finally:
        estimate.MAX_PRIVATE = old
    assert est.private is None
    h_ff, _, h_pub = Relaxation(task).relaxed_plan_split(task.init, goal)
    assert h_ff - h_pub > 0
    assert est.cost(task.init, h_ff, h_pub, 2.0) == est.hstar(task.init) + 2.0 * (h_ff - h_pub)


def test_split_cost_needs_unit_costs(model):
    """A task with non-unit costs (heavy blocks) prices the relaxed completion with h_FF
    (the split estimate counts actions; it guides only the rollouts there); an unknown
    h_cost is an input error."""
    from explicable.datasets.blocks import test_problems
    from explicable.domains.blocks.template import agent_task
    from explicable.errors import InputError

    m, _ = model
    task = agent_task(test_problems()[0].scenario)
    assert any(op.cost != 1 for op in task.operators)
    ev = ff_expd.ExpdEvaluator(task, m, task.goal)
    assert ev.h_cost == "ff" and ev.costs
    assert ff_expd.ExpdEvaluator(task, m, task.goal, suffix="relaxed").public is None
    with pytest.raises(InputError, match="unknown h_cost"):
        ff_expd.ExpdEvaluator(task, m, task.goal, h_cost="magic")


def test_solve_pauses_the_garbage_collector_and_restores_it(model, monkeypatch):
    """FF-EXPD searches with the cyclic collector paused and turns it on again after, also
    when the search fails; a caller that paused it itself keeps it paused."""
    m, _ = model
    sc = scenarios(1, 3)[0]
    task = scenario_task(sc)
    seen = []
    real = ff.solve

    def spy(*args, **kwargs):
        seen.append(gc.isenabled())
        return real(*args, **kwargs)

    monkeypatch.setattr(ff, "solve", spy)
    assert gc.isenabled()
    assert ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY).plan
    assert seen and not any(seen) and gc.isenabled()

    def fail(*args, **kwargs):
        assert not gc.isenabled()
        raise RuntimeError("search failed")

    monkeypatch.setattr(ff, "solve", fail)
    with pytest.raises(RuntimeError):
        ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
    assert gc.isenabled()
    monkeypatch.setattr(ff, "solve", real)
    gc.disable()
    try:
        ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_the_search_pays_for_collecting_its_own_garbage(model, monkeypatch):
    """Before the collector runs again, the young generation is collected once and that
    time is part of the result's time_s (a slow stand-in collection shows it); nothing is
    collected when a caller paused the collector itself."""
    import time

    m, _ = model
    sc = scenarios(1, 3)[0]
    task = scenario_task(sc)
    calls = []
    real = gc.collect

    def slow(generation=2):
        calls.append(generation)
        time.sleep(0.2)
        return real(generation)

    fast = ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
    monkeypatch.setattr(gc, "collect", slow)
    got = ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
    assert calls == [0]
    assert got.names == fast.names
    assert got.time_s >= 0.2 > fast.time_s
    gc.disable()
    try:
        ff_expd.solve(task, m, public_goal(sc), ff_expd.THETA_ONLY)
    finally:
        gc.enable()
    assert calls == [0]
