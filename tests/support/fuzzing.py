"""Damaged copies of the bundled files, and the reader each one reaches: shared by scripts/fuzz_readers.py
(thousands of cases, each in a worker with a time limit) and tests/test_fuzz_readers.py (Hypothesis).

A case is a seed (a bundled file a user's file could stand for, and the reader it reaches) and a list of
mutations (flipped bytes, truncation, deleted and duplicated spans, extreme numbers, dropped elements and
lines, junk), all drawn from one random generator: the same (seed, index) gives the same bytes. `run` writes
the case into a folder and feeds it to its reader, as the GUI or the CLI would, and says what happened:
read, refused (InputError/ModelError, one line naming the file), or other (any other exception, a
refusal that is not one line naming the file, or a warning).
"""

from __future__ import annotations

import io
import random
import re
import shutil
import traceback
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path

from explorer.errors import InputError, ModelError
from explorer.osim.loading import ASSETS

CHECK_POSTURE = ((0.0, 90.0, -90.0, 0.0),)  # the seated posture a model loaded for the GUI is evaluated at
SESSION = ASSETS / "sessions" / "OpenCapData_example"
GEOMETRY = ASSETS / "osim" / "Geometry"
MODEL_FOR_MESHES = ASSETS / "osim" / "gait2354_simbody.osim"  # its meshes are the .vtp seeds
EXTREMES = (b"1e308", b"-1e308", b"nan", b"NaN", b"inf", b"-inf", b"Infinity", b"0", b"-0", b"1e400", b"-1e400",
            b"1e-320", b"99999999999999999999999999999999", b"-2147483649", b"18446744073709551617", b"1" + b"0" * 400)
JUNK = (b"\0", b"\xff\xfe\xfd", b"\xe2\x80\xae", b"<", b">", b"&", b"&amp;", b"]]>", b"<!--", b"<![CDATA[", b"<x>", b"</x>",
        b"<!DOCTYPE d [<!ENTITY e SYSTEM 'file:///dev/zero'>]>", b"&e;", b"*a ", b"&a ", b"!!python/object:os.system",
        b"{", b"}", b"[", b"]", b":", b"- ", b"\t", b",", b"\r", b"\n", b"endheader\n", b"=", b"inDegrees=no\n",
        b"#", b"-", b"e", b".", b" ", b'"', b"'", b"\\", b"%", b"nrows=1000000000\n", b"datacolumns 10000000\n")
NUMBER = re.compile(rb"(?<![\w.])[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?(?![\w.])")
START_TAG = re.compile(rb"<([A-Za-z_][\w.:-]*)[\s/>]")


# ----------------------------------------------------------------------------------------- mutations

def _span(n: int, rng: random.Random, most: int = 4096) -> tuple[int, int]:
    """A random [a, b) within n bytes, at most `most` long (sometimes a single byte)."""
    if n == 0:
        return 0, 0
    a = rng.randrange(n)
    return a, min(n, a + rng.choice((1, rng.randint(1, 64), rng.randint(1, most))))


def flip_bytes(data: bytes, rng: random.Random) -> bytes:
    out = bytearray(data)
    for _ in range(rng.choice((1, 2, 8, 64))):
        if out:
            i = rng.randrange(len(out))
            out[i] = out[i] ^ (1 << rng.randrange(8)) if rng.random() < 0.5 else rng.randrange(256)
    return bytes(out)


def truncate(data: bytes, rng: random.Random) -> bytes:
    return data[:rng.randrange(len(data) + 1)]


def delete_span(data: bytes, rng: random.Random) -> bytes:
    a, b = _span(len(data), rng)
    return data[:a] + data[b:]


def duplicate_span(data: bytes, rng: random.Random) -> bytes:
    a, b = _span(len(data), rng)
    at = rng.randrange(len(data) + 1)
    return data[:at] + data[a:b] * rng.choice((1, 2, 10)) + data[at:]


def extreme_numbers(data: bytes, rng: random.Random) -> bytes:
    """One to a few numbers replaced by 1e308, nan, inf, 0, a huge integer..."""
    for _ in range(rng.choice((1, 1, 2, 5))):
        if not data:
            break
        m = NUMBER.search(data, rng.randrange(len(data))) or NUMBER.search(data)
        if m is None:
            break
        data = data[:m.start()] + rng.choice(EXTREMES) + data[m.end():]
    return data


def drop_lines(data: bytes, rng: random.Random) -> bytes:
    lines = data.splitlines(keepends=True)
    if not lines:
        return data
    a = rng.randrange(len(lines))
    b = min(len(lines), a + rng.choice((1, 1, 3, 20)))
    return b"".join(lines[:a] + lines[b:])


def drop_element(data: bytes, rng: random.Random) -> bytes:
    """An XML element removed whole (<tag ...>...</tag>, nesting of the same tag counted); lines for
    anything that is not XML."""
    m = START_TAG.search(data, rng.randrange(len(data))) if data else None
    m = m or START_TAG.search(data)
    if m is None:
        return drop_lines(data, rng)
    tag, start = m.group(1), m.start()
    close = data.find(b">", m.end() - 1)
    if close < 0:
        return data[:start]
    if data[close - 1:close] == b"/":
        return data[:start] + data[close + 1:]
    depth, pos = 1, close + 1
    opening, ending = re.compile(rb"<" + re.escape(tag) + rb"[\s/>]"), b"</" + tag + b">"
    while depth:
        e = data.find(ending, pos)
        if e < 0:
            return data[:start]
        o = opening.search(data, pos, e)
        if o is not None:
            depth, pos = depth + 1, o.end()
        else:
            depth, pos = depth - 1, e + len(ending)
    return data[:start] + data[pos:]


def junk(data: bytes, rng: random.Random) -> bytes:
    at = rng.randrange(len(data) + 1)
    bits = rng.choice(JUNK) if rng.random() < 0.7 else rng.randbytes(rng.choice((1, 16, 256)))
    return data[:at] + bits + data[at:]


MUTATIONS = {f.__name__: f for f in (flip_bytes, truncate, delete_span, duplicate_span, extreme_numbers, drop_lines,
                                     drop_element, junk)}
# how often each is drawn: numbers and elements damage a file in the ways a reader must check
WEIGHTS = {"flip_bytes": 2, "truncate": 1, "delete_span": 1, "duplicate_span": 1, "extreme_numbers": 4,
           "drop_lines": 1, "drop_element": 2, "junk": 2}


def mutate(data: bytes, rng: random.Random) -> tuple[bytes, tuple[str, ...]]:
    """One to three mutations of `data`, and their names."""
    names = tuple(rng.choices(list(WEIGHTS), weights=list(WEIGHTS.values()), k=rng.choice((1, 1, 1, 2, 3))))
    for name in names:
        data = MUTATIONS[name](data, rng)
    return data, names


# --------------------------------------------------------------------------------------------- seeds

@dataclass(frozen=True)
class Seed:
    """A bundled file mutated into `name` (relative to the case folder) and read by `reader` (READERS).
    `model`: the bundled model a trial is read with; `base`: the folder copied into the case first."""

    reader: str
    source: Path
    name: str
    model: str | None = None
    weight: float = 1.0


def seeds() -> list[Seed]:
    """Every bundled file a user's file could stand for."""
    out = [Seed("osim", p, p.name) for p in sorted((ASSETS / "osim").glob("*.osim"))]
    out += [Seed("model_json", p, p.name, weight=0.5) for p in sorted((ASSETS / "models").glob("*.json"))]
    meshes = ("foot.vtp", "bofoot.vtp", "femur_r.vtp", "tibia_r.vtp", "pelvis.vtp", "talus.vtp")
    out += [Seed("mesh", GEOMETRY / m, f"Geometry/{m}", weight=0.6) for m in meshes]
    for p in sorted((ASSETS / "trials").glob("*")):
        if "_grf" in p.name:
            out.append(Seed("grf", p, p.name, weight=3))
            continue
        model = "LaiUhlrich2022" if p.stem.endswith("_LaiUhlrich2022") else "gait2354"
        out.append(Seed("trial", p, p.name, model))
        if p.suffix == ".mot":  # the same text as a .sto (OpenSim writes both) and as a CSV of coordinates
            out.append(Seed("trial", p, p.with_suffix(".sto").name, model, weight=0.3))
    out.append(Seed("trial", SESSION / "OpenSimData/Kinematics/STS1.mot", "STS1.mot", "LaiUhlrich2022", weight=0.5))
    for rel in ("sessionMetadata.yaml", "OpenSimData/Model/LaiUhlrich2022_scaled.osim", "OpenSimData/Kinematics/STS1.mot"):
        out.append(Seed("session", SESSION / rel, f"{SESSION.name}/{rel}", weight=1.5 if rel.endswith("yaml") else 1))
        out.append(Seed("session_zip_member", SESSION / rel, f"{SESSION.name}.zip", weight=0.5))
    out.append(Seed("session_zip", SESSION, f"{SESSION.name}.zip", weight=2))
    if _has_force_files():  # OpenSim force files (StaticOptimization, CMC), read for muscle contributions
        out += [Seed("force_file", p, p.name, weight=2 if "CMC" in p.name else 0.5) for p in sorted((ASSETS / "forces").glob("*.sto"))]
    for p in sorted((ASSETS / "lessons").glob("*.yaml")):
        out.append(Seed("lesson", p, p.name, weight=1.5))
        out.append(Seed("lesson", p, p.with_suffix(".json").name, weight=0.7))
    return out


def _has_force_files() -> bool:
    import importlib.util

    return (ASSETS / "forces").is_dir() and importlib.util.find_spec("explorer.trials.force_file") is not None


def seed_bytes(seed: Seed) -> bytes:
    """The undamaged file a seed stands for (a lesson's .json: its YAML as JSON; a zip: the session zipped)."""
    if seed.reader == "session_zip":
        return session_zip(SESSION)
    if seed.name.endswith(".json") and seed.reader == "lesson":
        import json

        import yaml

        return json.dumps(yaml.safe_load(seed.source.read_bytes()), indent=1).encode()
    return seed.source.read_bytes()


def session_zip(folder: Path, replace: dict[str, bytes] | None = None, level: int = 1) -> bytes:
    """The session `folder` zipped as OpenCap does (under its own name), with the files of `replace`
    (relative names) in place of theirs."""
    replace = replace or {}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=level) as z:
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                rel = p.relative_to(folder).as_posix()
                z.writestr(f"{folder.name}/{rel}", replace.get(rel, p.read_bytes()))
    return buf.getvalue()


@dataclass(frozen=True)
class Case:
    index: int
    seed: Seed
    mutations: tuple[str, ...]
    data: bytes


def make_case(all_seeds: list[Seed], index: int, base_seed: int = 0, cache: dict | None = None) -> Case:
    """Case `index` of the run `base_seed`: a seed drawn by weight, its bytes mutated."""
    rng = random.Random(f"{base_seed}:{index}")
    seed = rng.choices(all_seeds, weights=[s.weight for s in all_seeds])[0]
    cache = {} if cache is None else cache
    if seed not in cache:
        cache[seed] = seed_bytes(seed)
    data, names = mutate(cache[seed], rng)
    return Case(index, seed, names, data)


def write_case(case: Case, folder: Path) -> Path:
    """The case's files in `folder` (emptied first); the path its reader is given."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    s = case.seed
    if s.reader == "session":
        shutil.copytree(SESSION, folder / SESSION.name)
    if s.reader == "mesh":
        shutil.copy(MODEL_FOR_MESHES, folder / MODEL_FOR_MESHES.name)
    data = case.data
    if s.reader == "session_zip_member":
        data = session_zip(SESSION, {s.source.relative_to(SESSION).as_posix(): case.data})
    target = folder / s.name
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_bytes(data)
    if s.reader == "session":
        return folder / SESSION.name
    if s.reader == "mesh":
        return folder / MODEL_FOR_MESHES.name
    return target


# ------------------------------------------------------------------------------------------- readers

_MODELS: dict = {}


def bundled(name: str):
    from explorer.osim.loading import load_model

    if name not in _MODELS:
        _MODELS[name] = load_model(name)
    return _MODELS[name]


def model_for_gui(path: Path) -> str:
    """An .osim as the GUI loads one (explorer.uploads' model job): read, its meshes (a mesh that cannot
    be read is a note), one evaluation."""
    import explorer
    from explorer.osim.meshes import _load_unscaled, body_meshes

    _load_unscaled.cache_clear()  # a mesh of the same name in another case folder is another file
    model = explorer.read_osim(path)
    notes: list[str] = []
    for b in model.bodies:
        body_meshes(model, b, notes)
    res = evaluated(model, path.name)
    return f"{len(model.bodies)} bodies, {len(res.muscles)} muscles, {len(notes)} mesh notes"


def evaluated(model, name: str):
    """The model evaluated at the seated posture; a refusal of the 4-link model (explorer.dynamics names the
    model, not its file) named by the file, as the GUI's upload names it (explorer.uploads.run_reader)."""
    import explorer

    try:
        return explorer.evaluate(model, CHECK_POSTURE)
    except (InputError, ModelError) as e:
        if str(e).startswith(name):
            raise
        raise type(e)(f"{name}: {e}") from None


def model_json(path: Path) -> str:
    import explorer

    model = explorer.load_model(path)
    evaluated(model, path.name)
    return f"{len(model.muscles)} muscles"


def trial_file(path: Path, model: str) -> str:
    """A trial as the GUI's upload reads it (with the tab's model), then evaluated at every frame."""
    import explorer
    from explorer.trials.trial import read_trial

    m = bundled(model)
    t = read_trial(path, m)
    explorer.evaluate(m, t.postures)
    return f"{len(t.time)} frames"


def grf_file(path: Path) -> str:
    from explorer.trials.trial import TRIALS_DIR, read_trial, right_foot_stance

    if "walk" not in _MODELS:
        _MODELS["walk"] = read_trial(TRIALS_DIR / "subject01_walk1_ik.mot")
    stance = right_foot_stance(path, _MODELS["walk"].time)
    return f"{int(stance.sum())} stance frames"


def session(path: Path) -> str:
    """A session folder or .zip as an upload reads it (explorer.uploads' session job): read, evaluated once."""
    from explorer.trials.session import read_session

    s = read_session(path)
    evaluated(s.model, path.name)
    return f"{len(s.trials)} trials, {len(s.notes)} notes"


def lesson(path: Path) -> str:
    """A lesson as the GUI loads one: read, checked against the model, its captions filled."""
    from explorer.analyses.quantities import QUANTITIES
    from explorer.dynamics.evaluation import right_side_muscles
    from explorer.teaching import lesson_values, lessons

    model = bundled("gait2354")
    raw = path.read_bytes()
    les = lessons.loads(raw, path.name, json_only=path.suffix == ".json")
    lessons.check(les, right_side_muscles(model), QUANTITIES)
    lesson_values.captions(model, les)
    return f"{len(les.steps)} steps"


def force_file(path: Path) -> str:
    """A force file as `explorer contributions --forces` reads one: matched to subject01's muscles (the model the
    bundled CMC file was computed on) and sampled at its walk's frames."""
    import explorer
    from explorer.trials import force_file as ff
    from explorer.trials.trial import TRIALS_DIR, read_trial

    if "subject01" not in _MODELS:
        model = explorer.read_osim(ASSETS / "osim" / "subject01_simbody.osim")
        _MODELS["subject01"] = model, read_trial(TRIALS_DIR / "subject01_walk1_ik.mot", model)
    model, walk = _MODELS["subject01"]
    sampled = ff.forces_at(ff.match_forces(ff.read_force_file(path), model, explorer.right_side_muscles(model)),
                           walk.time, walk.name)
    return f"{int(sampled.covered.sum())} frames covered"


READERS = {"osim": model_for_gui, "mesh": model_for_gui, "model_json": model_json, "trial": trial_file,
           "grf": grf_file, "session": session, "session_zip": session, "session_zip_member": session,
           "lesson": lesson, "force_file": force_file}


def read_case(seed: Seed, path: Path) -> str:
    reader = READERS[seed.reader]
    return reader(path, seed.model) if seed.reader == "trial" else reader(path)


# ------------------------------------------------------------------------------------------ outcomes

@dataclass(frozen=True)
class Outcome:
    kind: str  # "read", "refused", "other"
    message: str  # one line
    detail: str = ""  # the traceback of an "other"


def names_of(seed: Seed) -> tuple[str, ...]:
    """Names a refusal may give the file by: its own, its folder's (a session), its model's (a mesh)."""
    parts = Path(seed.name).parts
    out = {parts[-1], parts[0]}
    if seed.reader.startswith("session_zip"):
        out.add(SESSION.name)  # the session folder inside the zip
    if seed.reader == "mesh":
        out.add(MODEL_FOR_MESHES.name)
    return tuple(out)


def judge(seed: Seed, call) -> Outcome:
    """Outcome of `call()`: read; refused in one line naming the file; or other, with the traceback."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            what = call()
        except (InputError, ModelError) as e:
            text = str(e)
            if "\n" in text or not any(n in text for n in names_of(seed)):
                return Outcome("other", f"unclear refusal: {text[:300]!r}", traceback.format_exc())
            return Outcome("refused", text)
        except Exception as e:  # noqa: BLE001 - what the fuzzer looks for
            return Outcome("other", f"{type(e).__name__}: {str(e)[:300]}", traceback.format_exc())
    if caught:
        w = caught[0]
        return Outcome("other", f"{len(caught)} warning(s), first {w.category.__name__}: {str(w.message)[:200]}",
                       f"{w.filename}:{w.lineno}")
    return Outcome("read", what)


def run(case: Case, folder: Path) -> Outcome:
    path = write_case(case, folder)
    return judge(case.seed, lambda: read_case(case.seed, path))
