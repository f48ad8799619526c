"""The 4-link sagittal model at each posture, and its planar dynamics (Eqs. 5-13).

Links (the paper's Figure 1), read off the model's own body tree (sagittal.sagittal_model): 0 foot
(talus, calcn, toes), 1 shank (tibia), 2 thigh (femur, with LaiUhlrich2022's patella), 3 HAT
(pelvis, torso and, where the model has them, both arms at their current coordinates, lumped at the
posture's lumbar angle). Joint i sits at the proximal end of link i: 0 the pivot on the floor (B by default,
or heel C / toe T), 1 the ankle A, 2 the knee K, 3 the hip H, each at its joint's centre (the
child frame's origin). Every quantity is the OpenSim body's, placed by the posture and projected
on the sagittal (x-y) plane, so link centres of mass may lie off the line between joints; that is
the general form of the paper's theta_c (Eq. 6).

All angles theta are relative and counter-clockwise; the Jacobian column of joint j for a point p
distal to it is z x (p - joint_j). Eq. 5 then gives the mass matrix for any link geometry.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.dynamics.contact import Contact
from explorer.dynamics.sagittal_model import HEEL_BODY, TOE_BODY, sagittal_model
from explorer.errors import ModelError
from explorer.jit import jit
from explorer.memo import per_instance
from explorer.osim.meshes import body_meshes
from explorer.osim.model import Model
from explorer.paths.distinct_poses import PosePool
from explorer.paths.kinematics import Poses, Skeleton

LINK_NAMES = ("foot", "shank", "thigh", "HAT")
JOINT_NAMES = ("pivot", "A", "K", "H")


@dataclass(frozen=True)
class FootLandmarks:
    heel: np.ndarray  # C, (3,) in the calcn frame: (min x, min y, 0) of the calcaneus mesh box
    toe: np.ndarray  # T, (3,) in the toes frame: (max x, min y, 0) of the toes mesh box


@per_instance
def foot_landmarks(model: Model) -> FootLandmarks:
    """The heel (calcn) and toe (toes) points from the bounding boxes of their bone meshes."""
    def box(body):
        meshes = body_meshes(model, body)
        if not meshes:
            raise ModelError(f"{model.label}: body {body!r} has no mesh to place the foot landmarks on")
        v = np.concatenate([m.vertices for m in meshes])
        return v.min(axis=0), v.max(axis=0)

    (cmin, _), (tmin, tmax) = box(HEEL_BODY), box(TOE_BODY)
    return FootLandmarks(np.array([cmin[0], cmin[1], 0.0]), np.array([tmax[0], tmin[1], 0.0]))


@dataclass(frozen=True)
class _MassProperties:
    body_mass: np.ndarray  # (B,)
    body_inertia: np.ndarray  # (B, 3, 3) body frame, about the COM
    link_of_body: np.ndarray  # (B,)
    fraction: np.ndarray  # (B,) each body's share of its link's mass
    factor: np.ndarray  # (4,) 2 for the legs when both move together
    link_mass: np.ndarray  # (4,) kg, factor included
    point_body: np.ndarray  # (B + 5,) skeleton index: each body, the ankle, knee, hip children, calcn, toes
    point_local: np.ndarray  # (B + 3, 3) each body's COM, then the ankle, knee and hip centres


@per_instance
def _mass_properties(sk: Skeleton, bilateral: bool) -> _MassProperties:
    sm = sagittal_model(sk.model)
    link_of = {b: i for i, link in enumerate(sm.links) for b in link}
    names = list(sk.bodies) if set(sk.bodies) == set(sm.bodies) else list(sm.bodies)
    bodies = [sk.model.bodies[b] for b in names]
    mass = np.array([b.mass for b in bodies])
    link_of_body = np.array([link_of[b] for b in names])
    link_total = np.bincount(link_of_body, weights=mass, minlength=4)
    for name, link, total in zip(LINK_NAMES, sm.links, link_total):  # a massless body loads (as in OpenSim), a massless link not
        if not total > 0:
            raise ModelError(f"{Path(sk.model.source).name}: the {name} link ({', '.join(link)}) has no mass: its bodies are all 0 kg")
    factor = np.array([2.0, 2.0, 2.0, 1.0]) if bilateral else np.ones(4)
    joint_index = [sk.index(b) for b in sm.joints]
    com = np.array([b.mass_center for b in bodies])
    point_body = np.array([sk.index(b) for b in names] + joint_index + [sk.index(HEEL_BODY), sk.index(TOE_BODY)],
                          np.int64)
    return _MassProperties(mass, np.array([b.inertia for b in bodies]), link_of_body, mass / link_total[link_of_body],
                           factor, factor * link_total, point_body,
                           np.concatenate([com, np.asarray(sm.joint_centres, float).reshape(3, 3)]))


@dataclass(frozen=True)
class PlanarModel:
    """The 2D model at N postures, ground frame with the pivot at the origin (m, kg, kg m^2)."""

    joints: np.ndarray  # (N, 4, 2) pivot, A, K, H
    link_com: np.ndarray  # (N, 4, 2)
    link_mass: np.ndarray  # (4,)
    link_inertia: np.ndarray  # (N, 4) about the link COM, sagittal axis
    heel: np.ndarray  # (N, 2) C
    toe: np.ndarray  # (N, 2) T
    b_point: np.ndarray  # (N, 2) B
    shift: np.ndarray  # (N, 2) what was added to OpenSim's ground positions to put the pivot at 0
    contact: Contact = Contact()

    @property
    def free_joints(self) -> np.ndarray:
        return self.contact.free_joints

    @property
    def welded_foot(self) -> bool:
        return self.contact.welded_foot


@jit
def _lumped_links(pool, rows, point_body, local, inertia, mass, link, fraction, factor, points, com, izz):
    """Under body transforms pool[rows[n, b]] (n of N postures, b of B' bodies): points (N, P, 2), the ground x, y of body-frame points
    `local` (P, 3) fixed in bodies `point_body` (the first B: each body's COM); each link's COM
    (N, 4, 2), the mass-weighted mean of its bodies' (`fraction`: a body's share of its link's
    mass), and its inertia about it (N, 4), sum over its bodies of r_z I r_z^T (about the ground z
    axis, r_z the third row of R) + m d^2 (parallel axes, in-plane distance), times `factor`."""
    nb = mass.shape[0]
    for n in range(rows.shape[0]):
        for p in range(point_body.shape[0]):
            xb = pool[rows[n, point_body[p]]]
            for r in range(2):
                points[n, p, r] = xb[r, 0] * local[p, 0] + xb[r, 1] * local[p, 1] + xb[r, 2] * local[p, 2] + xb[r, 3]
        com[n, :, :] = 0.0
        izz[n, :] = 0.0
        for k in range(nb):
            com[n, link[k], 0] += fraction[k] * points[n, k, 0]
            com[n, link[k], 1] += fraction[k] * points[n, k, 1]
        for k in range(nb):
            xb, l = pool[rows[n, point_body[k]]], link[k]
            own = 0.0
            for i in range(3):
                for j in range(3):
                    own += xb[2, i] * inertia[k, i, j] * xb[2, j]
            dx, dy = points[n, k, 0] - com[n, l, 0], points[n, k, 1] - com[n, l, 1]
            izz[n, l] += own + mass[k] * (dx * dx + dy * dy)
        for l in range(4):
            izz[n, l] *= factor[l]


def planar_model(sk: Skeleton, poses: Poses | PosePool, landmarks: FootLandmarks, contact: Contact = Contact(),
                 bilateral: bool = False) -> PlanarModel:
    """The 4 links at the N postures of `poses` (Poses, or a PosePool of the same transforms)."""
    pool = poses if isinstance(poses, PosePool) else PosePool.of(np.ascontiguousarray(poses.transforms))
    mp = _mass_properties(sk, bilateral)
    nb = len(mp.body_mass)
    # Every point fixed in a body that the model needs, placed at once: the bodies' COMs, the
    # ankle, knee and hip centres (each its child frame's origin) and the heel and toe landmarks.
    local = np.concatenate([mp.point_local, landmarks.heel[None], landmarks.toe[None]])
    n = len(pool.rows)
    points, com, inertia = np.empty((n, len(local), 2)), np.empty((n, 4, 2)), np.empty((n, 4))
    _lumped_links(np.ascontiguousarray(pool.pool), pool.rows, mp.point_body, local, mp.body_inertia, mp.body_mass, mp.link_of_body,
                  mp.fraction, mp.factor, points, com, inertia)
    joints, heel, toe, b_point, shift = (np.empty((n, 4, 2)), np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2)),
                                         np.empty((n, 2)))
    _on_the_pivot(points, nb, "BCT".index(contact.pivot), com, joints, heel, toe, b_point, shift)
    return PlanarModel(joints, com, mp.link_mass, inertia, heel, toe, b_point, shift, contact)


@jit
def _on_the_pivot(points, nb, pivot, com, joints, heel, toe, b_point, shift):
    """From the placed points (N, P, 2; after the nb body COMs: the ankle, knee, hip, heel C and toe T): B, the
    foot of the perpendicular from A to CT; the pivot (0 B, 1 C, 2 T) moved to the origin (`shift`, (N, 2)
    added to OpenSim's ground positions); joints (N, 4, 2) pivot, A, K, H; heel, toe, B and the link COMs
    (`com`, shifted in place) in that frame."""
    for n in range(points.shape[0]):
        ax, ay = points[n, nb, 0], points[n, nb, 1]
        cx, cy = points[n, nb + 3, 0], points[n, nb + 3, 1]
        tx, ty = points[n, nb + 4, 0], points[n, nb + 4, 1]
        dx, dy = tx - cx, ty - cy
        f = ((ax - cx) * dx + (ay - cy) * dy) / (dx * dx + dy * dy)
        bx, by = cx + f * dx, cy + f * dy
        if pivot == 0:
            ox, oy = bx, by
        elif pivot == 1:
            ox, oy = cx, cy
        else:
            ox, oy = tx, ty
        shift[n, 0], shift[n, 1] = -ox, -oy
        joints[n, 0, 0], joints[n, 0, 1] = ox - ox, oy - oy
        for j in range(1, 4):  # A, K, H
            joints[n, j, 0] = points[n, nb + j - 1, 0] - ox
            joints[n, j, 1] = points[n, nb + j - 1, 1] - oy
        for i in range(4):
            com[n, i, 0] -= ox
            com[n, i, 1] -= oy
        heel[n, 0], heel[n, 1] = cx - ox, cy - oy
        toe[n, 0], toe[n, 1] = tx - ox, ty - oy
        b_point[n, 0], b_point[n, 1] = bx - ox, by - oy


def link_com_jacobians(pm: PlanarModel) -> np.ndarray:
    """(N, 4, 2, n) d(link COM)/d(theta) for the free joints (Eqs. 7, 9): column j of link i is
    z x (c_i - joint_j) when joint j is proximal to link i, else zero."""
    free = pm.free_joints
    n, dof = len(pm.joints), len(free)
    jv = np.empty((n, 4, 2, dof))
    _link_com_jacobians(np.ascontiguousarray(pm.link_com), np.ascontiguousarray(pm.joints), int(free[0]), jv)
    return jv


@jit
def _link_com_jacobians(link_com, joints, first, jv):
    """jv[p, i, :, j] = z x (c_i - joint_(first + j)) = (-y, x) for joints proximal to link i, else 0."""
    for p in range(link_com.shape[0]):
        for i in range(4):
            for j in range(jv.shape[3]):
                if first + j <= i:
                    jv[p, i, 0, j] = joints[p, first + j, 1] - link_com[p, i, 1]
                    jv[p, i, 1, j] = link_com[p, i, 0] - joints[p, first + j, 0]
                else:
                    jv[p, i, 0, j] = 0.0
                    jv[p, i, 1, j] = 0.0


def link_angular_jacobians(pm: PlanarModel) -> np.ndarray:
    """(4, n) the z row of J_omega_i (Eqs. 10-13): 1 for every joint proximal to link i."""
    free = pm.free_joints
    return (free[None, :] <= np.arange(4)[:, None]).astype(float)


def mass_matrix(pm: PlanarModel, jv: np.ndarray | None = None) -> np.ndarray:
    """Eq. 5: M = sum_i m_i Jv_i^T Jv_i + Jw_i^T I_i Jw_i, (N, n, n). `jv`: the link COM
    Jacobians if already computed."""
    jv = link_com_jacobians(pm) if jv is None else jv
    jw = link_angular_jacobians(pm)
    mm = np.empty((len(jv), jv.shape[3], jv.shape[3]))
    _mass_matrix(np.ascontiguousarray(jv, dtype=float), jw, np.asarray(pm.link_mass, float),
                 np.ascontiguousarray(pm.link_inertia, dtype=float), mm)
    return mm


@jit
def _mass_matrix(jv, jw, mass, inertia, mm):
    """mm[p] = sum_i mass_i Jv_i^T Jv_i + inertia[p, i] Jw_i^T Jw_i (Jw_i: row i of jw), exactly symmetric."""
    dof = jv.shape[3]
    for p in range(jv.shape[0]):
        for a in range(dof):
            for b in range(a, dof):
                total = 0.0
                for i in range(4):
                    total += mass[i] * (jv[p, i, 0, a] * jv[p, i, 0, b] + jv[p, i, 1, a] * jv[p, i, 1, b])
                    total += inertia[p, i] * jw[i, a] * jw[i, b]
                mm[p, a, b] = total
                mm[p, b, a] = total


def whole_body_com(pm: PlanarModel) -> np.ndarray:
    """(N, 2) mass-weighted mean of the link centres."""
    return np.einsum("i,nia->na", pm.link_mass, pm.link_com) / pm.link_mass.sum()


def com_jacobian(pm: PlanarModel, jv: np.ndarray | None = None) -> np.ndarray:
    """(N, 2, n) the whole-body COM Jacobian J of Eq. 14: the mass-weighted link COM Jacobians
    (`jv` if already computed)."""
    jv = link_com_jacobians(pm) if jv is None else jv
    jac = np.empty((len(jv), 2, jv.shape[3]))
    _com_jacobian(np.ascontiguousarray(jv, dtype=float), pm.link_mass / pm.link_mass.sum(), jac)
    return jac


@jit
def _com_jacobian(jv, share, jac):
    """jac[p] = sum_i share_i Jv_i (share: each link's fraction of the body's mass)."""
    for p in range(jv.shape[0]):
        for r in range(2):
            for a in range(jv.shape[3]):
                total = 0.0
                for i in range(4):
                    total += share[i] * jv[p, i, r, a]
                jac[p, r, a] = total


def foot_position(pm: PlanarModel) -> np.ndarray:
    """(N,) (x_A - x_COM) / (|AK| + |KH|): negative when the ankle is behind the COM."""
    a, k, h = pm.joints[:, 1], pm.joints[:, 2], pm.joints[:, 3]
    leg = np.linalg.norm(k - a, axis=-1) + np.linalg.norm(h - k, axis=-1)
    return (a[:, 0] - whole_body_com(pm)[:, 0]) / leg
