"""The 4-link model's parts in an OpenSim model, and the mapping between its sagittal angles and
the model's coordinates (posture.SagittalMapping), both read off the model's own joints.

Links: each is a root body and the bodies below it in the body tree down to the next link. 0 foot:
the talus and everything below it (calcn, toes). 1 shank: the tibia. 2 thigh: the femur and what
hangs on it above the knee; LaiUhlrich2022's patella goes here, because its patellofemoral joint
has the femur as parent (the patella, 0.09 kg, rides on the knee's coupler; put with the shank
instead, the potentials change by at most 0.3 % of a muscle's largest, median 0.07 %, measured
over 100 random postures). 3 HAT: the pelvis, the torso and everything on it (both arms and hands
where the model has them, at their current coordinates: `evaluate` holds every coordinate but the
five sagittal ones at the model's defaults).

Mapping: each sagittal coordinate is the one of its joint whose axis (the angular velocity it
gives the joint's child, in ground at the default pose) is closest to z, and its sign is that
velocity's z component's. Eqs. 17-20 with those signs set the coordinates (posture.opensim_angles).
Where the joints above the ankle turn the shank out of the sagittal plane (LaiUhlrich2022's
walker knee couples tibial rotation to flexion), the ankle coordinate is then corrected so that
the foot keeps the angle to the shank that the same ankle value gives it at the default pose;
in gait2354 and gait2392 (planar knee and hip) that correction is exactly zero and is skipped.
The dynamics then needs the corrected ankle's rates d(ankle)/d(theta_j) for R
(`coordinates_and_ankle_rates`).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

from explorer.dynamics.posture import OPENSIM_COLUMNS, SagittalMapping, as_postures, opensim_angles, sagittal_angles
from explorer.errors import ModelError
from explorer.memo import per_instance
from explorer.osim.model import Model
from explorer.paths import kinematics
from explorer.paths.kinematics import Poses, Skeleton

# The bodies the 4-link model is built from (Delp's and Rajagopal's names): the root body of each
# leg link (its joint: ankle, knee, hip), the HAT's pelvis and torso, the foot's heel and toe bodies.
FOOT_ROOT, SHANK_ROOT, THIGH_ROOT = "talus_r", "tibia_r", "femur_r"
PELVIS, TORSO, HEEL_BODY, TOE_BODY = "pelvis", "torso", "calcn_r", "toes_r"
# The child body of each OPENSIM_COLUMNS joint: ankle, knee, hip, lumbar, pelvis (to ground).
_JOINT_CHILD = (FOOT_ROOT, SHANK_ROOT, THIGH_ROOT, TORSO, PELVIS)
# A sagittal coordinate's axis may lean out of the z direction by at most this (deg).
MAX_AXIS_TILT_DEG = 45.0


@dataclass(frozen=True, eq=False)
class SagittalModel:
    """The 4-link model's parts in one OpenSim model: which bodies make each link, where the
    joints are, and the sagittal angles' coordinates and signs."""

    model: Model
    links: tuple[tuple[str, ...], ...]  # bodies of foot, shank, thigh, HAT
    joints: tuple[str, str, str]  # child body of the ankle, knee and hip joints
    joint_centres: np.ndarray  # (3, 3) each joint's centre in its child body's frame (m)
    mapping: SagittalMapping
    axis_tilt_deg: np.ndarray  # (5,) how far each coordinate's axis leans out of z at the default pose
    # theta1, the shank's angle to the foot (deg), against the ankle coordinate (deg) at the default pose,
    # where the shank's pose changes it (see the module docstring); None where it never does.
    ankle_reference: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def bodies(self) -> tuple[str, ...]:
        return tuple(b for link in self.links for b in link)


def _subtree(children: dict[str, list[str]], root: str) -> list[str]:
    out, stack = [], [root]
    while stack:
        b = stack.pop()
        out.append(b)
        stack.extend(reversed(children.get(b, [])))
    return out


@per_instance
def sagittal_model(model: Model) -> SagittalModel:
    """Links and angle mapping derived from the model's joints: each link is a root body and the
    bodies below it in the tree down to the next link; each sagittal coordinate is the one of its
    joint whose axis (the angular velocity it gives the child, in ground at the default pose) is
    closest to z, and its sign is that velocity's z component's."""
    if TORSO not in model.bodies:  # a leg-only model: refused, not guessed (README, Models)
        raise ModelError(f"{model.label}: no body {TORSO!r}: the 4-link model's HAT is the pelvis and a trunk above it, "
                         f"and its lumbar angle a joint between them; a model without a torso is not read")
    missing = [b for b in _JOINT_CHILD + (HEEL_BODY, TOE_BODY) if b not in model.bodies]
    if missing:
        raise ModelError(f"{model.label}: no body {missing[0]!r} (the 4-link model needs "
                         f"{', '.join(_JOINT_CHILD + (HEEL_BODY, TOE_BODY))})")
    children: dict[str, list[str]] = {}
    for j in model.joints:
        children.setdefault(j.parent, []).append(j.child)
    order = {j.child: i for i, j in enumerate(model.joints)}

    def bodies(root, stop=None):
        below = set(_subtree(children, stop)) if stop else set()
        return tuple(sorted((b for b in _subtree(children, root) if b not in below), key=order.get))

    foot = bodies(FOOT_ROOT)
    if HEEL_BODY not in foot or TOE_BODY not in foot:  # e.g. Moco's squatToStand, standing on a welded calcn_r
        root = next((f" (it is rooted at {j.child!r}: a chain standing on its foot is not read)" for j in model.joints
                     if j.parent == "ground" and j.child in (HEEL_BODY, TOE_BODY, FOOT_ROOT)), "")
        raise ModelError(f"{model.label}: {HEEL_BODY!r} and {TOE_BODY!r} must hang below {FOOT_ROOT!r}{root}")
    hat = (PELVIS,) + bodies(TORSO)
    links = (foot, bodies(SHANK_ROOT, FOOT_ROOT), bodies(THIGH_ROOT, SHANK_ROOT), hat)
    by_child = {j.child: j for j in model.joints}
    for child, parent in zip(_JOINT_CHILD, (SHANK_ROOT, THIGH_ROOT, PELVIS, PELVIS, "ground")):
        if by_child[child].parent != parent:
            raise ModelError(f"{model.label}: joint {by_child[child].name!r} joins {by_child[child].parent!r} to "
                             f"{child!r}; the 4-link model needs {parent!r} as its parent")
    joints = [by_child[c] for c in _JOINT_CHILD]
    for j, column in zip(joints, OPENSIM_COLUMNS):
        if j.held:
            raise ModelError(f"{model.label}: {j.held} {j.name!r} gives the {column} angle, but its kinematics are read "
                             f"only at its default coordinates (its translation follows all three angles)")
    candidates = tuple(c for j in joints for c in j.coordinates if model.coordinates[c].rotational)
    sk = kinematics.skeleton(model, tuple(b for link in links for b in link))
    w = kinematics.forward_kinematics(sk, kinematics.default_coordinates(sk, 1), candidates).angular[0]
    names, signs, tilts = [], [], []
    for column, j in zip(OPENSIM_COLUMNS, joints):
        own = [candidates.index(c) for c in j.coordinates if c in candidates]
        if not own:
            raise ModelError(f"{model.label}: joint {j.name!r} has no rotational coordinate for the {column} angle")
        norm = np.linalg.norm(w[own], axis=1)
        cos = np.abs(w[own, 2]) / np.where(norm > 0, norm, np.inf)
        k = own[int(np.argmax(cos))]
        tilt = float(np.degrees(np.arccos(min(1.0, cos.max()))))
        if tilt > MAX_AXIS_TILT_DEG:
            raise ModelError(f"{model.label}: joint {j.name!r} has no coordinate turning about the sagittal z axis "
                             f"(closest {candidates[k]!r}, {tilt:.0f} deg out of it)")
        names.append(candidates[k])
        signs.append(float(np.sign(w[k, 2])))
        tilts.append(tilt)
    centres = np.array([by_child[b].child_offset for b in (FOOT_ROOT, SHANK_ROOT, THIGH_ROOT)], float)
    sm = SagittalModel(model, links, (FOOT_ROOT, SHANK_ROOT, THIGH_ROOT), centres,
                       SagittalMapping(tuple(names), tuple(signs)), np.array(tilts))
    return _with_ankle_reference(sm, _skeleton(sm))


def link_angles(sk: Skeleton, poses: Poses, sm: SagittalModel) -> np.ndarray:
    """(N, 5) the posture that the body frames show: theta0..theta3 from the x axes of the foot,
    shank, thigh and HAT root bodies (talus, tibia, femur, torso) projected on the sagittal plane,
    and the pelvis's tilt (degrees). The inverse of what `opensim_angles` asks of the model."""
    roots = [link[0] if i < 3 else TORSO for i, link in enumerate(sm.links)] + [PELVIS]
    r = poses.transforms[:, [sk.index(b) for b in roots]][..., :3, 0]  # (N, 5, 3) x axes
    phi = _planar_angle(r)
    theta = np.concatenate([phi[:, :1], np.diff(phi[:, :4], axis=1), phi[:, 4:]], axis=1)
    return (theta + 180.0) % 360.0 - 180.0


def _skeleton(sm: SagittalModel) -> Skeleton:
    """The chain from ground to the foot: all that theta1 needs."""
    return kinematics.skeleton(sm.model, (FOOT_ROOT,))


def _set(sk: Skeleton, sm: SagittalModel, coords_deg: np.ndarray) -> np.ndarray:
    q = kinematics.default_coordinates(sk, len(coords_deg))
    q[:, [sk.coordinate_index(c) for c in sm.mapping.coordinates]] = np.radians(coords_deg)
    return q


def _planar_angle(x_axis: np.ndarray) -> np.ndarray:
    return np.degrees(np.arctan2(x_axis[..., 1], x_axis[..., 0]))


def _theta1(sk: Skeleton, sm: SagittalModel, q: np.ndarray, wrt: tuple[str, ...] = ()):
    """(N,) the shank's angle to the foot (deg) from the tibia and talus x axes, and the poses."""
    poses = kinematics.forward_kinematics(sk, q, wrt)
    x = poses.transforms[:, [sk.index(SHANK_ROOT), sk.index(FOOT_ROOT)]][..., :3, 0]
    return (_planar_angle(x[:, 0]) - _planar_angle(x[:, 1]) + 180.0) % 360.0 - 180.0, poses


def _with_ankle_reference(sm: SagittalModel, sk: Skeleton) -> SagittalModel:
    """Tabulate the ankle alone (every other coordinate at its default) and check on a spread of
    postures whether the shank's pose changes the foot-to-shank angle at all."""
    lo, hi = sm.model.coordinates[sm.mapping.coordinates[0]].range
    ankle = np.degrees(np.linspace(min(lo, -np.pi / 2), max(hi, np.pi / 2), 1801))
    alone = np.zeros((len(ankle), 5))
    alone[:, 0] = ankle
    table = _theta1(sk, sm, _set(sk, sm, alone))[0]
    rng = np.random.default_rng(0)
    probe = rng.uniform([-30, -60, 30, -180, -45], [30, 20, 140, -20, 30], size=(64, 5))
    coords = opensim_angles(probe, sm.mapping)
    ankle_only = np.zeros_like(coords)
    ankle_only[:, 0] = coords[:, 0]
    shown = _theta1(sk, sm, _set(sk, sm, coords))[0]
    if np.abs(shown - _theta1(sk, sm, _set(sk, sm, ankle_only))[0]).max() < 1e-9:
        return sm
    return SagittalModel(sm.model, sm.links, sm.joints, sm.joint_centres, sm.mapping, sm.axis_tilt_deg, (ankle, table))


def model_coordinates(sm: SagittalModel, postures_deg: np.ndarray, iterations: int = 3) -> np.ndarray:
    """(N, 5) posture theta0..3, tilt (deg) -> (N, 5) the model's ankle, knee, hip, lumbar, tilt
    coordinates (deg): Eqs. 17-20 with the model's signs, and the ankle corrected where needed."""
    coords = opensim_angles(postures_deg, sm.mapping)
    if sm.ankle_reference is None:
        return coords
    # theta1 depends on the ankle, the knee and whichever of hip and tilt turn about more than z:
    # solve once per distinct value of those (54 on the Table 1 grid instead of 9,025).
    keep = [0, 1] + [k for k in (2, 4) if sm.axis_tilt_deg[k] > 0]
    first, inverse = _distinct_rows(coords[:, keep])
    coords[:, 0] = _cached_solve(sm, coords[first], keep, iterations)[inverse]
    return coords


# Solved ankles kept per model (a slider that moves theta3 or the tilt asks the same again).
_SOLVED: weakref.WeakKeyDictionary[SagittalModel, dict[tuple, float]] = weakref.WeakKeyDictionary()
_CACHE_UP_TO = 1000  # distinct keys per call; a larger batch is solved whole, uncached
_CACHE_SIZE = 200_000


def _cached_solve(sm: SagittalModel, coords: np.ndarray, keep: list[int], iterations: int) -> np.ndarray:
    if len(coords) > _CACHE_UP_TO:
        return _solve_ankle(sm, coords, iterations)
    cache = _SOLVED.setdefault(sm, {})
    keys = [tuple(row) for row in coords[:, keep].tolist()]
    out = np.array([cache.get(k, np.nan) for k in keys])
    miss = np.isnan(out)
    if miss.any():
        out[miss] = _solve_ankle(sm, coords[miss], iterations)
        if len(cache) > _CACHE_SIZE:
            cache.clear()
        cache.update((k, v) for k, v, m in zip(keys, out.tolist(), miss) if m)
    return out


def _distinct_rows(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of one row per distinct row of `a` (N, c), and each row's group (lexicographic sort)."""
    order = np.lexsort(a.T[::-1])
    s = a[order]
    new = np.ones(len(a), bool)
    new[1:] = np.any(s[1:] != s[:-1], axis=1)
    group = np.cumsum(new) - 1
    inverse = np.empty(len(a), int)
    inverse[order] = group
    return order[new], inverse


def coordinates_and_ankle_rates(sm: SagittalModel, postures_deg: np.ndarray,
                                step_deg: float = 1e-4) -> tuple[np.ndarray, np.ndarray | None]:
    """`model_coordinates`, and (N, 4) d(ankle coordinate)/d(theta_j), j = 0..3, as the dynamics
    moves theta_j (the HAT rigid: pelvic tilt follows) where the ankle is corrected; None where the
    mapping is Eqs. 17-20 with signs alone (the rates then are -s_a for theta1, 0 for the others).
    Central differences, solved in the same batch."""
    p = np.asarray(postures_deg, dtype=float)
    if sm.ankle_reference is None:
        return model_coordinates(sm, p), None
    n = len(p)
    batch = [p]
    for sign in (1.0, -1.0):
        for j in range(4):
            q = p.copy()
            q[:, j] += sign * step_deg
            q[:, 4] += sign * step_deg
            batch.append(q)
    coords = model_coordinates(sm, np.concatenate(batch))
    ankle = coords[n:, 0].reshape(2, 4, n)
    return coords[:n], ((ankle[0] - ankle[1]) / (2 * step_deg)).T


def _solve_ankle(sm: SagittalModel, coords: np.ndarray, iterations: int) -> np.ndarray:
    coords = coords.copy()
    ankle, table = sm.ankle_reference
    target = np.interp(coords[:, 0], ankle, table)  # theta1 as this ankle value gives it at the default pose
    sk = _skeleton(sm)
    name = sm.mapping.coordinates[0]
    foot = sk.index(FOOT_ROOT)
    for _ in range(iterations):  # Newton on the ankle: d(theta1)/dq = -d(foot angle)/dq, from its twist
        current, poses = _theta1(sk, sm, _set(sk, sm, coords), (name,))
        x = poses.transforms[:, foot, :3, 0]
        dx = np.cross(poses.angular[:, 0], x)
        slope = -(x[:, 0] * dx[:, 1] - x[:, 1] * dx[:, 0]) / (x[:, 0] ** 2 + x[:, 1] ** 2)
        coords[:, 0] += (target - current) / slope
    return coords[:, 0]


def posture_of(sm: SagittalModel, coords_deg: np.ndarray) -> np.ndarray:
    """The inverse of `model_coordinates`: (N, 5) ankle, knee, hip, lumbar, tilt coordinates (deg)
    -> (N, 5) theta0..3, tilt (deg), with no flat-foot assumption."""
    coords = np.array(coords_deg, dtype=float)
    if sm.ankle_reference is not None and len(coords):
        ankle, table = sm.ankle_reference
        shown = _theta1(_skeleton(sm), sm, _set(_skeleton(sm), sm, coords))[0]
        order = np.argsort(table)
        coords[:, 0] = np.interp(shown, table[order], ankle[order])
    return sagittal_angles(coords, sm.mapping)


# A coordinate whose median over a trial lies this far outside the model's range (deg) shows a
# file written for another model (gait2354's knee flexion is negative, LaiUhlrich2022's positive).
RANGE_SLACK_DEG = 10.0


def file_postures(model: Model, columns: list[str], values_deg: np.ndarray, where: str) -> np.ndarray:
    """(T, 5) postures from a coordinates file's columns (`values_deg` (T, K) in `columns` order,
    degrees), read with `model`'s own coordinates and signs. A file that does not match the model
    (columns the model lacks, sagittal coordinates it misses, or values far outside the model's
    ranges) is refused with one line naming them."""
    from explorer.errors import InputError

    sm = sagittal_model(model)
    names = [c for c in columns if c != "time"]
    foreign = [c for c in names if c not in model.coordinates]
    missing = [c for c in sm.mapping.coordinates if c not in columns]
    if missing or foreign:
        parts = []
        if missing:
            parts.append(f"missing coordinate column(s) {', '.join(missing)}")
        if foreign:
            more = f" (+{len(foreign) - 6} more)" if len(foreign) > 6 else ""
            parts.append(f"{model.name} has no coordinate(s) {', '.join(foreign[:6])}{more}")
        raise InputError(f"{where}: does not match model {model.name}: {'; '.join(parts)}")
    cols = np.stack([values_deg[:, columns.index(c)] for c in sm.mapping.coordinates], axis=1)
    for name, v in zip(sm.mapping.coordinates, np.median(cols, axis=0)):
        lo, hi = np.degrees(model.coordinates[name].range)
        if v < lo - RANGE_SLACK_DEG or v > hi + RANGE_SLACK_DEG:
            raise InputError(f"{where}: does not match model {model.name}: {name} is {v:.0f} deg (median), outside "
                             f"its range {lo:.0f}..{hi:.0f} deg (a file written for a model with another sign convention?)")
    return as_postures(posture_of(sm, cols), where)  # finite and within +-720 deg, or refused naming the file
