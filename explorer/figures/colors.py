"""Symmetric diverging colour maps. The quantities themselves live in the core (explorer.analyses.quantities)."""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps

from explorer.analyses.quantities import CAPACITY_UNIT, MOMENT_AXES, POTENTIAL_UNIT, QUANTITIES, Quantity  # noqa: F401

CMAP_NAME = "RdBu_r"
_LUT = (colormaps[CMAP_NAME](np.linspace(0.0, 1.0, 256))[:, :3] * 255).astype(np.uint8)


def symmetric_limit(values: np.ndarray, percentile: float = 98.0) -> float:
    """Half-width of a symmetric colour scale: a high percentile of the finite |values| (never 0), so a few
    extreme postures do not wash out every other colour."""
    v = np.abs(np.asarray(values, dtype=float))
    v = v[np.isfinite(v) & (v > 0)]
    lim = float(np.percentile(v, percentile)) if v.size else 0.0
    return lim if lim > 0 else 1.0


def to_rgb(values: np.ndarray, limit: float) -> np.ndarray:
    """(...,) values -> (..., 3) uint8 on the diverging map over [-limit, limit]."""
    with np.errstate(invalid="ignore", over="ignore"):
        v = np.asarray(values, dtype=float) * (127.5 / limit) + 127.5  # [-limit, limit] -> [0, 255]
    v = np.clip(np.where(v == v, v, 127.5), 0.0, 255.0)  # NaN: the middle (white)
    return _LUT[np.rint(v).astype(np.intp)]


def srgb_to_linear(rgb) -> np.ndarray:
    """(..., 3) sRGB 0-255 -> the same colours as linear-light 0-255 uint8 (the sRGB transfer curve)."""
    c = np.asarray(rgb, float) / 255
    return np.round(255 * np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)).astype(np.uint8)
