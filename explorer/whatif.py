"""What-if: posture A against posture B, and the grid postures that maximise an objective."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import capacity
from .errors import InputError
from .evaluation import Options, evaluate
from .grid import momentum_transfer_grid
from .groups import GROUPS

QUANTITIES = ("support", "progression", "support capacity", "progression capacity")


def change(a: np.ndarray, b: np.ndarray, floor: float = 1e-9):
    """B - A and the relative change (B - A) / |A| in % (NaN where |A| <= floor: undefined)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    delta = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        pct = np.where(np.abs(a) > floor, 100.0 * delta / np.abs(a), np.nan)
    return delta, pct


def quantity(model, result, name: str, strength: dict[str, float] | None = None) -> np.ndarray:
    """(N, M) one of QUANTITIES: potentials in m s^-2 N^-1, capacities in m s^-2."""
    if name == "support":
        return result.support
    if name == "progression":
        return result.progression
    if name in ("support capacity", "progression capacity"):
        c = capacity.maximum_contributions(model, result, strength)
        return c[:, 1] if name.startswith("support") else c[:, 0]
    raise InputError(f"quantity {name!r}: use one of {', '.join(QUANTITIES)}")


@dataclass(frozen=True)
class SearchResult:
    postures: np.ndarray  # (K, 4) theta1, theta2, theta3, pelvic tilt (deg), best first
    scores: np.ndarray  # (K,)
    objective: str


def posture_search(model, muscles: list[str], quantity_name: str = "support capacity", options: Options | None = None,
                   strength: dict[str, float] | None = None, top: int = 10) -> SearchResult:
    """The grid postures that maximise the sum of `quantity_name` over `muscles` (names or groups)."""
    grid = momentum_transfer_grid()
    res = evaluate(model, grid, options=options, paths=False)
    names = [m for g in muscles for m in GROUPS.get(g, (g,)) if m in res.muscles]
    if not names:
        raise InputError(f"posture search: none of {', '.join(muscles)} is a muscle of this model")
    q = quantity(model, res, quantity_name, strength)
    score = q[:, [res.muscles.index(m) for m in names]].sum(axis=1)
    best = np.argsort(-score, kind="stable")[:top]
    return SearchResult(grid[best], score[best], f"sum of {quantity_name} of {', '.join(muscles)}")
