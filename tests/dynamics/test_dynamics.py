"""Independent checks of the planar dynamics: energy, virtual work and Newton-Euler.

None of these uses the Jacobians or the mass matrix code they check.
"""

import numpy as np
import pytest

import explorer
from tests.support import random_postures

OPTIONS = [dict(), dict(welded_foot=True), dict(bilateral=True), dict(pivot="C"), dict(pivot="T")]


def _rotate(p, centre, angle):
    c, s = np.cos(angle), np.sin(angle)
    d = p - centre
    return centre + np.array([c * d[0] - s * d[1], s * d[0] + c * d[1]])


def _chain_positions(pm, i, dtheta):
    """Joint points and link COMs of posture i after turning each free joint j by dtheta[j]
    (radians), distal links carried along: plain rotations, no Jacobian."""
    joints = pm.joints[i].copy()
    coms = pm.link_com[i].copy()
    headings = np.zeros(4)
    for j, d in zip(pm.free_joints, dtheta):
        centre = joints[j].copy()
        for k in range(j, 4):
            coms[k] = _rotate(coms[k], centre, d)
            headings[k] += d
            if k > j:
                joints[k] = _rotate(joints[k], centre, d)
    return coms, headings


@pytest.mark.parametrize("opts", OPTIONS)
def test_kinetic_energy_matches_finite_differenced_link_motion(gait2354, opts):
    post = random_postures(25, seed=1, wide=True)
    post[:, 0] = np.random.default_rng(2).uniform(-20, 20, len(post))  # theta0 != 0 too
    res = explorer.evaluate(gait2354, post, **opts)
    pm = res.planar
    rng = np.random.default_rng(4)
    h = 1e-6
    for i in range(len(post)):
        qdot = rng.normal(size=len(pm.free_joints))
        plus, hp = _chain_positions(pm, i, h * qdot)
        minus, hm = _chain_positions(pm, i, -h * qdot)
        v = (plus - minus) / (2 * h)
        w = (hp - hm) / (2 * h)
        ke = 0.5 * (pm.link_mass * (v ** 2).sum(-1)).sum() + 0.5 * (pm.link_inertia[i] * w ** 2).sum()
        assert 0.5 * qdot @ res.mass_matrix[i] @ qdot == pytest.approx(ke, rel=1e-7)


def _rigid_hat(post, j, h_deg):
    """theta_j moved by h with the HAT rigid: pelvis and trunk turn together (pelvic tilt follows
    theta0+theta1+theta2+theta3, so the lumbar angle of Eq. 20 stays put)."""
    p = post.copy()
    p[:, j] += h_deg
    p[:, 4] += h_deg
    return p


@pytest.mark.parametrize("welded", [False, True])
def test_generalised_forces_are_minus_dl_dtheta_with_rigid_hat(gait2354, welded):
    post = random_postures(20, seed=5, wide=True)
    res = explorer.evaluate(gait2354, post, welded_foot=welded)
    h = 1e-4  # deg
    for row, j in enumerate(range(1, 4) if welded else range(4)):
        lp = explorer.evaluate(gait2354, _rigid_hat(post, j, h)).lengths
        lm = explorer.evaluate(gait2354, _rigid_hat(post, j, -h)).lengths
        fd = -(lp - lm) / (2 * np.radians(h))
        assert np.abs(res.generalized_forces[:, row] - fd).max() < 1e-7
    trunk = [res.muscles.index(m) for m in ("ercspn_r", "intobl_r", "extobl_r")]
    assert np.all(res.generalized_forces[:, :, trunk] == 0) and np.all(res.support[:, trunk] == 0)
    assert list(np.flatnonzero(res.trunk)) == sorted(trunk)


def _newton_euler_com_acceleration(pm, i, torques):
    """COM acceleration from the links' free-body equations with pin constraints, zero velocity
    and no gravity, under joint torque pairs (torques[j]: on link j, its reaction on link j-1)."""
    free = list(pm.free_joints)
    moving = free  # with the welded foot, link 0 stays put
    nl, nj = len(moving), len(free)
    # unknowns: per moving link (ax, ay, alpha), per free joint (fx, fy) exerted by link j-1 (or ground) on link j
    n_unknown = 3 * nl + 2 * nj
    a = np.zeros((n_unknown, n_unknown))
    b = np.zeros(n_unknown)
    lv = {k: 3 * idx for idx, k in enumerate(moving)}
    fv = {j: 3 * nl + 2 * idx for idx, j in enumerate(free)}
    row = 0
    c = pm.link_com[i]
    J = pm.joints[i]
    for k in moving:
        m, inertia = pm.link_mass[k], pm.link_inertia[i, k]
        for axis in range(2):  # m a = f_k - f_(k+1)
            a[row, lv[k] + axis] = m
            a[row, fv[k] + axis] = -1
            if k + 1 < 4:
                a[row, fv[k + 1] + axis] = 1
            row += 1
        # I alpha = r_k x f_k - r_(k+1) x f_(k+1) + tau_k - tau_(k+1)
        a[row, lv[k] + 2] = inertia
        r = J[k] - c[k]
        a[row, fv[k]], a[row, fv[k] + 1] = r[1], -r[0]
        if k + 1 < 4:
            r2 = J[k + 1] - c[k]
            a[row, fv[k + 1]], a[row, fv[k + 1] + 1] = -r2[1], r2[0]
        b[row] = torques[k] - (torques[k + 1] if k + 1 < 4 else 0.0)
        row += 1
    for j in free:  # the joint point accelerates alike on both links (velocities are zero)
        for axis in range(2):
            sign = -1 if axis == 0 else 1
            other = 1 - axis
            a[row, lv[j] + axis] = 1
            a[row, lv[j] + 2] = sign * (J[j] - c[j])[other]
            if j - 1 in lv:
                a[row, lv[j - 1] + axis] = -1
                a[row, lv[j - 1] + 2] = -sign * (J[j] - c[j - 1])[other]
            row += 1
    x = np.linalg.solve(a, b)
    acc = np.zeros((4, 2))
    for k in moving:
        acc[k] = x[lv[k]:lv[k] + 2]
    return (pm.link_mass[:, None] * acc).sum(0) / pm.link_mass.sum()


@pytest.mark.parametrize("opts", OPTIONS)
def test_potentials_match_newton_euler(gait2354, opts):
    post = random_postures(12, seed=9)
    post[:, 0] = np.linspace(-15, 15, len(post))
    res = explorer.evaluate(gait2354, post, **opts)
    pm = res.planar
    for i in range(len(post)):
        for j in range(len(res.muscles)):
            torques = np.zeros(4)
            torques[pm.free_joints] = res.generalized_forces[i, :, j]
            torques[0] = 0.0  # no muscle acts between ground and foot
            acc = _newton_euler_com_acceleration(pm, i, torques)
            assert res.progression[i, j] == pytest.approx(acc[0], abs=1e-12)
            assert res.support[i, j] == pytest.approx(acc[1], abs=1e-12)


def test_mass_matrix_structure(gait2354):
    post = random_postures(30, seed=11)
    free = explorer.evaluate(gait2354, post)
    welded = explorer.evaluate(gait2354, post, welded_foot=True)
    both = explorer.evaluate(gait2354, post, bilateral=True)
    assert free.mass_matrix.shape == (30, 4, 4) and welded.mass_matrix.shape == (30, 3, 3)
    assert np.allclose(free.mass_matrix, free.mass_matrix.transpose(0, 2, 1))
    assert np.all(np.linalg.eigvalsh(free.mass_matrix) > 0)
    # Removing joint 0 removes its row and column, nothing else.
    assert np.allclose(welded.mass_matrix, free.mass_matrix[:, 1:, 1:])
    body_mass = {b: gait2354.bodies[b].mass for b in gait2354.bodies}
    legs = sum(body_mass[b] for b in ("talus_r", "calcn_r", "toes_r", "tibia_r", "femur_r"))
    assert free.planar.link_mass.sum() == pytest.approx(legs + body_mass["pelvis"] + body_mass["torso"])
    assert both.planar.link_mass.sum() == pytest.approx(2 * legs + body_mass["pelvis"] + body_mass["torso"])
    # M's (0, 0) entry is the whole chain's moment of inertia about the pivot.
    pm = free.planar
    about_pivot = (pm.link_inertia + pm.link_mass * (pm.link_com ** 2).sum(-1)).sum(-1)
    assert np.allclose(free.mass_matrix[:, 0, 0], about_pivot)
