"""Validation on read: numbers a body can have, or a one-line error naming the file and element."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from explorer.errors import ModelError
from explorer.osim.model import Model

# Magnitudes no musculoskeletal model reaches: a value beyond them is a damaged file, refused where it is
# read (past them the 4-link dynamics overflows, or its mass matrix loses its positive definiteness).
MAX_LENGTH_M = 100.0  # offsets, mass centres, path points, wrap cylinders, coordinate translations
MAX_MASS_KG = 1e4
MAX_INERTIA = 1e4  # kg m^2
MAX_FORCE_N = 1e6  # a muscle's max_isometric_force
MAX_FUNCTION = 1e4  # knots and coefficients of a joint's or a moving point's function (rad or m)
MAX_GRAVITY = 1e3  # m s^-2


def validate(model: Model) -> Model:
    """Refuse a model no body could have (returns it unchanged otherwise): every number finite,
    every body's mass >= 0 (a massless body OpenSim 4.6 loads: the Soccer Kick model's swivel; a
    massless 4-link link is refused where the links are lumped, dynamics.planar) and its inertia
    symmetric with no negative principal moment (a zero one, a point mass or a thin rod, OpenSim 4.6
    loads and uses: leg6dof9musc's toes, 0, 0, 0.0009). Every magnitude within what a body can have (MAX_*:
    past them the 4-link dynamics overflows, e.g. a mass centre at -1e308 made its mass matrix lose positive
    definiteness), and every name a joint, muscle or constraint uses one the model has (_references)."""
    src = Path(model.source).name
    _references(model, src)

    def finite(where: str, *values) -> None:
        for v in values:
            try:
                a = np.asarray(v, dtype=float)
            except (OverflowError, TypeError, ValueError):  # a JSON form's 10**400, a string or a list of lists
                raise ModelError(f"{src}: {where}: {str(v)[:40]!r} is not a finite number") from None
            if not np.all(np.isfinite(a)):
                raise ModelError(f"{src}: {where}: non-finite value {np.round(a, 6).tolist()}")

    def bounded(where: str, limit: float, unit: str, *values) -> None:
        finite(where, *values)
        for v in values:
            a = np.asarray(v, dtype=float)
            if a.size and np.abs(a).max() > limit:
                raise ModelError(f"{src}: {where}: {_shown(a)} {unit}, beyond the +-{limit:g} {unit} of any body")

    def three(where: str, *values) -> None:
        """x y z: three numbers each (a JSON form's location may hold two, four or a list of lists)."""
        for v in values:
            if np.shape(v) != (3,):
                raise ModelError(f"{src}: {where}: {str(np.asarray(v).tolist())[:60]} is not three numbers (x y z)")

    def function(where: str, f) -> None:
        """Every number a function holds finite; those its file states (knots, coefficients, values, scales)
        bounded: a fitted spline's own coefficients may be larger where its knots are close."""
        finite(where, *_function_numbers(f))
        bounded(where, MAX_FUNCTION, "(rad or m)", *_function_numbers(f, _STATED))

    bounded("gravity", MAX_GRAVITY, "m/s^2", model.gravity)
    three("gravity", model.gravity)
    for b in model.bodies.values():
        where = f"Body {b.name!r}"
        bounded(f"{where} mass", MAX_MASS_KG, "kg", b.mass)
        bounded(f"{where} mass_center", MAX_LENGTH_M, "m", b.mass_center)
        three(f"{where} mass_center", b.mass_center)
        bounded(f"{where} inertia", MAX_INERTIA, "kg m^2", b.inertia)
        for w in b.wrap_objects:
            bounded(f"{where} wrap object {w.name!r}", MAX_LENGTH_M, "m", w.radius, w.length, w.translation)
            finite(f"{where} wrap object {w.name!r}", w.rotation)
            three(f"{where} wrap object {w.name!r}", w.translation, w.rotation)
        if b.mass < 0:
            raise ModelError(f"{src}: {where}: mass {b.mass:g} kg, must not be negative")
        inertia = np.asarray(b.inertia, dtype=float)
        scale = np.abs(inertia).max()
        if inertia.shape != (3, 3) or not np.allclose(inertia, inertia.T, rtol=0, atol=1e-12 * scale):
            raise ModelError(f"{src}: {where}: inertia is not a symmetric 3x3 matrix")
        moments = np.linalg.eigvalsh(inertia)
        shown = ", ".join(f"{m:.4g}" for m in moments)
        if not (moments >= -1e-12 * max(scale, 1e-300)).all():  # rounding of eigvalsh on a zero moment
            raise ModelError(f"{src}: {where}: inertia principal moments {shown} kg m^2, none may be negative")
        # The triangle inequality (largest moment <= sum of the other two) is not enforced: OpenSim
        # 4.6 loads and uses such an inertia unchanged, and LaiUhlrich2022's toes (like early gait23
        # models') carry one (0.0001, 0.0002, 0.001 kg m^2).
    for c in model.coordinates.values():
        finite(f"Coordinate {c.name!r}", c.default, c.range)
        if c.rotational:
            bounded(f"Coordinate {c.name!r} default_value", MAX_FUNCTION, "rad", c.default)
        else:
            bounded(f"Coordinate {c.name!r} default_value", MAX_LENGTH_M, "m", c.default)
    for j in model.joints:
        bounded(f"Joint {j.name!r} offset", MAX_LENGTH_M, "m", j.parent_offset, j.child_offset)
        finite(f"Joint {j.name!r}", j.parent_orientation, j.child_orientation)
        three(f"Joint {j.name!r}", j.parent_offset, j.child_offset, j.parent_orientation, j.child_orientation)
        for a in j.axes:
            finite(f"Joint {j.name!r} {a.name}", a.axis)
            three(f"Joint {j.name!r} {a.name} axis", a.axis)
            function(f"Joint {j.name!r} {a.name} function", a.function)
    for k in model.constraints:
        bounded(f"Constraint {k.name!r} scale_factor", MAX_FUNCTION, "(a factor)", k.scale_factor)
        function(f"Constraint {k.name!r} function", k.function)
    for m in model.muscles:
        where = f"Muscle {m.name!r}"
        bounded(f"{where} max_isometric_force", MAX_FORCE_N, "N", m.max_isometric_force)
        bounded(f"{where} fibre and tendon lengths", MAX_LENGTH_M, "m", m.optimal_fiber_length, m.tendon_slack_length)
        finite(where, m.pennation_angle)
        for name, value in m.parameters:
            finite(f"{where} {name}", value)
        for p in m.points:
            bounded(f"{where} point {p.name!r}", MAX_LENGTH_M, "m", p.location)
            three(f"{where} point {p.name!r} location", p.location)
            finite(f"{where} point {p.name!r}", *(p.condition[1:] if p.condition else ()))
            for _, f in p.moving or ():
                function(f"{where} point {p.name!r} function", f)
    return model


def _references(model: Model, src: str) -> None:
    """Every name a joint, a muscle or a constraint uses is one the model has, and each joint's parent is
    placed before it: the .osim reader checks these as it reads; the JSON form is checked here."""
    def fail(what: str) -> ModelError:
        return ModelError(f"{src}: {what}")

    placed = {"ground"}
    for j in model.joints:
        if j.parent not in placed:
            raise fail(f"Joint {j.name!r}: parent {j.parent!r} is not placed before it (unknown, or a loop)")
        if j.child not in model.bodies or j.child in placed:
            raise fail(f"Joint {j.name!r}: child {j.child!r} is not a body, or has two parent joints")
        placed.add(j.child)
        for c in (*j.coordinates, *(a.coordinate for a in j.axes if a.coordinate)):
            if c not in model.coordinates:
                raise fail(f"Joint {j.name!r}: unknown coordinate {c!r}")
        for a in j.axes:
            if not np.abs(np.asarray(a.axis, dtype=float)).max() > 0:
                raise fail(f"Joint {j.name!r} {a.name}: zero axis")
    wraps = {w.name for b in model.bodies.values() for w in b.wrap_objects}
    for m in model.muscles:
        for p in m.points:
            used = [p.condition[0]] if p.condition else []
            used += [c for c, _ in p.moving or ()]
            if p.body not in model.bodies:
                raise fail(f"Muscle {m.name!r} point {p.name!r}: unknown body {p.body!r}")
            unknown = [c for c in used if c not in model.coordinates]
            if unknown:
                raise fail(f"Muscle {m.name!r} point {p.name!r}: unknown coordinate {unknown[0]!r}")
        for w in m.wraps:
            if w.wrap_object not in wraps:
                raise fail(f"Muscle {m.name!r}: unknown wrap object {w.wrap_object!r}")
            lo, hi = (int(r) - 1 if r >= 1 else d for r, d in zip(w.range, (0, len(m.points) - 1)))
            if not 0 <= lo <= hi < len(m.points):
                raise fail(f"Muscle {m.name!r}: wrap range {list(w.range)} is outside its {len(m.points)} points")
        if len(m.points) < 2:
            raise fail(f"Muscle {m.name!r}: a path needs at least two points")
    for k in model.constraints:
        for c in (k.dependent, k.independent):
            if c not in model.coordinates:
                raise fail(f"Constraint {k.name!r}: unknown coordinate {c!r}")


def _shown(a: np.ndarray) -> str:
    """The largest value of `a` by magnitude, as the file would write it."""
    return f"{a.reshape(-1)[np.abs(a).argmax()]:g}"


_STATED = {"value", "slope", "intercept", "x", "y", "coefficients", "scale"}  # what a function's file element says


def _function_numbers(f, names: set | None = None) -> list:
    """Every number stored in a function (knots, coefficients, nested functions'), or only those of `names`."""
    out = []
    for k, v in vars(f).items():
        if isinstance(v, (int, float, np.ndarray, tuple)) and not isinstance(v, bool):
            if names is None or k in names:
                out.append(v)
        elif hasattr(v, "__dict__") and callable(v):
            out.extend(_function_numbers(v, names))
    return out
