"""FF: enforced hill-climbing with the FF heuristic and helpful actions, falling back to a
complete greedy best-first search when hill-climbing fails (Hoffmann & Nebel 2001).

The search is written against an :class:`~explicable.search.common.Evaluator`, so FF-EXPD
(:mod:`explicable.synthesis.ff_expd`) reuses it with a heuristic that also depends on the
path to a node (the plan so far).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from heapq import heappop, heappush
from typing import Any

from explicable.heuristics.index import relaxation_index
from explicable.heuristics.relaxed import INF, Relaxation
from explicable.model.task import Operator, Task
from explicable.search.common import Evaluator, LimitReached, Limits, Node, SearchResult


class FFEvaluator:
    """The FF heuristic: the cost of a relaxed plan, and its applicable actions as helpful.

    Values depend on the state only, so they are cached per state (EHC's breadth-first
    phases meet the same states again). With action costs the relaxed plan is priced at
    each action's cost plus 1 (as LAMA's heuristics do), so that zero-cost steps (e.g.
    openstacks' ``make-product``) still count as progress."""

    def __init__(self, task: Task, relaxation: Relaxation | None = None):
        self.task = task
        self.relaxation = relaxation or Relaxation(task, plus_one=task.uses_costs)
        self._cache: dict[int, tuple[float, Sequence[Operator]]] = {}

    def root_payload(self, state: int) -> None:
        return None

    def child_payload(self, parent: Node, op: Operator, state: int) -> None:
        return None

    def evaluate(self, node: Node) -> tuple[float, Sequence[Operator]]:
        got = self._cache.get(node.state)
        if got is None:
            rp = self.relaxation.relaxed_plan_helpful(node.state)
            got = (INF, ()) if rp is None else (rp[0], rp[2])
            self._cache[node.state] = got
        return got


def solve(task: Task, time_limit: float | None = None, node_limit: int | None = None,
          evaluator: Evaluator | None = None, name: str = "ff",
          use_ehc: bool = True, first_improvement: bool = True,
          fallback: str | None = None, unit_fallback: bool = False,
          widen: bool | None = None, phase_order: str = "depth") -> SearchResult:
    """Plan with FF (or, given ``evaluator``, with FF's search and that evaluator).

    ``widen``: hill-climbing also tries the non-helpful successors, after the helpful ones
    (see :func:`enforced_hill_climbing`); by default on for FF's own heuristic on tasks
    whose relaxation reaches derived defaults through negated axioms. There a relaxed plan
    follows one of many equally cheap ways of making the axioms' bodies true or false,
    and its helpful actions can miss the step a real plan needs (philosophers: the
    relaxed plan has another philosopher read the same fork), so that a helpful-only
    phase searches a huge plateau of interleavings for a step one non-helpful action
    away (philosophers p04: 78,000 expansions without a plan, against 554 widened; Fast
    Downward's EHC, whose relaxed plans break these ties otherwise, needs 921).

    ``fallback`` is the complete search run when hill-climbing fails: ``"lazy"`` (the
    default for FF's own heuristic: :func:`lazy_greedy_best_first` with helpful actions as
    preferred operators) or ``"eager"`` (:func:`greedy_best_first`, every successor
    evaluated; the default with another ``evaluator``, whose values depend on the path).

    ``unit_fallback``: on a task with action costs, FF's own heuristic in the complete
    fallback counts every action as 1 (as Fast Downward's ``lama-first``, whose heuristics
    use ``cost_type=one``, and the original FF, which ignores costs): where hill-climbing
    failed, finding a plan matters more than its cost, and relaxed plans priced by costs
    that span orders of magnitude can mislead the greedy search (parcprinter-08 p06, costs
    1 to 224,040: no plan in 60 s with costs, 51 expansions with unit costs).

    ``phase_order``: how each hill-climbing phase takes its nodes: ``"depth"``
    (breadth-first, as FF) or ``"cost"`` (by path cost from the phase's start, ties in
    breadth-first order, as Fast Downward's EHC): on a task with action costs a phase then
    finds the cheapest improvement first; without costs both are the same search."""
    if phase_order not in ("depth", "cost"):
        raise ValueError(f"unknown phase order {phase_order!r}")
    if fallback is None:
        fallback = "lazy" if evaluator is None else "eager"
    if fallback not in ("lazy", "eager"):
        raise ValueError(f"unknown fallback {fallback!r}")
    limits = Limits(time_limit, node_limit)  # the evaluator's set-up counts as search time
    ev = evaluator or FFEvaluator(task)
    if widen is None:
        widen = evaluator is None and relaxation_index(task).negated
    root = Node(task.init, None, None, 0, 0, ev.root_payload(task.init))
    info: dict[str, Any] = {"ehc": use_ehc, "fallback": False, "fallback_search": fallback}
    try:
        if task.is_goal(task.init):
            return _result([], 0, limits, name, info)
        h0, _ = ev.evaluate(root)
        limits.evaluated += 1
        if h0 == INF:
            return SearchResult(None, None, 0, 1, limits.elapsed(), False, name, info)
        if use_ehc:
            succ = ev.relaxation.successors() if isinstance(ev, FFEvaluator) else None
            if succ is not None:
                goal = _compiled_hill_climbing(task, ev, succ, root, h0, limits,
                                               first_improvement, widen, phase_order)
            else:
                goal = enforced_hill_climbing(task, ev, root, h0, limits, first_improvement,
                                              widen, phase_order)
            if goal is not None:
                plan = goal.plan()
                return _result(plan, task.plan_cost(plan), limits, name, info)
            info["fallback"] = True
            on_fallback = getattr(ev, "on_fallback", None)
            if on_fallback is not None:   # e.g. FF-EXPD leaves its lookahead to EHC
                on_fallback()
        if unit_fallback and evaluator is None and task.uses_costs:
            ev = FFEvaluator(task, Relaxation(task, unit=True))
            h0, _ = ev.evaluate(root)
        if fallback == "lazy":
            goal = lazy_greedy_best_first(task, ev, root, limits, successors=(
                ev.relaxation.successors() if isinstance(ev, FFEvaluator) else None))
        else:
            goal = greedy_best_first(task, ev, root, h0, limits)
    except LimitReached:
        return SearchResult(None, None, limits.expanded, limits.evaluated, limits.elapsed(),
                            None, name, info)
    if goal is None:
        return SearchResult(None, None, limits.expanded, limits.evaluated, limits.elapsed(),
                            False, name, info)
    plan = goal.plan()
    return _result(plan, task.plan_cost(plan), limits, name, info)


def _result(plan: list[Operator], cost: int, limits: Limits, name: str, info: dict
            ) -> SearchResult:
    return SearchResult(plan, cost, limits.expanded, limits.evaluated, limits.elapsed(), True,
                        name, info)


def _child(task: Task, ev: Evaluator, node: Node, op: Operator) -> Node:
    state = task.apply(node.state, op)
    return Node(state, node, op, node.g + op.cost, node.depth + 1,
                ev.child_payload(node, op, state))


class _CostFrontier:
    """A hill-climbing phase's open nodes taken by path cost from the phase's start (ties
    in the order they came), with the ``deque`` methods the phases use."""

    __slots__ = ("heap", "g0", "count")

    def __init__(self, start: Node):
        self.heap: list[tuple[int, int, Node]] = [(0, 0, start)]
        self.g0 = start.g
        self.count = 1

    def __bool__(self) -> bool:
        return bool(self.heap)

    def append(self, node: Node) -> None:
        heappush(self.heap, (node.g - self.g0, self.count, node))
        self.count += 1

    def popleft(self) -> Node:
        return heappop(self.heap)[2]


def _frontier(start: Node, phase_order: str) -> deque[Node] | _CostFrontier:
    return _CostFrontier(start) if phase_order == "cost" else deque([start])


def enforced_hill_climbing(task: Task, ev: Evaluator, root: Node, h_root: float,
                           limits: Limits, first_improvement: bool = True,
                           widen: bool = False, phase_order: str = "depth") -> Node | None:
    """Standard EHC: from the current node, breadth-first search over helpful actions until
    a node with a strictly better ``h`` (or a goal) is found; keep the best ``h`` so far.
    With ``first_improvement=False`` all children of the node that found an improvement
    are evaluated and the best one is taken. With ``widen`` every node's non-helpful
    successors follow its helpful ones (Fast Downward's EHC with preferred operators
    ranked first). ``phase_order="cost"`` takes each phase's nodes by path cost (see
    :func:`solve`). Returns a goal node, or None when a breadth-first phase exhausts its
    space."""
    current, h_best = root, h_root
    _, helpful_ops = ev.evaluate(root)
    helpful_of: dict[Node, Sequence[Operator]] = {root: helpful_ops}
    on_path = {root.state}
    while True:
        frontier = _frontier(current, phase_order)
        seen = {current.state}
        improved: Node | None = None
        h_improved = INF
        while frontier and improved is None:
            node = frontier.popleft()
            limits.expand()
            ops = helpful_of.pop(node, ())
            if widen:
                chosen = {op.index for op in ops}
                ops = [*ops, *(op for op in task.applicable(node.state)
                               if op.index not in chosen)]
            for op in ops:
                child = _child(task, ev, node, op)
                if child.state in seen or child.state in on_path:
                    continue
                seen.add(child.state)
                if task.is_goal(child.state):
                    return child
                h, hops = ev.evaluate(child)
                limits.evaluated += 1
                if h == INF:
                    continue
                helpful_of[child] = hops
                if h < h_best and (improved is None or h < h_improved):
                    improved, h_improved = child, h
                    if first_improvement:
                        break
                    continue
                frontier.append(child)
            if improved is not None:
                h_best = h_improved
        if improved is None:
            return None
        helpful_of = {improved: helpful_of.get(improved, ())}
        _anchor(improved, current, on_path, -1)
        current = improved


def _compiled_hill_climbing(task: Task, ev: FFEvaluator, succ: Any, root: Node,
                            h_root: float, limits: Limits, first_improvement: bool,
                            widen: bool, phase_order: str = "depth") -> Node | None:
    """:func:`enforced_hill_climbing` with FF's own heuristic on the compiled kernels
    (:class:`explicable.heuristics.compiled.Successors`): each expansion makes its
    successors in one call and derives and evaluates the new ones in another, stopping
    at a goal or the first improvement. States are told apart by their facts other than
    the derived ones (which those determine), so that duplicates are dropped before their
    axioms are evaluated. The same nodes in the same order, the same counts and the same
    plan as :func:`enforced_hill_climbing` with :class:`FFEvaluator`."""
    ops = task.operators
    basic = ~task.derived_mask
    _, helpful_ops = ev.evaluate(root)
    no_ops = succ.indices([])
    helpful_of: dict[Node, Any] = {root: succ.indices([op.index for op in helpful_ops])}
    current, h_best = root, h_root
    on_path = {root.state & basic}
    # the states evaluated: key (no derived facts) -> (state, h or -1 for a dead end,
    # helpful actions)
    known: dict[int, tuple[int, int, Any]] = {}
    while True:
        frontier = _frontier(current, phase_order)
        seen = {current.state & basic}
        improved: Node | None = None
        h_improved = INF
        while frontier and improved is None:
            node = frontier.popleft()
            limits.expand()
            kids, keys, rows_of = succ.successors(node.state, helpful_of.pop(node, no_ops),
                                                  widen)
            rows: list[int] = []
            for i, key in enumerate(keys):
                if key in seen or key in on_path:
                    continue
                seen.add(key)
                rows.append(i)
                if first_improvement:
                    got = known.get(key)
                    if got is not None and 0 <= got[1] < h_best:
                        break   # a known improvement: the rows after it are not needed
            if not rows:
                continue
            goal_key = None
            new = [i for i in rows if keys[i] not in known]
            if new:
                hs, bounds, hidx, states, at_goal = succ.evaluate(rows_of, new, h_best,
                                                                  first_improvement)
                for j, h in enumerate(hs):
                    known[keys[new[j]]] = (states[j], h, hidx[bounds[j]:bounds[j + 1]])
                if at_goal:
                    goal_key = keys[new[len(hs)]]
                    goal_state = states[-1]
            g, depth = node.g, node.depth + 1
            for i in rows:
                key = keys[i]
                if key == goal_key:
                    op = ops[kids[i]]
                    return Node(goal_state, node, op, g + op.cost, depth)
                got = known.get(key)
                if got is None:
                    break   # after the first improvement among the new rows
                state, h, hops = got
                limits.evaluated += 1
                if h < 0:
                    continue
                op = ops[kids[i]]
                child = Node(state, node, op, g + op.cost, depth)
                helpful_of[child] = hops
                if h < h_best and (improved is None or h < h_improved):
                    improved, h_improved = child, h
                    if first_improvement:
                        break
                    continue
                frontier.append(child)
            if improved is not None:
                h_best = h_improved
        if improved is None:
            return None
        helpful_of = {improved: helpful_of.get(improved, no_ops)}
        _anchor(improved, current, on_path, basic)
        current = improved


def _anchor(improved: Node, current: Node, on_path: set[int], mask: int) -> None:
    """Re-anchor a hill-climbing phase: the states of ``improved``'s path back to
    ``current`` (each ``& mask``) become part of the plan, which no later phase re-enters."""
    node: Node | None = improved
    while node is not None and node is not current:
        on_path.add(node.state & mask)
        node = node.parent


def greedy_best_first(task: Task, ev: Evaluator, root: Node, h_root: float, limits: Limits
                      ) -> Node | None:
    """Complete greedy best-first search on ``h`` (eager evaluation, duplicate detection)."""
    heap: list[tuple[float, int, Node]] = [(h_root, 0, root)]
    closed = {root.state}
    counter = 1
    while heap:
        _, _, node = heappop(heap)
        limits.expand()
        for op in task.applicable(node.state):
            child = _child(task, ev, node, op)
            if child.state in closed:
                continue
            closed.add(child.state)
            if task.is_goal(child.state):
                return child
            h, _ = ev.evaluate(child)
            limits.evaluated += 1
            if h == INF:
                continue
            heappush(heap, (h, counter, child))
            counter += 1
    return None


def lazy_greedy_best_first(task: Task, ev: Evaluator, root: Node, limits: Limits,
                           boost: int = 1000, successors: Any = None) -> Node | None:
    """Complete greedy best-first search with deferred evaluation and preferred operators,
    as Fast Downward's ``lazy_greedy([h], preferred=[h])``: a successor is queued with its
    parent's ``h`` and evaluated only when taken out; two queues, one of every successor
    and one of those reached by a helpful action, taken in turn, the preferred one
    ``boost`` more times whenever ``h`` improves. Returns a goal node, or None when every
    state reachable through non-dead ends was expanded (the task is unsolvable).
    ``successors``: the compiled successor generation
    (:class:`explicable.heuristics.compiled.Successors`) to apply operators and find the
    applicable ones with (the same states and order as ``task``'s)."""
    ops = task.operators
    if successors is None:
        apply, applicable = task.apply, task.applicable
    else:
        def apply(state: int, op: Operator) -> int:
            return successors.apply(state, op.index)

        def applicable(state: int) -> list[Operator]:
            return [ops[i] for i in successors.applicable(state)]
    queues: tuple[list[tuple[float, int, Node, Operator | None]], ...] = ([], [])
    priority = [0, 0]  # taken-out counts; the queue with the lower one goes next
    queues[0].append((0, 0, root, None))
    closed: set[int] = set()
    counter = 1
    h_best = INF
    while queues[0] or queues[1]:
        q = 1 if queues[1] and (not queues[0] or priority[1] <= priority[0]) else 0
        priority[q] += 1
        _, _, parent, op = heappop(queues[q])
        if op is None:
            node = parent
        else:
            state = apply(parent.state, op)
            node = Node(state, parent, op, parent.g + op.cost, parent.depth + 1,
                        ev.child_payload(parent, op, state))
        if node.state in closed:
            continue
        closed.add(node.state)
        if task.is_goal(node.state):
            return node
        h, hops = ev.evaluate(node)
        limits.evaluated += 1
        if h == INF:
            continue
        limits.expand()
        if h < h_best:
            h_best = h
            priority[1] -= boost
        succ = list(applicable(node.state))
        pref: list[Operator] = []
        if hops:
            # preferred successors first: ties in a queue are taken in insertion order
            preferred = {o.index for o in hops}
            pref = [o for o in succ if o.index in preferred]
            succ = pref + [o for o in succ if o.index not in preferred]
        everyone = queues[0]
        for i, o in enumerate(succ, counter):
            heappush(everyone, (h, i, node, o))
        for i, o in enumerate(pref, counter):
            heappush(queues[1], (h, i, node, o))
        counter += len(succ)
    return None
