"""Goal-part and greedy features (``progress.groups``): how much of each part of the public goal is
left, and with what the action's progress goes together -- so rules that depend on which
tasks remain (priorities, "the last one of these") can be expressed.

Per item, after the action: ``gn:<group>=0|1|2|3+`` -- the open atoms of each goal group
(the public goal's atoms by predicate, as in :mod:`.progress`), and ``gopen=`` -- the groups
with open atoms (``none``); per action ``gr=dec|same|inc|inf`` -- the change of a
*greedy* estimate of the distance to the public goal, the length of the plan that always
serves the nearest target next (the progress features' targets and their relaxed distance,
ties to the lower operator; the target applied with its precondition forced), a judgement
without the optimal cost-to-go; and ``x:gr=…|appr=…``, ``x:gr=…|a=…``. On the items the other extractors built (run after them, like
:mod:`.history`), the conjunctions ``x:gn:<key>|<group>=<n>`` of the open counts before the
action with its ``appr=``, ``aim=``, ``geo:appr=`` and ``a=`` features, and
``x:gopen=…|<key>`` of the open groups with them.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence

from explicable.features.base import FeatureContext, Features, Slot
from explicable.features.progress import goal_model
from explicable.model.task import iter_bits

#: the keys of the other extractors that the open counts are joined with
JOIN = ("appr=", "aim=", "geo:appr=", "a=")


#: per public goal, the greedy estimates of the states seen (by their relevant facts)
GREEDY: Slot[dict[int, dict[int, int]]] = Slot("progress.groups greedy", lambda task: {})


def _n(k: int) -> str:
    return str(k) if k < 3 else "3+"


#: the most targets a greedy estimate serves before it gives up (``inf``)
GREEDY_STEPS = 60


def greedy_length(gm, state: int, memo: dict[int, int]) -> int:
    """The greedy estimate of ``state`` (module docstring); -1 when it gets stuck."""
    key = state & gm.relevant
    got = memo.get(key)
    if got is not None:
        return got
    cost, cur, path = 0, state, []
    for _ in range(GREEDY_STEPS):
        if cur & gm.goal == gm.goal:
            break
        k = cur & gm.relevant
        if k in memo and path:
            cost += memo[k] if memo[k] >= 0 else 0
            break
        s = gm.summary(cur)
        if not s.targets:
            cost = -1
            break
        a, d = min(s.targets, key=lambda t: (t[1], t[0]))
        path.append(k)
        cost += d + 1
        cur = gm.after_target(cur, a)
    else:
        cost = -1
    memo[key] = cost
    return cost


class GoalGroups:
    """The ``progress.groups`` extractor (module docstring)."""

    name = "progress.groups"
    needs_state = True

    def extract(self, context: FeatureContext) -> list[Features]:
        gm = goal_model(context)
        memo = context.cache.get(GREEDY).setdefault(context.goal, {})
        if len(memo) > 200_000:
            memo.clear()
        groups = gm.groups
        out: list[Features] = []
        prev = None
        for s in context.states:
            left = Counter(gm.group_of[f] for f in iter_bits(context.goal & ~s))
            f: Features = {f"gn:{g}={_n(left[g])}": 1.0 for g in groups}
            f["gopen=" + ("+".join(g for g in groups if left[g]) or "none")] = 1.0
            g = greedy_length(gm, s, memo)
            if prev is not None:
                f["gr=" + ("inf" if g < 0 or prev < 0 else "dec" if g < prev
                           else "same" if g == prev else "inc")] = 1.0
            prev = g
            out.append(f)
        return out

    def window(self, items: Sequence[Features]) -> None:
        """Add the conjunctions with the open counts before each action (in place)."""
        before = [k for k in items[0] if k.startswith(("gn:", "gopen="))]
        for i in range(1, len(items)):
            item = items[i]
            joins = [k for k in item if k.startswith(JOIN)]
            extra: Features = {}
            for gr in [k for k in item if k.startswith("gr=")]:
                for j in joins:
                    extra[f"x:{gr}|{j}"] = 1.0
            for b in before:
                tag = "x:gn:" if b.startswith("gn:") else "x:"
                for j in joins:
                    extra[f"{tag}{j}|{b[3:] if tag == 'x:gn:' else b}"] = 1.0
            before = [k for k in item if k.startswith(("gn:", "gopen="))]
            item.update(extra)
