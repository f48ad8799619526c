"""Muscle-path geometry at the coordinate level, for tools and tests.

    g = explorer.path_geometry(model, {"hip_flexion_r": q1, "knee_angle_r": q2})  # (N,) rad / m
    g.muscles                       # every muscle of the model, in file order
    g.lengths                       # (N, M) m, OpenSim's GeometryPath::getLength
    g.moment_arm("knee_angle_r")    # (N, M) m, OpenSim's computeMomentArm

Coordinates not given stay at their defaults; a coupled coordinate (the LaiUhlrich2022 patella's
`knee_angle_r_beta`) follows its CoordinateCouplerConstraint, and the moment arm about its
independent coordinate includes its share, as OpenSim's MomentArmSolver does. Over a wrapped path
the moment arm is the generalised force of a unit tension pulling at the tangent points held on
their wrap objects' bodies — OpenSim's definition, and the R the potentials need — not -dl/dq of
the lengths.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from explorer.errors import InputError
from explorer.osim.model import Model
from explorer.paths.distinct_poses import spanned_groups
from explorer.paths.kinematics import Poses, Skeleton, default_coordinates, enforce_couplers, forward_kinematics, skeleton, twist_columns
from explorer.paths.muscles import PathSet, Pull, moment_arms, path_set, pull


@dataclass(frozen=True)
class _Group:
    """Muscles spanning the same coordinates, evaluated once per distinct value of those."""

    members: list[int]
    inverse: np.ndarray  # (N,) the distinct posture of each row
    q: np.ndarray  # (U, C) the distinct postures
    ps: PathSet
    pull: Pull
    _poses: list = field(default_factory=list, repr=False)  # every independent coordinate's twist

    def twists(self, sk: Skeleton, wrt: tuple[str, ...]) -> Poses:
        """Poses with the twists of `wrt` and their coupled coordinates, from one kinematics pass
        over all independent coordinates (made at the first moment arm asked for)."""
        dependent = {k.dependent for k in sk.model.constraints}
        independent = tuple(c for c in sk.coordinate_names if c not in dependent)
        if not self._poses:
            self._poses.append(forward_kinematics(sk, self.q, independent))
        every, order = self._poses[0], twist_columns(sk, independent)
        cols = [order.index(c) for c in twist_columns(sk, wrt)]
        return Poses(every.transforms, every.angular[:, cols], every.linear[:, cols], every.moves[:, cols])


@dataclass(frozen=True, eq=False)
class PathGeometry:
    muscles: list[str]
    coordinate_names: tuple[str, ...]
    coordinates: np.ndarray  # (N, C) every coordinate's value, couplers applied
    lengths: np.ndarray  # (N, M) m
    _sk: Skeleton = field(repr=False)
    _groups: list = field(repr=False)
    _arms: dict = field(default_factory=dict, repr=False)

    def moment_arm(self, coordinate: str) -> np.ndarray:
        """(N, M) m about one independent coordinate (OpenSim's computeMomentArm)."""
        if coordinate not in self._arms:
            _check_independent(self._sk.model, coordinate)
            wrt = (coordinate,)
            out = np.empty_like(self.lengths)
            for g in self._groups:
                out[:, g.members] = moment_arms(self._sk, g.ps, g.pull, g.twists(self._sk, wrt), g.q, wrt)[g.inverse, :, 0]
            self._arms[coordinate] = out
        return self._arms[coordinate]

    def wraps_on_path(self, muscle: str) -> np.ndarray:
        """(N, W) bool: which of the muscle's active wrap objects (PathWrap order) its path touches."""
        i = self.muscles.index(muscle)
        g = next(g for g in self._groups if i in g.members)
        on = g.pull.on_path.get(g.members.index(i))
        return np.zeros((len(self.lengths), 0), bool) if on is None else on[g.inverse]


def _check_independent(model: Model, name: str) -> None:
    if name not in model.coordinates:
        raise InputError(f"{model.name}: no coordinate {name!r}")
    for k in model.constraints:
        if k.dependent == name:
            raise InputError(f"{model.name}: coordinate {name!r} follows {k.independent!r} "
                             f"(constraint {k.name!r}); give or ask about {k.independent!r}")


def coordinate_values(model: Model, values: dict) -> np.ndarray:
    """(N, C) every coordinate of the model: the given ones (arrays of N values or scalars, rad or
    m), the rest at their defaults, the coupled ones from their constraints."""
    sk = skeleton(model)
    if not isinstance(values, dict):
        raise InputError("coordinates must be a dict {name: values}")
    arrays = {}
    for name, v in values.items():
        _check_independent(model, name)
        try:
            a = np.asarray(v, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise InputError(f"coordinate {name!r}: values are not numbers") from None
        if not np.all(np.isfinite(a)):
            raise InputError(f"coordinate {name!r}: non-finite value")
        held = next((j for j in model.joints if j.held and name in j.coordinates), None)
        if held is not None and np.any(a != model.coordinates[name].default):
            raise InputError(f"{model.name}: coordinate {name!r} of {held.held} {held.name!r} is read only at its "
                             f"default ({model.coordinates[name].default:g}): where its child goes elsewhere is not modelled")
        arrays[name] = a
    sizes = {len(a) for a in arrays.values()} - {1}
    if len(sizes) > 1:
        raise InputError("coordinates have different numbers of values: "
                         + ", ".join(f"{k}={len(a)}" for k, a in arrays.items()))
    n = sizes.pop() if sizes else 1
    q = default_coordinates(sk, n)
    for name, a in arrays.items():
        q[:, sk.coordinate_index(name)] = a
    return enforce_couplers(sk, q)


def path_geometry(model: Model, coordinates: dict) -> PathGeometry:
    """Lengths and (on demand) moment arms of every muscle of `model` at N postures. Each group of
    muscles spanning the same coordinates is evaluated once per distinct value of those (a grid
    over hip and knee visits each knee angle once for the knee-only muscles)."""
    q = coordinate_values(model, coordinates)
    sk = skeleton(model)
    names = [m.name for m in model.muscles]
    lengths = np.empty((len(q), len(names)))
    groups = []
    for members, first, inverse in spanned_groups(sk, path_set(sk, names), q):
        qu = q[first]
        ps = path_set(sk, [names[i] for i in members])
        pl = pull(sk, ps, forward_kinematics(sk, qu).transforms, qu)
        lengths[:, members] = pl.lengths[inverse]
        groups.append(_Group(members, inverse, qu, ps, pl))
    return PathGeometry(names, sk.coordinate_names, q, lengths, sk, groups)
