"""The numba kernels of the delete relaxation (heuristics/compiled.py) against the
pure-Python loops of ``Relaxation``: the same h^max, h^add, relaxed plans (cost and
actions in order), split costs and helpful actions on generated states of small domains
with action costs (the bucket queue and, with costs above ``LARGE_COST``, the heap),
conditional effects and negated axioms; and FF's plans valid and the same either way."""

from __future__ import annotations

import random

import pytest

from explicable.heuristics import relaxed
from explicable.heuristics.index import relaxation_index
from explicable.heuristics.relaxed import Relaxation, helpful
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.model.task import Task
from explicable.search import ff
from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem
from test_conditional_effects import LIFT_DOMAIN, lift_problem
from test_negated_axioms import VAULT_DOMAIN, vault_problem

CASES = {
    "rover": lambda: ground_texts(ROVER_DOMAIN, rover_problem(3, hidden=4)),
    "costs": lambda: ground_texts(COSTS_DOMAIN, costs_problem(
        "(and (on h l1) (on l2 h))", heavy_cost=5)),
    "large-costs": lambda: ground_texts(COSTS_DOMAIN, costs_problem(
        "(and (on h l1) (on l2 h))", heavy_cost=500)),
    "conditional-effects": lambda: ground_texts(LIFT_DOMAIN, lift_problem(
        [(1, 2), (2, 0), (0, 3), (3, 1)], floors=4)),
    "negated-axioms": lambda: ground_texts(VAULT_DOMAIN, vault_problem(3, 3)),
}


def walk_states(task: Task, n: int, seed: int) -> list[int]:
    """``n`` states of random walks from the initial state (restarting at dead ends)."""
    rng = random.Random(seed)
    states, s = [], task.init
    for _ in range(n):
        states.append(s)
        ops = list(task.applicable(s))
        s = task.apply(s, rng.choice(ops)) if ops and rng.random() < 0.9 else task.init
    return states


def values(rel: Relaxation, state: int, task: Task) -> tuple:
    part = task.goal & -task.goal          # the lowest goal fact
    rest = task.goal ^ part or task.goal
    return (rel.hmax(state), rel.hmax(state, rest), rel.hadd(state),
            rel.relaxed_plan(state), rel.relaxed_plan(state, rest),
            rel.relaxed_plan_split(state, part), rel.relaxed_plan_helpful(state))


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("unit,plus_one", [(False, False), (False, True), (True, False)])
def test_kernels_equal_python(name, unit, plus_one):
    task = CASES[name]()
    py = Relaxation(task, unit=unit, plus_one=plus_one, compiled=False)
    nb = Relaxation(task, unit=unit, plus_one=plus_one, compiled=True)
    assert py.kernels is None and nb.kernels is not None
    if name == "large-costs" and not unit:
        assert nb.kernels.use_heap     # the heap path is the one checked here
    if name == "negated-axioms":
        assert relaxation_index(task).negated
    if name == "conditional-effects":
        assert any(op.effects for op in task.operators)
    checked = plans = 0
    for state in walk_states(task, 120, seed=len(name)):
        a, b = values(py, state, task), values(nb, state, task)
        assert a == b, (name, task.fact_names(state))
        assert [type(x) for x in a] == [type(x) for x in b]   # ints stay ints, floats floats
        checked += 1
        plans += a[3] is not None and len(a[3][1]) > 0
        if a[6] is not None:
            assert a[6][2] == helpful(state, a[6][1])
    assert checked == 120 and plans > 10   # the walks reach states with real relaxed plans


def test_goal_states_agree():
    task = CASES["negated-axioms"]()
    py, nb = Relaxation(task, compiled=False), Relaxation(task, compiled=True)
    plan = ff.solve(task).plan
    goal_state = task.init
    for op in plan:
        goal_state = task.apply(goal_state, op)
    assert task.is_goal(goal_state)
    for rel in (py, nb):
        assert rel.relaxed_plan(goal_state) == (0.0, [])
        assert rel.hadd(goal_state) == 0 == rel.hmax(goal_state)


def test_bucket_overflow_retries_with_more_buckets():
    task = CASES["rover"]()
    py = Relaxation(task, compiled=False)
    nb = Relaxation(task, compiled=True)
    nb.kernels.n_slots = 1          # every h^add above 0 overflows the first try
    for state in walk_states(task, 30, seed=7):
        assert values(py, state, task) == values(nb, state, task)
    assert nb.kernels.n_slots > 1


def test_switches_to_kernels_after_python_time(monkeypatch):
    task = CASES["rover"]()
    monkeypatch.setattr(relaxed, "SWITCH_SECONDS", 0.0)
    monkeypatch.setattr(relaxed, "_compiled", None)
    rel = Relaxation(task)
    assert rel.kernels is None
    expected = Relaxation(task, compiled=False).relaxed_plan(task.init)
    assert rel.relaxed_plan(task.init) == expected
    assert rel.kernels is not None       # switched on the first evaluation
    # below the size where the kernels pay off, a relaxation stays with Python
    monkeypatch.setattr(relaxed, "COMPILED_MIN_SIZE", 10**9)
    small = Relaxation(task)
    small.relaxed_plan(task.init)
    assert small.kernels is None


@pytest.mark.parametrize("name", sorted(CASES))
def test_ff_plans_valid_and_same_with_kernels(name):
    task = CASES[name]()
    plans = []
    for compiled in (False, True):
        rel = Relaxation(task, plus_one=task.uses_costs, compiled=compiled)
        res = ff.solve(task, evaluator=ff.FFEvaluator(task, rel), fallback="lazy",
                       widen=relaxation_index(task).negated)
        assert res.plan is not None
        assert validate(task, res.plan).valid
        assert res.cost == task.plan_cost(res.plan)
        plans.append(([op.name for op in res.plan], res.expanded, res.evaluated))
    assert plans[0] == plans[1]


def test_applicable_is_every_operator_whose_precondition_holds():
    for name, make in CASES.items():
        task = make()
        for state in walk_states(task, 40, seed=3):
            got = [op.index for op in task.applicable(state)]
            assert len(got) == len(set(got)), name
            assert sorted(got) == [op.index for op in task.operators
                                   if state & op.pre == op.pre], name


def test_axiom_layers_one_pass_equals_fixpoint():
    """Task.evaluate_axioms takes a layer in one pass when no body mentions the layer's
    own heads; the result is the layer-by-layer fixpoint either way."""
    from explicable.domains.blocks.template import template_task

    def derived_mask(task: Task) -> int:
        return sum(task.var_masks[v] for v in task.derived_vars)

    def layers(task: Task) -> list[list]:
        return [[ax for ax in task.axioms if ax.layer == k]
                for k in sorted({ax.layer for ax in task.axioms})]

    def recursive(task: Task) -> list[bool]:
        out = []
        for layer in layers(task):
            heads = sum({task.var_masks[task.fact_var[ax.effect.bit_length() - 1]]
                         for ax in layer})
            out.append(any(ax.condition & heads for ax in layer))
        return out

    def fixpoint(task: Task, state: int) -> int:
        state = (state & ~derived_mask(task)) | task.derived_defaults
        for layer in layers(task):
            changed = True
            while changed:
                changed = False
                for ax in layer:
                    if state & ax.condition == ax.condition and not state & ax.effect:
                        state = (state & ~ax.clear) | ax.effect
                        changed = True
        return state

    vault = CASES["negated-axioms"]()
    blocks = template_task(("b1", "b2", "b3", "b4"), 3)
    assert not any(recursive(vault)) and all(recursive(blocks))   # both ways are checked
    for task in (vault, blocks):
        rng = random.Random(5)
        for state in walk_states(task, 60, seed=5):
            flipped = state ^ rng.getrandbits(len(task.facts)) & derived_mask(task)
            assert task.evaluate_axioms(flipped) == fixpoint(task, flipped)
