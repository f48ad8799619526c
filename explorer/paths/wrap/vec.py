"""Small vector helpers of the compiled wrap geometry, on 3-tuples (and, for the spiral, three scalars):
one home for cylinder.py, spiral.py and rounds.py. Compiled with numba (explorer.jit: an edit here
refreshes every loop that calls them)."""

from __future__ import annotations

import math

import numpy as np

from explorer.jit import jit

_EPS = 2.220446049250313e-16


@jit
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@jit
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@jit
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@jit
def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@jit
def _scale(s, a):
    return (s * a[0], s * a[1], s * a[2])


@jit
def _unit(v):
    """v / |v|, or zero for a vector shorter than machine epsilon; and |v|."""
    mag = np.sqrt(_dot(v, v))
    d = mag if mag >= _EPS else np.inf
    return (v[0] / d, v[1] / d, v[2] / d), mag


@jit
def _unit3(x, y, z):
    mag = math.sqrt(x * x + y * y + z * z)
    if mag >= _EPS:
        return x / mag, y / mag, z / mag, mag
    return 0.0, 0.0, 0.0, mag


@jit
def _distance(u, v):
    d0, d1, d2 = u[0] - v[0], u[1] - v[1], u[2] - v[2]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
