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
    free = contact.free_joints  # contiguous: 0..3, or 1..3 with the welded foot
    r = np.empty((n, len(free), m))
    rates = np.zeros((0, 4)) if ankle_rates is None else np.ascontiguousarray(ankle_rates, dtype=float)
    _generalized_forces(np.ascontiguousarray(moment_arms, dtype=float), float(signs[0]), float(signs[1]),
                        float(signs[2]), int(free[0]), rates, r)
    return r


@jit
def _generalized_forces(arms, s_ankle, s_knee, s_hip, first, ankle_rates, r):
    """r[p, j - first, k]: -s * the moment arm about the coordinate theta_j drives (1 ankle, 2 knee,
    3 hip; 0 on theta0), then, with ankle rates (N, 4; else (0, 4)), the ankle's term on every free joint
    (d(ankle)/d(theta_j) times the ankle moment arm) in place of -s_a on theta1."""
    corrected = ankle_rates.shape[0] > 0
    for p in range(arms.shape[0]):
        for k in range(arms.shape[1]):
            if first == 0:
                r[p, 0, k] = 0.0
            r[p, 1 - first, k] = 0.0 if corrected else -s_ankle * arms[p, k, ANKLE]
            r[p, 2 - first, k] = -s_knee * arms[p, k, KNEE]
            r[p, 3 - first, k] = -s_hip * arms[p, k, HIP]
            if corrected:
                for j in range(first, 4):
                    r[p, j - first, k] += ankle_rates[p, j] * arms[p, k, ANKLE]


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
    """Fill x (N, n, m) with a^-1 b; False where a pivot is not positive (or NaN). Each a is factored
    once (LU, L unit lower, no pivoting), then each column of b is substituted forward and back."""
    n, m = a.shape[1], b.shape[2]
    lu = np.empty((n, n))
    inverse = np.empty(n)  # 1 / U's diagonal
    for p in range(a.shape[0]):
        lu[:, :] = a[p]
        for k in range(n):
            pivot = lu[k, k]
            if not pivot > 0.0:
                return False
            inverse[k] = 1.0 / pivot
            for i in range(k + 1, n):
                f = lu[i, k] * inverse[k]
                lu[i, k] = f
                for j in range(k + 1, n):
                    lu[i, j] -= f * lu[k, j]
        xp = x[p]
        for i in range(n):  # L y = b, a row of all columns at a time
            for j in range(m):
                xp[i, j] = b[p, i, j]
            for k in range(i):
                f = lu[i, k]
                for j in range(m):
                    xp[i, j] -= f * xp[k, j]
        for i in range(n - 1, -1, -1):  # U x = y
            for k in range(i + 1, n):
                f = lu[i, k]
                for j in range(m):
                    xp[i, j] -= f * xp[k, j]
            f = inverse[i]
            for j in range(m):
                xp[i, j] *= f
    return True


def task_potentials(com_jacobian: np.ndarray, joint_potentials: np.ndarray) -> np.ndarray:
    """Eq. 16 (static, velocities zero): J M^-1 R, (N, 2, M) COM acceleration per newton
    (m s^-2 N^-1); row 0 progression (x, anterior), row 1 support (y, up)."""
    out = np.empty((len(joint_potentials), 2, joint_potentials.shape[2]))
    _batched_product(np.ascontiguousarray(com_jacobian, dtype=float),
                     np.ascontiguousarray(joint_potentials, dtype=float), out)
    return out


@jit
def _batched_product(a, b, out):
    """out[p] = a[p] @ b[p] for small a (N, r, n) and b (N, n, m)."""
    for p in range(a.shape[0]):
        for i in range(a.shape[1]):
            for k in range(b.shape[2]):
                out[p, i, k] = 0.0
            for j in range(a.shape[2]):
                f = a[p, i, j]
                for k in range(b.shape[2]):
                    out[p, i, k] += f * b[p, j, k]
