"""FF-EXPD's node evaluator (:class:`ExpdEvaluator`): each successor ``n`` is scored by
labelling ``π̄`` = (the plan to ``n``, with plan features) + (a completion of the plan
from ``n``) with the learned model, and combining ``θ̂``, ``β̂`` with a cost-to-go
estimate:

    h(n) = w_cost · h_cost(n) + w_θ · (1 − θ̂) · N̄ + w_β · (1 − β̂) · (N̄ + 1)

where ``N̄`` is the number of actions of ``π̄``: the penalty terms are the predicted number
of inexplicable actions and of unpredictable label pairs of ``π̄``, in the same unit as
``h_cost`` (actions). ``w_β = 0`` gives the paper's θ-only variant, ``w_θ = 0`` the β-only
one.

**The completion** (``suffix``). ``"relaxed"`` is the paper's: FF's relaxed plan from
``n``, described by the state-free features only. ``"rollout"`` (the default) is a real
plan from ``n`` to the agent's goal ``G'`` that descends the exact tables of the split
estimate (:mod:`explicable.synthesis.estimate`, :mod:`explicable.synthesis.rollout`),
labelled with every feature; then ``h_cost`` is the rollout's length and the helpful
actions are the operators that lower the exact estimate. A relaxed plan has no order the
human would see and no progress to label. Rollouts need the split estimate's tables;
where they are missing or a descent fails, the node gets the relaxed completion.

**Action costs.** The exact tables count actions (the human's unit-cost ``h*``), so with
action costs they only guide the rollouts (fewest actions, cheaper actions first on
ties), and a rollout's cost to go is its cost in the agent's model; the relaxed
completion is then priced by ``h_FF`` in the agent's costs.

**The lookahead** (``lookahead``). A node's ``h`` is the least of its own and, over its
helpful children, of the step's cost plus the child's ``h``, so a node is judged by its
best next step, as a rollout algorithm improves on its base policy. It applies to
hill-climbing only unless ``fallback_lookahead`` (:meth:`ExpdEvaluator.on_fallback`).

**Rollout policies** (``policies``). With 2 a second rollout policy breaks the last ties
of its descent in the reverse operator order, and a node's own ``h`` is the better of
the two completions.

**Detours** (:attr:`ExpdEvaluator.detours`): hill-climbing's candidates are the actions
that lower the rollouts' estimate, or every applicable action, or the sideways ones too.

The labelling of the plan so far is cached in each node (a Viterbi prefix state) and each
completion's labelling is kept as backward Viterbi messages, so scoring a successor costs
one feature item and joining the two, not labelling the whole prefix.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from explicable.crf.estimator import LabelModel
from explicable.errors import InputError
from explicable.features import featurizer_for
from explicable.features.base import Slot
from explicable.heuristics.relaxed import INF, Relaxation, helpful
from explicable.model.task import Operator, Task
from explicable.search.common import Node
from explicable.synthesis.estimate import PublicDistance
from explicable.synthesis.rollout import Rollouts
from explicable.synthesis.settings import H_COSTS, SUFFIXES, parse_weights

#: the most prefix-state extensions an evaluator keeps (:meth:`ExpdEvaluator._extend`)
MAX_EXTENDED = 20_000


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
        self.public = PublicDistance.create(task, public_goal, self.featurizer.cache) \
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
