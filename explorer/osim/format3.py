"""OpenSim 3.x model files (format 30000) and 2.3-2.4's (20302, 20303: the same layout) rewritten in
place into the 4.x layout the reader reads, as OpenSim 4.6 converts them on load (its
updateFromXMLNode of Joint, Body, the path points):

- each Body's nested <Joint> moves to the model's JointSet: the parent is <parent_body>, the child the
  body it sits in; <location_in_parent>/<orientation_in_parent> become a PhysicalOffsetFrame on the
  parent ("<parent>_offset"), <location>/<orientation> one on the child ("<child>_offset");
  <CoordinateSet> becomes <coordinates>; a TransformAxis's <function> wrapper is dropped;
- the body named ground becomes <Ground> (its wrap objects stay where the reader sees them);
- <inertia_xx> ... <inertia_yz> become one <inertia> (xx yy zz xy xz yz; a missing one 1, 1, 1, 0, 0, 0);
- those frames' offsets and the inertia are rounded to 6 significant digits, because OpenSim writes
  them back as text with a C++ stream's default precision before it reads them (gait2392's knee in
  its tibia, -0.42506489 m, is -0.425065 m in OpenSim 4.6): the model read is the one OpenSim uses;
- a path point's <body> becomes <socket_parent_frame>, a conditional point's <coordinate> its
  <socket_coordinate>, a moving point's <x_coordinate> its <socket_x_coordinate>; a moving point's
  axis with no function is the Constant 0 (OpenSim 4's default, whatever <location> says);
- a constraint's <isDisabled>true is <isEnforced>false;
- the meshes of <VisibleObject> (<GeometrySet> of <DisplayGeometry>, or the older <geometry_files>)
  become <attached_geometry> Meshes, scaled by the product of their own and the object's factors;
  a mesh with an offset <transform> is left out (drawing only: no number depends on it).

A reversed joint (<reverse>true, which OpenSim turns into a joint the other way round) is refused in
one line. Files before format 20302 (OpenSim 1.x to 2.2: muscles without a GeometryPath) are refused
by the reader, and so are OpenSim 4.0 betas' layouts (30501-30516, joints with <connectors>). Old type
names (MuscleViaPoint, Schutte1993Muscle, ...) are renamed in a file of any version (RENAMED).
"""

from __future__ import annotations

from xml.etree.ElementTree import SubElement

import numpy as np

OLDEST = 20302  # OpenSim 2.3's format: the 3.x layout (before it, muscles had a MusclePointSet, not a GeometryPath)
_INERTIA = ("inertia_xx", "inertia_yy", "inertia_zz", "inertia_xy", "inertia_xz", "inertia_yz")


# OpenSim's old type names, read under their current ones in a file of any version (its renameType)
RENAMED = {"ActuatorSet": "ForceSet", "MuscleWrap": "PathWrap", "MuscleWrapSet": "PathWrapSet", "MusclePoint": "PathPoint",
           "MuscleViaPoint": "ConditionalPathPoint", "MovingMusclePoint": "MovingPathPoint", "MusclePointSet": "PathPointSet",
           "Schutte1993Muscle": "Schutte1993Muscle_Deprecated", "Delp1990Muscle": "Delp1990Muscle_Deprecated",
           "natCubicSpline": "NaturalCubicSpline"}


def rename_old_types(model_el) -> None:
    """Each element of an old type name renamed in place to its current one (RENAMED)."""
    for el in model_el.iter():
        if el.tag in RENAMED:
            el.tag = RENAMED[el.tag]


def _child(parent, tag: str, text: str | None = None):
    el = SubElement(parent, tag)
    el.text = text
    return el


def _text(el, tag: str, default: str) -> str:
    found = el.find(tag)
    text = (found.text or "").strip() if found is not None else ""
    return text or default


def _rename(el, old: str, new: str) -> None:
    for found in el.findall(old):
        found.tag = new


def upgrade(model_el, fail) -> None:
    """Rewrite a 3.x <Model> element in place into the 4.x layout; `fail(what)` makes the reader's error."""
    body_set = model_el.find("BodySet/objects")
    joint_set = model_el.find("JointSet/objects")
    if joint_set is None:
        holder = model_el.find("JointSet")
        joint_set = _child(holder if holder is not None else _child(model_el, "JointSet"), "objects")
    for body in list(body_set) if body_set is not None else []:
        if body.tag != "Body":
            continue
        name = body.get("name")
        if name == "ground":
            body_set.remove(body)
            ground = _child(model_el, "Ground")
            ground.set("name", "ground")
            for wraps in body.findall("WrapObjectSet"):
                ground.append(wraps)
            continue
        if body.find("inertia") is None:  # OpenSim's default where a component is missing: 1 1 1 0 0 0
            values = [_numbers(body, t, 1, f"Body {name!r}", fail, d)[0] for t, d in zip(_INERTIA, "111000")]
            _child(body, "inertia", _as_opensim_writes(values))
        for holder in body.findall("Joint"):
            for joint in list(holder):
                joint_set.append(_joint(joint, name, fail))
            body.remove(holder)
        _meshes(body, f"Body {name!r}", fail)
    for point in model_el.iter():
        if point.tag in ("PathPoint", "ConditionalPathPoint", "MovingPathPoint"):
            _path_point(point)
    for constraint in model_el.findall("ConstraintSet/objects/*"):
        if constraint.find("isEnforced") is None and _text(constraint, "isDisabled", "false").lower() == "true":
            _child(constraint, "isEnforced", "false")


def _joint(joint, child: str, fail):
    where = f"{joint.tag} {joint.get('name')!r}"
    if _text(joint, "reverse", "false").lower() == "true":
        raise fail(f"{where}: a reversed joint (<reverse>true) is not read")
    parent = _text(joint, "parent_body", "").rsplit("/", 1)[-1]
    if not parent:
        raise fail(f"{where}: missing <parent_body>")
    frames = _child(joint, "frames")
    for body, location, orientation in ((parent, "location_in_parent", "orientation_in_parent"),
                                        (child, "location", "orientation")):
        frame = _child(frames, "PhysicalOffsetFrame")
        frame.set("name", f"{body}_offset")
        _child(frame, "socket_parent", body if body == "ground" else f"/bodyset/{body}")
        for tag, source in (("translation", location), ("orientation", orientation)):
            _child(frame, tag, _as_opensim_writes(_numbers(joint, source, 3, where, fail, "0 0 0")))
    _child(joint, "socket_parent_frame", f"{parent}_offset")
    _child(joint, "socket_child_frame", f"{child}_offset")
    coordinates = _child(joint, "coordinates")
    for c in joint.findall("CoordinateSet/objects/Coordinate"):
        coordinates.append(c)
    for axis in joint.findall("SpatialTransform/TransformAxis"):
        for wrapper in axis.findall("function"):
            axis.remove(wrapper)
            for f in wrapper:
                axis.append(f)
    return joint


def _as_opensim_writes(values) -> str:
    """The numbers as OpenSim 4.6's conversion writes them back before reading (a C++ stream's
    default: 6 significant digits), so that the model read equals the one OpenSim uses."""
    return " ".join(f"{float(v):g}" for v in values)


def _path_point(point) -> None:
    _rename(point, "body", "socket_parent_frame")
    if point.tag == "ConditionalPathPoint":
        _rename(point, "coordinate", "socket_coordinate")
    if point.tag != "MovingPathPoint":
        return
    named = [_text(point, f"{a}_coordinate", "") for a in "xyz"]
    follows = next((c for c in named if c), "")
    for a, own in zip("xyz", named):
        _rename(point, f"{a}_coordinate", f"socket_{a}_coordinate")
        if point.find(f"{a}_location") is None:
            constant = _child(_child(point, f"{a}_location"), "Constant")
            _child(constant, "value", "0")
        if not own and follows:  # a constant axis: follows no coordinate, so any one will do
            _child(point, f"socket_{a}_coordinate", follows)


def _numbers(el, tag: str, n: int, where: str, fail, default: str) -> np.ndarray:
    raw = _text(el, tag, default)
    try:
        v = np.array([float(t) for t in raw.split()])
    except ValueError:
        raise fail(f"{where}: <{tag}> is not numeric: {raw[:40]!r}") from None
    if v.size != n or not np.all(np.isfinite(v)):
        raise fail(f"{where}: <{tag}> needs {n} finite numbers, got {raw[:40]!r}")
    return v


def _meshes(body, where: str, fail) -> None:
    visible = body.find("VisibleObject")
    if visible is None:
        return
    where = f"{where} <VisibleObject>"
    outer = _numbers(visible, "scale_factors", 3, where, fail, "1 1 1")
    attached = _child(body, "attached_geometry")
    found = [(g, _text(g, "geometry_file", "")) for g in visible.findall("GeometrySet/objects/DisplayGeometry")]
    found += [(None, f) for f in _text(visible, "geometry_files", "").split()]
    for geometry, file in found:
        if not file:
            continue
        scale = outer.copy()
        if geometry is not None:
            if np.any(_numbers(geometry, "transform", 6, where, fail, "0 0 0 0 0 0") != 0):
                continue
            scale = scale * _numbers(geometry, "scale_factors", 3, where, fail, "1 1 1")
        mesh = _child(attached, "Mesh")
        mesh.set("name", file)
        _child(mesh, "mesh_file", file)
        _child(mesh, "scale_factors", " ".join(repr(float(s)) for s in scale))
