"""Speed of explorer.path_geometry on LaiUhlrich2022 against OpenSim's computeMomentArm loop.

    python scripts/bench_path_geometry.py [--repeats 5] [--opensim-postures 20]

Pinned to one core where the OS allows. Ours: lengths of all 80 muscles and their moment arms about
hip_flexion_r, knee_angle_r and ankle_angle_r, for 1 posture and for 9,025 random postures (right
leg, lumbar and pelvis tilt drawn over their ranges). OpenSim: per posture, set the coordinates,
realise, the 40 right-side muscles' getLength and computeMomentArm about the same 3 coordinates;
its 9,025-posture figure is the per-posture median times 9,025, printed as such.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

import explorer

ARMS = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")
SAMPLED = ("hip_flexion_r", "hip_adduction_r", "hip_rotation_r", "knee_angle_r", "ankle_angle_r",
           "subtalar_angle_r", "lumbar_extension", "pelvis_tilt")


def postures(model, n, seed=0):
    rng = np.random.default_rng(seed)
    return {c: rng.uniform(*model.coordinates[c].range, n) for c in SAMPLED}


def ours_ms(model, given, repeats):
    def run():
        g = explorer.path_geometry(model, given)
        for c in ARMS:
            g.moment_arm(c)
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def opensim_ms_per_posture(path, given, n):
    import opensim as osim

    osim.Logger.setLevelString("error")
    m = osim.Model(str(path))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    muscles = [m.getMuscles().get(i) for i in range(m.getMuscles().getSize()) if m.getMuscles().get(i).getName().endswith("_r")]
    coords = [cs.get(c) for c in ARMS]
    times = []
    for i in range(n):
        t = time.perf_counter()
        for c, v in given.items():
            cs.get(c).setValue(state, float(v[i]), False)
        cs.get("knee_angle_r_beta").setValue(state, float(given["knee_angle_r"][i]), False)
        m.realizePosition(state)
        for mus in muscles:
            mus.getLength(state)
            for c in coords:
                mus.computeMomentArm(state, c)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times), len(muscles)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--opensim-postures", type=int, default=20)
    args = ap.parse_args()
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    path = explorer.osim.loading.ASSETS / "osim" / "LaiUhlrich2022.osim"
    model = explorer.read_osim(path)
    one = ours_ms(model, postures(model, 1), 5 * args.repeats)
    grid = ours_ms(model, postures(model, 9025), args.repeats)
    print(f"path_geometry LaiUhlrich2022, 80 muscles, lengths + moment arms about {len(ARMS)} coordinates:")
    print(f"  1 posture: {one:.1f} ms;  9,025 postures: {grid:.0f} ms")
    try:
        per, m = opensim_ms_per_posture(path, postures(model, args.opensim_postures, seed=1), args.opensim_postures)
    except ImportError:
        print("  OpenSim: not installed")
        return
    print(f"OpenSim 4.6 loop, {m} right-side muscles x {len(ARMS)} coordinates: {per:.1f} ms per posture, "
          f"9,025 postures = {per * 9025 / 1e3:.0f} s (per-posture median x 9,025)")


if __name__ == "__main__":
    main()
