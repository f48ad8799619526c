"""What `evaluate` needs of one model, built once: the compiled model (Pinocchio's Model beside its Data;
OpenSim's InducedAccelerationsSolver built from a const Model&). The per-call data is the Result.

`compiled_model(model)` builds it on first use and keeps it on the model itself (explorer.memo): a caller
that holds the model holds its compiled form, and dropping the model drops both. Callers that evaluate
often (the GUI, the CLI's loops) hold the CompiledModel and pass it to `evaluate` in the model's place.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.dynamics import planar
from explorer.dynamics import sagittal_model as sagittal
from explorer.errors import InputError
from explorer.memo import per_instance
from explorer.osim.model import Model
from explorer.paths import kinematics, muscles


@dataclass(frozen=True, eq=False)
class CompiledModel:
    model: Model
    sagittal: sagittal.SagittalModel  # the 4 links and the angle mapping (Eqs. 17-20 with the model's signs)
    skeleton: kinematics.Skeleton  # the bodies the links need, with their joint table for the compiled loops
    paths: muscles.PathSet  # every right-side muscle's path points and wrap plans
    columns: tuple[int, ...]  # skeleton coordinate columns of the sagittal coordinates (ankle, knee, hip, lumbar, tilt)
    ranges: np.ndarray  # (5, 2) rad, those coordinates' ranges
    trunk: np.ndarray  # (M,) bool: the muscle acts inside the rigid HAT (zero potential by construction)
    landmarks: planar.FootLandmarks  # heel and toe points
    moment_arm_coordinates: tuple[str, ...]  # hip, knee, ankle, lumbar (muscles.MOMENT_ARM_COORDINATES' order)

    @property
    def muscles(self) -> list[str]:
        return list(self.paths.names)


def right_side_muscles(model: Model) -> list[str]:
    return [m.name for m in model.muscles if m.name.endswith("_r")]


@per_instance
def compiled_model(model: Model) -> CompiledModel:
    """The model compiled for evaluation (once per model; see the module docstring)."""
    sm = sagittal.sagittal_model(model)
    sk = kinematics.skeleton(model, sm.bodies)
    names = right_side_muscles(model)
    if not names:
        raise InputError(f"{model.name}: no right-side (*_r) muscles")
    ps = muscles.path_set(sk, names)
    mapping = sm.mapping
    cols = tuple(sk.coordinate_index(c) for c in mapping.coordinates)
    ranges = np.array([model.coordinates[c].range for c in mapping.coordinates])
    # A trunk muscle's points are all on the HAT's bodies: it only spans the lumbar joint.
    hat = {sk.index(b) for b in sm.links[3]}
    trunk = np.array([set(ps.body[ps.start[m]:(ps.start[m + 1] if m + 1 < len(names) else len(ps.body))]) <= hat
                      for m in range(len(names))])
    wrt = tuple(mapping.coordinates[i] for i in (2, 1, 0, 3))
    return CompiledModel(model, sm, sk, ps, cols, ranges, trunk, planar.foot_landmarks(model), wrt)


def as_compiled(model: Model | CompiledModel) -> CompiledModel:
    return model if isinstance(model, CompiledModel) else compiled_model(model)
