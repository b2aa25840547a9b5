"""Explanations by model reconciliation (Chakraborti et al., IJCAI 2017).

An *explanation* of a plan is a set of edits (:class:`~explicable.explain.models.Edit`)
that, applied to the human's model, make the plan optimal in it. It is *complete* when it
does; the explainer finds

* the **minimally complete** explanation (MCE, the default): the fewest edits, by a search
  over edit sets in order of size (each size in a fixed order, so the answer is
  deterministic);
* a **minimal** one (``minimal``): complete, and no edit can be dropped; found greedily from
  all differences (at most one check per difference: cheap where the MCE search is not);
* the **minimally monotone** explanation (MME, ``monotone``): the fewest edits after which
  the plan stays optimal whatever other differences are told too (every superset up to the
  agent's model); exponential in the number of differences, so limited to
  :data:`MAX_MONOTONE` of them.

Every check grounds the edited model (:func:`explicable.model.ground.ground_texts`),
validates the plan in it and compares its cost with the optimal cost from Fast Downward's
A* (:mod:`explicable.search.fast_downward`). Checks are cached per edit set and per
rendered model, and the cheaper plans the searches find (foils) are kept: an edited model
in which a foil is valid and cheaper than the plan needs no search (the foil proves the
plan is not optimal there). Edits that cannot matter are pruned before the search: those
that touch no ground action or fact relevant to the goal (a backward closure from every
goal atom of both models, over the ground actions of the model with every enlarging
difference applied, with both sides' preconditions), so they change no plan's cost to the
goal.

Per action the human cannot explain (by the model-based labeller's rule, spec 3.4, with
the human model's costs: the action does not shorten the optimal distance to the goal),
the explainer also finds the fewest edits after which that action is explicable. The
distances come from the in-process A* (as in
:class:`explicable.datasets.labeller.ModelBasedLabeller`) where it finishes within
:data:`ASTAR_NODES` expansions, else from Fast Downward (the rover's hidden goals).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import Any

from explicable.errors import InputError, NoPlanError
from explicable.explain.models import Edit, ModelPair
from explicable.heuristics.relaxed import INF
from explicable.model.ground import ground_texts
from explicable.model.simulate import validate
from explicable.model.task import Task, iter_bits
from explicable.search import astar, fast_downward

#: the default time for the per-action explanations (seconds)
ACTION_TIME_LIMIT = 30.0
#: the in-process A*'s expansions for a per-action distance before Fast Downward takes over
ASTAR_NODES = 20_000
#: the most differences ``monotone`` checks (it checks every superset of each candidate)
MAX_MONOTONE = 12


class TimeLimit(NoPlanError):
    """The time limit stopped the search before an explanation was found (exit code 1)."""


@dataclass(frozen=True)
class Check:
    """The plan in one edited model: ``complete`` when it is valid and optimal there."""

    complete: bool
    plan_cost: int | None
    optimal_cost: int | None
    reason: str | None = None


@dataclass
class Explanation:
    """The answer of :meth:`Explainer.explain`."""

    kind: str                     # "mce", "minimal" or "mme"
    edits: tuple[Edit, ...]
    differences: tuple[Edit, ...]
    relevant: tuple[Edit, ...]
    plan_cost: int
    human_optimal_cost: int | None   # optimal cost in the human's own model
    verified: Check                  # the plan in the updated model (Fast Downward)
    actions: list[dict[str, Any]] = field(default_factory=list)
    #: False when the time limit stopped the per-action explanations
    actions_done: bool = True
    checked: int = 0
    time_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        return {"kind": self.kind, "explanation": [e.to_json() for e in self.edits],
                "size": len(self.edits), "differences": [e.to_json() for e in self.differences],
                "relevant": len(self.relevant), "plan_cost": self.plan_cost,
                "human_optimal_cost": self.human_optimal_cost,
                "verified": {"complete": self.verified.complete,
                             "plan_cost": self.verified.plan_cost,
                             "optimal_cost": self.verified.optimal_cost},
                "actions": self.actions, "actions_done": self.actions_done,
                "checked": self.checked,
                "time_s": round(self.time_s, 4)}


class Explainer:
    """Explains ``plan`` (action names, valid in the agent's model) to the human of
    ``models``; ``time_limit`` (seconds) bounds every search, from construction on."""

    def __init__(self, models: ModelPair, plan: Sequence[str], time_limit: float | None = None,
                 plan_name: str = "plan", search: str | None = None):
        self.models = models
        #: Fast Downward's search (default: its optimal configuration, see fast_downward)
        self.search = search
        #: cheaper plans found in earlier checks (foils): one valid and cheaper in an edited
        #: model shows the plan is not optimal there without a search
        self._foils: list[list[str]] = []
        self.foiled = 0
        self.plan = list(plan)
        self.start = time.perf_counter()
        self.deadline = None if time_limit is None else self.start + time_limit
        self.time_limit = time_limit
        self.checked = 0
        self._by_set: dict[frozenset[Edit], Check] = {}
        self._by_text: dict[tuple[str, str], Check] = {}
        self._trajectories: dict[frozenset[Edit], tuple[Task, list[int]] | None] = {}
        self._distances: dict[tuple[frozenset[Edit], int], float] = {}
        self._astar = True
        agent = models.agent_task
        v = validate(agent, self.plan)
        if not v.valid:
            step = f"step {v.failed_step}: " if v.failed_step else ""
            raise InputError(f"{step}{v.reason} (the plan is not valid in the agent's model)",
                             plan_name)
        self.plan_cost = int(v.cost or 0)
        self.relevant = tuple(self._relevant_edits())

    # -- checks --------------------------------------------------------------------------
    def _remaining(self) -> float | None:
        if self.deadline is None:
            return None
        left = self.deadline - time.perf_counter()
        if left <= 0:
            raise TimeLimit(self._limit_message())
        return left

    def _limit_message(self) -> str:
        if self.time_limit is None:  # Fast Downward's own limits
            return (f"Fast Downward ran out of time or memory after {self.checked} checked "
                    "edit sets; no explanation found")
        return (f"time limit of {self.time_limit:g} s reached after {self.checked} "
                "checked edit sets; no explanation found (raise --time-limit)")

    def check(self, edits: Iterable[Edit]) -> Check:
        """The plan in the human's model updated by ``edits`` (cached)."""
        key = frozenset(edits)
        got = self._by_set.get(key)
        if got is not None:
            return got
        texts = self.models.render(key)
        got = self._by_text.get(texts)
        if got is None:
            got = self._check_texts(*texts)
            self._by_text[texts] = got
        self._by_set[key] = got
        return got

    def _check_texts(self, domain: str, problem: str) -> Check:
        left = self._remaining()
        self.checked += 1
        try:
            task = ground_texts(domain, problem, domain_name="updated human domain",
                                problem_name="updated human problem")
        except InputError as exc:
            return Check(False, None, None, f"the updated model does not ground: {exc}")
        v = validate(task, self.plan)
        if not v.valid:
            return Check(False, None, None, v.reason)
        for foil in self._foils:   # a known plan cheaper here: no search needed
            fv = validate(task, foil)
            if fv.valid and fv.cost is not None and fv.cost < v.cost:
                self.foiled += 1
                return Check(False, v.cost, None, "a cheaper plan exists: " + " ".join(foil))
        res = fast_downward.solve(domain, problem, search=self.search, time_limit=left)
        if res.cost is None:
            if res.solvable is None and res.exit_code not in fast_downward.LIMIT_CODES:
                raise InputError(f"Fast Downward failed (exit code {res.exit_code}); check "
                                 "--search")
            if res.solvable is None:
                raise TimeLimit(self._limit_message())
            return Check(False, v.cost, None, "Fast Downward found no plan")
        if res.plan is not None and res.cost < (v.cost or 0):
            self._foils.append(list(res.plan))
        return Check(v.cost == res.cost, v.cost, res.cost)

    # -- relevance -------------------------------------------------------------------------
    def _relevant_edits(self) -> list[Edit]:
        """The differences that touch a ground action or fact relevant to the goal."""
        m = self.models
        if not m.edits:
            return []
        try:
            union = ground_texts(*m.render((), union=True), domain_name="union domain",
                                 problem_name="union problem")
        except InputError:
            return list(m.edits)   # no relevance analysis: keep every difference
        facts, ops = _relevance(union, m)
        schemas = {op.schema for op in ops}
        terms = {m.cost_terms(op.schema, op.args) for op in ops}
        literals: set[str] = set()
        for op in ops:
            literals |= m.literals(op.schema, op.args)
        names = {union.facts[f] for f in facts}
        out = []
        for e in m.edits:
            if e.kind in ("goal", "goal-formula"):
                keep = True
            elif e.kind == "cost-value":
                keep = e.item in terms
            elif e.kind == "init":
                keep = bool({e.item, f"(not {e.item})"} & (names | literals))
            else:
                keep = e.where[1:-1].split()[0] in schemas
            if keep:
                out.append(e)
        return out

    # -- explanations ------------------------------------------------------------------------
    def explain(self, kind: str = "mce", per_action: bool = True,
                action_time_limit: float | None = ACTION_TIME_LIMIT) -> Explanation:
        """The explanation of ``kind`` (``mce``, ``minimal``, ``mme``), verified; then, with
        ``per_action``, the per-action explanations within ``action_time_limit`` seconds
        (and the overall limit)."""
        human = self.check(())
        agent_model = self.check(self.relevant)
        if not agent_model.complete:
            opt = agent_model.optimal_cost
            why = f" (cost {self.plan_cost}, optimal {opt})" if opt is not None else \
                f" ({agent_model.reason})" if agent_model.reason else ""
            raise NoPlanError("no explanation exists: the plan is not optimal in the agent's "
                              "model" + why + "; an explanation makes the plan optimal for "
                              "the human, so explain an optimal plan ('explicable plan "
                              "--planner opt'), or weigh this plan against one with "
                              "'--planner balanced'")
        if kind == "mce":
            edits = self._mce()
        elif kind == "minimal":
            edits = self._minimal()
        elif kind == "mme":
            edits = self._mme()
        else:
            raise InputError(f"unknown explanation kind {kind!r}")
        verified = self.check(edits)
        assert verified.complete, "an explanation must be complete"
        actions = []
        if per_action:
            overall = self.deadline
            if action_time_limit is not None:
                mine = time.perf_counter() + action_time_limit
                self.deadline = mine if overall is None else min(overall, mine)
            actions, done = self._per_action(len(edits))
            self.deadline = overall
        else:
            done = True
        return Explanation(kind, edits, self.models.edits, self.relevant, self.plan_cost,
                           human.optimal_cost if human.plan_cost is not None
                           else self._human_optimal(), verified, actions, done,
                           self.checked, time.perf_counter() - self.start)

    def _human_optimal(self) -> int | None:
        """The optimal cost in the human's own model (when the plan is invalid there)."""
        res = fast_downward.solve(*self.models.render(()), search=self.search,
                                  time_limit=self._remaining())
        return res.cost

    def _subsets(self, size: int, pool: Sequence[Edit] | None = None) -> Iterable[tuple[Edit, ...]]:
        return itertools.combinations(self.relevant if pool is None else pool, size)

    def _mce(self) -> tuple[Edit, ...]:
        for size in range(len(self.relevant) + 1):
            for edits in self._subsets(size):
                if self.check(edits).complete:
                    return edits
        raise AssertionError("the relevant differences make the plan optimal")

    def _minimal(self) -> tuple[Edit, ...]:
        kept = list(self.relevant)
        for e in list(self.relevant):
            trial = [x for x in kept if x != e]
            if self.check(trial).complete:
                kept = trial
        return tuple(kept)

    def _mme(self) -> tuple[Edit, ...]:
        n = len(self.relevant)
        if n > MAX_MONOTONE:
            raise InputError(f"--monotone checks every superset of each candidate and takes at "
                             f"most {MAX_MONOTONE} relevant differences; there are {n} "
                             "(use the default or --minimal)")
        for size in range(n + 1):
            for edits in self._subsets(size):
                rest = [e for e in self.relevant if e not in edits]
                if all(self.check(edits + more).complete
                       for k in range(len(rest) + 1)
                       for more in itertools.combinations(rest, k)):
                    return edits
        raise AssertionError("the full model is monotone")

    # -- per action ----------------------------------------------------------------------------
    def _states(self, edits: frozenset[Edit]) -> tuple[Task, list[int]] | None:
        """The updated model's task and the plan's states in it; None when the plan cannot
        be followed there."""
        if edits not in self._trajectories:
            try:
                task = ground_texts(*self.models.render(edits),
                                    domain_name="updated human domain",
                                    problem_name="updated human problem")
            except InputError:
                self._trajectories[edits] = None
                return None
            v = validate(task, self.plan, require_goal=False)
            self._trajectories[edits] = (task, list(v.states)) if v.valid else None
        return self._trajectories[edits]

    def distance(self, edits: frozenset[Edit], task: Task, state: int) -> float:
        """The optimal cost from ``state`` to the goal of the updated model (``task``):
        the in-process A* where it finishes within :data:`ASTAR_NODES` expansions, else
        (and from then on) Fast Downward from that state; ``inf`` when unreachable;
        cached."""
        key = (edits, state)
        got = self._distances.get(key)
        if got is not None:
            return got
        res = astar.solve(task.replace(init=state), node_limit=ASTAR_NODES,
                          time_limit=self._remaining()) if self._astar else None
        if res is not None and res.solvable is not None:
            got = INF if res.cost is None else float(res.cost)
        else:
            self._astar = False   # too large for it once: Fast Downward from now on
            # the state's fluent atoms and the atoms that hold in every state (those
            # of changed predicates the translator proved constant are no facts of it)
            atoms = [task.facts[f] for f in iter_bits(state)
                     if task.fact_var[f] not in task.derived_vars
                     and not task.facts[f].startswith(("(not ", "(none-of "))]
            atoms += sorted(task.static_atoms)
            fd = fast_downward.solve(*self.models.render(edits, state=atoms),
                                     search=self.search, time_limit=self._remaining())
            if fd.cost is None and fd.solvable is None:
                raise TimeLimit(self._limit_message())
            got = INF if fd.cost is None else float(fd.cost)
        self._distances[key] = got
        return got

    def explicable(self, edits: Iterable[Edit], step: int) -> bool | None:
        """Whether action ``step`` (1-based) is explicable in the updated model, by the
        model-based labeller's rule (spec 3.4, the model's costs): it strictly shortens the
        optimal distance to the goal. None when the plan cannot be followed there."""
        key = frozenset(edits)
        got = self._states(key)
        if got is None:
            return None
        task, states = got
        return self.distance(key, task, states[step]) < \
            self.distance(key, task, states[step - 1])

    def _per_action(self, max_size: int) -> tuple[list[dict[str, Any]], bool]:
        """Per action the human cannot explain: the fewest edits that make it explicable
        (searched up to ``max_size`` edits, the explanation's size, which makes every
        action of positive cost explicable). Stops at the time limit, marking the actions
        not done (``"stopped": true``); the flag is False then."""
        out: list[dict[str, Any]] = []
        try:
            for step, action in enumerate(self.plan, 1):
                if self.explicable((), step):
                    continue
                out.append({"step": step, "action": action, "edits": None, "stopped": True})
                found = None
                for size in range(1, max(max_size, 1) + 1):
                    found = next((e for e in self._subsets(size) if self.explicable(e, step)),
                                 None)
                    if found is not None:
                        break
                out[-1].update(edits=None if found is None else [e.to_json() for e in found],
                               stopped=False)
        except TimeLimit:
            return out, False
        return out, True


def _relevance(task: Task, models: ModelPair) -> tuple[set[int], list[Any]]:
    """Facts and ground actions of ``task`` relevant to its goal: backward from the goal
    facts through the axioms and the actions adding a relevant fact, whose preconditions
    (both models' literals) become relevant."""
    relevant = set(iter_bits(task.goal))
    for atom in (models.agent_goal or []) + (models.human_goal or []):
        f = task.fact(atom)
        if f is not None:
            relevant.add(f)
    extra: dict[int, set[int]] = {}
    for op in task.operators:
        more = {task.fact(lit) for lit in models.literals(op.schema, op.args)}
        extra[op.index] = {f for f in more if f is not None} | set(op.pre_facts)
    ops: dict[int, Any] = {}
    changed = True
    while changed:
        changed = False
        for ax in task.axioms:
            if (ax.effect.bit_length() - 1) in relevant:
                new = set(ax.condition_facts) - relevant
                if new:
                    relevant |= new
                    changed = True
        for op in task.operators:
            if op.index in ops or not any(f in relevant for f in op.add_facts):
                continue
            ops[op.index] = op
            relevant |= extra[op.index]
            changed = True
    return relevant, list(ops.values())
