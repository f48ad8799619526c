"""A small hand-written .osim that exercises what the bundled models do not: PinJoint, WeldJoint,
offset frames with orientations, MultiplierFunction, PiecewiseLinearFunction, NaturalCubicSpline,
and a muscle with conditional and moving points."""

SPLINE_X = "-2 -1 -0.3 0.4 1.2 2"
SPLINE_Y = "0.01 0.03 0.02 -0.01 0.015 0.04"


def body(name, mass, com, inertia):
    return f"""<Body name="{name}"><mass>{mass}</mass><mass_center>{com}</mass_center><inertia>{inertia}</inertia>
<attached_geometry /></Body>"""


def frames(parent, pt, po, child, ct, co):
    return f"""<frames>
<PhysicalOffsetFrame name="{parent}_offset"><socket_parent>/{'bodyset/' if parent != 'ground' else ''}{parent}</socket_parent>
<translation>{pt}</translation><orientation>{po}</orientation></PhysicalOffsetFrame>
<PhysicalOffsetFrame name="{child}_offset"><socket_parent>/bodyset/{child}</socket_parent>
<translation>{ct}</translation><orientation>{co}</orientation></PhysicalOffsetFrame></frames>
<socket_parent_frame>{parent}_offset</socket_parent_frame><socket_child_frame>{child}_offset</socket_child_frame>"""


def axis(name, coord, ax, function):
    return f"<TransformAxis name=\"{name}\"><coordinates>{coord}</coordinates><axis>{ax}</axis>{function}</TransformAxis>"


ZERO = "<Constant name=\"function\"><value>0</value></Constant>"


def model_xml(extra_joint: str = "", body_extra: str = "", wrap: str = "") -> str:
    custom = "".join([
        axis("rotation1", "q2", "0.2 0.1 0.97",
             f"<MultiplierFunction name=\"function\"><function><SimmSpline><x>{SPLINE_X}</x><y>{SPLINE_Y.replace('0.0', '1.')}</y></SimmSpline></function><scale>0.8</scale></MultiplierFunction>"),
        axis("rotation2", "q3", "1 0 0", "<LinearFunction name=\"function\"><coefficients>1 0</coefficients></LinearFunction>"),
        axis("rotation3", "", "0 1 0", ZERO),
        axis("translation1", "q2", "1 0 0", f"<PiecewiseLinearFunction name=\"function\"><x>{SPLINE_X}</x><y>{SPLINE_Y}</y></PiecewiseLinearFunction>"),
        axis("translation2", "q2", "0 1 0", f"<NaturalCubicSpline name=\"function\"><x>{SPLINE_X}</x><y>{SPLINE_Y}</y></NaturalCubicSpline>"),
        axis("translation3", "", "0 0 1", "<Constant name=\"function\"><value>0.01</value></Constant>"),
    ])
    coord = lambda n, d: f"<Coordinate name=\"{n}\"><default_value>{d}</default_value><range>-2 2</range></Coordinate>"
    return f"""<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000"><Model name="synthetic">
<gravity>0 -9.80665 0</gravity>
<BodySet name="bodyset"><objects>
{body("upper", 3.0, "0.01 -0.2 0.02", "0.1 0.05 0.09 0.001 -0.002 0.003")}
{body("lower", 2.0, "-0.01 -0.15 0", "0.05 0.01 0.04 0 0 0")}
{body("tip", 0.5, "0.05 0 0.01", "0.002 0.003 0.004 0 0 0")}
</objects></BodySet>
<JointSet name="jointset"><objects>
<PinJoint name="pin">{frames("ground", "0.1 1.0 0", "0.1 -0.2 0.3", "upper", "0 0.05 0", "0 0 0.2")}
<coordinates>{coord("q1", 0.1)}</coordinates></PinJoint>
<CustomJoint name="custom">{frames("upper", "0.02 -0.4 0.01", "0 0.1 0", "lower", "0 0.02 0", "0.05 0 0")}
<coordinates>{coord("q2", -0.5)}{coord("q3", 0.0)}</coordinates><SpatialTransform>{custom}</SpatialTransform></CustomJoint>
<WeldJoint name="weld">{frames("lower", "0.03 -0.38 0", "0 0 -0.4", "tip", "0 0 0", "0 0 0")}</WeldJoint>
{extra_joint}
</objects></JointSet>
<ForceSet name="forceset"><objects>
<Thelen2003Muscle name="m1_r"><GeometryPath name="geometrypath"><PathPointSet><objects>
<PathPoint name="p1"><socket_parent_frame>/bodyset/upper</socket_parent_frame><location>0.03 -0.05 0.01</location></PathPoint>
<ConditionalPathPoint name="p2"><socket_parent_frame>/bodyset/upper</socket_parent_frame><location>0.04 -0.35 0.0</location>
<socket_coordinate>/jointset/custom/q2</socket_coordinate><range>-2 -0.2</range></ConditionalPathPoint>
<MovingPathPoint name="p3"><socket_parent_frame>/bodyset/lower</socket_parent_frame>
<socket_x_coordinate>/jointset/custom/q2</socket_x_coordinate><socket_y_coordinate>/jointset/custom/q2</socket_y_coordinate>
<socket_z_coordinate>/jointset/custom/q2</socket_z_coordinate>
<x_location><SimmSpline><x>{SPLINE_X}</x><y>{SPLINE_Y}</y></SimmSpline></x_location>
<y_location><LinearFunction><coefficients>0.02 -0.05</coefficients></LinearFunction></y_location>
<z_location><Constant><value>0.005</value></Constant></z_location></MovingPathPoint>
<PathPoint name="p4"><socket_parent_frame>/bodyset/tip</socket_parent_frame><location>0.06 0.0 0.0</location></PathPoint>
</objects></PathPointSet>{wrap}</GeometryPath>
<max_isometric_force>1000</max_isometric_force><optimal_fiber_length>0.1</optimal_fiber_length>
<tendon_slack_length>0.2</tendon_slack_length><pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>
</Thelen2003Muscle></objects></ForceSet>
</Model></OpenSimDocument>
"""
