"""Recordings as labs write them: coordinate tables read against a model.

Files: OpenSim .mot/.sto with the headers of OpenSim 3.x and 4.x (key=value lines, or SIMM's
`datacolumns N`, up to `endheader`), tab- or space-separated; CSV (comma-separated) with a header row,
optionally after OpenSim's own key=value header (CSVFileAdapter writes one) or `#` comment lines.
Columns: coordinate names (`knee_angle_r`) or OpenSim 4 state paths, as a StatesTrajectory `.sto`
writes them (`/jointset/knee_r/knee_angle_r/value`; its `/speed` and muscle-state columns are ignored).
Units: `inDegrees=yes|no`; without that line a file of state paths is in radians (OpenSim writes states
in its internal units), any other in degrees. Only rotational coordinates are converted.

Columns the model has no coordinate for (pelvis translations named `pelvis.pos.x`, EMG, markers...)
are ignored with one note naming them, as OpenSim's own tools do; a sagittal coordinate the 4-link
posture needs is refused in one line naming it. A file whose values lie outside the model's ranges was
written for another convention: refused, unless its names and values prove which (FAMILIES: a column
only that family has, and every sagittal value inside that family's ranges), and then read with that
family's signs and a note saying so.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.dynamics.sagittal_model import file_postures, sagittal_model
from explorer.errors import InputError
from explorer.files import read_capped
from explorer.osim.loading import load_model

TIME = "time"
# OpenSim 4 state paths: the coordinate's value; every other path (speeds, muscle states) is not a coordinate.
# (With or without the leading slash: OpenSim 4.0's tools wrote some without it.)
_STATE_VALUE = re.compile(r"^/?jointset/[^/]+/([^/]+)/value$")
# A bundled model -> coordinate names that only its family writes, and so prove a file was written for it
# (LaiUhlrich2022/Rajagopal's walker knee: knee flexion positive; gait2354's is negative).
FAMILIES = {"LaiUhlrich2022": ("knee_angle_r_beta", "knee_angle_l_beta")}
SHOWN = 6  # column names a note or refusal lists before "+N more"
MAX_COLUMNS = 100_000  # an OpenSim states file of every muscle's states has a few thousand
MAX_LINES = 2_000_000  # a million frames (a CRLF counted twice): hours at 100 Hz
_LINE_BREAKS = "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"  # where str.splitlines splits


@dataclass(frozen=True)
class Table:
    header: dict[str, str]  # key=value lines before `endheader` (and in `#` comments of a CSV)
    columns: list[str]
    data: np.ndarray  # (T, C)


def _listed(names) -> str:
    names = list(names)
    more = f" (+{len(names) - SHOWN} more)" if len(names) > SHOWN else ""
    return ", ".join(names[:SHOWN]) + more


def read_table(path: str | Path) -> Table:
    """The numbers of a .mot/.sto/.csv and its column names and header (see the module docstring).
    InputError, one line naming the file and the row, for anything that is not such a table."""
    path = Path(path)
    where = path.name
    raw = read_capped(path, InputError)
    try:
        if b"\0" in raw:
            raise UnicodeDecodeError("utf-8", raw, 0, 1, "NUL")
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise InputError(f"{where}: not a text file") from None
    breaks = sum(text.count(c) for c in _LINE_BREAKS)
    if breaks > MAX_LINES:  # counted before the lines are split: a file of a billion empty lines costs nothing
        raise InputError(f"{where}: {breaks} lines, more than the {MAX_LINES} read")
    lines = text.splitlines()
    csv = path.suffix.lower() == ".csv"
    end = next((i for i, ln in enumerate(lines) if ln.strip().lower() == "endheader"), None)
    if end is None and not csv:
        raise InputError(f"{where}: no 'endheader' line (not an OpenSim .mot/.sto file)")
    header: dict[str, str] = {}
    for ln in lines[:end or 0]:
        if "=" in ln:
            k, v = ln.split("=", 1)
            header[k.strip()] = v.strip()
    body = lines[end + 1:] if end is not None else lines
    if csv:
        for ln in body:
            if ln.lstrip().startswith("#") and "=" in ln:
                k, v = ln.lstrip()[1:].split("=", 1)
                header.setdefault(k.strip(), v.strip())
        body = [ln for ln in body if not ln.lstrip().startswith("#")]
    rows = [ln for ln in body if ln.strip()]
    if not rows:
        raise InputError(f"{where}: no column names" + (" after 'endheader'" if end is not None else ""))
    names = rows[0]
    sep = "\t" if "\t" in names else "," if "," in names else None
    pieces = names.split(sep, MAX_COLUMNS) if sep else names.split(None, MAX_COLUMNS)
    if len(pieces) > MAX_COLUMNS:
        raise InputError(f"{where}: more than {MAX_COLUMNS} columns")
    columns = [c.strip().strip('"').strip() for c in pieces]  # a CSV may quote its names
    if sep == "\t" and columns and not columns[-1]:
        columns = columns[:-1]  # a trailing tab
    data = _numbers(rows[1:], sep, columns, where)
    if not len(data):
        raise InputError(f"{where}: no frames (only a header)")
    bad = np.argwhere(~np.isfinite(data))
    if len(bad):
        r, c = bad[0]
        raise InputError(f"{where}: row {r + 1} column {columns[c]!r} is {data[r, c]}")
    return Table(header, columns, data)


CHUNK_ROWS = 4096  # rows parsed at once: the memory of a table is its numbers, not their text split all at once


def _numbers(rows: list[str], sep: str | None, columns: list[str], where: str) -> np.ndarray:
    """(T, C) numbers of the data rows, CHUNK_ROWS at a time; InputError naming the first row with a
    value too many or too few, or one that is not a number."""
    n = len(columns)
    data = np.empty((len(rows), n))
    for at in range(0, len(rows), CHUNK_ROWS):
        cells = [_cells(ln, sep, n) for ln in rows[at:at + CHUNK_ROWS]]
        for k, c in enumerate(cells, at + 1):
            if len(c) != n:
                raise InputError(f"{where}: data row {k} has {_count(rows[k - 1], sep, c)} values for {n} columns")
        try:
            data[at:at + len(cells)] = np.array(cells, dtype=float).reshape(-1, n)
        except ValueError:
            k, j = next((k, j) for k, c in enumerate(cells) for j, v in enumerate(c) if not _number(v))
            raise InputError(f"{where}: data row {at + k + 1} column {columns[j]!r} is {cells[k][j].strip()[:20]!r}, "
                             "not a number") from None
    return data


def _cells(line: str, sep: str | None, n: int) -> list[str]:
    """A data row's values: comma-separated (a trailing empty one dropped) or whitespace-separated (a
    tab-separated file's rows too); at most n + 1 of them split off, so a row of millions costs nothing."""
    if sep == ",":
        c = line.split(",", n + 1)
        return c[:-1] if len(c) == n + 1 and not c[-1].strip() else c
    return line.split(None, n)


def _count(line: str, sep: str | None, cells: list[str]) -> str:
    """How many values a row that has the wrong number holds (for a row of a million, "more than N")."""
    if sep == ",":
        k = line.count(",") + 1
        return str(k - 1 if len(cells) == k and not cells[-1].strip() else k)
    return str(len(line.split())) if len(line) < 100_000 else f"more than {len(cells) - 1}"


def _number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def coordinate_name(column: str) -> str | None:
    """The coordinate a column holds: its own name, or the coordinate of an OpenSim 4 `/jointset/J/C/value`
    state path; None for any other state path (`/speed`, `/forceset/...`)."""
    if "/" not in column:
        return column
    m = _STATE_VALUE.match(column)
    return m.group(1) if m else None


def in_degrees(table: Table, where: str) -> bool:
    """`inDegrees` (yes/no, any case); without it: radians for a file of state paths, else degrees."""
    key = next((k for k in table.header if k.lower() == "indegrees"), None)
    if key is None:
        return not any("/" in c for c in table.columns)
    v = table.header[key].strip().lower()
    if v not in ("yes", "no"):
        raise InputError(f"{where}: inDegrees={table.header[key]!r} (yes or no)")
    return v == "yes"


# Without an inDegrees line, sagittal angles all within this (deg) look like radians read as degrees.
RADIANS_LOOK_DEG = np.pi + 0.05


def _radians_note(table: Table, sm, co: Coordinates, where: str) -> str | None:
    """A note when a file with no inDegrees line read in degrees keeps every sagittal angle within +-pi
    (a sit-to-stand in degrees flexes the knee past 60): radians, probably."""
    if any(k.lower() == "indegrees" for k in table.header) or any("/" in c for c in table.columns):
        return None
    if max(float(np.abs(co.values[c]).max()) for c in sm.mapping.coordinates) > RADIANS_LOOK_DEG:
        return None
    return (f"{where}: no inDegrees line and every sagittal angle within +-{RADIANS_LOOK_DEG:.2f}: read as "
            "degrees; if they are radians, add inDegrees=no to the header")


def time_column(table: Table, where: str) -> np.ndarray:
    for i, c in enumerate(table.columns):
        if c.lower() == TIME:
            return table.data[:, i]
    raise InputError(f"{where}: no 'time' column")


@dataclass(frozen=True)
class Coordinates:
    """A table's coordinate columns for one model: values in degrees (rotational) or metres, by name."""

    values: dict[str, np.ndarray]  # coordinate -> (T,)
    ignored: list[str]  # column names the model has no coordinate for
    states: list[str]  # state paths that are not coordinate values (speeds, muscle states)


def coordinates(table: Table, model, where: str) -> Coordinates:
    """The columns of `table` that are coordinates of `model`, converted to degrees where rotational."""
    degrees = in_degrees(table, where)
    values, ignored, states = {}, [], []
    for j, col in enumerate(table.columns):
        if col.lower() == TIME:
            continue
        name = coordinate_name(col)
        if name is None:
            states.append(col)
            continue
        c = model.coordinates.get(name)
        if c is None:
            ignored.append(col)
            continue
        if name in values:
            raise InputError(f"{where}: two columns hold coordinate {name!r}")
        v = table.data[:, j]
        values[name] = np.degrees(v) if c.rotational and not degrees else v.copy()
    return Coordinates(values, ignored, states)


def ignored_note(where: str, model, co: Coordinates) -> str | None:
    """One line naming the columns left out, or None."""
    parts = []
    if co.ignored:
        parts.append(f"ignored {len(co.ignored)} column(s) {model.name} has no coordinate for: {_listed(co.ignored)}")
    if co.states:
        parts.append(f"ignored {len(co.states)} state column(s) that are not coordinate values "
                     f"(speeds, muscle states: {_listed(co.states[:2])}{', ...' if len(co.states) > 2 else ''})")
    return f"{where}: {'; '.join(parts)}" if parts else None


def model_postures(table: Table, model, where: str) -> tuple[np.ndarray, list[str]]:
    """(T, 5) postures (degrees) from `table` read with `model`'s own coordinates and signs, and the
    notes on what was left out or read with another family's signs (module docstring)."""
    co = coordinates(table, model, where)
    sm = sagittal_model(model)
    missing = [c for c in sm.mapping.coordinates if c not in co.values]
    if missing:
        lacks = f"; {model.name} has no coordinate(s) {_listed(co.ignored)}" if co.ignored else ""
        raise InputError(f"{where}: does not match model {model.name}: missing coordinate column(s) "
                         f"{', '.join(missing)}{lacks}")
    notes = [n for n in (ignored_note(where, model, co), _radians_note(table, sm, co, where)) if n]
    try:
        return file_postures(model, list(co.values), np.stack(list(co.values.values()), axis=1), where), notes
    except InputError as refusal:
        family = proven_family(table, model)
        if family is None:
            raise
        own, signature = family
        fco = coordinates(table, own, where)
        try:
            postures = file_postures(own, list(fco.values), np.stack(list(fco.values.values()), axis=1), where)
        except InputError:
            raise refusal from None
        fsm = sagittal_model(own)
        flipped = [c for c, a, b in zip(sm.mapping.coordinates, sm.mapping.signs, fsm.mapping.signs) if a != b]
        why = str(refusal).split(f"does not match model {model.name}: ", 1)[-1].split(" (a file")[0]
        notes.append(f"{where}: written for {own.name}'s sign convention (its {signature} column; {why} in "
                     f"{model.name}): read with {own.name}'s signs, {', '.join(flipped) or 'no coordinate'} reversed")
        return postures, notes


def proven_family(table: Table, model):
    """(the bundled model, the column that proves it) whose family wrote `table`, if a column only that
    family has is there and `model` lacks it; else None."""
    names = {coordinate_name(c) for c in table.columns}
    for family, signature in FAMILIES.items():
        hit = next((s for s in signature if s in names), None)
        if hit is not None and not any(s in model.coordinates for s in signature):
            return load_model(family), hit
    return None
