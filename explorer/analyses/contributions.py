"""What each force did to the centre of mass: induced accelerations of a motion (beyond the paper's potentials).

Eq. 1 with every force named, solved for the accelerations (Eq. 2) and mapped to the COM (Eq. 15):

    a_COM = J q'' + J' q'
          = sum_i J M^-1 R_i F_i          each muscle: its potential (Eq. 16) times its force
          + sum_j J M^-1 e_j r_j          each joint's reserve torque
          + J M^-1 (-g)                   gravity
          + J M^-1 (-c) + J' q'           the velocity terms (Coriolis and centrifugal, and Eq. 15's J' q')
          + J M^-1 e_0 tau_0              the floor's moment about the pivot (joint 0; none with the welded foot)

The sum equals the COM acceleration of the motion's own kinematics wherever the forces reproduce the
inverse-dynamics torques (tau = M q'' + c + g): the closure residual measures it. With `sides` = 2 (both
legs together) each muscle's contribution is that of one leg's muscle, and both legs' count in the sum.
Row 0 of every (.., 2, ..) array is progression (x, anterior), row 1 support (y, up); m s^-2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.analyses.groups import groups_for
from explorer.dynamics import inverse_dynamics as inv
from explorer.dynamics.potentials import solve_spd


@dataclass(frozen=True)
class Contributions:
    muscles: np.ndarray  # (N, 2, M) each muscle (one leg), NaN where its force is unknown
    reserves: np.ndarray  # (N, 2, J) each actuated joint's reserve
    gravity: np.ndarray  # (N, 2)
    velocity: np.ndarray  # (N, 2)
    floor: np.ndarray  # (N, 2) zero with the welded foot
    com_acceleration: np.ndarray  # (N, 2) J q'' + J' q' of the motion's kinematics
    sides: float

    @property
    def total(self) -> np.ndarray:
        """(N, 2) the sum of every contribution (muscles of unknown force left out)."""
        return (self.sides * np.nansum(self.muscles, axis=2) + self.reserves.sum(axis=2) + self.gravity
                + self.velocity + self.floor)

    @property
    def closure_residual(self) -> np.ndarray:
        """(N,) |sum of contributions - COM acceleration| (m s^-2)."""
        return np.linalg.norm(self.total - self.com_acceleration, axis=1)


def contributions(result, forces: np.ndarray, reserves: np.ndarray, floor_moment: np.ndarray | None,
                  qdot: np.ndarray, qddot: np.ndarray, actuated: np.ndarray, sides: float = 1.0) -> Contributions:
    """Every force's COM acceleration at N frames of an `evaluate` Result (its M, J, R and chain): muscle
    `forces` (N, M) N, `reserves` (N, J) N m on the free-joint indices `actuated` (J,), the floor's moment
    (N,) N m on joint 0 (None with the welded foot), the motion's rates `qdot` and accelerations `qddot`
    (N, n) of the free joints (rad/s, rad/s^2)."""
    pm, mm, jac = result.planar, result.mass_matrix, result.com_jacobian
    n, dof = qdot.shape
    jv = inv.link_com_jacobians(pm)
    columns = np.zeros((n, dof, len(actuated) + 3))
    columns[:, actuated, np.arange(len(actuated))] = 1.0  # a unit torque on each actuated joint
    columns[:, :, -3] = -inv.gravity_forces(pm, jv)
    columns[:, :, -2] = -inv.velocity_forces(pm, qdot, jv)
    if floor_moment is not None:
        columns[:, 0, -1] = floor_moment
    induced = jac @ solve_spd(mm, columns)  # (N, 2, J + 3)
    return Contributions(
        muscles=result.task_potentials * forces[:, None, :],
        reserves=induced[..., :-3] * reserves[:, None, :],
        gravity=induced[..., -3],
        velocity=induced[..., -2] + inv.com_velocity_acceleration(pm, qdot),
        floor=induced[..., -1],
        com_acceleration=inv.com_acceleration(pm, qdot, qddot),
        sides=float(sides),
    )


def group_sums(values: np.ndarray, muscles: list[str]) -> dict[str, np.ndarray]:
    """{group: (..., ) sum over its members} of `values` (..., M) (analyses.groups; NaN members left out)."""
    index = {m: i for i, m in enumerate(muscles)}
    return {g: np.nansum(values[..., [index[m] for m in members]], axis=-1) for g, members in groups_for(muscles).items()}
