"""Capacity: what a muscle can do at most, not per newton (beyond the paper).

maximum contribution = potential x F_max x f_L(l~) x cos(alpha), with a rigid tendon: the fibre
length follows from the path length, the tendon slack length and a constant-width pennation model
(OpenSim's MuscleFixedWidthPennationModel), and f_L is the muscle class's active force-length
curve: Thelen 2003's exp(-(l~ - 1)^2 / KshapeActive), or Millard 2012's ActiveForceLengthCurve
(five quintic Bezier corners, `millard_active_force_length`), as a rigid-tendon Millard muscle holds it
(`active_force_length_curve`: its minimum value 0). All of that is checked against OpenSim in
tests/analyses/test_capacity.py.

The set of COM accelerations all muscles together can produce with activations in [0, 1] is the
Minkowski sum of the segments [0, c_i]: a zonotope in the sagittal plane.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from explorer.analyses.groups import GROUPS
from explorer.errors import InputError
from explorer.osim.model import ActiveForceLength, Model, Muscle

# OpenSim's default maximum pennation angle, acos(0.1): where the fixed-width model stops shortening.
MAX_PENNATION = float(np.arccos(0.1))
THELEN, MILLARD = "Thelen2003Muscle", "Millard2012EquilibriumMuscle"


def _corner(x0, y0, dydx0, x1, y1, dydx1, c):
    """SegmentedQuinticBezierToolkit::calcQuinticBezierCornerControlPoints: the 6 control points
    (x, y) of a C-shaped corner from (x0, y0) with slope dydx0 to (x1, y1) with slope dydx1."""
    if abs(dydx0 - dydx1) > np.sqrt(np.finfo(float).eps):
        xc = (y1 - y0 - x1 * dydx1 + x0 * dydx0) / (dydx0 - dydx1)
    else:
        xc = (x1 + x0) / 2
    yc = (xc - x1) * dydx1 + y1
    x0m, y0m = x0 + c * (xc - x0), y0 + c * (yc - y0)
    x1m, y1m = x1 + c * (xc - x1), y1 + c * (yc - y1)
    return np.array([x0, x0m, x0m, x1m, x1m, x1]), np.array([y0, y0m, y0m, y1m, y1m, y1])


def _millard_control_points(p: ActiveForceLength) -> tuple[np.ndarray, np.ndarray]:
    """(5, 6) x and y control points of SmoothSegmentedFunctionFactory::
    createFiberActiveForceLengthCurve(x0, x1, x2 = 1, x3, ylow, dydx, curviness = 1)."""
    x0, x1, x2, x3 = p.min_norm_active_fiber_length, p.transition_norm_fiber_length, 1.0, p.max_norm_active_fiber_length
    ylow, dydx, c = p.minimum_value, p.shallow_ascending_slope, 0.1 + 0.8 * 1.0  # scaleCurviness(1)
    dx = 0.05 * x2
    xs = x2 - dx
    y0, dydx0 = 0.0, 0.0
    y1 = 1 - dydx * (xs - x1)
    dydx01 = 1.25 * (y1 - y0) / (x1 - x0)
    x01, y01 = x0 + 0.5 * (x1 - x0), y0 + 0.5 * (y1 - y0)
    x1s, y1s = x1 + 0.5 * (xs - x1), y1 + 0.5 * (1 - y1)
    y2, dydx2, y3, dydx3 = 1.0, 0.0, 0.0, 0.0
    x23, y23 = (x2 + dx) + 0.5 * (x3 - (x2 + dx)), y2 + 0.5 * (y3 - y2)
    dydx23 = (y3 - y2) / ((x3 - dx) - (x2 + dx))
    corners = [_corner(x0, ylow, dydx0, x01, y01, dydx01, c), _corner(x01, y01, dydx01, x1s, y1s, dydx, c),
               _corner(x1s, y1s, dydx, x2, y2, dydx2, c), _corner(x2, y2, dydx2, x23, y23, dydx23, c),
               _corner(x23, y23, dydx23, x3, ylow, dydx3, c)]
    return np.array([cx for cx, _ in corners]), np.array([cy for _, cy in corners])


def _power_basis(pts: np.ndarray) -> np.ndarray:
    """(K, 6) Bezier control points -> (K, 6) coefficients of u^5 .. u^0 (for np.polyval-style Horner)."""
    b = np.array([[-1, 5, -10, 10, -5, 1], [5, -20, 30, -20, 5, 0], [-10, 30, -30, 10, 0, 0],
                  [10, -20, 10, 0, 0, 0], [-5, 5, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0]], float)
    return pts @ b.T


def _horner(c: np.ndarray, u: np.ndarray) -> np.ndarray:
    out = c[:, 0].copy()
    for k in range(1, c.shape[1]):
        out = out * u + c[:, k]
    return out


def _bezier_table(cx: np.ndarray, cy: np.ndarray):
    """A SmoothSegmentedFunction's quintic Bezier segments ((K, 6) control points, x increasing
    along the whole curve) ready for `_bezier_inside`: power-basis x, y and dx/du, and a table of
    (x, segment + u) that gives every Newton start value."""
    px, py = _power_basis(cx), _power_basis(cy)
    dpx = px[:, :-1] * np.arange(5, 0, -1)
    u = np.linspace(0.0, 1.0, 129)
    xs = np.concatenate([_horner(np.repeat(px[k:k + 1], len(u), 0), u)[:-1] for k in range(len(px))] + [cx[-1:, -1]])
    us = np.concatenate([k + u[:-1] for k in range(len(px))] + [np.array([len(px) - 1e-12])])
    return px, py, dpx, xs, us


def _bezier_inside(table, xi: np.ndarray) -> np.ndarray:
    """y at 1-D x within the curve's x range [xs[0], xs[-1]]: on the segment whose x range holds x,
    the Bezier parameter u solved from x(u) = x (Newton from the tabulated start, to OpenSim's
    100 eps), then y(u)."""
    px, py, dpx, xs, us = table
    g = np.interp(xi, xs, us)
    seg = np.minimum(g.astype(int), len(px) - 1)
    u = g - seg
    cx, cy, cd = px[seg], py[seg], dpx[seg]
    for _ in range(4):
        slope = _horner(cd, u)
        f = _horner(cx, u) - xi
        u = np.clip(u - np.where(slope > 0, f / np.where(slope > 0, slope, 1.0), 0.0), 0.0, 1.0)
    return _horner(cy, u)


@lru_cache(maxsize=32)
def _millard_curve(params: ActiveForceLength):
    return _bezier_table(*_millard_control_points(params))


def millard_active_force_length(params: ActiveForceLength, normalized: np.ndarray) -> np.ndarray:
    """Millard 2012's active force-length multiplier at normalised fibre lengths (any shape), as
    OpenSim's SmoothSegmentedFunction computes it: on the corner whose x range holds l~, the Bezier
    parameter u solved from x(u) = l~ (Newton from a tabulated start, to OpenSim's 100 eps), then
    y(u); the minimum value outside [min, max] active fibre length."""
    table = _millard_curve(params)
    xs = table[3]
    x = np.asarray(normalized, float)
    flat = x.reshape(-1)
    out = np.full(flat.shape, params.minimum_value)
    inside = (flat >= xs[0]) & (flat <= xs[-1])
    out[inside] = _bezier_inside(table, flat[inside])
    return out.reshape(x.shape)


def active_force_length_curve(m: Muscle) -> ActiveForceLength:
    """A Millard 2012 muscle's ActiveForceLengthCurve as the muscle uses it with a rigid tendon, as everything here
    has: OpenSim's Millard2012EquilibriumMuscle (extendFinalizeFromProperties) sets the curve's minimum value to 0
    with a rigid tendon or fibre damping, whatever the file says (the curve's own default is 0.1)."""
    afl = m.active_force_length or ActiveForceLength()
    if afl.minimum_value > 0.0:
        afl = dataclasses.replace(afl, minimum_value=0.0)
    return afl


def _minimum_fibre_lengths(m: Muscle, width: float) -> tuple[float, float, float]:
    """The pennation model's shortest fibre and its length along the tendon (OpenSim's
    MuscleFixedWidthPennationModel), and the muscle's clamp: for Millard 2012 also the force-length
    curve's minimum active length (Millard2012EquilibriumMuscle::clampFiberLength)."""
    max_pennation = m.parameter("maximum_pennation_angle", MAX_PENNATION) if m.kind == MILLARD else MAX_PENNATION
    pennated = width / np.sin(max_pennation)
    clamp = pennated
    if m.kind == MILLARD:
        afl = m.active_force_length or ActiveForceLength()
        clamp = max(np.finfo(float).eps ** 0.875, afl.min_norm_active_fiber_length * m.optimal_fiber_length, pennated)
    return pennated, pennated * np.cos(max_pennation), clamp


@dataclass(frozen=True)
class FibreState:
    length: np.ndarray  # (N, M) m
    normalized: np.ndarray  # (N, M) fibre length / optimal fibre length
    pennation: np.ndarray  # (N, M) rad
    active_force_length: np.ndarray  # (N, M) f_L in [0, 1]


def fibre_state(model: Model, muscles: list[str], lengths: np.ndarray) -> FibreState:
    """Rigid-tendon fibre state of each muscle from its path length (N, M) in m."""
    ms = [model.muscle(m) for m in muscles]
    unsupported = sorted({m.kind for m in ms} - {THELEN, MILLARD})
    if unsupported:
        raise InputError(f"{model.name}: capacity knows the Thelen 2003 and Millard 2012 force-length curves; "
                         f"{unsupported[0]} muscles are not supported")
    l_opt = np.array([m.optimal_fiber_length for m in ms])
    l_ts = np.array([m.tendon_slack_length for m in ms])
    width = l_opt * np.sin([m.pennation_angle for m in ms])  # constant fibre width (thickness)
    pennated, pennated_along, clamp = np.array([_minimum_fibre_lengths(m, w) for m, w in zip(ms, width)]).T
    along = lengths - l_ts  # the fibre's projection on the line of action
    length = np.where(along >= pennated_along, np.sqrt(along ** 2 + width ** 2), pennated)
    length = np.maximum(length, clamp)
    # A fibre of no width (pennation 0) stays unpennated even when slack shortens it to nothing.
    sine = np.divide(width, length, out=np.zeros(np.broadcast_shapes(np.shape(width), length.shape)), where=length > 0)
    pennation = np.arcsin(np.clip(sine, 0.0, 1.0))
    normalized = length / l_opt
    k_shape = np.array([m.k_shape_active for m in ms])
    f_l = np.exp(-((normalized - 1.0) ** 2) / k_shape)  # Thelen 2003
    curves: dict[ActiveForceLength, list[int]] = {}
    for j, m in enumerate(ms):
        if m.kind == MILLARD:
            curves.setdefault(active_force_length_curve(m), []).append(j)
    for params, cols in curves.items():  # one evaluation per distinct curve
        f_l[:, cols] = millard_active_force_length(params, normalized[:, cols])
    return FibreState(length, normalized, pennation, f_l)


# A what-if scales a muscle's F_max; ten times its strength is past any training, 1e308 a typo.
MAX_STRENGTH_FACTOR = 10.0


def strength_factors(muscles: list[str], scale: dict[str, float] | None) -> np.ndarray:
    """(M,) F_max multipliers from {muscle or group name: factor} (e.g. {"quadriceps": 0.6})."""
    f = np.ones(len(muscles))
    for name, factor in (scale or {}).items():
        if not np.isfinite(factor) or not 0 <= factor <= MAX_STRENGTH_FACTOR:
            raise InputError(f"strength factor for {name!r} is {factor:g}: use a value from 0 to {MAX_STRENGTH_FACTOR:g}")
        members = GROUPS.get(name, (name,))
        hit = [i for i, m in enumerate(muscles) if m in members]
        if not hit:
            raise InputError(f"strength: {name!r} is neither a muscle of this model nor a group with members in it")
        f[hit] *= factor
    return f


def maximum_contributions(model: Model, result, strength: dict[str, float] | None = None) -> np.ndarray:
    """(N, 2, M) the largest COM acceleration (m s^-2) each muscle can produce alone at full
    activation: row 0 progression, row 1 support."""
    fs = fibre_state(model, result.muscles, result.lengths)
    f_max = np.array([model.muscle(m).max_isometric_force for m in result.muscles]) * strength_factors(result.muscles, strength)
    force = f_max * fs.active_force_length * np.cos(fs.pennation)  # (N, M) N along the tendon
    return result.task_potentials * force[:, None, :]


def zonotope(generators: np.ndarray) -> np.ndarray:
    """Vertices (counter-clockwise) of {sum_i a_i g_i : a_i in [0, 1]} for (K, 2) generators."""
    g = np.asarray(generators, float)
    g = g[np.linalg.norm(g, axis=1) > 0]
    if len(g) == 0:
        return np.zeros((1, 2))
    # Turn every generator into the upper half-plane: a g = g + (1 - a)(-g).
    down = (g[:, 1] < 0) | ((g[:, 1] == 0) & (g[:, 0] < 0))
    start = g[down].sum(axis=0)
    h = np.where(down[:, None], -g, g)
    h = h[np.argsort(np.arctan2(h[:, 1], h[:, 0]), kind="stable")]
    # Lowest vertex first; adding generators in angle order walks the lower-right boundary,
    # subtracting them again walks back along the upper-left one.
    path = np.concatenate([np.zeros((1, 2)), np.cumsum(h, axis=0)])
    upper = path[-1] - np.cumsum(h, axis=0)[:-1]
    return start + np.concatenate([path, upper])
