"""Every muscle's path as drawn at each posture of a Result: its path points and, on a wrapping model,
the wrap tangent points. Drawing data, not physics: the 3D view, the click band and the vector exports
draw it; the potentials never need it. The points themselves are the Result's (evaluation.path_geometry:
computed from its body poses on first use, or as the direct computation placed them, and kept on it)."""

from __future__ import annotations

import numpy as np

from explorer.dynamics.evaluation import Result, path_geometry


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
