"""Validation on read: numbers a body can have, or a one-line error naming the file and element."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from explorer.errors import ModelError
from explorer.osim.model import Model


def validate(model: Model) -> Model:
    """Refuse a model no body could have (returns it unchanged otherwise): every number finite,
    every body's mass >= 0 (a massless body OpenSim 4.6 loads: the Soccer Kick model's swivel; a
    massless 4-link link is refused where the links are lumped, dynamics.planar) and its inertia
    symmetric with no negative principal moment (a zero one, a point mass or a thin rod, OpenSim 4.6
    loads and uses: leg6dof9musc's toes, 0, 0, 0.0009)."""
    src = Path(model.source).name

    def finite(where: str, *values) -> None:
        for v in values:
            a = np.asarray(v, dtype=float)
            if not np.all(np.isfinite(a)):
                raise ModelError(f"{src}: {where}: non-finite value {np.round(a, 6).tolist()}")

    for b in model.bodies.values():
        where = f"Body {b.name!r}"
        finite(f"{where} mass", b.mass)
        finite(f"{where} mass_center", b.mass_center)
        finite(f"{where} inertia", b.inertia)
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
    for j in model.joints:
        finite(f"Joint {j.name!r}", j.parent_offset, j.parent_orientation, j.child_offset, j.child_orientation)
        for a in j.axes:
            finite(f"Joint {j.name!r} {a.name}", a.axis, *_function_numbers(a.function))
    for m in model.muscles:
        finite(f"Muscle {m.name!r}", m.max_isometric_force, m.optimal_fiber_length, m.tendon_slack_length,
               m.pennation_angle)
        for p in m.points:
            finite(f"Muscle {m.name!r} point {p.name!r}", p.location, *(p.condition[1:] if p.condition else ()))
            for _, f in p.moving or ():
                finite(f"Muscle {m.name!r} point {p.name!r}", *_function_numbers(f))
    return model


def _function_numbers(f) -> list:
    """Every number stored in a function (knots, coefficients, nested functions')."""
    out = []
    for v in vars(f).values():
        if isinstance(v, (int, float, np.ndarray)) and not isinstance(v, bool):
            out.append(v)
        elif hasattr(v, "__dict__") and callable(v):
            out.extend(_function_numbers(v))
    return out
