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
(a n_x, b n_y, c n_z), n its z axis), which no set of one-coordinate axes can say, and so does a
ScapulothoracicJoint (Simbody: an ellipsoid mobilizer in frames turned 90 deg about z, radii x and y
swapped, then a winging pin about an axis in the scapular plane): each is read at its coordinates'
default values, as constant axes, and marked `held` - exact for what `evaluate` does (every
coordinate outside the five sagittal ones at its default), and refused where the 4-link chain needs
it to move (sagittal_model). Any other type (ConstantCurvatureJoint, ...) is refused in one line:
where its child sits is not modelled.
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
HELD = {"EllipsoidJoint", "ScapulothoracicJoint"}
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
    if j.tag in HELD:
        need = 3 if j.tag == "EllipsoidJoint" else 4
        if len(coords) != need:
            article = "an" if j.tag[0] in "AEIOU" else "a"
            raise reader.fail(f"{where}: {article} {j.tag} needs exactly {need} coordinates, got {len(coords)}")
        q = np.array([coordinates[c].default for c in coords], float)
        if j.tag == "EllipsoidJoint":
            r, p = _ellipsoid(reader.floats(j, "radii_x_y_z", where, 3), q)
        else:
            r, p = _scapulothoracic(reader.floats(j, "thoracic_ellipsoid_radii_x_y_z", where, 3),
                                    reader.floats(j, "scapula_winging_axis_origin", where, 2),
                                    reader.number(j, "scapula_winging_axis_direction", where), q)
        return _constant_axes(r, p)
    raise reader.fail(f"{where}: joint type {j.tag} is not supported: where it puts its child is not modelled "
                      f"(read: CustomJoint, WeldJoint, {', '.join(sorted(EXACT))}; "
                      f"{', '.join(sorted(HELD))} at its defaults)")


def _rotation(axis, angle: float) -> np.ndarray:
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _body_fixed_xyz(angles: np.ndarray) -> np.ndarray:
    r = np.eye(3)
    for axis, a in zip(np.eye(3), angles):
        r = r @ _rotation(axis, a)
    return r


def _ellipsoid(radii: np.ndarray, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Simbody's Ellipsoid mobilizer: R body-fixed XYZ, the M origin at (a n_x, b n_y, c n_z), n = R's z axis."""
    r = _body_fixed_xyz(angles)
    return r, radii * r[:, 2]


def _scapulothoracic(radii, origin, direction: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """X_FM of OpenSim's ScapulothoracicJoint: T E T^-1 W, T a quarter turn about z (the ellipsoid's
    frames in the thorax and in the scapula's intermediate body), E the ellipsoid mobilizer (radii
    y, x, z) at abduction, elevation, upward rotation, W the winging rotation about the axis
    (-sin d, cos d, 0) through (origin x, origin y, 0)."""
    t = _rotation(np.array([0.0, 0.0, 1.0]), np.pi / 2)
    er, ep = _ellipsoid(np.array([radii[1], radii[0], radii[2]]), q[:3])
    wr = _rotation(np.array([-np.sin(direction), np.cos(direction), 0.0]), q[3])
    o = np.array([origin[0], origin[1], 0.0])
    wp = o - wr @ o
    r = t @ er @ t.T
    return r @ wr, t @ ep + r @ wp


def _constant_axes(r: np.ndarray, p: np.ndarray) -> tuple[TransformAxis, ...]:
    """A fixed transform (p in F, then R) as constant axes: one rotation about R's own axis, three translations."""
    from scipy.spatial.transform import Rotation

    rotvec = Rotation.from_matrix(r).as_rotvec()
    angle = float(np.linalg.norm(rotvec))
    axes = [TransformAxis("rotation1", None, rotvec / angle, fn.Constant(angle))] if angle > 0 else []
    axes += [TransformAxis(f"translation{i + 1}", None, axis, fn.Constant(float(p[i])))
             for i, axis in enumerate(np.eye(3)) if p[i] != 0.0]
    return tuple(axes)
