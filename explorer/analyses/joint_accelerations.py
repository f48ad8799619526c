"""Joint accelerations: what M^-1 R does at each anatomical joint (the dynamic-coupling lesson).

Eq. 4 gives a muscle's potential to accelerate the 2D model's relative angles theta0..theta3
(`Result.joint_potentials`, rad s^-2 N^-1). A teacher speaks of the ankle, knee and hip, so the theta
accelerations are mapped onto the OpenSim coordinates by differentiating Eqs. 17-20 twice. The
HAT is rigid in the dynamics (the lumbar angle of Eq. 20 is held), so the pelvis turns with the
trunk and the pelvic tilt of Eq. 19 becomes the dependent angle:

    ankle'' = -theta1''                             (Eq. 17)
    knee''  = -theta2''                             (Eq. 18)
    hip''   = -theta3''          (Eq. 20, lumbar'' = hip'' + theta3'' = 0)
    tilt''  = theta0'' + theta1'' + theta2'' + theta3''   (Eq. 19)

Signs are OpenSim's (Table 1's footnote): positive is ankle dorsiflexion, knee extension, hip
flexion. A muscle that does not cross a joint still accelerates it, because M couples the links:
the soleus extends the knee.

Each link's absolute angular acceleration (the sum of the theta accelerations proximal to it,
counter-clockwise, x anterior and y up: positive tilts a link's top backward) explains the why.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.dynamics.planar import LINK_NAMES

JOINTS = ("ankle", "knee", "hip")
# d(ankle, knee, hip, pelvic tilt)/d(theta0..theta3) with the HAT rigid: Eqs. 17-20 differentiated.
ANATOMICAL_FROM_THETA = np.array([
    [0.0, -1.0, 0.0, 0.0],  # ankle
    [0.0, 0.0, -1.0, 0.0],  # knee
    [0.0, 0.0, 0.0, -1.0],  # hip
    [1.0, 1.0, 1.0, 1.0],  # pelvic tilt (turns with the rigid HAT)
])
# What a positive and a negative acceleration of each joint is called.
DIRECTIONS = {"ankle": ("dorsiflexion", "plantarflexion"), "knee": ("extension", "flexion"),
              "hip": ("flexion", "extension")}
UNIT = "rad s\u207b\u00b2 N\u207b\u00b9"


def theta_accelerations(joint_potentials: np.ndarray) -> np.ndarray:
    """(N, n, M) M^-1 R over the free thetas -> (N, 4, M) over theta0..theta3: the welded foot's
    theta0 row (no joint 0) is zero."""
    jp = np.asarray(joint_potentials, dtype=float)
    if jp.shape[1] == 4:
        return jp
    if jp.shape[1] != 3:
        raise ValueError(f"joint potentials: expected 3 or 4 rows (theta), got shape {jp.shape}")
    return np.concatenate([np.zeros_like(jp[:, :1]), jp], axis=1)


def anatomical_accelerations(joint_potentials: np.ndarray) -> np.ndarray:
    """(N, 4, M) ankle, knee, hip, pelvic tilt angular acceleration per newton of muscle tension
    (rad s^-2 N^-1, OpenSim signs), from `Result.joint_potentials`."""
    return np.einsum("aj,njm->nam", ANATOMICAL_FROM_THETA, theta_accelerations(joint_potentials))


def joint_accelerations(joint_potentials: np.ndarray) -> np.ndarray:
    """(N, 3, M) ankle, knee, hip angular acceleration per newton (rad s^-2 N^-1): positive is
    dorsiflexion, extension, flexion."""
    return anatomical_accelerations(joint_potentials)[:, :3]


def link_accelerations(joint_potentials: np.ndarray) -> np.ndarray:
    """(N, 4, M) absolute angular acceleration of foot, shank, thigh, HAT per newton (rad s^-2 N^-1,
    counter-clockwise: positive tilts a vertical link's top backward)."""
    return np.cumsum(theta_accelerations(joint_potentials), axis=1)


def induced_acceleration(res, joint: str) -> np.ndarray:
    """(N, M) every muscle's angular acceleration at `joint` (ankle, knee or hip), rad s^-2 N^-1:
    the quantity "Induced acceleration at <joint>"."""
    if joint not in JOINTS:
        raise ValueError(f"joint {joint!r}: use one of {', '.join(JOINTS)}")
    return joint_accelerations(res.joint_potentials)[:, JOINTS.index(joint)]


@dataclass(frozen=True)
class JointAcceleration:
    joint: str  # ankle, knee, hip
    value: float  # rad s^-2 N^-1, OpenSim sign
    direction: str  # e.g. "extension" (the sign's name), "none" when exactly zero
    crosses: bool  # the muscle has a non-zero moment arm about this joint


@dataclass(frozen=True)
class JointAccelerationTable:
    muscle: str
    rows: tuple[JointAcceleration, ...]
    links: dict  # link name -> absolute angular acceleration, rad s^-2 N^-1


def table(res, muscle: str, i: int = 0, tol: float = 1e-12) -> JointAccelerationTable:
    """The "Joint accelerations" table for one muscle at posture i of a Result."""
    from explorer.dynamics.potentials import ANKLE, HIP, KNEE

    m = res.muscles.index(muscle)
    acc = joint_accelerations(res.joint_potentials[i:i + 1, :, m:m + 1])[0, :, 0]
    arms = res.moment_arms[i, m, [ANKLE, KNEE, HIP]]
    rows = tuple(JointAcceleration(j, float(a), "none" if a == 0 else DIRECTIONS[j][0 if a > 0 else 1],
                                   bool(abs(r) > tol)) for j, a, r in zip(JOINTS, acc, arms))
    links = link_accelerations(res.joint_potentials[i:i + 1, :, m:m + 1])[0, :, 0]
    return JointAccelerationTable(muscle, rows, dict(zip(LINK_NAMES, map(float, links))))
