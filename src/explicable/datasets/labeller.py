"""A model-based simulated human for a user's own domain (spec 3.4).

Where the human's model ``M_R*`` can be written down as a PDDL domain (for example the
agent's domain with unit costs), the human is simulated by optimal distances in it. Each
task ``t_j`` names a part ``G_j`` of the public goal ``G`` (:class:`TaskPart`; one task
names all of ``G``); ``d(s)`` is the distance to ``G``, ``d_j(s)`` the distance to ``G_j``:

* ``a_0``: current ``{START}``; next: the unfinished task (``G_j`` not holding) with the
  smallest ``d_j(s_0)``; ``∅`` on a tie or when none is left.
* ``a_i``, ``i ≥ 1``: current ``∅`` when ``d(s_i) ≥ d(s_{i-1})``; otherwise the tasks whose
  ``d_j`` fell (``∅`` when none fell; with ``ties="none"``, also when more than one fell,
  the rover's rule of spec 3.2). Next: ``∅`` when the current label is ``∅``, else the
  unfinished task with the smallest ``d_j(s_i)``, ``∅`` on a tie or when none is left.

With one task this is spec 3.3's rule: current ``{task}`` when ``a_i`` strictly reduces
``d``, next ``{task}`` then unless the goal holds.

Distances are exact, by default counting actions (the human's unit-cost view, spec 3.3);
``unit=False`` uses the costs of the human's domain instead. They are memoized per state
and part, so labelling many plans of one problem is cheap. The human's model must know the
agent's actions by the same names. The blocks world's simulated human (spec 3.3) is this
labeller on ``human_domain.pddl``.
"""

from __future__ import annotations

import fnmatch
import re
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from explicable.errors import InputError
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import INF
from explicable.labels.measures import theta
from explicable.labels.pairs import START, LabelPair, pair, valid_task_name
from explicable.model.ground import ground_texts, sas_for_goal, sas_text
from explicable.model.simulate import validate
from explicable.model.task import Task, iter_bits, normalize_atom
from explicable.search.optimal import OptimalDistances

#: how the current label treats several tasks whose distance fell at once
TIES = ("all", "none")


@dataclass(frozen=True)
class TaskSpec:
    """A task and the part of the public goal it names: a goal predicate (``delivered``),
    explicit atoms (``("(at b1 roomb)", ...)``) or atom patterns (``("(at package* *)",)``:
    ``*`` stands for any text of an argument and ``?`` for one character, so one pattern
    names the matching atoms of every problem; a problem without any names no part);
    ``selector`` None names all of ``G``."""

    name: str
    selector: str | tuple[str, ...] | None = None

    @property
    def pattern(self) -> bool:
        """True when the selector's atoms are patterns (``*`` or ``?`` in an argument)."""
        return isinstance(self.selector, tuple) and any(
            "*" in a or "?" in a for a in self.selector)

    def matches(self, atom: str) -> bool:
        """Whether the goal atom ``atom`` (normalized) is in this task's part."""
        if self.selector is None:
            return True
        if isinstance(self.selector, str):
            return atom[1:].split(" ", 1)[0].rstrip(")") == self.selector
        if not self.pattern:
            return atom in self.selector
        words = atom[1:-1].split()
        for pat in self.selector:
            parts = pat[1:-1].split()
            if len(parts) == len(words) and all(
                    fnmatch.fnmatchcase(w, q) for w, q in zip(words, parts, strict=True)):
                return True
        return False

    @classmethod
    def parse(cls, text: str) -> TaskSpec:
        """``TASK`` (all of the public goal), ``PREDICATE=TASK``, ``(atom) (atom)=TASK`` or
        ``(pattern) ...=TASK``; :class:`InputError` for a malformed one."""
        text = text.strip()
        if "=" not in text:
            spec = cls(text)
        else:
            left, name = (p.strip() for p in text.rsplit("=", 1))
            if left.startswith("("):
                atoms = re.findall(r"\([^()]*\)", left)
                if not atoms or re.sub(r"\([^()]*\)", "", left).strip():
                    raise InputError(f"task {text!r}: expected atoms like (at b1 roomb) "
                                     "before '='")
                spec = cls(name, tuple(normalize_atom(a) for a in atoms))
            elif re.fullmatch(r"[A-Za-z][A-Za-z0-9_\-]*", left):
                spec = cls(name, left.lower())
            else:
                raise InputError(f"task {text!r}: expected PREDICATE=TASK or "
                                 "(atom) ...=TASK")
        if not valid_task_name(spec.name) or spec.name == START:
            raise InputError(f"invalid task name {spec.name!r}")
        return spec


def parse_tasks(items: Iterable[str]) -> list[TaskSpec]:
    """Task specs from ``--task`` values and comma-separated ``--tasks`` lists."""
    out = [TaskSpec.parse(x) for item in items for x in item.split(",") if x.strip()]
    names = [t.name for t in out]
    if len(set(names)) != len(names):
        raise InputError(f"a task is named twice in {', '.join(names)}")
    return out


@dataclass(frozen=True)
class TaskPart:
    """A task with the part ``goal`` (bit set) of the public goal it names."""

    name: str
    goal: int


def _resolve(task: Task, specs: Sequence[TaskSpec]) -> tuple[TaskPart, ...]:
    """Each spec's part of ``task``'s goal; :class:`InputError` when a part is empty or
    an atom is not in the public goal."""
    goal_facts = {task.facts[f]: f for f in iter_bits(task.goal)}
    out = []
    for spec in specs:
        if spec.selector is None:
            bits = task.goal
        elif isinstance(spec.selector, str) or spec.pattern:
            bits = 0
            for name, f in goal_facts.items():
                if spec.matches(name):
                    bits |= 1 << f
            if not bits and not spec.pattern:
                raise InputError(f"task {spec.name}: no atom of the public goal has the "
                                 f"predicate {spec.selector!r}")
            if not bits:   # a pattern names no part of this problem's goal
                out.append(TaskPart(spec.name, 0))
                continue
        else:
            bits = 0
            for atom in spec.selector:
                f = goal_facts.get(atom)
                if f is None:
                    raise InputError(f"task {spec.name}: {atom} is not an atom of the "
                                     "public goal")
                bits |= 1 << f
        if not bits and task.goal:
            raise InputError(f"task {spec.name} names no atom of the public goal")
        out.append(TaskPart(spec.name, bits))
    return tuple(out)


#: the observer models: ``exact`` optimal distances, ``bounded`` FF's relaxed plans
HUMANS = ("exact", "bounded")

#: the method the bounded human's distances come from
BOUNDED_METHOD = "h^FF"
#: what :class:`ModelBasedLabeller` may fall back to where an exact distance is out of reach
FALLBACKS = ("none", "bounded")


class OutOfReach(RuntimeError):
    """No exact distance for a plan state within the limits (Fast Downward's time limit):
    ``step`` is the state's index (``s_step``, after the plan's ``step``-th action), ``goal``
    the atoms of the part whose distance is missing."""

    def __init__(self, step: int, goal: list[str], why: str):
        self.step, self.goal = step, goal
        at = "the initial state s_0" if step == 0 else f"state s_{step} (after step {step})"
        super().__init__(f"no exact distance for {at} to {' '.join(goal)}: {why}")


class _Bounded:
    """The bounded human's distance to one goal: the length of FF's relaxed plan in the
    human's model (``h^FF``, unit costs), memoized per state."""

    def __init__(self, task: Task, goal: int):
        self._layers = RelaxedLayers(task, goal)
        self._memo: dict[int, float] = {}
        self.methods: Counter[str] = Counter()

    def with_method(self, state: int) -> tuple[float, str]:
        d = self._memo.get(state)
        if d is None:
            plan = self._layers.explore(state).plan
            d = self._memo[state] = INF if plan is None else float(len(plan))
        self.methods[BOUNDED_METHOD] += 1
        return d, BOUNDED_METHOD

    def __call__(self, state: int) -> float:
        return self.with_method(state)[0]


class _Done:
    """The distance to an empty part of the goal: 0 everywhere."""

    def __init__(self) -> None:
        self.methods: Counter[str] = Counter()

    def with_method(self, state: int) -> tuple[float, str]:
        return 0.0, "empty"

    def __call__(self, state: int) -> float:
        return 0.0


class ModelBasedLabeller:
    """Labels plans like a human whose model is ``human_domain_text``.

    ``problem_text`` gives the initial state; the public goal is the problem's goal, or
    ``goal_atoms`` when given (fluent atoms of the grounded task). ``tasks`` is one task
    name (it names the whole public goal) or several :class:`TaskSpec` (or their text,
    ``PREDICATE=TASK``), each naming a part of the public goal. ``ties`` is ``"all"``
    (the current label is every task whose distance fell) or ``"none"`` (``∅`` when more
    than one fell). ``human`` is ``"exact"`` (optimal distances,
    :class:`explicable.search.optimal.OptimalDistances`: decomposed, symmetry-reduced
    tables of at most ``max_states`` states, Fast Downward for what no table covers, each
    call limited to ``fd_time_limit`` seconds, :class:`RuntimeError` past it) or
    ``"bounded"``: a different observer, who judges progress by the length of FF's relaxed
    plan (``h^FF``) in the human's model instead of the optimal distance, as people
    do not compute optimal distances either.
    """

    def __init__(self, human_domain_text: str, problem_text: str,
                 tasks: str | TaskSpec | Sequence[str | TaskSpec], *,
                 goal_atoms: Iterable[str] | None = None, unit: bool = True,
                 ties: str = "all", human: str = "exact", max_states: int = 50_000,
                 fd_time_limit: float | None = 300.0, fallback: str = "none",
                 domain_name: str = "human domain", problem_name: str = "problem"):
        if isinstance(tasks, str | TaskSpec):
            tasks = [tasks]
        specs = [t if isinstance(t, TaskSpec) else TaskSpec.parse(t) for t in tasks]
        if not specs:
            raise InputError("no task given")
        if len({s.name for s in specs}) != len(specs):
            raise InputError("a task is named twice")
        if ties not in TIES:
            raise InputError(f"unknown tie rule {ties!r} (choose from {', '.join(TIES)})")
        task = ground_texts(human_domain_text, problem_text, domain_name=domain_name,
                            problem_name=problem_name)
        if goal_atoms is not None:
            task = task.replace(goal=task.goal_from_atoms(goal_atoms))
        self.task: Task = task
        self.parts = _resolve(task, specs)
        self.task_names = tuple(p.name for p in self.parts)
        self.task_name = self.task_names[0]
        self.unit = unit
        self.ties = ties
        self._where = problem_name
        if human not in HUMANS:
            raise InputError(f"unknown human {human!r} (choose from {', '.join(HUMANS)})")
        if human == "bounded" and not unit:
            raise InputError("the bounded human counts actions (unit costs only)")
        if fallback not in FALLBACKS:
            raise InputError(f"unknown fallback {fallback!r} (choose from "
                             f"{', '.join(FALLBACKS)})")
        self.human = human
        #: with ``"bounded"``, a plan with a state out of the exact human's reach is
        #: labelled by the bounded human instead (and says so); ``"none"``: an error
        self.fallback = fallback
        self._bounded: ModelBasedLabeller | None = None
        self._args = (human_domain_text, problem_text, specs, goal_atoms, ties, domain_name,
                      problem_name)

        def sas() -> str:
            return sas_text(human_domain_text, problem_text, domain_name=domain_name,
                            problem_name=problem_name)

        def distances(goal: int) -> OptimalDistances | _Bounded:
            if human == "bounded":
                return _Bounded(task, goal)
            return OptimalDistances(task, goal, unit=unit, sas=sas, max_states=max_states,
                                    fd_time_limit=fd_time_limit, sas_for_goal=for_goal)

        def for_goal(pairs: list[tuple[int, int]]) -> tuple[str, list[int]]:
            return sas_for_goal(human_domain_text, problem_text, pairs,
                                domain_name=domain_name, problem_name=problem_name)

        self._full = distances(task.goal)
        self._part_dist = [self._full if p.goal == task.goal else
                           _Done() if not p.goal else distances(p.goal) for p in self.parts]

    @property
    def uncovered(self) -> list[str]:
        """The public-goal atoms no task's part names (they count for the whole distance,
        so for whether an action is explicable, but no task is labelled for them)."""
        named = 0
        for p in self.parts:
            named |= p.goal
        return self.task.fact_names(self.task.goal & ~named)

    def distance(self, state: int) -> float:
        """The optimal distance (actions, or costs when ``unit=False``) from ``state`` to the
        public goal in the human's model; ``inf`` when it cannot be reached."""
        return self._full(state)

    def part_distance(self, j: int, state: int) -> float:
        """``d_j(state)``: the distance to the part of task ``j`` (:attr:`parts`)."""
        return self._part_dist[j](state)

    def states(self, plan: Sequence[str]) -> list[int]:
        """``s_0 .. s_N`` of ``plan`` in the human's model; :class:`InputError` at the first
        action the human's model does not know or cannot apply."""
        result = validate(self.task, list(plan), require_goal=False)
        if not result.valid:
            raise InputError(f"step {result.failed_step}: {result.reason} "
                             "(in the human's model)", self._where)
        return list(result.states)

    def _nearest(self, state: int, dists: list[float]) -> tuple[str, ...]:
        """The unfinished task with the smallest distance; ``()`` on a tie or none."""
        best: list[int] = []
        low = INF
        for j, p in enumerate(self.parts):
            if state & p.goal == p.goal:
                continue
            d = dists[j]
            if not best or d < low:
                best, low = [j], d
            elif d == low:
                best.append(j)
        return (self.parts[best[0]].name,) if len(best) == 1 else ()

    def distances(self, states: Sequence[int], quiet: bool = True) -> None:
        """Compute (and memoize) every distance the labels of ``states`` need, with a
        progress bar over the states unless ``quiet``. :class:`OutOfReach` names the first
        state whose exact distance is out of reach."""
        from explicable.console import progress

        for i, state in enumerate(progress(states, len(states), "distances", quiet,
                                           unit="state")):
            for j, dist in [(-1, self._full), *enumerate(self._part_dist)]:
                try:
                    dist(state)
                except RuntimeError as exc:
                    goal = self.task.goal if j < 0 else self.parts[j].goal
                    raise OutOfReach(i, self.task.fact_names(goal), str(exc)) from None

    def label(self, plan: Sequence[str], quiet: bool = True) -> list[LabelPair]:
        """The ``N + 1`` label pairs of ``plan`` (``labels[0]`` is ``a_0``); a progress bar
        over its states unless ``quiet``. Where an exact distance is out of reach,
        :class:`OutOfReach`, or with ``fallback="bounded"`` the bounded human's labels."""
        return self.label_with_info(plan, quiet)[0]

    def _bounded_twin(self) -> ModelBasedLabeller:
        if self._bounded is None:
            text, problem, specs, atoms, ties, dname, pname = self._args
            self._bounded = ModelBasedLabeller(text, problem, specs, goal_atoms=atoms,
                                               ties=ties, human="bounded", domain_name=dname,
                                               problem_name=pname)
        return self._bounded

    def label_with_info(self, plan: Sequence[str], quiet: bool = True
                        ) -> tuple[list[LabelPair], dict]:
        """The label pairs and, per state ``s_0 .. s_N``, the distance ``d`` to the public
        goal, the method that gave it, and each task's ``d_j`` (``None``: unreachable);
        ``model`` says how the public goal was split and which objects are symmetric.
        With the fallback taken, ``fallback`` names the state out of reach and the labels
        are the bounded human's."""
        states = self.states(plan)
        try:
            self.distances(states, quiet)
        except OutOfReach as exc:
            if self.fallback != "bounded" or self.human == "bounded":
                raise
            labels, info = self._bounded_twin().label_with_info(plan, quiet)
            info["fallback"] = {"from": self.human, "step": exc.step, "reason": str(exc)}
            return labels, info
        labels = self._label(states)

        def num(d: float) -> float | None:
            return None if d == INF else d

        info = {"human": self.human,
                "model": self._full.describe() if isinstance(self._full, OptimalDistances)
                else {"parts": [{"goal": self.task.fact_names(self.task.goal),
                                 "table": BOUNDED_METHOD}]},
                "distance": [num(self._full(s)) for s in states],
                "method": [self._full.with_method(s)[1] for s in states],
                "tasks": {p.name: [num(self.part_distance(j, s)) for s in states]
                          for j, p in enumerate(self.parts)}}
        return labels, info

    @property
    def methods(self) -> Counter[str]:
        """How many distance look-ups each method answered (all tasks' parts)."""
        out: Counter[str] = Counter()
        for d in {id(x): x for x in [self._full, *self._part_dist]}.values():
            out.update(d.methods)
        return out

    def _label(self, states: list[int]) -> list[LabelPair]:
        parts = range(len(self.parts))
        before = self.distance(states[0])
        dj = [self.part_distance(j, states[0]) for j in parts]
        out = [pair(START, self._nearest(states[0], dj))]
        for state in states[1:]:
            after = self.distance(state)
            if after < before:
                dj2 = [self.part_distance(j, state) for j in parts]
                fell = [self.parts[j].name for j in parts if dj2[j] < dj[j]]
                if not fell or (self.ties == "none" and len(fell) > 1):
                    out.append(pair())
                else:
                    out.append(pair(fell, self._nearest(state, dj2)))
                dj = dj2
            else:
                out.append(pair())
                dj = [self.part_distance(j, state) for j in parts]
            before = after
        return out

    def explicable_share(self, plan: Sequence[str]) -> float:
        """``θ`` of ``plan`` under this labeller."""
        return theta(self.label(plan))
