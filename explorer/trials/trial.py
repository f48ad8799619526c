"""Whole trials, frame by frame: OpenSim coordinate files (.mot/.sto), plain CSVs of sagittal
angles, and ground reaction forces to mark when the right foot is on the ground.

From OpenSim coordinates the 2D angles follow by inverting Eqs. 17-20 without assuming a flat
foot (posture.sagittal_angles), so theta0 = pelvis_tilt + hip + knee + ankle may be non-zero.
Only the sagittal coordinates enter the 2D model; the others in a file are read and ignored.
A file is read whole and checked (frames present, time increasing, values finite) before a Trial
exists: nothing half-read ever reaches a caller.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from explorer.errors import InputError
from explorer.osim.loading import ASSETS
from explorer.trials.phases import Repetitions, com_over_foot, find_repetitions, rate_hz
from explorer.dynamics.sagittal_model import file_postures
from explorer.dynamics.posture import OPENSIM_COORDINATES, POSTURE_COLUMNS, as_postures, sagittal_angles

TRIALS_DIR = ASSETS / "trials"
# The default demo: one person rising five times from a chair, marker-based motion capture (OpenCap
# sample data, assets/CREDITS.md).
DEFAULT_TRIAL = TRIALS_DIR / "opencap_sts_mocap.mot"
# A synthetic (not recorded) sit-to-stand, scripts/make_synthetic_trial.py: kept for tests.
SYNTHETIC_TRIAL = TRIALS_DIR / "synthetic_sit_to_stand.csv"
# A vertical ground reaction force above this (N) puts the foot on the ground.
STANCE_THRESHOLD_N = 20.0


@dataclass(frozen=True)
class Trial:
    name: str
    time: np.ndarray  # (T,) s
    postures: np.ndarray  # (T, 5) theta0..theta3, pelvic tilt, degrees
    marked: np.ndarray | None = None  # (T,) bool: stance or momentum-transfer frames, when known
    marked_label: str = ""  # what `marked` means ("stance", "momentum transfer")

    @property
    def rate_hz(self) -> float:
        """Frames per second (median frame interval)."""
        return rate_hz(self.time)


def _check_time(time: np.ndarray, where: str) -> None:
    """One frame at least, and time finite and strictly increasing."""
    if len(time) == 0:
        raise InputError(f"{where}: no frames (only a header)")
    if not np.all(np.isfinite(time)):
        raise InputError(f"{where}: a non-finite time value")
    back = np.flatnonzero(np.diff(time) <= 0)
    if len(back):
        i = back[0]
        raise InputError(f"{where}: time does not increase at data row {i + 2} ({time[i]:g} s, then {time[i + 1]:g} s)")


def _read_table(path: Path) -> tuple[dict[str, str], list[str], np.ndarray]:
    """An OpenSim storage file: header lines up to `endheader`, a tab-separated column row, numbers."""
    try:
        lines = path.read_text().splitlines()
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text file") from None
    header = {}
    for i, line in enumerate(lines):
        if line.strip().lower() == "endheader":
            break
        if "=" in line:
            k, v = line.split("=", 1)
            header[k.strip()] = v.strip()
    else:
        raise InputError(f"{path.name}: no 'endheader' line (not an OpenSim .mot/.sto file)")
    rest = [ln for ln in lines[i + 1:] if ln.strip()]
    if not rest:
        raise InputError(f"{path.name}: no column names after 'endheader'")
    columns = rest[0].split("\t") if "\t" in rest[0] else rest[0].split()
    columns = [c.strip() for c in columns]
    rows = []
    for k, line in enumerate(rest[1:]):
        parts = line.split()
        if len(parts) != len(columns):
            raise InputError(f"{path.name}: data row {k + 1} has {len(parts)} values for {len(columns)} columns")
        try:
            rows.append([float(p) for p in parts])
        except ValueError:
            raise InputError(f"{path.name}: data row {k + 1} has a non-numeric value") from None
    data = np.array(rows, dtype=float).reshape(-1, len(columns))
    if not len(data):
        raise InputError(f"{path.name}: no frames (only a header)")
    if not np.all(np.isfinite(data)):
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise InputError(f"{path.name}: row {r + 1} column {columns[c]!r} is {data[r, c]}")
    return header, columns, data


def coordinates_to_postures(header: dict[str, str], columns: list[str], data: np.ndarray, where: str,
                            model=None) -> np.ndarray:
    """The one place a coordinates file's columns become (T, 5) postures (degrees). With a `model`, its
    own sagittal coordinates and signs (sagittal.file_postures: e.g. LaiUhlrich2022's positive knee);
    without, gait2354's (OPENSIM_COORDINATES through the inverse of Eqs. 17-20). Angles in degrees or
    radians per `inDegrees`."""
    in_degrees = header.get("inDegrees", "yes").lower()
    if in_degrees not in ("yes", "no"):
        raise InputError(f"{where}: inDegrees={header['inDegrees']!r} (yes or no)")
    if model is not None:
        angular = [c != "time" and model.coordinates.get(c) is not None and model.coordinates[c].rotational for c in columns]
        deg = np.where(angular, np.degrees(data), data) if in_degrees == "no" else data
        return file_postures(model, columns, deg, where)
    missing = [c for c in OPENSIM_COORDINATES if c not in columns]
    if missing:
        raise InputError(f"{where}: missing coordinate column(s) {', '.join(missing)}")
    cols = np.stack([data[:, columns.index(c)] for c in OPENSIM_COORDINATES], axis=1)
    if in_degrees == "no":
        cols = np.degrees(cols)
    # OPENSIM_COORDINATES order is ankle, knee, hip, lumbar, pelvis tilt (posture.OPENSIM_COLUMNS).
    return sagittal_angles(cols)


def read_mot(path: str | Path, model=None) -> Trial:
    """An OpenSim coordinates file (`time` + coordinate columns; inDegrees=yes|no), read with `model`'s
    coordinates and signs when given (coordinates_to_postures)."""
    path = Path(path)
    header, columns, data = _read_table(path)
    if "time" not in columns:
        raise InputError(f"{path.name}: no 'time' column")
    time = data[:, columns.index("time")]
    _check_time(time, path.name)
    return Trial(path.stem, time, coordinates_to_postures(header, columns, data, path.name, model))


def read_sagittal_csv(path: str | Path) -> Trial:
    """A plain CSV: time, theta1, theta2, theta3, pelvic_tilt (degrees), optionally theta0 and a
    0/1 `momentum_transfer` column; lines starting with # are comments."""
    import pandas as pd

    path = Path(path)
    try:
        table = pd.read_csv(path, comment="#")
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as e:
        raise InputError(f"{path.name}: not a readable CSV ({str(e).splitlines()[0]})") from None
    table.columns = [str(c).strip() for c in table.columns]
    need = ["time", "theta1", "theta2", "theta3", "pelvic_tilt"]
    missing = [c for c in need if c not in table.columns]
    if missing:
        raise InputError(f"{path.name}: missing column(s) {', '.join(missing)} (expected {', '.join(need)})")
    cols = (["theta0"] if "theta0" in table.columns else []) + need[1:]
    try:
        values = table[cols].to_numpy(dtype=float)
        time = table["time"].to_numpy(dtype=float)
    except ValueError:
        raise InputError(f"{path.name}: a non-numeric angle or time") from None
    _check_time(time, path.name)
    postures = as_postures(values, where=path.name)
    marked = table["momentum_transfer"].to_numpy(dtype=float) > 0.5 if "momentum_transfer" in table.columns else None
    return Trial(path.stem, time, postures, marked, "momentum transfer" if marked is not None else "")


def written_for(path: str | Path) -> str | None:
    """The bundled model whose coordinate names and signs a bundled trial file follows
    (assets/CREDITS.md); None for any other file."""
    path = Path(path)
    if path.suffix.lower() not in (".mot", ".sto") or path.resolve().parent != TRIALS_DIR.resolve():
        return None
    return "LaiUhlrich2022" if path.stem.endswith("_LaiUhlrich2022") else "gait2354"


def read_trial(path: str | Path, model=None) -> Trial:
    """A .mot/.sto (read with `model`'s coordinates and signs when given) or a .csv of sagittal angles."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix in (".mot", ".sto"):
        return read_mot(path, model)
    if suffix == ".csv":
        return read_sagittal_csv(path)
    raise InputError(f"{path.name}: use an OpenSim .mot/.sto coordinates file or a .csv of sagittal angles")


def right_foot_stance(grf_path: str | Path, time: np.ndarray, right_heel_z: float | None = None,
                      threshold: float = STANCE_THRESHOLD_N) -> np.ndarray:
    """(T,) bool: frames at `time` where the plate under the right foot reads a vertical force above
    `threshold`. The right foot's plate is the one whose loaded centre of pressure lies on the right
    (OpenSim's z points right; `right_heel_z` refines the split when given)."""
    path = Path(grf_path)
    _, columns, data = _read_table(path)
    if "time" not in columns:
        raise InputError(f"{path.name}: no 'time' column")
    plates = sorted({c[: -len("ground_force_vy")] for c in columns if c.endswith("ground_force_vy")})
    if not plates:
        raise InputError(f"{path.name}: no '*ground_force_vy' column")
    _check_time(data[:, columns.index("time")], path.name)
    split = 0.0 if right_heel_z is None else right_heel_z / 2
    best, best_z = None, -np.inf
    for p in plates:
        fy = data[:, columns.index(p + "ground_force_vy")]
        pz_col = p + "ground_force_pz"
        loaded = fy > threshold
        if pz_col in columns and loaded.any():
            z = float(np.median(data[loaded, columns.index(pz_col)]))
            if z > best_z:
                best, best_z = p, z
    if best is None or best_z < split:
        raise InputError(f"{path.name}: no force plate with a loaded centre of pressure on the right side")
    fy = np.interp(time, data[:, columns.index("time")], data[:, columns.index(best + "ground_force_vy")])
    return fy > threshold


def load_trial(path: str | Path, grf_path: str | Path | None = None, threshold: float = STANCE_THRESHOLD_N,
               model=None, bundled_as_written: bool = False) -> Trial:
    """A trial (with `model`'s coordinates and signs when given) and, when given, its ground reaction
    forces marking right-foot stance: both files are read whole before the Trial is returned (a bad GRF
    file leaves nothing half-loaded). `bundled_as_written`: a bundled trial is read with the model it
    is written for (`written_for`) instead, its postures (sagittal angles) then holding for any model:
    the explorer's default and overlay recordings, which no user chose for their model."""
    own = written_for(path) if bundled_as_written else None
    if own is not None:
        from explorer.osim.loading import load_model

        model = load_model(own)
    t = read_trial(path, model)
    if grf_path is not None:
        t = replace(t, marked=right_foot_stance(grf_path, t.time, threshold=threshold), marked_label="stance")
    return t


def repetitions(trial: Trial, result) -> Repetitions:
    """The sit-to-stand rises of `trial`, from its postures and the COM of `result`
    (evaluate(model, trial.postures))."""
    return find_repetitions(trial.time, trial.postures, com_over_foot(result))


def trial_table(trial: Trial, result, reps: Repetitions | None = None):
    """One row per frame and muscle (pandas DataFrame); with `reps`, each frame's repetition
    (0 outside a rise), phase name and chair-contact flag."""
    import pandas as pd

    t, m = result.support.shape
    cols = {"frame": np.repeat(np.arange(t), m), "time": np.repeat(trial.time, m)}
    if trial.marked is not None:
        cols[trial.marked_label.replace(" ", "_") or "marked"] = np.repeat(trial.marked, m)
    if reps is not None:
        cols["repetition"] = np.repeat(reps.repetition, m)
        cols["phase"] = np.repeat(reps.phase, m)
        cols["chair_contact"] = np.repeat(reps.chair_contact, m)
    for i, c in enumerate(POSTURE_COLUMNS):
        cols[c] = np.repeat(result.postures[:, i], m)
    cols["valid"] = np.repeat(result.valid, m)
    cols["foot_position"] = np.repeat(result.foot_position, m)
    cols["muscle"] = np.tile(np.array(result.muscles, dtype=object), t)
    cols["support"] = result.support.reshape(-1)
    cols["progression"] = result.progression.reshape(-1)
    return pd.DataFrame(cols)
