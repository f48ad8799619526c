"""OpenSim's joint types as the transform axes of the CustomJoint that moves its child the same way.

Every joint OpenSim 4.x writes whose mobilizer is a sequence of rotations about fixed axes and
translations along them is read exactly, at any coordinate value (OpenSim's Coord enums and
Simbody's mobilizers; checked live against OpenSim 4.6 in tests):
- PinJoint: rotation about z; SliderJoint: translation along x;
- UniversalJoint: about x, then about the new y (body-fixed X-Y);
- GimbalJoint, BallJoint: body-fixed X-Y-Z (a BallJoint's coordinates are those angles in OpenSim,
  whichever way Simbody stores the rotation);
- FreeJoint: body-fixed X-Y-Z, then translations x, y, z in the parent frame;
- PlanarJoint: rotation about z, translations x, y in the parent frame;
- WeldJoint: none.
An EllipsoidJoint couples its translation to all three angles (the child's origin at
(a n_x, b n_y, c n_z), n its z axis), which no set of one-coordinate axes can say: it is read at its
coordinates' default values, as constant axes, and marked `held` - exact for what `evaluate` does
(every coordinate outside the five sagittal ones at its default), and refused where the 4-link chain
needs it to move (sagittal_model). Any other type (ScapulothoracicJoint, ConstantCurvatureJoint, ...)
is refused in one line: where its child sits is not modelled.
"""

from __future__ import annotations

import numpy as np

from explorer.osim import functions as fn
from explorer.osim.model import TransformAxis

_X, _Y, _Z = np.eye(3)
_XYZ = (("rotation1", _X), ("rotation2", _Y), ("rotation3", _Z))
# joint type -> (transform axis name, unit axis) of each coordinate, in the file's coordinate order
EXACT = {
    "PinJoint": (("rotation1", _Z),),
    "SliderJoint": (("translation1", _X),),
    "UniversalJoint": (("rotation1", _X), ("rotation2", _Y)),
    "GimbalJoint": _XYZ,
    "BallJoint": _XYZ,
    "FreeJoint": _XYZ + (("translation1", _X), ("translation2", _Y), ("translation3", _Z)),
    "PlanarJoint": (("rotation1", _Z), ("translation1", _X), ("translation2", _Y)),
}
HELD = {"EllipsoidJoint"}
SUPPORTED = {"CustomJoint", "WeldJoint"} | set(EXACT) | HELD


def fixed_axes(reader, j, where: str, coords: list[str], coordinates: dict) -> tuple[TransformAxis, ...]:
    """The transform axes of a joint that is not a CustomJoint."""
    if j.tag == "WeldJoint":
        return ()
    if j.tag in EXACT:
        spec = EXACT[j.tag]
        if len(coords) != len(spec):
            raise reader.fail(f"{where}: a {j.tag} needs exactly {len(spec)} coordinate(s), got {len(coords)}")
        return tuple(TransformAxis(name, c, axis, fn.LinearFunction(1.0, 0.0)) for (name, axis), c in zip(spec, coords))
    if j.tag == "EllipsoidJoint":
        if len(coords) != 3:
            raise reader.fail(f"{where}: an EllipsoidJoint needs exactly 3 coordinates, got {len(coords)}")
        radii = reader.floats(j, "radii_x_y_z", where, 3)
        angles = np.array([coordinates[c].default for c in coords], float)
        n = _body_fixed_xyz(angles)[:, 2]
        axes = [TransformAxis(name, None, axis, fn.Constant(float(a))) for (name, axis), a in zip(_XYZ, angles)]
        axes += [TransformAxis(f"translation{i + 1}", None, axis, fn.Constant(float(radii[i] * n[i])))
                 for i, axis in enumerate(np.eye(3))]
        return tuple(a for a in axes if a.function.value != 0.0)
    raise reader.fail(f"{where}: joint type {j.tag} is not supported: where it puts its child is not modelled "
                      f"(read: CustomJoint, WeldJoint, {', '.join(sorted(EXACT))}; {', '.join(sorted(HELD))} at its defaults)")


def _body_fixed_xyz(angles: np.ndarray) -> np.ndarray:
    r = np.eye(3)
    for axis, a in zip(np.eye(3), angles):
        k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
        r = r @ (np.eye(3) + np.sin(a) * k + (1.0 - np.cos(a)) * (k @ k))
    return r
