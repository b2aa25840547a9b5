"""Rollouts: a real completion of the plan from a search state, for FF-EXPD's ``π̄``.

From a state, a rollout descends the exact distance tables of FF-EXPD's split cost
estimate (:mod:`explicable.synthesis.ff_expd`, with unit weights)

    e(s) = h*_G(s) + Σ_g (h*_{G+g}(s) − h*_G(s))

down to the agent's goal ``G'``: each step takes the successor of least ``(e, h*_G)`` that
the rollout has not visited yet (ties: a state whose rollout is already known, then the
operator order). With one private goal fact ``e = h*_{G+g}`` and the rollout is an optimal
plan; with more it is a greedy tour of them.

**Private weight** (``private_weight`` λ, 1 by default). A policy with another λ descends
``h*_G + λ · Σ_g (h*_{G+g} − h*_G)`` instead (ties: ``h*_G``): above 1 it turns aside for
the private goal facts sooner, below 1 later. Greedy tours of different λ serve the private
goals in different orders, which the plan improvement (:mod:`explicable.synthesis.improve`)
uses as further completions.

**Action costs.** The tables count actions (``h*`` is the human's unit-cost view), so in a
task with action costs a rollout is a plan of fewest actions by the human's measure, not
the agent's cheapest; among successors of equal estimate it takes the cheaper action
first. Its cost in the agent's model (:meth:`Rollouts.cost`) is what FF-EXPD counts as the
cost to go.

Unlike a relaxed plan, a rollout is a sequence of applicable actions with states, so all the
model's features, the state-based ones too, describe it. Each step's label scores are
folded into backward Viterbi messages (:meth:`ViterbiDecoder.prepend_messages`), and a
state's rollout is its first step plus the rollout of the state after it: rollouts are
cached per state and rollouts that meet share everything after the meeting point, so a
node costs one feature item per state no rollout has visited before. The policies of one
task share the messages too: a step followed by the same messages object gives the same
messages, so rollouts of different policies that end alike end in the same objects (about
30 % of the steps of E3's rollouts on the rover).
"""

from __future__ import annotations

from typing import Any, Protocol

from explicable.crf.decode import SuffixMessages, ViterbiDecoder
from explicable.features import Featurizer
from explicable.model.task import Operator, Task

_UNKNOWN = object()


class SplitEstimate(Protocol):
    """What guides a rollout: FF-EXPD's split estimate of a state (``(h*_G, the private
    goal facts' extra)``, None where unknown or a dead end)."""

    def split(self, state: int) -> tuple[int, int] | None:
        """The estimate of ``state``."""
        ...


class Rollouts:
    """Rollouts of one task (goal ``G'``) guided by ``public``'s exact tables, labelled
    with ``featurizer``'s items and ``decoder``'s weights; cached per state.

    ``reverse`` breaks the last ties by the reverse operator order: another rollout policy,
    whose completions differ where the estimate does not decide. ``share``: another
    policy's rollouts of the same task, whose estimates, successors and label scores this
    one uses too (its own rollouts stay its own). ``private_weight``: the descent's λ
    (module docstring)."""

    def __init__(self, task: Task, public: SplitEstimate, featurizer: Featurizer,
                 decoder: ViterbiDecoder, reverse: bool = False,
                 share: Rollouts | None = None, private_weight: float = 1.0):
        self.task = task
        self.public = public
        self.featurizer = featurizer
        self.decoder = decoder
        self.reverse = reverse
        self.private_weight = float(private_weight)
        #: state -> (length, backward messages or None when the state is a goal), or None
        #: when no rollout could be made from it
        self._done: dict[int, tuple[int, SuffixMessages | None] | None] = {}
        #: state -> (its rollout's first operator, the state after it)
        self._next: dict[int, tuple[Operator, int]] = {}
        #: state -> [(estimate, operator, next state)] of its successors with a known
        #: estimate
        self._succ: dict[int, list[tuple[tuple[int, int], Operator, int]]] = {}
        self._estimates: dict[int, tuple[int, int] | None] = {}
        #: state -> the agent's cost of its rollout (alongside ``_done``)
        self._costs: dict[int, int] = {}
        #: (state, operator index) -> label scores of that step's item when it is not a
        #: plan's last action: what the search's own prefix items need too
        self.rows: dict[tuple[int, int], Any] = {}
        #: the same for steps that are a plan's last action (their items differ)
        self._last_rows: dict[tuple[int, int], Any] = {}
        #: (state, operator index, id of the messages after the step) -> the messages from
        #: the state: rollouts of several policies that end the same way share their
        #: messages object by object (the key's messages stay alive in the value's tail)
        self._messages: dict[tuple[int, int, int], SuffixMessages] = {}
        if share is not None:
            self._succ, self._estimates, self.rows = share._succ, share._estimates, share.rows
            self._last_rows, self._messages = share._last_rows, share._messages
        #: the policy whose rollouts this one's take over where they coincide (a reverse
        #: policy sharing a forward one's tables): where both take the same step to states
        #: with the same rollout, the rollouts are the same, and so is the tuple
        self._twin = share if share is not None and reverse and not share.reverse \
            and share.private_weight == self.private_weight else None

    def estimate(self, state: int) -> tuple[int, int] | None:
        """``(e, h*_G)`` of ``state`` (module docstring); None when a table does not know
        the state or a private goal fact cannot be reached (a dead end)."""
        got = self._estimates.get(state, _UNKNOWN)
        if got is _UNKNOWN:
            split = self.public.split(state)
            got = None if split is None else (split[0] + split[1], split[0])
            self._estimates[state] = got
        return got  # type: ignore[return-value]

    def successors(self, state: int) -> list[tuple[tuple[int, int], Operator, int]]:
        """The applicable operators with the state each leads to and its estimate."""
        got = self._succ.get(state)
        if got is None:
            task = self.task
            apply, estimates, split = task.apply, self._estimates, self.public.split
            got = []
            for op in task.applicable(state):
                s2 = apply(state, op)
                e = estimates.get(s2, _UNKNOWN)   # :meth:`estimate`, inlined
                if e is _UNKNOWN:
                    sp = split(s2)
                    e = estimates[s2] = None if sp is None else (sp[0] + sp[1], sp[0])
                if e is not None:
                    got.append((e, op, s2))
            self._succ[state] = got
        return got

    def get(self, state: int) -> tuple[int, Any] | None:
        """``(length, backward messages)`` of the rollout from ``state`` (messages None
        for a goal state), or None when the descent fails (an unknown estimate, or no new
        successor within the step bound)."""
        got = self._done.get(state, _UNKNOWN)
        if got is not _UNKNOWN:
            return got  # type: ignore[return-value]
        task, done = self.task, self._done
        chain: list[tuple[int, Operator, int]] = []
        seen = {state}
        start = self.estimate(state)
        limit = 4 * (start[0] + 4) if start is not None else 0
        s = state
        end = None   # the known rollout the chain ends on; None: the descent failed
        sign = -1 if self.reverse else 1
        lam = self.private_weight
        while s not in done and not task.is_goal(s):
            best: tuple[Any, Operator, int] | None = None
            if len(chain) < limit:
                for e, op, s2 in self.successors(s):
                    if s2 in seen:
                        continue
                    if lam != 1.0:  # (h*_G + λ · extra, h*_G)
                        e = (e[1] + lam * (e[0] - e[1]), e[1])
                    key = (e, op.cost, s2 not in done or done[s2] is None, sign * op.index)
                    if best is None or key < best[0]:
                        best = (key, op, s2)
            if best is None:
                break
            chain.append((s, best[1], best[2]))
            s = best[2]
            seen.add(s)
        else:
            end = done.setdefault(s, (0, None))
            self._costs.setdefault(s, 0)
        if end is None:
            for s0, _, _ in chain:
                done[s0] = None
            done[state] = None
            return None
        n, messages = end
        cost = self._costs[s]
        dec, memo = self.decoder, self._messages
        twin = self._twin
        if twin is not None:
            t_done, t_next = twin._done, twin._next
            same = end == t_done.get(s)   # (the messages compare by identity)
        for s0, op, s1 in reversed(chain):
            if twin is not None and same:
                nxt = t_next.get(s0)
                if nxt is not None and nxt[0] is op and nxt[1] == s1:
                    got = done[s0] = t_done[s0]   # the twin's rollout from s0: the same
                    n, messages = got             # type: ignore[misc]
                    cost = self._costs[s0] = twin._costs[s0]
                    self._next[s0] = (op, s1)
                    continue
                same = False
            key = (s0, op.index, id(messages))
            got = memo.get(key)
            if got is None:
                got = memo[key] = dec.prepend_messages(self.row(s0, op, s1, last=n == 0),
                                                       messages)
            messages = got
            n += 1
            cost += op.cost
            done[s0] = (n, messages)
            self._costs[s0] = cost
            self._next[s0] = (op, s1)
        return done[state]

    def cost(self, state: int) -> int | None:
        """The agent's cost of the rollout from ``state`` (its length when every action
        costs 1); None when there is none."""
        if self.get(state) is None:
            return None
        return self._costs[state]

    def row(self, state: int, op: Operator, after: int, last: bool = False) -> Any:
        """The label scores of the step ``op`` from ``state`` to ``after`` (``last``: the
        plan's last action); kept in :attr:`rows` (the last actions' apart), and taken from
        there."""
        key = (state, op.index)
        if last:
            got = self._last_rows.get(key)
            if got is None:
                got = self._last_rows[key] = self.decoder.item_scores(
                    self.featurizer.step(op, state, after, last=True))
            return got
        got = self.rows.get(key)
        if got is None:
            got = self.rows[key] = self.featurizer.step_scores(op, state, after, self.decoder)
        return got

    def plan(self, state: int) -> list[Operator] | None:
        """The rollout's operators from ``state`` (for checks and display)."""
        if self.get(state) is None:
            return None
        out = []
        while state in self._next:
            op, state = self._next[state]
            out.append(op)
        return out

    def first(self, state: int) -> Operator | None:
        """The first operator of the rollout from ``state`` (None: a goal, or unknown)."""
        got = self._next.get(state)
        return None if got is None else got[0]

    def helpful(self, state: int, slack: int = 0) -> list[Operator]:
        """The operators that lower the estimate: the exact counterpart of FF's helpful
        actions. Possibly none (hill-climbing then looks past this node); on E3's problems
        that chose better than adding the rollout's first step or every operator. With
        ``slack`` > 0, also those that raise the estimate by less than ``slack`` (1: the
        sideways steps too)."""
        here = self.estimate(state)
        if here is None:
            return [op for _, op, _ in self.successors(state)]
        bound = (here[0] + slack, here[1]) if slack else here
        return [op for e, op, _ in self.successors(state)
                if e < here or (slack and e[0] < bound[0])]
