"""OpenSim's splines as it evaluates them: SimmSpline (and NaturalCubicSpline, read as one), cubic pieces
fitted as OpenSim fits them, and GCVSpline, the interpolating spline OpenSim refits on load. Each with
`value` and `derivative` over arrays."""

from __future__ import annotations

from dataclasses import dataclass, field
from math import factorial

import numpy as np

from explorer.errors import ModelError

# OpenSim's SimmSpline guards its divided differences with this (SimmMacros.h).
_TINY = 1.0e-5


# Knots of one function: OpenSim's models have tens; a GCVSpline's fit is one dense solve over them.
MAX_KNOTS = 1000


def _check_knots(kind: str, x: np.ndarray, y: np.ndarray, minimum: int) -> None:
    if x.ndim != 1 or x.shape != y.shape:
        raise ModelError(f"{kind}: x and y must be 1-D of equal length, got {x.shape} and {y.shape}")
    if len(x) < minimum:
        raise ModelError(f"{kind}: needs at least {minimum} points, got {len(x)}")
    if len(x) > MAX_KNOTS:
        raise ModelError(f"{kind}: {len(x)} points, more than the {MAX_KNOTS} read")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ModelError(f"{kind}: non-finite knot values")
    if np.any(np.diff(x) <= 0):
        raise ModelError(f"{kind}: x values must be strictly increasing")


@dataclass(frozen=True)
class _CubicPieces:
    """A piecewise cubic y = y_i + b_i dx + c_i dx^2 + d_i dx^3 on [x_i, x_i+1]."""

    x: np.ndarray
    y: np.ndarray
    b: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    d: np.ndarray = field(repr=False)

    def _interval(self, x):
        x = np.asarray(x, dtype=float)
        i = np.minimum(np.maximum(np.searchsorted(self.x, x, side="right") - 1, 0), len(self.x) - 2)
        return x, i, x - self.x[i]

    def _outside(self, x):
        return (x < self.x[0]) | (x > self.x[-1])

    def __call__(self, x):
        x, i, dx = self._interval(x)
        value = self.y[i] + dx * (self.b[i] + dx * (self.c[i] + dx * self.d[i]))
        out = self._outside(x)
        if out.any():  # outside the knots OpenSim extrapolates along the end slope
            lo = self.y[0] + (x - self.x[0]) * self.b[0]
            hi = self.y[-1] + (x - self.x[-1]) * self.b[-1]
            value = np.where(x < self.x[0], lo, np.where(x > self.x[-1], hi, value))
        return value

    def derivative(self, x):
        x, i, dx = self._interval(x)
        slope = self.b[i] + dx * (2.0 * self.c[i] + 3.0 * dx * self.d[i])
        if self._outside(x).any():
            slope = np.where(x < self.x[0], self.b[0], np.where(x > self.x[-1], self.b[-1], slope))
        return slope

    is_constant = False


def simm_spline(x, y) -> SimmSpline:
    """OpenSim's SimmSpline: a cubic spline whose end third derivatives come from divided
    differences (Forsythe, Malcolm & Moler), linear with the end slope outside the knots."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    _check_knots("SimmSpline", x, y, 2)
    n = len(x)
    if n == 2:
        slope = (y[1] - y[0]) / max(_TINY, x[1] - x[0])
        return SimmSpline(x, y, np.full(2, slope), np.zeros(2), np.zeros(2))
    b = np.zeros(n)
    c = np.zeros(n)
    d = np.zeros(n)
    # Tridiagonal system: b diagonal, d off-diagonal, c right-hand side.
    d[0] = max(_TINY, x[1] - x[0])
    c[1] = (y[1] - y[0]) / d[0]
    for i in range(1, n - 1):
        d[i] = max(_TINY, x[i + 1] - x[i])
        b[i] = 2.0 * (d[i - 1] + d[i])
        c[i + 1] = (y[i + 1] - y[i]) / d[i]
        c[i] = c[i + 1] - c[i]
    b[0] = -d[0]
    b[-1] = -d[n - 2]
    c[0] = c[-1] = 0.0
    if n > 3:
        d31 = max(_TINY, x[3] - x[1])
        d20 = max(_TINY, x[2] - x[0])
        d1 = max(_TINY, x[n - 1] - x[n - 3])
        d2 = max(_TINY, x[n - 2] - x[n - 4])
        d30 = max(_TINY, x[3] - x[0])
        d3 = max(_TINY, x[n - 1] - x[n - 4])
        c[0] = (c[2] / d31 - c[1] / d20) * d[0] * d[0] / d30
        c[-1] = -(c[n - 2] / d1 - c[n - 3] / d2) * d[n - 2] * d[n - 2] / d3
    for i in range(1, n):
        t = d[i - 1] / b[i - 1]
        b[i] -= t * d[i - 1]
        c[i] -= t * c[i - 1]
    c[-1] /= b[-1]
    for i in range(n - 2, -1, -1):
        c[i] = (c[i] - d[i] * c[i + 1]) / b[i]
    b[-1] = (y[-1] - y[-2]) / d[n - 2] + d[n - 2] * (c[n - 2] + 2.0 * c[-1])
    for i in range(n - 1):
        b[i] = (y[i + 1] - y[i]) / d[i] - d[i] * (c[i + 1] + 2.0 * c[i])
        d[i] = (c[i + 1] - c[i]) / d[i]
        c[i] *= 3.0
    c[-1] *= 3.0
    d[-1] = d[n - 2]
    return SimmSpline(x, y, b, c, d)


class SimmSpline(_CubicPieces):
    pass


def natural_cubic_spline(x, y) -> NaturalCubicSpline:
    """OpenSim 4.6 registers `NaturalCubicSpline` as an alias of SimmSpline (checked with
    `OpenSimObject.newInstanceOfType`), so it is the same spline, not a zero-curvature one."""
    s = simm_spline(x, y)
    return NaturalCubicSpline(s.x, s.y, s.b, s.c, s.d)


class NaturalCubicSpline(_CubicPieces):
    pass


@dataclass(frozen=True, eq=False)
class GCVSpline:
    """OpenSim's GCVSpline as OpenSim 4.6 evaluates it: SimTK's SplineFitter with the file's
    `error_variance` 0 (its default) fits the natural spline of degree 2 half_order - 1 through
    the knots (its smoothing parameter driven to 1e-15 of the data's scale: interpolation to
    rounding); derivatives half_order .. degree - 1 vanish at both end knots and outside the knots
    it is the polynomial of degree half_order - 1 that continues it. The file's `coefficients` and
    `weights` are not used (OpenSim recomputes the first and never passes the second).

    `pieces` (n + 1, degree + 1): Taylor coefficients, row 0 at x[0] for x < x[0], row i + 1 at
    x[i] on [x[i], x[i+1]), row n at x[-1] for x >= x[-1]."""

    x: np.ndarray
    y: np.ndarray
    half_order: int
    pieces: np.ndarray = field(repr=False)

    def _rows(self, x):
        x = np.asarray(x, dtype=float)
        row = np.searchsorted(self.x, x, side="right")  # 0 below, n at or above the last knot
        at = self.x[np.maximum(row - 1, 0)]
        return row, x - at

    def __call__(self, x):
        row, dx = self._rows(x)
        c = self.pieces[row]
        value = np.zeros(np.shape(dx))
        for k in range(c.shape[-1] - 1, -1, -1):
            value = value * dx + c[..., k]
        return value

    def derivative(self, x):
        row, dx = self._rows(x)
        c = self.pieces[row]
        slope = np.zeros(np.shape(dx))
        for k in range(c.shape[-1] - 1, 0, -1):
            slope = slope * dx + k * c[..., k]
        return slope

    is_constant = False


def gcv_spline(x, y, half_order: int = 3) -> GCVSpline:
    """The interpolating natural spline of degree 2 m - 1 (m = half_order, 1..4), as `GCVSpline`
    says: one linear system in the pieces' scaled coefficients (interpolation, continuity of
    derivatives 0 .. 2m - 2 at the inner knots, derivatives m .. 2m - 2 zero at the ends)."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    m = int(half_order)
    if not 1 <= m <= 4:
        raise ModelError(f"GCVSpline: half_order {half_order} is not 1..4 (degree 1, 3, 5 or 7)")
    _check_knots("GCVSpline", x, y, 2 * m)
    n, order = len(x), 2 * m
    h = np.diff(x)

    def falling(k, d):  # d-th derivative of t^k at t = 1: k! / (k - d)!
        return factorial(k) // factorial(k - d) if k >= d else 0

    # Piece j: p_j = sum_k b[j, k] t^k with t = (x - x_j) / h_j; unknowns b, row-major.
    size = (n - 1) * order
    a = np.zeros((size, size))
    rhs = np.zeros(size)
    r = 0
    for j in range(n - 1):
        a[r, j * order], rhs[r] = 1.0, y[j]
        r += 1
    a[r, (n - 2) * order:(n - 1) * order], rhs[r] = 1.0, y[-1]
    r += 1
    for j in range(n - 2):  # d-th derivative at x_(j+1), times h_j^d
        for d in range(order - 1):
            a[r, j * order + d:(j + 1) * order] = [falling(k, d) for k in range(d, order)]
            a[r, (j + 1) * order + d] = -factorial(d) * (h[j] / h[j + 1]) ** d
            r += 1
    for d in range(m, order - 1):  # natural ends
        a[r, d] = 1.0
        a[r + 1, (n - 2) * order + d:(n - 1) * order] = [falling(k, d) for k in range(d, order)]
        r += 2
    b = np.linalg.solve(a, rhs).reshape(n - 1, order)
    inner = b / h[:, None] ** np.arange(order)
    left = inner[0].copy()
    right = np.array([sum(inner[-1, k] * falling(k, d) * h[-1] ** (k - d) for k in range(d, order)) / factorial(d)
                      for d in range(order)])
    left[m:] = right[m:] = 0.0
    return GCVSpline(x, y, m, np.vstack([left, inner, right]))
