"""Progress features (this project's own, spec section 4): how an action changes relaxed
distances to the public goal, in the human's view (every action costs 1).

Everything here is domain-independent; it needs only the grounded task and the public goal.
For each state ``s`` (cached, keyed by the facts relevant to the goal) one unit-cost relaxed
planning graph (:mod:`explicable.heuristics.layers`) gives

* ``h^FF`` (the relaxed plan's length) and ``h^max`` of the public goal;
* per *goal group* (the goal atoms of one predicate, e.g. all ``stored`` atoms) the distance
  to the group's nearest open atom;
* the *targets*: the non-transport operators that add a fact the relaxed plan still needs
  (a *transport* operator is one whose whole precondition is on one variable that it changes,
  e.g. ``navigate``: it moves something along a graph and serves no goal by itself), each
  with its distance (the layer at which it becomes applicable).

Per action ``a_i`` (state ``s = s_{i-1}`` to ``s' = s_i``) the features are the signs of the
changes of ``h^FF``, ``h^max`` and of each group's distance (``ff=dec``, ``g:stored=inc``, …),
the goal atoms achieved or destroyed, the closest group and the closest targets' action names
before and after (``near0=``, ``near1=``), the nearest target the action *approaches* (whose
distance drops; ``appr=load``) and whether it is the nearest target overall, and the closest
targets once the approached one is done (``aim=``: ``s`` with the target's precondition
forced, then the target applied) -- the relaxed counterpart of "what comes next". A few
conjunctions of these let the linear CRF express "progress *and* towards what".
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

from explicable.features.base import FeatureContext, Features, Slot
from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
from explicable.heuristics.index import RelaxationIndex, relaxation_index
from explicable.heuristics.layers import UNREACHED, RelaxedLayers
from explicable.model.task import Task, iter_bits

_MAX_CACHE = 200_000
#: goal models kept per task (rover scenarios of one grid share one task cache)
_MAX_GOALS = 64


@dataclass(slots=True)
class Summary:
    """The progress facts of one state (cached and shared: not to be changed; not frozen,
    which makes it cheaper to build)."""

    hff: int            # UNREACHED when the goal is relaxed-unreachable
    hmax: int
    open_goals: int     # bit set
    group_dist: dict[str, int]
    near: str           # "+".join(sorted schemas of the closest targets), or "none"
    near_d: int
    op_layer: list[int]
    targets: tuple[tuple[int, int], ...]   # (operator index, distance)


class GoalModel:
    """Per (task, public goal) precomputation: the unit-cost relaxed layers of the goal,
    the summary of each state seen (:meth:`summary`) and the exact distance tables
    (:meth:`exact_distances`), shared with FF-EXPD's split estimate."""

    def __init__(self, task: Task, goal: int, index: RelaxationIndex):
        self.task = task
        self.goal = goal
        self.layers = RelaxedLayers(task, goal, index)
        self.relevant = self.layers.relevant
        self.schemas = index.schemas
        self.transport = index.transport
        n_ops = len(task.operators)
        transport = self.transport
        self.targets = tuple(a for a in self.layers.actions
                             if a < n_ops and not transport[a])
        add_masks = index.add_masks
        self.target_adds = {a: add_masks[a] for a in self.targets}
        #: (operator index, bits it adds, schema) of each target
        self._targets = tuple((a, self.target_adds[a], self.schemas[a]) for a in self.targets)
        self.group_of: dict[int, str] = {}
        for f in iter_bits(goal):
            name = task.facts[f]
            self.group_of[f] = name[1:].split(" ", 1)[0].rstrip(")")
        self.groups = sorted(set(self.group_of.values()))
        self.cache: dict[int, Summary] = {}
        #: max_states -> the exact distances to the goal (:meth:`exact_distances`)
        self._exact: dict[int, ExactDistances] = {}
        #: (decoder, (extractor, projection, operator) -> label scores) of
        #: :meth:`ProgressFeatures.step_scores`
        self.step_rows: tuple[Any, dict[tuple[str, int, int], Any]] | None = None

    def exact_distances(self, max_states: int = 200_000) -> ExactDistances:
        """The exact unit-cost distances to the goal (:mod:`explicable.heuristics.exact`),
        built on first use from this model's layers."""
        got = self._exact.get(max_states)
        if got is None:
            got = self._exact[max_states] = ExactDistances(self.task, self.goal, self.layers,
                                                           max_states)
        return got

    def summary(self, state: int) -> Summary:
        """The progress facts of ``state`` (cached by its facts relevant to the goal)."""
        key = state & self.relevant
        s = self.cache.get(key)
        if s is not None:
            return s
        fl, ol, plan, needed = self.layers.explore_raw(state)
        open_goals = self.goal & ~state
        gd: dict[str, int] = {}
        hmax = 0
        group_of = self.group_of
        for f in iter_bits(open_goals):
            g = group_of[f]
            d = fl[f]
            if d > hmax:
                hmax = d
            if d < gd.get(g, UNREACHED + 1):
                gd[g] = d
        targets = []
        best = UNREACHED
        names: set[str] = set()
        for a, adds, schema in self._targets:
            d = ol[a]
            if d >= UNREACHED or not adds & needed:
                continue
            targets.append((a, d))
            if d < best:
                best, names = d, {schema}
            elif d == best:
                names.add(schema)
        s = Summary(len(plan) if plan is not None else UNREACHED, hmax, open_goals, gd,
                    "+".join(sorted(names)) or "none", best, ol, tuple(targets))
        if len(self.cache) > _MAX_CACHE:
            self.cache.clear()
        self.cache[key] = s
        return s

    def after_target(self, state: int, a: int) -> int:
        """``state`` with operator ``a``'s precondition forced, then ``a`` applied."""
        task = self.task
        op = task.operators[a]
        for p in op.pre_facts:
            state = (state & ~task.var_masks[task.fact_var[p]]) | (1 << p)
        return task.apply(state, op)


def _sign(d: int) -> str:
    return "dec" if d < 0 else ("inc" if d > 0 else "same")


#: ``ffd=`` features by change of h^FF, and ``nd1=`` by distances below 4
_FFD = {d: f"ffd={d}" for d in range(-3, 4)}
_ND1 = tuple(f"nd1={d}" for d in range(4))


def _closest_groups(gd: dict[str, int]) -> str:
    n = len(gd)
    if n == 1:
        for g, d in gd.items():
            return "unreachable" if d >= UNREACHED else g
    if n == 2:
        (g1, d1), (g2, d2) = gd.items()
        if d1 >= UNREACHED and d2 >= UNREACHED:
            return "unreachable"
        if d1 != d2:
            return g1 if d1 < d2 else g2
        return g1 + "+" + g2 if g1 < g2 else g2 + "+" + g1
    if not n:
        return "none"
    m = min(gd.values())
    if m >= UNREACHED:
        return "unreachable"
    return "+".join(sorted(g for g, d in gd.items() if d == m))


def _bucket(d: int) -> str:
    if d >= UNREACHED:
        return "inf"
    return str(d) if d < 4 else "4+"


#: the goal models of a task, by public goal (least recently used first)
GOAL_MODELS: Slot[OrderedDict[int, GoalModel]] = Slot("progress goal models",
                                                      lambda task: OrderedDict())


def goal_model(context: FeatureContext) -> GoalModel:
    """The (cached) per-goal precomputation of a context's task and public goal."""
    models = context.cache.get(GOAL_MODELS)
    gm = models.get(context.goal)
    if gm is None:
        gm = GoalModel(context.task, context.goal, relaxation_index(context.task))
        models[context.goal] = gm
        if len(models) > _MAX_GOALS:
            models.popitem(last=False)
    else:
        models.move_to_end(context.goal)
    return gm


class ProgressFeatures:
    """The ``progress`` extractor (see the module docstring); needs states.

    ``exact=True`` (the registered ``progress``) adds the sign of the change of the exact
    unit-cost distance ``h*`` (:mod:`explicable.heuristics.exact`) where the task is small
    enough; ``progress.relaxed`` is the same without it.
    """

    name = "progress"
    needs_state = True

    def __init__(self, exact: bool = True, max_states: int = 200_000):
        self.exact = exact
        self.max_states = max_states
        if not exact:
            self.name = "progress.relaxed"

    def _hstar(self, gm: GoalModel, context: FeatureContext) -> ExactDistances | None:
        """The goal model's exact distances (built on first use), None without ``exact``."""
        if not self.exact:
            return None
        return gm.exact_distances(self.max_states)

    def extract(self, context: FeatureContext) -> list[Features]:
        gm = goal_model(context)
        states = context.states
        sums = [gm.summary(s) for s in states]
        exact = self._hstar(gm, context)
        hstar = [None] * len(states) if exact is None else [exact(s) for s in states]
        first = sums[0]
        closest = [_closest_groups(x.group_dist) for x in sums]
        items: list[Features] = [{"near1=" + first.near: 1.0, "nd1=" + _bucket(first.near_d): 1.0,
                                  "cg1=" + closest[0]: 1.0}]
        for i in range(1, len(states)):
            key = _step_key(gm, context.ops[i - 1], states[i - 1], sums[i - 1], sums[i],
                            hstar[i - 1], hstar[i], closest[i - 1], closest[i])
            items.append(_step_features(key))
        return items

    def step_scores(self, context: FeatureContext, decoder: Any) -> Any:
        """The label scores of this extractor's features of a one-action context (the
        fast path of :meth:`explicable.features.Featurizer.step_scores`): the features are
        a function of a small key (:func:`_step_key`), whose scores are kept in
        ``decoder.memo``; most steps of a search share their key with an earlier one."""
        gm = goal_model(context)
        before = context.states[0]
        op = context.ops[0]
        # everything here depends on the facts relevant to the goal only (the summaries, the
        # exact distances, the states after a target are all keyed by them), so the scores
        # of an action from a projection are kept per goal model
        rows = gm.step_rows
        if rows is None or rows[0] is not decoder:
            rows = gm.step_rows = (decoder, {})
        near = (self.name, before & gm.relevant, op.index)
        got = rows[1].get(near)
        if got is not None:
            return got
        after = context.states[1]
        b, a = gm.summary(before), gm.summary(after)
        exact = self._hstar(gm, context)
        hb, ha = (None, None) if exact is None else (exact(before), exact(after))
        key = (self.name, _step_key(gm, op, before, b, a, hb, ha,
                                    _closest_groups(b.group_dist),
                                    _closest_groups(a.group_dist)))
        memo = decoder.memo
        got = memo.get(key)
        if got is None:
            got = memo[key] = decoder.item_scores(_step_features(key[1]))
        if len(rows[1]) > _MAX_CACHE:
            rows[1].clear()
        rows[1][near] = got
        return got


#: what determines the features of one action (:func:`_step_features`)
_StepKey = tuple


def _step_key(gm: GoalModel, op: Any, before: int, b: Summary, a: Summary,
              hb: int | None, ha: int | None, cb: str, ca: str) -> _StepKey:
    """The values the features of action ``op`` from ``before`` (summary ``b``, exact
    distance ``hb``, closest groups ``cb``) to the state after it (``a``, ``ha``, ``ca``)
    are made of; :func:`_step_features` spells them out."""
    ffd = None if b.hff >= UNREACHED or a.hff >= UNREACHED else a.hff - b.hff
    hs = None
    if ha is not None and hb is not None:
        if hb >= UNSOLVABLE or ha >= UNSOLVABLE:
            hs = "inf"
        else:
            hs = "dec" if ha < hb else ("inc" if ha > hb else "same")
    d = a.hmax - b.hmax
    hmax = "dec" if d < 0 else ("inc" if d > 0 else "same")
    group_of = gm.group_of
    ach: tuple[str, ...] = ()
    dels: tuple[str, ...] = ()
    if b.open_goals != a.open_goals:
        ach = tuple(group_of[g] for g in iter_bits(b.open_goals & ~a.open_goals))
        dels = tuple(group_of[g] for g in iter_bits(a.open_goals & ~b.open_goals))
    groups = tuple((g, "done" if g not in a.group_dist else _sign(a.group_dist[g] - d))
                   for g, d in b.group_dist.items())
    # targets approached by this action (distance drops), the nearest of them
    schemas = gm.schemas
    own = schemas[op.index]
    best = UNREACHED
    aimed: list[int] = []
    n_closer = n_farther = 0
    moving = gm.transport[op.index]
    for t, d in b.targets:
        if not moving and schemas[t] == own:
            continue
        d2 = a.op_layer[t]
        if d2 < d:
            n_closer += 1
            if d < best:
                best, aimed = d, [t]
            elif d == best:
                aimed.append(t)
        elif d2 > d:
            n_farther += 1
    if len(aimed) == 1:
        appr = schemas[aimed[0]]
    else:
        appr = "+".join(sorted({schemas[t] for t in aimed})) or "none"
    nearest = "yes" if aimed and best == b.near_d else "no"
    if moving:
        outs = set()
        for t in aimed:
            outs.add(gm.summary(gm.after_target(before, t)).near)
        aim = outs.pop() if len(outs) == 1 else ("mixed" if outs else "none")
    else:
        aim = a.near
    return (ffd, hs, hmax, ach, dels, groups, cb, ca, b.near, a.near, a.near_d, appr,
            nearest, n_closer == 0 and n_farther > 0, aim, own)


def _step_features(key: _StepKey) -> Features:
    """The features of one action from its :func:`_step_key` (module docstring)."""
    (ffd, hs, hmax, ach, dels, groups, cb, ca, near0, near1, near_d, appr, nearest,
     retreat, aim, own) = key
    f: Features = {}
    if ffd is None:
        ff = "inf"
    else:
        ff = "dec" if ffd < 0 else ("inc" if ffd > 0 else "same")
        f[_FFD[ffd] if -3 <= ffd <= 3 else ("ffd=-3" if ffd < 0 else "ffd=3")] = 1.0
    f["ff=" + ff] = 1.0
    if hs is not None:
        f["h*=" + hs] = 1.0
    f["hmax=" + hmax] = 1.0
    for g in ach:
        f["ach:" + g] = 1.0
    for g in dels:
        f["del:" + g] = 1.0
    for g, sign in groups:
        f[f"g:{g}={sign}"] = 1.0
    f["cg0=" + cb] = 1.0
    f["cg1=" + ca] = 1.0
    f["near0=" + near0] = 1.0
    f["near1=" + near1] = 1.0
    f[_ND1[near_d] if 0 <= near_d < 4 else "nd1=" + _bucket(near_d)] = 1.0
    f["appr=" + appr] = 1.0
    f["apprN=" + nearest] = 1.0
    if retreat:
        f["retreat"] = 1.0
    f["aim=" + aim] = 1.0
    f[f"x:ff={ff}|appr={appr}|n={nearest}"] = 1.0
    if hs is not None:
        f[f"x:h*={hs}|appr={appr}|n={nearest}"] = 1.0
        f[f"x:h*={hs}|a={own}"] = 1.0
        f[f"x:h*={hs}|appr={appr}|aim={aim}"] = 1.0
    f[f"x:a={own}|appr={appr}|n={nearest}"] = 1.0
    f[f"x:a={own}|ff={ff}"] = 1.0
    f[f"x:appr={appr}|aim={aim}"] = 1.0
    f[f"x:a={own}|near1={near1}"] = 1.0
    return f
