"""From postures to potentials: the paper's method end to end, batched over postures.

posture (degrees) -> the model's coordinates (Eqs. 17-20 with its signs, sagittal.py) -> body poses -> path lengths and moment
arms -> the 4-link model at that posture -> M, J, R -> M^-1 R and J M^-1 R.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from explorer.dynamics import planar, posture, potentials
from explorer.dynamics import sagittal_model as sagittal
from explorer.dynamics.compiled_model import CompiledModel, as_compiled, right_side_muscles  # noqa: F401
from explorer.dynamics.contact import Contact
from explorer.errors import InputError
from explorer.memo import per_instance
from explorer.osim.model import Model
from explorer.paths import distinct_poses, kinematics, muscles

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
    body_poses: distinct_poses.PosePool = field(repr=False)  # the body transforms as OpenSim places them (body_transforms)
    path_start: np.ndarray  # (M,) first path point of each muscle
    trunk: np.ndarray  # (M,) bool: acts inside the rigid HAT (zero potential by construction)
    compiled: CompiledModel = field(repr=False)  # what computed it (the model, its skeleton and paths)
    # (points, active, wrapped points) in ground when the direct computation placed them on the way (fewer
    # than GROUPED_FROM postures), else None: drawing data (explorer.figures.muscle_paths), not physics
    placed_paths: tuple | None = field(default=None, repr=False)

    @property
    def path_points(self) -> np.ndarray:
        """(N, P, 3) every muscle's path points in ground, pivot at the origin (`path_geometry`; drawing only)."""
        return path_geometry(self)[0]

    @property
    def path_active(self) -> np.ndarray:
        """(N, P) bool: the path point is on the path at that posture (`path_geometry`; drawing only)."""
        return path_geometry(self)[1]

    @property
    def body_transforms(self) -> np.ndarray:
        """(N, B, 4, 4) body to ground, pivot at the origin (gathered from `body_poses` on first use; drawing)."""
        return _shifted_transforms(self)

    @property
    def support(self) -> np.ndarray:
        """(N, M) vertical COM acceleration per newton."""
        return self.task_potentials[:, 1]

    @property
    def progression(self) -> np.ndarray:
        """(N, M) horizontal (anterior) COM acceleration per newton."""
        return self.task_potentials[:, 0]


@per_instance
def _shifted_transforms(res: Result) -> np.ndarray:
    x = res.body_poses.transforms()
    x[..., :2, 3] += res.planar.shift[:, None]
    return x


@per_instance
def path_geometry(res: Result) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(points (N, P, 3), active (N, P), wrapped points (N, S, 3) or None): every muscle's path at each
    posture, in ground, pivot at the origin; from the Result's body poses on first use (or as the direct
    computation placed them) and kept on the Result. Drawing data: explorer.figures.muscle_paths draws it."""
    if res.placed_paths is not None:
        return res.placed_paths
    sk, ps = res.compiled.skeleton, res.compiled.paths
    n = len(res.coordinates)
    poses = kinematics.Poses(res.body_transforms, np.zeros((n, 0, 3)), np.zeros((n, 0, 3)),
                             np.zeros((len(sk.bodies), 0), bool))
    geom = muscles.muscle_geometry(sk, ps, poses, res.coordinates, ())
    return geom.points, geom.active, geom.wrapped_points


def evaluate(model: Model | CompiledModel, postures, pivot: str = "B", bilateral: bool = False,
             welded_foot: bool = False, options: Options | None = None, paths: bool = True) -> Result:
    """Potentials of every right-side muscle at N postures ((N, 4) theta1..3 + pelvic tilt, or
    (N, 5) with theta0 first; degrees), for a Model or its CompiledModel. The muscle path points
    (drawing only) are explorer.figures.muscle_paths'; `paths` is accepted for compatibility and
    changes nothing."""
    opts = options or Options(pivot, bilateral, welded_foot)
    cm = as_compiled(model)
    sk, ps, cols, ranges, trunk, landmarks, sm, wrt = (cm.skeleton, cm.paths, list(cm.columns), cm.ranges, cm.trunk,
                                                       cm.landmarks, cm.sagittal, cm.moment_arm_coordinates)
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
        codes: dict = {}  # each coordinate column's distinct values, found once for both
        poses = distinct_poses.pose_pool(sk, q, codes)
        lengths, arms = distinct_poses.lengths_and_moment_arms(sk, ps, q, wrt, codes)
    pm = planar.planar_model(sk, poses, landmarks, opts.contact, opts.bilateral)
    jv = planar.link_com_jacobians(pm)
    mm = planar.mass_matrix(pm, jv)
    jac = planar.com_jacobian(pm, jv)
    r = potentials.generalized_forces(arms, opts.contact, mapping.signs, ankle_rates)
    # Place the model as OpenSim would with pelvis_tx/ty moved so that the pivot sits at the origin.
    shift3 = np.concatenate([pm.shift, np.zeros((n, 1))], axis=1)
    pool = poses if isinstance(poses, distinct_poses.PosePool) else distinct_poses.PosePool.of(poses.transforms)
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
        body_poses=pool, path_start=ps.start, trunk=trunk, compiled=cm,
        placed_paths=None if points is None else (points + shift3[:, None], active,
                                                   None if wrapped is None else wrapped + shift3[:, None]),
    )
    return res


# The Result's fields that hold one row per posture (the others describe the model, the muscles and the options).
PER_POSTURE = ("postures", "opensim_angles", "coordinates", "valid", "out_of_range", "lengths", "moment_arms", "mass_matrix",
               "com_jacobian", "generalized_forces", "joint_potentials", "task_potentials", "com", "foot_position")
PLANAR_PER_POSTURE = ("joints", "link_com", "link_inertia", "heel", "toe", "b_point", "shift")


def take(res: Result, rows) -> Result:
    """The Result of some of its postures (`rows`: a slice, or indices into its N), as `evaluate` of those postures
    alone returns it: each posture's numbers depend on that posture only, so several postures evaluated in one call
    (its fixed costs paid once) give each its own Result. A slice's arrays are views of the batch's."""
    if not isinstance(rows, slice):
        rows = np.atleast_1d(np.asarray(rows, dtype=np.intp))
    pm = res.planar
    pm = _with(pm, {f: getattr(pm, f)[rows] for f in PLANAR_PER_POSTURE})
    pool = distinct_poses.PosePool.of(np.take(res.body_poses.pool, res.body_poses.rows[rows], axis=0))
    placed = None if res.placed_paths is None else tuple(None if a is None else a[rows] for a in res.placed_paths)
    return _with(res, {f: getattr(res, f)[rows] for f in PER_POSTURE} | {"planar": pm, "body_poses": pool,
                                                                          "placed_paths": placed})


def _with(obj, changes: dict):
    """dataclasses.replace for these frozen dataclasses (no __post_init__), at a fifth of its cost: the fields
    copied, then `changes`; what was derived and kept on `obj` (memo.per_instance) is not carried over."""
    new = object.__new__(type(obj))
    new.__dict__.update({f.name: obj.__dict__[f.name] for f in dataclasses.fields(obj)} | changes)
    return new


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
