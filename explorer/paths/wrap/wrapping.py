"""Muscle paths over wrap objects (OpenSim's GeometryPath::applyWrapObjects), batched over postures.

A path's wrap objects are applied in file order. For each one, every straight segment of the
current path inside the PathWrap's point range (but not the arc of another wrap) is tried; a
segment that pierces the cylinder must wrap (the first such), otherwise the wrap that lengthens the
path least wins. The two tangent points join the path as points fixed on the wrap object's body,
the arc between them counts as its helix length. With two or more wrap objects OpenSim repeats the
round up to 8 times, each object re-wrapped against the others' latest points, until the length
changes by less than 0.5 mm (after the first round, an object that could not wrap because its
successor's end point was inside that successor swaps places with it). That stop is not a fixed
point: the first object's tangent points were found against the second's previous ones.

What OpenSim *reports* over two or more objects differs once more: a path point's ground position
is cached the first time it is asked for in a realisation (Point::getLocationInGround), and a wrap
point is asked for (by the round's length, or by the length change of a candidate wrap) before the
later rounds move it. So the reported length sums the chords between the tangent points as first
seen, plus the latest helix lengths; and the moment arm pulls at the latest tangent points along
the first-seen directions. On LaiUhlrich2022's gastrocnemii that length is up to 8.5 mm shorter
than the latest path's. We keep both: `points` (the latest) and `seen` (as first seen).

Each muscle with wraps gets P + 2W slots (its points, then two per wrap); a slot's place in the
path is an ordering key, and the current path is the valid slots sorted by key.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import ModelError
from explorer.paths.kinematics import xyz_body_fixed

_SIGN = {"all": (0, 0), "+x": (0, 1), "-x": (0, -1), "+y": (1, 1), "-y": (1, -1), "+z": (2, 1), "-z": (2, -1)}


@dataclass(frozen=True)
class WrapPlan:
    """The wrapped muscles of a PathSet, compiled once: Mw muscles, up to P points and W wraps."""

    muscles: np.ndarray  # (Mw,) index into the PathSet's muscles
    points: np.ndarray  # (Mw, P) global path-point slot (padded with the muscle's first)
    real: np.ndarray  # (Mw, P) bool: a real point, not padding
    count: np.ndarray  # (Mw,) number of wraps
    entry: np.ndarray  # (Mw, W) index into the wrap tables below (-1 padding)
    # per wrap entry
    body: np.ndarray  # (E,) skeleton body index
    rotation: np.ndarray  # (E, 3, 3) wrap frame in its body
    translation: np.ndarray  # (E, 3)
    radius: np.ndarray  # (E,) m
    length: np.ndarray  # (E,) m
    axis: np.ndarray  # (E,) quadrant axis
    sign: np.ndarray  # (E,) +1, -1, 0 for all
    obj: np.ndarray  # (E,) wrap object id (two PathWraps may share an object)
    lo: np.ndarray  # (E,) first, last local point index of the range considered
    hi: np.ndarray

    @property
    def slots(self) -> int:
        return self.points.shape[1] + 2 * self.entry.shape[1]


def wrap_plans(sk, muscles, start) -> tuple[WrapPlan, ...]:
    """One plan per shape (number of points, number of wraps) of the wrapped muscles, so that no
    path is padded to another's size; () when no muscle wraps over an active object."""
    shapes: dict[tuple[int, int], list[int]] = {}
    for i, m in enumerate(muscles):
        if m.wraps:
            shapes.setdefault((len(m.points), len(m.wraps)), []).append(i)
    plans = (wrap_plan(sk, muscles, start, wrapped) for wrapped in shapes.values())
    return tuple(p for p in plans if p is not None)


def wrap_plan(sk, muscles, start, wrapped) -> WrapPlan | None:
    """The plan of muscles[i] for i in `wrapped`; None if none of their wrap objects is active."""
    p_max = max(len(muscles[i].points) for i in wrapped)
    w_max = max(len(muscles[i].wraps) for i in wrapped)
    points = np.zeros((len(wrapped), p_max), int)
    real = np.zeros((len(wrapped), p_max), bool)
    entry = np.full((len(wrapped), w_max), -1)
    tables = {k: [] for k in ("body", "rotation", "translation", "radius", "length", "axis", "sign", "obj", "lo", "hi")}
    objects: dict[str, int] = {}
    for row, i in enumerate(wrapped):
        m = muscles[i]
        n = len(m.points)
        points[row] = start[i] + np.minimum(np.arange(p_max), n - 1)
        real[row, :n] = True
        w = 0
        for pw in m.wraps:
            obj = sk.model.wrap_object(pw.wrap_object)
            if not obj.active:
                continue  # OpenSim skips an inactive wrap object
            lo = pw.range[0] - 1 if pw.range[0] >= 1 else 0
            hi = pw.range[1] - 1 if pw.range[1] >= 1 else n - 1
            if not 0 <= lo <= hi < n:
                raise ModelError(f"{sk.model.label}: muscle {m.name!r} wraps {pw.wrap_object!r} over points {pw.range}, "
                                 f"outside its {n} points")
            entry[row, w] = len(tables["body"])
            w += 1
            axis, sign = _SIGN[obj.quadrant]
            for k, v in (("body", sk.index(obj.body)), ("rotation", xyz_body_fixed(obj.rotation)),
                         ("translation", obj.translation), ("radius", obj.radius), ("length", obj.length),
                         ("axis", axis), ("sign", sign), ("obj", objects.setdefault(obj.name, len(objects))),
                         ("lo", lo), ("hi", hi)):
                tables[k].append(v)
    if not tables["body"]:
        return None
    count = (entry >= 0).sum(1)
    return WrapPlan(np.array(wrapped), points, real, count, entry,
                    **{k: np.array(v, float if k in ("rotation", "translation", "radius", "length") else int)
                       for k, v in tables.items()})


def wrap_path_geometry(ps, pts, active, transforms, path, body, src):
    """The PathSet's paths with wraps applied, as (N, E) slots of `ps.extended`: points (N, E, 3),
    the points as OpenSim first saw them (N, E, 3), bodies, source path-point slots (-1 on a wrap
    point), (N, M) helix length beyond the (seen) chords, and {muscle: (N, W) bool} which of its
    wraps are on the path. `path`, `body`, `src` are the unwrapped muscles' points (inactive ones
    standing on a neighbour). The rounds run compiled, row by row (explorer/wrap_rounds.py)."""
    from explorer.paths.wrap.rounds import wrap_rows  # numba compiles (or loads) it only when a model wraps

    n, p = pts.shape[:2]
    size = p + sum(len(plan.muscles) * plan.slots for plan in ps.wraps)
    pool_pts, pool_seen = np.empty((n, size, 3)), np.empty((n, size, 3))
    pool_body, pool_src = np.empty((n, size), np.int64), np.empty((n, size), np.int64)
    pool_pts[:, :p] = pool_seen[:, :p] = path
    pool_body[:, :p] = body
    pool_src[:, :p] = np.arange(p) if src is None else src
    extra = np.zeros((n, len(ps.muscles)))
    on_path = {}
    pts, active = np.ascontiguousarray(pts, float), np.ascontiguousarray(active, bool)
    transforms = np.ascontiguousarray(transforms, float)
    offset = p
    for plan in ps.wraps:
        wrapped = np.empty((n, len(plan.muscles), plan.entry.shape[1]), bool)
        wrap_rows(pts, active, transforms, ps.body, plan.points, plan.real, plan.count, plan.entry, plan.body,
                  plan.rotation, plan.translation, plan.radius, plan.length, plan.axis, plan.sign, plan.obj,
                  plan.lo, plan.hi, plan.muscles, pool_pts, pool_seen, pool_body, pool_src, offset, extra, wrapped)
        offset += len(plan.muscles) * plan.slots
        for row, m in enumerate(plan.muscles):
            on_path[int(m)] = wrapped[:, row, :plan.count[row]]
    e = ps.extended
    return pool_pts[:, e], pool_seen[:, e], pool_body[:, e], pool_src[:, e], extra, on_path
