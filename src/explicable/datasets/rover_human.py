"""The simulated human of the rover domain: the ground-truth labeller of spec 3.2.

The labeller watches the plan action by action, knows only the public goal ``G`` (not the
hidden goals) and works on the native state (:mod:`.state`), with ``P(s)`` from the exact
:class:`~.solver.Solver`.
"""

from __future__ import annotations

from collections.abc import Sequence

from explicable.domains.rover.scenario import COLLECT, OBSERVE, STORE, Scenario
from explicable.domains.rover.solver import Solver
from explicable.domains.rover.state import (
    Board,
    RoverState,
    apply_action,
    bits,
    board,
    initial_state,
)
from explicable.labels.pairs import START, LabelPair, pair

Target = tuple[int, str]  # (cell index, task)


def open_targets(s: RoverState) -> list[Target]:
    """The open targets of ``s``: unobserved observation cells (OBSERVE); the empty
    storages when loaded (STORE); the resource cells when not loaded and a storage is empty
    (COLLECT)."""
    out = [(t, OBSERVE) for t in bits(s.unobserved)]
    if s.loaded:
        out += [(t, STORE) for t in bits(s.empty)]
    elif s.empty:
        out += [(t, COLLECT) for t in bits(s.resources)]
    return out


def _single_task(targets: Sequence[Target]) -> str | None:
    tasks = {task for _, task in targets}
    return next(iter(tasks)) if len(tasks) == 1 else None


def closest_task(b: Board, cell: int, s: RoverState) -> str | None:
    """The task of the open targets of ``s`` nearest to ``cell`` when they all share one;
    None on a tie between tasks or when nothing is open."""
    targets = open_targets(s)
    if not targets:
        return None
    d = b.dist[cell]
    m = min(d[t] for t, _ in targets)
    return _single_task([x for x in targets if d[x[0]] == m])


def task_done(s: RoverState, target: int, task: str) -> RoverState:
    """The state after ``task`` is done at ``target``, the rover standing there."""
    bit = 1 << target
    s = s._replace(cell=target, unvisited=s.unvisited & ~bit)
    if task == COLLECT:
        return s._replace(loaded=True, resources=s.resources & ~bit)
    if task == STORE:
        return s._replace(loaded=False, empty=s.empty & ~bit)
    return s._replace(unobserved=s.unobserved & ~bit)


class Labeller:
    """Labels rover plans of one scenario (the solver's memo is shared across plans)."""

    def __init__(self, scenario: Scenario, solver: Solver | None = None):
        self.scenario = scenario
        self.board = board(tuple(scenario.grid))
        self.solver = solver or Solver(scenario.grid)

    def first(self, s0: RoverState) -> LabelPair:
        """The pair of ``a_0``: ``{START}`` and the closest task from the initial cell."""
        nxt = closest_task(self.board, s0.cell, s0)
        return pair(START, () if nxt is None else nxt)

    def current(self, before: RoverState, action: str, after: RoverState,
                p_before: int, p_after: int) -> str | None:
        """The current task of one action (None: the human cannot explain it), given the
        states around it and their ``P``: the current label of :meth:`step`."""
        return self._current(before, action, after, p_before, p_after)[0]

    def _current(self, before: RoverState, action: str, after: RoverState, p_before: int,
                 p_after: int) -> tuple[str | None, list[Target] | None]:
        """The current task and, for a navigation, the targets it aims at."""
        if p_after >= p_before:
            return None, None  # rule 1
        schema = action.strip().lstrip("(").split()[0].lower()
        if schema == "navigate":
            c, c2 = before.cell, after.cell
            d = self.board.dist
            approached = [x for x in open_targets(before) if d[c2][x[0]] < d[c][x[0]]]
            if not approached:
                return None, None
            m = min(d[c][t] for t, _ in approached)
            aimed = [x for x in approached if d[c][x[0]] == m]
            return _single_task(aimed), aimed
        return {"load": COLLECT, "unload": STORE, "observe": OBSERVE}[schema], None

    def step(self, before: RoverState, action: str, after: RoverState,
             p_before: int, p_after: int) -> LabelPair:
        """The pair of one action, given the states around it and their ``P``."""
        current, aimed = self._current(before, action, after, p_before, p_after)
        if current is None:
            return pair()
        if aimed is not None:
            nexts = {closest_task(self.board, t, task_done(before, t, task)) for t, task in aimed}
        else:
            nexts = {closest_task(self.board, after.cell, after)}
        nxt = nexts.pop() if len(nexts) == 1 else None
        return pair(current, () if nxt is None else nxt)

    def label(self, plan: Sequence[str], s0: RoverState | None = None) -> list[LabelPair]:
        """The ``N + 1`` label pairs of ``plan`` (from the scenario's initial state, or
        ``s0``); :class:`InputError` at an inapplicable action."""
        s = initial_state(self.scenario) if s0 is None else s0
        out = [self.first(s)]
        p = self.solver.public_cost(s)
        for action in plan:
            s2 = apply_action(self.board, s, action)
            p2 = self.solver.public_cost(s2)
            out.append(self.step(s, action, s2, p, p2))
            s, p = s2, p2
        return out


def label_plan(scenario: Scenario, plan: Sequence[str]) -> list[LabelPair]:
    """The ground-truth label pairs (``N + 1``, the first for ``a_0``) of a rover plan."""
    return Labeller(scenario).label(plan)
