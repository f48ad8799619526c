"""Kinematics and muscle geometry against OpenSim 4.6: the committed reference files (made by
scripts/make_opensim_reference.py) always, and a live OpenSim run wherever `opensim` imports."""

import numpy as np
import pytest

import explorer
from explorer.dynamics.evaluation import right_side_muscles
from explorer.paths import kinematics, muscles
from tests.support import REFERENCE, bundled_osim, opensim_or_skip, random_postures, worst_against_opensim

TOL = 1e-6  # m: the bar; the measured agreement is ~1e-15


def _ours(model, ref):
    sk = kinematics.skeleton(model)
    cols = [list(ref["coordinate_names"]).index(c) for c in sk.coordinate_names]
    q = ref["coordinate_values"][:, cols]
    wrt = muscles.MOMENT_ARM_COORDINATES
    poses = kinematics.forward_kinematics(sk, q, wrt)
    ps = muscles.path_set(sk, list(ref["muscle_names"]))
    return sk, poses, muscles.muscle_geometry(sk, ps, poses, q, wrt)


@pytest.mark.parametrize("name", ["gait2354", "gait2392"])
def test_against_committed_opensim_reference(name):
    ref = np.load(REFERENCE / f"{name}_opensim.npz")
    model = explorer.load_model(name)
    assert list(ref["muscle_names"]) == right_side_muscles(model)  # every right-side muscle, trunk too
    assert tuple(ref["moment_arm_coordinates"]) == muscles.MOMENT_ARM_COORDINATES
    assert len(ref["lengths"]) >= 200
    sk, poses, geom = _ours(model, ref)
    bodies = [list(ref["body_names"]).index(b) for b in sk.bodies]
    assert np.abs(poses.transforms - ref["body_transforms"][:, bodies]).max() < 1e-12
    assert np.abs(geom.lengths - ref["lengths"]).max() < TOL
    assert np.abs(geom.moment_arms - ref["moment_arms"]).max() < TOL
    # Active path points, one by one, where OpenSim lists them.
    for i in range(0, len(ref["lengths"]), 25):
        for j, _ in enumerate(ref["muscle_names"]):
            count = ref["path_point_counts"][i, j]
            start = muscles.path_set(sk, list(ref["muscle_names"])).start
            end = start[j + 1] if j + 1 < len(start) else geom.points.shape[1]
            ours = geom.points[i, start[j]:end][geom.active[i, start[j]:end]]
            assert len(ours) == count
            assert np.abs(ours - ref["path_points"][i, j, :count]).max() < TOL


def test_reference_covers_beyond_table1_and_moving_points():
    ref = np.load(REFERENCE / "gait2354_opensim.npz")
    hip = ref["coordinate_values"][:, list(ref["coordinate_names"]).index("hip_flexion_r")]
    assert np.degrees(hip).max() > 125  # Table 1 reaches 130 deg, past the model's 120
    counts = ref["path_point_counts"][:, list(ref["muscle_names"]).index("rect_fem_r")]
    assert len(set(counts.tolist())) > 1  # the conditional point switches on and off


@pytest.mark.opensim
@pytest.mark.parametrize("name", ["gait2354", "gait2392"])
def test_live_opensim_at_new_postures(name):
    osim = opensim_or_skip()
    path = bundled_osim(name)
    model = explorer.load_model(name)
    res = explorer.evaluate(model, random_postures(40, seed=7, wide=True))
    worst_len, worst_arm, worst_origin = worst_against_opensim(osim, path, res)
    assert worst_len < TOL and worst_arm < TOL and worst_origin < 1e-9


@pytest.mark.opensim
def test_live_opensim_functions():
    osim = opensim_or_skip()
    from explorer.osim import functions as fn

    rng = np.random.default_rng(3)
    for n in (2, 3, 4, 7, 12):
        x = np.sort(rng.uniform(-2, 2, n))
        y = rng.normal(size=n)
        xs = np.linspace(x[0] - 1, x[-1] + 1, 301)  # extrapolation on both sides too
        for theirs, ours in ((osim.SimmSpline(), fn.simm_spline(x, y)),
                             (osim.PiecewiseLinearFunction(), fn.PiecewiseLinearFunction(x, y))):
            for a, b in zip(x, y):
                theirs.addPoint(float(a), float(b))
            v = np.array([theirs.calcValue(osim.Vector(1, float(t))) for t in xs])
            assert np.abs(ours(xs) - v).max() < 1e-12
    # OpenSim 4.6 reads <NaturalCubicSpline> as a SimmSpline.
    alias = osim.OpenSimObject.newInstanceOfType("NaturalCubicSpline")
    assert alias.getConcreteClassName() == "SimmSpline"


# Models as OpenSim writes them (issue 17): committed references of the same form as LaiUhlrich2022's
# (every muscle, every sampled coordinate over its own range, 18 moment-arm coordinates, both sides).
WRITTEN = {"Rajagopal2016": "Rajagopal2016.osim", "subject01": "subject01_simbody.osim",
           "LaiUhlrich2022_scaled": "LaiUhlrich2022_scaled.osim"}


def _full_reference_geometry(model, ref):
    dependent = {k.dependent for k in model.constraints}
    cols = list(ref["coordinate_names"])
    given = {c: ref["coordinate_values"][:, i] for i, c in enumerate(cols) if c not in dependent}
    return explorer.path_geometry(model, given)


def _full_reference_errors(model, ref):
    """(coordinates, lengths, moment arms, body transforms): the largest |ours - OpenSim|."""
    geom = _full_reference_geometry(model, ref)
    cols = list(ref["coordinate_names"])
    assert list(ref["muscle_names"]) == geom.muscles
    coords = np.abs(geom.coordinates - ref["coordinate_values"][:, [cols.index(c) for c in geom.coordinate_names]]).max()
    arms = max(np.abs(geom.moment_arm(str(c)) - ref["moment_arms"][..., k]).max()
               for k, c in enumerate(ref["moment_arm_coordinates"]))
    sk = kinematics.skeleton(model)
    q = ref["coordinate_values"][:, [cols.index(c) for c in sk.coordinate_names]]
    x = kinematics.forward_kinematics(sk, q).transforms
    bodies = np.abs(x - ref["body_transforms"][:, [list(ref["body_names"]).index(b) for b in sk.bodies]]).max()
    return coords, np.abs(geom.lengths - ref["lengths"]).max(), arms, bodies


@pytest.mark.parametrize("name", list(WRITTEN))
def test_models_as_opensim_writes_them_against_committed_reference(name):
    ref = np.load(REFERENCE / f"{name}_opensim.npz")
    model = explorer.read_osim(explorer.osim.loading.ASSETS / "osim" / WRITTEN[name])
    assert len(ref["lengths"]) >= 100 and len(ref["moment_arm_coordinates"]) == 18
    sampled = list(ref["sampled_coordinates"])
    assert "hip_flexion_r" in sampled and "knee_angle_r" in sampled and "lumbar_extension" in sampled
    if name == "Rajagopal2016":  # the wrists' UniversalJoints moved too
        assert {"wrist_flex_r", "wrist_dev_r", "wrist_flex_l", "wrist_dev_l"} <= set(sampled)
    coords, lengths, arms, bodies = _full_reference_errors(model, ref)
    assert coords == 0 and bodies < 1e-12
    assert lengths < TOL and arms < TOL  # measured 2e-15 m and 1e-14 m, wrapped paths included


def _scale_with_opensim(osim, source, out, seed, mass):
    """`source` scaled by OpenSim's own Model.scale: non-uniform factors per body, a target mass."""
    m = osim.Model(str(source))
    state = m.initSystem()
    rng = np.random.default_rng(seed)
    scales = osim.ScaleSet()
    for i in range(m.getBodySet().getSize()):
        s = osim.Scale()
        s.setSegmentName(m.getBodySet().get(i).getName())
        s.setScaleFactors(osim.Vec3(*rng.uniform(0.85, 1.25, 3)))
        s.setApply(True)
        scales.cloneAndAppend(s)
    assert m.scale(state, scales, True, float(mass))
    m.printToXML(str(out))


@pytest.mark.opensim
@pytest.mark.parametrize("name, mass", [("LaiUhlrich2022", 61.5), ("gait2354", 88.0)])
def test_a_model_scaled_by_opensim_at_test_time(tmp_path, name, mass):
    osim = opensim_or_skip()
    path = tmp_path / f"{name}_scaled.osim"
    _scale_with_opensim(osim, bundled_osim(name), path, seed=5, mass=mass)
    model = explorer.read_osim(path)
    generic = explorer.load_model(name)
    assert sum(b.mass for b in model.bodies.values()) == pytest.approx(mass, rel=1e-12)
    assert model.bodies["femur_r"].mass != generic.bodies["femur_r"].mass
    res = explorer.evaluate(model, random_postures(12, seed=9, wide=True))
    worst_len, worst_arm, _ = worst_against_opensim(osim, path, res)
    assert worst_len < TOL and worst_arm < TOL  # measured ~1e-15 m and ~1e-14 m
