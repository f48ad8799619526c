"""From postures to potentials: the paper's method end to end, batched over postures.

posture (degrees) -> the model's coordinates (Eqs. 17-20 with its signs, sagittal.py) -> body poses -> path lengths and moment
arms -> the 4-link model at that posture -> M, J, R -> M^-1 R and J M^-1 R.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Iterator

import numpy as np

from explorer.paths import distinct_poses
from explorer.paths import kinematics
from explorer.paths import muscles
from explorer.dynamics import planar
from explorer.dynamics import potentials
from explorer.dynamics import posture
from explorer.dynamics import sagittal_model as sagittal
from explorer.dynamics.contact import Contact
from explorer.errors import InputError
from explorer.osim.model import Model


# From this many postures on (a grid, not a trial), muscle geometry is computed per distinct joint
# pose: the same numbers, far fewer poses.
GROUPED_FROM = 1000


@dataclass(frozen=True)
class Options:
    pivot: str = "B"  # joint 0 on the floor: B (below the ankle), C (heel) or T (toe)
    bilateral: bool = False  # both legs move together: leg masses and inertias doubled
    welded_foot: bool = False  # no joint 0: a 3-DOF chain on a fixed foot

    def __post_init__(self):
        Contact(self.pivot, self.welded_foot)  # validates the pivot

    @property
    def contact(self) -> Contact:
        return Contact(self.pivot, self.welded_foot)


@dataclass(frozen=True, eq=False)
class Result:
    """Everything computed for N postures. Angles in degrees, lengths in m, potentials in m s^-2 N^-1."""

    options: Options
    postures: np.ndarray  # (N, 5) theta0..theta3, pelvic tilt
    opensim_angles: np.ndarray  # (N, 5) ankle, knee, hip, lumbar, pelvic tilt
    coordinates: np.ndarray  # (N, C) every model coordinate (rad, m), in `coordinate_names` order
    coordinate_names: tuple[str, ...]
    valid: np.ndarray  # (N,) lumbar flexion within the paper's 90 degrees
    out_of_range: np.ndarray  # (N, 5) bool per opensim_angles column: outside the model's range
    muscles: list[str]
    lengths: np.ndarray  # (N, M)
    moment_arms: np.ndarray  # (N, M, 4) about hip, knee, ankle, lumbar
    mass_matrix: np.ndarray  # (N, n, n), n = 4 (3 with the welded foot)
    com_jacobian: np.ndarray  # (N, 2, n)
    generalized_forces: np.ndarray  # (N, n, M) R
    joint_potentials: np.ndarray  # (N, n, M) M^-1 R, rad s^-2 N^-1
    task_potentials: np.ndarray  # (N, 2, M) J M^-1 R: row 0 progression, row 1 support
    com: np.ndarray  # (N, 2) whole-body COM, pivot at the origin
    foot_position: np.ndarray  # (N,) (x_A - x_COM) / leg length
    planar: planar.PlanarModel
    bodies: tuple[str, ...]
    body_transforms: np.ndarray  # (N, B, 4, 4) ground, pivot at the origin
    path_start: np.ndarray  # (M,) first path point of each muscle
    trunk: np.ndarray  # (M,) bool: acts inside the rigid HAT (zero potential by construction)
    # (skeleton, path set): what places the path points, computed on first access (`path_points`).
    path_source: tuple = field(default=(), repr=False)

    @cached_property
    def _path_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        sk, ps = self.path_source
        n = len(self.coordinates)
        poses = kinematics.Poses(self.body_transforms, np.zeros((n, 0, 3)), np.zeros((n, 0, 3)),
                                 np.zeros((len(sk.bodies), 0), bool))
        geom = muscles.muscle_geometry(sk, ps, poses, self.coordinates, ())
        return geom.points, geom.active, geom.wrapped_points

    @property
    def path_points(self) -> np.ndarray:
        """(N, P, 3) every muscle's path points in ground, pivot at the origin; an inactive point
        sits on the active point before it. Drawing only: computed on first access."""
        return self._path_geometry[0]

    @property
    def path_active(self) -> np.ndarray:
        """(N, P) bool: the path point is on the path at that posture."""
        return self._path_geometry[1]

    @property
    def drawn_paths(self) -> tuple[np.ndarray, np.ndarray]:
        """Every muscle's path as drawn: (N, S, 3) points in ground, pivot at the origin, and (M,)
        each muscle's first slot. A wrapping model's paths include the wrap tangent points where a
        wrap object is on the path; S is fixed per model, so an inactive point, an unused wrap slot
        or a muscle's trailing slots sit on a neighbour (zero-length segments). Drawing only."""
        points, _, wrapped = self._path_geometry
        if wrapped is None:
            return points, self.path_start
        return wrapped, self.path_source[1].extended_start

    def drawn_path(self, i: int, muscle: str) -> np.ndarray:
        """(K, 3) one muscle's drawn path at posture i (see `drawn_paths`), repeated points dropped."""
        points, start = self.drawn_paths
        m = self.muscles.index(muscle)
        end = start[m + 1] if m + 1 < len(start) else points.shape[1]
        p = points[i, start[m]:end]
        keep = np.ones(len(p), bool)
        keep[1:] = np.any(p[1:] != p[:-1], axis=1)
        return p[keep]

    @property
    def support(self) -> np.ndarray:
        """(N, M) vertical COM acceleration per newton."""
        return self.task_potentials[:, 1]

    @property
    def progression(self) -> np.ndarray:
        """(N, M) horizontal (anterior) COM acceleration per newton."""
        return self.task_potentials[:, 0]

    def muscle_path(self, i: int, muscle: str) -> np.ndarray:
        """(K, 3) the active path points of one muscle at posture i."""
        m = self.muscles.index(muscle)
        end = self.path_start[m + 1] if m + 1 < len(self.muscles) else self.path_points.shape[1]
        sl = slice(self.path_start[m], end)
        return self.path_points[i, sl][self.path_active[i, sl]]


def right_side_muscles(model: Model) -> list[str]:
    return [m.name for m in model.muscles if m.name.endswith("_r")]


@lru_cache(maxsize=16)
def _compiled(model: Model):
    sm = sagittal.sagittal_model(model)
    sk = kinematics.skeleton(model, sm.bodies)
    names = right_side_muscles(model)
    if not names:
        raise InputError(f"{model.name}: no right-side (*_r) muscles")
    ps = muscles.path_set(sk, names)
    mapping = sm.mapping
    cols = [sk.coordinate_index(c) for c in mapping.coordinates]
    ranges = np.array([model.coordinates[c].range for c in mapping.coordinates])
    # A trunk muscle's points are all on the HAT's bodies: it only spans the lumbar joint.
    hat = {sk.index(b) for b in sm.links[3]}
    trunk = np.array([set(ps.body[ps.start[m]:(ps.start[m + 1] if m + 1 < len(names) else len(ps.body))]) <= hat
                      for m in range(len(names))])
    # Moment arms about hip, knee, ankle, lumbar (muscles.MOMENT_ARM_COORDINATES' order).
    wrt = tuple(mapping.coordinates[i] for i in (2, 1, 0, 3))
    return sk, ps, cols, ranges, trunk, planar.foot_landmarks(model), sm, wrt


def evaluate(model: Model, postures, pivot: str = "B", bilateral: bool = False, welded_foot: bool = False,
             options: Options | None = None, paths: bool = True) -> Result:
    """Potentials of every right-side muscle at N postures ((N, 4) theta1..3 + pelvic tilt, or
    (N, 5) with theta0 first; degrees). The muscle path points (drawing only) are computed on
    first access of `Result.path_points`; `paths` is accepted for compatibility and changes nothing."""
    opts = options or Options(pivot, bilateral, welded_foot)
    sk, ps, cols, ranges, trunk, landmarks, sm, wrt = _compiled(model)
    mapping = sm.mapping
    p = posture.as_postures(postures)
    angles, ankle_rates = sagittal.coordinates_and_ankle_rates(sm, p)
    n = len(p)
    q = kinematics.default_coordinates(sk, n)
    q[:, cols] = np.radians(angles)
    q = kinematics.enforce_couplers(sk, q)  # the patella follows the knee
    points = None
    if n < GROUPED_FROM:
        poses = kinematics.forward_kinematics(sk, q, wrt)
        geom = muscles.muscle_geometry(sk, ps, poses, q, wrt)
        lengths, arms, points, active, wrapped = geom.lengths, geom.moment_arms, geom.points, geom.active, geom.wrapped_points
    else:  # many postures: each muscle once per distinct pose of the joints it crosses
        poses = distinct_poses.forward_kinematics_distinct(sk, q)
        lengths, arms = distinct_poses.lengths_and_moment_arms(sk, ps, q, wrt)
    pm = planar.planar_model(sk, poses, landmarks, opts.contact, opts.bilateral)
    jv = planar.link_com_jacobians(pm)
    mm = planar.mass_matrix(pm, jv)
    jac = planar.com_jacobian(pm, jv)
    r = potentials.generalized_forces(arms, opts.contact, mapping.signs, ankle_rates)
    # Place the model as OpenSim would with pelvis_tx/ty moved so that the pivot sits at the origin.
    shift3 = np.concatenate([pm.shift, np.zeros((n, 1))], axis=1)
    transforms = poses.transforms  # this call's own array, no longer needed unshifted: shifted in place
    transforms[..., :3, 3] += shift3[:, None]
    for c, k in (("pelvis_tx", 0), ("pelvis_ty", 1)):
        if c in sk.coordinate_names:
            q[:, sk.coordinate_index(c)] += pm.shift[:, k]
    jp = potentials.joint_potentials(mm, r)
    rad = np.radians(angles)
    # 1e-6 rad of slack: the files store 120 deg as 2.0943951, a hair under the exact value.
    out = (rad < ranges[:, 0] - 1e-6) | (rad > ranges[:, 1] + 1e-6)
    res = Result(
        options=opts, postures=p, opensim_angles=angles, coordinates=q, coordinate_names=sk.coordinate_names,
        valid=posture.satisfies_constraint(angles, mapping), out_of_range=out, muscles=list(ps.names),
        lengths=lengths, moment_arms=arms, mass_matrix=mm, com_jacobian=jac,
        generalized_forces=r, joint_potentials=jp, task_potentials=potentials.task_potentials(jac, jp),
        com=planar.whole_body_com(pm), foot_position=planar.foot_position(pm), planar=pm, bodies=sk.bodies,
        body_transforms=transforms, path_start=ps.start, trunk=trunk, path_source=(sk, ps),
    )
    if points is not None:  # a by-product of the direct computation: kept, not recomputed
        res.__dict__["_path_geometry"] = (points + shift3[:, None], active,
                                          None if wrapped is None else wrapped + shift3[:, None])
    return res


def evaluate_batches(model: Model, postures, chunk: int = 10_000, pivot: str = "B", bilateral: bool = False,
                     welded_foot: bool = False, options: Options | None = None) -> Iterator[Result]:
    """`evaluate` over any number of postures in bounded memory: an iterator of Results of at most
    `chunk` postures each, in order. `postures` is an (N, 4) or (N, 5) array-like, or an iterable
    of such arrays (e.g. `grid.grid_chunks(1.0)`), each split into chunks as needed."""
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise InputError(f"chunk {chunk!r}: use a whole number of postures, 1 or more")
    opts = options or Options(pivot, bilateral, welded_foot)
    if isinstance(postures, np.ndarray) or (isinstance(postures, (list, tuple)) and postures
                                            and not (isinstance(postures[0], np.ndarray) and postures[0].ndim == 2)):
        blocks = [posture.as_postures(postures)]  # one array-like of postures (rows may be arrays)
    else:
        blocks = postures
    for block in blocks:
        block = posture.as_postures(block)
        for start in range(0, len(block), chunk):
            yield evaluate(model, block[start:start + chunk], options=opts)
