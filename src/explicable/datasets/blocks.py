"""The blocks-world data sets of spec 3.3, labelled by the simulated human.

Problems are drawn from :func:`shapes`, every arrangement of heavy and light blocks (up to
renaming) without the tower yet, shuffled by the seed and kept while they meet the
conditions, so the same seed gives the same records. A *conflict* is a problem whose every
cost-optimal plan has an action the human cannot explain (:mod:`.plans`).

* ``train``: 23 problems with tower height 3 and 3..6 blocks, :data:`TRAIN_CONFLICTS` (4)
  of them conflicts. With ``heavy_cost`` 5 and at most 6 blocks exactly four height-3
  shapes are conflicts (two light blocks stacked, one to four heavy blocks alone: the
  spec's example and its extensions), so the training set holds all of them. Per problem:
  the cost-optimal plan, the cheapest unit-cost-optimal plan, A*'s unit-cost plan when it
  differs, and up to 4 detours. Each labelled plan is then copied under renamings of its
  blocks into the name pool ``b1..b8`` (the identity first, then distinct random
  injective renamings), :data:`TRAIN_SIZE` records in all. Renaming is a string
  substitution: labels do not depend on names, so the copies are not relabelled.
* ``test``: 8 conflict problems of heights :data:`TEST_HEIGHTS` (4 and 5: the height-3
  conflicts are all in the training set) with ``h`` to 6 blocks; for each, two records:
  the cost-optimal plan (``kind`` ``cost-optimal``, the OPT plan of experiment E6) and the
  cheapest unit-cost-optimal plan (``kind`` ``unit-optimal``, the plan the human expects).

Every record has the extra keys ``group`` (the problem, e.g. ``train-p07``; the copies and
plans of one problem share it, so cross-validation can keep them together), ``kind``
(``cost-optimal``, ``unit-optimal``, ``detour``) and ``cost`` (the plan's cost in the
agent's model).
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass

from explicable.datasets.blocks_plans import Candidate, analyse_scenario, candidates, is_conflict
from explicable.datasets.labeller import ModelBasedLabeller
from explicable.domains.blocks.scenario import (
    TASK,
    Scenario,
    human_domain_text,
    problem_pddl,
    public_goal,
    rename_text,
)
from explicable.domains.blocks.template import agent_task
from explicable.errors import InputError
from explicable.labels.pairs import LabelPair
from explicable.labels.records import Record

TRAIN_PROBLEMS = 23
TRAIN_HEIGHT = 3
TRAIN_CONFLICTS = 4
TRAIN_SIZE = 15_000
TEST_HEIGHTS = (4, 5, 4, 5, 4, 5, 4, 5)
MAX_BLOCKS = 6
NAME_POOL = tuple(f"b{i}" for i in range(1, 9))
HEAVY_COST = 5


@dataclass(frozen=True)
class Problem:
    """A chosen problem: its group id, scenario and PDDL text."""

    group: str
    scenario: Scenario
    problem: str


def shapes(height: int, min_blocks: int, max_blocks: int = MAX_BLOCKS) -> list[tuple]:
    """Every problem of ``min_blocks..max_blocks`` blocks without a tower of ``height`` yet,
    up to renaming: sorted tuples of stacks, each a tuple of heavy flags bottom first."""
    out = set()

    def sizes(n: int, largest: int):
        if n == 0:
            yield ()
            return
        for k in range(min(n, largest), 0, -1):
            for rest in sizes(n - k, k):
                yield (k, *rest)

    for n in range(min_blocks, max_blocks + 1):
        for part in sizes(n, height - 1):
            options = [list(itertools.product((False, True), repeat=k)) for k in part]
            for combo in itertools.product(*options):
                out.add(tuple(sorted(combo)))
    return sorted(out)


def scenario_of_shape(shape: tuple, height: int, rng: random.Random,
                      heavy_cost: int = HEAVY_COST) -> Scenario:
    """A scenario of ``shape`` with blocks ``b1..bk`` named and stacks ordered at random."""
    names = [f"b{i}" for i in range(1, sum(len(s) for s in shape) + 1)]
    rng.shuffle(names)
    order = list(shape)
    rng.shuffle(order)
    it = iter(names)
    stacks, heavy = [], set()
    for flags in order:
        stack = []
        for is_heavy in flags:
            b = next(it)
            stack.append(b)
            if is_heavy:
                heavy.add(b)
        stacks.append(tuple(stack))
    return Scenario(tuple(stacks), frozenset(heavy), height, heavy_cost)


def train_problems(seed: int = 0) -> list[Problem]:
    """The 23 training problems: height 3, at least :data:`TRAIN_CONFLICTS` conflicts.

    The problem shapes (:func:`shapes`) are shuffled by the seed and taken in that order
    while the quotas of conflicts and other problems last.
    """
    rng = random.Random(f"blocks-train-{seed}")
    pool = shapes(TRAIN_HEIGHT, TRAIN_HEIGHT)
    rng.shuffle(pool)
    need = {True: TRAIN_CONFLICTS, False: TRAIN_PROBLEMS - TRAIN_CONFLICTS}
    out = []
    for shape in pool:
        if not any(need.values()):
            break
        sc = scenario_of_shape(shape, TRAIN_HEIGHT, rng)
        kind = is_conflict(sc)
        if need[kind]:
            need[kind] -= 1
            name = f"train-p{len(out):02d}"
            out.append(Problem(name, sc, problem_pddl(sc, "blocks-" + name)))
    if any(need.values()):  # pragma: no cover - fixed by the constants
        raise RuntimeError("not enough blocks training problems meet the conditions")
    return out


def test_problems(seed: int = 0) -> list[Problem]:
    """The 8 test problems: conflicts of heights :data:`TEST_HEIGHTS`, shuffled by the seed.

    Height 4 and 5 only: with ``heavy_cost`` 5 and at most 6 blocks there are exactly 4
    height-3 conflicts up to renaming, and the training set holds all of them.
    """
    rng = random.Random(f"blocks-test-{seed}")
    used = {p.scenario.canonical() for p in train_problems(seed)}
    pools = {}
    for h in sorted(set(TEST_HEIGHTS)):
        pools[h] = shapes(h, h)
        rng.shuffle(pools[h])
    out = []
    for h in TEST_HEIGHTS:
        while True:
            if not pools[h]:  # pragma: no cover - fixed by the constants
                raise RuntimeError(f"not enough height-{h} blocks conflicts")
            sc = scenario_of_shape(pools[h].pop(), h, rng)
            if sc.canonical() not in used and is_conflict(sc):
                used.add(sc.canonical())
                break
        name = f"test-p{len(out):02d}"
        out.append(Problem(name, sc, problem_pddl(sc, "blocks-" + name)))
    return out


def _record(rid: str, prob: Problem, cand: Candidate, labels: list[LabelPair]) -> Record:
    return Record(id=rid, domain="blocks", plan=list(cand.plan), tasks=[TASK],
                  problem=prob.problem, scenario=prob.scenario.to_json(),
                  public_goal=public_goal(prob.scenario), labels=labels, source="simulated",
                  score=None, extra={"group": prob.group, "kind": cand.kind,
                                     "cost": cand.cost})


def simulated_human(problem_text: str, problem_name: str = "problem") -> ModelBasedLabeller:
    """The simulated human of spec 3.3 for a blocks problem (PDDL text): the model-based
    labeller on ``human_domain.pddl`` with the task ``BUILD``."""
    return ModelBasedLabeller(human_domain_text(), problem_text, TASK,
                              problem_name=problem_name)


def labeller(prob: Problem) -> ModelBasedLabeller:
    """The simulated human of spec 3.3 for one chosen problem."""
    return simulated_human(prob.problem, prob.group)


def base_records(split: str, seed: int = 0) -> list[Record]:
    """The labelled plans before renaming (ids ``blocks-<split>-base-NNNN``)."""
    out = []
    if split == "train":
        rng = random.Random(f"blocks-train-plans-{seed}")
        for prob in train_problems(seed):
            lab = labeller(prob)
            for cand in candidates(agent_task(prob.scenario), rng):
                out.append(_record(f"blocks-train-base-{len(out):04d}", prob, cand,
                                   lab.label(cand.plan)))
    elif split == "test":
        for prob in test_problems(seed):
            lab = labeller(prob)
            info = analyse_scenario(prob.scenario)
            for cand in (info.cost_optimal, info.explicable):
                out.append(_record(f"blocks-test-base-{len(out):04d}", prob, cand,
                                   lab.label(cand.plan)))
    else:
        raise InputError(f"unknown blocks split {split!r} (expected train or test)")
    return out


def rename_record(record: Record, mapping: dict[str, str], rid: str) -> Record:
    """A copy of a blocks record with its blocks renamed (labels unchanged)."""
    sc = Scenario.from_json(record.scenario).renamed(mapping)
    return Record(id=rid, domain=record.domain,
                  plan=[rename_text(a, mapping) for a in record.plan], tasks=list(record.tasks),
                  problem=rename_text(record.problem or "", mapping), scenario=sc.to_json(),
                  public_goal=list(record.public_goal),
                  labels=None if record.labels is None else list(record.labels),
                  source=record.source, score=record.score, extra=dict(record.extra))


def renamings(blocks: list[str], count: int, rng: random.Random,
              pool: tuple[str, ...] = NAME_POOL) -> list[dict[str, str]]:
    """``count`` distinct injective renamings of ``blocks`` into ``pool``, the identity
    first (fewer when there are not that many)."""
    identity = {b: b for b in blocks}
    out = [identity]
    seen = {tuple(blocks)}
    n_max = 1
    for i in range(len(blocks)):
        n_max *= len(pool) - i
    count = min(count, n_max)
    while len(out) < count:
        image = tuple(rng.sample(pool, len(blocks)))
        if image in seen:
            continue
        seen.add(image)
        out.append(dict(zip(blocks, image, strict=True)))
    return out


def augment(records: list[Record], total: int, rng: random.Random,
            prefix: str) -> list[Record]:
    """Each record copied under block renamings, ``total`` records in all (spread evenly)."""
    n = len(records)
    out: list[Record] = []
    for j, rec in enumerate(records):
        share = total // n + (1 if j < total % n else 0)
        blocks = Scenario.from_json(rec.scenario).blocks
        for mapping in renamings(blocks, share, rng):
            out.append(rename_record(rec, mapping, f"{prefix}-{len(out):06d}"))
    return out


def generate(split: str, seed: int = 0) -> list[Record]:
    """The ``train`` (:data:`TRAIN_SIZE` records) or ``test`` data set of spec 3.3."""
    base = base_records(split, seed)
    if split == "train":
        return augment(base, TRAIN_SIZE, random.Random(f"blocks-train-names-{seed}"),
                       "blocks-train")
    return [rename_record(r, {}, f"blocks-test-{i:06d}") for i, r in enumerate(base)]
