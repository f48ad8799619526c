"""Capacity (beyond the paper): maximum contributions, strength, the acceleration polygon, and the
rigid-tendon fibre with the Thelen 2003 and Millard 2012 active force-length curves against OpenSim 4.6."""

import itertools

import numpy as np
import pytest

import explorer
from explorer.analyses import capacity
from explorer.errors import InputError
from explorer.osim.loading import ASSETS
from explorer.osim.model import ActiveForceLength
from tests.support import opensim_or_skip, random_postures

LAI_OSIM = ASSETS / "osim" / "LaiUhlrich2022.osim"
CURVES = [ActiveForceLength(), ActiveForceLength(0.25, 0.77, 1.9, 0.75, 0.0), ActiveForceLength(0.5, 0.8, 1.6, 0.5, 0.05)]


@pytest.mark.opensim
@pytest.mark.parametrize("params", CURVES)
def test_millard_curve_equals_opensims(params):
    osim = opensim_or_skip()
    curve = osim.ActiveForceLengthCurve(params.min_norm_active_fiber_length, params.transition_norm_fiber_length,
                                        params.max_norm_active_fiber_length, params.shallow_ascending_slope,
                                        params.minimum_value)
    x = np.concatenate([np.linspace(0.0, 2.3, 4001), [params.min_norm_active_fiber_length, 1.0,
                                                       params.transition_norm_fiber_length,
                                                       params.max_norm_active_fiber_length]])
    ref = np.array([curve.calcValue(float(v)) for v in x])
    assert np.abs(capacity.millard_active_force_length(params, x) - ref).max() < 1e-12


def test_millard_curve_shape():
    p = CURVES[1]
    x = np.linspace(0, 2.5, 2001)
    y = capacity.millard_active_force_length(p, x)
    assert capacity.millard_active_force_length(p, np.array([1.0]))[0] == pytest.approx(1.0, abs=1e-12)
    assert np.all(y[(x < p.min_norm_active_fiber_length) | (x > p.max_norm_active_fiber_length)] == p.minimum_value)
    assert y.max() <= 1 + 1e-12 and np.all(np.diff(y[x <= 1.0]) >= -1e-12) and np.all(np.diff(y[x >= 1.0]) <= 1e-12)
    grid = capacity.millard_active_force_length(p, x[:2000].reshape(20, -1, 1))
    assert grid.shape == (20, 100, 1) and np.array_equal(grid.reshape(-1), y[:2000])


@pytest.mark.opensim
def test_millard_fibre_state_equals_opensims_rigid_tendon_muscles():
    """LaiUhlrich2022's Millard muscles with OpenSim's rigid tendon: from OpenSim's own path length,
    our fibre length, pennation and f_L equal the muscle's."""
    osim = opensim_or_skip()
    model = explorer.read_osim(LAI_OSIM)
    m = osim.Model(str(LAI_OSIM))
    names = [f"{n}_r" for n in ("bflh", "recfem", "vasint", "gasmed", "soleus", "tibant", "glmax2", "iliacus", "addlong")]
    for n in names:
        osim.Millard2012EquilibriumMuscle.safeDownCast(m.getMuscles().get(n)).set_ignore_tendon_compliance(True)
    state = m.initSystem()
    cs = m.getCoordinateSet()
    rng = np.random.default_rng(0)
    for _ in range(6):
        values = {"hip_flexion_r": rng.uniform(-0.3, 2.0), "knee_angle_r": rng.uniform(0, 2.2),
                  "ankle_angle_r": rng.uniform(-0.6, 0.6)}
        for c, v in values.items():
            cs.get(c).setValue(state, v, False)
        cs.get("knee_angle_r_beta").setValue(state, values["knee_angle_r"], False)
        m.realizeDynamics(state)
        for n in names:
            mus = osim.Millard2012EquilibriumMuscle.safeDownCast(m.getMuscles().get(n))
            ours = capacity.fibre_state(model, [n], np.array([[mus.getLength(state)]]))
            assert ours.length[0, 0] == pytest.approx(mus.getFiberLength(state), abs=1e-12)
            assert ours.pennation[0, 0] == pytest.approx(mus.getPennationAngle(state), abs=1e-12)
            assert ours.active_force_length[0, 0] == pytest.approx(mus.getActiveForceLengthMultiplier(state), abs=1e-12)


def test_capacity_on_laiuhlrich():
    """Capacity works on LaiUhlrich2022's Millard muscles: along the potentials, scaled by group."""
    from tests.support import random_postures

    model = explorer.load_model("LaiUhlrich2022")
    res = explorer.evaluate(model, random_postures(6, seed=9))
    fs = capacity.fibre_state(model, res.muscles, res.lengths)
    assert np.all((fs.active_force_length >= 0) & (fs.active_force_length <= 1 + 1e-12))
    c = capacity.maximum_contributions(model, res)
    weak = capacity.maximum_contributions(model, res, {"quadriceps": 0.6})
    quad = [res.muscles.index(m) for m in ("recfem_r", "vasint_r", "vaslat_r", "vasmed_r")]
    other = [j for j in range(len(res.muscles)) if j not in quad]
    assert np.allclose(weak[..., quad], 0.6 * c[..., quad]) and np.array_equal(weak[..., other], c[..., other])
    nonzero = fs.active_force_length > 0
    assert np.all(np.sign(c[:, 1])[nonzero] == np.sign(res.support)[nonzero])


@pytest.mark.opensim
def test_fibre_state_and_force_length_against_opensim(gait2354):
    osim = opensim_or_skip()
    from tests.support import bundled_osim

    m = osim.Model(str(bundled_osim("gait2354")))
    state = m.initSystem()
    res = explorer.evaluate(gait2354, random_postures(5, seed=3))
    for i in range(len(res.postures)):
        for c, v in zip(res.coordinate_names, res.coordinates[i]):
            m.getCoordinateSet().get(c).setValue(state, float(v), False)
        m.equilibrateMuscles(state)  # OpenSim's elastic-tendon fibre: used to check f_L and alpha of it
        m.realizeDynamics(state)
        for j, name in enumerate(res.muscles):
            mus = osim.Thelen2003Muscle.safeDownCast(m.getMuscles().get(name))
            lf = mus.getFiberLength(state)
            # Our curve and pennation at OpenSim's fibre length.
            model_m = gait2354.muscle(name)
            width = model_m.optimal_fiber_length * np.sin(model_m.pennation_angle)
            assert np.arcsin(width / lf) == pytest.approx(mus.getPennationAngle(state), abs=1e-12)
            f_l = np.exp(-((lf / model_m.optimal_fiber_length - 1) ** 2) / model_m.k_shape_active)
            assert f_l == pytest.approx(mus.getActiveForceLengthMultiplier(state), abs=1e-12)
            # The rigid-tendon fibre length is OpenSim's pennation model's.
            rigid = mus.getPennationModel().calcFiberLength(res.lengths[i, j], model_m.tendon_slack_length)
            ours = capacity.fibre_state(gait2354, [name], res.lengths[i:i + 1, j:j + 1])
            assert ours.length[0, 0] == pytest.approx(max(rigid, mus.getMinimumFiberLength()), abs=1e-12)


def test_maximum_contributions_and_strength(gait2354):
    res = explorer.evaluate(gait2354, random_postures(20, seed=8))
    c = capacity.maximum_contributions(gait2354, res)
    weak = capacity.maximum_contributions(gait2354, res, {"quadriceps": 0.6})
    quad = [res.muscles.index(m) for m in ("rect_fem_r", "vas_int_r")]
    other = [j for j in range(len(res.muscles)) if j not in quad]
    assert np.allclose(weak[..., quad], 0.6 * c[..., quad]) and np.array_equal(weak[..., other], c[..., other])
    fs = capacity.fibre_state(gait2354, res.muscles, res.lengths)
    assert np.all((fs.active_force_length > 0) & (fs.active_force_length <= 1))
    # A muscle's maximum contribution points along its potential.
    assert np.all(np.sign(c[:, 1]) == np.sign(res.support))
    with pytest.raises(InputError, match="neither a muscle"):
        capacity.maximum_contributions(gait2354, res, {"nonsense": 0.5})


def test_zonotope_is_the_hull_of_all_activation_corners():
    rng = np.random.default_rng(0)
    g = rng.normal(size=(7, 2))
    v = capacity.zonotope(g)
    corners = np.array([np.array(a) @ g for a in itertools.product((0, 1), repeat=len(g))])
    # Every corner lies inside the polygon (counter-clockwise: all cross products >= 0) ...
    edges = np.roll(v, -1, axis=0) - v
    for p in corners:
        cross = edges[:, 0] * (p - v)[:, 1] - edges[:, 1] * (p - v)[:, 0]
        assert np.all(cross >= -1e-9)
    # ... and every vertex is a corner.
    for p in v:
        assert np.min(np.linalg.norm(corners - p, axis=1)) < 1e-9
    assert len(v) == 2 * len(g)


def test_an_unpennated_fibre_gone_slack_has_no_pennation_not_nan(gait2354):
    """extobl_r (pennation 0) is shorter than its tendon slack length at θ = (-40, 75, -150) with
    25° of posterior tilt: its fibre length is 0 and its pennation 0, not 0/0, so every
    capacity stays a number."""
    res = explorer.evaluate(gait2354, [[-40.0, 75.0, -150.0, -25.0]])
    j = res.muscles.index("extobl_r")
    fs = capacity.fibre_state(gait2354, res.muscles, res.lengths)
    assert res.lengths[0, j] < gait2354.muscle("extobl_r").tendon_slack_length
    assert fs.pennation[0, j] == 0.0 and np.isfinite(fs.pennation).all()
    assert np.isfinite(capacity.maximum_contributions(gait2354, res)).all()
