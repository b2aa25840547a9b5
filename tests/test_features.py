"""Features: the relaxed planning graph, exact distances, plan/progress features, config."""

from __future__ import annotations

import random

import numpy as np
import pytest

from explicable.crf.decode import ModelWeights, ViterbiDecoder
from explicable.domains.rover.scenario import Scenario, generate_scenario, public_goal
from explicable.domains.rover.template import scenario_task
from explicable.errors import InputError
from explicable.features import (
    NOSTATE,
    FeatureConfig,
    Featurizer,
    clear_caches,
    extract_sequence,
    ground_record,
    register_extractor,
    tail_augmenter,
)
from explicable.features.base import FeatureContext
from explicable.features.plan import STATE_ATOMS, STATE_ROWS, StateFeatures
from explicable.heuristics.exact import ExactDistances
from explicable.heuristics.layers import UNREACHED, RelaxedLayers
from explicable.heuristics.relaxed import INF, Relaxation
from explicable.labels.pairs import pair
from explicable.labels.records import Record
from explicable.search.astar import distance
from walks import random_walk

TASKS = ["COLLECT", "STORE", "OBSERVE"]


def _record(sc: Scenario, plan: list[str], rid: str = "r", labels=None) -> Record:
    from explicable.domains.rover.scenario import problem_pddl

    return Record(id=rid, domain="rover", plan=plan, tasks=TASKS, problem=problem_pddl(sc),
                  scenario=sc.to_json(), public_goal=public_goal(sc), labels=labels)


def test_layers_equal_hmax_of_every_fact():
    rng = random.Random(5)
    checked = 0
    for _ in range(6):
        sc = generate_scenario(rng, 3)
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        rl, rel = RelaxedLayers(task, goal), Relaxation(task, unit=True)
        for s in random_walk(task, rng, 8):
            ex = rl.explore(s)
            for f in range(len(task.facts)):
                if rl.relevant >> f & 1:
                    h = rel.hmax(s, goal=1 << f)
                    assert ex.fact_layer[f] == (UNREACHED if h == INF else h)
                    checked += 1
            # the relaxed plan reaches the goal in the relaxation
            reached = s
            for _ in range(len(ex.plan) + 1):
                for a in ex.plan:
                    op = task.operators[a]
                    if reached & op.pre == op.pre:
                        reached |= op.add
            assert reached & goal == goal
    assert checked > 500


def test_exact_distance_equals_the_rover_solver():
    from explicable.domains.rover.solver import Solver
    from explicable.domains.rover.state import apply_action, board, initial_state

    rng = random.Random(11)
    for _ in range(4):
        sc = generate_scenario(rng, 2)
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        ed = ExactDistances(task, goal, RelaxedLayers(task, goal))
        solver, b = Solver(sc.grid), board(sc.grid)
        s, native = task.init, initial_state(sc)
        for _ in range(12):
            assert ed(s) == solver.public_cost(native)
            op = rng.choice(list(task.applicable(s)))
            s, native = task.apply(s, op), apply_action(b, native, op.name)


def test_exact_distance_equals_astar_on_a_small_task():
    sc = Scenario((3, 2), (0, 0), ((2, 0),), ((2, 1),), ((0, 1),))
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    ed = ExactDistances(task, goal, RelaxedLayers(task, goal))
    pub = task.replace(goal=goal)
    for s in random_walk(task, random.Random(1), 4):
        assert ed(s) == distance(pub, s, unit=True)


def test_compressed_exact_distances_equal_the_plain_search():
    """The transport-compressed search gives every state the plain breadth-first
    search's distance: public goals, goals that also fix the rover's cell, sub-goals, and
    roots from another initial state (a build that starts from known states)."""
    rng = random.Random(21)
    checked = 0
    for k in range(24):
        sc = generate_scenario(rng, rng.randint(1, 4))
        task = scenario_task(sc)
        goal = task.goal_from_atoms(public_goal(sc))
        if k % 3 == 1:
            goal |= 1 << task.fact(f"(at l{rng.randrange(16)})")
        elif k % 3 == 2:
            bits = [1 << f for f in range(len(task.facts)) if goal >> f & 1]
            goal = sum(rng.sample(bits, rng.randint(1, len(bits))))
        layers = RelaxedLayers(task, goal)
        fast = ExactDistances(task, goal, layers)
        plain = ExactDistances(task, goal, layers, compress=False)
        assert fast.transport is not None and plain.transport is None
        other = scenario_task(generate_scenario(rng, 2)).init
        for s in random_walk(task, rng, 30) + random_walk(task.replace(init=other), rng, 10):
            assert fast(s) == plain(s)
            checked += 1
    assert checked == 24 * 42
    # with axioms (the blocks world's derived goal) there is no compression
    from explicable.datasets import blocks

    for r in random.Random(2).sample(blocks.generate("train", 0), 3):
        task, goal = ground_record(r)
        layers = RelaxedLayers(task, goal)
        fast = ExactDistances(task, goal, layers)
        assert fast.transport is None
        plain = ExactDistances(task, goal, layers, compress=False)
        for s in random_walk(task, rng, 8):
            assert fast(s) == plain(s)


def test_compressed_exact_distances_with_marker_facts_equal_the_plain_search():
    """Goals with ``visited`` facts (the public goal plus hidden goals, one or several, or
    the agent's whole goal): the moves also set markers, the compressed search still gives
    the plain search's distances, from the initial state and from states on the way, also
    when the rover stands on an unvisited marker cell."""
    from explicable.model.task import iter_bits

    rng = random.Random(5)
    checked = 0
    for k in range(16):
        sc = generate_scenario(rng, rng.randint(1, 5))
        task = scenario_task(sc)
        public = task.goal_from_atoms(public_goal(sc))
        private = list(iter_bits(task.goal & ~public))
        if k % 4 == 0:
            goal = task.goal
        else:
            goal = public | sum(1 << f for f in rng.sample(private, rng.randint(1, len(private))))
        layers = RelaxedLayers(task, goal)
        fast = ExactDistances(task, goal, layers)
        plain = ExactDistances(task, goal, layers, compress=False)
        assert fast.transport is not None and fast.transport.markers
        # seeded with the public goal's distances where the hidden goals are done
        based = ExactDistances(task, goal, layers,
                               base=ExactDistances(task, public, RelaxedLayers(task, public)))
        assert based.base is not None
        states = random_walk(task, rng, 30)
        # the rover on a hidden cell it has not visited (a state no plan reaches)
        cell = sc.hidden[0]
        at = task.fact(f"(at l{cell[1] * sc.grid[0] + cell[0]})")
        s0 = states[0] & ~task.var_masks[task.fact_var[at]] | (1 << at)
        for s in [s0] + states:
            assert fast(s) == plain(s) == based(s)
            checked += 1
    assert checked == 16 * 32


def test_a_hidden_goal_table_from_the_public_graph_equals_its_own_search():
    """The table of the public goal plus one hidden goal, built from the public table's
    graph (one Dijkstra, no search of its own), and the same table derived from the public
    one (:meth:`ExactDistances.with_marker`) give the plain search's distance to every
    state on walks from the initial state and to the rover on the unvisited hidden cell;
    a public table built from two roots is not reused."""
    from explicable.model.task import iter_bits

    rng = random.Random(8)
    checked = 0
    for _ in range(12):
        sc = generate_scenario(rng, rng.randint(1, 5))
        task = scenario_task(sc)
        public = task.goal_from_atoms(public_goal(sc))
        pub = ExactDistances(task, public, RelaxedLayers(task, public))
        assert pub(task.init) is not None
        for f in iter_bits(task.goal & ~public):
            goal = public | (1 << f)
            layers = RelaxedLayers(task, goal)
            plain = ExactDistances(task, goal, layers, compress=False)
            shared = ExactDistances(task, goal, layers, base=pub)
            assert shared._shared_value
            # derived from the public table without a relevance analysis of its own
            derived = ExactDistances.with_marker(pub, f)
            assert derived is not None and derived.relevant == shared.relevant
            assert derived._shared_value == shared._shared_value

            def no_search(*args):
                raise AssertionError("searched")

            shared._build_compressed = no_search  # the first build is the shared one
            assert shared(task.init) == plain(task.init)
            del shared._build_compressed
            states = random_walk(task, rng, 30)
            at = task.fact(task.facts[f].replace("visited", "at"))  # its cell
            s0 = states[0] & ~task.var_masks[task.fact_var[at]] | (1 << at)
            for s in states + [s0]:
                assert shared(s) == plain(s) == derived(s)
                checked += 1
    assert checked > 12 * 31
    # not for a fact that is not such a marker (a public goal fact, an atom of the cell)
    assert ExactDistances.with_marker(pub, next(iter_bits(public))) is None
    assert ExactDistances.with_marker(pub, task.fact("(at l0)")) is None
    # the public table extended from another root: its graph is gone, the search is used
    other = scenario_task(generate_scenario(rng, 2)).init
    pub(other)
    assert pub._graph is None
    goal = public | (1 << next(iter_bits(task.goal & ~public)))
    late = ExactDistances(task, goal, RelaxedLayers(task, goal), base=pub)
    assert late(task.init) == plain_distance(task, goal, task.init)


def plain_distance(task, goal, state):
    """``h*`` of one state by the plain search."""
    return ExactDistances(task, goal, RelaxedLayers(task, goal), compress=False)(state)


def test_rover_record_task_equals_the_scenario_task():
    import dataclasses
    import json

    from explicable.features.grounding import rover_task as _rover_task

    rng = random.Random(6)
    for _ in range(20):
        sc = generate_scenario(rng, rng.randint(1, 6))
        want = scenario_task(sc)
        got = _rover_task(json.dumps(sc.to_json(), sort_keys=True))
        for f in dataclasses.fields(want):
            assert getattr(got, f.name) == getattr(want, f.name), f.name


def test_clearing_problem_caches_keeps_the_operator_caches():
    from explicable.features import task_cache
    from explicable.features.plan import ACTION_ITEMS, STATE_ATOMS
    from explicable.features.progress import GOAL_MODELS
    from explicable.search import ff

    sc = generate_scenario(random.Random(9), 3)
    task = scenario_task(sc)
    rec = _record(sc, [o.name for o in ff.solve(task).plan])
    items = extract_sequence(rec)
    cache = task_cache(task)  # the record's task shares the template's operators
    assert all(s in cache for s in (ACTION_ITEMS, STATE_ATOMS, GOAL_MODELS))
    clear_caches(problems_only=True)
    assert ACTION_ITEMS in cache and STATE_ATOMS in cache and GOAL_MODELS not in cache
    assert extract_sequence(rec) == items
    clear_caches()
    assert task_cache(task) is not cache
    assert extract_sequence(rec) == items


def test_hand_computed_progress_features():
    # 4x4 grid, rover at (0,0), one observation cell at (2,0), one resource at (0,3),
    # one storage at (3,3)
    sc = Scenario((4, 4), (0, 0), ((0, 3),), ((3, 3),), ((2, 0),))
    rec = _record(sc, ["(navigate l0 l1)", "(navigate l1 l2)", "(observe l2)",
                       "(navigate l2 l1)"])
    items = extract_sequence(rec, "plan,progress")
    assert len(items) == 5
    a0, a1, a2, a3, a4 = items
    assert a0["START"] == 1.0 and "near1=observe" in a0 and "nd1=2" in a0
    assert {"a=navigate", "a0=l0", "a1=l1", "a.0=navigate:l0", "s=(at l1)"} <= set(a1)
    assert {"h*=dec", "appr=observe", "apprN=yes", "near0=observe", "aim=load"} <= set(a1)
    assert "s=(at l0)" not in a1 and "s=(visited l1)" in a1
    assert {"a=observe", "ach:observed", "h*=dec", "g:observed=done", "near1=load"} <= set(a3)
    # after observing, moving back west approaches the resource at (0,3) (5 -> 4 moves)
    assert "appr=load" in a4 and "END" in a4


def test_config_parse_and_json():
    c = FeatureConfig.parse("plan, progress,plan")
    assert c.families == ("plan", "progress") and str(c) == "plan,progress"
    assert FeatureConfig.from_json(c.to_json()) == c
    assert c.extractor_names() == ["plan.action", "plan.state", "progress"]
    with pytest.raises(InputError, match="unknown feature family"):
        FeatureConfig.parse("plan,nosuch")
    with pytest.raises(InputError):
        FeatureConfig.parse(" , ")


def test_suffix_items_are_the_state_free_subset():
    sc = generate_scenario(random.Random(2), 2)
    task = scenario_task(sc)
    goal = task.goal_from_atoms(public_goal(sc))
    from explicable.search import ff

    ops = ff.solve(task).plan
    fz = Featurizer(task, goal, "plan,progress")
    states = fz.states(ops)
    full = fz.items(ops, states)
    t = 4
    mixed = fz.items(ops, states[: t + 1])
    assert mixed[: t + 1] == full[: t + 1]
    suffix = fz.suffix(ops)
    assert mixed[t + 1:] == suffix[t:]
    for item in suffix:
        assert item[NOSTATE] == 1.0
        assert all(k.startswith(("a=", "a0=", "a1=", "a.", "END", NOSTATE)) for k in item)
    assert "END" in suffix[-1] and "END" not in fz.suffix(ops, end=False)[-1]
    # incremental items agree with the whole sequence
    assert fz.first() == full[0]
    assert fz.step(ops[0], states[0], states[1]) == full[1]


def test_tail_augmenter_is_seeded_and_state_free_at_the_tail():
    from explicable.search import ff

    sc = generate_scenario(random.Random(3), 2)
    plan = [o.name for o in ff.solve(scenario_task(sc)).plan]
    labels = [pair("START")] + [pair() for _ in plan]
    rec = _record(sc, plan, labels=labels)
    items = extract_sequence(rec)
    aug = tail_augmenter("plan,progress", copies=2, seed=1)
    out1 = list(aug(rec, items, labels))
    out2 = list(aug(rec, items, labels))
    assert out1 == out2 and len(out1) == 2
    for x, y in out1:
        assert len(x) == len(items) and y == labels
        k = sum(NOSTATE in it for it in x)
        assert 1 <= k <= len(plan)
        assert x[: len(x) - k] == items[: len(x) - k]
        assert all(NOSTATE in it for it in x[len(x) - k:])


def test_plugin_extractor():
    class Count:
        name = "test.count"
        needs_state = False

        def extract(self, context):
            return [{"count": float(i)} for i in range(context.n_items)]

    register_extractor("test.count", Count, "interaction")
    sc = generate_scenario(random.Random(4), 1)
    rec = _record(sc, [])
    assert extract_sequence(rec, "interaction") == [{"count": 0.0}]
    assert FeatureConfig.parse("plan,test.count").extractor_names()[-1] == "test.count"


def test_bad_plan_names_the_record_and_step():
    sc = Scenario((4, 4), (0, 0), ((0, 3),), ((3, 3),), ((2, 0),))
    with pytest.raises(InputError, match=r"record 'r': step 2"):
        extract_sequence(_record(sc, ["(navigate l0 l1)", "(load l1)"]))


def test_state_feature_scores_are_the_unpacked_atoms_product():
    """``plan.state``'s step scores of a state are bit for bit the product of its unpacked
    atom bits with the per-bit rows (what they were before the gather of byte rows), and
    the scores of its atoms' item up to the order of the sum."""
    rng = random.Random(4)
    sc = generate_scenario(rng, 3)
    task = scenario_task(sc)
    clear_caches()
    fz = Featurizer(task, task.goal, "plan")
    mask, names = fz.cache.get(STATE_ATOMS)
    attrs = {name: i for i, name in enumerate(sorted(names.values()))}
    gen = np.random.default_rng(5)
    weights = ModelWeights(("a", "b", "c"), attrs, gen.normal(size=(len(attrs), 3)),
                           gen.normal(size=(3, 3)))
    dec = ViterbiDecoder(weights)
    ex = StateFeatures()
    for s in random_walk(task, rng, 40):
        op = next(iter(task.applicable(s)))
        after = task.apply(s, op)
        got = ex.step_scores(FeatureContext(task, task.goal, [op], [s, after], fz.cache), dec)
        _, rows, _, n_bytes, _ = fz.cache.get(STATE_ROWS)[id(dec)]
        bits = np.unpackbits(np.frombuffer((after & mask).to_bytes(n_bytes, "little"), np.uint8),
                             bitorder="little")
        assert got.tobytes() == (bits @ rows).tobytes()
        item = ex.extract(FeatureContext(task, task.goal, [], [after], fz.cache))[0]
        assert np.allclose(got, dec.item_scores(item), atol=1e-12)
