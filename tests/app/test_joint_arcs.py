"""Joint-acceleration arcs: at the right joint, turning the way theta'' turns, sized relative to the largest."""

import numpy as np

import explorer
from explorer.app import joint_arcs
from explorer.dynamics.posture import INITIAL_POSTURE


def _turn(seg, centre):
    """Signed angle swept by the arc's polyline about centre (counter-clockwise positive)."""
    a = np.unwrap(np.arctan2(seg[:joint_arcs.SEGMENTS + 1, 1] - centre[1], seg[:joint_arcs.SEGMENTS + 1, 0] - centre[0]))
    return a[-1] - a[0]


def test_soleus_arcs(gait2354):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    segs, visible, labels = joint_arcs.arcs(res, "soleus_r", z=0.2)
    assert segs.shape == (3, joint_arcs.SEGMENTS + 2, 2, 3) and visible.all()
    assert np.allclose(segs[..., 2], 0.2)
    m = res.muscles.index("soleus_r")
    th = res.joint_potentials[0, :, m]
    sweeps = []
    for k, j in enumerate((1, 2, 3)):  # A, K, H
        centre = res.planar.joints[0, j]
        pts = np.concatenate([segs[k, :joint_arcs.SEGMENTS, 0], segs[k, joint_arcs.SEGMENTS - 1:joint_arcs.SEGMENTS, 1]])
        r = np.linalg.norm(pts[:, :2] - centre, axis=1)
        assert np.allclose(r, joint_arcs.RADIUS, atol=1e-6)
        sweep = _turn(pts, centre)
        assert np.sign(sweep) == np.sign(th[j])  # knee extension: theta2'' < 0, clockwise
        sweeps.append(abs(sweep))
    assert sweeps[0] == max(sweeps) and abs(sweeps[0] - joint_arcs.MAX_SWEEP) < 1e-5  # the ankle's is largest
    assert sweeps[1] > sweeps[2] >= joint_arcs.MIN_SWEEP - 1e-5
    assert labels[1][0] == "knee +0.338 (extension)" and labels[0][0].startswith("ankle \u22122.96")


def test_trunk_muscle_draws_nothing(gait2354):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    segs, visible, labels = joint_arcs.arcs(res, "ercspn_r")
    assert not visible.any() and not segs.any()
    assert [t for t, _ in labels] == ["ankle +0 (none)", "knee +0 (none)", "hip +0 (none)"]
