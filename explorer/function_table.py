"""Many OpenSim functions as one table of arrays, evaluated by compiled code.

The joint transforms' and moving path points' functions (functions.py) are flattened once per
model into plain arrays, so that a compiled loop (kinematics.py, muscles.py) evaluates any of them
at a scalar with the very arithmetic of its own numpy method: a cubic spline (SimmSpline,
NaturalCubicSpline) by interval search and Horner with the end slope outside its knots, a
piecewise-linear function by its clipped segment, a polynomial by Horner, a MultiplierFunction as
its scale times its inner function.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compiled import jit
from .errors import ModelError
from .functions import (Constant, LinearFunction, MultiplierFunction, PiecewiseLinearFunction,
                        PolynomialFunction, _CubicPieces)

CONSTANT, LINEAR, CUBIC, PIECEWISE_LINEAR, POLYNOMIAL = range(5)


@dataclass(frozen=True, eq=False)
class FunctionTable:
    """F functions: function f is of `kind[f]`, times `scale[f]`; its numbers are `params[f]`
    (constant: value; linear: slope, intercept) or rows start[f] .. start[f] + count[f] of
    `knots` and `coef` (cubic: y, b, c, d at each knot; piecewise linear: y; polynomial: the
    coefficients from the highest order, in coef[:, 0])."""

    kind: np.ndarray  # (F,) int64
    scale: np.ndarray  # (F,)
    params: np.ndarray  # (F, 2)
    start: np.ndarray  # (F,) int64
    count: np.ndarray  # (F,) int64
    knots: np.ndarray  # (K,)
    coef: np.ndarray  # (K, 4)

    def arrays(self) -> tuple[np.ndarray, ...]:
        return self.kind, self.scale, self.params, self.start, self.count, self.knots, self.coef


def function_table(functions) -> FunctionTable:
    """The table of `functions` (a sequence), in their order."""
    kind, scale, params, start, count, knots, coef = [], [], [], [], [], [], []
    for f in functions:
        s = 1.0
        while isinstance(f, MultiplierFunction):
            s *= f.scale
            f = f.function
        p, rows = (0.0, 0.0), np.zeros((0, 4))
        if isinstance(f, Constant):
            k, p = CONSTANT, (f.value, 0.0)
        elif isinstance(f, LinearFunction):
            k, p = LINEAR, (f.slope, f.intercept)
        elif isinstance(f, _CubicPieces):
            k, x, rows = CUBIC, f.x, np.stack([f.y, f.b, f.c, f.d], axis=1)
        elif isinstance(f, PiecewiseLinearFunction):
            k, x = PIECEWISE_LINEAR, np.asarray(f.x, float)
            rows = np.zeros((len(x), 4))
            rows[:, 0] = f.y
        elif isinstance(f, PolynomialFunction):
            k, x = POLYNOMIAL, np.zeros(len(f.coefficients))
            rows = np.zeros((len(x), 4))
            rows[:, 0] = f.coefficients
        else:
            raise ModelError(f"cannot compile function {f!r}")
        kind.append(k)
        scale.append(s)
        params.append(p)
        start.append(len(knots))
        count.append(len(rows))
        if len(rows):
            knots.extend(x)
            coef.extend(rows)
    return FunctionTable(np.array(kind, np.int64), np.array(scale, float), np.array(params, float).reshape(-1, 2),
                         np.array(start, np.int64), np.array(count, np.int64), np.array(knots, float),
                         np.array(coef, float).reshape(-1, 4))


@jit
def function_value(kind, scale, params, start, count, knots, coef, f, x):
    """(value, derivative) of function f of the table at the scalar x."""
    k = kind[f]
    if k == CONSTANT:
        return scale[f] * params[f, 0], 0.0
    if k == LINEAR:
        return scale[f] * (params[f, 0] * x + params[f, 1]), scale[f] * params[f, 0]
    s, n = start[f], count[f]
    if k == POLYNOMIAL:
        value, slope = 0.0, 0.0
        for i in range(n):
            value = value * x + coef[s + i, 0]
        for i in range(n - 1):
            slope = slope * x + (n - 1 - i) * coef[s + i, 0]
        return scale[f] * value, scale[f] * slope
    # The interval: searchsorted(knots, x, side="right") - 1, clipped to 0 .. n - 2.
    i = 0
    while i < n - 2 and knots[s + i + 1] <= x:
        i += 1
    j = s + i
    dx = x - knots[j]
    if k == PIECEWISE_LINEAR:
        slope = (coef[j + 1, 0] - coef[j, 0]) / (knots[j + 1] - knots[j])
        return scale[f] * (coef[j, 0] + dx * slope), scale[f] * slope
    if x < knots[s]:  # outside the knots OpenSim extrapolates along the end slope
        return scale[f] * (coef[s, 0] + (x - knots[s]) * coef[s, 1]), scale[f] * coef[s, 1]
    e = s + n - 1
    if x > knots[e]:
        return scale[f] * (coef[e, 0] + (x - knots[e]) * coef[e, 1]), scale[f] * coef[e, 1]
    y, b, c, d = coef[j, 0], coef[j, 1], coef[j, 2], coef[j, 3]
    return scale[f] * (y + dx * (b + dx * (c + dx * d))), scale[f] * (b + dx * (2.0 * c + 3.0 * dx * d))
