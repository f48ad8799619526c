"""Postures: the 2D model's angles and the OpenSim coordinates they stand for (Eqs. 17-20).

theta0 is the foot's angle to the ground and theta1..3 the relative angles of shank, thigh and
HAT, counter-clockwise seen from the right (x anterior, y up, z to the right); pelvic tilt is the
pelvis's angle (positive = posterior). A model's coordinate q of the joint between a parent link
and its child turns the child by sign * q about z (planar.sagittal_mapping reads the signs from the
model's joint axes). With the signs s of ankle, knee, hip, lumbar and pelvis tilt the paper's
Eqs. 17-20 read

    ankle = -s_a theta1,  knee = -s_k theta2,  hip = s_h (theta0 + theta1 + theta2 - s_p tilt),
    lumbar = s_l (theta0 + theta1 + theta2 + theta3 - s_p tilt),  pelvis_tilt = s_p tilt,

gait2354's signs being all +1 (its knee flexion negative); LaiUhlrich2022's knee is -1.
Degrees at this edge; every function past it works in radians.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import InputError

POSTURE_COLUMNS = ("theta0", "theta1", "theta2", "theta3", "pelvic_tilt")
OPENSIM_COLUMNS = ("ankle", "knee", "hip", "lumbar", "pelvic_tilt")
# The model coordinate each OPENSIM_COLUMNS entry sets.
OPENSIM_COORDINATES = ("ankle_angle_r", "knee_angle_r", "hip_flexion_r", "lumbar_extension", "pelvis_tilt")
# The paper's constraint: no more than 90 degrees of lumbar flexion.
LUMBAR_FLEXION_LIMIT_DEG = -90.0
# Past two full turns an angle is a typo (or an overflow waiting to happen), not a posture.
MAX_ANGLE_DEG = 720.0
# The paper's initial kinematic position (theta0..theta3, pelvic tilt).
INITIAL_POSTURE = (0.0, 0.0, 90.0, -90.0, 0.0)


@dataclass(frozen=True)
class SagittalMapping:
    """Which model coordinate each OPENSIM_COLUMNS entry sets, and its sign: +1 where a positive
    value turns the joint's child link counter-clockwise (about +z) relative to its parent."""

    coordinates: tuple[str, str, str, str, str] = OPENSIM_COORDINATES
    signs: tuple[float, float, float, float, float] = (1.0, 1.0, 1.0, 1.0, 1.0)


# The paper's Eqs. 17-20 as written, for gait2354 (and gait2392, which has its joints).
PAPER_MAPPING = SagittalMapping()


def as_postures(postures, where: str = "postures") -> np.ndarray:
    """(N, 4) theta1..3 + pelvic tilt (theta0 = 0) or (N, 5) theta0..3 + pelvic tilt, degrees ->
    (N, 5) degrees. A single posture may be given flat."""
    try:
        a = np.array(postures, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{where}: not numeric") from None
    if a.ndim == 1:
        a = a[None]
    if a.ndim != 2 or a.shape[1] not in (4, 5):
        raise InputError(f"{where}: expected (N, 4) [theta1, theta2, theta3, pelvic_tilt] or (N, 5) with theta0 first, got shape {a.shape}")
    bad = ~np.isfinite(a)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        cols = POSTURE_COLUMNS[1:] if a.shape[1] == 4 else POSTURE_COLUMNS
        raise InputError(f"{where}: row {r} {cols[c]} is {a[r, c]} (angles must be finite degrees)")
    big = np.abs(a) > MAX_ANGLE_DEG
    if big.any():
        r, c = np.argwhere(big)[0]
        cols = POSTURE_COLUMNS[1:] if a.shape[1] == 4 else POSTURE_COLUMNS
        raise InputError(f"{where}: row {r} {cols[c]} is {a[r, c]:g} deg, beyond +-{MAX_ANGLE_DEG:g} deg")
    if a.shape[1] == 4:
        a = np.concatenate([np.zeros((len(a), 1)), a], axis=1)
    return a


def opensim_angles(postures_deg: np.ndarray, mapping: SagittalMapping = PAPER_MAPPING) -> np.ndarray:
    """(N, 5) theta0..3, pelvic tilt -> (N, 5) the model's ankle, knee, hip, lumbar, pelvic tilt
    coordinates (degrees), Eqs. 17-20 with the model's signs."""
    t0, t1, t2, t3, tilt = np.asarray(postures_deg, dtype=float).T
    s_a, s_k, s_h, s_l, s_p = mapping.signs
    ankle = -t1  # Eq. 17: the foot turns by -theta1 relative to the shank
    knee = -t2  # Eq. 18: the shank by -theta2 relative to the thigh
    hip = t2 + t1 + t0 - tilt  # Eq. 19: the thigh's angle minus the pelvis's
    lumbar = hip + t3  # Eq. 20: the HAT's (the torso's) angle minus the pelvis's
    return np.stack([s_a * ankle, s_k * knee, s_h * hip, s_l * lumbar, s_p * tilt], axis=1)


def sagittal_angles(opensim_deg: np.ndarray, mapping: SagittalMapping = PAPER_MAPPING) -> np.ndarray:
    """The inverse of `opensim_angles`, with no flat-foot assumption:
    theta0 = pelvic tilt + hip + knee + ankle (each turned into its planar angle)."""
    ankle, knee, hip, lumbar, tilt = (np.asarray(opensim_deg, dtype=float) * np.asarray(mapping.signs)).T
    return np.stack([tilt + hip + knee + ankle, -ankle, -knee, lumbar - hip, tilt], axis=1)


def lumbar_planar_angle(opensim_deg: np.ndarray, mapping: SagittalMapping = PAPER_MAPPING) -> np.ndarray:
    """(N,) the torso's angle relative to the pelvis (deg, positive = extension)."""
    return np.asarray(opensim_deg)[:, 3] * mapping.signs[3]


def satisfies_constraint(opensim_deg: np.ndarray, mapping: SagittalMapping = PAPER_MAPPING) -> np.ndarray:
    """(N,) True where lumbar flexion is at most 90 degrees (the paper's constraint)."""
    return lumbar_planar_angle(opensim_deg, mapping) >= LUMBAR_FLEXION_LIMIT_DEG - 1e-9
