"""Exact distance tables on E7's domains: the compressed search against the plain one,
where later builds start from states the first did not reach (several carriers)."""

from __future__ import annotations

import random

import pytest

from explicable.datasets.errands import agent_task
from explicable.domains import errands
from explicable.heuristics.exact import ExactDistances
from explicable.heuristics.layers import RelaxedLayers
from explicable.model.task import iter_bits
from walks import random_walk


@pytest.mark.parametrize("domain", ["warehouse", "household", "building"])
def test_compressed_tables_equal_the_plain_search_on_e7_domains(domain):
    """The public goal's, each goal group's and the public goal plus one hidden goal's
    tables give the plain search's distance to every state of random walks; on the
    warehouse a carrier on its way while another moves is a state the first build did
    not reach, so the later builds (known states met, not expanded) are checked too."""
    rng = random.Random(3)
    later = 0
    for _ in range(4):
        scn = errands.generate(domain, rng, rng.randint(1, 3))
        task = agent_task(scn)
        public = task.goal_from_atoms(list(scn.public))
        goals = [public] + [public | (1 << f) for f in iter_bits(task.goal & ~public)]
        goals += [1 << f for f in iter_bits(public)]
        walks = [s for _ in range(3) for s in random_walk(task, rng, 25)]
        for goal in goals:
            layers = RelaxedLayers(task, goal)
            fast = ExactDistances(task, goal, layers)
            plain = ExactDistances(task, goal, layers, compress=False)
            builds = 0
            build = fast._build

            def counted(root, build=build):
                nonlocal builds
                builds += 1
                build(root)

            fast._build = counted
            for s in walks:
                assert fast(s) == plain(s)
            later += max(0, builds - 1)
    if domain == "warehouse":
        assert later > 20


def test_axiom_memo_is_shared_by_tasks_with_the_same_axioms_and_changes_no_distance():
    """The blocks' plain tables (derived ``tower-built``) evaluate the axioms of each
    successor through a memo shared by tasks whose axioms are the same bit patterns
    (the template task and a task made from it for another initial state): distances
    with the memo warm equal those of tables built with it cleared before every query,
    and the second task's build adds no state the first one's did not."""
    from explicable.datasets.blocks import test_problems
    from explicable.domains.blocks.scenario import public_goal
    from explicable.domains.blocks.template import agent_task as blocks_task
    from explicable.heuristics import exact

    prob = test_problems(0)[0]
    task = blocks_task(prob.scenario)
    assert task.axioms
    goal = task.goal_from_atoms(public_goal(prob.scenario))
    rng = random.Random(5)
    walk = random_walk(task, rng, 2)
    exact.forget_axiom_memos()
    cold = []
    for s in walk:
        exact.forget_axiom_memos()
        cold.append(ExactDistances(task, goal, RelaxedLayers(task, goal), compress=False)(s))
    exact.forget_axiom_memos()
    warm_table = ExactDistances(task, goal, RelaxedLayers(task, goal), compress=False)
    assert [warm_table(s) for s in walk] == cold
    assert any(d is not None and 0 < d < exact.UNSOLVABLE for d in cold)
    memo = exact._derived_of(task)
    assert memo.memo  # the plain search went through it
    other = task.replace(init=walk[-1])
    assert exact._derived_of(other) is memo
    size = len(memo.memo)
    again = ExactDistances(other, goal, RelaxedLayers(other, goal), compress=False)
    assert again(walk[-1]) == cold[-1]
    assert len(memo.memo) == size
