"""Muscle geometry: path points, lengths and moment arms, batched over N postures.

A path is the polyline through its active points (no wrap objects). The moment arm about a
coordinate is the total derivative r = -dl/dq, computed as virtual work: with unit tension, the
muscle pulls each active point i with F_i = u_i - u_(i-1) (u: unit vectors along the segments), so
r_k = sum_i F_i . dp_i/dq_k. Knee translations and moving points enter through dp_i/dq_k.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from explorer.jit import jit
from explorer.memo import per_instance
from explorer.osim.model import Muscle
from explorer.paths.function_table import function_table, function_value
from explorer.paths.kinematics import Poses, Skeleton, coupling, enforce_couplers, twist_columns
from explorer.paths.wrap.wrapping import WrapPlan, wrap_path_geometry, wrap_plans

# The coordinates of the paper's moment arms, in the order of every (..., 4) moment-arm array.
MOMENT_ARM_COORDINATES = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "lumbar_extension")


@dataclass(frozen=True)
class PathSet:
    """The path points of a set of muscles, flattened into arrays once per model."""

    muscles: tuple[Muscle, ...]
    body: np.ndarray  # (P,) index into the skeleton's bodies
    local: np.ndarray  # (P, 3) location in the body frame
    start: np.ndarray  # (M,) first point of each muscle
    last: np.ndarray  # (P,) True at each muscle's last point
    conditional: tuple[tuple[int, int, float, float], ...]  # (point, coordinate column, lo, hi)
    moving: tuple[tuple[int, tuple], ...]  # (point, ((coordinate column, function, lo, hi) x 3))
    wraps: tuple[WrapPlan, ...] = ()  # the wrapped muscles' wrap objects, by path shape; (): none
    # With wraps, the path of every muscle as slots of a pool [path points | each plan's paths]:
    extended: np.ndarray | None = None  # (E,) pool index of each slot
    extended_start: np.ndarray | None = None  # (M,) first slot of each muscle

    @property
    def names(self) -> list[str]:
        return [m.name for m in self.muscles]

    @cached_property
    def moving_columns(self) -> tuple[int, ...]:
        """The coordinate columns the moving points follow (non-constant functions only): the
        order of the last-but-one axis of `Pull.dpoints`."""
        return tuple(sorted({c for _, axes in self.moving for c, f, _, _ in axes if not f.is_constant}))

    @cached_property
    def point_table(self) -> tuple[np.ndarray, ...]:
        """The moving and conditional points as arrays for `_path_points`: per moving axis its
        point, axis, coordinate column, range, function (a row of the table) and `moving_columns`
        slot (-1: constant); per conditional point its slot, column and range; the function table."""
        rows = [(slot, a, c, lo, hi, f) for slot, axes in self.moving for a, (c, f, lo, hi) in enumerate(axes)]
        d = {c: i for i, c in enumerate(self.moving_columns)}
        ints = np.array([(r[0], r[1], r[2], -1 if r[5].is_constant else d[r[2]]) for r in rows], np.int64).reshape(-1, 4)
        ranges = np.array([(r[3], r[4]) for r in rows], float).reshape(-1, 2)
        cond_ints = np.array([(s, c) for s, c, _, _ in self.conditional], np.int64).reshape(-1, 2)
        cond_ranges = np.array([(lo, hi) for _, _, lo, hi in self.conditional], float).reshape(-1, 2)
        return (ints, ranges, cond_ints, cond_ranges, self.start.astype(np.int64), self.body.astype(np.int64),
                self.local) + function_table([r[5] for r in rows]).arrays()


@per_instance
def _path_set(sk: Skeleton, names: tuple[str, ...]) -> PathSet:
    muscles = tuple(sk.model.muscle(n) for n in names)
    body, local, start, last, cond, moving = [], [], [], [], [], []
    for m in muscles:
        start.append(len(body))
        for i, p in enumerate(m.points):
            slot = len(body)
            body.append(sk.index(p.body))
            local.append(p.location)
            last.append(i == len(m.points) - 1)
            if p.condition:
                c, lo, hi = p.condition
                cond.append((slot, sk.coordinate_index(c), lo, hi))
            if p.moving:
                moving.append((slot, tuple((sk.coordinate_index(c), f) + sk.model.coordinates[c].range for c, f in p.moving)))
    plans = wrap_plans(sk, muscles, start)
    if not plans:
        return PathSet(muscles, np.array(body), np.array(local, float), np.array(start), np.array(last),
                       tuple(cond), tuple(moving))
    # Slot layout with wraps: an unwrapped muscle keeps its points, a wrapped one takes its row of
    # its plan's paths (pool index: after the path points and the earlier plans' rows).
    place, offset = {}, len(body)
    for plan in plans:
        for r, m in enumerate(plan.muscles):
            place[int(m)] = offset + r * plan.slots + np.arange(plan.slots)
        offset += len(plan.muscles) * plan.slots
    extended, extended_start = [], []
    for i, m in enumerate(muscles):
        extended_start.append(len(extended))
        extended.extend(place[i] if i in place else range(start[i], start[i] + len(m.points)))
    return PathSet(muscles, np.array(body), np.array(local, float), np.array(start), np.array(last),
                   tuple(cond), tuple(moving), plans, np.array(extended), np.array(extended_start))


def path_set(sk: Skeleton, names) -> PathSet:
    return _path_set(sk, tuple(names))


@dataclass(frozen=True)
class MuscleGeometry:
    points: np.ndarray  # (N, P, 3) ground; an inactive point sits on the active point before it
    active: np.ndarray  # (N, P) bool
    lengths: np.ndarray  # (N, M) m
    moment_arms: np.ndarray  # (N, M, K) m, about the coordinates of the Poses' `wrt`
    # With wrap objects: (N, E, 3) every muscle's path with its tangent points, in the PathSet's
    # `extended_start` layout (a muscle's trailing slots repeat its last point); else None.
    wrapped_points: np.ndarray | None = None


# OpenSim's ConditionalPathPoint::isActive widens the range by this much (rad) on both sides.
CONDITIONAL_TOLERANCE = 1e-5


@jit
def _path_points(q, x, moving, moving_range, conditional, conditional_range, start, body, local,
                 kind, fstart, count, knots, coef, points, active, source, dpoints):
    """For postures q (N, C) and body poses x (N, B, 4, 4), fill per path point: its place in
    ground (N, P, 3), whether it is active (N, P), the active point standing in for it (N, P:
    itself when active, else the nearest active point before it in its muscle, else the one
    after) and, for moving points, its own motion d(point)/dq in ground (N, P, D, 3) for each
    of `PathSet.moving_columns`.

    As OpenSim 4.6 does, a moving point's location follows its coordinate clamped to the range,
    but its velocity (hence the moment arm) the unclamped value: past the range the two disagree
    (r != -dl/dq for this point); such postures are flagged out of range."""
    p_count = body.shape[0]
    loc = np.empty((p_count, 3))
    dloc = np.zeros((p_count, dpoints.shape[2], 3))
    for n in range(q.shape[0]):
        loc[:, :] = local
        dloc[:, :, :] = 0.0
        for e in range(moving.shape[0]):
            slot, a, c, d = moving[e, 0], moving[e, 1], moving[e, 2], moving[e, 3]
            qc = q[n, c]
            value, slope = function_value(kind, fstart, count, knots, coef, e, qc)
            inside = min(max(qc, moving_range[e, 0]), moving_range[e, 1])
            if inside != qc:
                value = function_value(kind, fstart, count, knots, coef, e, inside)[0]
            loc[slot, a] = value
            if d >= 0:
                dloc[slot, d, a] = slope
        for p in range(p_count):
            active[n, p] = True
        for e in range(conditional.shape[0]):
            qc = q[n, conditional[e, 1]]
            active[n, conditional[e, 0]] = (conditional_range[e, 0] - CONDITIONAL_TOLERANCE <= qc
                                            <= conditional_range[e, 1] + CONDITIONAL_TOLERANCE)
        for p in range(p_count):
            b = body[p]
            for r in range(3):
                points[n, p, r] = x[n, b, r, 0] * loc[p, 0] + x[n, b, r, 1] * loc[p, 1] + x[n, b, r, 2] * loc[p, 2] + x[n, b, r, 3]
                for d in range(dpoints.shape[2]):
                    dpoints[n, p, d, r] = x[n, b, r, 0] * dloc[p, d, 0] + x[n, b, r, 1] * dloc[p, d, 1] + x[n, b, r, 2] * dloc[p, d, 2]
        for m in range(start.shape[0]):
            lo, hi = start[m], start[m + 1] if m + 1 < start.shape[0] else p_count
            before = -1
            for p in range(lo, hi):
                if active[n, p]:
                    before = p
                source[n, p] = before
            after = -1
            for p in range(hi - 1, lo - 1, -1):
                if active[n, p]:
                    after = p
                if source[n, p] < 0:
                    source[n, p] = after


@dataclass(frozen=True)
class Pull:
    """Each muscle's current path (wraps applied) and where a unit tension pulls on it."""

    points: np.ndarray  # (N, E, 3) ground: the points the pulls act at
    body: np.ndarray  # (N, E) skeleton body of each point
    source: np.ndarray | None  # (N, E) path-point slot standing at each point (-1: a wrap point)
    start: np.ndarray  # (M,) first point of each muscle
    force: np.ndarray  # (N, E, 3) the unit tension's pull on each point
    lengths: np.ndarray  # (N, M) m
    shown: np.ndarray  # (N, P, 3) the path points (an inactive one on the active point before it)
    active: np.ndarray  # (N, P) bool
    wrapped_points: np.ndarray | None  # (N, E, 3) with wraps, else None
    on_path: dict  # {muscle index: (N, W) bool}: which of its active wrap objects are on the path
    dpoints: np.ndarray  # (N, P, D, 3) moving points' own motion per moving column (see _path_points)


def pull(sk: Skeleton, ps: PathSet, transforms: np.ndarray, q: np.ndarray) -> Pull:
    """Current paths, lengths and unit-tension pulls for postures q (N, C) with body poses
    `transforms` (N, B, 4, 4)."""
    n, p_count = q.shape[0], len(ps.body)
    pts, active = np.empty((n, p_count, 3)), np.empty((n, p_count), bool)
    source, dpoints = np.empty((n, p_count), np.int64), np.empty((n, p_count, len(ps.moving_columns), 3))
    _path_points(np.ascontiguousarray(q, dtype=float), np.ascontiguousarray(transforms), *ps.point_table,
                 pts, active, source, dpoints)
    if ps.conditional:
        src = source
        rows = np.arange(n)[:, None]
        path, body = pts[rows, src], ps.body[src]
    else:
        src, path, body = None, pts, np.broadcast_to(ps.body, (n, len(ps.body)))
    shown, wrapped_points, seen, on_path = path, None, path, {}
    if not ps.wraps:
        start, last, extra = ps.start, ps.last, None
    else:  # the separate wrapping stage: only for paths that wrap
        path, seen, body, src, extra, on_path = wrap_path_geometry(ps, pts, active, transforms, path, body, src)
        wrapped_points = path
        start = ps.extended_start
        last = np.zeros(len(ps.extended), bool)
        last[np.append(start[1:], len(ps.extended)) - 1] = True

    # Segment i runs from point i to point i+1 of the same muscle (along the directions as OpenSim
    # saw them: see wrapping.py). OpenSim pulls only between bodies when a path wraps (on one body
    # the pulls would cancel, but not along directions seen elsewhere).
    force, lengths = np.zeros(path.shape), np.zeros((n, len(start)))
    _tension(np.ascontiguousarray(seen), np.ascontiguousarray(body, dtype=np.int64), start.astype(np.int64),
             extra is not None, force, lengths)
    if extra is not None:
        lengths += extra  # a wrapped arc is a helix, not its chord
    return Pull(path, body, src, start, force, lengths, shown, active, wrapped_points, on_path, dpoints)


@jit
def _tension(seen, body, start, between_bodies, force, lengths):
    """Fill force (N, E, 3), the unit tension's pull on each point (u_i - u_(i-1), u along the
    segments), and lengths (N, M), the sum of each muscle's segments."""
    e_count = seen.shape[1]
    for n in range(seen.shape[0]):
        for m in range(start.shape[0]):
            end = start[m + 1] if m + 1 < start.shape[0] else e_count
            for i in range(start[m], end - 1):
                s0 = seen[n, i + 1, 0] - seen[n, i, 0]
                s1 = seen[n, i + 1, 1] - seen[n, i, 1]
                s2 = seen[n, i + 1, 2] - seen[n, i, 2]
                length = np.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
                lengths[n, m] += length
                if not length > 0.0 or (between_bodies and body[n, i + 1] == body[n, i]):
                    continue
                u0, u1, u2 = s0 / length, s1 / length, s2 / length
                force[n, i, 0] += u0
                force[n, i, 1] += u1
                force[n, i, 2] += u2
                force[n, i + 1, 0] -= u0
                force[n, i + 1, 1] -= u1
                force[n, i + 1, 2] -= u2


@jit
def _virtual_work(points, force, body, source, dpoints, own_column, angular, linear, moves, start, arms):
    """Fill arms (N, M, K): r_k = sum_i w_k . (p_i x F_i) + v_k . F_i over the points i of each
    muscle on bodies q_k moves, plus F_i . dp_i/dq_k for a moving point's own motion (column
    own_column[d] of K, -1: none, for every point whose source stands on it; source -1: none)."""
    e_count, k_count = points.shape[1], arms.shape[2]
    for n in range(points.shape[0]):
        for m in range(start.shape[0]):
            end = start[m + 1] if m + 1 < start.shape[0] else e_count
            for i in range(start[m], end):
                f0, f1, f2 = force[n, i, 0], force[n, i, 1], force[n, i, 2]
                if f0 == 0.0 and f1 == 0.0 and f2 == 0.0:
                    continue
                p0, p1, p2 = points[n, i, 0], points[n, i, 1], points[n, i, 2]
                m0, m1, m2 = p1 * f2 - p2 * f1, p2 * f0 - p0 * f2, p0 * f1 - p1 * f0  # p x F
                b = body[n, i]
                for k in range(k_count):
                    if moves[b, k]:
                        arms[n, m, k] += (m0 * angular[n, k, 0] + m1 * angular[n, k, 1] + m2 * angular[n, k, 2]
                                          + f0 * linear[n, k, 0] + f1 * linear[n, k, 1] + f2 * linear[n, k, 2])
                s = source[n, i]
                if s < 0:
                    continue
                for d in range(own_column.shape[0]):
                    k = own_column[d]
                    if k >= 0:
                        arms[n, m, k] += f0 * dpoints[n, s, d, 0] + f1 * dpoints[n, s, d, 1] + f2 * dpoints[n, s, d, 2]


def moment_arms(sk: Skeleton, ps: PathSet, pl: Pull, poses: Poses, q: np.ndarray, wrt: tuple[str, ...]) -> np.ndarray:
    """(N, M, K) m: OpenSim's moment arm, the generalised force of the unit tension about each
    coordinate of `wrt` (`poses` built with it), computed as virtual work; a coupled
    coordinate's share folded in."""
    n = q.shape[0]
    columns = twist_columns(sk, tuple(wrt))
    arms = np.zeros((n, len(pl.start), len(columns)))
    if columns:
        source = pl.source if pl.source is not None else np.broadcast_to(np.arange(pl.points.shape[1]), pl.points.shape[:2])
        own = np.array([columns.index(sk.coordinate_names[c]) if sk.coordinate_names[c] in columns else -1
                        for c in ps.moving_columns], np.int64)
        _virtual_work(np.ascontiguousarray(pl.points), pl.force, np.ascontiguousarray(pl.body, dtype=np.int64),
                      np.ascontiguousarray(source, dtype=np.int64), pl.dpoints, own, poses.angular, poses.linear,
                      poses.moves, pl.start.astype(np.int64), arms)
    if len(columns) > len(wrt):  # coupled coordinates: fold each into its independent one
        for k, dep, rate in coupling(sk, tuple(wrt), q):
            arms[..., k] += rate[:, None] * arms[..., dep]
        arms = arms[..., :len(wrt)]
    return arms


def muscle_geometry(sk: Skeleton, ps: PathSet, poses: Poses, q: np.ndarray, wrt: tuple[str, ...]) -> MuscleGeometry:
    """Path points, lengths and moment arms about `wrt` (the coordinates `poses` was built with)."""
    q = enforce_couplers(sk, q)
    pl = pull(sk, ps, poses.transforms, q)
    return MuscleGeometry(pl.shown, pl.active, pl.lengths, moment_arms(sk, ps, pl, poses, q, wrt), pl.wrapped_points)
