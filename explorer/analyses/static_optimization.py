"""Static optimization on the 4-link chain: muscle forces that reproduce the joint torques, frame by frame.

Each muscle's tension is F_i = a_i F_act,i + F_pas,i with F_act = F_max f_L(l~) f_V(v~) cos(alpha) (what full
activation adds, rigid tendon) and F_pas = F_max f_PE(l~) cos(alpha) (the passive fibre force). At each frame

    minimise   sum_i a_i^p + sum_j |u_j|^p
    subject to sides * sum_i R_ji (a_i F_act,i + F_pas,i) + reserve_scale * u_j = tau_j   (each actuated joint j)
               0 <= a_i <= 1,

with R the generalised force per newton of tension (potentials.generalized_forces) and one reserve actuator
per joint, reserve_j = reserve_scale * u_j (N m), penalised like a muscle of that strength and reported, never
hidden. `sides` = 2 when both legs carry the torques together (the bilateral posture): each leg's muscle i
then carries F_i. p = 2 (the default) is a strictly convex QP, solved by a well-kept solver through
qpsolvers (DAQP by default: a dual active-set method, exact on small dense problems); other p >= 1 by
SciPy's SLSQP, warm-started from the previous frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import InputError

DEFAULT_SOLVER = "daqp"
# Tighter than DAQP's default primal tolerance (1e-6), so that no activation leaves [0, 1] by more than 1e-9.
SOLVER_OPTIONS = {"daqp": {"primal_tol": 1e-10}}
RESERVE_SCALE_NM = 1.0  # N m per unit of reserve "activation": a strongly penalised actuator
# Reserves are bounded only to keep the problem bounded for solvers that ask for it.
_RESERVE_BOUND = 1e7


@dataclass(frozen=True)
class StaticOptimization:
    """Per-frame solution; frames not solved (not computed, or the solver failed) hold NaN."""

    activations: np.ndarray  # (N, M) in [0, 1]
    forces: np.ndarray  # (N, M) N, tension of each muscle (active + passive)
    reserves: np.ndarray  # (N, J) N m, each actuated joint's reserve torque
    torque_error: np.ndarray  # (N, J) N m, sides R F + reserves - tau (solver tolerance)
    solved: np.ndarray  # (N,) bool
    exponent: float
    solver: str


def _problem(arms, f_act, f_pas, torque, sides, reserve_scale):
    """One frame's equality constraint A x = b over x = (a, u), and its size."""
    j, m = arms.shape
    a_eq = np.concatenate([sides * arms * f_act[None], reserve_scale * np.eye(j)], axis=1)
    b_eq = torque - sides * arms @ f_pas
    lb = np.concatenate([np.zeros(m), np.full(j, -_RESERVE_BOUND)])
    ub = np.concatenate([np.ones(m), np.full(j, _RESERVE_BOUND)])
    return a_eq, b_eq, lb, ub


def solve_frame_qp(arms, f_act, f_pas, torque, sides=1.0, reserve_scale=RESERVE_SCALE_NM, solver=DEFAULT_SOLVER):
    """x = (a (M,), u (J,)) minimising |x|^2 for one frame (p = 2), or None where the solver fails."""
    import qpsolvers

    a_eq, b_eq, lb, ub = _problem(arms, f_act, f_pas, torque, sides, reserve_scale)
    n = a_eq.shape[1]
    x = qpsolvers.solve_qp(2.0 * np.eye(n), np.zeros(n), A=a_eq, b=b_eq, lb=lb, ub=ub, solver=solver,
                           **SOLVER_OPTIONS.get(solver, {}))
    return None if x is None or not np.all(np.isfinite(x)) else np.asarray(x, float)


def _solve_frame_power(arms, f_act, f_pas, torque, sides, exponent, reserve_scale, start):
    from scipy.optimize import minimize

    a_eq, b_eq, lb, ub = _problem(arms, f_act, f_pas, torque, sides, reserve_scale)
    scale = np.maximum(np.abs(b_eq).max(), 1.0)  # constraints of order 1 for SLSQP's tolerance

    def cost(x):
        return np.sum(np.abs(x) ** exponent)

    def grad(x):
        return exponent * np.sign(x) * np.abs(x) ** (exponent - 1)

    res = minimize(cost, start, jac=grad, method="SLSQP", bounds=list(zip(lb, ub)),
                   constraints=[{"type": "eq", "fun": lambda x: (a_eq @ x - b_eq) / scale, "jac": lambda x: a_eq / scale}],
                   options={"maxiter": 500, "ftol": 1e-12})
    return res.x if res.success else None


def static_optimization(arms: np.ndarray, active_force: np.ndarray, passive_force: np.ndarray, torques: np.ndarray,
                        frames: np.ndarray | None = None, sides: float = 1.0, exponent: float = 2.0,
                        reserve_scale: float = RESERVE_SCALE_NM, solver: str = DEFAULT_SOLVER) -> StaticOptimization:
    """Static optimization over N frames: `arms` (N, J, M) generalised force per newton of tension on the J
    actuated joints (N m / N), `active_force` (N, M) F_act and `passive_force` (N, M) F_pas (N), `torques`
    (N, J) N m, `frames` (N,) bool: which to solve (all by default). See the module docstring."""
    arms, f_act, f_pas, tau = (np.asarray(v, float) for v in (arms, active_force, passive_force, torques))
    n, j, m = arms.shape
    if f_act.shape != (n, m) or f_pas.shape != (n, m) or tau.shape != (n, j):
        raise InputError(f"static optimization: arms {arms.shape}, active {f_act.shape}, passive {f_pas.shape} and "
                         f"torques {tau.shape} do not fit together")
    if not (np.isfinite(exponent) and exponent >= 1):
        raise InputError(f"static optimization: exponent {exponent:g}: use a number of 1 or more (2 by default)")
    if not (np.isfinite(reserve_scale) and reserve_scale > 0):
        raise InputError(f"static optimization: reserve scale {reserve_scale:g}: use a positive torque (N m)")
    frames = np.ones(n, bool) if frames is None else np.asarray(frames, bool)
    x_all = np.full((n, m + j), np.nan)
    start = np.zeros(m + j)
    for k in np.flatnonzero(frames):
        if not (np.all(np.isfinite(arms[k])) and np.all(np.isfinite(f_act[k])) and np.all(np.isfinite(f_pas[k]))
                and np.all(np.isfinite(tau[k]))):
            continue
        if exponent == 2.0:
            x = solve_frame_qp(arms[k], f_act[k], f_pas[k], tau[k], sides, reserve_scale, solver)
        else:
            x = _solve_frame_power(arms[k], f_act[k], f_pas[k], tau[k], sides, exponent, reserve_scale, start)
        if x is not None:
            x_all[k] = x
            start = x
    a, u = x_all[:, :m], x_all[:, m:]
    forces = a * f_act + f_pas
    reserves = reserve_scale * u
    error = sides * np.einsum("njm,nm->nj", arms, forces) + reserves - tau
    return StaticOptimization(a, forces, reserves, error, np.isfinite(x_all).all(axis=1), float(exponent),
                              solver if exponent == 2.0 else "SLSQP")
