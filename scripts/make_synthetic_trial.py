"""Write the synthetic sit-to-stand trial bundled for the default demo.

    python scripts/make_synthetic_trial.py

SYNTHETIC: not a recording. A smooth (C1, Catmull-Rom) path at 60 fps through hand-chosen
keyframes: seated (the paper's initial posture), trunk flexion with anterior pelvic tilt, seat-off,
the momentum-transfer phase (kept inside Table 1's ranges and marked), extension, standing.
"""

from pathlib import Path

import numpy as np
import pandas as pd

OUT = Path(__file__).resolve().parent.parent / "assets" / "trials" / "synthetic_sit_to_stand.csv"
FPS = 60.0
# time (s): theta1, theta2, theta3, pelvic tilt (deg; tilt negative = anterior)
KEYFRAMES = np.array([
    [0.00, 0.0, 90.0, -90.0, 0.0],    # seated
    [0.40, -10.0, 95.0, -125.0, -20.0],  # trunk flexion, pelvis tilts anteriorly
    [0.55, -25.0, 92.0, -140.0, -25.0],  # seat-off: momentum transfer begins
    [0.70, -30.0, 80.0, -120.0, -20.0],  # peak dorsiflexion: momentum transfer ends
    [1.00, -10.0, 30.0, -40.0, -8.0],   # extension
    [1.30, 0.0, 2.0, -2.0, 0.0],     # standing
])
MOMENTUM_TRANSFER = (0.55, 0.70)


def catmull_rom(t: np.ndarray, keys: np.ndarray) -> np.ndarray:
    """C1 cubic Hermite through the keyframes, tangents from the neighbours (zero at the ends)."""
    times, values = keys[:, 0], keys[:, 1:]
    slopes = np.zeros_like(values)
    slopes[1:-1] = (values[2:] - values[:-2]) / (times[2:] - times[:-2])[:, None]
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    h = times[i + 1] - times[i]
    s = ((t - times[i]) / h)[:, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * values[i] + h10 * h[:, None] * slopes[i] + h01 * values[i + 1] + h11 * h[:, None] * slopes[i + 1]


def main() -> None:
    t = np.round(np.arange(0.0, KEYFRAMES[-1, 0] + 1e-9, 1.0 / FPS), 6)
    angles = catmull_rom(t, KEYFRAMES)
    table = pd.DataFrame({"time": t, "theta1": angles[:, 0], "theta2": angles[:, 1], "theta3": angles[:, 2],
                          "pelvic_tilt": angles[:, 3],
                          "momentum_transfer": ((t >= MOMENTUM_TRANSFER[0]) & (t <= MOMENTUM_TRANSFER[1])).astype(int)})
    OUT.parent.mkdir(parents=True, exist_ok=True)
    with OUT.open("w") as f:
        f.write("# SYNTHETIC sit-to-stand (not a recording), made by scripts/make_synthetic_trial.py\n")
        table.round(4).to_csv(f, index=False)
    print(f"{OUT}: {len(t)} frames, {int(table.momentum_transfer.sum())} in momentum transfer")


if __name__ == "__main__":
    main()
