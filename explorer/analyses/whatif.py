"""What-if: posture A against posture B, and the grid postures that maximise an objective."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.analyses import capacity
from explorer.analyses.groups import GROUPS, combine
from explorer.analyses.quantities import lookup
from explorer.dynamics.evaluation import Options, Result, evaluate
from explorer.dynamics.grid import momentum_transfer_grid
from explorer.errors import InputError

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
    if name not in QUANTITIES:
        raise InputError(f"quantity {name!r}: use one of {', '.join(QUANTITIES)}")
    return lookup(name).of(result, model, strength)


@dataclass(frozen=True)
class Comparison:
    """Posture A against B, per muscle (or per group): support potential (m s^-2 N^-1) and support
    capacity (m s^-2); `*_pct` is the change in % of |A| (NaN where A is ~0)."""

    labels: list[str]
    support_a: np.ndarray
    support_b: np.ndarray
    capacity_a: np.ndarray
    capacity_b: np.ndarray

    @property
    def support_change(self):
        return change(self.support_a, self.support_b)

    @property
    def capacity_change(self):
        return change(self.capacity_a, self.capacity_b)


def comparison(muscles, support_a, support_b, capacity_a, capacity_b, sum_groups: bool = False) -> Comparison:
    """A against B from per-muscle (M,) support potentials and capacities; with `sum_groups`, potentials
    are averaged and capacities summed over each group (groups.combine)."""
    labels, sa = combine(muscles, support_a, sum_groups, "mean")
    _, sb = combine(muscles, support_b, sum_groups, "mean")
    _, ca = combine(muscles, capacity_a, sum_groups, "sum")
    _, cb = combine(muscles, capacity_b, sum_groups, "sum")
    return Comparison(labels, sa, sb, ca, cb)


def compare(model, posture_a, posture_b, options: Options | None = None, strength=None,
            sum_groups: bool = False) -> tuple[Comparison, Result]:
    """Evaluate postures A and B ((4,) or (5,) degrees, same strength what-if) and compare them; also
    returns the Result of both (posture 0 = A, 1 = B)."""
    res = evaluate(model, [posture_a, posture_b], options=options)
    caps = capacity.maximum_contributions(model, res, strength)[:, 1]
    return comparison(res.muscles, res.support[0], res.support[1], caps[0], caps[1], sum_groups), res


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
