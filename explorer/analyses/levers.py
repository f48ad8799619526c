"""The paper's two levers at a given posture: the feet placed more posteriorly, the pelvis tilted more
anteriorly, and what each does to the support of the muscles Table 2 names.

- Feet posterior (Table 2's foot position, (x_ankle - x_COM) / leg length): the ankle moved `distance`
  (m) behind where it was relative to the whole-body COM, with the hip at the same height above the
  floor, the HAT (pelvis and trunk) at the same angles and the foot as it was: theta1 and theta2
  solved (Newton's method, batched over postures, the model's own forward kinematics), theta3 taking
  up the change so that theta0 + theta1 + theta2 + theta3 holds.
- Pelvis anterior: pelvic tilt `degrees` more anterior (tilt - degrees; positive tilt is posterior)
  with theta0..theta3 held, as in the paper's Figure 3 and docs/replication.md: the 4-link body does
  not move, the pelvis turns within the HAT (the hip and lumbar coordinates change).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.analyses.groups import groups_for, model_muscle
from explorer.dynamics.evaluation import Options, evaluate
from explorer.dynamics.posture import as_postures
from explorer.errors import InputError
from explorer.osim.model import Model

# Table 2's muscles, as the issue names them: gluteus maximus, biceps femoris long head, vasti,
# gastrocnemius, rectus femoris (a group is the mean of its members: the COM acceleration per newton
# shared equally among them, as in Figure 4).
LEVER_MUSCLES = ("gluteus maximus", "bifemlh_r", "vasti", "gastrocnemius", "rect_fem_r")
LEVER_LABELS = ("gluteus maximus", "biceps femoris LH", "vasti", "gastrocnemius", "rectus femoris")
# What the paper's Table 2 predicts each lever does to the support of those muscles: "more", "less" or
# "neutral" (Table 2's Posterior/Anterior/Neutral read for the feet moved posteriorly and the pelvis tilted
# anteriorly). The vasti's foot cell says Posterior; the paper's Results text says anterior (docs/replication.md).
PAPER_TABLE2 = {  # label: (feet posterior, pelvis anterior)
    "gluteus maximus": ("more", "less"), "biceps femoris LH": ("more", "less"), "vasti": ("more", "neutral"),
    "gastrocnemius": ("more", "neutral"), "rectus femoris": ("less", "more"),
}
FEET_DISTANCE_M = 0.05
TILT_DEG = 5.0
_STEP_DEG = 1e-3  # finite-difference step of the Newton iteration
_TOLERANCE_M = 1e-9
_ITERATIONS = 25
_MAX_STEP_DEG = 10.0  # a Newton step longer than this is shortened (damped): far targets are refused, not jumped at


def _foot_and_hip(model: Model, postures: np.ndarray, options: Options | None):
    """(N,) x_ankle - x_COM and (N,) hip height above the pivot (m)."""
    r = evaluate(model, postures, options=options)
    joints = r.planar.joints
    return joints[:, 1, 0] - r.com[:, 0], joints[:, 3, 1]


def feet_posterior(model: Model, postures, distance: float = FEET_DISTANCE_M, options: Options | None = None) -> np.ndarray:
    """(N, 5) the postures with the ankle `distance` m more posterior relative to the COM, the hip
    height, HAT angle, foot angle and pelvic tilt held (module docstring)."""
    p0 = as_postures(postures)
    if not np.isfinite(distance):
        raise InputError(f"feet posterior by {distance!r} m: use a finite distance")
    n = len(p0)
    f0, y0 = _foot_and_hip(model, p0, options)
    target = np.stack([f0 - distance, y0], axis=1)
    p = p0.copy()
    for _ in range(_ITERATIONS):
        batch = np.repeat(p[:, None], 3, axis=1)  # p, theta1 + h, theta2 + h (theta3 - h: the HAT held)
        for k, col in ((1, 1), (2, 2)):
            batch[:, k, col] += _STEP_DEG
            batch[:, k, 3] -= _STEP_DEG
        f, y = _foot_and_hip(model, batch.reshape(-1, 5), options)
        g = np.stack([f, y], axis=1).reshape(n, 3, 2)
        err = g[:, 0] - target
        if np.abs(err).max() < _TOLERANCE_M:
            return p
        jac = (g[:, 1:] - g[:, :1]).transpose(0, 2, 1) / _STEP_DEG  # (N, 2, 2) per degree
        det = np.linalg.det(jac)
        if np.any(np.abs(det) < 1e-12):
            i = int(np.argmin(np.abs(det)))
            raise InputError(f"posture {i} ({', '.join(f'{v:g}' for v in p0[i])}): the leg is straight, "
                             "the feet cannot move back with the hip at its height")
        step = np.linalg.solve(jac, -err[..., None])[..., 0]
        longest = np.abs(step).max(axis=1, keepdims=True)
        step *= np.minimum(1.0, _MAX_STEP_DEG / np.maximum(longest, 1e-300))
        p[:, 1] += step[:, 0]
        p[:, 2] += step[:, 1]
        p[:, 3] -= step[:, 0] + step[:, 1]
    f, y = _foot_and_hip(model, p, options)
    worst = int(np.argmax(np.abs(np.stack([f, y], 1) - target).max(axis=1)))
    raise InputError(f"posture {worst} ({', '.join(f'{v:g}' for v in p0[worst])}): no posture with the feet "
                     f"{distance * 100:g} cm more posterior and the hip at its height")


def pelvis_anterior(postures, degrees: float = TILT_DEG) -> np.ndarray:
    """(N, 5) the postures with the pelvis `degrees` more anteriorly tilted, theta held."""
    p = as_postures(postures).copy()
    p[:, 4] -= degrees
    return p


def resolve(muscles: list[str], names=LEVER_MUSCLES) -> list[list[str]]:
    """Each name's members among `muscles` (a group's members, or the muscle under the model's name)."""
    groups = groups_for(muscles)
    out = []
    for name in names:
        members = groups.get(name) or ([model_muscle(name, muscles)] if model_muscle(name, muscles) else [])
        if not members:
            raise InputError(f"muscle {name!r}: neither a muscle of this model nor a group with members in it")
        out.append(members)
    return out


def _values(res, members) -> np.ndarray:
    return np.stack([res.support[:, [res.muscles.index(m) for m in ms]].mean(axis=1) for ms in members], axis=1)


@dataclass(frozen=True)
class LeverEffects:
    """Support (m s^-2 N^-1) of each muscle or group at N postures, as they are and with each lever."""

    labels: list[str]  # (C,)
    members: list[list[str]]
    postures: np.ndarray  # (N, 5) as given
    feet_postures: np.ndarray  # (N, 5) feet posterior
    tilt_postures: np.ndarray  # (N, 5) pelvis anterior
    base: np.ndarray  # (N, C) support
    feet: np.ndarray  # (N, C) with the feet posterior
    tilt: np.ndarray  # (N, C) with the pelvis anterior
    foot_position: np.ndarray  # (N, 3) the paper's foot position: base, feet, tilt (leg lengths)
    distance: float  # m
    degrees: float

    def change(self, lever: str) -> tuple[np.ndarray, np.ndarray]:
        """(N, C) lever value - base, and its % of |base| (NaN where |base| < 1e-9)."""
        if lever not in ("feet", "tilt"):
            raise InputError(f"lever {lever!r}: use 'feet' or 'tilt'")
        d = getattr(self, lever) - self.base
        with np.errstate(divide="ignore", invalid="ignore"):
            return d, np.where(np.abs(self.base) > 1e-9, 100.0 * d / np.abs(self.base), np.nan)


def lever_effects(model: Model, postures, options: Options | None = None, distance: float = FEET_DISTANCE_M,
                  degrees: float = TILT_DEG, muscles=LEVER_MUSCLES, labels=None) -> LeverEffects:
    """Both levers at each of N postures (e.g. a subject's seat-off postures), batched."""
    p = as_postures(postures)
    pf = feet_posterior(model, p, distance, options)
    pt = pelvis_anterior(p, degrees)
    res = evaluate(model, np.concatenate([p, pf, pt]), options=options)
    members = resolve(res.muscles, muscles)
    v = _values(res, members).reshape(3, len(p), -1)
    fp = res.foot_position.reshape(3, len(p)).T
    if labels is None:
        labels = list(LEVER_LABELS) if tuple(muscles) == LEVER_MUSCLES else [str(m) for m in muscles]
    return LeverEffects(list(labels), members, p, pf, pt, v[0], v[1], v[2], fp, distance, degrees)
