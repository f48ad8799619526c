"""Sit-to-stand muscle-potential explorer: induced acceleration analysis of a 4-link sagittal model
(Schloemer & Siston) built from an OpenSim model, batched over postures.

    import explorer
    model = explorer.load_model()                      # bundled gait2354, "gait2392", "LaiUhlrich2022", or an .osim path
    res = explorer.evaluate(model, [[0, 90, -90, 0]])  # theta1, theta2, theta3, pelvic tilt (deg)
    res.support, res.progression                       # (N, muscles) m s^-2 N^-1
    mc = explorer.muscle_contributions(model, "STS1.mot")  # what each muscle did along a recording
"""

from explorer.dynamics.compiled_model import CompiledModel, compiled_model
from explorer.dynamics.evaluation import Options, Result, evaluate, evaluate_batches, right_side_muscles
from explorer.dynamics.grid import momentum_transfer_grid
from explorer.dynamics.posture import INITIAL_POSTURE, OPENSIM_COLUMNS, POSTURE_COLUMNS, opensim_angles, sagittal_angles
from explorer.errors import InputError, ModelError
from explorer.osim.loading import load_model
from explorer.osim.model import Model
from explorer.osim.reader import read_osim
from explorer.paths.geometry import PathGeometry, path_geometry
from explorer.trials.contribution_report import frame_table as contributions_table
from explorer.trials.muscle_contributions import MuscleContributions, muscle_contributions

__all__ = [
    "InputError", "ModelError", "Model", "CompiledModel", "compiled_model", "Options", "Result", "evaluate",
    "evaluate_batches", "load_model", "read_osim",
    "momentum_transfer_grid", "right_side_muscles", "opensim_angles", "sagittal_angles",
    "INITIAL_POSTURE", "OPENSIM_COLUMNS", "POSTURE_COLUMNS", "PathGeometry", "path_geometry",
    "muscle_contributions", "MuscleContributions", "contributions_table",
]


# The flat module names of earlier releases, for scripts written against them: `from explorer import
# trial` gives explorer.trials.trial (imported on first use).
_MOVED = {
    "model": "explorer.osim.model",
    "osim_reader": "explorer.osim.reader",
    "model_json": "explorer.osim.json_form",
    "model_validation": "explorer.osim.validation",
    "functions": "explorer.osim.functions",
    "meshes": "explorer.osim.meshes",
    "function_table": "explorer.paths.function_table",
    "kinematics": "explorer.paths.kinematics",
    "muscles": "explorer.paths.muscles",
    "distinct_poses": "explorer.paths.distinct_poses",
    "geometry": "explorer.paths.geometry",
    "wrapping": "explorer.paths.wrap.wrapping",
    "cylinder": "explorer.paths.wrap.cylinder",
    "spiral": "explorer.paths.wrap.spiral",
    "wrap_rounds": "explorer.paths.wrap.rounds",
    "posture": "explorer.dynamics.posture",
    "sagittal": "explorer.dynamics.sagittal_model",
    "contact": "explorer.dynamics.contact",
    "planar": "explorer.dynamics.planar",
    "potentials": "explorer.dynamics.potentials",
    "evaluation": "explorer.dynamics.evaluation",
    "grid": "explorer.dynamics.grid",
    "streaming": "explorer.dynamics.streaming",
    "quantities": "explorer.analyses.quantities",
    "groups": "explorer.analyses.groups",
    "capacity": "explorer.analyses.capacity",
    "whatif": "explorer.analyses.whatif",
    "joint_accelerations": "explorer.analyses.joint_accelerations",
    "explain": "explorer.analyses.explain",
    "opensim3d": "explorer.analyses.check3d",
    "trial": "explorer.trials.trial",
    "phases": "explorer.trials.phases",
    "figure4": "explorer.trials.figure4",
    "agreement": "explorer.trials.agreement",
    "outlines": "explorer.figures.outlines",
    "lessons": "explorer.teaching.lessons",
    "classroom": "explorer.teaching.classroom",
    "predict_reveal": "explorer.teaching.predict_reveal",
    "cli": "explorer.cli.commands",
    "bench": "explorer.cli.bench",
}


def __getattr__(name: str):
    if name in _MOVED:
        import importlib

        return importlib.import_module(_MOVED[name])
    raise AttributeError(f"module 'explorer' has no attribute {name!r}")
