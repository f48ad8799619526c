"""Forward kinematics of an OpenSim model, batched over N postures.

Conventions (checked against OpenSim 4.6, tests/test_opensim_reference.py):
- a body's pose is a 4x4 homogeneous transform from body frame to ground;
- a CustomJoint moves its child frame M relative to its parent frame F by
  R = R(axis1, f1) R(axis2, f2) R(axis3, f3) (each rotation about its axis in the frame the earlier
  ones produced) and the translation p = sum_i f_i axis_i expressed in F, independent of R;
- offset frames carry a translation and an XYZ body-fixed orientation.

Derivatives with respect to chosen coordinates are returned as twists: for a coordinate q_k of
joint j, every point fixed in a body that joint j moves has dp/dq_k = w_k x p + v_k (ground frame).
That is all the muscle geometry needs for the total derivative of a path length.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import ModelError
from explorer.jit import jit
from explorer.memo import per_instance
from explorer.osim.model import Joint, Model
from explorer.paths.function_table import FunctionTable, function_table, function_value


def skew(v: np.ndarray) -> np.ndarray:
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axis_rotation(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues: (N,) angles (rad) about a unit axis -> (N, 3, 3)."""
    k = skew(axis)
    s = np.sin(angle)[:, None, None]
    c = np.cos(angle)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


def xyz_body_fixed(angles: np.ndarray) -> np.ndarray:
    r = np.eye(3)
    for axis, a in zip(np.eye(3), angles):
        r = r @ axis_rotation(axis, np.array([a]))[0]
    return r


@dataclass(frozen=True, eq=False)
class Skeleton:
    """The joints that place a chosen set of bodies, compiled once per model."""

    model: Model
    joints: tuple[Joint, ...]
    bodies: tuple[str, ...]  # child body of each joint, same order
    parent_index: tuple[int, ...]  # index into bodies, -1 for ground
    coordinate_names: tuple[str, ...]  # column order of every q array
    # per joint: parent offset frame (R, p) in the parent body, and the inverse of the child offset frame
    offsets: tuple[tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]], ...]
    plain_offsets: tuple[tuple[bool, bool], ...]  # per joint: parent / child offset is the identity

    def index(self, body: str) -> int:
        try:
            return self.bodies.index(body)
        except ValueError:
            raise ModelError(f"{self.model.label}: body {body!r} is not in the model") from None

    def coordinate_index(self, name: str) -> int:
        try:
            return self.coordinate_names.index(name)
        except ValueError:
            raise ModelError(f"{self.model.label}: no coordinate {name!r}") from None

    def moved_by(self, coordinate: str) -> np.ndarray:
        """(B,) bool: the bodies a coordinate moves (its joint's child and that child's descendants)."""
        moved = np.zeros(len(self.bodies), bool)
        for i, j in enumerate(self.joints):
            p = self.parent_index[i]
            moved[i] = coordinate in j.coordinates or (p >= 0 and moved[p])
        return moved


@per_instance
def _skeleton(model: Model, bodies: tuple[str, ...] | None) -> Skeleton:
    by_child = {j.child: j for j in model.joints}
    if bodies is None:
        needed = set(by_child)
    else:
        needed = set()
        for b in bodies:
            if b not in by_child:
                raise ModelError(f"{model.label}: body {b!r} is not in the model")
            while b != "ground" and b not in needed:  # a body needs every joint up to ground
                needed.add(b)
                b = by_child[b].parent
    joints = tuple(j for j in model.joints if j.child in needed)
    names = tuple(j.child for j in joints)
    def inverse(r, p):
        return r.T, -(r.T @ p)

    offsets = tuple(((xyz_body_fixed(j.parent_orientation), j.parent_offset),
                     inverse(xyz_body_fixed(j.child_orientation), j.child_offset)) for j in joints)
    parent_index = tuple(names.index(j.parent) if j.parent != "ground" else -1 for j in joints)

    def plain(rp):
        return bool(np.array_equal(rp[0], np.eye(3)) and not rp[1].any())

    plain_offsets = tuple((plain(a), plain(b)) for a, b in offsets)
    return Skeleton(model, joints, names, parent_index, tuple(model.coordinates), offsets, plain_offsets)


def skeleton(model: Model, bodies: tuple[str, ...] | None = None) -> Skeleton:
    return _skeleton(model, None if bodies is None else tuple(bodies))


def enforce_couplers(sk: Skeleton, q: np.ndarray) -> np.ndarray:
    """q (N, C) with every coupled coordinate set from its independent one (q itself if none)."""
    if not sk.model.constraints:
        return q
    q = np.array(q, dtype=float)
    for k in sk.model.constraints:
        q[:, sk.coordinate_index(k.dependent)] = k.value(q[:, sk.coordinate_index(k.independent)])
    return q


def twist_columns(sk: Skeleton, wrt: tuple[str, ...]) -> tuple[str, ...]:
    """The coordinates whose twists a moment arm about `wrt` needs: `wrt`, then every coordinate
    coupled to one of them (its own joint, its own twist)."""
    extra = tuple(k.dependent for k in sk.model.constraints if k.independent in wrt and k.dependent not in wrt)
    return tuple(wrt) + tuple(dict.fromkeys(extra))


def coupling(sk: Skeleton, wrt: tuple[str, ...], q: np.ndarray):
    """[(column k of wrt, column of the dependent in twist_columns, dq_dependent/dq_k (N,))]: OpenSim's
    moment-arm coupling vector. A moment arm about an independent coordinate is its own plus the
    coupled coordinate's times that rate (MomentArmSolver projects the unit speed on the constraints)."""
    columns = twist_columns(sk, wrt)
    return [(wrt.index(k.independent), columns.index(k.dependent),
             k.derivative(q[:, sk.coordinate_index(k.independent)]))
            for k in sk.model.constraints if k.independent in wrt]


def default_coordinates(sk: Skeleton, n: int) -> np.ndarray:
    """(n, C) every coordinate at its default value."""
    return np.repeat(_defaults(sk)[None], n, axis=0)


@per_instance
def _defaults(sk: Skeleton) -> np.ndarray:
    return np.array([sk.model.coordinates[c].default for c in sk.coordinate_names], float)


@dataclass(frozen=True, eq=False)
class JointTable:
    """The skeleton's joints as arrays for the compiled chain: per body its parent and offset
    frames, per transform axis (a body's translations, then its rotations in order) its body,
    kind, coordinate column (-1: none), function (a row of `functions`) and unit axis."""

    parent: np.ndarray  # (B,) int64, -1 for ground
    parent_r: np.ndarray  # (B, 3, 3) parent offset frame in the parent body
    parent_p: np.ndarray  # (B, 3)
    child_r: np.ndarray  # (B, 3, 3) the inverse of the child offset frame
    child_p: np.ndarray  # (B, 3)
    axis_start: np.ndarray  # (B + 1,) int64: body i's axes are axis_start[i] .. axis_start[i + 1]
    rotation: np.ndarray  # (A,) bool
    column: np.ndarray  # (A,) int64
    function: np.ndarray  # (A,) int64
    axis: np.ndarray  # (A, 3)
    functions: FunctionTable


@per_instance
def joint_table(sk: Skeleton) -> JointTable:
    rotation, column, function, axis, starts, fns = [], [], [], [], [0], []
    for j in sk.joints:
        # A constant zero axis (most of a CustomJoint's six) moves nothing: left out.
        axes = [a for a in j.axes if a.coordinate or getattr(a.function, "value", None) != 0.0]
        for a in sorted(axes, key=lambda a: a.name.startswith("rotation")):  # translations first
            rotation.append(a.name.startswith("rotation"))
            column.append(sk.coordinate_index(a.coordinate) if a.coordinate else -1)
            function.append(len(fns))
            fns.append(a.function)
            axis.append(a.axis)
        starts.append(len(rotation))
    (pr, pp), (cr, cp) = (zip(*side) for side in zip(*sk.offsets))
    return JointTable(np.array(sk.parent_index, np.int64), np.array(pr, float), np.array(pp, float),
                      np.array(cr, float), np.array(cp, float), np.array(starts, np.int64),
                      np.array(rotation, bool), np.array(column, np.int64), np.array(function, np.int64),
                      np.array(axis, float).reshape(-1, 3), function_table(fns))


@jit
def _chain(q, twist, parent, parent_r, parent_p, child_r, child_p, axis_start, rotation, column, function, axis,
           kind, start, count, knots, coef, x, w, v):
    """Fill x (N, B, 4, 4), w and v (N, K, 3) for postures q (N, C); twist (C,): each coordinate's
    twist column, -1 for none. The per-posture recursion of forward_kinematics' docstring."""
    r = np.empty((3, 3))  # R_F, then R_F R_1 R_2 ...
    for n in range(q.shape[0]):
        for i in range(parent.shape[0]):
            b = parent[i]
            if b < 0:  # the joint's parent frame F in ground
                r[:, :] = parent_r[i]
                p0, p1, p2 = parent_p[i, 0], parent_p[i, 1], parent_p[i, 2]
            else:
                xb = x[n, b]
                for j in range(3):
                    r[j, 0] = xb[j, 0] * parent_r[i, 0, 0] + xb[j, 1] * parent_r[i, 1, 0] + xb[j, 2] * parent_r[i, 2, 0]
                    r[j, 1] = xb[j, 0] * parent_r[i, 0, 1] + xb[j, 1] * parent_r[i, 1, 1] + xb[j, 2] * parent_r[i, 2, 1]
                    r[j, 2] = xb[j, 0] * parent_r[i, 0, 2] + xb[j, 1] * parent_r[i, 1, 2] + xb[j, 2] * parent_r[i, 2, 2]
                p0 = xb[0, 0] * parent_p[i, 0] + xb[0, 1] * parent_p[i, 1] + xb[0, 2] * parent_p[i, 2] + xb[0, 3]
                p1 = xb[1, 0] * parent_p[i, 0] + xb[1, 1] * parent_p[i, 1] + xb[1, 2] * parent_p[i, 2] + xb[1, 3]
                p2 = xb[2, 0] * parent_p[i, 0] + xb[2, 1] * parent_p[i, 1] + xb[2, 2] * parent_p[i, 2] + xb[2, 3]
            for a in range(axis_start[i], axis_start[i + 1]):
                col = column[a]
                value, slope = function_value(kind, start, count, knots, coef, function[a],
                                              q[n, col] if col >= 0 else 0.0)
                k = twist[col] if col >= 0 else -1
                ax, ay, az = axis[a, 0], axis[a, 1], axis[a, 2]
                if not rotation[a]:  # p_FM = sum_i f_i axis_i, in F: the M origin
                    g0 = r[0, 0] * ax + r[0, 1] * ay + r[0, 2] * az
                    g1 = r[1, 0] * ax + r[1, 1] * ay + r[1, 2] * az
                    g2 = r[2, 0] * ax + r[2, 1] * ay + r[2, 2] * az
                    p0 += value * g0
                    p1 += value * g1
                    p2 += value * g2
                    if k >= 0:
                        v[n, k, 0] += slope * g0
                        v[n, k, 1] += slope * g1
                        v[n, k, 2] += slope * g2
                    continue
                if k >= 0:  # w = f' R axis; the axis passes through the M origin p: v += p x w
                    w0 = slope * (r[0, 0] * ax + r[0, 1] * ay + r[0, 2] * az)
                    w1 = slope * (r[1, 0] * ax + r[1, 1] * ay + r[1, 2] * az)
                    w2 = slope * (r[2, 0] * ax + r[2, 1] * ay + r[2, 2] * az)
                    w[n, k, 0] += w0
                    w[n, k, 1] += w1
                    w[n, k, 2] += w2
                    v[n, k, 0] += p1 * w2 - p2 * w1
                    v[n, k, 1] += p2 * w0 - p0 * w2
                    v[n, k, 2] += p0 * w1 - p1 * w0
                if value == 0.0:
                    continue  # identity
                s, c1 = np.sin(value), 1.0 - np.cos(value)
                for j in range(3):  # R <- R (I + s K + (1 - c) K^2), K = skew(axis) (Rodrigues), row by row
                    u0, u1, u2 = r[j, 0], r[j, 1], r[j, 2]
                    k0, k1, k2 = u1 * az - u2 * ay, u2 * ax - u0 * az, u0 * ay - u1 * ax  # row of R K
                    r[j, 0] = u0 + s * k0 + c1 * (k1 * az - k2 * ay)
                    r[j, 1] = u1 + s * k1 + c1 * (k2 * ax - k0 * az)
                    r[j, 2] = u2 + s * k2 + c1 * (k0 * ay - k1 * ax)
            xi = x[n, i]
            for j in range(3):  # the body: R_FM times the inverse child offset, at the M origin
                for c in range(3):
                    xi[j, c] = r[j, 0] * child_r[i, 0, c] + r[j, 1] * child_r[i, 1, c] + r[j, 2] * child_r[i, 2, c]
                xi[j, 3] = r[j, 0] * child_p[i, 0] + r[j, 1] * child_p[i, 1] + r[j, 2] * child_p[i, 2]
            xi[0, 3] += p0
            xi[1, 3] += p1
            xi[2, 3] += p2
            xi[3, 3] = 1.0


@dataclass(frozen=True)
class Poses:
    transforms: np.ndarray  # (N, B, 4, 4) body to ground
    # K: the coordinates of `wrt`, then those coupled to them (twist_columns)
    angular: np.ndarray  # (N, K, 3) twist w_k per coordinate, ground frame
    linear: np.ndarray  # (N, K, 3) twist v_k (velocity of the point at the ground origin)
    moves: np.ndarray  # (B, K) bool: body b moves with coordinate k


def forward_kinematics(sk: Skeleton, q: np.ndarray, wrt: tuple[str, ...] = ()) -> Poses:
    """Body poses for N postures q (N, C in `sk.coordinate_names` order; rad and m), and the twist
    of each coordinate in `wrt` (and of the coordinates coupled to them, after them)."""
    q = np.ascontiguousarray(enforce_couplers(sk, np.asarray(q, dtype=float)))
    wrt = twist_columns(sk, tuple(wrt))
    n, t = q.shape[0], joint_table(sk)
    x = np.zeros((n, len(sk.bodies), 4, 4))
    w = np.zeros((n, len(wrt), 3))
    v = np.zeros((n, len(wrt), 3))
    _chain(q, _twist_of_column(sk, wrt), t.parent, t.parent_r, t.parent_p, t.child_r, t.child_p, t.axis_start,
           t.rotation, t.column, t.function, t.axis, *t.functions.arrays(), x, w, v)
    return Poses(x, w, v, _moves(sk, wrt))


@per_instance
def _twist_of_column(sk: Skeleton, wrt: tuple[str, ...]) -> np.ndarray:
    out = np.full(len(sk.coordinate_names), -1, np.int64)
    for k, name in enumerate(wrt):
        out[sk.coordinate_index(name)] = k
    return out


@per_instance
def _moves(sk: Skeleton, wrt: tuple[str, ...]) -> np.ndarray:
    return np.stack([sk.moved_by(k) for k in wrt], axis=1) if wrt else np.zeros((len(sk.bodies), 0), bool)
