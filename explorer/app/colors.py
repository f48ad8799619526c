"""Symmetric diverging colour maps and the quantities the GUI can colour muscles by."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib import colormaps

from explorer import whatif

CMAP_NAME = "RdBu_r"
_LUT = (colormaps[CMAP_NAME](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)


@dataclass(frozen=True)
class Quantity:
    key: str
    label: str  # what it is
    unit: str  # what the displayed numbers are in (after `scale`)
    scale: float  # core units (m s^-2 N^-1, m s^-2 or m) -> displayed units

    @property
    def capacity(self) -> bool:
        """Needs the model and a strength what-if (the core's capacity), not the result alone."""
        return self.key.endswith("_capacity")

    def of(self, res, model=None, strength=None) -> np.ndarray:
        """(N, M) this quantity in core units; capacities (m s^-2 at full activation) from the core's
        `capacity.maximum_contributions(model, res, strength)`."""
        if self.capacity:
            if model is None:
                raise ValueError(f"{self.label} needs the model")
            return whatif.quantity(model, res, self.key.replace("_", " "), strength)
        if self.key == "support":
            return res.support
        if self.key == "progression":
            return res.progression
        return res.moment_arms[..., MOMENT_AXES.index(self.key.split("_")[-1])]


MOMENT_AXES = ("hip", "knee", "ankle", "lumbar")
POTENTIAL_UNIT = "10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9"
CAPACITY_UNIT = "m s\u207b\u00b2"
QUANTITIES = {
    q.label: q
    for q in (
        Quantity("support", "Support potential", POTENTIAL_UNIT, 1e3),
        Quantity("progression", "Progression potential", POTENTIAL_UNIT, 1e3),
        Quantity("support_capacity", "Support capacity", CAPACITY_UNIT, 1.0),
        Quantity("progression_capacity", "Progression capacity", CAPACITY_UNIT, 1.0),
        *(Quantity(f"moment_arm_{a}", f"Moment arm about {a}", "cm", 1e2) for a in MOMENT_AXES),
    )
}


def symmetric_limit(values: np.ndarray, percentile: float = 98.0) -> float:
    """Half-width of a symmetric colour scale: a high percentile of the finite |values| (never 0), so a few
    extreme postures do not wash out every other colour."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    lim = float(np.percentile(v, percentile)) if v.size else 0.0
    return lim if lim > 0 else 1.0


def to_rgb(values: np.ndarray, limit: float) -> np.ndarray:
    """(...,) values -> (..., 3) uint8 on the diverging map over [-limit, limit]."""
    t = np.clip((np.asarray(values, dtype=float) / limit + 1.0) * 0.5, 0.0, 1.0)
    idx = np.nan_to_num(t * 255, nan=127.5).round().astype(int)
    return _LUT[idx]
