"""Muscle forces from elsewhere (issue #24, item 5): an OpenSim force file read, its columns matched to
a model's muscles, reserves and residuals, and the forces sampled at a trial's frames.

Files: what OpenSim writes, read by the project's storage reader (recording.read_table: .sto/.mot with
an `endheader`, tab- or space-separated, or a CSV): Static Optimization's `*_StaticOptimization_force.sto`
(title line "Static Optimization"), the Actuation analysis CMC runs, `*_Actuation_force.sto` (title
"ActuatorForces"), and any other table of a `time` column (s) and force columns named by actuator
(`soleus_r`) or by OpenSim 4 component path (`/forceset/soleus_r`). Units: N for muscles and linear
actuators, N m for coordinate actuators on a rotational coordinate (OpenSim's generalised forces; no
`inDegrees` applies to a force).

Columns, each classified once (`classify`, the first rule that holds):
1. muscle: a muscle of the chain (`muscles`, e.g. the right-side muscles a Result uses), by its name
   (the last part of a path);
2. unused: another muscle of the model (the left leg, ...), listed and left out;
3. residual: FX FY FZ MX MY MZ (CMC's and RRA's names), `*_residual` / `residual_*`, or a reserve (4)
   whose coordinate belongs to the joint between ground and the model (the pelvis's six): the force
   that holds the body up where no muscle does, named as a residual, never as a muscle's;
4. reserve: a coordinate actuator, attributed to its coordinate: `knee_angle_r_reserve`,
   `reserve_knee_angle_r`, Moco's `reserve_jointset_knee_r_knee_angle_r`, a coordinate's own name, or the
   name of a CoordinateActuator in the model's .osim (`lumbar_ext` -> lumbar_extension);
5. unknown: anything else (an activation state, another model's actuator), listed and left out.
A chain muscle the file lacks is *missing*: its force is unknown, NaN in every frame (never 0, which
would claim the muscle was silent).

Refused in one line naming the file (InputError): what is not a storage table, no time column, time not
increasing or with a gap, a non-finite or absurd value (|value| > MAX_ABS_FORCE), no force column, a
file for another model (no column is a muscle of the model), a file with no muscle of the chain, and a
trial outside the file's time range (`forces_at`).
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.analyses.check3d import opensim_model_path
from explorer.errors import InputError
from explorer.trials.recording import SHOWN, read_table, time_column

STATIC_OPTIMIZATION, CMC, UNKNOWN = "static optimization", "CMC", "unknown"
# The title line OpenSim writes above a force file's header -> what wrote it.
TITLES = {"static optimization": STATIC_OPTIMIZATION, "actuatorforces": CMC}
RESIDUAL_NAMES = ("FX", "FY", "FZ", "MX", "MY", "MZ")  # CMC/RRA's pelvis residual actuators (N, N m)
MAX_ABS_FORCE = 1e6  # N or N m: larger is no body's force (a unit or a column gone wrong)
GAP_FACTOR = 3.0  # an interval over this many median ones is a gap (CMC's own steps vary 0.16-1.6x; one dropped frame: 2x)
MUSCLE, UNUSED, RESERVE, RESIDUAL, UNKNOWN_COLUMN = "muscle", "unused", "reserve", "residual", "unknown"


def _listed(names) -> str:
    names = list(names)
    more = f" (+{len(names) - SHOWN} more)" if len(names) > SHOWN else ""
    return ", ".join(names[:SHOWN]) + more


@dataclass(frozen=True)
class ForceFile:
    """A force file as written: its columns in file order (time excluded)."""

    name: str  # the file's name (errors and notes name it)
    kind: str  # STATIC_OPTIMIZATION, CMC or UNKNOWN, from the title line (or the file name)
    time: np.ndarray  # (T,) s, strictly increasing
    columns: tuple[str, ...]  # (K,) actuator names or paths
    values: np.ndarray  # (T, K) N (muscles, linear actuators) or N m (coordinate actuators on rotations)
    header: dict[str, str]  # the key=value lines above `endheader`


def kind_of(title: str, name: str) -> str:
    """What wrote a force file: its title line, else the suffix OpenSim's tools give its name."""
    kind = TITLES.get(title.strip().lower())
    if kind:
        return kind
    if name.endswith("_StaticOptimization_force.sto"):
        return STATIC_OPTIMIZATION
    return CMC if name.endswith("_Actuation_force.sto") else UNKNOWN


def _title(path: Path) -> str:
    """The first line of a storage file when it is a title (not key=value, not a column row)."""
    first = next((ln.strip() for ln in path.read_text(encoding="utf-8-sig").splitlines() if ln.strip()), "")
    return "" if "=" in first or "\t" in first or "," in first or first.lower() == "endheader" else first


def check_time(time: np.ndarray, where: str) -> None:
    """Time strictly increasing and without a gap (one interval over GAP_FACTOR x the median)."""
    step = np.diff(time)
    back = np.flatnonzero(step <= 0)
    if len(back):
        i = back[0]
        raise InputError(f"{where}: time does not increase at data row {i + 2} ({time[i]:g} s, then {time[i + 1]:g} s)")
    if len(step) < 2:
        return
    median = float(np.median(step))
    wide = np.flatnonzero(step > GAP_FACTOR * median)
    if len(wide):
        i = wide[0]
        raise InputError(f"{where}: a gap in time between data rows {i + 1} and {i + 2} ({time[i]:g} s to "
                         f"{time[i + 1]:g} s, {step[i] / median:.0f}x the median step of {median:.3g} s)")


def check_values(time: np.ndarray, columns, values: np.ndarray, where: str) -> None:
    """Every |value| within MAX_ABS_FORCE (N or N m); read_table has already refused non-finite ones."""
    big = np.argwhere(np.abs(values) > MAX_ABS_FORCE)
    if len(big):
        r, c = big[0]
        raise InputError(f"{where}: column {columns[c]!r} is {values[r, c]:.3g} at {time[r]:g} s (data row {r + 1}): "
                         f"beyond {MAX_ABS_FORCE:.0e} N or N m, not a force in SI units")


def read_force_file(path: str | Path) -> ForceFile:
    """An OpenSim force file (module docstring), checked whole; InputError in one line naming the file."""
    path = Path(path)
    where = path.name
    table = read_table(path)  # not a table, non-finite values: refused there, naming the file
    time = time_column(table, where)
    keep = [j for j, c in enumerate(table.columns) if c.lower() != "time"]
    if not keep:
        raise InputError(f"{where}: no force columns, only time")
    columns = tuple(table.columns[j] for j in keep)
    values = table.data[:, keep]
    check_time(time, where)
    check_values(time, columns, values, where)
    return ForceFile(where, kind_of(_title(path), where), time.copy(), columns, values, dict(table.header))


def actuator_name(column: str) -> str:
    """`/forceset/soleus_r` -> `soleus_r`: the last part of an OpenSim 4 component path."""
    return column.rstrip("/").rsplit("/", 1)[-1]


def coordinate_actuators(model) -> dict[str, str]:
    """CoordinateActuator name -> its coordinate, from the model's .osim (its file, the bundled original, or
    an upload's kept bytes); {} when there is none to read (the model reader keeps no actuators)."""
    path = opensim_model_path(model)
    try:
        data = path.read_bytes() if path is not None else model.osim_bytes
        root = ET.fromstring(data) if data else ET.Element("none")
    except (OSError, ET.ParseError):
        return {}
    return {el.get("name"): (el.findtext("coordinate") or "").strip()
            for el in root.iter("CoordinateActuator") if el.get("name")}


def root_coordinates(model) -> set[str]:
    """The coordinates of the joints between ground and the model (gait2354: the pelvis's six)."""
    return {c for j in model.joints if j.parent == "ground" for c in j.coordinates}


_AFFIX = re.compile(r"^(?:reserve|residual)_(.+)$|^(.+)_(?:reserve|residual)$")


def actuated_coordinate(name: str, coordinates, actuators: dict[str, str]) -> str | None:
    """The coordinate a reserve- or residual-like actuator name acts on, or None."""
    if actuators.get(name) in coordinates:
        return actuators[name]
    m = _AFFIX.match(name)
    core = (m.group(1) or m.group(2)) if m else name
    if core in coordinates:
        return core
    if m:  # Moco's reserve_jointset_<joint>_<coordinate>: the longest coordinate the name ends with
        tails = [c for c in coordinates if core.endswith("_" + c)]
        return max(tails, key=len) if tails else None
    return None


@dataclass(frozen=True)
class Column:
    """One force column's part: `kind` is MUSCLE, UNUSED, RESERVE, RESIDUAL or UNKNOWN_COLUMN; `target` the
    muscle or coordinate it acts on ('' for FX..MZ and unknown columns)."""

    column: str
    kind: str
    target: str = ""


def classify(column: str, model, muscles, actuators: dict[str, str]) -> Column:
    """The rules of the module docstring, in order."""
    name = actuator_name(column)
    if name in muscles:
        return Column(column, MUSCLE, name)
    if any(m.name == name for m in model.muscles):
        return Column(column, UNUSED, name)
    coordinate = actuated_coordinate(name, model.coordinates, actuators)
    if name in RESIDUAL_NAMES or (coordinate is None and re.match(r"^residual_|.+_residual$", name)):
        return Column(column, RESIDUAL, coordinate or "")
    if coordinate is not None:
        return Column(column, RESIDUAL if coordinate in root_coordinates(model) or "residual" in name else RESERVE,
                      coordinate)
    return Column(column, UNKNOWN_COLUMN)


@dataclass(frozen=True)
class MatchedForces:
    """A force file's columns sorted out for one model's chain. Forces in N; reserves and residuals in N m
    (rotational coordinates, moments MX..MZ) or N (translations, FX..FZ)."""

    source: str  # the file's name
    kind: str  # STATIC_OPTIMIZATION, CMC or UNKNOWN
    time: np.ndarray  # (T,) s
    muscles: tuple[str, ...]  # (M,) the chain's muscles, in the order asked for
    forces: np.ndarray  # (T, M) N; NaN for a missing muscle (its force is unknown)
    missing: tuple[str, ...]  # chain muscles the file lacks
    unused: tuple[str, ...]  # columns that are muscles of the model the chain does not use (left side...)
    unknown: tuple[str, ...]  # columns that are nothing of the model
    reserves: tuple[str, ...]  # (R,) reserve actuator columns, as named in the file
    reserve_coordinates: tuple[str, ...]  # (R,) the coordinate each acts on
    reserve_values: np.ndarray  # (T, R) N m or N
    residuals: tuple[str, ...]  # (S,) residual actuator columns (FX..MZ, pelvis actuators)
    residual_values: np.ndarray  # (T, S) N or N m
    notes: tuple[str, ...]  # one line each: what was missing, left out, kept as reserves and residuals


def _refuse_other_model(ff: ForceFile, model, parts: list[Column], muscles) -> None:
    if not any(p.kind in (MUSCLE, UNUSED) for p in parts):
        raise InputError(f"{ff.name}: a force file for another model: none of its {len(ff.columns)} columns is a "
                         f"muscle of {model.name} ({len(model.muscles)} muscles); its columns: {_listed(ff.columns)}")
    if not any(p.kind == MUSCLE for p in parts):
        unused = [p.column for p in parts if p.kind == UNUSED]
        raise InputError(f"{ff.name}: none of the chain's {len(muscles)} muscles ({_listed(muscles)}) is in the file; "
                         f"it has {len(unused)} other muscle(s) of {model.name}: {_listed(unused)}")
    seen: dict[str, str] = {}
    for p in parts:
        if p.kind == MUSCLE and p.target in seen:
            raise InputError(f"{ff.name}: two columns hold muscle {p.target!r} ({seen[p.target]!r}, {p.column!r})")
        seen[p.target] = p.column


def _notes(ff: ForceFile, model, missing, unused, unknown, reserves, residuals) -> tuple[str, ...]:
    w = ff.name
    notes = [f"{w}: {ff.kind} forces, {len(ff.time)} frames, {ff.time[0]:g}-{ff.time[-1]:g} s"]
    if missing:
        notes.append(f"{w}: {len(missing)} chain muscle(s) missing, their forces unknown (NaN): {_listed(missing)}")
    if unused:
        notes.append(f"{w}: {len(unused)} muscle(s) of {model.name} the chain does not use ignored: {_listed(unused)}")
    if reserves:
        notes.append(f"{w}: {len(reserves)} reserve(s) kept by coordinate: "
                     + _listed(c if t in actuator_name(c) else f"{c} ({t})" for c, t in reserves))
    if residuals:
        notes.append(f"{w}: {len(residuals)} residual(s), not muscles: {_listed(residuals)}")
    if unknown:
        notes.append(f"{w}: {len(unknown)} column(s) {model.name} has no actuator for, ignored: {_listed(unknown)}")
    return tuple(notes)


def match_forces(force_file: ForceFile, model, muscles) -> MatchedForces:
    """`force_file`'s columns matched to `model` and its chain's `muscles` (module docstring, rules 1-5)."""
    ff, muscles = force_file, tuple(muscles)
    actuators = coordinate_actuators(model)
    parts = [classify(c, model, set(muscles), actuators) for c in ff.columns]
    _refuse_other_model(ff, model, parts, muscles)
    index = {p.target: j for j, p in enumerate(parts) if p.kind == MUSCLE}
    forces = np.full((len(ff.time), len(muscles)), np.nan)
    for i, m in enumerate(muscles):
        if m in index:
            forces[:, i] = ff.values[:, index[m]]
    of = lambda kind: [j for j, p in enumerate(parts) if p.kind == kind]  # noqa: E731
    res, rsd = of(RESERVE), of(RESIDUAL)
    missing = tuple(m for m in muscles if m not in index)
    unused = tuple(ff.columns[j] for j in of(UNUSED))
    unknown = tuple(ff.columns[j] for j in of(UNKNOWN_COLUMN))
    reserves = tuple(ff.columns[j] for j in res)
    residuals = tuple(ff.columns[j] for j in rsd)
    notes = _notes(ff, model, missing, unused, unknown, [(ff.columns[j], parts[j].target) for j in res], residuals)
    return MatchedForces(ff.name, ff.kind, ff.time, muscles, forces, missing, unused, unknown, reserves,
                         tuple(parts[j].target for j in res), ff.values[:, res], residuals, ff.values[:, rsd], notes)


@dataclass(frozen=True)
class SampledForces:
    """A matched file's values at a trial's frame times; NaN in frames the file does not cover."""

    time: np.ndarray  # (T',) s, the trial's
    forces: np.ndarray  # (T', M) N, MatchedForces.muscles order
    reserves: np.ndarray  # (T', R) N m or N
    residuals: np.ndarray  # (T', S) N or N m
    covered: np.ndarray  # (T',) bool: inside the file's time range, within half a trial frame
    note: str  # one line: how many of the trial's frames the file covers


def interpolate(t_file: np.ndarray, values: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(T', K) linear interpolation of (T, K) `values` at times `t`, held at the ends (no extrapolation);
    exact at the file's own times."""
    if len(t_file) == 1:
        return np.repeat(values, len(t), axis=0)
    tc = np.clip(t, t_file[0], t_file[-1])
    i = np.clip(np.searchsorted(t_file, tc, side="right") - 1, 0, len(t_file) - 2)
    w = ((tc - t_file[i]) / (t_file[i + 1] - t_file[i]))[:, None]
    return (1.0 - w) * values[i] + w * values[i + 1]


def forces_at(matched: MatchedForces, time, trial: str = "the trial") -> SampledForces:
    """The forces, reserves and residuals at a trial's frame `time` (T',) s. A frame is covered when it lies
    within the file's time range widened by half the trial's median frame interval (the file's end values
    are held there); outside, NaN. A trial no frame of which is covered is refused, naming both ranges."""
    t = np.asarray(time, dtype=float).ravel()
    if not len(t) or not np.all(np.isfinite(t)):
        raise InputError(f"{trial}: no frame times, or a non-finite one, to sample {matched.source} at")
    half = 0.5 * float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    t0, t1 = float(matched.time[0]), float(matched.time[-1])
    covered = (t >= t0 - half) & (t <= t1 + half)
    if not covered.any():
        raise InputError(f"{matched.source}: its time range {t0:g}-{t1:g} s does not overlap {trial}'s "
                         f"{t.min():g}-{t.max():g} s (a force file for another trial?)")

    def at(values):
        out = interpolate(matched.time, values, t)
        out[~covered] = np.nan
        return out

    note = (f"{matched.source}: covers {int(covered.sum())} of {trial}'s {len(t)} frames ({t0:g}-{t1:g} s)"
            + ("; forces unknown (NaN) in the others" if not covered.all() else ""))
    return SampledForces(t, at(matched.forces), at(matched.reserve_values), at(matched.residual_values), covered, note)
