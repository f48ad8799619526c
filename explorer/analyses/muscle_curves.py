"""The force-velocity and passive force-length curves of a rigid-tendon muscle, as OpenSim 4.6 computes them.

Static optimization's fibre force is F = a F_max f_L(l~) f_V(v~) cos(alpha) + F_max f_PE(l~) cos(alpha);
f_L is capacity's (`capacity.fibre_state`). Here, batched over (N, M) arrays:

- `force_velocity`: f_V at the normalised fibre velocity v~ = v / (max_contraction_velocity x
  optimal_fiber_length) (dimensionless, positive = lengthening), at full activation (Thelen's at
  another activation on request: OpenSim's Thelen f_V depends on it).
- `passive_force_length`: f_PE at the normalised fibre length l~ = l / optimal_fiber_length.
- `normalized_fibre_velocity`: v~ from fibre velocities in m/s.

Thelen2003Muscle (Thelen 2003, eqs 3, 6, 7, as OpenSim's Thelen2003Muscle.cpp has them):
  f_PE = (exp(KshapePassive (l~ - 1) / FmaxMuscleStrain) - 1) / (exp(KshapePassive) - 1) for l~ > 1,
  and 0 for l~ <= 1 (OpenSim's cut: the paper's formula dips below 0 there).
  f_V is defined through its inverse, the velocity from the force (calcdlceN), which at activation 1
  and with fv = force / (a f_L) reads
    v~ = (fv - 1) / (1 + fv / Af)                                  for 0 < fv <= 1,
    v~ = (fv - 1) (Flen - 1) / ((2 + 2 / Af) (Flen - fv))          for 1 < fv < t Flen,
  extended linearly beyond both ends with the end slopes (t = fv_linear_extrap_threshold, 0.95);
  OpenSim inverts it by Newton (calcfvInv) and clamps fv at 0. Solved here in closed form. At
  activation a, v~ is (0.25 + 0.75 a) times the above.
Millard2012EquilibriumMuscle: its ForceVelocityCurve and FiberForceLengthCurve, quintic Bezier
  SmoothSegmentedFunctions (SmoothSegmentedFunctionFactory::createFiberForceVelocityCurve and
  createFiberForceLengthCurve), extended linearly outside their x range with their end slopes.
  OpenSim's quirk: with a rigid tendon (ignore_tendon_compliance) the muscle sets the curve's
  concentric_slope_at_vmax and eccentric_slope_at_vmax to 0 (extendFinalizeFromProperties), so
  `force_velocity` does too; `millard_force_velocity` is the curve as its parameters give it.
  Not a curve: a Millard muscle also pulls with F_max beta v~ along the fibre, beta its
  `fiber_damping` (OpenSim's default 0.1; the undamped model, 0, below 0.001).
All checked against OpenSim in tests/analyses/test_muscle_curves.py.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from explorer.analyses.capacity import MILLARD, THELEN, _bezier_inside, _bezier_table, _corner
from explorer.errors import InputError
from explorer.osim.model import Model, Muscle

MAX_CONTRACTION_VELOCITY = 10.0  # OpenSim's Muscle default, optimal fibre lengths per second


def _scale_curviness(c: float) -> float:
    return 0.1 + 0.8 * c  # SmoothSegmentedFunctionFactory::scaleCurviness


@dataclass(frozen=True)
class ForceVelocity:
    """Millard 2012's ForceVelocityCurve parameters (OpenSim's defaults)."""

    concentric_slope_at_vmax: float = 0.0
    concentric_slope_near_vmax: float = 0.25
    isometric_slope: float = 5.0
    eccentric_slope_at_vmax: float = 0.0
    eccentric_slope_near_vmax: float = 0.15
    max_eccentric_velocity_force_multiplier: float = 1.4
    concentric_curviness: float = 0.6
    eccentric_curviness: float = 0.9


@dataclass(frozen=True)
class FiberForceLength:
    """Millard 2012's FiberForceLengthCurve parameters. Stiffnesses and curviness are optional in
    OpenSim, all three or none: none gives 2 / (e1 - e0), 0.2 and 0.75 (ensureCurveUpToDate)."""

    strain_at_zero_force: float = 0.0
    strain_at_one_norm_force: float = 0.7
    stiffness_at_low_force: float | None = None
    stiffness_at_one_norm_force: float | None = None
    curviness: float | None = None

    def in_use(self) -> tuple[float, float, float]:
        """(stiffness at low force, stiffness at one normalised force, curviness) OpenSim uses."""
        e0, e1 = self.strain_at_zero_force, self.strain_at_one_norm_force
        optional = (self.stiffness_at_low_force, self.stiffness_at_one_norm_force, self.curviness)
        if all(v is None for v in optional):
            return 0.2, 2.0 / (e1 - e0), 0.75
        if any(v is None for v in optional):
            raise InputError("FiberForceLengthCurve: stiffness_at_low_force, stiffness_at_one_norm_force and "
                             "curviness must be given all three or none")
        return optional


# --- Thelen 2003 -------------------------------------------------------------------------------


def thelen_force_velocity(af: float, flen: float, threshold: float, normalized_velocity: np.ndarray) -> np.ndarray:
    """Thelen2003Muscle's f_V at activation 1 (any shape): the closed-form inverse of
    Thelen2003Muscle::calcdlceN with a = 1, clamped at 0 as calcfvInv does."""
    v = np.asarray(normalized_velocity, float)
    c = (2.0 + 2.0 / af) / (flen - 1.0)
    fv0 = threshold * flen  # where the eccentric branch turns linear
    v0 = (fv0 - 1.0) / (c * (flen - fv0))
    slope = (flen - 1.0) / (c * (flen - fv0) ** 2)  # dv~/dfv there
    with np.errstate(divide="ignore", invalid="ignore"):
        concentric = (1.0 + v) / (1.0 - v / af)
        eccentric = (1.0 + c * flen * v) / (1.0 + c * v)
    fv = np.where(v <= 0.0, concentric, np.where(v < v0, eccentric, fv0 + (v - v0) / slope))
    return np.where(v <= -1.0, 0.0, fv)


def thelen_passive_force_length(k_shape_passive: float, strain: float, normalized_length: np.ndarray) -> np.ndarray:
    """Thelen2003Muscle::calcfpe (any shape): 0 up to the optimal length."""
    x = np.asarray(normalized_length, float)
    with np.errstate(over="ignore"):
        f = (np.exp(k_shape_passive * (x - 1.0) / strain) - 1.0) / (np.exp(k_shape_passive) - 1.0)
    return np.where(x > 1.0, f, 0.0)


def _thelen_fv_parameters(m: Muscle) -> tuple[float, float, float]:
    return m.parameter("Af", 0.25), m.parameter("Flen", 1.4), m.parameter("fv_linear_extrap_threshold", 0.95)


def _thelen_fpe_parameters(m: Muscle) -> tuple[float, float]:
    return m.parameter("KshapePassive", 5.0), m.parameter("FmaxMuscleStrain", 0.6)


# --- Millard 2012 ------------------------------------------------------------------------------


def _linear_ends(table, x: np.ndarray, y0: float, dydx0: float, y1: float, dydx1: float) -> np.ndarray:
    """SmoothSegmentedFunction::calcValue (any shape): the Bezier curve on its x range, the end
    lines outside it."""
    xs = table[3]
    x = np.asarray(x, float)
    flat = x.reshape(-1)
    out = np.where(flat < xs[0], y0 + dydx0 * (flat - xs[0]), y1 + dydx1 * (flat - xs[-1]))
    inside = (flat >= xs[0]) & (flat <= xs[-1])
    out[inside] = _bezier_inside(table, flat[inside])
    return out.reshape(x.shape)


@lru_cache(maxsize=32)
def _force_velocity_curve(p: ForceVelocity):
    """createFiberForceVelocityCurve: four corners from (-1, 0) through (0, 1) to (1, fmaxE)."""
    cc, ce = _scale_curviness(p.concentric_curviness), _scale_curviness(p.eccentric_curviness)
    fmax = p.max_eccentric_velocity_force_multiplier
    x_near_c = -0.9
    y_near_c = 0.5 * p.concentric_slope_near_vmax * (x_near_c + 1) + 0.5 * p.concentric_slope_at_vmax * (x_near_c + 1)
    x_near_e = 0.9
    y_near_e = fmax + 0.5 * p.eccentric_slope_near_vmax * (x_near_e - 1) + 0.5 * p.eccentric_slope_at_vmax * (x_near_e - 1)
    corners = [_corner(-1.0, 0.0, p.concentric_slope_at_vmax, x_near_c, y_near_c, p.concentric_slope_near_vmax, cc),
               _corner(x_near_c, y_near_c, p.concentric_slope_near_vmax, 0.0, 1.0, p.isometric_slope, cc),
               _corner(0.0, 1.0, p.isometric_slope, x_near_e, y_near_e, p.eccentric_slope_near_vmax, ce),
               _corner(x_near_e, y_near_e, p.eccentric_slope_near_vmax, 1.0, fmax, p.eccentric_slope_at_vmax, ce)]
    return _bezier_table(np.array([x for x, _ in corners]), np.array([y for _, y in corners]))


def millard_force_velocity(params: ForceVelocity, normalized_velocity: np.ndarray) -> np.ndarray:
    """OpenSim's ForceVelocityCurve(params).calcValue at normalised fibre velocities (any shape)."""
    return _linear_ends(_force_velocity_curve(params), normalized_velocity, 0.0, params.concentric_slope_at_vmax,
                        params.max_eccentric_velocity_force_multiplier, params.eccentric_slope_at_vmax)


@lru_cache(maxsize=32)
def _fiber_force_length_curve(p: FiberForceLength):
    """createFiberForceLengthCurve: a toe corner from (1 + e0, 0) and one up to (1 + e1, 1)."""
    k_low, k_iso, curviness = p.in_use()
    c = _scale_curviness(curviness)
    x_zero, x_iso = 1.0 + p.strain_at_zero_force, 1.0 + p.strain_at_one_norm_force
    dx = min(0.1 / k_iso, 0.1 * (x_iso - x_zero))
    x_low = x_zero + dx
    y_low = k_low * (x_low - (x_zero + 0.5 * dx))
    corners = [_corner(x_zero, 0.0, 0.0, x_low, y_low, k_low, c), _corner(x_low, y_low, k_low, x_iso, 1.0, k_iso, c)]
    return _bezier_table(np.array([x for x, _ in corners]), np.array([y for _, y in corners])), k_iso


def millard_passive_force_length(params: FiberForceLength, normalized_length: np.ndarray) -> np.ndarray:
    """OpenSim's FiberForceLengthCurve(params).calcValue at normalised fibre lengths (any shape)."""
    table, k_iso = _fiber_force_length_curve(params)
    return _linear_ends(table, normalized_length, 0.0, 0.0, 1.0, k_iso)


def _millard_fv_parameters(m: Muscle) -> ForceVelocity:
    """The muscle's ForceVelocityCurve as OpenSim's Millard2012EquilibriumMuscle uses it with a
    rigid tendon: its slopes at vmax set to 0."""
    d = ForceVelocity()
    names = ("concentric_slope_near_vmax", "isometric_slope", "eccentric_slope_near_vmax",
             "max_eccentric_velocity_force_multiplier", "concentric_curviness", "eccentric_curviness")
    return ForceVelocity(**{n: m.parameter(f"ForceVelocityCurve.{n}", getattr(d, n)) for n in names})


def _millard_fpe_parameters(m: Muscle) -> FiberForceLength:
    def optional(n):
        return next((v for k, v in m.parameters if k == f"FiberForceLengthCurve.{n}"), None)

    p = FiberForceLength(m.parameter("FiberForceLengthCurve.strain_at_zero_force", 0.0),
                         m.parameter("FiberForceLengthCurve.strain_at_one_norm_force", 0.7),
                         optional("stiffness_at_low_force"), optional("stiffness_at_one_norm_force"), optional("curviness"))
    try:
        p.in_use()
    except InputError as e:
        raise InputError(f"{m.name}: {e}") from None
    return p


# --- by muscle ---------------------------------------------------------------------------------

MIN_NONZERO_DAMPING = 0.001  # OpenSim's MIN_NONZERO_DAMPING_COEFFICIENT: below it, the undamped Millard model


def fiber_damping(m: Muscle) -> float:
    """beta, the fibre damping a muscle pulls with (F_max beta v~ along the fibre, dimensionless): a Millard 2012
    muscle's fiber_damping, OpenSim's default 0.1 where the file has none and 0 below 0.001 (OpenSim then uses the
    undamped model: Millard2012EquilibriumMuscle::extendFinalizeFromProperties); 0 for Thelen 2003's."""
    if m.kind != MILLARD:
        return 0.0
    beta = m.parameter("fiber_damping", 0.1)
    return beta if beta >= MIN_NONZERO_DAMPING else 0.0


def _muscles(model: Model, muscles: list[str], what: str) -> list[Muscle]:
    ms = [model.muscle(m) for m in muscles]
    unsupported = sorted({m.kind for m in ms} - {THELEN, MILLARD})
    if unsupported:
        raise InputError(f"{model.name}: the {what} curve is known for Thelen 2003 and Millard 2012 muscles; "
                         f"{unsupported[0]} muscles are not supported")
    return ms


def _by_curve(ms: list[Muscle], x: np.ndarray, curve_of, evaluate) -> np.ndarray:
    x = np.asarray(x, float)
    if x.ndim != 2 or x.shape[1] != len(ms):
        raise ValueError(f"expected an (N, {len(ms)}) array, got shape {x.shape}")
    out = np.empty_like(x)
    groups: dict[object, list[int]] = {}
    for j, m in enumerate(ms):
        groups.setdefault((m.kind, curve_of(m)), []).append(j)
    for (kind, params), cols in groups.items():  # one evaluation per distinct curve
        out[:, cols] = evaluate(kind, params, x[:, cols])
    return out


def force_velocity(model: Model, muscles: list[str], normalized_velocity: np.ndarray,
                   activation: float | np.ndarray = 1.0) -> np.ndarray:
    """(N, M) force-velocity multiplier f_V (dimensionless, 1 when isometric) of each muscle at
    (N, M) fibre velocities normalised by max_contraction_velocity x optimal_fiber_length
    (positive = lengthening), as OpenSim 4.6's muscle with a rigid tendon, at full activation.
    Thelen 2003's f_V also depends on activation (its vmax scales by 0.25 + 0.75 a, so
    f_V(v~; a) = f_V(v~ / (0.25 + 0.75 a); 1)): `activation` (broadcast to (N, M), clamped to
    [minimum_activation, 1] as OpenSim does) gives it; Millard 2012's does not depend on it."""
    ms = _muscles(model, muscles, "force-velocity")
    v = np.asarray(normalized_velocity, float)
    if not np.all(np.asarray(activation) == 1.0):
        thelen = np.array([m.kind == THELEN for m in ms])
        a_min = np.array([m.parameter("minimum_activation", 0.01) if m.kind == THELEN else 0.0 for m in ms])
        a = np.clip(np.broadcast_to(np.asarray(activation, float), v.shape), a_min, 1.0)
        v = np.where(thelen, v / (0.25 + 0.75 * a), v)
    return _by_curve(ms, v,
                     lambda m: _thelen_fv_parameters(m) if m.kind == THELEN else _millard_fv_parameters(m),
                     lambda kind, p, v: thelen_force_velocity(*p, v) if kind == THELEN else millard_force_velocity(p, v))


def passive_force_length(model: Model, muscles: list[str], normalized_length: np.ndarray) -> np.ndarray:
    """(N, M) passive force-length multiplier f_PE (dimensionless, in units of F_max) of each muscle
    at (N, M) fibre lengths normalised by optimal_fiber_length, as OpenSim 4.6 computes it."""
    ms = _muscles(model, muscles, "passive force-length")
    return _by_curve(ms, normalized_length,
                     lambda m: _thelen_fpe_parameters(m) if m.kind == THELEN else _millard_fpe_parameters(m),
                     lambda kind, p, x: thelen_passive_force_length(*p, x) if kind == THELEN
                     else millard_passive_force_length(p, x))


def normalized_fibre_velocity(model: Model, muscles: list[str], fibre_velocity: np.ndarray) -> np.ndarray:
    """(N, M) fibre velocities (m/s, positive = lengthening) divided by each muscle's
    max_contraction_velocity (default 10 /s) x optimal_fiber_length (m)."""
    ms = _muscles(model, muscles, "force-velocity")
    v_max = np.array([m.parameter("max_contraction_velocity", MAX_CONTRACTION_VELOCITY) * m.optimal_fiber_length
                      for m in ms])
    return np.asarray(fibre_velocity, float) / v_max
