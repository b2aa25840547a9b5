"""FF-EXPD's obfuscating objective (plans people find hard to explain or predict): the
evaluator with the length guard."""

from __future__ import annotations

from collections.abc import Sequence

from explicable.heuristics.relaxed import INF
from explicable.model.task import Operator
from explicable.search.common import Node
from explicable.synthesis.evaluator import ExpdEvaluator


class ObfuscatingEvaluator(ExpdEvaluator):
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
