"""A model-based simulated human for a user's own domain (spec 3.4).

Where the human's model ``M_R*`` can be written down as a PDDL domain (for example the
agent's domain with unit costs), the human is simulated by optimal distances in it:

* ``a_0``: current ``{START}``; next ``{task}`` unless the goal already holds (then ``∅``).
* ``a_i``, ``i ≥ 1``: current ``{task}`` when ``a_i`` strictly reduces the optimal distance
  to the public goal in the human's model (``d(s_i) < d(s_{i-1})``), else ``∅``; next
  ``{task}`` when the current label is ``{task}`` and the goal does not hold in ``s_i``,
  else ``∅``.

Distances are exact (A*, :func:`explicable.search.astar.distance`), by default counting
actions (the human's unit-cost view, spec 3.3); ``unit=False`` uses the costs of the
human's domain instead. They are memoized per state, so labelling many plans of one
problem is cheap. The human's model must know the agent's actions by the same names.
The blocks world's simulated human (spec 3.3) is this labeller on ``human_domain.pddl``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from explicable.errors import InputError
from explicable.heuristics.relaxed import Relaxation
from explicable.labels.pairs import START, LabelPair, pair, valid_task_name
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.model.task import Task
from explicable.search import astar


class ModelBasedLabeller:
    """Labels plans like a human whose model is ``human_domain_text``.

    ``problem_text`` gives the initial state; the public goal is the problem's goal, or
    ``goal_atoms`` when given (fluent atoms of the grounded task). ``task_name`` is the one
    task every explicable action serves.
    """

    def __init__(self, human_domain_text: str, problem_text: str, task_name: str, *,
                 goal_atoms: Iterable[str] | None = None, unit: bool = True,
                 domain_name: str = "human domain", problem_name: str = "problem"):
        if not valid_task_name(task_name) or task_name == START:
            raise InputError(f"invalid task name {task_name!r}")
        task = ground_texts(human_domain_text, problem_text, domain_name=domain_name,
                            problem_name=problem_name)
        if goal_atoms is not None:
            task = task.replace(goal=task.goal_from_atoms(goal_atoms))
        self.task: Task = task
        self.task_name = task_name
        self.unit = unit
        self._relaxation = Relaxation(task, unit=unit)
        self._distance: dict[int, float] = {}
        self._where = problem_name

    def distance(self, state: int) -> float:
        """The optimal distance (actions, or costs when ``unit=False``) from ``state`` to the
        public goal in the human's model; ``inf`` when it cannot be reached."""
        d = self._distance.get(state)
        if d is None:
            d = astar.distance(self.task, state, unit=self.unit, relaxation=self._relaxation)
            self._distance[state] = d
        return d

    def states(self, plan: Sequence[str]) -> list[int]:
        """``s_0 .. s_N`` of ``plan`` in the human's model; :class:`InputError` at the first
        action the human's model does not know or cannot apply."""
        result = validate(self.task, list(plan), require_goal=False)
        if not result.valid:
            raise InputError(f"step {result.failed_step}: {result.reason} "
                             "(in the human's model)", self._where)
        return list(result.states)

    def label(self, plan: Sequence[str]) -> list[LabelPair]:
        """The ``N + 1`` label pairs of ``plan`` (``labels[0]`` is ``a_0``)."""
        states = self.states(plan)
        task = {self.task_name}
        out = [pair(START, () if self.task.is_goal(states[0]) else task)]
        before = self.distance(states[0])
        for state in states[1:]:
            after = self.distance(state)
            if after < before:
                out.append(pair(task, () if self.task.is_goal(state) else task))
            else:
                out.append(pair())
            before = after
        return out

    def explicable_share(self, plan: Sequence[str]) -> float:
        """``θ`` of ``plan`` under this labeller."""
        from explicable.labels.measures import theta

        return theta(self.label(plan))
