"""Wrapped muscle paths and the coupled patella of LaiUhlrich2022 against OpenSim 4.6: the committed
reference (scripts/make_opensim_reference.py) always, live OpenSim wherever it imports."""

import numpy as np
import pytest

import explorer
from explorer.errors import InputError
from tests.support import REFERENCE, opensim_or_skip

TOL = 1e-6  # m: the bar (measured: ~1e-14, the gastrocnemii included)
LAI = explorer.osim.loading.ASSETS / "osim" / "LaiUhlrich2022.osim"


@pytest.fixture(scope="module")
def lai():
    return explorer.read_osim(LAI)


@pytest.fixture(scope="module")
def ref():
    return np.load(REFERENCE / "LaiUhlrich2022_opensim.npz")


def _independent(model, names, values):
    dependent = {k.dependent for k in model.constraints}
    return {c: values[:, i] for i, c in enumerate(names) if c not in dependent}


@pytest.fixture(scope="module")
def ours(lai, ref):
    return explorer.path_geometry(lai, _independent(lai, list(ref["coordinate_names"]), ref["coordinate_values"]))


def test_committed_reference_lengths_of_all_80_muscles(lai, ref, ours):
    assert list(ref["muscle_names"]) == ours.muscles and len(ours.muscles) == 80
    assert len(ref["lengths"]) >= 200
    # the patella's coordinate followed its coupler on both sides
    cols = list(ref["coordinate_names"])
    assert np.abs(ours.coordinates - ref["coordinate_values"][:, [cols.index(c) for c in ours.coordinate_names]]).max() == 0
    assert np.abs(ours.lengths - ref["lengths"]).max() < TOL


def test_committed_reference_moment_arms(ref, ours):
    for k, c in enumerate(ref["moment_arm_coordinates"]):
        err = np.abs(ours.moment_arm(str(c)) - ref["moment_arms"][..., k])
        assert err.max() < TOL, (c, ours.muscles[int(err.max(0).argmax())], err.max())


def test_committed_reference_body_poses(lai, ref):
    from explorer.paths import kinematics

    sk = kinematics.skeleton(lai)
    cols = list(ref["coordinate_names"])
    q = ref["coordinate_values"][:, [cols.index(c) for c in sk.coordinate_names]]
    x = kinematics.forward_kinematics(sk, q).transforms
    bodies = [list(ref["body_names"]).index(b) for b in sk.bodies]
    assert np.abs(x - ref["body_transforms"][:, bodies]).max() < 1e-12  # polynomial knee, patella, welded hands


def test_wraps_on_each_path_as_opensim_and_both_sides_covered(lai, ref, ours):
    names = list(ref["wrap_names"])
    seen_both = 0
    for j, m in enumerate(ours.muscles):
        wraps = [w.wrap_object for w in lai.muscle(m).wraps]
        theirs = ref["wraps_on_path"][:, j][:, [names.index(w) for w in wraps]] if wraps else np.zeros((len(ref["lengths"]), 0), bool)
        mine = ours.wraps_on_path(m)
        assert np.array_equal(mine, theirs), m
        seen_both += int(sum(0 < c.sum() < len(c) for c in mine.T))
    # 46 PathWraps; each wrapped at some postures and straight at others, in the file, but for a few
    assert seen_both >= 40


def test_moment_arm_is_the_generalised_force_not_minus_dl_dq(lai, ref, ours):
    """Over a wrapped path OpenSim's moment arm (unit tension at tangent points held on their
    bodies) differs from -dl/dq of its own lengths; we match OpenSim, and measure the difference."""
    rows = slice(0, 60)
    base = _independent(lai, list(ref["coordinate_names"]), ref["coordinate_values"][rows])
    h = 1e-6
    kinds = np.array([min(len(lai.muscle(m).wraps), 2) for m in ours.muscles])  # 0, 1, 2+ cylinders
    worst = np.zeros(3)
    for c in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        plus = explorer.path_geometry(lai, {**base, c: base[c] + h}).lengths
        minus = explorer.path_geometry(lai, {**base, c: base[c] - h}).lengths
        diff = np.abs(-(plus - minus) / (2 * h) - ours.moment_arm(c)[rows]).max(0)
        for kind in range(3):
            worst[kind] = max(worst[kind], diff[kinds == kind].max())
    print(f"max |r - (-dl/dq)| over 60 postures, hip/knee/ankle: straight {worst[0]:.1e} m, "
          f"one cylinder {worst[1] * 1e3:.1f} mm, two cylinders {worst[2] * 1e3:.1f} mm")
    assert worst[0] < 1e-7  # without wraps the two agree
    assert 1e-4 < worst[1] < 1e-2  # with one cylinder they do not (measured 4.6 mm, gluteus maximus)
    assert 1e-4 < worst[2] < 3e-2  # nor with two (measured 16 mm: the lengths use cached tangent points)


def test_path_geometry_inputs(lai):
    g = explorer.path_geometry(lai, {"knee_angle_r": [0.1, 0.5, 1.2], "hip_flexion_r": 0.4})
    assert g.lengths.shape == (3, 80) and g.moment_arm("knee_angle_r").shape == (3, 80)
    sk_cols = list(g.coordinate_names)
    assert np.array_equal(g.coordinates[:, sk_cols.index("knee_angle_r_beta")], [0.1, 0.5, 1.2])
    assert np.all(g.coordinates[:, sk_cols.index("ankle_angle_r")] == lai.coordinates["ankle_angle_r"].default)
    with pytest.raises(InputError, match="no coordinate 'nope'"):
        explorer.path_geometry(lai, {"nope": [0.0]})
    with pytest.raises(InputError, match="'knee_angle_r_beta' follows 'knee_angle_r'"):
        explorer.path_geometry(lai, {"knee_angle_r_beta": [0.0]})
    with pytest.raises(InputError, match="'knee_angle_r_beta' follows"):
        g.moment_arm("knee_angle_r_beta")
    with pytest.raises(InputError, match="different numbers of values"):
        explorer.path_geometry(lai, {"knee_angle_r": [0.1, 0.2], "hip_flexion_r": [0.1, 0.2, 0.3]})
    with pytest.raises(InputError, match="'hip_flexion_r': non-finite"):
        explorer.path_geometry(lai, {"hip_flexion_r": [np.nan]})


def test_gait_models_take_no_wrapping_stage(gait2354, gait2392):
    from explorer.paths import kinematics, muscles

    for model in (gait2354, gait2392):
        sk = kinematics.skeleton(model)
        assert muscles.path_set(sk, [m.name for m in model.muscles]).wraps == ()


@pytest.mark.opensim
def test_live_opensim_lai_uhlrich_2022():
    osim = opensim_or_skip()
    lai = explorer.read_osim(LAI)
    rng = np.random.default_rng(11)
    n = 25
    sampled = ["hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
               "subtalar_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l", "lumbar_extension", "pelvis_tilt"]
    given = {c: rng.uniform(*lai.coordinates[c].range, n) for c in sampled}
    arms = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "knee_angle_l", "lumbar_extension")
    m = osim.Model(str(LAI))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    lengths = np.empty((n, 80))
    theirs = np.empty((n, 80, len(arms)))
    assembled = {c: np.empty(n) for c in sampled}
    for i in range(n):
        for c in sampled:
            cs.get(c).setValue(state, float(given[c][i]), False)
        m.assemble(state)  # OpenSim's own solution of the patella's constraint (moves q by ~1e-9)
        m.realizePosition(state)
        for c in sampled:
            assembled[c][i] = cs.get(c).getValue(state)
        for side in "rl":
            assert abs(cs.get(f"knee_angle_{side}_beta").getValue(state) - cs.get(f"knee_angle_{side}").getValue(state)) < 1e-9
        for j in range(80):
            mus = m.getMuscles().get(j)
            lengths[i, j] = mus.getLength(state)
            theirs[i, j] = [mus.computeMomentArm(state, cs.get(c)) for c in arms]
    g = explorer.path_geometry(lai, assembled)
    assert g.muscles == [m.getMuscles().get(j).getName() for j in range(80)]
    assert np.abs(g.lengths - lengths).max() < TOL
    for k, c in enumerate(arms):
        assert np.abs(g.moment_arm(c) - theirs[..., k]).max() < TOL, c


def _synthetic_wrapped(quadrant: str, two: bool) -> str:
    """The synthetic model (conditional and moving points, offset frames) with its path wrapping a
    cylinder on `lower`, and with `two`, a second on `upper` over points 2..4 only."""
    from tests.support.synthetic import model_xml

    def cylinder(name, t, rot, r):
        return (f"<WrapCylinder name=\"{name}\"><xyz_body_rotation>{rot}</xyz_body_rotation><translation>{t}</translation>"
                f"<quadrant>{quadrant}</quadrant><radius>{r}</radius><length>0.3</length></WrapCylinder>")

    wraps = "<PathWrap name=\"w1\"><wrap_object>c1</wrap_object><method>hybrid</method><range>-1 -1</range></PathWrap>"
    if two:
        wraps += "<PathWrap name=\"w2\"><wrap_object>c2</wrap_object><range>2 4</range></PathWrap>"
    s = model_xml(wrap=f"<PathWrapSet><objects>{wraps}</objects></PathWrapSet>")
    s = s.replace("<mass>2.0</mass>", "<mass>2.0</mass><WrapObjectSet><objects>"
                  + cylinder("c1", "0 0 0", "0.3 0.2 0.1", 0.03) + "</objects></WrapObjectSet>")
    return s.replace("<mass>3.0</mass>", "<mass>3.0</mass><WrapObjectSet><objects>"
                     + cylinder("c2", "0.03 -0.38 0", "0.1 -0.4 0.2", 0.025) + "</objects></WrapObjectSet>")


@pytest.mark.opensim
@pytest.mark.parametrize("quadrant", ["all", "+x", "-x", "y", "-y", "+z", "-z"])
def test_live_opensim_every_quadrant_one_and_two_cylinders(tmp_path, quadrant):
    osim = opensim_or_skip()
    from explorer.paths import kinematics, muscles

    q = np.random.default_rng(0).uniform(-1.9, 1.9, (30, 3))
    wrt = ("q1", "q2", "q3")
    for two in (False, True):
        path = tmp_path / f"wrapped_{two}.osim"
        path.write_text(_synthetic_wrapped(quadrant, two))
        model = explorer.read_osim(path)
        sk = kinematics.skeleton(model)
        ps = muscles.path_set(sk, ["m1_r"])
        geom = muscles.muscle_geometry(sk, ps, kinematics.forward_kinematics(sk, q, wrt), q, wrt)
        on = muscles.pull(sk, ps, kinematics.forward_kinematics(sk, q).transforms, q).on_path[0][:, 0]
        assert 0 < on.sum() < len(q)  # wrapped and straight postures both
        m = osim.Model(str(path))
        state = m.initSystem()
        cs = m.getCoordinateSet()
        mus = m.getMuscles().get("m1_r")
        for i in range(len(q)):
            for c, v in zip(sk.coordinate_names, q[i]):
                cs.get(c).setValue(state, float(v), False)
            m.realizePosition(state)
            assert abs(mus.getLength(state) - geom.lengths[i, 0]) < 1e-9
            for k, c in enumerate(wrt):
                assert abs(mus.computeMomentArm(state, cs.get(c)) - geom.moment_arms[i, 0, k]) < 1e-9
