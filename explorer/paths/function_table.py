"""Many OpenSim functions as one table of arrays, evaluated by compiled code.

The joint transforms' and moving path points' functions (functions.py) are flattened once per
model into plain arrays, so that a compiled loop (kinematics.py, muscles.py) evaluates any of them
at a scalar: every one but a polynomial and a GCVSpline as piecewise cubic (interval search, Horner,
the end slope outside the knots), a polynomial by Horner, a GCVSpline as Taylor pieces of up to
degree 7 (its own extrapolation pieces at both ends). The numbers are those of each function's own numpy
method to rounding (1e-15).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import ModelError
from explorer.jit import jit
from explorer.osim.functions import (
    Constant,
    GCVSpline,
    LinearFunction,
    MultiplierFunction,
    PiecewiseLinearFunction,
    PolynomialFunction,
    _CubicPieces,
)

CUBIC, POLYNOMIAL, PIECES = range(3)
WIDTH = 8  # coefficients a row: a GCVSpline is of degree 7 at most


@dataclass(frozen=True, eq=False)
class FunctionTable:
    """F functions, each rows start[f] .. start[f] + count[f] of `knots` and `coef`. A CUBIC one
    is piecewise cubic, y + b dx + c dx^2 + d dx^3 on [x_i, x_i+1] (coef: y, b, c, d at each knot),
    linear with the end slope outside its knots: so are a constant and a line (two knots), a
    piecewise-linear function (c = d = 0) and OpenSim's splines. A POLYNOMIAL one has its
    coefficients, highest order first, in coef[:, 0]. A PIECES one (a GCVSpline of n knots) has
    n + 1 rows of Taylor coefficients (constant first), row r about knots[start + r]: the knots are
    x0, x0, x1, .. x_n-1, row 0 for x < x0, row n for x >= x_n-1. A MultiplierFunction's scale is
    folded in."""

    kind: np.ndarray  # (F,) int64
    start: np.ndarray  # (F,) int64
    count: np.ndarray  # (F,) int64
    knots: np.ndarray  # (K,)
    coef: np.ndarray  # (K, WIDTH)

    def arrays(self) -> tuple[np.ndarray, ...]:
        return self.kind, self.start, self.count, self.knots, self.coef


def _pieces(f) -> tuple[int, np.ndarray, np.ndarray]:
    """(kind, knots, coef) of one function, before any scale (coef 4 or more columns)."""
    if isinstance(f, Constant):
        return CUBIC, np.array([0.0, 1.0]), np.array([[f.value, 0.0, 0.0, 0.0]] * 2)
    if isinstance(f, LinearFunction):
        return CUBIC, np.array([0.0, 1.0]), np.array([[f.intercept, f.slope, 0, 0], [f.intercept + f.slope, f.slope, 0, 0]])
    if isinstance(f, _CubicPieces):
        return CUBIC, f.x, np.stack([f.y, f.b, f.c, f.d], axis=1)
    if isinstance(f, PiecewiseLinearFunction):
        x, y = np.asarray(f.x, float), np.asarray(f.y, float)
        slope = np.diff(y) / np.diff(x)
        rows = np.zeros((len(x), 4))
        rows[:, 0], rows[:-1, 1], rows[-1, 1] = y, slope, slope[-1]  # beyond the ends: the end segments
        return CUBIC, x, rows
    if isinstance(f, PolynomialFunction):
        rows = np.zeros((len(f.coefficients), 4))
        rows[:, 0] = f.coefficients
        return POLYNOMIAL, np.zeros(len(rows)), rows
    if isinstance(f, GCVSpline):
        return PIECES, np.concatenate([f.x[:1], f.x]), f.pieces
    raise ModelError(f"cannot compile function {f!r}")


def function_table(functions) -> FunctionTable:
    """The table of `functions` (a sequence), in their order."""
    kind, start, count, knots, coef = [], [], [], [], []
    for f in functions:
        scale = 1.0
        while isinstance(f, MultiplierFunction):
            scale *= f.scale
            f = f.function
        k, x, rows = _pieces(f)
        kind.append(k)
        start.append(len(knots))
        count.append(len(rows))
        knots.extend(x)
        wide = np.zeros((len(rows), WIDTH))
        wide[:, :rows.shape[1]] = rows * scale if scale != 1.0 else rows
        coef.extend(wide)
    return FunctionTable(np.array(kind, np.int64), np.array(start, np.int64), np.array(count, np.int64),
                         np.array(knots, float), np.array(coef, float).reshape(-1, WIDTH))


@jit
def function_value(kind, start, count, knots, coef, f, x):
    """(value, derivative) of function f of the table at the scalar x."""
    s, n = start[f], count[f]
    if kind[f] == POLYNOMIAL:  # Horner
        value, slope = 0.0, 0.0
        for i in range(n):
            value = value * x + coef[s + i, 0]
        for i in range(n - 1):
            slope = slope * x + (n - 1 - i) * coef[s + i, 0]
        return value, slope
    if kind[f] == PIECES:
        return _taylor_piece(start, count, knots, coef, f, x)
    if x < knots[s]:  # outside the knots OpenSim extrapolates along the end slope
        return coef[s, 0] + (x - knots[s]) * coef[s, 1], coef[s, 1]
    e = s + n - 1
    if x > knots[e]:
        return coef[e, 0] + (x - knots[e]) * coef[e, 1], coef[e, 1]
    # The interval: searchsorted(knots, x, side="right") - 1, clipped to 0 .. n - 2.
    j = s
    while j < e - 1 and knots[j + 1] <= x:
        j += 1
    dx = x - knots[j]
    y, b, c, d = coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3]
    return y + dx * (b + dx * (c + dx * d)), b + dx * (2.0 * c + 3.0 * dx * d)


@jit
def _taylor_piece(start, count, knots, coef, f, x):
    """(value, derivative) of a PIECES function f at x: its row, then Horner over WIDTH columns."""
    s, e = start[f], start[f] + count[f] - 1
    j = s
    if x >= knots[e]:
        j = e
    elif x >= knots[s + 1]:
        j = s + 1
        while j < e - 1 and knots[j + 1] <= x:
            j += 1
    dx = x - knots[j]
    value, slope = 0.0, 0.0
    for k in range(WIDTH - 1, -1, -1):
        value = value * dx + coef[j, k]
    for k in range(WIDTH - 1, 0, -1):
        slope = slope * dx + k * coef[j, k]
    return value, slope
