"""Rover observers: the spec's human (spec 3.2) with other rules (:mod:`.spec`).

The same walk as :class:`explicable.datasets.rover_human.Labeller`: progress by the
observer's judge (``exact``: ``P(s)`` falls; ``greedy``: the nearest-target-first tour,
:meth:`RoverObserver.greedy_cost`, gets shorter), then the task a move approaches and the
task expected next, with the observer's distances (``grid``/``line``), priorities,
vocabulary and noise. With the default spec it gives the spec's labels.
"""

from __future__ import annotations

import math
import random
from collections.abc import Sequence

from explicable.datasets.rover_human import open_targets, task_done
from explicable.domains.rover.scenario import Scenario
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import RoverState, apply_action, board, initial_state
from explicable.labels.pairs import START, LabelPair, pair

from .spec import ObserverSpec

Target = tuple[int, str]


def line_distances(grid: tuple[int, int]) -> list[list[float]]:
    """Straight-line (Euclidean) distances between the cells of a grid."""
    b = board(tuple(grid))
    return [[math.hypot(ax - bx, ay - by) for (bx, by) in b.xy] for (ax, ay) in b.xy]


class RoverObserver:
    """Labels rover plans of one scenario by ``spec`` (the solver is shared per grid)."""

    def __init__(self, scenario: Scenario, spec: ObserverSpec, solver: Solver | None = None):
        self.scenario = scenario
        self.spec = spec
        self.board = board(tuple(scenario.grid))
        self.solver = solver or Solver(scenario.grid)
        self.dist = line_distances(scenario.grid) if spec.metric == "line" else self.board.dist
        self.rename = {old: new for new, olds in (spec.merge or ()) for old in olds}
        self.order = tuple(spec.order or ())
        self._greedy: dict[RoverState, int] = {}

    # -- what the observer sees --------------------------------------------------------
    def targets(self, s: RoverState) -> list[Target]:
        """The open targets with the observer's task names, only the highest-priority
        task's when the observer has priorities."""
        out = [(t, self.rename.get(task, task)) for t, task in open_targets(s)]
        if self.order and out:
            present = {task for _, task in out}
            for task in self.order:
                if task in present:
                    return [x for x in out if x[1] == task]
        return out

    def greedy_cost(self, s: RoverState) -> int:
        """The length of the plan that always serves the nearest open target next (grid
        moves; ties to the lower cell, then task name)."""
        v = self._greedy.get(s)
        if v is not None:
            return v
        cost, cur = 0, s
        d = self.board.dist
        while True:
            targets = open_targets(cur)
            if not targets:
                break
            t, task = min(targets, key=lambda x: (d[cur.cell][x[0]], x[0], x[1]))
            cost += d[cur.cell][t] + 1
            cur = task_done(cur, t, task)
        self._greedy[s] = cost
        return cost

    def progress_cost(self, s: RoverState) -> int:
        return self.greedy_cost(s) if self.spec.judge == "greedy" else self.solver.public_cost(s)

    def choose(self, cell: int, targets: Sequence[Target], rng: random.Random) -> str | None:
        """The task of the nearest of ``targets`` from ``cell``: deterministic (None on a
        tie between tasks), or a Boltzmann draw over the tasks' nearest distances."""
        if not targets:
            return None
        d = self.dist[cell]
        best: dict[str, float] = {}
        for t, task in targets:
            best[task] = min(best.get(task, math.inf), d[t])
        low = min(best.values())
        temp = self.spec.temperature
        if temp <= 0:
            near = [task for task, v in best.items() if v == low]
            return near[0] if len(near) == 1 else None
        tasks = sorted(best)
        weights = [math.exp(-(best[k] - low) / temp) for k in tasks]
        return rng.choices(tasks, weights)[0]

    # -- labelling ---------------------------------------------------------------------
    def step(self, before: RoverState, action: str, after: RoverState, p_before: int,
             p_after: int, rng: random.Random) -> LabelPair:
        if p_after >= p_before:
            return pair()
        schema = action.strip().lstrip("(").split()[0].lower()
        if schema == "navigate":
            c, c2 = before.cell, after.cell
            d = self.dist
            approached = [x for x in self.targets(before) if d[c2][x[0]] < d[c][x[0]]]
            if not approached:
                return pair()
            current = self.choose(c, approached, rng)
            if current is None:
                return pair()
            m = min(d[c][t] for t, task in approached if task == current)
            aimed = [(t, task) for t, task in approached if task == current and d[c][t] == m]
            role = dict(open_targets(before))  # cell -> the domain task there
            nexts = {self.choose(t, self.targets(task_done(before, t, role[t])), rng)
                     for t, _ in aimed}
        else:
            task = {"load": "COLLECT", "unload": "STORE", "observe": "OBSERVE"}[schema]
            current = self.rename.get(task, task)
            nexts = {self.choose(after.cell, self.targets(after), rng)}
        nxt = nexts.pop() if len(nexts) == 1 else None
        return pair(current, () if nxt is None else nxt)

    def label(self, plan: Sequence[str], rng: random.Random) -> list[LabelPair]:
        """The ``N + 1`` label pairs of ``plan``; ``rng`` draws a noisy observer's choices."""
        s = initial_state(self.scenario)
        nxt = self.choose(s.cell, self.targets(s), rng)
        out = [pair(START, () if nxt is None else nxt)]
        p = self.progress_cost(s)
        for action in plan:
            s2 = apply_action(self.board, s, action)
            p2 = self.progress_cost(s2)
            out.append(self.step(s, action, s2, p, p2, rng))
            s, p = s2, p2
        return out

