"""FF-EXPD: FF's search with a heuristic that includes the predicted explicability and
predictability of the plan (spec 6, paper Alg. 1).

Each successor ``n`` is scored by labelling ``π̄`` = (the plan to ``n``, with plan
features) + (a completion of the plan from ``n``) with the learned model, and combining
``θ̂``, ``β̂`` with a cost-to-go estimate:

    h(n) = w_cost · h_cost(n) + w_θ · (1 − θ̂) · N̄ + w_β · (1 − β̂) · (N̄ + 1)

where ``N̄`` is the number of actions of ``π̄``: the penalty terms are the predicted number
of inexplicable actions and of unpredictable label pairs of ``π̄``, in the same unit as
``h_cost`` (actions). ``w_β = 0`` gives the paper's θ-only variant, ``w_θ = 0`` the β-only one.

**The completion** (``suffix``). ``"relaxed"`` is the paper's: FF's relaxed plan from
``n``, described by the state-free features only (its actions have no states). ``"rollout"``
(the default) is a real plan from ``n`` to the agent's goal ``G'`` that descends the exact
tables of the split estimate below (:mod:`explicable.synthesis.rollout`), labelled with every
feature, the state-based ones too; then ``h_cost`` is the rollout's length and the helpful
actions are the operators that lower the exact estimate. A relaxed plan has no order the
human would see and no progress to label, so its ``θ̂`` mostly ranks relaxed plans, not
completions; on E3's kind of problem (``benchmarks/sweep_expd.py --keep-below 0.85``)
rollouts raised θ from 0.87 to 0.896-0.908 (the oracle's: 0.900-0.908) in less search
time. Rollouts need the
split estimate's tables; where they are missing (too large a task, more than
:data:`MAX_PRIVATE` private facts) or a descent fails, the node gets the relaxed
completion.

**Action costs.** The exact tables count actions (the human's unit-cost ``h*``), so with
action costs they only guide the rollouts (fewest actions, cheaper actions first on ties),
and a rollout's cost to go is its cost in the agent's model (:meth:`Rollouts.cost`); the
relaxed completion is then priced by ``h_FF`` in the agent's costs. On E7's building
(the robot's stairs cost 5, the human's 1) that raised FF-EXPD's θ from 0.581 (relaxed
completion, no gain over FF's 0.593) to 0.657, above the all-optimal oracle's 0.634
(``benchmarks/sweep_expd.py --domain building --problems 40 --seed 31``).

**The lookahead** (``lookahead``, on by default with rollouts). A rollout is one greedy
completion; with several hidden goals it can serve them in an order the human explains
worse than another. With the lookahead a node's ``h`` is the least of its own and, over its
helpful children, of the step's cost plus the child's ``h`` (whose ``π̄`` is the plan to
the node, the step, the child's rollout), so a node is judged by its best next step, as a
rollout algorithm improves on its base policy. Most of those children are the next hill-climbing step's
candidates, whose rollouts are then known. It applies to hill-climbing only: the complete
fallback search evaluates every successor and scores them without it
(:meth:`ExpdEvaluator.on_fallback`) unless ``fallback_lookahead``. On the full run's E3
problems it raises the θ-only variant's θ from 0.897 to 0.899 (the oracle's: 0.900) and the
β-only variant's β from 0.780 to 0.790 (the oracle's: 0.789), for about 10 % more search
time; both experiments use it (:data:`explicable.experiments.e3_e4.SEARCH`).

**Rollout policies** (``policies``). With ``policies=2`` a second rollout policy breaks the
last ties of its descent in the reverse operator order (:class:`Rollouts` ``reverse``,
sharing the first's estimates and label scores), and a node's own ``h`` is the better of
the two completions (the lookahead's children use the first). On E3's problems it raises
θ from 0.899 to 0.9004 (the oracle's: 0.9003) for about 12 % more search time; E3 uses it.

**Detours and the final choice** (``detours``, ``alternatives``). Hill-climbing's
candidates are the actions that lower the rollouts' estimate, so FF-EXPD never takes a
step the estimate does not reward, and its plans are within a few percent of the optimal
cost; yet the most explicable plans within 1.25× the optimal cost are slightly longer.
``detours=1`` lets hill-climbing consider every applicable action (``2``: those that keep
the estimate too). ``alternatives`` are further searches after the first (other weights,
detours, lookahead) with the same evaluator, whose rollouts and label scores they reuse;
the plan kept is the one of highest predicted θ̂ (β̂ for β-only weights) among those within
``select_ratio`` × the first plan's cost. E3 adds one detour search
(:data:`THETA_DETOURS`).

**Plan improvement** (``improve_rounds``). θ is a fraction, and the search's penalty counts
inexplicable actions, so it never lengthens a plan by actions the human explains; the
improvement (:mod:`explicable.synthesis.improve`) does: one-step deviations from the plan
completed by the rollouts, kept when the predicted θ̂ rises, within ``select_ratio`` × the
first plan's cost; with ``alternatives`` every plan is improved before the final choice.
Its completions are the search's rollout policies' and those of further policies that weigh
the private goals differently (``improve_weights``,
:data:`explicable.synthesis.improve.PRIVATE_WEIGHTS`), which serve them in other orders.
E3 and E7 use it.

**Beam search** (``beam_width``). Hill-climbing and the improvement move one step at a
time from one plan, so they keep the order in which the first steps serve the tasks; a
beam search over plan prefixes scored by the predicted θ̂ of prefix + rollout
(:mod:`explicable.synthesis.beam`, the search's rollout policies) adds its best plan to the
final choice, improved like the others (``plan --beam``: a width of
:data:`explicable.synthesis.beam.WIDTH`; E3 and E7 used it until the optimal plans below
made it nearly redundant, docs/results.md, session 10).

**Optimal plans** (``optimal_plans``, ``optimal_slack``). What the searches and the beam
still miss on E3's rover problems are mostly optimal plans, or plans one or two actions
longer, that serve the tasks in another order; with the exact tables, A* with their
consistent lower bound finds every state on a plan within ``optimal_slack`` of the optimal
cost (:mod:`explicable.search.optimal_dag`), and the plan of highest predicted θ̂ among
the first ``optimal_plans`` of them (:mod:`explicable.synthesis.optimal`) joins the final
choice, improved like the others. E3 and E7 label at most
:data:`explicable.synthesis.optimal.CAP` within a slack of
:data:`~explicable.synthesis.optimal.SLACK`.

**The cost-to-go** ``h_cost`` of the relaxed completion. ``"ff"`` is FF's ``h_FF`` for the
agent's goal. ``"split"`` (the default) separates what the human knows from what they do
not:

    h_cost(n) = h*_G(n) + w_private · Σ_g (h*_{G+g}(n) − h*_G(n))

``h*_G`` is the exact distance to the public goal that the progress features already
compute (:mod:`explicable.heuristics.exact`); ``h*_{G+g}`` is the exact distance to the public
goal plus one private goal fact ``g`` of ``G'`` (one more table per private fact; when ``g``
is a marker of the public table's moves, like the rover's ``visited`` facts, the table is
derived from the public one and its graph, :meth:`ExactDistances.with_marker`, with no
search of its own), so each term is the exact extra cost of ``g`` on top of ``G``. When a projection is too large or has no transport variable to compress it
(:mod:`explicable.heuristics.exact`), or there are more than :data:`MAX_PRIVATE` private
facts, the private part is the relaxed plan's extra cost instead: the cost of FF's relaxed
plan for ``G'`` minus that of its part that supports ``G`` (one exploration, never
negative). The split applies when every action costs 1 (the unit of ``h*``) and ``h*_G``
is available; otherwise ``h_cost = h_FF``.

The labelling of the plan so far is cached in each node (a Viterbi prefix state) and each
completion's labelling is kept as backward Viterbi messages (per state for rollouts, per
relaxed plan otherwise), so scoring a successor costs one feature item and joining the two,
not labelling the whole prefix. FF-EXPD still achieves the agent's full goal ``G'``: the
completions and the goal test use it.

**Shared work.** The searches of one problem (the alternatives of :func:`solve`, and the
calls that follow each other on the same task and goals, e.g. a user's second ``solve``
with other weights) share the split estimator (its exact tables) and the rollouts'
per-state tables: successors, estimates and each step's label scores, which depend on the
state alone; each search keeps its own rollouts, whose tie-breaks depend on what it met,
so every search finds the plan it finds alone (``tests/test_expd_sharing.py``). A second
search of an E3-like problem is about 3× faster than the first. The experiments time each
search on its own (:func:`forget_problems` before it): that is what a first call costs.
"""

from __future__ import annotations

import math
import time
from collections import OrderedDict
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from explicable.crf.estimator import LabelModel
from explicable.errors import InputError
from explicable.features import featurizer_for
from explicable.features.base import FeatureContext, Slot, TaskCache
from explicable.features.progress import GoalModel, goal_model
from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
from explicable.heuristics.index import relaxation_index
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import INF, Relaxation, helpful
from explicable.model.task import Operator, Task, iter_bits
from explicable.search import ff
from explicable.search.common import Node, SearchResult, collector_paused
from explicable.search.optimal_dag import OptimalDag, TooLarge, optimal_dag
from explicable.synthesis import beam, improve, optimal
from explicable.synthesis.rollout import Rollouts
from explicable.synthesis.settings import (
    BETA_ONLY,
    DEFAULT_WEIGHTS,
    DETOURS,
    H_COSTS,
    LENGTH_RATIO,
    OBJECTIVES,
    SELECT_RATIO,
    SUFFIXES,
    THETA_DETOURS,
    THETA_ONLY,
    ExpdReport,
    parse_alternative,
    parse_weights,
)

__all__ = ["BETA_ONLY", "DEFAULT_WEIGHTS", "DETOURS", "H_COSTS", "LENGTH_RATIO", "OBJECTIVES",
           "SELECT_RATIO", "SUFFIXES", "THETA_DETOURS", "THETA_ONLY", "ExpdEvaluator",
           "ExpdResult", "forget_problems", "optimal_graph", "parse_weights",
           "predicted_measures", "solve"]


#: the most prefix-state extensions an evaluator keeps (:meth:`ExpdEvaluator._extend`)
MAX_EXTENDED = 20_000
#: the most private goal facts that get their own exact projection (see the module docstring)
MAX_PRIVATE = 16
#: the largest projected state space of one private fact's exact distances
PRIVATE_MAX_STATES = 50_000

#: state-free extractors that describe each action on its own (its suffix item does not
#: depend on the other actions), so FF-EXPD can cache each operator's label scores
PER_ACTION = frozenset({"plan.action"})





#: per feature configuration, (decoder, (operator index, last) -> the label scores of the
#: operator's state-free suffix item); kept with the task's featurizer cache
OP_ROWS: Slot[dict[str, tuple[Any, dict[tuple[int, bool], Any]]]] = Slot(
    "ff_expd operator rows", lambda task: {})


class ExpdEvaluator:
    """The FF-EXPD node evaluator (see the module docstring)."""

    def __init__(self, task: Task, model: LabelModel, public_goal: int,
                 weights: Mapping[str, float] | str | None = None, h_cost: str = "split",
                 suffix: str = "rollout", lookahead: bool = True, policies: int = 1,
                 fallback_lookahead: bool = False):
        if h_cost not in H_COSTS:
            raise InputError(f"unknown h_cost {h_cost!r} (known: {', '.join(H_COSTS)})")
        self.task = task
        self.weights = parse_weights(weights)
        self.relaxation = Relaxation(task)
        self.featurizer = featurizer_for(task, public_goal, model.features_)
        self.decoder = model.decoder_
        self._suffix_cache: dict[tuple[int, ...], Any] = {}
        #: (id of a prefix state, id of a row) -> (them, the extended state) (:meth:`_extend`)
        self._extended: dict[tuple[int, int], tuple[Any, Any, Any]] = {}
        #: per operator, the label scores of its state-free item inside / at the end of a
        #: suffix, when the state-free extractors describe each action on its own
        self._op_rows: dict[tuple[int, bool], Any] | None = None
        if {e.name for e in self.featurizer.state_free} <= PER_ACTION:
            # kept with the task (shared by the problems of one grid)
            tables = self.featurizer.cache.get(OP_ROWS)
            key = str(self.featurizer.config)
            got = tables.get(key)
            if got is None or got[0] is not self.decoder:
                got = tables[key] = (self.decoder, {})
            self._op_rows = got[1]
        if suffix not in SUFFIXES:
            raise InputError(f"unknown suffix {suffix!r} (known: {', '.join(SUFFIXES)})")
        #: whether some action costs other than 1: then the split estimate (in actions)
        #: only guides the rollouts, and every cost to go is in the agent's costs
        self.costs = any(op.cost != 1 for op in task.operators)
        self.public = _PublicDistance.create(task, public_goal, self.featurizer.cache) \
            if h_cost == "split" and (suffix == "rollout" or not self.costs) else None
        self.h_cost = "split" if self.public is not None and not self.costs else "ff"
        self.rollouts = Rollouts(task, self.public, self.featurizer, self.decoder,
                                 share=self.public.rollout_tables(self.featurizer,
                                                                  self.decoder)) \
            if suffix == "rollout" and self.public is not None \
            and self.public.private is not None else None
        self.suffix = "rollout" if self.rollouts is not None else "relaxed"
        if policies not in (1, 2):
            raise InputError(f"policies must be 1 or 2, not {policies!r}")
        #: the further rollout policies (the reverse tie-break): a node's own h is the
        #: least over all policies' completions (the lookahead's children use the first)
        self.others: list[Rollouts] = [] if self.rollouts is None or policies == 1 else [
            Rollouts(task, self.public, self.featurizer, self.decoder, reverse=True,
                     share=self.rollouts)]
        self.policies = 1 + len(self.others)
        #: the plan improvement's further rollout policies, by private weight
        self._improvers: dict[float, list[Rollouts]] = {}
        #: one-step lookahead over the helpful actions (rollout completions only), in
        #: hill-climbing and, with ``fallback_lookahead``, in the complete fallback search
        self.lookahead = bool(lookahead) and self.rollouts is not None
        self.fallback_lookahead = bool(fallback_lookahead) and self.lookahead
        #: which actions hill-climbing considers (:data:`DETOURS`): 0 those that lower the
        #: rollouts' estimate, 1 every applicable one (detours the human may explain
        #: better), 2 the sideways ones too; set by :func:`solve`
        self.detours = 0

    def improvement_policies(self, weights: Sequence[float]) -> list[Rollouts]:
        """The rollout policies the plan improvement completes with: the search's, then
        for each private weight of ``weights`` (other than 1) a policy of each tie-break
        (kept with the evaluator: its searches and improvements share their rollouts)."""
        assert self.rollouts is not None
        out = [self.rollouts, *self.others]
        for lam in map(float, weights):
            if lam == 1.0:
                continue
            got = self._improvers.get(lam)
            if got is None:
                got = self._improvers[lam] = [
                    Rollouts(self.task, self.public, self.featurizer, self.decoder,
                             reverse=rev, share=self.rollouts, private_weight=lam)
                    for rev in (False, True)]
            out.extend(got)
        return out

    def root_payload(self, state: int) -> Any:
        # θ only: the labelling's prefix states skip β's bookkeeping
        return self.decoder.start(self.featurizer.first(state), beta=bool(self.weights["beta"]))

    def child_payload(self, parent: Node, op: Operator, state: int) -> Any:
        if self.rollouts is not None:   # shared with the rollouts' steps
            row = self.rollouts.row(parent.state, op, state)
        else:
            row = self.decoder.item_scores(self.featurizer.step(op, parent.state, state))
        return self._extend(parent.payload, row)

    def _extend(self, payload: Any, row: Any) -> Any:
        """``payload.extend_scores(row)``, kept per (prefix state, row) while both live: the
        lookahead extends a node's labelling by its helpful children's steps, and
        hill-climbing then extends it by the same steps for the children it evaluates
        (about a third of the extensions on E3's and E7's problems)."""
        key = (id(payload), id(row))
        got = self._extended.get(key)
        if got is not None and got[0] is payload and got[1] is row:
            return got[2]
        child = payload.extend_scores(row)
        if len(self._extended) >= MAX_EXTENDED:
            self._extended.clear()
        self._extended[key] = (payload, row, child)
        return child

    def _suffix(self, ops: Sequence[Operator]) -> Any:
        key = tuple(op.index for op in ops)
        got = self._suffix_cache.get(key)
        if got is None:
            if not ops:
                got = None
            elif self._op_rows is not None:
                rows = self._op_rows
                last = len(ops) - 1
                stack = [rows.get((i, False)) for i in key]
                stack[last] = rows.get((key[last], True))
                for j, row in enumerate(stack):
                    if row is None:
                        stack[j] = self._new_op_row(ops[j], j == last)
                got = self.decoder.suffix_messages(np.array(stack))
            else:
                got = self.decoder.suffix_messages(
                    self.decoder.state_scores(self.featurizer.suffix(list(ops))))
            if len(self._suffix_cache) > 50_000:
                self._suffix_cache.clear()
            self._suffix_cache[key] = got
        return got

    def _new_op_row(self, op: Operator, last: bool) -> Any:
        """The label scores of ``op``'s suffix item (``last``: the suffix's last), kept."""
        row = self.decoder.state_scores(self.featurizer.suffix([op], end=last))[0]
        self._op_rows[(op.index, last)] = row  # type: ignore[index]
        return row

    def measures(self, node: Node, relaxed: Sequence[Operator]) -> tuple[float, float]:
        """``(θ̂, β̂)`` of the node's plan so far followed by ``relaxed``."""
        scores = self._suffix(relaxed)
        if not self.weights["beta"]:
            return node.payload.finish_theta(scores), 0.0
        if scores is None:
            return node.payload.finish(())
        return node.payload.finish_messages(scores)

    def evaluate(self, node: Node) -> tuple[float, Sequence[Operator]]:
        w = self.weights
        if self.rollouts is not None:
            got = self.rollouts.get(node.state)
            if got is not None:
                helpful_ops = self.rollouts.helpful(node.state)
                if not (w["theta"] or w["beta"]):
                    return w["cost"] * self._to_go(self.rollouts, node.state, got), \
                        helpful_ops
                h = self._rollout_h(node.payload, node.depth, got,
                                    self._to_go(self.rollouts, node.state, got))
                for other in self.others:
                    more = other.get(node.state)
                    if more is not None and more is not got:  # (the same rollout: same h)
                        h = min(h, self._rollout_h(node.payload, node.depth, more,
                                                   self._to_go(other, node.state, more)))
                if self.lookahead:
                    h = min(h, self._look(node, helpful_ops))
                if self.detours == 1:
                    return h, list(self.task.applicable(node.state))
                if self.detours:
                    return h, self.rollouts.helpful(node.state, slack=1)
                return h, helpful_ops
        if self.public is not None and not self.costs:
            rp = self.relaxation.relaxed_plan_split(node.state, self.public.goal)
            if rp is None:
                return INF, ()
            h_ff, plan, h_ff_public = rp
            h_cost = self.public.cost(node.state, h_ff, h_ff_public, w["private"])
            if h_cost == INF:
                return INF, ()
        else:
            rp2 = self.relaxation.relaxed_plan(node.state)
            if rp2 is None:
                return INF, ()
            h_cost, plan = rp2
        if w["theta"] or w["beta"]:
            h = self._combine(h_cost, node.depth + len(plan), self.measures(node, plan))
        else:
            h = w["cost"] * h_cost
        return h, helpful(node.state, plan)

    def _to_go(self, rollouts: Rollouts, state: int, got: tuple[int, Any]) -> float:
        """The cost to go of ``state``'s rollout ``got``: its length, or with action costs
        its cost in the agent's model."""
        if not self.costs:
            return got[0]
        cost = rollouts.cost(state)
        return INF if cost is None else cost

    def _rollout_h(self, payload: Any, depth: int, got: tuple[int, Any],
                   to_go: float | None = None) -> float:
        """``h`` of a node at ``depth`` with labelling ``payload`` whose completion is the
        rollout ``got`` = (length, backward messages or None at a goal) of cost ``to_go``
        (default: its length)."""
        length, messages = got
        if to_go is None:
            to_go = length
        if not self.weights["beta"]:  # θ only: the messages count the explicable actions
            measures = (payload.finish_theta(messages), 0.0)
        elif messages is None:
            measures = payload.finish(())
        else:
            measures = payload.finish_messages(messages)
        return self._combine(to_go, depth + length, measures)

    def _look(self, node: Node, ops: Sequence[Operator]) -> float:
        """The one-step lookahead: the least, over ``ops``, of the step's weighted cost plus
        the ``h`` of the child it leads to, whose ``π̄`` is (plan to ``node``) + the step +
        the child's rollout; ``inf`` when no rollout is known. The node's own rollout's first
        step is skipped: it gives the node's own ``h``."""
        rollouts, task = self.rollouts, self.task
        assert rollouts is not None
        own = rollouts.first(node.state)
        best = INF
        for op in ops:
            if own is not None and op.index == own.index:
                continue
            state = task.apply(node.state, op)
            got = rollouts.get(state)
            if got is None:
                continue
            row = rollouts.row(node.state, op, state, last=got[0] == 0)
            best = min(best, self.weights["cost"] * op.cost
                       + self._rollout_h(self._extend(node.payload, row), node.depth + 1, got,
                                         self._to_go(rollouts, state, got)))
        return best

    def on_fallback(self) -> None:
        """Called by :func:`explicable.search.ff.solve` before its complete search: the
        lookahead is for hill-climbing's choices only (the complete search evaluates every
        successor, about three times as many nodes)."""
        if not self.fallback_lookahead:
            self.lookahead = False

    def _combine(self, h_cost: float, n: int, measures: tuple[float, float]) -> float:
        """``f(θ̂, β̂, h_cost)`` for a ``π̄`` of ``n`` actions (module docstring)."""
        w = self.weights
        theta_hat, beta_hat = measures
        return (w["cost"] * h_cost + w["theta"] * (1.0 - theta_hat) * n
                + w["beta"] * (1.0 - beta_hat) * (n + 1))


class _PublicDistance:
    """The split ``h_cost`` (module docstring): ``h*_G`` from the progress features'
    per-goal model, plus the weighted extra cost of the private goal facts."""

    def __init__(self, task: Task, model: GoalModel):
        self.goal = goal = model.goal
        #: whether the private tables gave up (too large) during a search
        self.gave_up = False
        self._rollout_tables: dict[tuple[int, int], tuple[Any, Any, Rollouts]] = {}
        #: ``h*_G``: the goal model's exact distances (shared with the progress features)
        self.exact = exact = model.exact_distances()
        index = relaxation_index(task)
        private = list(iter_bits(task.goal & ~goal))
        #: (private fact bit, its exact distances) per private goal fact
        self.private: list[tuple[int, Any]] | None = None
        if len(private) <= MAX_PRIVATE:
            self.private = []
            for f in private:
                g = goal | (1 << f)
                table = ExactDistances.with_marker(exact, f, PRIVATE_MAX_STATES) \
                    or ExactDistances(task, g, RelaxedLayers(task, g, index),
                                      PRIVATE_MAX_STATES, base=exact)
                if table.transport is None:
                    # only the compressed search is cheap enough to run per private fact
                    self.private = None
                    break
                self.private.append((1 << f, table))
        #: :meth:`split`'s view of ``private``: per table, the bit that makes it skip the
        #: table (its marker fact, when the table is a marker's: once it holds it stays, no
        #: extra cost; else 0), the table's distances, its relevant facts and the table
        self._looks: list[tuple[int, dict[int, int], int, ExactDistances]] | None = None \
            if self.private is None else [
                (bit if table.base is not None else 0, table.dist, table.relevant, table)
                for bit, table in self.private]

    @classmethod
    def create(cls, task: Task, goal: int, cache: TaskCache) -> _PublicDistance:
        """The estimator of ``task`` (in actions: ``h*`` is unit-cost, whatever the task's
        action costs). The last :data:`KEEP_ESTIMATORS` are kept per (task cache, public
        goal, agent's goal): the searches of one problem (E3's and E4's, E7's two
        completions) share the exact tables, which hold the same distances whoever built
        them, and the rollouts' state tables (:meth:`rollout_tables`). Only the last few, so
        that a long run does not keep every problem's rollout tables alive (a later
        problem rarely has the same goals). An estimator whose private tables gave up (too
        large) is not shared: a new search starts afresh, as it did."""
        key = (id(cache), goal, task.goal)
        got = _ESTIMATORS.get(key)
        if got is not None and got[0] is cache and not got[1].gave_up:
            _ESTIMATORS.move_to_end(key)
            return got[1]
        made = cls(task, goal_model(FeatureContext(task, goal, [], [], cache)))
        _ESTIMATORS[key] = (cache, made)
        _ESTIMATORS.move_to_end(key)
        while len(_ESTIMATORS) > KEEP_ESTIMATORS:
            _ESTIMATORS.popitem(last=False)
        return made

    def rollout_tables(self, featurizer: Any, decoder: Any) -> Rollouts:
        """What the rollouts of every search with this estimator, ``featurizer`` and
        ``decoder`` share (:class:`Rollouts` ``share``): the successors and estimates of
        the states seen and the label scores of their steps, functions of the state alone
        (each search keeps its own rollouts, whose tie-breaks depend on what it met)."""
        key = (id(featurizer), id(decoder))
        got = self._rollout_tables.get(key)
        if got is None or got[0] is not featurizer or got[1] is not decoder:
            got = self._rollout_tables[key] = (featurizer, decoder, Rollouts(
                featurizer.task, self, featurizer, decoder))
        return got[2]

    def hstar(self, state: int) -> int | None:
        """``h*_G(state)``; None when unknown (too large a state space) or unsolvable."""
        d = self.exact(state)
        return None if d is None or d >= UNSOLVABLE else d

    def split(self, state: int) -> tuple[int, int] | None:
        """``(h*_G, Σ_g (h*_{G+g} − h*_G))`` of ``state`` from the exact tables; None when
        a table does not know the state (too large, or no per-fact tables) or some private
        fact cannot be reached with ``G`` (a dead end). (Called for every state a rollout
        meets: each table's own first look, a dictionary's, is made here.)"""
        looks = self._looks
        if looks is None:
            return None
        exact = self.exact
        if exact.failed:
            return None
        hstar = exact.dist.get(state & exact.relevant)
        if hstar is None:
            hstar = exact(state)
            if hstar is None:
                return None
        if hstar >= UNSOLVABLE:
            return None
        extra = 0
        for skip, dist, relevant, table in looks:
            if state & skip:
                continue  # a marker that holds stays: no extra cost
            d = dist.get(state & relevant)
            if d is None:
                d = table(state)
                if d is None:   # too large: the relaxed extra from now on
                    self.private = self._looks = None
                    self.gave_up = True
                    return None
            if d >= UNSOLVABLE:
                return None
            extra += d - hstar
        return hstar, extra

    def admissible(self, state: int, cutoff: float = INF) -> float | None:
        """``h*_G`` plus the largest extra cost of one private goal fact ``max_g (h*_{G+g}
        − h*_G)``, in actions: a lower bound on the actions to the agent's goal ``G'``, and
        consistent (a maximum of exact distances of projections); ``inf`` for a dead end
        (``G`` or a private fact cannot be reached), None when a table does not know the
        state (too large a state space, or no per-fact tables). Once the value so far is
        above ``cutoff`` it is returned as it is, without the remaining tables (A* with a
        bound, :func:`explicable.search.optimal_dag.optimal_dag`'s ``cutoff``)."""
        looks = self._looks
        if looks is None or self.exact.failed:
            return None
        hstar = self.exact(state)
        if hstar is None:
            return None
        if hstar >= UNSOLVABLE:
            return INF
        best = hstar
        for skip, _, _, table in looks:
            if best > cutoff:
                return best
            if state & skip:
                continue
            d = table(state)
            if d is None:
                return None
            if d >= UNSOLVABLE:
                return INF
            if d > best:
                best = d
        return best

    def cost(self, state: int, h_ff: float, h_ff_public: float, w_private: float) -> float:
        """``h_cost`` of ``state`` given FF's relaxed plan cost for ``G'`` and its public
        part's: ``inf`` when some private fact cannot be reached with ``G`` (a dead end),
        ``h_FF`` when ``h*_G`` is unknown."""
        hstar = self.hstar(state)
        if hstar is None:
            return h_ff
        split = self.split(state)
        if split is not None:
            return hstar + w_private * split[1]
        if self.private is not None:
            return INF  # a private fact is unreachable
        return hstar + w_private * (h_ff - h_ff_public)


#: the split estimators kept (:meth:`_PublicDistance.create`)
KEEP_ESTIMATORS = 4
#: (id of the task cache, public goal, agent's goal) -> (that cache, its estimator), the
#: least recently used first
_ESTIMATORS: OrderedDict[tuple[int, int, int], tuple[TaskCache, _PublicDistance]] = \
    OrderedDict()


def forget_problems() -> None:
    """Forget the split estimators kept for the searches that follow each other on a
    problem (:meth:`_PublicDistance.create`): the next search of any problem builds its
    exact tables and rollout tables afresh, as the first search of a problem does (for
    timing a search on its own: :func:`explicable.experiments.common.fresh_problem`)."""
    _ESTIMATORS.clear()




class _Guarded(ExpdEvaluator):
    """FF-EXPD with the obfuscation guard: a node whose depth plus its completion's length
    (the rollout's, else the relaxed plan's) exceeds ``max_length`` is a dead end; every
    applicable action counts as helpful (detours are what obfuscates)."""

    max_length: int = 0

    def evaluate(self, node: Node) -> tuple[float, Sequence[Operator]]:
        h, ops = super().evaluate(node)
        if h == INF:
            return h, ops
        got = self.rollouts.get(node.state) if self.rollouts is not None else None
        if got is not None:
            to_go = got[0]
        else:
            rp = self.relaxation.relaxed_plan(node.state)
            to_go = INF if rp is None else len(rp[1])
        if node.depth + to_go > self.max_length:
            return INF, ()
        # every applicable action is a candidate: helpful actions progress to the goal,
        # and detours are what obfuscates
        return h, list(self.task.applicable(node.state))




def predicted_measures(evaluator: ExpdEvaluator, plan: Sequence[Operator]
                       ) -> tuple[float, float]:
    """``(θ̂, β̂)`` of a whole plan from the evaluator's initial state, labelled by its
    model with every feature (what the final choice of :func:`solve` compares)."""
    task = evaluator.task
    states = [task.init]
    for op in plan:
        states.append(task.apply(states[-1], op))
    items = evaluator.featurizer.items(list(plan), states)
    return evaluator.decoder.start(items[0]).finish(items[1:])


def _choose(evaluator: ExpdEvaluator, plans: Sequence[list[Operator]], by: int,
            ratio: float, base: float | None = None
            ) -> tuple[int, list[tuple[float, float] | None]]:
    """The index of the plan of highest predicted measure ``by`` (0: θ̂, 1: β̂) among
    ``plans`` whose cost is at most ``ratio`` × the first's (ties: the earlier), and each
    plan's measures (None: over the bound, not labelled)."""
    bound = ratio * (evaluator.task.plan_cost(plans[0]) if base is None else base)
    got: list[tuple[float, float] | None] = []
    best = 0
    for i, plan in enumerate(plans):
        if evaluator.task.plan_cost(plan) > bound + 1e-9:
            got.append(None)
            continue
        got.append(predicted_measures(evaluator, plan))
        if got[i][by] > got[best][by]:  # type: ignore[index]
            best = i
    return best, got


@dataclass(frozen=True)
class ExpdResult(SearchResult):
    """FF-EXPD's :class:`~explicable.search.common.SearchResult` with its typed
    ``report`` (the settings it searched with, the final choice's numbers); ``info`` holds
    the underlying search's own (hill-climbing, fallback)."""

    report: ExpdReport | None = None


@collector_paused
def solve(task: Task, model: LabelModel, public_goal: int | Sequence[str] | None = None,
          weights: Mapping[str, float] | str | None = None, time_limit: float | None = None,
          node_limit: int | None = None, best_improvement: bool = True,
          h_cost: str = "split", suffix: str = "rollout", lookahead: bool = True,
          policies: int = 1, fallback_lookahead: bool = False, objective: str = "explicable",
          length_ratio: float = LENGTH_RATIO,
          alternatives: Sequence[Mapping[str, float] | str] = (),
          select_ratio: float = SELECT_RATIO, detours: int | str = 0,
          improve_rounds: int = 0, improve_depth: int = 1,
          improve_weights: Sequence[float] = improve.PRIVATE_WEIGHTS,
          beam_width: int = 0, optimal_plans: int = 0,
          optimal_slack: float = 0,
          on_plan: Callable[[str, Sequence[Operator], ExpdEvaluator], None] | None = None
          ) -> ExpdResult:
    """Plan with FF-EXPD for the task's (agent's) goal; ``public_goal`` (a bit set or atoms,
    default the task's goal) is what the human knows and what the features use.
    ``best_improvement``: hill-climbing takes the best improving child of a node rather
    than the first (more explicable plans for a few more evaluations). ``h_cost``:
    ``"split"`` or ``"ff"``; ``suffix``: ``"rollout"`` or ``"relaxed"``; ``lookahead``:
    score a node by its best helpful child's rollout too (module docstring).

    ``objective="obfuscate"`` (or a negative ``theta``/``beta`` weight) minimizes the
    predicted θ and/or β instead: the weights of θ and β turn negative (θ only when both
    are 0). Guard: FF plans first, and no plan longer than ``length_ratio`` × FF's is
    searched (nodes whose depth plus completion exceed it are dead ends); when the search
    finds none, FF's plan is returned (``report.obfuscation_guard == "ff"``). Plans reach the agent's
    whole goal either way.

    ``alternatives``: further weight settings (as ``weights``) searched after the first,
    with the same evaluator (its rollouts and label scores are kept, so a further search
    costs far less than the first); the plan returned is the one of highest predicted θ̂
    (β̂ when the main weights weigh β only) among those whose cost is at most
    ``select_ratio`` × the first plan's, the first on ties (``report.chosen``: its index,
    0 the first). Not with the obfuscating objective. Every search counts in ``time_s``.

    ``improve_rounds`` > 0: then improve the plan by one-step deviations completed by the
    rollouts, for at most that many rounds, within ``select_ratio`` × the first plan's
    cost (:func:`explicable.synthesis.improve.improve`; rollout completions only, the
    explicable objective only; ``report.improved``: the rounds that changed the plan);
    ``improve_weights``: the private weights of its further rollout policies (each with both
    tie-breaks; empty: the search's policies only).

    ``beam_width`` > 0: a beam search of that width adds its plan to the final choice
    (:mod:`explicable.synthesis.beam`; rollout completions only, the explicable objective
    only; ``report.beam``: whether it found a plan within the bound).

    ``optimal_plans`` > 0: the plan of highest predicted measure among at most that many
    optimal plans, or with ``optimal_slack`` plans of cost at most the optimal plus it,
    joins the final choice (module docstring; with the exact tables only, the explicable
    objective only; ``report.optimal``: the optimal cost, the bound, the plans labelled
    and whether the cap stopped them, or None when there is no graph of those plans: no
    exact tables, or A* gave up).

    ``on_plan``: called with ``("search", plan, evaluator)`` once the first search has a
    plan, before the final choice's further work (the anytime planner's first answer)."""
    if public_goal is None:
        goal = task.goal
    elif isinstance(public_goal, int):
        goal = public_goal
    else:
        goal = task.goal_from_atoms(public_goal)
    if objective not in OBJECTIVES:
        raise InputError(f"unknown objective {objective!r} (known: {', '.join(OBJECTIVES)})")
    w = parse_weights(weights)
    if objective == "obfuscate":
        w["theta"], w["beta"] = -abs(w["theta"]), -abs(w["beta"])
        if not (w["theta"] or w["beta"]):
            w["theta"] = -1.0
    obfuscate = w["theta"] < 0 or w["beta"] < 0
    start = time.perf_counter()
    base = None
    if obfuscate:
        if not math.isfinite(length_ratio) or length_ratio < 1:
            raise InputError(f"the length bound must be a number at least 1 (x FF's plan "
                             f"length), not {length_ratio:g}")
        base = ff.solve(task, time_limit=time_limit, node_limit=node_limit)
        if base.plan is None:
            return ExpdResult(None, None, base.expanded, base.evaluated, base.time_s,
                          base.solvable, "ff-expd", dict(base.info), ExpdReport(
                              weights=w, h_cost=h_cost, suffix=suffix, lookahead=lookahead,
                              policies=policies, fallback_lookahead=fallback_lookahead,
                              objective="obfuscate"))
    cls = _Guarded if obfuscate else ExpdEvaluator
    evaluator = cls(task, model, goal, w, h_cost, suffix, lookahead, policies,
                    fallback_lookahead)
    if base is not None:
        evaluator.max_length = max(len(base.plan or ()), int(length_ratio * len(base.plan or ())))
    evaluator.detours = parse_alternative({"detours": detours})[1]
    looks = evaluator.lookahead  # before the fallback search turns it off
    setup = time.perf_counter() - start
    if time_limit is not None:
        time_limit = max(0.0, time_limit - setup)
    if alternatives and obfuscate:
        raise InputError("alternative weights apply to the explicable objective only")
    if select_ratio < 1:
        raise InputError("the final choice's cost bound must be at least 1 (x the first "
                         "plan's cost)")
    others = [parse_alternative(a) for a in alternatives]
    if beam_width < 0:
        raise InputError(f"the beam width must be at least 0, not {beam_width}")
    width = beam_width if not obfuscate and evaluator.rollouts is not None else 0
    if optimal_plans < 0:
        raise InputError(f"the number of optimal plans must be at least 0, not {optimal_plans}")
    if optimal_slack < 0:
        raise InputError(f"the slack over the optimal cost must be at least 0, not "
                         f"{optimal_slack}")
    cap = optimal_plans if not obfuscate and evaluator.rollouts is not None else 0
    result = ff.solve(task, time_limit=time_limit, node_limit=node_limit, evaluator=evaluator,
                      name="ff-expd", first_improvement=not best_improvement)
    chosen: dict[str, Any] = {}
    first_cost = result.cost
    if on_plan is not None and result.plan is not None:
        on_plan("search", result.plan, evaluator)
    improving = (improve_rounds, improve_depth, tuple(improve_weights)) \
        if improve_rounds and not obfuscate and evaluator.rollouts is not None else None
    if (others or width or cap) and result.plan is not None:
        result, chosen = _alternatives(evaluator, result, others, looks, time_limit,
                                       node_limit, best_improvement, select_ratio, improving,
                                       width, cap, optimal_slack)
    elif improving is not None and result.plan is not None:
        deadline = None if time_limit is None else start + setup + time_limit
        result, more = _improved(evaluator, result, select_ratio * first_cost, improving,
                                 deadline)
        chosen.update(more)
    report = ExpdReport(
        weights=dict(evaluator.weights), h_cost=evaluator.h_cost, suffix=evaluator.suffix,
        lookahead=looks, policies=evaluator.policies,
        fallback_lookahead=evaluator.fallback_lookahead,
        objective="obfuscate" if obfuscate else "explicable", setup_s=setup,
        fallback=bool(result.info.get("fallback")), **chosen)
    if base is not None:
        bound = evaluator.max_length
        report = report.with_(length_bound=bound, ff_length=len(base.plan or ()),
                              obfuscation_guard="kept")
        if result.plan is None or len(result.plan) > bound:
            report = report.with_(obfuscation_guard="ff", stage="ff")
            result = replace(base, planner="ff-expd", expanded=base.expanded + result.expanded)
    # the evaluator's set-up (features, exact tables) is part of FF-EXPD's search time
    return ExpdResult(result.plan, result.cost, result.expanded, result.evaluated,
                      result.time_s + setup, result.solvable, "ff-expd", dict(result.info),
                      report)


def _improved(evaluator: ExpdEvaluator, result: SearchResult, bound: float,
              improving: tuple[int, int, tuple[float, ...]], deadline: float | None
              ) -> tuple[SearchResult, dict[str, Any]]:
    """:func:`explicable.synthesis.improve.improve` of the result's plan (its time added;
    ``improving``: the rounds, depth and private weights)."""
    assert evaluator.rollouts is not None and result.plan is not None
    t0 = time.perf_counter()
    w = evaluator.weights
    by = 1 if w["beta"] and not w["theta"] else 0
    rounds, depth, weights = improving
    got = improve.improve(evaluator, evaluator.improvement_policies(weights),
                          list(result.plan), bound, rounds, by, depth, deadline)
    spent = time.perf_counter() - t0
    plan = got.plan
    return replace(result, plan=plan, cost=evaluator.task.plan_cost(plan),
                   time_s=result.time_s + spent), {
        "improved": got.moves, "improve_candidates": got.candidates,
        "stage": "search+improve" if got.plan != list(result.plan) else "search",
        "improve_predicted": (round(got.start, 6), round(got.predicted, 6))}


def optimal_graph(evaluator: ExpdEvaluator, deadline: float | None = None,
                  slack: float = 0) -> OptimalDag | None:
    """The graph of the optimal plans of the evaluator's task, or with ``slack`` of the plans
    within it (:func:`explicable.search.optimal_dag.optimal_dag`), by A* with the exact tables' lower
    bound (:meth:`_PublicDistance.admissible`, times the cheapest action's cost) on the
    states by their facts relevant to the agent's goal; None without the tables, when a
    table does not know a state or A* gives up (more than
    :data:`~explicable.search.optimal_dag.MAX_EXPANSIONS` expansions, or at ``deadline``,
    a :func:`time.perf_counter` value)."""
    task, public = evaluator.task, evaluator.public
    if public is None or public.private is None:
        return None
    cheapest = min((op.cost for op in task.operators), default=1)

    def lower_bound(state: int, cutoff: float) -> float:
        # with zero-cost actions the actions left say nothing of the cost left, only
        # whether the goal is reachable (the bound 0 or inf; no cutoff then)
        d = public.admissible(state, cutoff if cheapest == 1 else
                              cutoff / cheapest if cheapest > 0 else INF)
        if d is None:
            raise TooLarge("an exact table does not know a state")
        return d if d == INF or cheapest == 1 else d * cheapest

    key = -1 if task.axioms else RelaxedLayers(task, task.goal,
                                                relaxation_index(task)).relevant
    try:
        return optimal_dag(task, lower_bound, key, deadline=deadline, slack=slack,
                           cutoff=True)
    except TooLarge:
        return None


def _best_optimal(evaluator: ExpdEvaluator, cap: int, slack: float, by: int,
                  deadline: float | None) -> tuple[optimal.OptimalChoice, dict[str, Any]] | None:
    """The plan within ``slack`` of the optimal cost of highest predicted measure
    (:func:`optimal.best_optimal`) and what to report of it, or None when there is no
    graph of those plans."""
    assert evaluator.rollouts is not None
    dag = optimal_graph(evaluator, deadline, slack)
    if dag is None:
        return None
    got = optimal.best_optimal(evaluator, dag, evaluator.rollouts, cap, by, deadline)
    if got is None:
        return None
    return got, {"cost": dag.cost, "bound": dag.bound, "plans": got.plans,
                 "capped": got.capped}






def _alternatives(evaluator: ExpdEvaluator, first: SearchResult,
                  others: list[tuple[dict[str, float], int, bool | None]], looks: bool,
                  time_limit: float | None,
                  node_limit: int | None, best_improvement: bool, ratio: float,
                  improving: tuple[int, int, tuple[float, ...]] | None = None,
                  width: int = 0, cap: int = 0, slack: float = 0
                  ) -> tuple[SearchResult, dict[str, Any]]:
    """The further searches of :func:`solve`'s ``alternatives`` and the final choice:
    (the chosen result, its time and node counts those of every search, the info to
    add)."""
    main, main_detours = evaluator.weights, evaluator.detours
    plans: list[list[Operator]] = [list(first.plan or ())]
    kinds = ["search"]  # the stage of each plan
    # (``time_limit`` is already what the set-up left)
    spent, expanded, evaluated = first.time_s, first.expanded, first.evaluated
    for w, detours, look in others:
        left = None if time_limit is None else time_limit - spent
        if left is not None and left <= 0:
            break
        evaluator.weights, evaluator.detours = w, detours
        evaluator.lookahead = looks if look is None else look and looks
        got = ff.solve(evaluator.task, time_limit=left, node_limit=node_limit,
                       evaluator=evaluator, name="ff-expd",
                       first_improvement=not best_improvement)
        spent += got.time_s
        expanded += got.expanded
        evaluated += got.evaluated
        if got.plan is not None:
            plans.append(list(got.plan))
            kinds.append("detours" if detours else "alternative")
    evaluator.weights, evaluator.detours = main, main_detours
    t0 = time.perf_counter()
    by = 1 if main["beta"] and not main["theta"] else 0
    base = evaluator.task.plan_cost(plans[0])
    deadline = None if time_limit is None else t0 + time_limit - spent
    moves = []
    found = None
    if width:
        found = beam.beam_plan(evaluator, [evaluator.rollouts, *evaluator.others], ratio * base,
                               width, by, deadline)
        if found is not None:
            plans.append(found.plan)
            kinds.append("beam")
    best_optimal: dict[str, Any] | None = None
    if cap:
        got_optimal = _best_optimal(evaluator, cap, slack, by, deadline)
        if got_optimal is not None:
            plans.append(got_optimal[0].plan)
            kinds.append("optimal")
            best_optimal = got_optimal[1]
    if improving is not None:  # each plan improved within the bound before the choice
        policies = evaluator.improvement_policies(improving[2])
        #: a plan found twice (the searches and the optimal plans often agree) is improved
        #: once: the same plan gives the same improvement
        done: dict[tuple[int, ...], improve.Improvement] = {}
        for k, plan in enumerate(plans):
            key = tuple(op.index for op in plan)
            got = done.get(key)
            if got is None:
                got = done[key] = improve.improve(evaluator, policies, plan, ratio * base,
                                                  improving[0], by, improving[1], deadline)
            if got.plan != plan:
                kinds[k] += "+improve"
            plans[k] = got.plan
            moves.append(got.moves)
    best, measures = _choose(evaluator, plans, by, ratio, base)
    spent += time.perf_counter() - t0
    plan = plans[best]
    result = replace(first, plan=plan, cost=evaluator.task.plan_cost(plan),
                     expanded=expanded, evaluated=evaluated, time_s=spent)
    more: dict[str, Any] = {"improved": tuple(moves)} if improving is not None else {}
    if width:
        more["beam"] = found is not None
    if cap:
        more["optimal"], more["optimal_ran"] = best_optimal, True
    return result, {**more, "chosen": best, "alternatives": len(plans) - 1, "stage": kinds[best],
                    "select_ratio": ratio, "candidates_predicted": tuple(
                        None if m is None else round(m[by], 6) for m in measures)}
