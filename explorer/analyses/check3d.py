"""The 2D potentials checked against the full 3D OpenSim model, as the paper checked its method
against traditional simulation (needs `pip install opensim`; everything else runs without it).

At a posture: both legs posed alike (the right leg's sagittal angles on both sides), gravity off,
speeds zero, both calcanei welded to the ground where they stand, every muscle's tension
overridden to zero but one at 1 N; OpenSim then solves the constrained accelerations and the whole
body's centre-of-mass acceleration is that muscle's 3D potential (m s^-2 N^-1).
"""

from __future__ import annotations

import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.errors import InputError

# Left-side coordinates that mirror the right leg's sagittal angles (and LaiUhlrich2022's left
# patella, whose coupler follows the left knee as the right one's follows the right knee).
MIRRORED = {"hip_flexion_l": "hip_flexion_r", "knee_angle_l": "knee_angle_r", "ankle_angle_l": "ankle_angle_r",
            "knee_angle_l_beta": "knee_angle_r_beta"}


def available() -> bool:
    """Whether OpenSim is installed, found without importing it: its native libraries take ~100 MB of a
    server's memory, paid only when a 3D check runs."""
    import importlib.util

    return importlib.util.find_spec("opensim") is not None


def opensim_model_path(model) -> Path | None:
    """The .osim behind a loaded model: its own source, or the bundled original of a bundled one."""
    from explorer.osim.loading import BUNDLED, bundled_osim

    src = Path(model.source)
    if src.suffix == ".osim":
        return src if src.is_file() else None  # an upload's file is removed once read
    if src.stem in BUNDLED and bundled_osim(src.stem).exists():
        return bundled_osim(src.stem)
    return None


def _opensim():
    try:
        import opensim as osim
    except ImportError:
        raise InputError("the 3D check needs OpenSim: pip install opensim") from None
    osim.Logger.setLevelString("error")  # e.g. "Couldn't find file 'x.vtp'": meshes only draw, dynamics ignore them
    return osim


def load_opensim(model):
    """`model` as an opensim.Model: read from its .osim file (opensim_model_path) or, for an upload whose file
    is gone, from its kept bytes (Model.osim_bytes) written to a fresh temporary folder that is removed as soon
    as OpenSim has read it (no meshes there: OpenSim only warns). InputError if there is neither."""
    osim = _opensim()
    path = opensim_model_path(model)
    if path is not None:
        return osim.Model(str(path))
    if model.osim_bytes is None:
        raise InputError(f"{model.name}: its .osim file is not available for OpenSim (pass --model PATH.osim)")
    folder = Path(tempfile.mkdtemp(prefix="explorer_3d_"))
    try:
        path = folder / (Path(model.source).name if model.source.endswith(".osim") else "model.osim")
        path.write_bytes(model.osim_bytes)
        return osim.Model(str(path))
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@dataclass(frozen=True)
class Potentials3D:
    muscles: list[str]
    task: np.ndarray  # (N, 2, M) COM acceleration per newton: progression (x), support (y)
    seconds: np.ndarray  # (N,) wall time per posture


def potentials_3d(osim_model, coordinate_names, coordinates: np.ndarray, muscles: list[str]) -> Potentials3D:
    """3D COM potentials at N postures given as full coordinate vectors (N, C) in
    `coordinate_names` order (rad, m), e.g. `Result.coordinates`. `osim_model`: an .osim path or an
    opensim.Model (see load_opensim), read once and copied for each posture."""
    osim = _opensim()
    base = osim.Model(str(osim_model)) if isinstance(osim_model, (str, Path)) else osim_model
    coordinates = np.atleast_2d(coordinates)
    out = np.zeros((len(coordinates), 2, len(muscles)))
    seconds = np.zeros(len(coordinates))
    for i, q in enumerate(coordinates):
        start = time.perf_counter()
        out[i] = _one_posture(osim, base.clone(), dict(zip(coordinate_names, q)), muscles)
        seconds[i] = time.perf_counter() - start
    return Potentials3D(list(muscles), out, seconds)


def _set_pose(model, state, values: dict[str, float]) -> None:
    cs = model.getCoordinateSet()
    for name, v in values.items():
        cs.get(name).setValue(state, float(v), False)
    for left, right in MIRRORED.items():
        if cs.contains(left) and right in values:
            cs.get(left).setValue(state, float(values[right]), False)
    for k in range(cs.getSize()):
        cs.get(k).setSpeedValue(state, 0.0)


def _one_posture(osim, model, values: dict[str, float], muscles: list[str]) -> np.ndarray:
    model.setGravity(osim.Vec3(0, 0, 0))
    state = model.initSystem()
    _set_pose(model, state, values)
    model.realizePosition(state)
    ground = model.getGround()
    feet = {side: model.getBodySet().get(f"calcn_{side}") for side in ("r", "l")}
    where = {}
    for side, b in feet.items():  # copies: the system (and its cache) is rebuilt below
        x = b.getTransformInGround(state)
        where[side] = osim.Transform(osim.Rotation(x.R()), osim.Vec3(x.p()))
    for side, calcn in feet.items():  # weld each foot where it stands
        model.addConstraint(osim.WeldConstraint(f"weld_{side}", ground, where[side], calcn, osim.Transform()))
    state = model.initSystem()
    _set_pose(model, state, values)
    all_muscles = model.getMuscles()
    for k in range(all_muscles.getSize()):
        all_muscles.get(k).overrideActuation(state, True)
    model.realizeVelocity(state)
    result = np.zeros((2, len(muscles)))
    for j, name in enumerate(muscles):
        for k in range(all_muscles.getSize()):
            all_muscles.get(k).setOverrideActuation(state, 0.0)
        all_muscles.get(name).setOverrideActuation(state, 1.0)
        model.realizeAcceleration(state)
        a = model.calcMassCenterAcceleration(state)
        result[:, j] = (a[0], a[1])
    return result


@dataclass(frozen=True)
class Check3D:
    """One posture three ways: the 2D model pinned at the pivot and with the foot welded (both bilateral:
    the 3D body has two legs posed alike) beside the 3D OpenSim potentials. Support rows in m s^-2 N^-1."""

    posture: list  # theta0..3, pelvic tilt (deg)
    muscles: list[str]
    pinned: object  # Result, bilateral
    welded: object  # Result, bilateral, welded foot
    three: Potentials3D

    @property
    def correlation(self) -> float:
        """Pearson r of the welded 2D against the 3D support potentials."""
        a, b = self.welded.support[0], self.three.task[0, 1]
        return float(np.corrcoef(a, b)[0, 1]) if len(a) > 2 else float("nan")


def check(model, posture, pivot: str = "B") -> Check3D:
    """The 3D check at one posture ((4,) or (5,) degrees): the recipe the CLI and the GUI share."""
    from explorer.dynamics.evaluation import Options, evaluate

    if not available():
        raise InputError("the 3D check needs OpenSim: pip install opensim")
    loaded = load_opensim(model)
    pinned = evaluate(model, [posture], options=Options(pivot, True, False))
    welded = evaluate(model, [posture], options=Options(pivot, True, True))
    three = potentials_3d(loaded, pinned.coordinate_names, pinned.coordinates, pinned.muscles)
    return Check3D([float(x) for x in pinned.postures[0]], list(pinned.muscles), pinned, welded, three)
