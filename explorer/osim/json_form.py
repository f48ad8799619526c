"""The bundled JSON form of a model: the same dataclasses, so both forms give identical numbers."""

from __future__ import annotations

from dataclasses import astuple
from pathlib import Path

import numpy as np

from explorer.errors import ModelError
from explorer.osim import functions as fn
from explorer.osim.model import (
    ActiveForceLength,
    Body,
    Coordinate,
    CoordinateCoupler,
    Joint,
    Mesh,
    Model,
    Muscle,
    PathPoint,
    PathWrap,
    TransformAxis,
    WrapCylinder,
)
from explorer.osim.validation import validate


def _arr(v):
    return np.asarray(v, dtype=float)


def _direction(v):
    """A joint axis as the .osim reader keeps it, a unit vector: a file's [0, 0, 2] or [-1e308, 0, 0] (whose norm
    would overflow) is its direction. A unit axis, as to_json writes it, is kept bit for bit; a zero, non-finite
    or malformed one is left for `validate` to refuse by name (its check for a zero axis included)."""
    a = _arr(v)
    largest = float(np.abs(a).max()) if a.ndim == 1 and a.size else 0.0
    if not np.isfinite(largest) or largest == 0:
        return a
    if 1e-100 < largest < 1e100 and abs(float(np.linalg.norm(a)) - 1.0) <= 1e-12:
        return a
    a = a / largest  # its largest component 1: the norm neither overflows nor underflows
    return a / np.linalg.norm(a)


def to_json(model: Model) -> dict:
    def axis(a: TransformAxis):
        return {"name": a.name, "coordinate": a.coordinate, "axis": a.axis.tolist(), "function": fn.to_dict(a.function)}

    def point(p: PathPoint):
        d = {"name": p.name, "body": p.body, "location": p.location.tolist()}
        if p.condition:
            d["condition"] = list(p.condition)
        if p.moving:
            d["moving"] = [[c, fn.to_dict(f)] for c, f in p.moving]
        return d

    def wrap(w: WrapCylinder):
        return {"name": w.name, "radius": w.radius, "length": w.length, "quadrant": w.quadrant,
                "translation": w.translation.tolist(), "rotation": w.rotation.tolist(), "active": w.active}

    return {
        "format": "explorer-model/1",
        "credit": "Derived from Delp et al., OpenSim gait2354/gait2392 models, CC BY 3.0",
        "name": model.name,
        "source": Path(model.source).name,
        "gravity": model.gravity.tolist(),
        "bodies": [{"name": b.name, "mass": b.mass, "mass_center": b.mass_center.tolist(), "inertia": b.inertia.tolist(),
                    "meshes": [[m.file, list(m.scale)] for m in b.meshes],
                    "wrap_objects": [wrap(w) for w in b.wrap_objects]} for b in model.bodies.values()],
        "coordinates": [{"name": c.name, "default": c.default, "range": list(c.range), "locked": c.locked,
                         "rotational": c.rotational} for c in model.coordinates.values()],
        "joints": [{"name": j.name, "parent": j.parent, "child": j.child, "parent_offset": j.parent_offset.tolist(),
                    "parent_orientation": j.parent_orientation.tolist(), "child_offset": j.child_offset.tolist(),
                    "child_orientation": j.child_orientation.tolist(), "coordinates": list(j.coordinates),
                    "axes": [axis(a) for a in j.axes], **({"held": j.held} if j.held else {})} for j in model.joints],
        "muscles": [{"name": m.name, "max_isometric_force": m.max_isometric_force,
                     "optimal_fiber_length": m.optimal_fiber_length, "tendon_slack_length": m.tendon_slack_length,
                     "pennation_angle": m.pennation_angle, "points": [point(p) for p in m.points],
                     "kind": m.kind, "k_shape_active": m.k_shape_active,
                     "wraps": [[w.wrap_object, w.method, list(w.range)] for w in m.wraps],
                     "active_force_length": None if m.active_force_length is None else list(astuple(m.active_force_length)),
                     "parameters": [list(kv) for kv in m.parameters]} for m in model.muscles],
        "constraints": [{"name": k.name, "dependent": k.dependent, "independent": k.independent,
                         "function": fn.to_dict(k.function), "scale_factor": k.scale_factor} for k in model.constraints],
    }


def from_json(d: dict, source: str) -> Model:
    if d.get("format") != "explorer-model/1":
        raise ModelError(f"{Path(source).name}: not an explorer model file (format {d.get('format')!r})")
    def wraps(b):
        return tuple(WrapCylinder(w["name"], b["name"], w["radius"], w["length"], w["quadrant"], _arr(w["translation"]),
                                  _arr(w["rotation"]), w["active"]) for w in b.get("wrap_objects", ()))

    bodies = {b["name"]: Body(b["name"], b["mass"], _arr(b["mass_center"]), _arr(b["inertia"]),
                              tuple(Mesh(f, tuple(s)) for f, s in b["meshes"]), wraps(b)) for b in d["bodies"]}
    coords = {c["name"]: Coordinate(c["name"], c["default"], tuple(c["range"]), c["locked"], c["rotational"])
              for c in d["coordinates"]}
    joints = tuple(Joint(j["name"], j["parent"], j["child"], _arr(j["parent_offset"]), _arr(j["parent_orientation"]),
                         _arr(j["child_offset"]), _arr(j["child_orientation"]), tuple(j["coordinates"]),
                         tuple(TransformAxis(a["name"], a["coordinate"], _direction(a["axis"]), fn.from_dict(a["function"]))
                               for a in j["axes"]), j.get("held")) for j in d["joints"])

    def point(p):
        return PathPoint(p["name"], p["body"], _arr(p["location"]),
                         condition=tuple(p["condition"]) if "condition" in p else None,
                         moving=tuple((c, fn.from_dict(f)) for c, f in p["moving"]) if "moving" in p else None)

    muscles = tuple(Muscle(m["name"], m["max_isometric_force"], m["optimal_fiber_length"], m["tendon_slack_length"],
                           m["pennation_angle"], tuple(point(p) for p in m["points"]), m.get("kind", "Thelen2003Muscle"),
                           m.get("k_shape_active", 0.45),
                           tuple(PathWrap(o, meth, tuple(r)) for o, meth, r in m.get("wraps", ())),
                           None if m.get("active_force_length") is None else ActiveForceLength(*m["active_force_length"]),
                           tuple((k, float(v)) for k, v in m.get("parameters", ()))) for m in d["muscles"])
    constraints = tuple(CoordinateCoupler(k["name"], k["dependent"], k["independent"], fn.from_dict(k["function"]),
                                          k["scale_factor"]) for k in d.get("constraints", ()))
    return validate(Model(d["name"], source, bodies, joints, coords, muscles, _arr(d["gravity"]), constraints))
