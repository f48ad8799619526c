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
from functools import lru_cache

import numpy as np

from .errors import ModelError
from .model import Joint, Model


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


def homogeneous(r: np.ndarray, p: np.ndarray) -> np.ndarray:
    t = np.zeros(r.shape[:-2] + (4, 4))
    t[..., :3, :3] = r
    t[..., :3, 3] = p
    t[..., 3, 3] = 1.0
    return t


def rigid_inverse(t: np.ndarray) -> np.ndarray:
    rt = np.swapaxes(t[..., :3, :3], -1, -2)
    return homogeneous(rt, -(rt @ t[..., :3, 3:])[..., 0])


@dataclass(frozen=True, eq=False)
class Skeleton:
    """The joints that place a chosen set of bodies, compiled once per model."""

    model: Model
    joints: tuple[Joint, ...]
    bodies: tuple[str, ...]  # child body of each joint, same order
    parent_index: tuple[int, ...]  # index into bodies, -1 for ground
    coordinate_names: tuple[str, ...]  # column order of every q array
    offsets: tuple[tuple[np.ndarray, np.ndarray], ...]  # per joint: parent offset, inverse child offset

    def index(self, body: str) -> int:
        try:
            return self.bodies.index(body)
        except ValueError:
            raise ModelError(f"{self.model.name}: body {body!r} is not in the model") from None

    def coordinate_index(self, name: str) -> int:
        try:
            return self.coordinate_names.index(name)
        except ValueError:
            raise ModelError(f"{self.model.name}: no coordinate {name!r}") from None

    def moved_by(self, coordinate: str) -> np.ndarray:
        """(B,) bool: the bodies a coordinate moves (its joint's child and that child's descendants)."""
        moved = np.zeros(len(self.bodies), bool)
        for i, j in enumerate(self.joints):
            p = self.parent_index[i]
            moved[i] = coordinate in j.coordinates or (p >= 0 and moved[p])
        return moved


@lru_cache(maxsize=16)
def _skeleton(model: Model, bodies: tuple[str, ...] | None) -> Skeleton:
    by_child = {j.child: j for j in model.joints}
    if bodies is None:
        needed = set(by_child)
    else:
        needed = set()
        for b in bodies:
            if b not in by_child:
                raise ModelError(f"{model.name}: body {b!r} is not in the model")
            while b != "ground" and b not in needed:  # a body needs every joint up to ground
                needed.add(b)
                b = by_child[b].parent
    joints = tuple(j for j in model.joints if j.child in needed)
    names = tuple(j.child for j in joints)
    offsets = tuple((homogeneous(xyz_body_fixed(j.parent_orientation), j.parent_offset),
                     rigid_inverse(homogeneous(xyz_body_fixed(j.child_orientation), j.child_offset))) for j in joints)
    parent_index = tuple(names.index(j.parent) if j.parent != "ground" else -1 for j in joints)
    return Skeleton(model, joints, names, parent_index, tuple(model.coordinates), offsets)


def skeleton(model: Model, bodies: tuple[str, ...] | None = None) -> Skeleton:
    return _skeleton(model, None if bodies is None else tuple(bodies))


def default_coordinates(sk: Skeleton, n: int) -> np.ndarray:
    """(n, C) every coordinate at its default value."""
    return np.tile([sk.model.coordinates[c].default for c in sk.coordinate_names], (n, 1)).astype(float)


def joint_transform(joint: Joint, q: dict[str, np.ndarray], n: int, wrt: tuple[str, ...]):
    """X_FM (n, 4, 4) of one joint, and dX_FM/dq_k for each coordinate k of `wrt` it depends on."""
    rots = [(a, axis_rotation(a.axis, a.function(q[a.coordinate]) if a.coordinate
                              else np.full(n, a.function.value))) for a in joint.axes if a.name.startswith("rotation")]
    r = np.broadcast_to(np.eye(3), (n, 3, 3))
    for _, ri in rots:
        r = r @ ri
    p = np.zeros((n, 3))
    for a in joint.axes:
        if a.name.startswith("translation"):
            v = a.function(q[a.coordinate]) if a.coordinate else np.full(n, a.function.value)
            p = p + v[:, None] * a.axis
    derivs = {}
    for k in wrt:
        if k not in joint.coordinates:
            continue
        dr = np.zeros((n, 3, 3))
        for i, (a, _) in enumerate(rots):
            if a.coordinate != k:
                continue
            left = np.broadcast_to(np.eye(3), (n, 3, 3))
            for _, rj in rots[:i]:
                left = left @ rj
            right = np.broadcast_to(np.eye(3), (n, 3, 3))
            for _, rj in rots[i:]:
                right = right @ rj
            dr = dr + a.function.derivative(q[k])[:, None, None] * (left @ skew(a.axis) @ right)
        dp = np.zeros((n, 3))
        for a in joint.axes:
            if a.name.startswith("translation") and a.coordinate == k:
                dp = dp + a.function.derivative(q[k])[:, None] * a.axis
        d = np.zeros((n, 4, 4))
        d[:, :3, :3] = dr
        d[:, :3, 3] = dp
        derivs[k] = d
    return homogeneous(r, p), derivs


@dataclass(frozen=True)
class Poses:
    transforms: np.ndarray  # (N, B, 4, 4) body to ground
    angular: np.ndarray  # (N, K, 3) twist w_k per coordinate of `wrt`, ground frame
    linear: np.ndarray  # (N, K, 3) twist v_k (velocity of the point at the ground origin)
    moves: np.ndarray  # (B, K) bool: body b moves with coordinate k


def forward_kinematics(sk: Skeleton, q: np.ndarray, wrt: tuple[str, ...] = ()) -> Poses:
    """Body poses for N postures q (N, C in `sk.coordinate_names` order; rad and m)."""
    q = np.asarray(q, dtype=float)
    n = q.shape[0]
    qd = {c: q[:, i] for i, c in enumerate(sk.coordinate_names)}
    x = np.empty((n, len(sk.bodies), 4, 4))
    w = np.zeros((n, len(wrt), 3))
    v = np.zeros((n, len(wrt), 3))
    for i, j in enumerate(sk.joints):
        parent_offset, child_offset_inv = sk.offsets[i]
        p = sk.parent_index[i]
        xf = parent_offset if p < 0 else x[:, p] @ parent_offset  # the joint's F frame in ground
        t, derivs = joint_transform(j, qd, n, wrt)
        x[:, i] = xf @ t @ child_offset_inv
        for k, dt in derivs.items():
            # dX/dq X^-1 in F, carried to ground: the spatial twist of this coordinate.
            xf_b = np.broadcast_to(xf, (n, 4, 4))
            twist = xf_b @ dt @ rigid_inverse(t) @ rigid_inverse(xf_b)
            kk = wrt.index(k)
            w[:, kk] = np.stack([twist[:, 2, 1], twist[:, 0, 2], twist[:, 1, 0]], axis=-1)
            v[:, kk] = twist[:, :3, 3]
    moves = np.stack([sk.moved_by(k) for k in wrt], axis=1) if wrt else np.zeros((len(sk.bodies), 0), bool)
    return Poses(x, w, v, moves)
