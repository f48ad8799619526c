"""explorer.osim.joints: every joint type OpenSim 4.x writes, as the transform axes of a CustomJoint.
Each exact type against an independent rotation product here and against OpenSim 4.6 live at random
coordinates; the EllipsoidJoint and ScapulothoracicJoint at their defaults; the rest refused in one line."""

import numpy as np
import pytest

import explorer
from explorer.errors import ModelError
from explorer.osim import joints
from explorer.paths import kinematics
from tests.support import opensim_or_skip
from tests.support.synthetic import frames, model_xml

# type -> number of coordinates
EXACT = {"UniversalJoint": 2, "GimbalJoint": 3, "BallJoint": 3, "FreeJoint": 6, "SliderJoint": 1, "PlanarJoint": 3}
RADII = (0.1, 0.2, 0.3)
ELLIPSOID_DEFAULTS = (0.3, -0.2, 0.5)
SCAPULA_DEFAULTS = (0.4, -0.3, 0.2, 0.25)  # abduction, elevation, upward rotation, winging
SCAPULA = ("<thoracic_ellipsoid_radii_x_y_z>0.07 0.15 0.08</thoracic_ellipsoid_radii_x_y_z>"
           "<scapula_winging_axis_origin>-0.05 -0.02</scapula_winging_axis_origin>"
           "<scapula_winging_axis_direction>0.4</scapula_winging_axis_direction>")


def _body(name):
    return (f'<Body name="{name}"><mass>0.7</mass><mass_center>0.01 0.02 0.03</mass_center>'
            f'<inertia>0.01 0.02 0.03 0 0 0</inertia><attached_geometry /></Body>')


def _coord(name, default):
    return f'<Coordinate name="{name}"><default_value>{default}</default_value><range>-3 3</range></Coordinate>'


def _joint(tag, name, parent, child, coords, extra=""):
    offsets = frames(parent, "0.03 -0.1 0.02", "0.3 -0.2 0.1", child, "0.01 0.05 -0.02", "-0.1 0.4 0.2")
    return f'<{tag} name="{name}">{offsets}<coordinates>{coords}</coordinates>{extra}</{tag}>'


def joints_xml() -> str:
    """The synthetic model with one extra body on `lower` per exact joint type and one on `upper`
    through an EllipsoidJoint."""
    bodies, extra = [], []
    for i, (tag, k) in enumerate(EXACT.items()):
        bodies.append(_body(f"b{i}"))
        extra.append(_joint(tag, f"j{i}", "lower", f"b{i}", "".join(_coord(f"b{i}_q{c}", 0.1 * (c + 1)) for c in range(k))))
    bodies.append(_body("ell"))
    coords = "".join(_coord(f"ell_q{c}", d) for c, d in enumerate(ELLIPSOID_DEFAULTS))
    radii = f"<radii_x_y_z>{' '.join(map(str, RADII))}</radii_x_y_z>"
    extra.append(_joint("EllipsoidJoint", "je", "upper", "ell", coords, radii))
    bodies.append(_body("scap"))
    coords = "".join(_coord(f"scap_q{c}", d) for c, d in enumerate(SCAPULA_DEFAULTS))
    extra.append(_joint("ScapulothoracicJoint", "js", "upper", "scap", coords, SCAPULA))
    text = model_xml(extra_joint="\n".join(extra))
    return text.replace("</objects></BodySet>", "\n".join(bodies) + "</objects></BodySet>")


@pytest.fixture(scope="module")
def path(tmp_path_factory):
    p = tmp_path_factory.mktemp("joints") / "joints.osim"
    p.write_text(joints_xml())
    return p


def _rot(axis, a):
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]], float)
    return np.eye(3) + np.sin(a) * k + (1 - np.cos(a)) * k @ k


def _relative(sk, x, child):
    """The child's pose in its joint's parent offset frame, times the child offset: X_FM."""
    j = next(j for j in sk.joints if j.child == child)
    parent = x[sk.index(j.parent)]
    f = np.eye(4)
    f[:3, :3], f[:3, 3] = kinematics.xyz_body_fixed(j.parent_orientation), j.parent_offset
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = kinematics.xyz_body_fixed(j.child_orientation), j.child_offset
    return np.linalg.inv(parent @ f) @ x[sk.index(child)] @ m


def _expected(tag, v):
    """R_FM and p_FM of each exact type at coordinates v, by hand."""
    ex, ey, ez = np.eye(3)
    if tag == "UniversalJoint":
        return _rot(ex, v[0]) @ _rot(ey, v[1]), np.zeros(3)
    if tag == "SliderJoint":
        return np.eye(3), np.array([v[0], 0, 0])
    if tag == "PlanarJoint":
        return _rot(ez, v[0]), np.array([v[1], v[2], 0])
    xyz = _rot(ex, v[0]) @ _rot(ey, v[1]) @ _rot(ez, v[2])  # Gimbal, Ball, Free
    return xyz, np.array(v[3:]) if tag == "FreeJoint" else np.zeros(3)


def test_each_exact_type_is_its_rotation_sequence(path):
    """Independently of the axis tables: R_FM and p_FM from the coordinates by hand."""
    model = explorer.read_osim(path)
    sk = kinematics.skeleton(model)
    rng = np.random.default_rng(4)
    q = rng.uniform(-1.5, 1.5, size=(1, len(sk.coordinate_names)))
    x = kinematics.forward_kinematics(sk, q).transforms[0]
    ex, ey, ez = np.eye(3)
    for i, tag in enumerate(EXACT):
        v = [q[0, sk.coordinate_index(f"b{i}_q{c}")] for c in range(EXACT[tag])]
        r, p = _expected(tag, v)
        xfm = _relative(sk, x, f"b{i}")
        assert np.abs(xfm[:3, :3] - r).max() < 1e-12 and np.abs(xfm[:3, 3] - p).max() < 1e-12, tag
    # The EllipsoidJoint at its defaults: body-fixed XYZ, the origin at (a n_x, b n_y, c n_z), n its z axis.
    assert [j.held for j in model.joints if j.child in ("ell", "scap")] == ["EllipsoidJoint", "ScapulothoracicJoint"]
    r = _rot(ex, ELLIPSOID_DEFAULTS[0]) @ _rot(ey, ELLIPSOID_DEFAULTS[1]) @ _rot(ez, ELLIPSOID_DEFAULTS[2])
    held = _relative(sk, kinematics.forward_kinematics(sk, kinematics.default_coordinates(sk, 1)).transforms[0], "ell")
    assert np.abs(held[:3, :3] - r).max() < 1e-12
    assert np.abs(held[:3, 3] - np.array(RADII) * r[:, 2]).max() < 1e-12


@pytest.mark.opensim
def test_every_joint_type_against_opensim(path):
    osim = opensim_or_skip()
    model = explorer.read_osim(path)
    sk = kinematics.skeleton(model)
    m = osim.Model(str(path))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    rng = np.random.default_rng(0)
    worst = 0.0
    for trial in range(8):
        q = kinematics.default_coordinates(sk, 1)
        if trial:  # the held joints' coordinates stay at their defaults: they are read there only
            moving = [k for k, c in enumerate(sk.coordinate_names) if not c.startswith(("ell", "scap"))]
            q[0, moving] = rng.uniform(-1.5, 1.5, len(moving))
        for name, v in zip(sk.coordinate_names, q[0]):
            cs.get(name).setValue(state, float(v), False)
        m.realizePosition(state)
        x = kinematics.forward_kinematics(sk, q).transforms[0]
        for b, body in enumerate(sk.bodies):
            t = m.getBodySet().get(body).getTransformInGround(state)
            r = np.array([[t.R().get(i, k) for k in range(3)] for i in range(3)])
            p = np.array([t.p()[k] for k in range(3)])
            worst = max(worst, np.abs(x[b, :3, :3] - r).max(), np.abs(x[b, :3, 3] - p).max())
    assert worst < 1e-12


@pytest.mark.parametrize("tag", ["ConstantCurvatureJoint", "CantileverFreeBeamJoint"])
def test_a_type_whose_kinematics_are_not_modelled_is_refused_in_one_line(tmp_path, tag):
    text = model_xml(extra_joint=_joint(tag, "odd", "lower", "extra", _coord("odd_q", 0))).replace(
        "</objects></BodySet>", _body("extra") + "</objects></BodySet>")
    p = tmp_path / "m.osim"
    p.write_text(text)
    with pytest.raises(ModelError) as e:
        explorer.read_osim(p)
    assert str(e.value).startswith(f"m.osim: {tag} 'odd': joint type {tag} is not supported") and "\n" not in str(e.value)


def test_the_tables_name_every_type_once():
    assert set(joints.EXACT) | joints.HELD | {"CustomJoint", "WeldJoint"} == joints.SUPPORTED
    assert not set(joints.EXACT) & joints.HELD


def test_a_held_joint_is_not_moved_silently(path):
    from explorer.errors import InputError

    model = explorer.read_osim(path)
    explorer.path_geometry(model, {"ell_q0": ELLIPSOID_DEFAULTS[0], "q2": 0.3})  # its default: fine
    with pytest.raises(InputError, match="coordinate 'scap_q3' of ScapulothoracicJoint 'js' is read only at its default"):
        explorer.path_geometry(model, {"scap_q3": [0.25, 0.5]})


def test_the_json_form_keeps_every_joint_type(path):
    from explorer.osim.json_form import from_json, to_json

    model = explorer.read_osim(path)
    again = from_json(to_json(model), "again.json")
    assert [j.held for j in again.joints] == [j.held for j in model.joints]
    sk, sk2 = kinematics.skeleton(model), kinematics.skeleton(again)
    q = np.random.default_rng(6).uniform(-1, 1, size=(4, len(sk.coordinate_names)))
    assert np.array_equal(kinematics.forward_kinematics(sk, q).transforms, kinematics.forward_kinematics(sk2, q).transforms)
