"""Every muscle's path as drawn at each posture of a Result: its path points and, on a wrapping model,
the wrap tangent points. Drawing data, not physics: the 3D view, the click band and the vector exports
draw it; the potentials never need it. Computed from the Result's body poses on first use (or taken from
what the direct computation placed on the way) and kept on that Result."""

from __future__ import annotations

import numpy as np

from explorer.dynamics.evaluation import Result
from explorer.memo import per_instance
from explorer.paths import kinematics, muscles


@per_instance
def path_geometry(res: Result) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(points (N, P, 3), active (N, P), wrapped points (N, S, 3) or None), in ground, pivot at the origin."""
    if res.path_geometry is not None:
        return res.path_geometry
    sk, ps = res.compiled.skeleton, res.compiled.paths
    n = len(res.coordinates)
    poses = kinematics.Poses(res.body_transforms, np.zeros((n, 0, 3)), np.zeros((n, 0, 3)),
                             np.zeros((len(sk.bodies), 0), bool))
    geom = muscles.muscle_geometry(sk, ps, poses, res.coordinates, ())
    return geom.points, geom.active, geom.wrapped_points


def path_points(res: Result) -> np.ndarray:
    """(N, P, 3) every muscle's path points in ground, pivot at the origin; an inactive point sits on
    the active point before it."""
    return path_geometry(res)[0]


def path_active(res: Result) -> np.ndarray:
    """(N, P) bool: the path point is on the path at that posture."""
    return path_geometry(res)[1]


def drawn_paths(res: Result) -> tuple[np.ndarray, np.ndarray]:
    """Every muscle's path as drawn: (N, S, 3) points in ground, pivot at the origin, and (M,) each
    muscle's first slot. A wrapping model's paths include the wrap tangent points where a wrap object
    is on the path; S is fixed per model, so an inactive point, an unused wrap slot or a muscle's
    trailing slots sit on a neighbour (zero-length segments)."""
    points, _, wrapped = path_geometry(res)
    if wrapped is None:
        return points, res.path_start
    return wrapped, res.compiled.paths.extended_start


def drawn_path(res: Result, i: int, muscle: str) -> np.ndarray:
    """(K, 3) one muscle's drawn path at posture i (see `drawn_paths`), repeated points dropped."""
    points, start = drawn_paths(res)
    m = res.muscles.index(muscle)
    end = start[m + 1] if m + 1 < len(start) else points.shape[1]
    p = points[i, start[m]:end]
    keep = np.ones(len(p), bool)
    keep[1:] = np.any(p[1:] != p[:-1], axis=1)
    return p[keep]


def muscle_path(res: Result, i: int, muscle: str) -> np.ndarray:
    """(K, 3) the active path points of one muscle at posture i."""
    m = res.muscles.index(muscle)
    points, active = path_points(res), path_active(res)
    end = res.path_start[m + 1] if m + 1 < len(res.muscles) else points.shape[1]
    sl = slice(res.path_start[m], end)
    return points[i, sl][active[i, sl]]
