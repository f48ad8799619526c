"""Sit-to-stand muscle-potential explorer: induced acceleration analysis of a 4-link sagittal model
(Schloemer & Siston) built from an OpenSim model, batched over postures.

    import explorer
    model = explorer.load_model()                      # bundled gait2354, "gait2392", "LaiUhlrich2022", or an .osim path
    res = explorer.evaluate(model, [[0, 90, -90, 0]])  # theta1, theta2, theta3, pelvic tilt (deg)
    res.support, res.progression                       # (N, muscles) m s^-2 N^-1
    mc = explorer.muscle_contributions(model, "STS1.mot")  # what each muscle did along a recording
"""

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the names as a type checker or an editor sees them; at run time each is imported on first use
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

# Where each public name lives: `import explorer` itself imports none of them (no numpy, no numba), so a
# command that fails on its arguments, or needs only part of the package, starts in a fraction of a second.
_PUBLIC = {
    "CompiledModel": ("explorer.dynamics.compiled_model", "CompiledModel"),
    "compiled_model": ("explorer.dynamics.compiled_model", "compiled_model"),
    "Options": ("explorer.dynamics.evaluation", "Options"),
    "Result": ("explorer.dynamics.evaluation", "Result"),
    "evaluate": ("explorer.dynamics.evaluation", "evaluate"),
    "evaluate_batches": ("explorer.dynamics.evaluation", "evaluate_batches"),
    "right_side_muscles": ("explorer.dynamics.evaluation", "right_side_muscles"),
    "momentum_transfer_grid": ("explorer.dynamics.grid", "momentum_transfer_grid"),
    "INITIAL_POSTURE": ("explorer.dynamics.posture", "INITIAL_POSTURE"),
    "OPENSIM_COLUMNS": ("explorer.dynamics.posture", "OPENSIM_COLUMNS"),
    "POSTURE_COLUMNS": ("explorer.dynamics.posture", "POSTURE_COLUMNS"),
    "opensim_angles": ("explorer.dynamics.posture", "opensim_angles"),
    "sagittal_angles": ("explorer.dynamics.posture", "sagittal_angles"),
    "InputError": ("explorer.errors", "InputError"),
    "ModelError": ("explorer.errors", "ModelError"),
    "load_model": ("explorer.osim.loading", "load_model"),
    "Model": ("explorer.osim.model", "Model"),
    "read_osim": ("explorer.osim.reader", "read_osim"),
    "PathGeometry": ("explorer.paths.geometry", "PathGeometry"),
    "path_geometry": ("explorer.paths.geometry", "path_geometry"),
    "contributions_table": ("explorer.trials.contribution_report", "frame_table"),
    "MuscleContributions": ("explorer.trials.muscle_contributions", "MuscleContributions"),
    "muscle_contributions": ("explorer.trials.muscle_contributions", "muscle_contributions"),
}

__all__ = [
    "InputError", "ModelError", "Model", "CompiledModel", "compiled_model", "Options", "Result", "evaluate",
    "evaluate_batches", "load_model", "read_osim",
    "momentum_transfer_grid", "right_side_muscles", "opensim_angles", "sagittal_angles",
    "INITIAL_POSTURE", "OPENSIM_COLUMNS", "POSTURE_COLUMNS", "PathGeometry", "path_geometry",
    "muscle_contributions", "MuscleContributions", "contributions_table",
]


# Names that moved, kept for one release with a warning naming the new place and the date they go.
# (The 40 flat module names of the first layout, `explorer.trial` and the like, were never released
# and are gone: use the layered names, e.g. explorer.trials.trial.)
_DEPRECATED = {"uploads": ("explorer.app.uploads", "2027-03-31")}


def __getattr__(name: str):
    if name in _PUBLIC:
        import importlib

        module, attr = _PUBLIC[name]
        value = getattr(importlib.import_module(module), attr)
        globals()[name] = value  # found at once from now on
        return value
    if name in _DEPRECATED:
        import importlib
        import warnings

        new, until = _DEPRECATED[name]
        warnings.warn(f"explorer.{name} moved to {new}; the old name goes on {until}", DeprecationWarning, stacklevel=2)
        return importlib.import_module(new)
    raise AttributeError(f"module 'explorer' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
