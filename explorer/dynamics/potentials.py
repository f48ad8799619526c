"""Muscle potentials: acceleration per newton of muscle force (Eqs. 1-4 and 14-16).

With the HAT rigid, a muscle's torque about a joint is an internal pair between the two links the
joint connects, so its generalised force on theta_j is its moment arm about the OpenSim coordinate
that theta_j drives times that coordinate's rate: Eqs. 17-19 give d(ankle)/d(theta1) = -s_a,
d(knee)/d(theta2) = -s_k, d(hip)/d(theta3) = -s_h with the pelvis turning with the trunk (s: the
model's signs, posture.SagittalMapping; all +1 for gait2354, whose R is minus its moment arms). theta0 moves the whole body rigidly:
no muscle acts on it. Trunk muscles span pelvis and torso, inside the rigid HAT: zero potential.
"""

from __future__ import annotations

import numpy as np

from explorer.dynamics.contact import Contact
from explorer.jit import jit

# Index of hip, knee, ankle, lumbar in a (..., 4) moment-arm array (muscles.MOMENT_ARM_COORDINATES).
HIP, KNEE, ANKLE, LUMBAR = range(4)


def generalized_forces(moment_arms: np.ndarray, contact: Contact = Contact(),
                       signs: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0, 1.0),
                       ankle_rates: np.ndarray | None = None) -> np.ndarray:
    """R: (N, M, 4) moment arms (hip, knee, ankle, lumbar; m) -> (N, n, M) generalised force per
    newton of muscle tension on the contact's free joints (theta0..theta3, or theta1..theta3 with the
    welded foot); N m / N. `signs`: the model's ankle, knee, hip, lumbar, tilt signs
    (posture.SagittalMapping.signs); `ankle_rates` (N, 4): d(ankle)/d(theta_j) where the model's
    ankle is corrected (sagittal.coordinates_and_ankle_rates), replacing -s_a on theta1 and 0 on the
    others."""
    n, m, _ = moment_arms.shape
    s_ankle, s_knee, s_hip = signs[:3]
    free = contact.free_joints  # contiguous: 0..3, or 1..3 with the welded foot
    r = np.zeros((n, len(free), m))
    r[:, 1 - free[0]] = -s_ankle * moment_arms[..., ANKLE]
    r[:, 2 - free[0]] = -s_knee * moment_arms[..., KNEE]
    r[:, 3 - free[0]] = -s_hip * moment_arms[..., HIP]
    if ankle_rates is not None:
        r[:, 1 - free[0]] = 0.0
        ankle = moment_arms[..., ANKLE]
        for j in free:
            r[:, j - free[0]] += ankle_rates[:, j, None] * ankle
    return r


def joint_potentials(mass_matrix: np.ndarray, generalized_forces: np.ndarray) -> np.ndarray:
    """Eq. 4: M^-1 R, (N, n, M) angular acceleration per newton (rad s^-2 N^-1)."""
    return solve_spd(mass_matrix, generalized_forces)


def solve_spd(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched solve of a x = b for small symmetric positive-definite a (N, n, n), b (N, n, m):
    Gaussian elimination posture by posture in compiled code (no pivoting needed for SPD; a
    pivot that is not positive refuses the matrix). LAPACK's batched solve pays a per-matrix
    call that dominates for 4 x 4 systems."""
    x = np.empty(b.shape)
    ok = _eliminate(np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float), x)
    if not (ok and np.isfinite(x).all()):
        raise np.linalg.LinAlgError("mass matrix is not positive definite")
    return x


@jit
def _eliminate(a, b, x):
    """Fill x (N, n, m) with a^-1 b; False where a pivot is not positive (or NaN)."""
    n, m = a.shape[1], b.shape[2]
    lu = np.empty((n, n))
    for p in range(a.shape[0]):
        lu[:, :] = a[p]
        xp = x[p]
        xp[:, :] = b[p]
        for k in range(n):
            pivot = lu[k, k]
            if not pivot > 0.0:
                return False
            for j in range(k, n):
                lu[k, j] /= pivot
            for j in range(m):
                xp[k, j] /= pivot
            for i in range(k + 1, n):
                f = lu[i, k]
                for j in range(k, n):
                    lu[i, j] -= f * lu[k, j]
                for j in range(m):
                    xp[i, j] -= f * xp[k, j]
        for k in range(n - 1, 0, -1):  # back substitution
            for i in range(k):
                f = lu[i, k]
                for j in range(m):
                    xp[i, j] -= f * xp[k, j]
    return True


def task_potentials(com_jacobian: np.ndarray, joint_potentials: np.ndarray) -> np.ndarray:
    """Eq. 16 (static, velocities zero): J M^-1 R, (N, 2, M) COM acceleration per newton
    (m s^-2 N^-1); row 0 progression (x, anterior), row 1 support (y, up)."""
    return com_jacobian @ joint_potentials
