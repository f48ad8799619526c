"""The posture grid of the momentum-transfer phase (Table 1), at any step, whole or in chunks,
and its long-table form (one row per posture and muscle)."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from explorer.dynamics import posture
from explorer.errors import InputError

# Table 1, 2D model and pelvic tilt (degrees, 5-degree steps; positive tilt = posterior).
TABLE1 = {"theta1": (-40, 0), "theta2": (75, 100), "theta3": (-150, -60), "pelvic_tilt": (-30, 10)}
AXES = ("theta1", "theta2", "theta3", "pelvic_tilt")
STEP_DEG = 5.0
# Beyond this many postures in the box a grid is a typo, not a request (1 deg gives about 4e6).
MAX_GRID_POSTURES = 10**9


def axis_values(name: str, step: float = STEP_DEG) -> np.ndarray:
    lo, hi = TABLE1[name]
    return np.arange(lo, hi + step / 2, step, dtype=float)


def _axes(step: float) -> list[np.ndarray]:
    if not (np.isfinite(step) and step > 0):
        raise InputError(f"grid step {step}: use a positive number of degrees")
    size = np.prod([np.floor((hi - lo) / step + 0.5) + 1 for lo, hi in TABLE1.values()], dtype=float)
    if size > MAX_GRID_POSTURES:
        raise InputError(f"grid step {step}: {size:.3g} postures in Table 1's box, more than {MAX_GRID_POSTURES:.0e}")
    return [axis_values(k, step) for k in AXES]


def full_grid(step: float = STEP_DEG) -> np.ndarray:
    """(N, 4) every combination of Table 1's ranges, constraint ignored (theta1, theta2, theta3, tilt)."""
    return np.stack(np.meshgrid(*_axes(step), indexing="ij"), axis=-1).reshape(-1, 4)


def _constrained(g: np.ndarray) -> np.ndarray:
    return g[posture.satisfies_constraint(posture.opensim_angles(posture.as_postures(g)))]


def momentum_transfer_grid(step: float = STEP_DEG) -> np.ndarray:
    """(9025, 4) the paper's postures: Table 1 in 5-degree steps, theta0 = 0, lumbar flexion <= 90."""
    return _constrained(full_grid(step))


def box_size(step: float = STEP_DEG) -> int:
    """How many postures Table 1's box holds at this step, before the lumbar constraint."""
    return int(np.prod([len(a) for a in _axes(step)]))


def box_postures(step: float, start: int, stop: int) -> np.ndarray:
    """(K, 4) the momentum-transfer postures among rows [start, stop) of `full_grid(step)`, in its
    order, without building the whole box."""
    axes = _axes(step)
    idx = np.unravel_index(np.arange(start, min(stop, box_size(step))), [len(a) for a in axes])
    return _constrained(np.stack([a[i] for a, i in zip(axes, idx)], axis=1))


def grid_chunks(step: float = STEP_DEG, chunk: int = 20_000) -> Iterator[np.ndarray]:
    """`momentum_transfer_grid(step)` in order, as arrays of about `chunk` box rows each (fewer
    postures where the constraint removes some): bounded memory at any step."""
    total = box_size(step)
    for start in range(0, total, chunk):
        yield box_postures(step, start, start + chunk)


@dataclass(frozen=True)
class TableBlock:
    """The long table of N postures, compact: per-posture (N,) and per-muscle (N, M) columns."""

    muscles: list[str]
    per_posture: dict[str, np.ndarray]
    per_muscle: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(next(iter(self.per_posture.values())))

    def columns(self, first: int = 0) -> dict[str, np.ndarray]:
        """One row per posture and muscle; postures numbered from `first`."""
        n, m = len(self), len(self.muscles)
        cols = {"posture": np.repeat(np.arange(first, first + n), m)}
        cols.update({k: np.repeat(v, m) for k, v in self.per_posture.items()})
        cols["muscle"] = np.tile(np.array(self.muscles, dtype=object), n)
        cols.update({k: v.reshape(-1) for k, v in self.per_muscle.items()})
        return cols


def table_block(result) -> TableBlock:
    per_posture = {c: result.postures[:, i] for i, c in enumerate(posture.POSTURE_COLUMNS)}
    per_posture.update({f"opensim_{c}": result.opensim_angles[:, i] for i, c in enumerate(posture.OPENSIM_COLUMNS)})
    per_posture.update({"com_x": result.com[:, 0], "com_y": result.com[:, 1], "foot_position": result.foot_position,
                        "valid": result.valid})
    per_muscle = {"support": result.support, "progression": result.progression, "length": result.lengths}
    for k, c in enumerate(("hip", "knee", "ankle", "lumbar")):
        per_muscle[f"moment_arm_{c}"] = result.moment_arms[..., k]
    return TableBlock(list(result.muscles), {k: np.ascontiguousarray(v) for k, v in per_posture.items()},
                      {k: np.ascontiguousarray(v) for k, v in per_muscle.items()})


def long_table(result):
    """One row per posture and muscle (pandas DataFrame), with the derived columns."""
    import pandas as pd

    return pd.DataFrame(table_block(result).columns())
