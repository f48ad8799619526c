"""Whole trials, frame by frame: OpenSim coordinate files (.mot/.sto), plain CSVs of sagittal
angles, and ground reaction forces to mark when the right foot is on the ground.

From OpenSim coordinates the 2D angles follow by inverting Eqs. 17-20 without assuming a flat
foot (posture.sagittal_angles), so theta0 = pelvis_tilt + hip + knee + ankle may be non-zero.
Only the sagittal coordinates enter the 2D model; the others in a file are read and ignored
(trials/recording.py: the file formats, units, state paths, columns a model lacks, sign conventions).
A file is read whole and checked (frames present, time increasing, values finite) before a Trial
exists: nothing half-read ever reaches a caller.
"""

from __future__ import annotations

import io
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from explorer.dynamics.posture import OPENSIM_COORDINATES, POSTURE_COLUMNS, as_postures, sagittal_angles
from explorer.errors import InputError
from explorer.files import read_capped
from explorer.osim.loading import ASSETS
from explorer.trials import recording
from explorer.trials.phases import Repetitions, com_over_foot, find_repetitions, rate_hz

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
    notes: tuple[str, ...] = ()  # one line each: columns ignored, a file read with another model's signs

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
    """An OpenSim storage file (or a CSV): header, column names, numbers (recording.read_table)."""
    t = recording.read_table(path)
    return t.header, t.columns, t.data


def coordinates_to_postures(header: dict[str, str], columns: list[str], data: np.ndarray, where: str,
                            model=None) -> np.ndarray:
    """The one place a coordinates file's columns become (T, 5) postures (degrees). With a `model`, its
    own sagittal coordinates and signs (recording.model_postures: e.g. LaiUhlrich2022's positive knee);
    without, gait2354's (OPENSIM_COORDINATES through the inverse of Eqs. 17-20). Angles in degrees or
    radians per `inDegrees`; columns named by OpenSim 4 state paths are read as their coordinates."""
    return _postures(recording.Table(header, list(columns), data), where, model)[0]


def _postures(table, where: str, model=None) -> tuple[np.ndarray, list[str]]:
    if model is not None:
        return recording.model_postures(table, model, where)
    names = [recording.coordinate_name(c) for c in table.columns]
    missing = [c for c in OPENSIM_COORDINATES if c not in names]
    if missing:
        raise InputError(f"{where}: missing coordinate column(s) {', '.join(missing)}")
    cols = np.stack([table.data[:, names.index(c)] for c in OPENSIM_COORDINATES], axis=1)
    if not recording.in_degrees(table, where):
        cols = np.degrees(cols)
    # OPENSIM_COORDINATES order is ankle, knee, hip, lumbar, pelvis tilt (posture.OPENSIM_COLUMNS).
    return as_postures(sagittal_angles(cols), where), []  # finite, within +-720 deg, or refused naming the file


def read_mot(path: str | Path, model=None) -> Trial:
    """An OpenSim coordinates file (.mot/.sto, or a CSV of coordinates: recording.read_table), read with
    `model`'s coordinates and signs when given; what was ignored or read otherwise is in the Trial's notes."""
    path = Path(path)
    table = recording.read_table(path)
    time = recording.time_column(table, path.name)
    _check_time(time, path.name)
    postures, notes = _postures(table, path.name, model)
    return Trial(path.stem, time, postures, notes=tuple(notes))


def read_sagittal_csv(path: str | Path) -> Trial:
    """A plain CSV: time, theta1, theta2, theta3, pelvic_tilt (degrees), optionally theta0 and a
    0/1 `momentum_transfer` column; lines starting with # are comments."""
    import pandas as pd

    path = Path(path)
    raw = read_capped(path, InputError)
    _check_csv_size(raw, path.name)
    try:
        table = pd.read_csv(io.BytesIO(raw), comment="#")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, ValueError, OverflowError) as e:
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
    except (ValueError, TypeError, OverflowError):  # OverflowError: an integer of 400 digits
        raise InputError(f"{path.name}: a non-numeric angle or time") from None
    _check_time(time, path.name)
    postures = as_postures(values, where=path.name)
    marked = None
    if "momentum_transfer" in table.columns:
        try:
            marked = table["momentum_transfer"].to_numpy(dtype=float) > 0.5
        except (ValueError, TypeError, OverflowError):
            raise InputError(f"{path.name}: a non-numeric momentum_transfer value (0 or 1)") from None
    return Trial(path.stem, time, postures, marked, "momentum transfer" if marked is not None else "")


def _check_csv_size(raw: bytes, where: str) -> None:
    """The limits of recording.read_table on a CSV's bytes before pandas reads them: lines, columns, and no
    data row wider than its header by more than a trailing comma (pandas takes minutes over a row of 10^5)."""
    n_lines = raw.count(b"\n") + raw.count(b"\r")
    if n_lines > recording.MAX_LINES:
        raise InputError(f"{where}: {n_lines} lines, more than the {recording.MAX_LINES} read")
    width = None
    for k, line in enumerate(raw.split(b"\n")):
        line = line.split(b"#", 1)[0]  # pandas' comment="#": the rest of a line is a comment
        if not line.strip():
            continue
        n = line.count(b",") + 1
        if width is None:  # the column names
            if n > recording.MAX_COLUMNS:
                raise InputError(f"{where}: more than {recording.MAX_COLUMNS} columns")
            width = n
        elif n > width + 1:
            raise InputError(f"{where}: line {k + 1} has {n} values for {width} columns")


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
        return read_sagittal_csv(path) if _sagittal_csv(path) else read_mot(path, model)
    raise InputError(f"{path.name}: use an OpenSim .mot/.sto coordinates file or a .csv of sagittal angles")


SAGITTAL_CSV = ("theta0", "theta1", "theta2", "theta3", "pelvic_tilt")


def _sagittal_csv(path: Path) -> bool:
    """A CSV of sagittal angles (a theta column in its header row), not of OpenSim coordinates."""
    try:
        head = read_capped(path, InputError)[:1 << 16].decode("utf-8-sig", errors="replace")
    except InputError:
        return True  # read_sagittal_csv says what is wrong
    for line in head.splitlines():
        if line.strip() and not line.lstrip().startswith("#"):
            return "=" not in line and any(c.strip() in SAGITTAL_CSV for c in line.split(","))
    return True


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
