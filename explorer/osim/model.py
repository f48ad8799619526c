"""An OpenSim model (.osim, format 40000) as plain dataclasses, and where the bundled ones are.

Only what the potentials need is kept: bodies (inertia, meshes, wrap cylinders), joints (each
type as the transform axes of a CustomJoint, `joints`), coordinates, coordinate couplers, and each
muscle's path (points and the wrap objects it wraps over) and parameters. Reading: `reader` (an .osim file, anything
that would change a number and is not modelled refused by name) and `json_form` (the bundled
converted form); both end in `validation.validate`. `loading.load_model` picks one by name or path.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Mesh:
    file: str
    scale: tuple[float, float, float]


@dataclass(frozen=True)
class WrapCylinder:
    """OpenSim's WrapCylinder: an infinite-length cylinder of `radius` about the z axis of its own
    frame (placed in its body by `translation` and the XYZ body-fixed `rotation`); `length` is
    drawn, not used for wrapping. `quadrant` ("all", "+x", "-y", ...) restricts the side."""

    name: str
    body: str
    radius: float  # m
    length: float  # m
    quadrant: str
    translation: np.ndarray  # (3,) m, body frame
    rotation: np.ndarray  # (3,) rad, XYZ body-fixed
    active: bool = True


@dataclass(frozen=True)
class Body:
    name: str
    mass: float  # kg
    mass_center: np.ndarray  # (3,) m, body frame
    inertia: np.ndarray  # (3, 3) kg m^2 about the mass centre, body axes
    meshes: tuple[Mesh, ...] = ()
    wrap_objects: tuple[WrapCylinder, ...] = ()


@dataclass(frozen=True)
class Coordinate:
    name: str
    default: float  # rad or m
    range: tuple[float, float]
    locked: bool = False
    rotational: bool = True


@dataclass(frozen=True)
class TransformAxis:
    """One of a CustomJoint's six axes: angle or displacement f(q) along `axis`."""

    name: str  # rotation1..3, translation1..3
    coordinate: str | None  # None: a constant
    axis: np.ndarray  # (3,) unit
    function: object


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str  # body name, or "ground"
    child: str
    # Offset frames: translation (m) and XYZ body-fixed orientation (rad) in parent / child body.
    parent_offset: np.ndarray
    parent_orientation: np.ndarray
    child_offset: np.ndarray
    child_orientation: np.ndarray
    coordinates: tuple[str, ...]
    axes: tuple[TransformAxis, ...]  # rotations first, then translations, in file order
    # the OpenSim joint type where it is read only at its coordinates' defaults (explorer.osim.joints.HELD), else None
    held: str | None = None


@dataclass(frozen=True)
class PathPoint:
    name: str
    body: str
    location: np.ndarray  # (3,) m, body frame (for a moving point: value at the default pose)
    # ConditionalPathPoint: active while coordinate is within [lo, hi] (rad)
    condition: tuple[str, float, float] | None = None
    # MovingPathPoint: ((coordinate, function) for x, y, z)
    moving: tuple | None = None


@dataclass(frozen=True)
class PathWrap:
    """One entry of a path's PathWrapSet, applied in file order."""

    wrap_object: str  # name of a wrap object on some body
    method: str  # "hybrid", "midpoint" or "axial" (ellipsoids only; a cylinder ignores it)
    range: tuple[int, int] = (-1, -1)  # 1-based first/last path point considered; < 1: the ends


@dataclass(frozen=True)
class ActiveForceLength:
    """Millard 2012's ActiveForceLengthCurve parameters (OpenSim's defaults where absent)."""

    min_norm_active_fiber_length: float = 0.4441
    transition_norm_fiber_length: float = 0.73
    max_norm_active_fiber_length: float = 1.8123
    shallow_ascending_slope: float = 0.8616
    minimum_value: float = 0.1


@dataclass(frozen=True)
class Muscle:
    name: str
    max_isometric_force: float  # N
    optimal_fiber_length: float  # m
    tendon_slack_length: float  # m
    pennation_angle: float  # rad, at optimal fibre length
    points: tuple[PathPoint, ...]
    kind: str = "Thelen2003Muscle"  # the OpenSim muscle class
    k_shape_active: float = 0.45  # Thelen 2003 active force-length width (KshapeActive)
    wraps: tuple[PathWrap, ...] = ()
    active_force_length: ActiveForceLength | None = None  # Millard2012 muscles only
    # Every other numeric scalar of the muscle element and its curves, as (name, value); a curve's
    # as "CurveTag.name" (e.g. "FiberForceLengthCurve.strain_at_one_norm_force").
    parameters: tuple[tuple[str, float], ...] = ()

    def parameter(self, name: str, default: float | None = None) -> float:
        for k, v in self.parameters:
            if k == name:
                return v
        if default is None:
            raise KeyError(f"{self.name}: no parameter {name!r}")
        return default


@dataclass(frozen=True)
class CoordinateCoupler:
    """CoordinateCouplerConstraint: q_dependent = scale_factor * f(q_independent)."""

    name: str
    dependent: str
    independent: str
    function: object
    scale_factor: float = 1.0

    def value(self, q):
        return self.scale_factor * self.function(q)

    def derivative(self, q):
        return self.scale_factor * self.function.derivative(q)


@dataclass(frozen=True, eq=False)  # identity hash: compiled forms are cached per loaded model
class Model:
    name: str
    source: str
    bodies: dict[str, Body]
    joints: tuple[Joint, ...]  # topological order: each parent placed before its child
    coordinates: dict[str, Coordinate]
    muscles: tuple[Muscle, ...]
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, -9.80665, 0.0]))
    constraints: tuple[CoordinateCoupler, ...] = ()  # enforced couplers, in file order
    # path forces that are not muscles ("PathActuator 'assist'", ligaments, springs): read past, as a
    # coordinate actuator is; no potential of theirs is computed, and no muscle's depends on them
    ignored_forces: tuple[str, ...] = ()
    # the .osim bytes it was read from, kept only when that file is gone (an upload, explorer.app.uploads): what
    # needs the file again (the 3D check hands it to OpenSim) writes them out for the moment it reads them
    osim_bytes: bytes | None = field(default=None, repr=False)

    @property
    def label(self) -> str:
        """The model's name and the file it was read from, for a refusal: "name (file.osim)"."""
        file = str(self.source).replace("\\", "/").rsplit("/", 1)[-1]
        return f"{self.name} ({file})" if file and file != self.name else self.name

    def muscle(self, name: str) -> Muscle:
        for m in self.muscles:
            if m.name == name:
                return m
        raise KeyError(name)

    def wrap_object(self, name: str) -> WrapCylinder:
        for b in self.bodies.values():
            for w in b.wrap_objects:
                if w.name == name:
                    return w
        raise KeyError(name)
