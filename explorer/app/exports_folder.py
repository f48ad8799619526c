"""The exports folder: each exported file is also kept there, named after the posture that produced it,
and the folder stays bounded (count and size; the oldest exports are removed first). Only files named
like exports are ever removed: anything else a user keeps in that folder is left alone."""

from __future__ import annotations

import os
import re
import tempfile
import threading
from pathlib import Path

from explorer.analyses.quantities import QUANTITIES, TRIAL_QUANTITIES

MAX_FILES = 200
MAX_BYTES = 200 * 2**20
EXTENSIONS = ("png", "svg", "pdf", "csv")
MOVIES = ("gif", "mp4")  # a whole trial's animation: named after the trial and the quantity
_EXPORT = re.compile(r"^[A-Za-z0-9]+(?:_[A-Za-z0-9]+)*?(?:_t0[+-]\d+)?_t1[+-]\d+_t2[+-]\d+_t3[+-]\d+_tilt[+-]\d+"
                     r"\.(?:%s)$" % "|".join(EXTENSIONS))
# ... coloured by a posture's quantity or by what each muscle did along the trial
_MOVIE = re.compile(r"^[A-Za-z0-9_+\-]+_(?:%s)\.(?:%s)$" % (
    "|".join(q.key for q in (*QUANTITIES.values(), *TRIAL_QUANTITIES.values())), "|".join(MOVIES)))
# a trial's contributions (chart and table): named after the trial
_TRIAL_FIGURE = re.compile(r"^[A-Za-z0-9_+\-]+_contributions\.(?:%s)$" % "|".join(EXTENSIONS))
_lock = threading.Lock()


def export_name(stem: str, posture, ext: str) -> str:
    """`stem`_t1.._t2.._t3.._tilt...`ext` from the posture of the content (theta1..3, pelvic tilt, degrees;
    or theta0..3, tilt: theta0 named when it is not 0)."""
    p = [float(v) for v in posture]
    if len(p) not in (4, 5) or not all(abs(v) < 1e6 for v in p):  # NaN fails this too
        raise ValueError(f"export name: posture {posture!r} is not 4 or 5 finite angles")
    t0 = p.pop(0) if len(p) == 5 else 0.0
    lead = f"_t0{t0:+.0f}" if round(t0) != 0 else ""
    if ext not in EXTENSIONS or not re.fullmatch(r"[A-Za-z0-9]+(?:_[A-Za-z0-9]+)*", stem):
        raise ValueError(f"export name: stem {stem!r} / extension {ext!r}")
    return f"{stem}{lead}_t1{p[0]:+.0f}_t2{p[1]:+.0f}_t3{p[2]:+.0f}_tilt{p[3]:+.0f}.{ext}"


def trial_export_name(trial: str, quantity_key: str, ext: str) -> str:
    """`trial`_`quantity`.`ext` for a trial's animation (odd characters of the trial's name replaced)."""
    if ext not in MOVIES:
        raise ValueError(f"export name: animation extension {ext!r}")
    return f"{re.sub(r'[^A-Za-z0-9_+-]', '_', f'{trial}_{quantity_key}')[:150]}.{ext}"


def trial_figure_name(trial: str, what: str, ext: str) -> str:
    """`trial`_`what`.`ext` for a trial's figure or table (what: "contributions")."""
    if ext not in EXTENSIONS or what != "contributions":
        raise ValueError(f"export name: {what!r} / extension {ext!r}")
    return f"{re.sub(r'[^A-Za-z0-9_+-]', '_', trial)[:150]}_{what}.{ext}"


def is_export(name: str) -> bool:
    return bool(_EXPORT.match(name) or _MOVIE.match(name) or _TRIAL_FIGURE.match(name))


def save(folder: Path, name: str, data: bytes, max_files: int = MAX_FILES, max_bytes: int = MAX_BYTES) -> Path:
    """Write `data` as folder/name (written whole, then renamed into place), then remove the oldest exports
    until at most `max_files` of them, of at most `max_bytes` together, remain."""
    if not is_export(name):
        raise ValueError(f"{name!r} is not an export's name")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with _lock:
        fd, tmp = tempfile.mkstemp(prefix=".export_", dir=folder)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            os.replace(tmp, folder / name)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        prune(folder, max_files, max_bytes, keep=name)
    return folder / name


def prune(folder: Path, max_files: int = MAX_FILES, max_bytes: int = MAX_BYTES, keep: str | None = None) -> list:
    """Remove the oldest exports in `folder` beyond the bounds (never `keep`); returns the names removed."""
    files = []
    for e in os.scandir(folder):
        if e.is_file(follow_symlinks=False) and is_export(e.name):
            try:
                st = e.stat(follow_symlinks=False)
            except FileNotFoundError:  # removed meanwhile by another of a room's workers
                continue
            files.append((st.st_mtime, e.name, st.st_size))
    files.sort()
    count, total = len(files), sum(f[2] for f in files)
    removed = []
    for _, name, size in files:
        if count <= max_files and total <= max_bytes:
            break
        if name == keep:
            continue
        try:
            (Path(folder) / name).unlink()
        except FileNotFoundError:
            pass
        count, total = count - 1, total - size
        removed.append(name)
    return removed
