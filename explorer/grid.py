"""The posture grid of the momentum-transfer phase (Table 1), and its long-table form."""

from __future__ import annotations

import numpy as np

from . import posture

# Table 1, 2D model and pelvic tilt (degrees, 5-degree steps; positive tilt = posterior).
TABLE1 = {"theta1": (-40, 0), "theta2": (75, 100), "theta3": (-150, -60), "pelvic_tilt": (-30, 10)}
STEP_DEG = 5.0


def axis_values(name: str, step: float = STEP_DEG) -> np.ndarray:
    lo, hi = TABLE1[name]
    return np.arange(lo, hi + step / 2, step, dtype=float)


def full_grid(step: float = STEP_DEG) -> np.ndarray:
    """(N, 4) every combination of Table 1's ranges, constraint ignored (theta1, theta2, theta3, tilt)."""
    axes = [axis_values(k, step) for k in ("theta1", "theta2", "theta3", "pelvic_tilt")]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 4)


def momentum_transfer_grid(step: float = STEP_DEG) -> np.ndarray:
    """(9025, 4) the paper's postures: Table 1 in 5-degree steps, theta0 = 0, lumbar flexion <= 90."""
    g = full_grid(step)
    ok = posture.satisfies_constraint(posture.opensim_angles(posture.as_postures(g)))
    return g[ok]


def long_table(result):
    """One row per posture and muscle (pandas DataFrame), with the derived columns."""
    import pandas as pd

    n, m = result.support.shape
    per_posture = {c: result.postures[:, i] for i, c in enumerate(posture.POSTURE_COLUMNS)}
    per_posture.update({f"opensim_{c}": result.opensim_angles[:, i] for i, c in enumerate(posture.OPENSIM_COLUMNS)})
    per_posture.update({"com_x": result.com[:, 0], "com_y": result.com[:, 1], "foot_position": result.foot_position,
                        "valid": result.valid})
    cols = {"posture": np.repeat(np.arange(n), m)}
    cols.update({k: np.repeat(v, m) for k, v in per_posture.items()})
    cols["muscle"] = np.tile(np.array(result.muscles, dtype=object), n)
    cols["support"] = result.support.reshape(-1)
    cols["progression"] = result.progression.reshape(-1)
    cols["length"] = result.lengths.reshape(-1)
    for k, c in enumerate(("hip", "knee", "ankle", "lumbar")):
        cols[f"moment_arm_{c}"] = result.moment_arms[..., k].reshape(-1)
    return pd.DataFrame(cols)
