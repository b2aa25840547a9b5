"""The split cost-to-go of FF-EXPD (:mod:`explicable.synthesis.ff_expd`): what the human
knows apart from what they do not,

    h_cost(n) = h*_G(n) + w_private · Σ_g (h*_{G+g}(n) − h*_G(n))

``h*_G`` is the exact distance to the public goal that the progress features already
compute (:mod:`explicable.heuristics.exact`); ``h*_{G+g}`` is the exact distance to the
public goal plus one private goal fact ``g`` of the agent's goal ``G'`` (one more table per
private fact; when ``g`` is a marker of the public table's moves, like the rover's
``visited`` facts, the table is derived from the public one and its graph,
:meth:`~explicable.heuristics.exact.ExactDistances.with_marker`, with no search of its
own), so each term is the exact extra cost of ``g`` on top of ``G``. When a projection is
too large or has no transport variable to compress it, or there are more than
:data:`MAX_PRIVATE` private facts, the private part is the relaxed plan's extra cost
instead: the cost of FF's relaxed plan for ``G'`` minus that of its part that supports
``G`` (one exploration, never negative).

The same tables give the rollouts' descent (:mod:`explicable.synthesis.rollout`) and A*'s
lower bound for the near-optimal plans (:meth:`PublicDistance.admissible`).

The estimators of the last few problems are kept (:meth:`PublicDistance.create`), so that
the searches of one problem share their tables; :func:`forget_problems` forgets them.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Any

from explicable.features.base import FeatureContext, TaskCache
from explicable.features.progress import GoalModel, goal_model
from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
from explicable.heuristics.index import relaxation_index
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import INF
from explicable.model.task import Task, iter_bits
from explicable.synthesis.rollout import Rollouts

#: the most private goal facts that get their own exact projection (else the relaxed extra cost)
MAX_PRIVATE = 16
#: the largest projected state space of one private fact's exact distances
PRIVATE_MAX_STATES = 50_000


class PublicDistance:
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
    def create(cls, task: Task, goal: int, cache: TaskCache) -> PublicDistance:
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


#: the split estimators kept (:meth:`PublicDistance.create`)
KEEP_ESTIMATORS = 4
#: (id of the task cache, public goal, agent's goal) -> (that cache, its estimator), the
#: least recently used first
_ESTIMATORS: OrderedDict[tuple[int, int, int], tuple[TaskCache, PublicDistance]] = \
    OrderedDict()


def forget_problems() -> None:
    """Forget the split estimators kept for the searches that follow each other on a
    problem (:meth:`PublicDistance.create`): the next search of any problem builds its
    exact tables and rollout tables afresh, as the first search of a problem does (for
    timing a search on its own: :func:`explicable.experiments.common.fresh_problem`)."""
    _ESTIMATORS.clear()
