"""The scalar functions OpenSim models use for joint transforms and moving path points.

Each function maps a coordinate value (array, any shape) to a value and a derivative of the same
shape. The splines reproduce OpenSim's own evaluation, extrapolation included: the models do not
clamp coordinates, and Table 1 reaches beyond some of their ranges.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import ModelError
from explorer.osim.splines import (  # noqa: F401  (the splines are functions of this module too)
    GCVSpline,
    NaturalCubicSpline,
    SimmSpline,
    _check_knots,
    _CubicPieces,
    gcv_spline,
    natural_cubic_spline,
    simm_spline,
)


@dataclass(frozen=True)
class Constant:
    value: float

    def __call__(self, x):
        return np.full(np.shape(x), self.value, dtype=float)

    def derivative(self, x):
        return np.zeros(np.shape(x))

    @property
    def is_constant(self) -> bool:
        return True


@dataclass(frozen=True)
class LinearFunction:
    slope: float
    intercept: float

    def __call__(self, x):
        return self.slope * np.asarray(x, dtype=float) + self.intercept

    def derivative(self, x):
        return np.full(np.shape(x), self.slope, dtype=float)

    is_constant = False


@dataclass(frozen=True)
class PiecewiseLinearFunction:
    x: np.ndarray
    y: np.ndarray

    def __post_init__(self):
        _check_knots("PiecewiseLinearFunction", np.asarray(self.x), np.asarray(self.y), 2)

    def _slopes(self):
        return np.diff(self.y) / np.diff(self.x)

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, len(self.x) - 2)
        return self.y[i] + (x - self.x[i]) * self._slopes()[i]

    def derivative(self, x):
        x = np.asarray(x, dtype=float)
        i = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, len(self.x) - 2)
        return self._slopes()[i]

    is_constant = False


@dataclass(frozen=True)
class MultiplierFunction:
    scale: float
    function: object

    def __call__(self, x):
        return self.scale * self.function(x)

    def derivative(self, x):
        return self.scale * self.function.derivative(x)

    @property
    def is_constant(self) -> bool:
        return self.function.is_constant


@dataclass(frozen=True)
class PolynomialFunction:
    """OpenSim's PolynomialFunction: coefficients from the highest order to the constant."""

    coefficients: tuple[float, ...]

    def __post_init__(self):
        if not self.coefficients or not all(np.isfinite(self.coefficients)):
            raise ModelError("PolynomialFunction: needs at least one finite coefficient")

    def __call__(self, x):
        x = np.asarray(x, dtype=float)
        value = np.zeros(x.shape)
        for c in self.coefficients:  # Horner
            value = value * x + c
        return value

    def derivative(self, x):
        x = np.asarray(x, dtype=float)
        n = len(self.coefficients) - 1
        slope = np.zeros(x.shape)
        for i, c in enumerate(self.coefficients[:-1]):
            slope = slope * x + (n - i) * c
        return slope

    @property
    def is_constant(self) -> bool:
        return len(self.coefficients) == 1 or not any(self.coefficients[:-1])


Function = (Constant | LinearFunction | SimmSpline | NaturalCubicSpline | PiecewiseLinearFunction | MultiplierFunction
            | PolynomialFunction | GCVSpline)


def to_dict(f) -> dict:
    """A JSON-ready description from which `from_dict` rebuilds the identical function."""
    if isinstance(f, Constant):
        return {"type": "Constant", "value": f.value}
    if isinstance(f, LinearFunction):
        return {"type": "LinearFunction", "coefficients": [f.slope, f.intercept]}
    if isinstance(f, (SimmSpline, NaturalCubicSpline, PiecewiseLinearFunction)):
        return {"type": type(f).__name__, "x": f.x.tolist(), "y": f.y.tolist()}
    if isinstance(f, MultiplierFunction):
        return {"type": "MultiplierFunction", "scale": f.scale, "function": to_dict(f.function)}
    if isinstance(f, PolynomialFunction):
        return {"type": "PolynomialFunction", "coefficients": list(f.coefficients)}
    if isinstance(f, GCVSpline):
        return {"type": "GCVSpline", "half_order": f.half_order, "x": f.x.tolist(), "y": f.y.tolist()}
    raise ModelError(f"cannot serialise function {f!r}")


def from_dict(d: dict):
    kind = d["type"]
    if kind == "Constant":
        return Constant(float(d["value"]))
    if kind == "LinearFunction":
        return LinearFunction(*map(float, d["coefficients"]))
    if kind == "SimmSpline":
        return simm_spline(d["x"], d["y"])
    if kind == "NaturalCubicSpline":
        return natural_cubic_spline(d["x"], d["y"])
    if kind == "PiecewiseLinearFunction":
        return PiecewiseLinearFunction(np.asarray(d["x"], float), np.asarray(d["y"], float))
    if kind == "MultiplierFunction":
        return MultiplierFunction(float(d["scale"]), from_dict(d["function"]))
    if kind == "PolynomialFunction":
        return PolynomialFunction(tuple(map(float, d["coefficients"])))
    if kind == "GCVSpline":
        return gcv_spline(d["x"], d["y"], int(d["half_order"]))
    raise ModelError(f"unsupported function type {kind!r}")
