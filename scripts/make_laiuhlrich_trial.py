"""Write a bundled OpenCap trial as OpenCap writes it for its LaiUhlrich2022 model.

    python scripts/make_laiuhlrich_trial.py

Reads assets/trials/opencap_sts_mocap.mot (sagittal coordinates in gait2354 names and signs),
turns each frame into the 2D posture (gait2354's mapping) and back into LaiUhlrich2022's
coordinates (its own mapping: knee flexion positive), and writes every coordinate of that model,
as an OpenCap inverse-kinematics file has them: the patellae's `*_beta` columns (equal to the knee,
their couplers' identity), the arms, subtalar and mtp (at the model's defaults, 0), 50 Hz.
Output: assets/trials/opencap_sts_mocap_LaiUhlrich2022.mot (same source and licence, CREDITS.md).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import explorer
from explorer.dynamics import sagittal_model as sagittal
from explorer.trials import trial

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "assets" / "trials" / "opencap_sts_mocap.mot"
OUT = ROOT / "assets" / "trials" / "opencap_sts_mocap_LaiUhlrich2022.mot"


def main() -> None:
    gait = explorer.load_model("gait2354")
    lai = explorer.load_model("LaiUhlrich2022")
    t = trial.read_mot(SOURCE, gait)
    _, columns, data = trial._read_table(SOURCE)
    keep = slice(None, None, 2)  # 100 Hz -> 50 Hz
    sm = sagittal.sagittal_model(lai)
    coords = sagittal.model_coordinates(sm, t.postures[keep])
    values = {c: np.degrees(v.default) if v.rotational else v.default for c, v in lai.coordinates.items()}
    out = {c: np.full(len(coords), values[c]) for c in lai.coordinates}
    for k, name in enumerate(sm.mapping.coordinates):
        out[name] = coords[:, k]
    for name in ("pelvis_tx", "pelvis_ty"):
        out[name] = data[keep, columns.index(name)]
    for name in ("hip_flexion_l", "ankle_angle_l"):  # the left leg: the source's own columns, same signs ...
        out[name] = data[keep, columns.index(name)]
    out["knee_angle_l"] = -data[keep, columns.index("knee_angle_l")]  # ... but the knee: flexion positive
    for k in lai.constraints:
        out[k.dependent] = np.degrees(k.value(np.radians(out[k.independent])))
    time = t.time[keep]
    names = list(lai.coordinates)
    lines = [OUT.stem, "version=1", f"nRows={len(time)}", f"nColumns={len(names) + 1}", "inDegrees=yes", "endheader",
             "\t".join(["time"] + names)]
    for i in range(len(time)):
        lines.append("\t".join([f"{time[i]:.4f}"] + [f"{out[c][i]:.5f}" for c in names]))
    OUT.write_text("\n".join(lines) + "\n")
    print(f"{OUT.relative_to(ROOT)}: {len(time)} frames, {len(names)} coordinates")


if __name__ == "__main__":
    main()
