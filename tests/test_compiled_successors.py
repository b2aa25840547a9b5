"""The compiled successor generation (heuristics/compiled.py: ``Successors``, the kernels
``successors``/``evaluate_rows``) against the Python reference in ``Task`` and
``Relaxation``: the same applicable operators in the same order, the same successor
states (effects, conditional effects, axioms by layer, negated and recursive axioms), the
same relaxed plans and helpful actions; and FF's hill-climbing on the kernels takes the
same nodes, counts and plans as the generic one."""

from __future__ import annotations

import pytest

from explicable.heuristics import relaxed
from explicable.heuristics.relaxed import Relaxation
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.model.task import Task
from explicable.search import ff
from explicable.search.common import Limits, Node
from pddl_cases import COSTS_DOMAIN, ROVER_DOMAIN, costs_problem, rover_problem
from test_compiled_relaxation import walk_states
from test_conditional_effects import LIFT_DOMAIN, lift_problem
from test_negated_axioms import VAULT_DOMAIN, vault_problem

# reachability through a recursive derived predicate (a layer evaluated to a fixpoint)
# and its negation (approximated by the relaxation: reached in every state)
GRAPH_DOMAIN = """
(define (domain graph)
  (:requirements :strips :derived-predicates :negative-preconditions)
  (:predicates (edge ?a ?b) (reach ?a) (start ?a) (bad ?a) (sealed ?a) (spare ?a ?b))
  (:derived (reach ?b) (start ?b))
  (:derived (reach ?b) (exists (?a) (and (reach ?a) (edge ?a ?b))))
  (:action cut :parameters (?a ?b) :precondition (edge ?a ?b)
    :effect (and (not (edge ?a ?b)) (spare ?a ?b)))
  (:action mend :parameters (?a ?b) :precondition (spare ?a ?b)
    :effect (and (edge ?a ?b) (not (spare ?a ?b))))
  (:action seal :parameters (?x) :precondition (and (bad ?x) (not (reach ?x)))
    :effect (sealed ?x)))"""
# the edges run both ways along the node order, so one pass over the layer in any
# axiom order would miss a reachable node
GRAPH_PROBLEM = """(define (problem p) (:domain graph) (:objects n1 n2 n3 n4 n5)
  (:init (start n3) (edge n3 n2) (edge n2 n1) (edge n3 n4) (edge n4 n5) (edge n2 n5)
         (bad n1) (bad n5))
  (:goal (and (sealed n1) (sealed n5) (edge n3 n2))))"""

CASES = {
    "rover": lambda: ground_texts(ROVER_DOMAIN, rover_problem(3, hidden=4)),
    "costs": lambda: ground_texts(COSTS_DOMAIN, costs_problem(
        "(and (on h l1) (on l2 h))", heavy_cost=5)),
    "conditional-effects": lambda: ground_texts(LIFT_DOMAIN, lift_problem(
        [(1, 2), (2, 0), (0, 3), (3, 1)], floors=4)),
    "negated-axioms": lambda: ground_texts(VAULT_DOMAIN, vault_problem(3, 3)),
    "recursive-axioms": lambda: ground_texts(GRAPH_DOMAIN, GRAPH_PROBLEM),
}


def succ_of(task: Task, **kw):
    rel = Relaxation(task, compiled=True, **kw)
    got = rel.successors()
    assert got is not None
    return rel, got


@pytest.mark.parametrize("name", sorted(CASES))
def test_successors_equal_task_apply(name):
    task = CASES[name]()
    if name == "recursive-axioms":
        assert any(rec for _, rec in task.axiom_layers)
    if name == "conditional-effects":
        assert any(op.effects for op in task.operators)
    _, succ = succ_of(task)
    basic = ~task.derived_mask
    moves = derived_changes = 0
    for state in walk_states(task, 80, seed=len(name)):
        ops = list(task.applicable(state))
        assert succ.applicable(state) == [op.index for op in ops]
        kids, keys, rows = succ.successors(state, succ.indices([]), True)
        assert kids == [op.index for op in ops]
        want = [task.apply(state, op) for op in ops]
        assert [succ.apply(state, op.index) for op in ops] == want
        assert keys == [s & basic for s in want]
        moves += len(ops)
        derived_changes += sum((s ^ state) & task.derived_mask != 0 for s in want)
    assert moves > 100
    if task.axioms:
        assert derived_changes > 0   # the walks change derived facts: axioms are checked


@pytest.mark.parametrize("name", sorted(CASES))
def test_evaluated_rows_equal_the_python_relaxation(name):
    task = CASES[name]()
    py = Relaxation(task, plus_one=task.uses_costs, compiled=False)
    _, succ = succ_of(task, plus_one=task.uses_costs)
    checked = 0
    for state in walk_states(task, 60, seed=7):
        ops = list(task.applicable(state))
        if not ops:
            continue
        # the helpful ones first, in the order given, then the others
        first = succ.indices([ops[-1].index])
        kids, keys, rows = succ.successors(state, first, True)
        assert kids[0] == ops[-1].index and sorted(kids) == sorted(op.index for op in ops)
        full = [task.apply(state, task.operators[o]) for o in kids]
        non_goal = [i for i, s in enumerate(full) if not task.is_goal(s)]
        stop = next((i for i, s in enumerate(full) if task.is_goal(s)), None)
        hs, bounds, hidx, states, at_goal = succ.evaluate(rows, list(range(len(kids))),
                                                          float("inf"), False)
        assert at_goal == (stop is not None)
        n = len(kids) if stop is None else stop
        assert len(hs) == n and states == full[:n + at_goal]
        for j in range(n):
            want = py.relaxed_plan_helpful(full[j])
            if want is None:
                assert hs[j] == -1
                continue
            assert hs[j] == want[0]
            assert hidx[bounds[j]:bounds[j + 1]].tolist() == [op.index for op in want[2]]
            checked += 1
        assert set(range(n)) <= set(non_goal)
    assert checked > 50


def test_evaluation_stops_at_the_first_improvement():
    task = CASES["rover"]()
    rel, succ = succ_of(task)
    h0 = rel.relaxed_plan_helpful(task.init)[0]
    kids, keys, rows = succ.successors(task.init, succ.indices([]), True)
    all_h = succ.evaluate(rows, list(range(len(kids))), h0, False)[0]
    better = [j for j, h in enumerate(all_h) if 0 <= h < h0]
    assert better   # some successor improves on the initial state
    hs = succ.evaluate(rows, list(range(len(kids))), h0, True)[0]
    assert hs == all_h[:better[0] + 1]


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("widen,first,order", [(False, True, "depth"), (True, True, "depth"),
                                               (True, False, "depth"), (False, True, "cost"),
                                               (True, True, "cost")])
def test_compiled_hill_climbing_equals_the_generic_one(name, widen, first, order,
                                                       monkeypatch):
    task = CASES[name]()

    def run():
        ev = ff.FFEvaluator(task, Relaxation(task, plus_one=task.uses_costs, compiled=True))
        return ff.solve(task, evaluator=ev, widen=widen, first_improvement=first,
                        fallback="lazy", phase_order=order)

    used = []
    real = relaxed.Relaxation.successors
    with monkeypatch.context() as m:
        m.setattr(relaxed.Relaxation, "successors",
                  lambda self: used.append(real(self)) or used[-1])
        fast = run()
    assert used and used[0] is not None   # the kernels ran the hill-climbing
    with monkeypatch.context() as m:
        m.setattr(relaxed.Relaxation, "successors", lambda self: None)
        slow = run()
    assert (fast.names, fast.expanded, fast.evaluated, fast.cost, fast.solvable,
            fast.info) == (slow.names, slow.expanded, slow.evaluated, slow.cost,
                           slow.solvable, slow.info)
    assert fast.expanded > 1
    if fast.plan is not None:
        assert validate(task, fast.plan).valid


def test_cost_ordered_phases():
    # without action costs the path cost is the depth: the same search
    rover = CASES["rover"]()
    a, b = ff.solve(rover), ff.solve(rover, phase_order="cost")
    assert (a.names, a.expanded, a.evaluated) == (b.names, b.expanded, b.evaluated)
    # with costs a phase takes its cheapest nodes first: the plan stays valid
    task = CASES["costs"]()
    assert task.uses_costs
    res = ff.solve(task, phase_order="cost")
    assert res.plan is not None and validate(task, res.plan).valid
    with pytest.raises(ValueError, match="phase order"):
        ff.solve(task, phase_order="width")


@pytest.mark.parametrize("name", sorted(CASES))
def test_lazy_fallback_on_compiled_successors_equals_python(name):
    task = CASES[name]()
    out = []
    for compiled in (False, True):
        ev = ff.FFEvaluator(task, Relaxation(task, plus_one=task.uses_costs, compiled=True))
        limits = Limits()
        root = Node(task.init, None, None, 0, 0)
        succ = ev.relaxation.successors() if compiled else None
        assert (succ is not None) == compiled
        goal = ff.lazy_greedy_best_first(task, ev, root, limits, successors=succ)
        out.append((None if goal is None else [op.name for op in goal.plan()],
                    limits.expanded, limits.evaluated))
    assert out[0] == out[1] and out[0][0] is not None and out[0][1] > 1
