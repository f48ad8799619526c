"""The 4-link model built from LaiUhlrich2022's own bodies (explorer/planar.py with sagittal.py):
link masses, joint centres against OpenSim, the mass matrix by energy, and R's signs by virtual
work. gait2354's are in tests/test_dynamics.py."""

import numpy as np
import pytest

import explorer
from explorer.osim.loading import ASSETS
from tests.dynamics.test_dynamics import _chain_positions, _rigid_hat
from tests.support import opensim_or_skip, random_postures


@pytest.fixture(scope="module")
def lai():
    return explorer.load_model("LaiUhlrich2022")


@pytest.fixture(scope="module")
def lai_res(lai):
    return explorer.evaluate(lai, random_postures(12, seed=11))


def test_links_carry_the_models_bodies(lai, lai_res):
    mass = {b: lai.bodies[b].mass for b in lai.bodies}
    arms = sum(mass[f"{b}_{s}"] for b in ("humerus", "ulna", "radius", "hand") for s in "rl")
    expected = [mass["talus_r"] + mass["calcn_r"] + mass["toes_r"], mass["tibia_r"], mass["femur_r"] + mass["patella_r"],
                mass["pelvis"] + mass["torso"] + arms]
    assert np.allclose(lai_res.planar.link_mass, expected) and arms > 6


@pytest.mark.opensim
def test_joint_centres_are_opensims_joint_frames(lai, lai_res):
    """A, K, H sit where OpenSim puts the ankle, walker-knee and hip child frames."""
    osim = opensim_or_skip()
    m = osim.Model(str(ASSETS / "osim" / "LaiUhlrich2022.osim"))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    joints = [m.getJointSet().get(n) for n in ("ankle_r", "walker_knee_r", "hip_r")]
    for i in range(len(lai_res.postures)):
        for c, v in zip(lai_res.coordinate_names, lai_res.coordinates[i]):
            cs.get(c).setValue(state, float(v), False)
        m.realizePosition(state)
        for k, j in enumerate(joints):  # Result.coordinates place the pivot at the origin already
            p = j.getChildFrame().getPositionInGround(state)
            assert np.allclose(lai_res.planar.joints[i, k + 1], [p.get(0), p.get(1)], atol=1e-9)


def test_mass_matrix_is_the_kinetic_energy(lai_res):
    pm = lai_res.planar
    rng = np.random.default_rng(3)
    h = 1e-6
    for i in range(len(lai_res.postures)):
        qdot = rng.normal(size=len(pm.free_joints))
        plus, hp = _chain_positions(pm, i, h * qdot)
        minus, hm = _chain_positions(pm, i, -h * qdot)
        v, w = (plus - minus) / (2 * h), (hp - hm) / (2 * h)
        ke = 0.5 * (pm.link_mass * (v ** 2).sum(-1)).sum() + 0.5 * (pm.link_inertia[i] * w ** 2).sum()
        assert 0.5 * qdot @ lai_res.mass_matrix[i] @ qdot == pytest.approx(ke, rel=1e-7)


def test_generalised_forces_follow_the_models_signs(lai, lai_res):
    """R = -dl/dtheta with the HAT rigid (the corrected ankle's rates included), to the fraction of a
    millimetre by which OpenSim's moment arm over a wrapped path departs from -dl/dq (gluteus
    maximus 0.5 mm); everywhere else to 1e-11 m. A wrong sign would miss by twice a moment arm."""
    post = lai_res.postures
    h = 1e-3  # deg
    for j in range(4):
        lp = explorer.evaluate(lai, _rigid_hat(post, j, h)).lengths
        lm = explorer.evaluate(lai, _rigid_hat(post, j, -h)).lengths
        fd = -(lp - lm) / (2 * np.radians(h))
        r = lai_res.generalized_forces[:, j]
        assert np.abs(r - fd).max() < 1e-3 and np.median(np.abs(r - fd)) < 1e-9  # measured: 0.52 mm, median 3e-12 m
        assert j == 0 or np.abs(r).max() > 0.03  # real moment arms, so the sign test bites
    calf = [lai_res.muscles.index(m) for m in ("soleus_r", "tibpost_r")]  # unwrapped: exact, ankle rates and all
    for j in range(4):
        lp = explorer.evaluate(lai, _rigid_hat(post, j, h)).lengths[:, calf]
        lm = explorer.evaluate(lai, _rigid_hat(post, j, -h)).lengths[:, calf]
        assert np.abs(lai_res.generalized_forces[:, j, calf] + (lp - lm) / (2 * np.radians(h))).max() < 1e-9
    knee_extensors = [lai_res.muscles.index(m) for m in ("vasint_r", "vaslat_r", "vasmed_r")]
    assert np.all(lai_res.generalized_forces[:, 2, knee_extensors] < 0)  # they turn the thigh back: theta2 down
    assert np.all(lai_res.support[:, knee_extensors] > 0)
