"""Inverse dynamics of the 4-link chain (tau = M q'' + c + g) against independent computations: a recursive
Newton-Euler pass, the COM's acceleration by finite differences of its position, and a forward simulation
driven by the computed torques that recovers the motion."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.dynamics import inverse_dynamics as inv
from explorer.dynamics.contact import Contact
from explorer.dynamics.planar import PlanarModel, mass_matrix, whole_body_com
from tests.support import random_postures


def newton_euler(pm: PlanarModel, qdot, qddot):
    """Recursive Newton-Euler over the chain, link by link (no Jacobians, no mass matrix): outward, each link's
    angular and COM acceleration from its joint's; inward, the force and moment each joint passes on."""
    free = pm.free_joints
    n = len(qdot)
    w = np.zeros((n, 4))
    al = np.zeros((n, 4))
    full_d, full_dd = np.zeros((n, 4)), np.zeros((n, 4))
    full_d[:, free], full_dd[:, free] = qdot, qddot
    acc_joint = np.zeros((n, 2))  # joint 0 is fixed to the floor
    a_com = np.zeros((n, 4, 2))
    cross = lambda z, v: np.stack([-z * v[:, 1], z * v[:, 0]], axis=1)  # z x v
    for k in range(4):
        w[:, k] = (w[:, k - 1] if k else 0) + full_d[:, k]
        al[:, k] = (al[:, k - 1] if k else 0) + full_dd[:, k]
        r = pm.link_com[:, k] - pm.joints[:, k]
        a_com[:, k] = acc_joint + cross(al[:, k], r) - w[:, k, None] ** 2 * r
        if k < 3:
            s = pm.joints[:, k + 1] - pm.joints[:, k]
            acc_joint = acc_joint + cross(al[:, k], s) - w[:, k, None] ** 2 * s
    tau = np.zeros((n, 4))
    f_next, n_next = np.zeros((n, 2)), np.zeros(n)
    for k in range(3, -1, -1):
        f = pm.link_mass[k] * (a_com[:, k] - inv.GRAVITY)  # what the link needs, gravity included
        r = pm.link_com[:, k] - pm.joints[:, k]
        moment = pm.link_inertia[:, k] * al[:, k] + r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0] + n_next
        if k < 3:
            s = pm.joints[:, k + 1] - pm.joints[:, k]
            moment += s[:, 0] * f_next[:, 1] - s[:, 1] * f_next[:, 0]
        f_next, n_next = f + f_next, moment
        tau[:, k] = moment
    return tau[:, free]


@pytest.fixture(scope="module", params=["gait2354", "LaiUhlrich2022"])
def chains(request):
    model = explorer.load_model(request.param)
    p = random_postures(40, seed=3)
    return [explorer.evaluate(model, p, welded_foot=w).planar for w in (False, True)]


def test_equals_a_recursive_newton_euler_pass(chains):
    rng = np.random.default_rng(5)
    for pm in chains:
        n, dof = len(pm.joints), len(pm.free_joints)
        qd, qdd = rng.normal(0, 2.0, (n, dof)), rng.normal(0, 20.0, (n, dof))
        ours, ne = inv.inverse_dynamics(pm, qd, qdd), newton_euler(pm, qd, qdd)
        assert np.abs(ours - ne).max() < 1e-9 * max(1.0, np.abs(ne).max())
        # at rest, only gravity: the torques that hold the posture
        assert np.allclose(inv.inverse_dynamics(pm, 0 * qd, 0 * qdd), newton_euler(pm, 0 * qd, 0 * qdd), atol=1e-9)


def test_the_velocity_terms_are_those_of_the_mass_matrix_christoffel_symbols(chains):
    """c_i = sum_jk (dM_ij/dq_k - 1/2 dM_jk/dq_i) q'_j q'_k on a rigid chain, M differentiated numerically."""
    pm = rigid_chain(chains[0], 0)
    q0 = np.array([0.05, -0.3, 1.4, -1.5])
    qd = np.array([[0.4, -1.1, 2.0, 0.7]])
    h = 1e-6
    dm = np.stack([(mass_matrix(placed(pm, q0 + h * e)) - mass_matrix(placed(pm, q0 - h * e)))[0] / (2 * h)
                   for e in np.eye(4)])  # (k, i, j)
    c = np.einsum("kij,j,k->i", dm, qd[0], qd[0]) - 0.5 * np.einsum("ijk,j,k->i", dm, qd[0], qd[0])
    assert np.allclose(inv.velocity_forces(placed(pm, q0), qd)[0], c, rtol=1e-6, atol=1e-8)


def rigid_chain(pm: PlanarModel, frame: int) -> dict:
    """The chain of one frame as link vectors in each link's own frame (a rigid 4-link chain): what
    `placed` needs to put it at any q."""
    return dict(seg=np.diff(pm.joints[frame], axis=0), com=pm.link_com[frame] - pm.joints[frame],
                inertia=pm.link_inertia[frame], template=pm)


def placed(chain: dict, q) -> PlanarModel:
    """The rigid chain at joint angles q (4,) relative to its reference frame (rad): q = 0 is that frame."""
    phi = np.cumsum(q)
    rot = lambda a, v: np.array([np.cos(a) * v[0] - np.sin(a) * v[1], np.sin(a) * v[0] + np.cos(a) * v[1]])
    joints = [np.zeros(2)]
    for k in range(3):
        joints.append(joints[-1] + rot(phi[k], chain["seg"][k]))
    joints = np.array(joints)
    com = np.array([joints[k] + rot(phi[k], chain["com"][k]) for k in range(4)])
    t = chain["template"]
    return replace(t, joints=joints[None], link_com=com[None], link_inertia=chain["inertia"][None],
                   heel=t.heel[:1], toe=t.toe[:1], b_point=t.b_point[:1], shift=t.shift[:1], contact=Contact())


def motion(t):
    """A smooth rise-like motion of the four joints (rad) with its rates and accelerations."""
    amp, freq, phase = np.array([0.02, 0.3, -0.6, 0.5]), np.array([0.7, 0.9, 1.1, 0.8]), np.array([0.1, 0.5, 1.0, 2.0])
    arg = 2 * np.pi * freq * t[:, None] + phase
    return amp * np.sin(arg), amp * 2 * np.pi * freq * np.cos(arg), -amp * (2 * np.pi * freq) ** 2 * np.sin(arg)


def test_com_acceleration_is_the_second_derivative_of_the_com(chains):
    chain = rigid_chain(chains[0], 0)
    t = np.linspace(0.0, 1.0, 11)
    q, qd, qdd = motion(t)
    h = 1e-4
    for k in range(len(t)):
        pm = placed(chain, q[k])
        ours = inv.com_acceleration(pm, qd[k:k + 1], qdd[k:k + 1])[0]
        qm, _, _ = motion(np.array([t[k] - h, t[k] + h]))
        com = [whole_body_com(placed(chain, x))[0] for x in (qm[0], q[k], qm[1])]
        assert np.allclose(ours, (com[0] - 2 * com[1] + com[2]) / h ** 2, atol=1e-5)


def test_a_forward_simulation_driven_by_the_torques_recovers_the_motion(chains):
    """q'' = M^-1 (tau(t) - c - g), with tau(t) the inverse dynamics of the motion, integrated from the motion's
    start, follows the motion it was computed from. Balanced on a point, the chain is an unstable inverted
    pendulum: an open-loop error grows about tenfold every 0.05 s (1e-13 rad at 0.1 s, 1e-2 at 0.7 s), so the
    integration is tight and the horizon 0.4 s."""
    from scipy.integrate import solve_ivp

    chain = rigid_chain(chains[0], 0)

    def torque(t):
        q, qd, qdd = motion(np.array([t]))
        return inv.inverse_dynamics(placed(chain, q[0]), qd, qdd)[0]

    def rhs(t, y):
        pm = placed(chain, y[:4])
        rest = inv.inverse_dynamics(pm, y[None, 4:], np.zeros((1, 4)))[0]  # c + g
        return np.concatenate([y[4:], np.linalg.solve(mass_matrix(pm)[0], torque(t) - rest)])

    t_eval = np.linspace(0.0, 0.4, 9)
    q, qd, qdd = motion(t_eval)
    sol = solve_ivp(rhs, (0.0, 0.4), np.concatenate([q[0], qd[0]]), t_eval=t_eval, method="DOP853", rtol=1e-11, atol=1e-12)
    assert sol.success
    assert np.abs(sol.y[:4].T - q).max() < 1e-7  # rad
    assert np.abs(sol.y[4:].T - qd).max() < 1e-6  # rad/s
    # and the accelerations the chain answers the torques with, at the motion's states, are the motion's
    for k in range(len(t_eval)):
        assert np.allclose(rhs(t_eval[k], np.concatenate([q[k], qd[k]]))[4:], qdd[k], atol=1e-8)


def test_floor_reaction_centre_of_pressure_reproduces_the_moment(chains):
    pm = chains[0]
    rng = np.random.default_rng(2)
    n = len(pm.joints)
    a_com = rng.normal(0, 1.0, (n, 2))
    moment = rng.normal(0, 50.0, n)
    fr = inv.floor_reaction(pm, moment, a_com)
    assert np.allclose(fr.force, pm.link_mass.sum() * (a_com - inv.GRAVITY))
    lever = fr.cop  # pivot at the origin
    assert np.allclose(lever[:, 0] * fr.force[:, 1] - lever[:, 1] * fr.force[:, 0], moment)
    assert np.allclose(fr.cop, pm.heel + fr.cop_along_foot[:, None] * (pm.toe - pm.heel))
    assert np.array_equal(fr.on_foot, (fr.cop_along_foot >= 0) & (fr.cop_along_foot <= 1))
    # standing still with the COM above the pivot: no moment, the pressure under the pivot
    still = inv.floor_reaction(pm, np.zeros(n), np.zeros((n, 2)))
    assert np.allclose(still.cop[:, 0], 0.0, atol=1e-12)
