"""An OpenCap session as it downloads: a folder, or its .zip, in OpenCap's layout.

    <session>/sessionMetadata.yaml           mass_kg, height_m, ... (optional here)
    <session>/OpenSimData/Model/*.osim        the subject's scaled model (its Geometry/ optional)
    <session>/OpenSimData/Kinematics/*.mot    the trials, in the model's coordinates
    <session>/MarkerData/, Videos/, ...       not read

`read_session(path)` reads it whole: the model, every trial with the model's own coordinates and signs
(trial.read_trial), the metadata. A trial that cannot be read is left out with a note; a session with
no model or no trial is refused in one line. A .zip is treated as hostile (`extracted`): every entry
name is checked (no absolute path, drive, `..`, link or duplicate), only the files above are extracted,
each within a size cap counted on the bytes actually inflated, all within MAX_TOTAL_BYTES, into a fresh
temporary folder removed before `read_session` returns.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import stat
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath

from explorer.errors import InputError, ModelError
from explorer.files import MAX_FLOW_DEPTH, flow_depth, read_capped
from explorer.osim.loading import ASSETS
from explorer.osim.model import Model
from explorer.osim.reader import read_osim
from explorer.trials.trial import Trial, read_trial

# OpenCap's example layout with a scaled LaiUhlrich2022, a sit-to-stand and a squat (assets/CREDITS.md).
EXAMPLE_SESSION = ASSETS / "sessions" / "OpenCapData_example"
METADATA = "sessionMetadata.yaml"
MODEL_DIR = ("OpenSimData", "Model")
KINEMATICS_DIR = ("OpenSimData", "Kinematics")
# Zip limits: entries listed, and bytes inflated per kind of file and in all.
MAX_ENTRIES = 20_000
MAX_BYTES = {".yaml": 64 * 2**10, ".osim": 32 * 2**20, ".mot": 64 * 2**20, ".vtp": 16 * 2**20}
MAX_TOTAL_BYTES = 512 * 2**20
MASS_NOTE_FRACTION = 0.02  # the metadata's mass_kg and the model's bodies differ by more: a note


@dataclass(frozen=True)
class Session:
    name: str  # the session folder's name (a zip's top folder, or the zip's own name)
    source: str  # the folder or .zip as given
    model_file: str  # e.g. "LaiUhlrich2022_scaled.osim"
    model: Model
    height_m: float | None  # from the metadata, or None
    metadata: dict  # sessionMetadata.yaml as read (empty without one)
    trial_files: tuple[str, ...]  # "STS1.mot", ... (the trials read, in name order)
    trials: tuple[Trial, ...]  # the same order
    notes: tuple[str, ...] = ()  # trials left out, columns ignored, the metadata's mass against the model's

    @property
    def mass_kg(self) -> float:
        """The model's total mass (every body)."""
        return float(sum(b.mass for b in self.model.bodies.values()))


def read_session(path: str | Path) -> Session:
    """The session in the folder or .zip at `path` (see the module docstring)."""
    path = Path(path)
    with extracted(path) as root:
        s = read_folder(root, source=str(path))
    if path.is_file():  # the extracted files are gone: the model keeps its bytes (the 3D check needs them)
        data = s.model.osim_bytes
        s = replace(s, model=replace(s.model, source=f"{path.name}/{'/'.join(MODEL_DIR)}/{s.model_file}", osim_bytes=data))
    return s


def read_folder(root: Path, source: str | None = None, keep_bytes: bool | None = None) -> Session:
    """A session folder (already extracted); `source` names it in the result (default: the folder)."""
    root = Path(root)
    where = root.name
    if not root.is_dir():
        raise InputError(f"{root}: no such session folder (or .zip)")
    model_dir, kin_dir = root.joinpath(*MODEL_DIR), root.joinpath(*KINEMATICS_DIR)
    metadata = _metadata(root / METADATA, where)
    model_path = _the_model(model_dir, metadata, where)
    try:
        model = read_osim(model_path)
    except ModelError as e:
        raise ModelError(f"{where}: {str(e).splitlines()[0]}") from None
    if keep_bytes or (keep_bytes is None and source is not None and Path(source).is_file()):
        model = replace(model, osim_bytes=model_path.read_bytes())
    files = sorted((p for p in kin_dir.glob("*") if p.suffix.lower() == ".mot" and p.is_file()),
                   key=lambda p: p.name.lower()) if kin_dir.is_dir() else []
    if not files:
        raise InputError(f"{where}: no trials (no {'/'.join(KINEMATICS_DIR)}/*.mot)")
    trials, names, notes = [], [], []
    for f in files:
        try:
            t = read_trial(f, model)
        except InputError as e:
            notes.append(f"{f.name}: left out ({str(e).splitlines()[0].removeprefix(f.name + ': ')})")
            continue
        trials.append(t)
        names.append(f.name)
        notes.extend(t.notes)
    if not trials:
        raise InputError(f"{where}: no trial could be read ({notes[0]})")
    height = _positive(metadata, "height_m", where, notes)
    mass = _positive(metadata, "mass_kg", where, notes)
    total = float(sum(b.mass for b in model.bodies.values()))
    if mass is not None and abs(mass - total) > MASS_NOTE_FRACTION * mass:
        notes.append(f"{METADATA}: mass_kg {mass:g}, but the model's bodies weigh {total:.1f} kg (the model's is used)")
    return Session(where, source or str(root), model_path.name, model, height, metadata, tuple(names), tuple(trials),
                   tuple(notes))


def _metadata(path: Path, where: str) -> dict:
    if not path.is_file():
        return {}
    import yaml

    try:
        data = read_capped(path, InputError, MAX_BYTES[".yaml"])
    except InputError as e:  # a link to /dev/zero, a file too large: named as the session's file
        raise InputError(f"{where}/{METADATA}: {str(e).split(': ', 1)[-1]}") from None
    try:
        text = data.decode("utf-8-sig")
        if flow_depth(text) > MAX_FLOW_DEPTH:
            raise InputError(f"{where}/{METADATA}: brackets nested more than {MAX_FLOW_DEPTH} deep; not metadata")
        if any(isinstance(ev, yaml.AliasEvent) for ev in yaml.parse(text, Loader=yaml.SafeLoader)):
            raise InputError(f"{where}/{METADATA}: YAML aliases are not accepted")
        meta = yaml.safe_load(text)
    except UnicodeDecodeError:
        raise InputError(f"{where}/{METADATA}: not a text file") from None
    except RecursionError:
        raise InputError(f"{where}/{METADATA}: nested too deeply to be metadata") from None
    except yaml.YAMLError as e:
        raise InputError(f"{where}/{METADATA}: not valid YAML ({str(e).splitlines()[0]})") from None
    if meta is None:
        return {}
    if not isinstance(meta, dict):
        raise InputError(f"{where}/{METADATA}: not a mapping of names to values")
    return meta


def _positive(meta: dict, key: str, where: str, notes: list) -> float | None:
    if key not in meta or meta[key] is None:
        return None
    v = meta[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not _finite(v) or v <= 0:
        notes.append(f"{METADATA}: {key} {str(v)[:40]!r} is not a positive number (ignored)")
        return None
    return float(v)


def _finite(v) -> bool:
    """A float or int a float can hold, finite (YAML reads 10**400 as an int, 1e400 as inf)."""
    try:
        return math.isfinite(float(v))
    except OverflowError:
        return False


def _the_model(folder: Path, meta: dict, where: str) -> Path:
    found = sorted(p for p in folder.glob("*") if p.suffix.lower() == ".osim" and p.is_file()) if folder.is_dir() else []
    if not found:
        raise InputError(f"{where}: no model (no {'/'.join(MODEL_DIR)}/*.osim)")
    if len(found) == 1:
        return found[0]
    named = str(meta.get("openSimModel", ""))
    pick = [p for p in found if named and p.stem.lower() in (named.lower(), f"{named.lower()}_scaled")]
    if len(pick) == 1:
        return pick[0]
    raise InputError(f"{where}: {len(found)} models in {'/'.join(MODEL_DIR)} ({', '.join(p.name for p in found[:4])}); "
                     f"keep the subject's scaled model only")


# ---------------------------------------------------------------------------------------------- zips

def _wanted(parts: tuple[str, ...]) -> str | None:
    """The kind of a session file an entry is (its MAX_BYTES key), relative to the session root; None
    for anything not read."""
    suffix = PurePosixPath(parts[-1]).suffix.lower()
    if parts == (METADATA,):
        return ".yaml"
    if len(parts) == 3 and parts[:2] == MODEL_DIR and suffix == ".osim":
        return ".osim"
    if len(parts) == 4 and parts[:2] == MODEL_DIR and parts[2] == "Geometry" and suffix == ".vtp":
        return ".vtp"
    if len(parts) == 3 and parts[:2] == KINEMATICS_DIR and suffix == ".mot":
        return ".mot"
    return None


def _entry_parts(info: zipfile.ZipInfo, zname: str) -> tuple[str, ...]:
    name = info.filename
    p = PurePosixPath(name.replace("\\", "/"))
    if name.startswith(("/", "\\")) or (p.parts and ":" in p.parts[0]) or ".." in p.parts or "\0" in name:
        raise InputError(f"{zname}: entry {name[:80]!r} points outside the session folder; refused")
    mode = info.external_attr >> 16
    if stat.S_ISLNK(mode):
        raise InputError(f"{zname}: entry {name[:80]!r} is a link; refused")
    return tuple(x for x in p.parts if x not in ("", "."))


@contextlib.contextmanager
def extracted(path: Path):
    """The session folder at `path`, or for a .zip its session files checked and extracted into a
    temporary folder (removed on leaving)."""
    path = Path(path)
    if path.is_dir():
        yield path
        return
    if not path.is_file():
        raise InputError(f"{path}: no such session folder or .zip")
    zname = path.name
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, OSError) as e:
        raise InputError(f"{zname}: not a readable .zip ({e})") from None
    tmp = Path(tempfile.mkdtemp(prefix="explorer_session_"))
    try:
        with zf:
            root = _extract(zf, zname, tmp, path.stem)
        yield root
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _extract(zf: zipfile.ZipFile, zname: str, tmp: Path, stem: str) -> Path:
    infos = zf.infolist()
    if len(infos) > MAX_ENTRIES:
        raise InputError(f"{zname}: {len(infos)} entries, over the {MAX_ENTRIES} limit; refused")
    entries, seen = [], set()
    for info in infos:
        parts = _entry_parts(info, zname)
        key = "/".join(parts).lower()
        if key in seen and not info.is_dir():
            raise InputError(f"{zname}: entry {info.filename[:80]!r} appears twice; refused")
        seen.add(key)
        if parts and not info.is_dir():
            entries.append((info, parts))
    # The session root: the folder holding OpenSimData/ (at the top, or one folder down as OpenCap zips it).
    roots = {parts[:i] for _, parts in entries for i in range(len(parts)) if parts[i:i + 1] == ("OpenSimData",)}
    roots = {r for r in roots if len(r) <= 1}
    if len(roots) != 1:
        found = ", ".join(sorted("/".join(r) or "." for r in roots))
        raise InputError(f"{zname}: " + ("no OpenSimData folder (not an OpenCap session)" if not roots else
                                         f"{len(roots)} sessions in one .zip ({found})"))
    top = roots.pop()
    root = tmp / _safe(top[0] if top else stem)
    total = 0
    for info, parts in entries:
        if parts[:len(top)] != top:
            continue
        rel = parts[len(top):]
        kind = _wanted(rel)
        if kind is None:
            continue
        if info.flag_bits & 0x1:
            raise InputError(f"{zname}: {info.filename[:80]!r} is encrypted; refused")
        cap = MAX_BYTES[kind]
        if info.file_size > cap:
            raise InputError(f"{zname}: {info.filename[:80]!r} is {_size(info.file_size)}, over the "
                             f"{_size(cap)} limit for a {kind} file; refused")
        dest = root.joinpath(*rel)
        dest.parent.mkdir(parents=True, exist_ok=True)
        total = _inflate(zf, info, dest, cap, kind, total, zname)
    root.mkdir(exist_ok=True)
    return root


def _inflate(zf, info, dest: Path, cap: int, kind: str, total: int, zname: str) -> int:
    """Copy one entry, counting the bytes actually inflated (a header's sizes can lie)."""
    n = 0
    try:
        with zf.open(info) as src, open(dest, "xb") as out:
            while chunk := src.read(1 << 16):
                n += len(chunk)
                if n > cap or total + n > MAX_TOTAL_BYTES:
                    limit = f"{_size(cap)} limit for a {kind} file" if n > cap else f"{_size(MAX_TOTAL_BYTES)} limit in all"
                    raise InputError(f"{zname}: {info.filename[:80]!r} inflates past the {limit}; refused")
                out.write(chunk)
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, NotImplementedError, RuntimeError) as e:
        raise InputError(f"{zname}: {info.filename[:80]!r} cannot be read ({str(e)[:80]})") from None
    except (OSError, zlib.error) as e:  # a damaged entry
        raise InputError(f"{zname}: {info.filename[:80]!r} cannot be read ({str(e)[:80]})") from None
    return total + n


def _size(n: int) -> str:
    return f"{n / 2**20:.1f} MB" if n >= 2**20 else f"{n} bytes"


def _safe(name: str) -> str:
    """A folder name for the session (it is named by it): odd characters replaced."""
    return "".join(ch if ch.isalnum() or ch in "-_. " else "_" for ch in name).strip(" .")[:100] or "session"
