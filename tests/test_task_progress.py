"""The ``progress.tasks`` features (exact distance to each goal group): they agree with the
model-based human's per-task distances on generated E7 plans, a hand-checked warehouse
example, the size limit that declines a table, and the step-score fast path."""

from __future__ import annotations

import random

import pytest

from explicable.datasets import errands as ds
from explicable.domains import errands
from explicable.domains.errands import Scenario
from explicable.features import extract_sequence, featurizer_for
from explicable.features.base import FeatureContext
from explicable.features.grounding import ground_record
from explicable.features.task_progress import TaskProgressFeatures, table_sizes


def _value(item: dict, prefix: str) -> str:
    (key,) = [k for k in item if k.startswith(prefix)]
    return key[len(prefix):]


def _task(group: str, domain: str) -> str | None:
    return errands.domain_module(domain).TASK_OF.get(group)


@pytest.mark.parametrize("domain", errands.NAMES)
def test_the_features_agree_with_the_model_based_humans_labels(domain):
    """Where the human explains an action, the groups whose exact distance fell are its
    current label and the nearest unfinished group its next label (spec 3.4): the features
    carry what the labels are made of."""
    checked = 0
    for rec in ds.generate(domain, 6, max_hidden=3, seed=5):
        items = extract_sequence(rec, "progress.tasks")
        labels = rec.labels
        near0 = _value(items[0], "tnear1=")
        nxt0 = labels[0].next
        if near0 in ("tie", "none"):
            assert nxt0 == frozenset()
        else:
            assert nxt0 == {_task(near0, domain)}
        for item, lab in zip(items[1:], labels[1:], strict=True):
            if not lab.current:
                continue
            fell = _value(item, "tfell=")
            assert lab.current == {_task(g, domain) for g in fell.split("+")}, (rec.id, item)
            near = _value(item, "tnear1=")
            want = frozenset() if near in ("tie", "none") else {_task(near, domain)}
            assert lab.next == want, (rec.id, item)
            checked += 1
    assert checked > 20


def _warehouse() -> Scenario:
    # a line of bays b00-b10-b20 (b00 a dock); carrier c1 at b10; p1 waits at b20 to be
    # shipped, p2 at the dock b00 to be stowed on b20
    static = ["(dock b00)", "(link b00 b10)", "(link b10 b00)", "(link b10 b20)",
              "(link b20 b10)", "(shelf-of p2 b20)"]
    return Scenario("warehouse", {"bay": ("b00", "b10", "b20"), "carrier": ("c1",),
                                  "package": ("p1", "p2")},
                    ("(carrier-at c1 b10)", "(pkg-at p1 b20)", "(pkg-at p2 b00)"),
                    tuple(static), ("(shipped p1)", "(stowed p2)"))


def test_a_hand_checked_warehouse_plan():
    scn = _warehouse()
    # d(shipped) from the start: drive to b20, lift, drive, drive, ship = 5;
    # d(stowed): drive to b00, lift, drive, drive, stow = 5 -> a tie at a_0
    plan = ["(drive c1 b10 b20)", "(lift c1 p1 b20)", "(drive c1 b20 b10)",
            "(drive c1 b10 b00)", "(ship c1 p1 b00)"]
    items = extract_sequence(ds.make_record("w", scn, plan), "progress.tasks")
    assert _value(items[0], "tnear1=") == "tie"
    # driving to b20: shipped 5 -> 4, stowed 5 -> 6; nearest after: shipped
    assert items[1]["tg:shipped=dec"] == 1.0 and items[1]["tg:stowed=inc"] == 1.0
    assert _value(items[1], "tfell=") == "shipped" and _value(items[1], "tnear1=") == "shipped"
    # shipping p1 finishes its group: the nearest unfinished one is stowed
    assert _value(items[5], "tnear1=") == "stowed" and _value(items[5], "tfell=") == "shipped"


def test_a_table_above_the_size_limit_is_declined_and_gives_no_features():
    scn = errands.generate("warehouse", random.Random(3), 3)
    task = ds.agent_task(scn)
    goal = task.goal_from_atoms(scn.public)
    sizes = table_sizes(task, goal)
    assert set(sizes) == {"shipped", "stowed"} and all(n and n > 1 for n in sizes.values())
    assert table_sizes(task, goal, max_states=1) == {"shipped": None, "stowed": None}
    rec = ds.make_record("w", scn, ds.varied_plan(task, random.Random(0)))
    rtask, rgoal = ground_record(rec)
    ops = [rtask.operator(a) for a in rec.plan]
    fz = featurizer_for(rtask, rgoal, "progress.tasks")
    ctx = FeatureContext(rtask, rgoal, ops, fz.states(ops), fz.cache)
    small = TaskProgressFeatures(max_states=1).extract(ctx)
    full = TaskProgressFeatures().extract(ctx)
    assert len(small) == len(full) == len(ops) + 1
    assert not any(k.startswith("tg:") or k.startswith("x:h*") for it in small for k in it)
    assert all(_value(it, "tnear1=") == "unknown" for it in small)
    assert any(k.startswith("tg:") for it in full for k in it)


def test_step_scores_equal_the_scores_of_the_items():
    """FF-EXPD's fast path gives the scores of the features the plan's items carry."""
    from explicable.experiments.e1 import train_model

    train = ds.generate("warehouse", 12, max_hidden=2, seed=1)
    model = train_model(train, "plan,progress,progress.tasks", 0, cv=False)
    dec = model.decoder_
    rec = ds.generate("warehouse", 1, max_hidden=2, seed=9)[0]
    task, goal = ground_record(rec)
    ops = [task.operator(a) for a in rec.plan]
    fz = featurizer_for(task, goal, "progress.tasks")
    states = fz.states(ops)
    ex = TaskProgressFeatures()
    items = ex.extract(FeatureContext(task, goal, ops, states, fz.cache))
    for i in range(1, len(ops)):
        ctx = FeatureContext(task, goal, [ops[i - 1]], [states[i - 1], states[i]], fz.cache)
        fast = ex.step_scores(ctx, dec)
        want = dec.item_scores(items[i])
        assert fast.tolist() == pytest.approx(want.tolist())
        assert ex.step_scores(ctx, dec) is fast  # kept per state and operator
