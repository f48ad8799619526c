"""Display geometry for the joint accelerations: an arc with an arrowhead at the ankle, knee and hip, in the
sagittal plane of the 4-link model. No viser here; the scene draws the segments.

Each arc turns the way M^-1 R turns the link distal to the joint relative to the one below it (theta_j'',
counter-clockwise positive), so knee extension (theta2'' < 0) turns clockwise. Its sweep is proportional to
the acceleration's size relative to the largest of the three (the label gives the number and its name).
"""

from __future__ import annotations

import numpy as np

from explorer.analyses import joint_accelerations as ja

RADIUS = 0.07  # m
MAX_SWEEP = np.radians(300.0)
MIN_SWEEP = np.radians(20.0)  # a non-zero acceleration stays visible
SEGMENTS = 24  # per arc
HEAD = 0.025  # m, arrowhead barb length
JOINT_INDEX = {"ankle": 1, "knee": 2, "hip": 3}  # their planar joints: A, K, H
ZERO = 1e-12


def arcs(res, muscle: str, i: int = 0, z: float = 0.0):
    """(segments (3, SEGMENTS + 2, 2, 3) float32, visible (3,) bool, labels [(text, position (3,))] for ankle,
    knee, hip): arcs at A, K, H for `muscle` at posture i, in the scene frame (pivot at the origin, plane z)."""
    t = ja.table(res, muscle, i)
    theta = ja.theta_accelerations(res.joint_potentials[i:i + 1, :, [res.muscles.index(muscle)]])[0, :, 0]
    biggest = max(abs(r.value) for r in t.rows)
    segs = np.zeros((3, SEGMENTS + 2, 2, 3), np.float32)
    visible = np.zeros(3, bool)
    labels = []
    for k, row in enumerate(t.rows):
        centre = res.planar.joints[i, JOINT_INDEX[row.joint]]
        th = theta[JOINT_INDEX[row.joint]]
        labels.append((label(row), np.array([centre[0] + RADIUS * 1.2, centre[1] + RADIUS * 1.2, z], np.float32)))
        if abs(th) <= ZERO or biggest <= ZERO:
            continue
        sweep = max(MAX_SWEEP * abs(th) / biggest, MIN_SWEEP) * np.sign(th)
        segs[k] = arc_segments(centre, sweep, z)
        visible[k] = True
    return segs, visible, labels


def arc_segments(centre, sweep: float, z: float, radius: float = RADIUS, start: float = np.pi / 2):
    """(SEGMENTS + 2, 2, 3) an arc from `start` through `sweep` rad (counter-clockwise positive) about centre
    (2,), and two arrowhead barbs at its end."""
    a = start + np.linspace(0.0, sweep, SEGMENTS + 1)
    pts = np.stack([centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a), np.full_like(a, z)], axis=1)
    out = np.empty((SEGMENTS + 2, 2, 3))
    out[:SEGMENTS, 0], out[:SEGMENTS, 1] = pts[:-1], pts[1:]
    tip = pts[-1]
    tangent = np.sign(sweep) * np.array([-np.sin(a[-1]), np.cos(a[-1]), 0.0])  # direction of travel
    radial = np.array([np.cos(a[-1]), np.sin(a[-1]), 0.0])
    for j, side in enumerate((1.0, -1.0)):
        out[SEGMENTS + j] = (tip, tip + HEAD * (-tangent + 0.6 * side * radial))
    return out.astype(np.float32)


def label(row) -> str:
    v = f"{row.value:+.3g}".replace("-", "\u2212")
    return f"{row.joint} {v} ({row.direction})"
