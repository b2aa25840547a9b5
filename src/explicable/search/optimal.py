"""Exact optimal distances to a goal in a human's model, at the size of users' domains.

:class:`OptimalDistances` answers ``h*(s)`` (fewest actions, or least cost) for the states
of many plans of one problem, sharing the work between them, and records which method gave
each distance (:attr:`OptimalDistances.methods`):

1. **Decomposition** (:func:`components`). The goal's atoms are split into parts whose
   *relevant variables* (the variables of the facts the part needs, backwards through the
   achievers' preconditions) are disjoint and such that no operator changes variables of
   two parts. Then ``h*`` is the sum of the parts' distances. Proof: the projections on
   the parts' variables are abstractions whose operator sets that change them are disjoint,
   so the sum of their distances is admissible; conversely an optimal plan of a part's
   projection needs only achievers of relevant facts (any other operator only sets a
   variable to a value no relevant operator needs, and dropping it keeps the plan valid),
   whose preconditions are relevant, so it runs in the real task from any state that
   agrees on the part's variables and changes no other part's variables; the parts' plans
   one after the other reach the goal with the summed cost. The condition is checked on the
   grounded model, not assumed.
2. **Tables** per part, shared by every state reachable from the roots seen so far (the
   initial state of a problem covers all its plans): with *symmetric objects*
   (:func:`symmetric_classes`: objects whose exchange maps the operators, their costs and
   the part's goal onto themselves, e.g. the public balls of gripper, and the other balls),
   the search runs on one canonical state per orbit (the objects' facts sorted), which keeps
   distances exact because an automorphism preserves them; without, the projected tables of
   :class:`explicable.heuristics.exact.ExactDistances`. Both explore forwards from the root
   and sweep backwards from the goal states, so one search gives every state's distance.
   Tasks with axioms (e.g. the blocks world's derived tower goal) or with action costs and
   no symmetry get no table: the in-process A* (h^max, at most ``max_states`` expansions)
   answers each state, memoized, as it is cheaper there than a table's whole space.
3. **Fast Downward** (A* with LM-cut, the blind heuristic with axioms) for each state no
   table covers (the table's search exceeded ``max_states``), one call a state, memoized;
   the states along the optimal plan it returns get their distances too (every suffix of
   an optimal plan is optimal), so a later plan state on that plan needs no call.
"""

from __future__ import annotations

import heapq
import re
from collections import Counter
from collections.abc import Callable, Sequence
from functools import lru_cache

from explicable.heuristics.exact import UNSOLVABLE, ExactDistances
from explicable.heuristics.layers import RelaxedLayers
from explicable.heuristics.relaxed import Relaxation
from explicable.model.task import Task, iter_bits
from explicable.search import astar, fast_downward

INF = float("inf")

#: method names, as reported
SYMMETRY, TABLE, FAST_DOWNWARD, GOAL = "symmetry-table", "table", "fast-downward", "goal"
#: the in-process A* (h^max), for tasks with axioms or costs, where no table is built
ASTAR = "astar"
#: a state on an optimal plan Fast Downward found for an earlier state
FAST_DOWNWARD_PLAN = "fast-downward-plan"


def achiever_closure(task: Task, goal: int) -> tuple[int, list[int]]:
    """The facts relevant for ``goal`` (the goal's, and backwards the preconditions of
    every operator and the conditions of every axiom that adds a relevant fact) and those
    operators' indices."""
    n = len(task.operators)
    adders: dict[int, list[int]] = {}
    conditions: list[tuple[int, ...]] = [op.pre_facts for op in task.operators]
    for op in task.operators:
        for f in op.add_facts:
            adders.setdefault(f, []).append(op.index)
    for k, ax in enumerate(task.axioms):  # an axiom's conditions are relevant too
        adders.setdefault(ax.effect.bit_length() - 1, []).append(n + k)
        conditions.append(ax.condition_facts)
    relevant = goal
    stack = list(iter_bits(goal))
    ops: set[int] = set()
    while stack:
        f = stack.pop()
        for a in adders.get(f, ()):
            if a in ops:
                continue
            ops.add(a)
            for p in conditions[a]:
                if not relevant >> p & 1:
                    relevant |= 1 << p
                    stack.append(p)
    return relevant, sorted(a for a in ops if a < n)


def components(task: Task, goal: int) -> list[int]:
    """The goal split into independent parts (bit sets, in the order of their lowest
    fact): parts whose relevant variables are disjoint and no operator changes variables of
    two of them (module docstring, 1.); one part when nothing splits, or with axioms."""
    facts = list(iter_bits(goal))
    if task.axioms or len(facts) < 2:
        return [goal] if goal else []
    fv, vm = task.fact_var, task.var_masks

    def var_bits(mask: int) -> int:
        out = 0
        for f in iter_bits(mask):
            out |= 1 << fv[f]
        return out

    parts = [(1 << f, var_bits(achiever_closure(task, 1 << f)[0])) for f in facts]
    effect_vars = []
    for op in task.operators:
        vs = 0
        for v, m in enumerate(vm):
            if op.clear & m or op.add & m:
                vs |= 1 << v
        effect_vars.append(vs)
    changed = True
    while changed:
        changed = False
        merged: list[tuple[int, int]] = []
        for g, vs in parts:
            for k, (g2, vs2) in enumerate(merged):
                if vs & vs2:
                    merged[k] = (g | g2, vs | vs2)
                    changed = True
                    break
            else:
                merged.append((g, vs))
        parts = merged
        if len(parts) < 2:
            break
        owner = {}
        for k, (_, vs) in enumerate(parts):
            for v in iter_bits(vs):
                owner[v] = k
        for vs in effect_vars:
            ks = {owner[v] for v in iter_bits(vs) if v in owner}
            if len(ks) > 1:
                ks_sorted = sorted(ks)
                first = ks_sorted[0]
                g, v0 = parts[first]
                for k in ks_sorted[1:]:
                    g |= parts[k][0]
                    v0 |= parts[k][1]
                parts = [p for k, p in enumerate(parts) if k not in ks] + [(g, v0)]
                changed = True
                break
    return sorted((g for g, _ in parts), key=lambda g: g & -g)


_ATOM = re.compile(r"[^\s()]+")


def _fact_objects(name: str) -> list[str]:
    """The arguments of a fact name (``(at b1 r)`` -> ``[b1, r]``; ``(not (p a))`` ->
    ``[a]``; ``(none-of var3)`` -> ``[]``)."""
    body = name[5:-1] if name.startswith("(not ") else name
    if body.startswith("(none-of "):
        return []
    return _ATOM.findall(body)[1:]


def _swap_name(name: str, a: str, b: str) -> str:
    def sub(m: re.Match) -> str:
        t = m.group(0)
        return b if t == a else a if t == b else t
    return _ATOM.sub(sub, name)


class _Objects:
    """Per-task index for the symmetry analysis: each fact's arguments, the facts and
    operators that name each object, the operators by fact (precondition or effect), each
    variable's "none of those" fact."""

    def __init__(self, task: Task):
        self.index = {name: f for f, name in enumerate(task.facts)}
        self.args = [_fact_objects(name) for name in task.facts]
        self.none_of = {task.fact_var[f]: f for f, name in enumerate(task.facts)
                        if name.startswith("(none-of ")}
        self.facts_of: dict[str, list[int]] = {}
        for f, args in enumerate(self.args):
            for o in set(args):
                self.facts_of.setdefault(o, []).append(f)
        self.ops_of: dict[str, list[int]] = {}
        self.ops_with: dict[int, list[int]] = {}
        for op in task.operators:
            for o in set(op.args):
                self.ops_of.setdefault(o, []).append(op.index)
            for f in set(op.pre_facts) | set(op.add_facts):
                self.ops_with.setdefault(f, []).append(op.index)

    def signature(self, task: Task, obj: str, goal: int) -> tuple:
        """A necessary condition for two objects to be exchangeable: the same predicates
        of their facts, schemas of their operators and goal facts."""
        facts = self.facts_of.get(obj, [])
        return (task.objects.get(obj),
                sorted(task.facts[f].split(" ", 1)[0] for f in facts),
                sorted(task.operators[a].schema for a in self.ops_of.get(obj, [])),
                sum(goal >> f & 1 for f in facts))

    def transposition(self, task: Task, a: str, b: str) -> dict[int, int] | None:
        """The exchange of ``a`` and ``b`` as a map of the facts it moves, or None when
        it does not map facts onto facts and variables onto variables."""
        image: dict[int, int] = {}
        for f in set(self.facts_of.get(a, [])) | set(self.facts_of.get(b, [])):
            g = self.index.get(_swap_name(task.facts[f], a, b))
            if g is None:
                return None
            if g != f:
                image[f] = g
        fv, vm = task.fact_var, task.var_masks
        for v in {fv[f] for f in image}:
            targets = {fv[image.get(f, f)] for f in iter_bits(vm[v])
                       if f != self.none_of.get(v)}
            if len(targets) > 1:
                return None
            w = targets.pop()
            none = self.none_of.get(v)
            if w != v and none is not None:
                other = self.none_of.get(w)
                if other is None:
                    return None
                image[none] = other
        return image

    def is_automorphism(self, task: Task, goal: int, image: dict[int, int], a: str,
                        b: str) -> bool:
        """Whether the exchange (``image``) maps ``goal`` and the operators with their
        costs onto themselves."""
        if _map_bits(goal, image) != goal:
            return False
        ops = set(self.ops_of.get(a, [])) | set(self.ops_of.get(b, []))
        for f in image:
            ops.update(self.ops_with.get(f, ()))
        for k in ops:
            op = task.operators[k]
            args = op.args
            other = op if a not in args and b not in args else \
                task.operator(_swap_name(op.name, a, b))
            if other is None or other.cost != op.cost or _map_bits(op.pre, image) != other.pre \
                    or _map_bits(op.add, image) != other.add \
                    or _map_bits(op.clear, image) != other.clear:
                return False
        return True


@lru_cache(maxsize=8)
def _objects(task: Task) -> _Objects:
    return _Objects(task)


def _map_bits(bits: int, image: dict[int, int]) -> int:
    out = 0
    for f in iter_bits(bits):
        out |= 1 << image.get(f, f)
    return out


def symmetric_classes(task: Task, goal: int) -> list[list[str]]:
    """Classes (two or more objects each) of objects of one type whose pairwise exchange
    is an automorphism of the task's operators (with their costs) and of ``goal``, so that
    any permutation within a class is; none with axioms."""
    if task.axioms or not task.objects:
        return []
    idx = _objects(task)
    by_sig: dict[tuple, list[str]] = {}
    for obj in sorted(task.objects):
        by_sig.setdefault(repr(idx.signature(task, obj, goal)), []).append(obj)
    out: list[list[str]] = []
    for objs in by_sig.values():
        classes: list[list[str]] = []
        for o in objs:
            for cls in classes:
                image = idx.transposition(task, cls[0], o)
                if image is not None and idx.is_automorphism(task, goal, image, cls[0], o):
                    cls.append(o)
                    break
            else:
                classes.append([o])
        out += [c for c in classes if len(c) > 1]
    return sorted(out, key=lambda c: (-len(c), c))


class _SymmetricTable:
    """Exact distances over canonical states: the task projected on the relevant facts of
    ``goal`` (only achievers of relevant facts are applied; exact, module docstring), one
    state per orbit of the chosen symmetric classes. A class is chosen when no relevant
    fact mentions two objects of chosen classes, so the facts of each object are its own
    and sorting the objects' fact patterns gives a canonical state of the orbit."""

    def __init__(self, task: Task, goal: int, classes: list[list[str]], unit: bool,
                 max_states: int):
        self.task, self.goal, self.unit, self.max_states = task, goal, unit, max_states
        relevant, ops = achiever_closure(task, goal)
        self.relevant = relevant
        idx = _objects(task)
        var_of_none = idx.none_of
        chosen: list[list[str]] = []
        taken: set[str] = set()
        for cls in sorted(classes, key=len, reverse=True):
            objs = set(cls) | taken
            if all(sum(a in objs for a in idx.args[f]) <= 1
                   for f in iter_bits(relevant)):
                chosen.append(cls)
                taken |= set(cls)
        # per class: each member's facts in one order (the first member's, mapped)
        self.groups: list[list[tuple[int, ...]]] = []
        member_of_obj: dict[str, tuple[int, int]] = {}
        owned = 0
        for ci, cls in enumerate(chosen):
            first = cls[0]
            own = [f for f in iter_bits(relevant) if first in idx.args[f]]
            nones = [var_of_none[v] for v in {task.fact_var[f] for f in own}
                     if v in var_of_none and all(
                         first in idx.args[g]
                         for g in iter_bits(task.var_masks[v]) if g != var_of_none[v])]
            own += [f for f in nones if relevant >> f & 1]
            members = [tuple(own)]
            for o in cls[1:]:
                image = idx.transposition(task, first, o)
                assert image is not None
                members.append(tuple(image.get(f, f) for f in own))
            for mi, o in enumerate(cls):
                member_of_obj[o] = (ci, mi)
                for f in members[mi]:
                    owned |= 1 << f
            self.groups.append(members)
        self.owned = owned
        self.classes = chosen
        # the relevant operators; each with the one chosen object it names, if one
        self.ops = []
        for a in ops:
            op = task.operators[a]
            named = [member_of_obj[x] for x in op.args if x in member_of_obj]
            who = named[0] if len(named) == 1 else None
            self.ops.append((op.pre, ~op.clear, op.add, 1 if unit else op.cost, who))
        self._sig: list[list[dict[int, int]]] = [[{} for _ in g] for g in self.groups]
        self._expand: list[list[dict[int, int]]] = [[{} for _ in g] for g in self.groups]
        self.dist: dict[int, float] = {}
        self.failed = False

    def canonical(self, state: int) -> tuple[int, list[list[int]]]:
        """The canonical form of a projected state and each class's sorted patterns."""
        out = state & ~self.owned
        sigs_all = []
        for ci, members in enumerate(self.groups):
            sig_memo, exp_memo = self._sig[ci], self._expand[ci]
            sigs = []
            for mi, facts in enumerate(members):
                memo = sig_memo[mi]
                key = 0
                for f in facts:
                    key |= state & (1 << f)
                s = memo.get(key)
                if s is None:
                    s = 0
                    for k, f in enumerate(facts):
                        if key >> f & 1:
                            s |= 1 << k
                    memo[key] = s
                sigs.append(s)
            sigs.sort()
            for mi, s in enumerate(sigs):
                memo = exp_memo[mi]
                e = memo.get(s)
                if e is None:
                    e = 0
                    for k, f in enumerate(members[mi]):
                        if s >> k & 1:
                            e |= 1 << f
                    memo[s] = e
                out |= e
            sigs_all.append(sigs)
        return out, sigs_all

    def _build(self, root: int) -> None:
        """Explore the canonical states reachable from ``root``, then run Dijkstra
        backwards from the goal states and the states already known."""
        known = self.dist
        goal = self.goal
        rel = self.relevant
        start, _ = self.canonical(root)
        index = {start: 0}
        states = [start]
        preds: list[list[tuple[int, int]]] = [[]]
        ops = self.ops
        limit = self.max_states
        i = 0
        while i < len(states):
            s = states[i]
            if s not in known and s & goal != goal:
                _, sigs = self.canonical(s)
                # one representative of objects with the same pattern: the first
                rep = [[mi == 0 or sg[mi] != sg[mi - 1] for mi in range(len(sg))]
                       for sg in sigs]
                for pre, keep, add, cost, who in ops:
                    if s & pre != pre or (who is not None and not rep[who[0]][who[1]]):
                        continue
                    n, _ = self.canonical((s & keep | add) & rel)
                    j = index.get(n)
                    if j is None:
                        index[n] = len(states)
                        states.append(n)
                        preds.append([(i, cost)])
                    else:
                        preds[j].append((i, cost))
                if len(states) > limit:
                    self.failed = True
                    return
            i += 1
        dist = [INF] * len(states)
        heap: list[tuple[float, int]] = []
        for j, s in enumerate(states):
            d = known.get(s)
            if d is None and s & goal == goal:
                d = 0
            if d is not None and d < INF:
                dist[j] = d
                heap.append((d, j))
        heapq.heapify(heap)
        while heap:
            d, j = heapq.heappop(heap)
            if d > dist[j]:
                continue
            for p, w in preds[j]:
                if d + w < dist[p]:
                    dist[p] = d + w
                    heapq.heappush(heap, (d + w, p))
        for j, s in enumerate(states):
            if s not in known:
                known[s] = dist[j]

    def __call__(self, state: int) -> float | None:
        if self.failed:
            return None
        key, _ = self.canonical(state & self.relevant)
        d = self.dist.get(key)
        if d is None:
            self._build(key)
            if self.failed:
                return None
            d = self.dist[key]
        return d


def goal_pairs(task: Task, goal: int) -> list[tuple[int, int]]:
    """The goal's facts as SAS+ ``(variable, value)`` pairs of the task model."""
    offsets = [m & -m for m in task.var_masks]
    return sorted((task.fact_var[f], (1 << f).bit_length()
                   - offsets[task.fact_var[f]].bit_length()) for f in iter_bits(goal))


class _FastDownward:
    """Fast Downward's optimal search for one state at a time, on the SAS+ text of the
    task with the state as initial state and ``goal`` as goal (unit costs: metric off).
    ``order``: the text keeps only these variables of the task model (``order[new] =
    old``), as :func:`explicable.model.ground.sas_for_goal` writes it; None: all."""

    def __init__(self, task: Task, goal: int, sas: str, unit: bool,
                 time_limit: float | None, order: list[int] | None = None):
        self.task, self.time_limit = task, time_limit
        head, rest = sas.split("begin_state\n", 1)
        _, tail = rest.split("end_goal\n", 1)
        if unit:
            head = head.replace("begin_metric\n1\nend_metric", "begin_metric\n0\nend_metric")
        self._head, self._tail = head, tail
        self._offsets = [m & -m for m in task.var_masks]
        self._order = list(range(len(task.var_masks))) if order is None else list(order)
        new = {old: i for i, old in enumerate(self._order)}
        pairs = [(new[task.fact_var[f]], self._value(f)) for f in iter_bits(goal)]
        self._goal = f"begin_goal\n{len(pairs)}\n" + "".join(f"{v} {x}\n" for v, x in pairs) \
            + "end_goal\n"
        self._search = fast_downward.OPTIMAL_AXIOMS if task.axioms else \
            fast_downward.OPTIMAL_CONDITIONAL if any(op.effects for op in task.operators) \
            else fast_downward.OPTIMAL
        # derived variables start at the translator's values (their defaults)
        self._init = [int(x) for x in rest.split("end_state", 1)[0].split()]

    def _value(self, f: int) -> int:
        v = self.task.fact_var[f]
        return (1 << f).bit_length() - self._offsets[v].bit_length()

    def __call__(self, state: int) -> tuple[float, list[str]] | None:
        """The optimal cost from ``state`` and an optimal plan; None at the time limit."""
        task = self.task
        values = []
        for i, v in enumerate(self._order):
            bits = state & task.var_masks[v]
            if v in task.derived_vars or not bits:
                values.append(str(self._init[i]))
            else:
                values.append(str(self._value(bits.bit_length() - 1)))
        sas = self._head + "begin_state\n" + "\n".join(values) + "\nend_state\n" \
            + self._goal + self._tail
        result = fast_downward.solve_sas(sas, self._search, self.time_limit)
        if result.cost is not None:
            return float(result.cost), result.plan or []
        if result.solvable is False:
            return INF, []
        return None


class OptimalDistances:
    """Exact distances from states of ``task`` to ``goal`` (module docstring).

    ``sas`` is the task's SAS+ text (:func:`explicable.model.ground.sas_text`) or a function
    giving it (called when first needed), for the Fast Downward fallback; without it, a state no table covers raises
    :class:`RuntimeError`. ``sas_for_goal`` (goal pairs -> text and kept variables, as
    :func:`explicable.model.ground.sas_for_goal`), when given, gives Fast Downward each
    part's task without the variables that do not matter for it (same distances, fewer
    states to search). ``max_states`` caps each table's search; ``fd_time_limit`` each
    Fast Downward call (a limit hit raises :class:`RuntimeError`: no distance is guessed).
    """

    def __init__(self, task: Task, goal: int, *, unit: bool = True,
                 sas: str | Callable[[], str] | None = None,
                 max_states: int = 50_000, fd_time_limit: float | None = 300.0,
                 symmetry: bool = True, decompose: bool = True,
                 sas_for_goal: Callable[[list[tuple[int, int]]],
                                        tuple[str, list[int]]] | None = None):
        self.task, self.goal, self.unit = task, goal, unit
        # conditional effects: the decomposition's proof and the tables' moves read the
        # operators' unconditional effects only, so such tasks take A* and Fast Downward
        conditional = any(op.effects for op in task.operators)
        decompose, symmetry = decompose and not conditional, symmetry and not conditional
        self.parts = components(task, goal) if decompose else ([goal] if goal else [])
        self.methods: Counter[str] = Counter()
        self._tables: list = []
        self._fd: list[_FastDownward | None] = []
        self._fd_memo: list[dict[int, tuple[float, str]]] = []
        self._relevant: list[int] = []
        for part in self.parts:
            classes = symmetric_classes(task, part) if symmetry else []
            table = None
            if classes:
                table = _SymmetricTable(task, part, classes, unit, max_states)
                if not table.classes:
                    table = None
            if table is None and unit and not task.axioms and not conditional:
                table = ExactDistances(task, part, RelaxedLayers(task, part), max_states)
            self._tables.append(table)
            self._fd.append(None)
            self._fd_memo.append({})
            self._relevant.append(achiever_closure(task, part)[0])
        self._memo: dict[int, tuple[float, str]] = {}
        self._sas = sas
        self._sas_for_goal = sas_for_goal
        self._fd_time_limit = fd_time_limit
        self._max_states = max_states
        self._relaxation: Relaxation | None = None

    def describe(self) -> dict:
        """The parts, the symmetric classes and the kind of table of each part."""
        out = []
        for part, table in zip(self.parts, self._tables, strict=True):
            kind = (SYMMETRY if isinstance(table, _SymmetricTable) else
                    TABLE if table is not None else FAST_DOWNWARD)
            item = {"goal": self.task.fact_names(part), "table": kind}
            if isinstance(table, _SymmetricTable):
                item["symmetric"] = table.classes
            out.append(item)
        return {"parts": out}

    def _part(self, k: int, state: int) -> tuple[float, str]:
        part = self.parts[k]
        if state & part == part:
            return 0.0, GOAL
        table = self._tables[k]
        if table is not None:
            d = table(state)
            if d is not None:
                if isinstance(table, ExactDistances):
                    return (INF if d >= UNSOLVABLE else float(d)), TABLE
                return float(d), SYMMETRY
        rel = self._relevant[k]
        key = state & rel
        memo = self._fd_memo[k]
        got = memo.get(key)
        if got is None and table is None:
            # no table (axioms, or costs without symmetry): the in-process A* first
            if self._relaxation is None:
                self._relaxation = Relaxation(self.task, unit=self.unit)
            result = astar.solve(self.task.replace(init=state, goal=part), unit=self.unit,
                                 relaxation=self._relaxation, node_limit=self._max_states)
            if result.solvable is not None:
                d = INF if result.cost is None else float(result.cost)
                got = memo[key] = (d, ASTAR)
        if got is None:
            fd = self._fd[k]
            if fd is None and self._sas_for_goal is not None:
                text, order = self._sas_for_goal(goal_pairs(self.task, part))
                fd = self._fd[k] = _FastDownward(self.task, part, text, self.unit,
                                                 self._fd_time_limit, order)
            if fd is None:
                if self._sas is None:
                    raise RuntimeError("no table covers the state and no SAS+ text was "
                                       "given for Fast Downward")
                if callable(self._sas):
                    self._sas = self._sas()
                fd = self._fd[k] = _FastDownward(self.task, part, self._sas, self.unit,
                                                 self._fd_time_limit)
            answer = fd(state)
            if answer is None:
                raise RuntimeError("Fast Downward hit its time limit on a state")
            d, plan = answer
            got = memo[key] = (d, FAST_DOWNWARD)
            # every suffix of an optimal plan is optimal: the states along FD's plan are
            # at its remaining cost (reused when another plan passes through them)
            task, s = self.task, state
            for name in plan:
                op = task.operator(name)
                if op is None or s & op.pre != op.pre:
                    break
                d -= 1 if self.unit else op.cost
                s = task.apply(s, op)
                memo.setdefault(s & rel, (d, FAST_DOWNWARD_PLAN))
        return got

    def with_method(self, state: int) -> tuple[float, str]:
        """``(h*(state), method)``; the method is the part's (``+``-joined when parts used
        different ones, e.g. ``table+fast-downward``); ``inf`` when unreachable."""
        got = self._memo.get(state)
        if got is None:
            total, used = 0.0, []
            for k in range(len(self.parts)):
                d, m = self._part(k, state)
                total += d
                if m != GOAL and m not in used:
                    used.append(m)
            method = "+".join(used) or GOAL
            if len(self.parts) > 1:
                method = f"sum of {len(self.parts)} parts: {method}"
            got = self._memo[state] = (total, method)
        self.methods[got[1]] += 1
        return got

    def __call__(self, state: int) -> float:
        return self.with_method(state)[0]

    def many(self, states: Sequence[int]) -> list[float]:
        """The distances of several states."""
        return [self(s) for s in states]
