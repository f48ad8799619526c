"""Inverse dynamics of the 4-link chain along a motion: Eq. 1 solved for the generalised forces.

    tau = M(q) q'' + c(q, q') + g(q)

with M the mass matrix of Eq. 5 (planar.mass_matrix), c the Coriolis and centrifugal forces (the
paper's V, with its sign turned: c = -V) and g the gravitational forces (the paper's G, likewise).
Both follow from projecting each link's Newton equation onto its COM Jacobian (Kane's form of Eq. 1):

    c = sum_i m_i Jv_i^T (Jv_i' q'),    g = -sum_i m_i Jv_i^T (0, -9.81),

the link rotations adding nothing to c because in the plane a link's angular acceleration is
Jw_i q'' exactly. Jv_i' q' is the velocity-dependent part of link i's COM acceleration: each link
turns at the sum of the rates of the joints proximal to it, and a vector fixed in link k turning at
w_k accelerates by -w_k^2 times itself, so

    Jv_i' q' = -sum_{k<i} w_k^2 (joint_{k+1} - joint_k) - w_i^2 (c_i - joint_i).

The chain's shape is the one at each frame (planar.PlanarModel): the HAT is rigid at its frame's
lumbar angle, as in the potentials. q (rad) are the free joints' angles theta0..theta3 (theta1..theta3
with the welded foot), in that order; tau in N m. theta0 is moved by no muscle: its tau is the moment
the floor applies to the foot about the pivot (`floor_reaction`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.dynamics.planar import PlanarModel, com_jacobian, link_com_jacobians, mass_matrix

GRAVITY = np.array([0.0, -9.81])  # m s^-2, OpenSim's default


def link_rates(pm: PlanarModel, qdot: np.ndarray) -> np.ndarray:
    """(N, 4) each link's angular velocity (rad/s): the sum of the free joints' rates proximal to it."""
    free = pm.free_joints
    full = np.zeros((len(qdot), 4))
    full[:, free] = qdot
    return np.cumsum(full, axis=1)


def link_velocity_accelerations(pm: PlanarModel, qdot: np.ndarray) -> np.ndarray:
    """(N, 4, 2) Jv_i' q' (m s^-2): each link COM's acceleration at zero q'' (centripetal terms)."""
    w2 = link_rates(pm, qdot) ** 2  # (N, 4)
    segment = np.diff(pm.joints, axis=1)  # (N, 3, 2) joint_{k+1} - joint_k, fixed in link k
    along = np.concatenate([np.zeros_like(segment[:, :1]), np.cumsum(-w2[:, :3, None] * segment, axis=1)], axis=1)
    return along - w2[..., None] * (pm.link_com - pm.joints)


def velocity_forces(pm: PlanarModel, qdot: np.ndarray, jv: np.ndarray | None = None) -> np.ndarray:
    """c(q, q'): (N, n) Coriolis and centrifugal generalised forces (N m), sum_i m_i Jv_i^T Jv_i' q'."""
    jv = link_com_jacobians(pm) if jv is None else jv
    a = link_velocity_accelerations(pm, qdot)
    return np.einsum("i,niad,nia->nd", pm.link_mass, jv, a)


def gravity_forces(pm: PlanarModel, jv: np.ndarray | None = None) -> np.ndarray:
    """g(q): (N, n) generalised forces (N m) that hold the chain up against gravity, -sum_i m_i Jv_i^T g."""
    jv = link_com_jacobians(pm) if jv is None else jv
    return -np.einsum("i,niad,a->nd", pm.link_mass, jv, GRAVITY)


def com_velocity_acceleration(pm: PlanarModel, qdot: np.ndarray) -> np.ndarray:
    """J' q': (N, 2) the whole-body COM's acceleration at zero q'' (m s^-2), the term Eq. 16 drops."""
    a = link_velocity_accelerations(pm, qdot)
    return np.einsum("i,nia->na", pm.link_mass, a) / pm.link_mass.sum()


def com_acceleration(pm: PlanarModel, qdot: np.ndarray, qddot: np.ndarray) -> np.ndarray:
    """Eq. 15: (N, 2) the whole-body COM acceleration J q'' + J' q' (m s^-2); column 0 progression, 1 support."""
    return np.einsum("nad,nd->na", com_jacobian(pm), qddot) + com_velocity_acceleration(pm, qdot)


def inverse_dynamics(pm: PlanarModel, qdot: np.ndarray, qddot: np.ndarray) -> np.ndarray:
    """Eq. 1 solved for the generalised forces: (N, n) tau = M q'' + c + g (N m) for rates (N, n) rad/s and
    accelerations (N, n) rad/s^2 of the free joints."""
    jv = link_com_jacobians(pm)
    return (np.einsum("nde,ne->nd", mass_matrix(pm, jv), qddot) + velocity_forces(pm, qdot, jv)
            + gravity_forces(pm, jv))


@dataclass(frozen=True)
class FloorReaction:
    """What the floor does to the foot when the chain pivots on it (joint 0), per frame."""

    moment: np.ndarray  # (N,) N m about the pivot, counter-clockwise: tau_0
    force: np.ndarray  # (N, 2) N, the whole body's m (a_COM - g)
    cop: np.ndarray  # (N, 2) m, where that force meets the sole line heel-toe (pivot at the origin)
    cop_along_foot: np.ndarray  # (N,) 0 at the heel, 1 at the toe
    on_foot: np.ndarray  # (N,) bool: the centre of pressure lies between heel and toe


def floor_reaction(pm: PlanarModel, floor_moment: np.ndarray, com_accel: np.ndarray) -> FloorReaction:
    """The floor's force (Newton for the whole body) and the centre of pressure at which it gives the
    moment `floor_moment` about the pivot: the point p = heel + s (toe - heel) with (p x F)_z = tau_0."""
    force = pm.link_mass.sum() * (com_accel - GRAVITY)
    heel, d = pm.heel, pm.toe - pm.heel
    den = d[:, 0] * force[:, 1] - d[:, 1] * force[:, 0]
    s = (floor_moment - heel[:, 0] * force[:, 1] + heel[:, 1] * force[:, 0]) / np.where(den != 0, den, np.nan)
    cop = heel + s[:, None] * d
    return FloorReaction(floor_moment, force, cop, s, (s >= 0) & (s <= 1))

