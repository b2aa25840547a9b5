"""Geometry features (``geometry``): straight-line distances on a map, where the domain
supplies coordinates -- people judge "nearer" by eye, not by the length of the way.

Coordinates come from the dataset record: a rover scenario's grid (cell ``lN`` of a
``W x H`` grid is at ``(N mod W, N div W)``), an E7 scenario's ``layout``, or a record's
extra key ``layout`` (``{"object": [x, y], ...}``, for a user's domain). They are kept per
task (a :class:`Slot`), so plans without a record (planning) reuse them; a task whose
records give none gets no geometry features.

The agent's position is the coordinate-bearing argument of the atoms that transport
operators (``navigate``-like, see :mod:`.progress`) change; each *target* (the progress
features' non-transport operators adding a fact the relaxed plan needs) is at its first
coordinate-bearing argument; only targets whose precondition holds but for the position
count (the ones the agent could serve on arrival). Per action ``a_i`` (``s`` -> ``s'``):

* ``geo:near0=`` / ``geo:near1=`` -- the action names of the targets nearest in a straight
  line before / after (``load+observe`` on a tie, ``none``);
* ``geo:appr=`` -- the nearest (before the action) of the targets whose straight-line
  distance the action reduces;
* ``geo:aim=`` -- the straight-line nearest target once the approached one is done there
  (``mixed`` when the nearest approached ones disagree);
* ``geo:nd1=0..3,far`` -- the straight-line distance to the nearest target after, rounded;
* conjunctions ``x:geo:ff=…|appr=…`` (with the sign of ``h^FF``'s change), ``x:geo:a=…|appr=…``
  and ``x:geo:appr=…|near1=…``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from explicable.features.base import FeatureContext, Features, Slot
from explicable.features.progress import goal_model
from explicable.heuristics.index import relaxation_index
from explicable.model.task import Task, iter_bits

Point = tuple[float, float]


def record_coordinates(record: Any) -> dict[str, Point]:
    """Object -> position from a record (module docstring); empty when it has none."""
    if record is None:
        return {}
    sc = getattr(record, "scenario", None) or {}
    out: dict[str, Point] = {}
    grid = sc.get("grid") if isinstance(sc, Mapping) else None
    if getattr(record, "domain", None) == "rover" and isinstance(grid, list | tuple):
        w, h = int(grid[0]), int(grid[1])
        out = {f"l{y * w + x}": (float(x), float(y)) for y in range(h) for x in range(w)}
    for layout in (sc.get("layout") if isinstance(sc, Mapping) else None,
                   getattr(record, "extra", {}).get("layout")):
        if isinstance(layout, Mapping):
            for k, v in layout.items():
                if isinstance(v, list | tuple) and len(v) == 2:
                    out[str(k).lower()] = (float(v[0]), float(v[1]))
    return out


class _Map:
    """Per task: the positions of objects, of each transport fact and of each operator."""

    def __init__(self, task: Task):
        self.task = task
        self.coords: dict[str, Point] = {}
        self.fact_pos: dict[int, Point] = {}
        self.op_pos: dict[int, Point] = {}
        self.op_rest: dict[int, int] = {}
        self.position_mask = 0

    def learn(self, coords: dict[str, Point]) -> None:
        if not coords or coords.keys() <= self.coords.keys():
            return
        self.coords.update(coords)
        task = self.task
        transport = relaxation_index(task).transport
        for op in task.operators:
            pos = next((self.coords[a] for a in op.args if a in self.coords), None)
            if pos is not None:
                self.op_pos[op.index] = pos
            if transport[op.index]:
                for f in op.add_facts:
                    args = task.facts[f].strip("()").split()[1:]
                    p = next((self.coords[a] for a in args if a in self.coords), None)
                    if p is not None:
                        self.fact_pos[f] = p
                        self.position_mask |= 1 << f

        for op in task.operators:
            self.op_rest[op.index] = op.pre & ~self.position_mask

    def ready(self, a: int, state: int) -> bool:
        """Whether operator ``a``'s precondition holds in ``state`` but for the position."""
        rest = self.op_rest.get(a, 0)
        return state & rest == rest

    def positions(self, state: int) -> list[Point]:
        return [self.fact_pos[f] for f in iter_bits(state & self.position_mask)]


MAPS: Slot[_Map] = Slot("geometry map", _Map, per_operators=True)


def _dist(ps: list[Point], q: Point) -> float:
    return min(math.hypot(p[0] - q[0], p[1] - q[1]) for p in ps)


def _nearest(schemas: list[str], d: list[float]) -> str:
    if not d:
        return "none"
    low = min(d)
    return "+".join(sorted({s for s, x in zip(schemas, d, strict=True) if x - low < 1e-9}))


class GeometryFeatures:
    """The ``geometry`` extractor (module docstring); needs states and coordinates."""

    name = "geometry"
    needs_state = True

    def extract(self, context: FeatureContext) -> list[Features]:
        m = context.cache.get(MAPS)
        m.learn(record_coordinates(context.record))
        states = context.states
        out: list[Features] = [{} for _ in states]
        if not m.op_pos or not m.position_mask:
            return out
        gm = goal_model(context)
        schemas = relaxation_index(context.task).schemas

        def targets(state: int) -> list[tuple[str, Point, int]]:
            return [(schemas[a], m.op_pos[a], a) for a, _ in gm.summary(state).targets
                    if a in m.op_pos and m.ready(a, state)]

        def near(state: int, ps: list[Point] | None = None) -> str:
            ps = m.positions(state) if ps is None else ps
            ts = targets(state)
            if not ps or not ts:
                return "none"
            return _nearest([t[0] for t in ts], [_dist(ps, t[1]) for t in ts])

        prev_near = near(states[0])
        out[0]["geo:near1=" + prev_near] = 1.0
        for i in range(1, len(states)):
            s, s2 = states[i - 1], states[i]
            ps, ps2 = m.positions(s), m.positions(s2)
            ts = targets(s)
            appr = "none"
            if ps and ps2 and ts:
                d0 = [_dist(ps, t[1]) for t in ts]
                d1 = [_dist(ps2, t[1]) for t in ts]
                closer = [j for j in range(len(ts)) if d1[j] < d0[j] - 1e-9]
                if closer:
                    appr = _nearest([ts[j][0] for j in closer], [d0[j] for j in closer])
                    low = min(d0[j] for j in closer)
                    aims = {near(gm.after_target(s, ts[j][2]), [ts[j][1]]) for j in closer
                            if d0[j] - low < 1e-9}
                    aim = aims.pop() if len(aims) == 1 else "mixed"
                else:
                    aim = "none"
            else:
                aim = "none"
            near1 = near(s2)
            ts2 = targets(s2)
            nd = min((_dist(ps2, t[1]) for t in ts2), default=None) if ps2 else None
            nd1 = "none" if nd is None else (str(round(nd)) if nd < 3.5 else "far")
            h0, h1 = gm.summary(s).hff, gm.summary(s2).hff
            ff = "dec" if h1 < h0 else "same" if h1 == h0 else "inc"
            op = context.ops[i - 1]
            f = out[i]
            f["geo:near0=" + prev_near] = 1.0
            f["geo:near1=" + near1] = 1.0
            f["geo:appr=" + appr] = 1.0
            f["geo:aim=" + aim] = 1.0
            f[f"x:geo:appr={appr}|aim={aim}"] = 1.0
            f["geo:nd1=" + nd1] = 1.0
            f[f"x:geo:ff={ff}|appr={appr}"] = 1.0
            f[f"x:geo:a={op.schema}|appr={appr}"] = 1.0
            f[f"x:geo:appr={appr}|near1={near1}"] = 1.0
            prev_near = near1
        return out
