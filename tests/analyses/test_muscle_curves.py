"""The force-velocity and passive force-length curves (explorer.analyses.muscle_curves) of Thelen
2003 and Millard 2012 muscles: their shape, and live against OpenSim 4.6's own muscles and curves."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.analyses import muscle_curves as mc
from explorer.errors import InputError
from tests.support import bundled_osim, opensim_or_skip

THELEN_MUSCLES = ["soleus_r", "rect_fem_r", "glut_max1_r", "vas_int_r", "tib_ant_r", "bifemsh_r"]


def _columns(values, m):
    return np.repeat(np.asarray(values, float)[:, None], m, axis=1)


def test_thelen_force_velocity_shape(gait2354):
    """f_V(0) = 1, 0 from v~ = -1 down, increasing above, and continuous where the eccentric branch
    turns linear (f_V = 0.95 Flen there)."""
    v = np.linspace(-1.5, 3.0, 45001)
    fv = mc.force_velocity(gait2354, THELEN_MUSCLES, _columns(v, len(THELEN_MUSCLES)))
    assert fv.shape == (len(v), len(THELEN_MUSCLES))
    at = mc.force_velocity(gait2354, THELEN_MUSCLES, _columns([-2.0, -1.0, 0.0], len(THELEN_MUSCLES)))
    assert np.all(at[:2] == 0.0) and np.allclose(at[2], 1.0, rtol=0, atol=1e-15)
    assert np.all(fv[v <= -1] == 0) and np.all(np.diff(fv[v > -1], axis=0) > 0)
    m = gait2354.muscle("soleus_r")
    af, flen = m.parameter("Af"), m.parameter("Flen")
    assert (af, flen) == (0.3, 1.8)  # gait2354's, not OpenSim's defaults (0.25, 1.4)
    c = (2 + 2 / af) / (flen - 1)
    v0 = (0.95 * flen - 1) / (c * flen * 0.05)
    near = mc.thelen_force_velocity(af, flen, 0.95, np.array([v0 - 1e-9, v0, v0 + 1e-9]))
    assert near[1] == pytest.approx(0.95 * flen, rel=1e-14) and np.ptp(near) < 1e-8
    assert np.all(np.diff(fv, axis=0) <= 0.02)  # no jump anywhere on a grid of 1e-4


def test_thelen_passive_force_length_shape(gait2354):
    """f_PE is 0 up to the optimal length, increases past it, and is 1 at 1 + FmaxMuscleStrain."""
    x = np.linspace(0.3, 1.8, 15001)
    f = mc.passive_force_length(gait2354, THELEN_MUSCLES, _columns(x, len(THELEN_MUSCLES)))
    assert np.all(f[x <= 1] == 0) and np.all(np.diff(f[x > 1], axis=0) > 0)
    for name in THELEN_MUSCLES:
        m = gait2354.muscle(name)
        one = mc.passive_force_length(gait2354, [name], np.array([[1.0 + m.parameter("FmaxMuscleStrain")]]))
        assert one[0, 0] == pytest.approx(1.0, rel=1e-14)
    # gait2354's KshapePassive 4 (OpenSim's default 5): Thelen 2003's exponential, exactly.
    m = gait2354.muscle("soleus_r")
    assert m.parameter("KshapePassive") == 4.0
    ref = np.expm1(4.0 * (1.3 - 1) / 0.6) / np.expm1(4.0)
    assert mc.passive_force_length(gait2354, ["soleus_r"], np.array([[1.3]]))[0, 0] == pytest.approx(ref, rel=1e-14)


def test_a_muscle_of_another_kind_is_refused(gait2354):
    odd = replace(gait2354, muscles=tuple(replace(m, kind="DeGrooteFregly2016Muscle") if m.name == "soleus_r" else m
                                          for m in gait2354.muscles))
    for f in (mc.force_velocity, mc.passive_force_length):
        with pytest.raises(InputError, match="DeGrooteFregly2016Muscle muscles are not supported"):
            f(odd, ["rect_fem_r", "soleus_r"], np.zeros((1, 2)))


@pytest.mark.opensim
def test_thelen_curves_equal_opensims_muscle(gait2354):
    """OpenSim's Thelen2003Muscle itself, activation 1, fibre lengths from a slack to a stretched
    tendon: it computes the fibre velocity from the force (calcdlceN, the inverse of f_V), so at
    its normalised velocity our f_V is its force-velocity multiplier; and at fibre lengths from
    0.5 to 1.8 optimal our f_PE is its passive force multiplier."""
    osim = opensim_or_skip()
    m = osim.Model(str(bundled_osim("gait2354")))
    state = m.initSystem()
    m.realizePosition(state)
    worst_fv = worst_fpe = 0.0
    velocities = []
    for name in THELEN_MUSCLES:
        mus = osim.Thelen2003Muscle.safeDownCast(m.getMuscles().get(name))
        length, slack = mus.getLength(state), mus.getTendonSlackLength()
        mus.setActivation(state, 1.0)
        for strain in np.linspace(-0.01, 0.09, 80):
            fibre = mus.getPennationModel().calcFiberLength(length, slack * (1 + strain))
            if fibre <= 1.01 * mus.getMinimumFiberLength():
                continue
            mus.setFiberLength(state, fibre)
            m.realizeVelocity(state)
            v, fv = mus.getNormalizedFiberVelocity(state), mus.getForceVelocityMultiplier(state)
            ln, fpe = mus.getNormalizedFiberLength(state), mus.getPassiveForceMultiplier(state)
            ours_fv = mc.force_velocity(gait2354, [name], np.array([[v]]))[0, 0]
            ours_fpe = mc.passive_force_length(gait2354, [name], np.array([[ln]]))[0, 0]
            # A slack tendon: OpenSim's fv = -fpe / f_L < 0 at v~ < -1, which calcfvInv clamps to 0.
            worst_fv = max(worst_fv, abs(ours_fv - fv) / fv if fv > 0 else abs(ours_fv))
            worst_fpe = max(worst_fpe, abs(ours_fpe - fpe) / fpe if fpe > 0 else abs(ours_fpe))
            velocities.append(v)
        lengths = np.linspace(0.5, 1.8, 131)
        ref = []
        for ln in lengths:
            mus.setFiberLength(state, ln * mus.getOptimalFiberLength())
            m.realizePosition(state)
            assert mus.getNormalizedFiberLength(state) == pytest.approx(ln, rel=1e-15)
            ref.append(mus.getPassiveForceMultiplier(state))
        ref = np.array(ref)
        ours = mc.passive_force_length(gait2354, [name], lengths[:, None])[:, 0]
        assert np.all(ours[lengths <= 1] == 0) and np.all(ref[lengths <= 1] == 0) and np.all(ref[lengths > 1] > 0)
        worst_fpe = max(worst_fpe, np.max(np.abs(ours - ref)[lengths > 1] / ref[lengths > 1]))
    velocities = np.array(velocities)
    assert len(velocities) > 300 and velocities.min() < -0.9 and velocities.max() > 2.0
    assert np.sum((velocities > -1) & (velocities < 0)) > 50 and np.sum((velocities > 0) & (velocities < 1)) > 50
    assert worst_fv < 1e-12 and worst_fpe < 1e-12


@pytest.mark.opensim
def test_thelen_force_velocity_equals_opensims_at_a_given_velocity(gait2354):
    """Thelen2003Muscle::calcActiveFiberForceAlongTendon(a = 1, l, v) = F_max f_L f_V cos(alpha),
    f_V by OpenSim's Newton inverse (calcfvInv, to 1e-6 in velocity), clamped at 0; from v~ = -1.5
    (past vmax) to 3 (past the linear extrapolation's start)."""
    osim = opensim_or_skip()
    m = osim.Model(str(bundled_osim("gait2354")))
    m.initSystem()
    v = np.linspace(-1.5, 3.0, 181)
    worst = 0.0
    for name in THELEN_MUSCLES:
        mus = osim.Thelen2003Muscle.safeDownCast(m.getMuscles().get(name))
        ours_m = gait2354.muscle(name)
        l_opt, v_max = mus.getOptimalFiberLength(), mus.getMaxContractionVelocity() * mus.getOptimalFiberLength()
        for ln in (0.7, 1.0, 1.25):
            fibre = ln * l_opt
            alpha = mus.getPennationModel().calcPennationAngle(fibre)
            f_l = np.exp(-((ln - 1) ** 2) / ours_m.k_shape_active)
            ref = np.array([mus.calcActiveFiberForceAlongTendon(1.0, fibre, float(x) * v_max) for x in v])
            ref /= mus.getMaxIsometricForce() * f_l * np.cos(alpha)
            ours = mc.force_velocity(gait2354, [name], v[:, None])[:, 0]
            assert np.all(ours[v <= -1] == 0) and np.all(np.abs(ref[v <= -1]) < 1e-12)
            worst = max(worst, np.max(np.abs(ours - ref)[v > -1] / ref[v > -1]))
    assert worst < 1e-9
