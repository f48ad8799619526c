"""Render times of the exports that need no browser: the sagittal SVG/PDF (bone outlines) and trial
animations (GIF, MP4). Prints one line per figure with the machine's load average.

    python scripts/bench_exports.py            # synthetic trial + the 1328-frame OpenCap sit-to-stand
    python scripts/bench_exports.py --quick    # synthetic trial only
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

import explorer
from explorer.analyses.quantities import QUANTITIES
from explorer.figures import animation, outlines
from explorer.figures import charts as figures
from explorer.figures import sagittal_figure as sagittal
from explorer.trials import trial


def load():
    return "load avg %.1f/%.1f/%.1f on %d cores" % (*os.getloadavg(), os.cpu_count())


def main(argv):
    model = explorer.load_model()
    q = QUANTITIES["Support potential"]
    res = explorer.evaluate(model, [[0, 0, 90, -90, 0]])
    meshes = outlines.model_meshes(model, res.bodies)
    ol = outlines.Outliner(meshes)
    t = time.perf_counter()
    out = ol.at(res, 0)
    cold = time.perf_counter() - t
    t = time.perf_counter()
    ol.at(res, 0)
    warm = time.perf_counter() - t
    print(f"bone outlines, 7 bodies, {sum(len(f) for ms in meshes.values() for _, f in ms)} triangles: "
          f"first {cold:.2f} s, cached {warm * 1e3:.1f} ms  [{load()}]")
    lim = float(np.abs(res.support).max())
    for fmt in ("svg", "pdf"):
        t = time.perf_counter()
        data = figures.to_bytes(sagittal.sagittal_figure(res, out, res.support[0], lim, "rect_fem_r", q.label, q.unit,
                                                 q.scale), fmt)
        print(f"sagittal {fmt.upper()}: {time.perf_counter() - t:.2f} s, {len(data) // 1024} KiB  [{load()}]")
    trials = [trial.SYNTHETIC_TRIAL] + ([] if "--quick" in argv else [trial.TRIALS_DIR / "opencap_sts_mocap.mot"])
    shared = outlines.Outliner(meshes, animation.ROTATION_STEP)
    for path in trials:
        tr = trial.read_trial(path)
        r = explorer.evaluate(model, tr.postures)
        vals = q.of(r, model)
        for fmt in animation.FORMATS:
            p = animation.plan(tr.time, fmt)
            t = time.perf_counter()
            data = animation.trial_animation(r, shared, vals, lim, "rect_fem_r", q.label, q.unit, q.scale, tr.time,
                                             tr.name, fmt)
            dt = time.perf_counter() - t
            print(f"{tr.name} ({len(tr.time)} frames, {animation.frame_rate(tr.time):.0f} Hz) {fmt.upper()}: "
                  f"{len(p.indices)} frames in {dt:.1f} s ({dt / len(p.indices) * 1e3:.0f} ms/frame), "
                  f"{len(data) // 1024} KiB  [{load()}]")


if __name__ == "__main__":
    main(sys.argv[1:])
