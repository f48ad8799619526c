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
@pytest.mark.parametrize("activation", [1.0, 0.5, 0.05, 0.004])
def test_thelen_force_velocity_equals_opensims_at_a_given_velocity(gait2354, activation):
    """Thelen2003Muscle::calcActiveFiberForceAlongTendon(a, l, v) = F_max a f_L f_V cos(alpha),
    f_V by OpenSim's Newton inverse (calcfvInv, to 1e-6 in velocity), clamped at 0; from v~ = -1.5
    (past vmax) to 3 (past the linear extrapolation's start). OpenSim's f_V depends on activation
    (vmax scaled by 0.25 + 0.75 a; a clamped to minimum_activation 0.01, as 0.004 is)."""
    osim = opensim_or_skip()
    m = osim.Model(str(bundled_osim("gait2354")))
    m.initSystem()
    v = np.linspace(-1.5, 3.0, 181)
    a = max(activation, 0.01)
    worst = 0.0
    for name in THELEN_MUSCLES:
        mus = osim.Thelen2003Muscle.safeDownCast(m.getMuscles().get(name))
        assert mus.getMinimumActivation() == 0.01
        ours_m = gait2354.muscle(name)
        l_opt, v_max = mus.getOptimalFiberLength(), mus.getMaxContractionVelocity() * mus.getOptimalFiberLength()
        for ln in (0.7, 1.0, 1.25):
            fibre = ln * l_opt
            alpha = mus.getPennationModel().calcPennationAngle(fibre)
            f_l = np.exp(-((ln - 1) ** 2) / ours_m.k_shape_active)
            ref = np.array([mus.calcActiveFiberForceAlongTendon(activation, fibre, float(x) * v_max) for x in v])
            ref /= mus.getMaxIsometricForce() * a * f_l * np.cos(alpha)
            ours = mc.force_velocity(gait2354, [name], v[:, None], activation)[:, 0]
            stopped = v <= -(0.25 + 0.75 * a)
            assert np.all(ours[stopped] == 0) and np.all(np.abs(ref[stopped]) < 1e-12) and np.all(ref[~stopped] > 0)
            worst = max(worst, np.max(np.abs(ours - ref)[~stopped] / ref[~stopped]))
    assert worst < 1e-9


def test_force_velocity_and_activation(gait2354):
    """Thelen's f_V at activation a is its f_V at a = 1 at v~ / (0.25 + 0.75 a), per element;
    Millard's does not depend on activation."""
    v = np.linspace(-1.2, 2.0, 33)[:, None].repeat(2, axis=1)
    a = np.linspace(0.0, 1.0, 33)[:, None] * np.array([1.0, 0.5])
    got = mc.force_velocity(gait2354, ["soleus_r", "rect_fem_r"], v, a)
    want = mc.force_velocity(gait2354, ["soleus_r", "rect_fem_r"], v / (0.25 + 0.75 * np.maximum(a, 0.01)))
    assert np.array_equal(got, want) and not np.allclose(got, mc.force_velocity(gait2354, ["soleus_r", "rect_fem_r"], v))
    lai = explorer.load_model("LaiUhlrich2022")
    assert np.array_equal(mc.force_velocity(lai, ["soleus_r"], v[:, :1], 0.2), mc.force_velocity(lai, ["soleus_r"], v[:, :1]))

FV_CURVES = [mc.ForceVelocity(), mc.ForceVelocity(0.1, 0.3, 4.0, 0.05, 0.2, 1.6, 0.3, 0.5),
             mc.ForceVelocity(0.0, 0.15, 8.0, 0.0, 0.1, 1.8, 1.0, 0.0)]
FPE_CURVES = [mc.FiberForceLength(), mc.FiberForceLength(-0.1, 0.5), mc.FiberForceLength(0.05, 0.6, 0.3, 4.0, 0.4)]


def _osim_fv(osim, p):
    return osim.ForceVelocityCurve(p.concentric_slope_at_vmax, p.concentric_slope_near_vmax, p.isometric_slope,
                                   p.eccentric_slope_at_vmax, p.eccentric_slope_near_vmax,
                                   p.max_eccentric_velocity_force_multiplier, p.concentric_curviness,
                                   p.eccentric_curviness)


def _osim_fpe(osim, p):
    c = osim.FiberForceLengthCurve()
    c.setCurveStrains(p.strain_at_zero_force, p.strain_at_one_norm_force)
    if p.curviness is not None:
        c.setOptionalProperties(p.stiffness_at_low_force, p.stiffness_at_one_norm_force, p.curviness)
    return c


def _relative(ours, ref):
    pos = np.abs(ref) > 0
    assert np.all(ours[~pos] == 0)
    return np.max(np.abs(ours - ref)[pos] / np.abs(ref[pos]))


@pytest.mark.opensim
@pytest.mark.parametrize("params", FV_CURVES)
def test_millard_force_velocity_curve_equals_opensims(params):
    """OpenSim's ForceVelocityCurve of these parameters, from v~ = -1.6 to 1.6 (its linear ends past +-1)."""
    osim = opensim_or_skip()
    curve = _osim_fv(osim, params)
    v = np.concatenate([np.linspace(-1.6, 1.6, 6401), [-1.0, -0.9, 0.0, 0.9, 1.0]])
    ref = np.array([curve.calcValue(float(x)) for x in v])
    ours = mc.millard_force_velocity(params, v)
    assert np.abs(ours - ref).max() < 1e-12 and _relative(ours, ref) < 1e-9


@pytest.mark.opensim
@pytest.mark.parametrize("params", FPE_CURVES)
def test_millard_passive_force_length_curve_equals_opensims(params):
    """OpenSim's FiberForceLengthCurve of these strains, with its stiffnesses and curviness given or,
    absent, as OpenSim fills them in (2 / (e1 - e0), 0.2, 0.75)."""
    osim = opensim_or_skip()
    curve = _osim_fpe(osim, params)
    assert (curve.getStiffnessAtLowForceInUse(), curve.getStiffnessAtOneNormForceInUse(),
            curve.getCurvinessInUse()) == pytest.approx(params.in_use(), rel=1e-15)
    x = np.concatenate([np.linspace(0.3, 2.2, 6401), [1.0 + params.strain_at_zero_force,
                                                     1.0 + params.strain_at_one_norm_force]])
    ref = np.array([curve.calcValue(float(a)) for a in x])
    ours = mc.millard_passive_force_length(params, x)
    assert np.abs(ours - ref).max() < 1e-12 and _relative(ours, ref) < 1e-9


def test_millard_curve_shapes():
    v = np.linspace(-1.5, 1.5, 30001)
    for p in FV_CURVES:
        fv = mc.millard_force_velocity(p, v)
        assert mc.millard_force_velocity(p, np.array([0.0]))[0] == pytest.approx(1.0, abs=1e-14)
        assert mc.millard_force_velocity(p, np.array([-1.0, 1.0])) == pytest.approx(
            [0.0, p.max_eccentric_velocity_force_multiplier], abs=1e-14)
        assert np.all(np.diff(fv[(v >= -1) & (v <= 1)]) > 0) and np.all(np.diff(fv) >= -1e-15)
    x = np.linspace(0.5, 2.0, 15001)
    for p in FPE_CURVES:
        f = mc.millard_passive_force_length(p, x)
        e0, e1 = p.strain_at_zero_force, p.strain_at_one_norm_force
        assert np.all(f[x <= 1 + e0] == 0) and np.all(np.diff(f[x > 1 + e0]) > 0)
        assert mc.millard_passive_force_length(p, np.array([1 + e1]))[0] == pytest.approx(1.0, abs=1e-14)
    with pytest.raises(InputError, match="all three or none"):
        mc.FiberForceLength(0.0, 0.7, 0.2, None, None).in_use()


MILLARD_MUSCLES = [f"{n}_r" for n in ("bflh", "recfem", "vasint", "gasmed", "soleus", "tibant", "glmax2", "iliacus", "addlong")]


@pytest.mark.opensim
def test_millard_curves_equal_opensims_rigid_tendon_muscles(tmp_path):
    """LaiUhlrich2022's Millard muscles with OpenSim's rigid tendon, soleus given a force-velocity
    curve of its own (slopes at vmax 0.1 and 0.05, which OpenSim's rigid-tendon muscle sets to 0),
    rectus femoris a passive curve with all its optional parameters and a vmax of 6: OpenSim prints
    the model, both read it. At random postures and joint speeds OpenSim's muscle's normalised fibre
    velocity and length give our f_V and f_PE equal to its multipliers, and along a grid our curves
    equal the curves the muscle holds."""
    osim = opensim_or_skip()
    m = osim.Model(str(bundled_osim("LaiUhlrich2022")))
    muscles = m.getMuscles()

    def millard(name):
        return osim.Millard2012EquilibriumMuscle.safeDownCast(muscles.get(name))

    for n in MILLARD_MUSCLES:
        millard(n).set_ignore_tendon_compliance(True)
    millard("soleus_r").setForceVelocityCurve(_osim_fv(osim, FV_CURVES[1]))
    millard("recfem_r").setFiberForceLengthCurve(_osim_fpe(osim, FPE_CURVES[2]))
    millard("recfem_r").setMaxContractionVelocity(6.0)
    path = tmp_path / "lai_rigid.osim"
    m.printToXML(str(path))
    model = explorer.read_osim(path)
    assert model.muscle("recfem_r").parameter("max_contraction_velocity") == 6.0
    assert model.muscle("soleus_r").parameter("ForceVelocityCurve.concentric_slope_at_vmax") == 0.1

    m = osim.Model(str(path))
    state = m.initSystem()
    muscles = m.getMuscles()
    assert millard("soleus_r").getForceVelocityCurve().getConcentricSlopeAtVmax() == 0.0  # OpenSim's quirk
    cs = m.getCoordinateSet()
    rng = np.random.default_rng(4)
    v, fv, ln, fpe, speed, norm_speed = (np.empty((0, len(MILLARD_MUSCLES))) for _ in range(6))
    for _ in range(40):
        values = {"hip_flexion_r": rng.uniform(-0.3, 2.0), "knee_angle_r": rng.uniform(0, 2.2),
                  "ankle_angle_r": rng.uniform(-0.6, 0.6)}
        speeds = {c: rng.uniform(-25, 25) for c in values}
        for c in values:
            cs.get(c).setValue(state, values[c], False)
            cs.get(c).setSpeedValue(state, speeds[c])
        cs.get("knee_angle_r_beta").setValue(state, values["knee_angle_r"], False)
        cs.get("knee_angle_r_beta").setSpeedValue(state, speeds["knee_angle_r"])
        m.realizeVelocity(state)
        row = [[f(millard(n)) for n in MILLARD_MUSCLES] for f in (
            lambda x: x.getNormalizedFiberVelocity(state), lambda x: x.getForceVelocityMultiplier(state),
            lambda x: x.getNormalizedFiberLength(state), lambda x: x.getPassiveForceMultiplier(state),
            lambda x: x.getFiberVelocity(state), lambda x: x.getNormalizedFiberVelocity(state))]
        v, fv, ln, fpe, speed, norm_speed = (np.vstack([a, r]) for a, r in zip((v, fv, ln, fpe, speed, norm_speed), row))
    assert np.abs(v).max() > 1.2 and np.sum(np.abs(v) < 1) > 100 and np.sum(fpe > 0) > 30
    assert np.abs(mc.normalized_fibre_velocity(model, MILLARD_MUSCLES, speed) - norm_speed).max() < 1e-14
    ours_fv = mc.force_velocity(model, MILLARD_MUSCLES, v)
    ours_fpe = mc.passive_force_length(model, MILLARD_MUSCLES, ln)
    assert np.abs(ours_fv - fv).max() < 1e-12 and _relative(ours_fv, fv) < 1e-9
    assert np.abs(ours_fpe - fpe).max() < 1e-12 and _relative(ours_fpe, fpe) < 1e-9

    grid_v, grid_l = np.linspace(-1.6, 1.6, 641), np.linspace(0.3, 2.2, 381)
    for j, n in enumerate(MILLARD_MUSCLES):
        ref_fv = np.array([millard(n).getForceVelocityCurve().calcValue(float(x)) for x in grid_v])
        ref_fpe = np.array([millard(n).getFiberForceLengthCurve().calcValue(float(x)) for x in grid_l])
        ours_fv = mc.force_velocity(model, [n], grid_v[:, None])[:, 0]
        ours_fpe = mc.passive_force_length(model, [n], grid_l[:, None])[:, 0]
        assert np.abs(ours_fv - ref_fv).max() < 1e-12 and _relative(ours_fv, ref_fv) < 1e-9
        assert np.abs(ours_fpe - ref_fpe).max() < 1e-12 and _relative(ours_fpe, ref_fpe) < 1e-9


def test_fiber_damping_is_opensims_default_and_cut(gait2354):
    model = explorer.load_model("LaiUhlrich2022")
    m = model.muscle("soleus_r")
    assert mc.fiber_damping(m) == 0.01  # the file's
    assert mc.fiber_damping(replace(m, parameters=tuple(p for p in m.parameters if p[0] != "fiber_damping"))) == 0.1
    assert mc.fiber_damping(replace(m, parameters=(("fiber_damping", 0.0005),))) == 0.0
    assert mc.fiber_damping(gait2354.muscle("soleus_r")) == 0.0  # Thelen's: none


@pytest.mark.opensim
def test_fiber_damping_and_active_force_length_minimum_are_what_opensims_muscle_uses(tmp_path):
    """A Millard model whose curves keep the ActiveForceLengthCurve's default minimum value 0.1, one muscle without
    fiber_damping (OpenSim's default 0.1) and one with 0.0005 (OpenSim's undamped model): with a rigid tendon,
    OpenSim's muscle holds the curve with minimum 0 and those dampings, and so do ours."""
    import re

    osim = opensim_or_skip()
    from explorer.analyses import capacity

    text = bundled_osim("LaiUhlrich2022").read_text()
    text = text.replace("<minimum_value>0</minimum_value>", "<minimum_value>0.1</minimum_value>")
    blocks = {n: re.search(rf'<Millard2012EquilibriumMuscle name="{n}">.*?</Millard2012EquilibriumMuscle>', text, re.S)
              for n in ("soleus_r", "recfem_r")}
    for n, edit in (("soleus_r", lambda b: re.sub(r"\s*<fiber_damping>[^<]*</fiber_damping>", "", b)),
                    ("recfem_r", lambda b: re.sub(r"<fiber_damping>[^<]*<", "<fiber_damping>0.0005<", b))):
        text = text.replace(blocks[n].group(0), edit(blocks[n].group(0)))
    path = tmp_path / "lai_defaults.osim"
    path.write_text(text)
    model = explorer.read_osim(path)
    assert model.muscle("soleus_r").active_force_length.minimum_value == 0.1  # as the file says
    m = osim.Model(str(path))
    for n in MILLARD_MUSCLES:
        osim.Millard2012EquilibriumMuscle.safeDownCast(m.getMuscles().get(n)).set_ignore_tendon_compliance(True)
    m.initSystem()
    x = np.concatenate([np.linspace(0.0, 2.3, 461), [0.1, 0.25, 1.9, 2.2]])
    for n in MILLARD_MUSCLES:
        mus = osim.Millard2012EquilibriumMuscle.safeDownCast(m.getMuscles().get(n))
        ref = np.array([mus.getActiveForceLengthCurve().calcValue(float(v)) for v in x])
        ours = capacity.millard_active_force_length(capacity.active_force_length_curve(model.muscle(n)), x)
        assert np.abs(ours - ref).max() < 1e-12, n
        assert mc.fiber_damping(model.muscle(n)) == mus.getFiberDamping(), n
    assert mc.fiber_damping(model.muscle("soleus_r")) == 0.1 and mc.fiber_damping(model.muscle("recfem_r")) == 0.0
    # the fibre state of a path too long for the active range: its f_L is the curve's minimum, 0 (0.1 before)
    fs = capacity.fibre_state(model, ["soleus_r"], np.array([[1.0]]))
    assert fs.normalized[0, 0] > 2.0 and fs.active_force_length[0, 0] == 0.0
