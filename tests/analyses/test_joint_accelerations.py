"""Joint accelerations: M^-1 R at the ankle, knee and hip (the dynamic-coupling lesson)."""

import numpy as np
import pytest

import explorer
from explorer.analyses import joint_accelerations as ja
from explorer.dynamics.posture import INITIAL_POSTURE
from tests.support import random_postures

OPTIONS = [dict(), dict(welded_foot=True), dict(bilateral=True), dict(pivot="C"), dict(pivot="T")]


@pytest.mark.parametrize("opts", OPTIONS, ids=lambda o: ",".join(o) or "default")
def test_table_matches_joint_potentials(gait2354, opts):
    """Every muscle, 20 postures: ankle'' = -theta1'', knee'' = -theta2'', hip'' = -theta3'' of
    Result.joint_potentials (Eqs. 17-20 with the lumbar angle held)."""
    res = explorer.evaluate(gait2354, random_postures(20, seed=3), **opts)
    jp = res.joint_potentials
    off = 1 if opts.get("welded_foot") else 0  # the welded foot has no theta0 row
    acc = ja.joint_accelerations(jp)
    assert acc.shape == (20, 3, len(res.muscles))
    np.testing.assert_array_equal(acc[:, 0], -jp[:, 1 - off])
    np.testing.assert_array_equal(acc[:, 1], -jp[:, 2 - off])
    np.testing.assert_array_equal(acc[:, 2], -jp[:, 3 - off])
    for j, joint in enumerate(ja.JOINTS):
        np.testing.assert_array_equal(ja.induced_acceleration(res, joint), acc[:, j])
    for i in (0, 7):
        for m, name in enumerate(res.muscles):
            t = ja.table(res, name, i)
            assert [r.joint for r in t.rows] == list(ja.JOINTS)
            np.testing.assert_array_equal([r.value for r in t.rows], acc[i, :, m])


def test_mapping_is_eqs_17_to_20_with_a_rigid_hat(gait2354):
    """Turn the thetas by a small delta and the pelvis with the HAT (tilt + sum of delta): the OpenSim
    coordinates of Eqs. 17-20 change by ANATOMICAL_FROM_THETA @ delta, the lumbar angle not at all, and in
    the MSK model the pelvis and torso turn together by sum(delta) (checked on the body transforms)."""
    rng = np.random.default_rng(1)
    p = np.array(random_postures(1, seed=5)[0])
    for _ in range(5):
        d = rng.normal(size=4)
        eps = 1e-3
        q = p.copy()
        q[:4] += eps * d
        q[4] += eps * d.sum()
        a0, a1 = explorer.opensim_angles(p[None])[0], explorer.opensim_angles(q[None])[0]
        np.testing.assert_allclose((a1 - a0)[[0, 1, 2, 4]] / eps, ja.ANATOMICAL_FROM_THETA @ d, atol=1e-9)
        assert abs(a1[3] - a0[3]) < 1e-12  # lumbar held
        res = explorer.evaluate(gait2354, [p, q])
        for body in ("pelvis", "torso"):
            b = res.bodies.index(body)
            rot = [np.degrees(np.arctan2(t[1, 0], t[0, 0])) for t in res.body_transforms[:, b]]
            assert rot[1] - rot[0] == pytest.approx(eps * d.sum(), abs=1e-9)


@pytest.mark.parametrize("opts", [dict(), dict(welded_foot=True)], ids=["pivot B", "welded foot"])
def test_soleus_extends_the_knee(gait2354, opts):
    """The classic lesson: the soleus does not cross the knee, yet accelerates it into extension (the
    shank turns backward about the ankle faster than the heavy thigh and HAT above it)."""
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE], **opts)
    t = ja.table(res, "soleus_r")
    ankle, knee, hip = t.rows
    assert not knee.crosses and ankle.crosses and not hip.crosses
    assert res.moment_arms[0, res.muscles.index("soleus_r"), 1] == 0.0
    assert knee.value > 1e-3 and knee.direction == "extension"
    assert ankle.value < 0 and ankle.direction == "plantarflexion"
    # why: the shank tilts back (counter-clockwise) more than the thigh does
    assert t.links["shank"] > 0 and t.links["shank"] - t.links["thigh"] == pytest.approx(knee.value)


def test_gastrocnemius_a_knee_flexor_extends_the_knee(gait2354):
    """Gastrocnemius flexes the knee by its moment arm, but at the initial posture its ankle action wins."""
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    m = res.muscles.index("med_gas_r")
    assert res.moment_arms[0, m, 1] < 0  # a knee flexor
    assert ja.table(res, "med_gas_r").rows[1].direction == "extension"


def test_bad_joint(gait2354):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    with pytest.raises(ValueError, match="joint 'elbow'"):
        ja.induced_acceleration(res, "elbow")
