"""The .osim reader: identical numbers from the bundled asset and the original file, the joint and
function types the issue names (checked against OpenSim where it imports), and one-line errors."""

import numpy as np
import pytest

import explorer
from explorer.errors import ModelError
from explorer.osim import functions
from explorer.paths import kinematics, muscles
from tests.support import bundled_osim, opensim_or_skip, random_postures
from tests.support.synthetic import ZERO, model_xml


@pytest.mark.parametrize("name", ["gait2354", "gait2392"])
def test_bundled_asset_equals_original_osim(name):
    original = explorer.read_osim(bundled_osim(name))
    bundled = explorer.load_model(name)
    post = random_postures(300, seed=2, wide=True)
    a = explorer.evaluate(bundled, post)
    b = explorer.evaluate(original, post)
    for field in ("lengths", "moment_arms", "mass_matrix", "support", "progression", "com", "body_transforms"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    assert a.muscles == b.muscles


def test_bundled_models_carry_every_right_side_muscle(gait2354, gait2392):
    assert len(explorer.right_side_muscles(gait2354)) == 27  # 24 leg + 3 trunk
    assert len(explorer.right_side_muscles(gait2392)) == 46  # 43 leg + 3 trunk
    rf = gait2354.muscle("rect_fem_r")
    assert rf.max_isometric_force > 0 and rf.optimal_fiber_length > 0 and rf.tendon_slack_length > 0
    kinds = {(p.condition is not None, p.moving is not None) for m in gait2354.muscles for p in m.points}
    assert kinds == {(False, False), (True, False), (False, True)}


def _write(tmp_path, text, name="m.osim"):
    p = tmp_path / name
    p.write_text(text)
    return p


def _synthetic_geometry(model, q_values):
    sk = kinematics.skeleton(model)
    q = np.array(q_values, float)
    wrt = ("q1", "q2", "q3")
    poses = kinematics.forward_kinematics(sk, q, wrt)
    geom = muscles.muscle_geometry(sk, muscles.path_set(sk, ["m1_r"]), poses, q, wrt)
    return sk, poses, geom


@pytest.mark.opensim
def test_synthetic_model_against_opensim(tmp_path):
    osim = opensim_or_skip()
    path = _write(tmp_path, model_xml())
    model = explorer.read_osim(path)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.9, 1.9, size=(60, 3))
    q[:5, 1] = [-2.5, 2.5, -0.2, -0.19999, 0.0]  # spline extrapolation and the conditional boundary
    sk, poses, geom = _synthetic_geometry(model, q)
    m = osim.Model(str(path))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    mus = m.getMuscles().get("m1_r")
    for i in range(len(q)):
        for name, v in zip(sk.coordinate_names, q[i]):
            cs.get(name).setValue(state, float(v), False)
        m.realizePosition(state)
        for b, body in enumerate(sk.bodies):
            t = m.getBodySet().get(body).getTransformInGround(state)
            r = np.array([[t.R().get(a, c) for c in range(3)] for a in range(3)])
            p = np.array([t.p()[k] for k in range(3)])
            assert np.abs(poses.transforms[i, b, :3, :3] - r).max() < 1e-12
            assert np.abs(poses.transforms[i, b, :3, 3] - p).max() < 1e-12
        assert abs(mus.getLength(state) - geom.lengths[i, 0]) < 1e-12
        for k, c in enumerate(("q1", "q2", "q3")):
            assert abs(mus.computeMomentArm(state, cs.get(c)) - geom.moment_arms[i, 0, k]) < 1e-9


def test_synthetic_model_moment_arms_are_minus_dl_dq(tmp_path):
    model = explorer.read_osim(_write(tmp_path, model_xml()))
    q = np.random.default_rng(1).uniform(-1.5, 1.5, size=(40, 3))
    _, _, geom = _synthetic_geometry(model, q)
    h = 1e-6
    for k in range(3):
        dq = np.zeros(3)
        dq[k] = h
        lp = _synthetic_geometry(model, q + dq)[2].lengths
        lm = _synthetic_geometry(model, q - dq)[2].lengths
        fd = -(lp - lm) / (2 * h)
        # away from the conditional point's switch; q2 stays inside its range, where OpenSim's moving
        # point is not clamped (outside it OpenSim's moment arm is not -dl/dq: see muscles.py)
        far = np.abs(q[:, 1] + 0.2) > 1e-3
        assert np.abs(fd - geom.moment_arms[..., k])[far].max() < 1e-8


def _wrap_on_tip(objects: str):
    return lambda s: s.replace("<mass>0.5</mass>", f"<mass>0.5</mass><WrapObjectSet><objects>{objects}</objects></WrapObjectSet>")


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s.replace("<PinJoint name=\"pin\">", "<ConstantCurvatureJoint name=\"pin\">").replace("</PinJoint>", "</ConstantCurvatureJoint>"),
     "ConstantCurvatureJoint 'pin': joint type ConstantCurvatureJoint is not supported: where it puts its child is not modelled"),
    (lambda s: s.replace("<PinJoint name=\"pin\">", "<ScapulothoracicJoint name=\"pin\">").replace("</PinJoint>", "</ScapulothoracicJoint>"),
     "ScapulothoracicJoint 'pin': a ScapulothoracicJoint needs exactly 4 coordinates, got 1"),
    (lambda s: s.replace("<PinJoint name=\"pin\">", "<UniversalJoint name=\"pin\">").replace("</PinJoint>", "</UniversalJoint>"),
     "UniversalJoint 'pin': a UniversalJoint needs exactly 2 coordinate(s), got 1"),
    (lambda s: s.replace("<LinearFunction name=\"function\"><coefficients>1 0", "<StepFunction name=\"function\"><coefficients>1 0").replace("</coefficients></LinearFunction></TransformAxis>", "</coefficients></StepFunction></TransformAxis>"),
     "unsupported function type StepFunction"),
    (lambda s: s.replace("<location>0.06 0.0 0.0</location>", "<location>0.06 oops 0.0</location>"),
     "<location> is not numeric"),
    (lambda s: s.replace("<mass>2.0</mass>", "<mass>nan</mass>"), "Body 'lower': <mass> has a non-finite value"),
    (lambda s: s.replace("<socket_parent_frame>/bodyset/tip</socket_parent_frame>", "<socket_parent_frame>/bodyset/nowhere</socket_parent_frame>"),
     "unknown body 'nowhere'"),
    (lambda s: s.replace("</Model>", "<ConstraintSet><objects><PointConstraint name=\"pc\"/></objects></ConstraintSet></Model>"),
     "ConstraintSet: <PointConstraint name='pc'> is not supported"),
    (lambda s: s.replace("</Model>", "<ConstraintSet><objects><CoordinateCouplerConstraint name=\"cc\"><coupled_coordinates_function><LinearFunction><coefficients>1 0</coefficients></LinearFunction></coupled_coordinates_function><independent_coordinate_names>q2</independent_coordinate_names><dependent_coordinate_name>nope</dependent_coordinate_name></CoordinateCouplerConstraint></objects></ConstraintSet></Model>"),
     "<CoordinateCouplerConstraint name='cc'>: unknown coordinate 'nope'"),
    (_wrap_on_tip("<WrapSphere name=\"ball\"><radius>0.1</radius></WrapSphere>"),
     "Body 'tip': wrap object <WrapSphere name='ball'> is not supported"),
    (_wrap_on_tip("<WrapEllipsoid name=\"egg\"/>"), "Body 'tip': wrap object <WrapEllipsoid name='egg'> is not supported"),
    (_wrap_on_tip("<WrapTorus name=\"ring\"/>"), "Body 'tip': wrap object <WrapTorus name='ring'> is not supported"),
    (_wrap_on_tip("<WrapCylinder name=\"c\"><radius>-1</radius></WrapCylinder>"),
     "<WrapCylinder name='c'>: <radius> must be positive, got -1.0"),
    (_wrap_on_tip("<WrapCylinder name=\"c\"><quadrant>up</quadrant></WrapCylinder>"),
     "<WrapCylinder name='c'>: <quadrant> 'up' is not one of"),
])
def test_unsupported_or_malformed_elements_are_named(tmp_path, mutate, message):
    path = _write(tmp_path, mutate(model_xml()))
    with pytest.raises(ModelError) as e:
        explorer.read_osim(path)
    text = str(e.value)
    assert text.startswith("m.osim: ") and message in text and "\n" not in text


def test_path_wrap_over_an_unknown_object_is_refused(tmp_path):
    wrap = "<PathWrapSet><objects><PathWrap name=\"w\"><wrap_object>cyl</wrap_object></PathWrap></objects></PathWrapSet>"
    with pytest.raises(ModelError, match=r"Thelen2003Muscle 'm1_r' <PathWrap name='w'>: unknown wrap object 'cyl'"):
        explorer.read_osim(_write(tmp_path, model_xml(wrap=wrap)))


@pytest.mark.parametrize("rng, message", [("2 7", "<range> 2 7 is outside the path's 4 points"),
                                           ("3 2", "<range> 3 2 is outside"), ("1.5 3", "must be two integers")])
def test_path_wrap_range_is_checked(tmp_path, rng, message):
    wrap = f"<PathWrapSet><objects><PathWrap name=\"w\"><wrap_object>c</wrap_object><range>{rng}</range></PathWrap></objects></PathWrapSet>"
    text = model_xml(wrap=wrap).replace("<mass>0.5</mass>", "<mass>0.5</mass><WrapObjectSet><objects><WrapCylinder name=\"c\"/></objects></WrapObjectSet>")
    with pytest.raises(ModelError, match=message):
        explorer.read_osim(_write(tmp_path, text))


LAI = "LaiUhlrich2022.osim"


def test_lai_uhlrich_2022_is_read_completely():
    model = explorer.read_osim(explorer.osim.loading.ASSETS / "osim" / LAI)
    assert len(model.muscles) == 80 and {m.kind for m in model.muscles} == {"Millard2012EquilibriumMuscle"}
    cylinders = [w for b in model.bodies.values() for w in b.wrap_objects]
    assert len(cylinders) == 44
    w = model.wrap_object("Gmax1_at_pelvis_r")
    assert (w.body, w.radius, w.length, w.quadrant) == ("pelvis", 0.04, 0.15, "-x")
    assert np.allclose(w.translation, [-0.077, -0.099, 0.061]) and np.allclose(w.rotation, [-0.6, 0.45, 0])
    assert [p.wrap_object for p in model.muscle("gasmed_r").wraps] == ["GasMed_at_shank_r", "GasMed_at_condyles_r"]
    assert model.muscle("psoas_r").wraps[0].range == (2, 3) and model.muscle("psoas_r").wraps[0].method == "hybrid"
    assert sum(len(m.wraps) for m in model.muscles) == 46
    couplers = {k.dependent: k for k in model.constraints}
    assert set(couplers) == {"knee_angle_r_beta", "knee_angle_l_beta"}
    k = couplers["knee_angle_r_beta"]
    assert k.independent == "knee_angle_r" and np.allclose(k.value(np.array([0.3, 1.2])), [0.3, 1.2])
    knee = next(j for j in model.joints if j.name == "walker_knee_r")
    assert any(isinstance(a.function, explorer.osim.functions.PolynomialFunction) for a in knee.axes)
    afl = model.muscle("addbrev_r").active_force_length
    assert (afl.min_norm_active_fiber_length, afl.transition_norm_fiber_length, afl.max_norm_active_fiber_length,
            afl.shallow_ascending_slope, afl.minimum_value) == (0.25, 0.77, 1.9, 0.75, 0.0)
    assert model.muscle("addbrev_r").parameter("FiberForceLengthCurve.strain_at_one_norm_force") == 0.7
    welds = [j for j in model.joints if not j.axes]
    assert {j.child for j in welds} == {"hand_r", "hand_l"}
    # The bundled JSON form carries all of it.
    again = explorer.osim.json_form.from_json(explorer.osim.json_form.to_json(model), "x.json")
    assert again.constraints == model.constraints and again.muscle("gasmed_r").wraps == model.muscle("gasmed_r").wraps
    assert again.wrap_object("Gmax1_at_pelvis_r").quadrant == "-x"


@pytest.mark.opensim
def test_inertia_breaking_the_triangle_inequality_is_read_as_opensim_reads_it():
    """LaiUhlrich2022's toes: principal moments 0.0001, 0.0002, 0.001 kg m^2 (the largest exceeds
    the sum of the others). OpenSim 4.6 loads and uses them unchanged, and so do we."""
    model = explorer.read_osim(explorer.osim.loading.ASSETS / "osim" / LAI)
    assert np.array_equal(np.diag(model.bodies["toes_r"].inertia), [0.0001, 0.0002, 0.001])
    osim = opensim_or_skip()
    m = osim.Model(str(explorer.osim.loading.ASSETS / "osim" / LAI))
    m.initSystem()
    moments = m.getBodySet().get("toes_r").getInertia().getMoments()
    assert [moments[i] for i in range(3)] == [0.0001, 0.0002, 0.001]


@pytest.mark.opensim
def test_polynomial_function_against_opensim():
    osim = opensim_or_skip()
    from explorer.osim import functions as fn

    coefficients = (0.0108, -0.0252, -0.0328, 0.0791, -1.47e-08)
    theirs = osim.PolynomialFunction(osim.Vector([*coefficients]))
    ours = fn.PolynomialFunction(coefficients)
    xs = np.linspace(-1, 3, 41)
    v = np.array([theirs.calcValue(osim.Vector(1, float(t))) for t in xs])
    d = np.array([theirs.calcDerivative(osim.StdVectorInt([0]), osim.Vector(1, float(t))) for t in xs])
    assert np.abs(ours(xs) - v).max() < 1e-15 and np.abs(ours.derivative(xs) - d).max() < 1e-14


def test_entity_expansion_is_refused(tmp_path):
    bomb = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol"><!ENTITY lol2 "&lol;&lol;&lol;">]>'
            '<OpenSimDocument Version="40000"><Model name="&lol2;"></Model></OpenSimDocument>')
    with pytest.raises(ModelError, match="refused"):
        explorer.read_osim(_write(tmp_path, bomb))


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(ModelError, match="no such model file"):
        explorer.load_model(tmp_path / "absent.osim")
    with pytest.raises(ModelError, match="not well-formed XML"):
        explorer.read_osim(_write(tmp_path, "<OpenSimDocument><Model>"))
    with pytest.raises(ModelError, match="unknown model 'nope'"):
        explorer.load_model("nope")
    with pytest.raises(ModelError, match="not an OpenSim model"):
        explorer.read_osim(_write(tmp_path, "<html></html>"))


def test_constant_axes_as_scale_writes_them(tmp_path):
    """OpenSim's Scale wraps every TransformAxis function in a MultiplierFunction, the constant
    ones (no coordinate) too: read as the constant they are, scale applied, nested or not."""
    nested = ("<MultiplierFunction name=\"function\"><function><MultiplierFunction><function>"
              "<Constant><value>0.01</value></Constant></function><scale>2</scale></MultiplierFunction>"
              "</function><scale>1.5</scale></MultiplierFunction>")
    zero = "<MultiplierFunction name=\"function\"><function><Constant><value>0</value></Constant></function><scale>1.14</scale></MultiplierFunction>"
    text = model_xml().replace("<Constant name=\"function\"><value>0.01</value></Constant>", nested)
    text = text.replace("<Constant name=\"function\"><value>0</value></Constant>", zero)
    model = explorer.read_osim(_write(tmp_path, text))
    custom = next(j for j in model.joints if j.name == "custom")
    t3 = next(a for a in custom.axes if a.name == "translation3")
    assert t3.coordinate is None and t3.function == functions.Constant(0.01 * 2 * 1.5)
    assert "rotation3" not in [a.name for a in custom.axes]  # a scaled zero moves nothing: left out
    plain = explorer.read_osim(_write(tmp_path, model_xml(), "plain.osim"))
    q = np.random.default_rng(3).uniform(-1, 1, size=(10, 3))
    moved = _synthetic_geometry(model, q)[1].transforms
    base = _synthetic_geometry(plain, q)[1].transforms
    lower = kinematics.skeleton(model).index("lower")
    shift = moved[:, lower, :3, 3] - base[:, lower, :3, 3]  # 0.03 - 0.01 along the joint frame's z
    assert np.allclose(np.linalg.norm(shift, axis=1), 0.02, atol=1e-12)


@pytest.mark.parametrize("mutate, message", [
    (lambda s: s.replace("<Constant name=\"function\"><value>0.01</value></Constant>",
              "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction>"),
     "TransformAxis 'translation3': a function of no coordinate that is not constant (LinearFunction)"),
    (lambda s: s.replace("<Constant name=\"function\"><value>0.01</value></Constant>",
                         "<GCVSpline name=\"function\"><half_order>2</half_order><error_variance>0.5</error_variance>"
                         "<x>0 1 2 3</x><y>0 1 0 1</y></GCVSpline>"),
     "<error_variance> 0.5: a smoothing fit is not modelled"),
    (lambda s: s.replace("<Constant name=\"function\"><value>0.01</value></Constant>",
                         "<GCVSpline name=\"function\"><half_order>3</half_order><x>0 1 2 3</x><y>0 1 0 1</y></GCVSpline>"),
     "GCVSpline: needs at least 6 points, got 4"),
])
def test_functions_opensim_would_not_read_as_we_do_are_named(tmp_path, mutate, message):
    with pytest.raises(ModelError) as e:
        explorer.read_osim(_write(tmp_path, mutate(model_xml())))
    assert message in str(e.value) and str(e.value).startswith("m.osim: ") and "\n" not in str(e.value)


@pytest.mark.opensim
def test_a_gcv_spline_in_a_joint_against_opensim(tmp_path):
    """A GCVSpline (half order 3: quintic) driving a translation, read from the file as OpenSim fits it."""
    osim = opensim_or_skip()
    gcv = ("<GCVSpline name=\"function\"><half_order>3</half_order><x>-2 -1.1 -0.3 0.4 1.2 2</x>"
           "<y>0.01 0.03 0.02 -0.01 0.015 0.04</y></GCVSpline>")
    text = model_xml().replace(
        "<PiecewiseLinearFunction name=\"function\"><x>-2 -1 -0.3 0.4 1.2 2</x><y>0.01 0.03 0.02 -0.01 0.015 0.04</y></PiecewiseLinearFunction>", gcv)
    assert gcv in text
    path = _write(tmp_path, text)
    model = explorer.read_osim(path)
    q = np.random.default_rng(8).uniform(-2.6, 2.6, size=(30, 3))  # beyond the knots too
    sk, poses, geom = _synthetic_geometry(model, q)
    m = osim.Model(str(path))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    mus = m.getMuscles().get("m1_r")
    for i in range(len(q)):
        for name, v in zip(sk.coordinate_names, q[i]):
            cs.get(name).setValue(state, float(v), False)
        m.realizePosition(state)
        p = m.getBodySet().get("lower").getTransformInGround(state).p()
        assert np.abs(poses.transforms[i, sk.index("lower"), :3, 3] - np.array([p[0], p[1], p[2]])).max() < 1e-12
        assert abs(mus.computeMomentArm(state, cs.get("q2")) - geom.moment_arms[i, 0, 1]) < 1e-9


def test_the_older_opencap_model_reads_as_the_same_family():
    """LaiArnoldModified2017_poly_withArms_weldHand (OpenCap before LaiUhlrich2022, what older
    sessions were scaled from) differs from LaiUhlrich2022 in its name and four pelvis ranges only:
    the same bodies, joints, muscles and wraps, so the same geometry (which is OpenSim's, above)."""
    old = explorer.read_osim(explorer.osim.loading.ASSETS / "osim" / "LaiArnoldModified2017_poly_withArms_weldHand.osim")
    new = explorer.read_osim(explorer.osim.loading.ASSETS / "osim" / LAI)
    assert old.name == "LaiArnoldModified2017_poly_withArms_weldHand"
    assert list(old.bodies) == list(new.bodies) and [m.name for m in old.muscles] == [m.name for m in new.muscles]
    changed = [c for c in new.coordinates if old.coordinates[c].range != new.coordinates[c].range]
    assert sorted(changed) == ["pelvis_rotation", "pelvis_tx", "pelvis_ty", "pelvis_tz"]
    post = random_postures(30, seed=4)
    a, b = explorer.evaluate(old, post), explorer.evaluate(new, post)
    assert np.array_equal(a.lengths, b.lengths) and np.array_equal(a.moment_arms, b.moment_arms)
    assert np.array_equal(a.support, b.support)


def test_a_zero_principal_moment_is_read_as_opensim_reads_it(tmp_path):
    """leg6dof9musc's toes carry inertia 0, 0, 0.0009 kg m^2 (a thin rod); OpenSim 4.6 loads it, and so do we."""
    text = bundled_osim("gait2354").read_text()
    start = text.index('<Body name="toes_r">')
    end = text.index("</Body>", start)
    import re

    part = re.sub(r"<inertia>[^<]*</inertia>", "<inertia>0 0 0.0009046 0 0 0</inertia>", text[start:end], count=1)
    path = _write(tmp_path, text[:start] + part + text[end:])
    model = explorer.read_osim(path)
    assert np.array_equal(np.diag(model.bodies["toes_r"].inertia), [0, 0, 0.0009046])
    res = explorer.evaluate(model, random_postures(5, seed=1))
    assert np.isfinite(res.support).all() and np.isfinite(res.mass_matrix).all()
    with pytest.raises(ModelError, match="toes_r': inertia principal moments .* none may be negative"):
        explorer.read_osim(_write(tmp_path, text[:start] + part.replace("0 0 0.0009046", "0 -1e-4 0.0009046") + text[end:], "neg.osim"))
    osim = opensim_or_skip()
    m = osim.Model(str(path))
    m.initSystem()
    moments = m.getBodySet().get("toes_r").getInertia().getMoments()
    assert [moments[i] for i in range(3)] == [0.0, 0.0, 0.0009046]


def test_scoped_property_names_as_opensim_writes_them(tmp_path):
    """OpenSim writes a contact force's parameter set as <HuntCrossleyForce::ContactParametersSet>
    (ToyLandingModel, DynamicJumperModel): not a namespace-aware XML name, read all the same."""
    force = ("<HuntCrossleyForce name=\"contact\"><HuntCrossleyForce::ContactParametersSet name=\"p\"><objects>"
             "<HuntCrossleyForce::ContactParameters><stiffness>1e8</stiffness></HuntCrossleyForce::ContactParameters>"
             "</objects></HuntCrossleyForce::ContactParametersSet></HuntCrossleyForce>")
    text = model_xml().replace("<ForceSet name=\"forceset\"><objects>", "<ForceSet name=\"forceset\"><objects>" + force)
    assert force in text
    model = explorer.read_osim(_write(tmp_path, text))
    plain = explorer.read_osim(_write(tmp_path, model_xml(), "plain.osim"))
    assert [m.name for m in model.muscles] == ["m1_r"]
    q = np.random.default_rng(2).uniform(-1, 1, size=(5, 3))
    assert np.array_equal(_synthetic_geometry(model, q)[2].lengths, _synthetic_geometry(plain, q)[2].lengths)


_ASSIST = ("<PathActuator name=\"assist\"><GeometryPath name=\"path\"><PathPointSet><objects>"
           "<PathPoint name=\"a1\"><socket_parent_frame>/bodyset/upper</socket_parent_frame><location>0 0 0</location></PathPoint>"
           "<PathPoint name=\"a2\"><socket_parent_frame>/bodyset/tip</socket_parent_frame><location>0 0 0</location></PathPoint>"
           "</objects></PathPointSet></GeometryPath><optimal_force>500</optimal_force></PathActuator>")


def test_a_path_force_that_is_not_a_muscle_is_read_past_and_named(tmp_path):
    """A PathActuator (an exoskeleton's cable, opensim-models' subject01_metabolics_path_actuator) has
    a path but no muscle's parameters: read past like a coordinate actuator, named in the model; the
    muscle's numbers are those of the model without it."""
    plain = explorer.read_osim(_write(tmp_path, model_xml(), "plain.osim"))
    text = model_xml().replace("</Thelen2003Muscle></objects>", "</Thelen2003Muscle>" + _ASSIST + "</objects>")
    model = explorer.read_osim(_write(tmp_path, text))
    assert model.ignored_forces == ("PathActuator 'assist'",) and plain.ignored_forces == ()
    assert [m.name for m in model.muscles] == ["m1_r"]
    q = {"q1": np.linspace(-1, 1, 7), "q2": np.linspace(-1.5, 1, 7), "q3": np.linspace(0.5, -0.5, 7)}
    a, b = explorer.path_geometry(model, q), explorer.path_geometry(plain, q)
    assert a.muscles == b.muscles and np.array_equal(a.lengths, b.lengths)
    assert all(np.array_equal(a.moment_arm(c), b.moment_arm(c)) for c in q)
    unknown = _ASSIST.replace("PathActuator", "FancyMuscle").replace("<optimal_force>", "<max_isometric_force>").replace(
        "</optimal_force>", "</max_isometric_force>")
    with pytest.raises(ModelError, match=r"^m.osim: FancyMuscle 'assist': muscle type FancyMuscle is not supported$"):
        explorer.read_osim(_write(tmp_path, model_xml().replace("</Thelen2003Muscle></objects>", "</Thelen2003Muscle>" + unknown + "</objects>")))


def test_a_transform_axis_without_a_function_is_what_opensim_gives_it(tmp_path):
    """OpenSim's SpatialTransform gives an axis with no function the identity of its one coordinate
    (LinearFunction 1, 0) or, with none, the Constant 0 (Moco's subject_20dof18musc_running)."""
    plain = model_xml()
    linear = "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction></TransformAxis>"
    bare = plain.replace(linear, "</TransformAxis>", 1).replace(ZERO + "</TransformAxis>", "</TransformAxis>", 1)
    assert bare.count("<TransformAxis") == plain.count("<TransformAxis") and len(bare) < len(plain) - len(linear)
    q = {"q1": np.linspace(-1, 1, 9), "q2": np.linspace(-1.5, 1, 9), "q3": np.linspace(0.7, -0.6, 9)}
    a = explorer.path_geometry(explorer.read_osim(_write(tmp_path, bare, "bare.osim")), q)
    b = explorer.path_geometry(explorer.read_osim(_write(tmp_path, plain)), q)
    assert np.array_equal(a.lengths, b.lengths) and all(np.array_equal(a.moment_arm(c), b.moment_arm(c)) for c in q)
