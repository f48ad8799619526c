"""Every .osim in a folder, read by the explorer and by OpenSim 4.6: what is refused (one line each)
and, for what loads, the largest length and moment-arm differences at random sit-to-stand postures.

    python scripts/check_osim_folder.py DIR [--postures 5]

Used on opensim-models' Models/, Pipelines/ and Tutorials/ .osim files (README, Models: 33 of them
load and agree with OpenSim to 3e-15 m). Needs opensim.
"""

import argparse
from pathlib import Path

import numpy as np
import opensim as osim

import explorer
from explorer.paths import muscles


def compare(path: Path, postures: np.ndarray) -> str:
    try:
        model = explorer.read_osim(path)
        res = explorer.evaluate(model, postures)
    except (explorer.ModelError, explorer.InputError) as e:  # the explorer's own one-line refusals
        return f"refused: {e}"
    except Exception as e:  # a bug: the reader should have refused it in one line
        return f"FAILED ({type(e).__name__}): {e}"
    try:
        m = osim.Model(str(path))
        state = m.initSystem()
    except Exception as e:
        return f"read by the explorer, but OpenSim 4.6 cannot load it: {str(e).splitlines()[0][:120]}"
    coords = m.getCoordinateSet()
    couplers = [osim.CoordinateCouplerConstraint.safeDownCast(m.getConstraintSet().get(i))
                for i in range(m.getConstraintSet().getSize())]
    worst_length = worst_arm = 0.0
    for i in range(len(postures)):
        for name, value in zip(res.coordinate_names, res.coordinates[i]):
            coords.get(name).setLocked(state, False)
            coords.get(name).setValue(state, float(value), False)
        for cc in couplers:  # a coupled coordinate from OpenSim's own function
            if cc is not None:
                x = coords.get(cc.getIndependentCoordinateNames().get(0)).getValue(state)
                scale = float(cc.getPropertyByName("scale_factor").toString())
                value = scale * cc.getFunction().calcValue(osim.Vector(1, x))
                coords.get(cc.getDependentCoordinateName()).setValue(state, value, False)
        m.realizePosition(state)
        for j, name in enumerate(res.muscles):
            mus = m.getMuscles().get(name)
            worst_length = max(worst_length, abs(mus.getLength(state) - res.lengths[i, j]))
            for k, c in enumerate(muscles.MOMENT_ARM_COORDINATES):
                arm = mus.computeMomentArm(state, coords.get(c))
                worst_arm = max(worst_arm, abs(arm - res.moment_arms[i, j, k]))
    return (f"{len(res.muscles)} muscles, max |length - OpenSim| {worst_length:.1e} m, "
            f"max |moment arm - OpenSim| {worst_arm:.1e} m")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path)
    ap.add_argument("--postures", type=int, default=5)
    args = ap.parse_args()
    osim.Logger.setLevelString("off")
    postures = np.random.default_rng(1).uniform([-40, 75, -150, -30], [0, 100, -60, 10], size=(args.postures, 4))
    for path in sorted(args.folder.rglob("*.osim")):
        print(f"{path.relative_to(args.folder)}: {compare(path, postures)}", flush=True)


if __name__ == "__main__":
    main()
