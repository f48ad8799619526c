"""Property-based tests of every reader a user's file reaches (Hypothesis, derandomized: the same examples
on every run): each generated or damaged file is read, or refused with InputError/ModelError in one line
naming the file; never another exception, a warning, or a hang (each example has a time limit).
scripts/fuzz_readers.py runs the same cases (tests/support/fuzzing.py) by the ten thousand."""

from __future__ import annotations

import contextlib
import json
import re
import shutil
import signal
import tempfile
import zipfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from explorer.osim import meshes
from tests.support import fuzzing

SETTINGS = dict(derandomize=True, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])
SEEDS = fuzzing.seeds()
BYTES = {}
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**30, 10**30),
                    st.sampled_from([1e308, -1e308, 10**400, 0, -0.0, 5e-324]))
TOKENS = st.one_of(NUMBERS.map(repr), st.sampled_from([t.decode() for t in fuzzing.EXTREMES]), st.text(max_size=4))


@contextlib.contextmanager
def time_limit(seconds: float):
    """TimeoutError in this (the main) thread past `seconds`: a hang fails the example instead of the run."""
    def stop(*_):
        raise TimeoutError(f"no answer within {seconds} s")
    old = signal.signal(signal.SIGALRM, stop)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


LIMIT_S = 30  # a hang, not a slow case: the fuzz script holds each case to 2 s on a quiet machine


@pytest.fixture(scope="module", autouse=True)
def _compiled():
    """The compiled loops loaded (or compiled, on a machine's first run) before any example's time limit."""
    import explorer.dynamics.warm  # noqa: F401


def judged(seed: fuzzing.Seed, data: bytes) -> fuzzing.Outcome:
    """The outcome of `data` standing for `seed`'s file, fed to its reader (in a fresh folder)."""
    with tempfile.TemporaryDirectory(prefix="fuzz_test_") as d, time_limit(LIMIT_S):
        return fuzzing.run(fuzzing.Case(0, seed, (), data), Path(d) / "case")


def read_or_refused(out: fuzzing.Outcome) -> None:
    assert out.kind in ("read", "refused"), f"{out.message}\n{out.detail}"


def seed_of(reader: str, name: str | None = None) -> fuzzing.Seed:
    return next(s for s in SEEDS if s.reader == reader and (name is None or s.name == name))


def original(seed: fuzzing.Seed) -> bytes:
    if seed not in BYTES:
        BYTES[seed] = fuzzing.seed_bytes(seed)
    return BYTES[seed]


# ------------------------------------------------------------------------- the bundled files, damaged

def test_the_undamaged_bundled_files_are_read():
    """Every seed reads as it is (so a refusal below is the damage's doing), except the force file kept for its
    refusal (arm26's, for another model), which is refused."""
    for seed in SEEDS:
        out = judged(seed, original(seed))
        want = "refused" if seed.name.startswith("arm26") else "read"
        assert out.kind == want, (seed, out.message, out.detail)


@settings(max_examples=120, **SETTINGS)
@given(seed=st.sampled_from(SEEDS), rng=st.randoms(use_true_random=False))
def test_damaged_bundled_files_are_read_or_refused_in_one_line(seed, rng):
    data, _ = fuzzing.mutate(original(seed), rng)
    read_or_refused(judged(seed, data))


@pytest.mark.parametrize("name", sorted(fuzzing.MUTATIONS))
def test_each_mutation_changes_a_file(name):
    import random

    data = original(seed_of("osim", "gait2354_simbody.osim"))
    changed = sum(fuzzing.MUTATIONS[name](data, random.Random(k)) != data for k in range(20))
    assert changed >= 15, f"{name} left the file unchanged {20 - changed} times in 20"


# ----------------------------------------------------------------------------------- model numbers

GAIT = original(seed_of("osim", "gait2354_simbody.osim"))
GAIT_NUMBERS = [m.span() for m in fuzzing.NUMBER.finditer(GAIT)]


@settings(max_examples=40, **SETTINGS)
@given(at=st.lists(st.integers(0, len(GAIT_NUMBERS) - 1), min_size=1, max_size=3), values=st.lists(NUMBERS, min_size=3, max_size=3))
def test_any_number_of_a_model_anywhere(at, values):
    """A model's numbers (masses, inertias, offsets, knots, muscle parameters...) replaced by any value:
    read and evaluated, or refused naming the file (and the element)."""
    data = GAIT
    for i, v in sorted(zip(at, values), reverse=True):
        a, b = GAIT_NUMBERS[i]
        data = data[:a] + repr(v).encode() + data[b:]
    read_or_refused(judged(seed_of("osim", "gait2354_simbody.osim"), data))


# ------------------------------------------------------------------------------------------ tables

HEADER_LINES = st.sampled_from(["inDegrees=yes", "inDegrees=no", "inDegrees=maybe", "nRows=1000000000", "nColumns=7",
                                "version=1", "datacolumns 10000000", "datarows 1", "name=x", "=", "Coordinates", ""])
COLUMNS = st.sampled_from(["time", "ankle_angle_r", "knee_angle_r", "hip_flexion_r", "lumbar_extension", "pelvis_tilt",
                           "/jointset/knee_r/knee_angle_r/value", "/jointset/knee_r/knee_angle_r/speed", "pelvis_tx", "x", "",
                           "theta1", "theta2", "theta3", "pelvic_tilt", "momentum_transfer"])
ALL_COORDINATES = ["time", "ankle_angle_r", "knee_angle_r", "hip_flexion_r", "lumbar_extension", "pelvis_tilt"]


@st.composite
def tables(draw):
    """An OpenSim-like table: header lines, endheader (mostly), column names, rows of any tokens."""
    sep = draw(st.sampled_from(["\t", " ", ","]))
    columns = draw(st.one_of(st.just(ALL_COORDINATES), st.lists(COLUMNS, min_size=1, max_size=8)))
    n_rows = draw(st.integers(0, 6))
    rows = []
    for k in range(n_rows):
        if draw(st.booleans()):  # a plausible row: increasing time and angles
            rows.append([repr(k * 0.01)] + [repr(draw(st.floats(-180, 180))) for _ in columns[1:]])
        else:
            rows.append(draw(st.lists(TOKENS, min_size=0, max_size=len(columns) + 2)))
    lines = draw(st.lists(HEADER_LINES, max_size=4))
    if draw(st.integers(0, 9)):
        lines.append("endheader")
    lines += [sep.join(columns)] + [sep.join(r) for r in rows]
    return "\n".join(lines) + draw(st.sampled_from(["\n", "", "\r\n"]))


@settings(max_examples=80, **SETTINGS)
@given(text=tables(), suffix=st.sampled_from([".mot", ".sto", ".csv"]), grf=st.booleans())
def test_any_table_as_a_trial_or_a_grf_file(text, suffix, grf):
    seed = fuzzing.Seed("grf", Path("x"), "forces.mot") if grf else fuzzing.Seed("trial", Path("x"), f"t{suffix}", "gait2354")
    read_or_refused(judged(seed, text.encode()))


# ----------------------------------------------------------------------------------------- lessons

LESSON = yaml.safe_load(original(seed_of("lesson")))
VALUES = st.recursive(st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=20),
                                st.sampled_from(["B", "A", "largest", "Support potential", "soleus_r", "{support:soleus_r@9}",
                                                 "{nope}", "{foot_position:x}"])),
                      lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                      max_leaves=12)


def _paths(d, prefix=()):
    """Every key path into a lesson's data."""
    yield prefix
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        yield from _paths(v, prefix + (k,))


LESSON_PATHS = list(_paths(LESSON))[1:]


@settings(max_examples=60, **SETTINGS)
@given(path=st.sampled_from(LESSON_PATHS), value=VALUES, as_json=st.booleans())
def test_any_value_anywhere_in_a_lesson(path, value, as_json):
    data = json.loads(json.dumps(LESSON))
    holder = data
    for k in path[:-1]:
        holder = holder[k]
    holder[path[-1]] = value
    try:
        text = json.dumps(data) if as_json else yaml.safe_dump(data)
    except (ValueError, OverflowError):  # a value JSON cannot write (nan is written; 10**400 is too)
        return
    read_or_refused(judged(fuzzing.Seed("lesson", Path("x"), "l.json" if as_json else "l.yaml"), text.encode()))


LESSON_NUMBERS = [p for p in LESSON_PATHS if p[-2:-1] in (("posture",), ("position",), ("look_at",), ("up",))]


@settings(max_examples=30, **SETTINGS)
@given(path=st.sampled_from(LESSON_NUMBERS), value=NUMBERS)
def test_any_number_in_a_lesson_posture_or_camera(path, value):
    data = json.loads(json.dumps(LESSON))
    holder = data
    for k in path[:-1]:
        holder = holder[k]
    holder[path[-1]] = value
    read_or_refused(judged(fuzzing.Seed("lesson", Path("x"), "l.yaml"), yaml.safe_dump(data).encode()))


# ---------------------------------------------------------------------------------- session metadata

META_KEYS = st.sampled_from(["mass_kg", "height_m", "openSimModel", "subjectID", "x"])


@pytest.fixture(scope="module")
def session_copy():
    with tempfile.TemporaryDirectory(prefix="fuzz_session_") as d:
        root = Path(d) / fuzzing.SESSION.name
        shutil.copytree(fuzzing.SESSION, root)
        yield root


@settings(max_examples=30, **SETTINGS)
@given(meta=st.one_of(st.dictionaries(META_KEYS, VALUES, max_size=4), VALUES))
def test_any_session_metadata(session_copy, meta):
    from explorer.trials.session import METADATA, read_folder

    (session_copy / METADATA).write_text(yaml.safe_dump(meta))
    with time_limit(LIMIT_S):
        out = fuzzing.judge(fuzzing.Seed("session", Path("x"), f"{session_copy.name}/{METADATA}"),
                            lambda: read_folder(session_copy).name)
    read_or_refused(out)


# ------------------------------------------------------------------------------------ zip entry names

NAME_PARTS = st.sampled_from(["S", "OpenSimData", "Model", "Kinematics", "..", ".", "", "C:", "\\", "a.mot", "m.osim",
                              "sessionMetadata.yaml", "Geometry", "x.vtp", "~", "\u202e"])


@pytest.mark.filterwarnings("ignore:Duplicate name")  # zipfile's, writing the test's own zip
@settings(max_examples=40, **SETTINGS)
@given(names=st.lists(st.lists(NAME_PARTS, min_size=1, max_size=5).map("/".join), min_size=1, max_size=5),
       absolute=st.booleans())
def test_any_zip_entry_names(names, absolute):
    """Whatever the names, nothing is written outside the temporary folder and nothing stays behind."""
    from explorer.trials import session

    with tempfile.TemporaryDirectory(prefix="fuzz_zip_") as d:
        d = Path(d)
        f = d / "up" / "names.zip"
        f.parent.mkdir()
        with zipfile.ZipFile(f, "w") as z:
            for k, name in enumerate(names):
                z.writestr(zipfile.ZipInfo(("/" if absolute and k == 0 else "") + name), b"x")
        before = set(Path(tempfile.gettempdir()).glob("explorer_session_*"))
        with time_limit(LIMIT_S):
            out = fuzzing.judge(fuzzing.Seed("session_zip", f, "names.zip"), lambda: session.read_session(f).name)
        assert out.kind == "refused", out  # none of these is a whole session
        assert set(Path(tempfile.gettempdir()).glob("explorer_session_*")) <= before
        assert sorted(p.name for p in d.rglob("*")) == ["names.zip", "up"]


# ----------------------------------------------------------------------------------------- meshes

@st.composite
def polydata(draw):
    points = draw(st.lists(TOKENS, max_size=12))
    conn = draw(st.lists(st.one_of(st.integers(-2, 6).map(str), TOKENS), max_size=9))
    offsets = draw(st.lists(st.one_of(st.integers(-1, 10).map(str), TOKENS), max_size=4))
    fmt = draw(st.sampled_from(["ascii", "ascii", "binary", ""]))
    return (f"<VTKFile type='PolyData'><PolyData><Piece><Points><DataArray format='{fmt}'>{' '.join(points)}</DataArray></Points>"
            f"<Polys><DataArray Name='connectivity'>{' '.join(conn)}</DataArray><DataArray Name='offsets'>{' '.join(offsets)}"
            "</DataArray></Polys></Piece></PolyData></VTKFile>")


@settings(max_examples=60, **SETTINGS)
@given(text=polydata())
def test_any_polydata(text):
    """A mesh is triangles over finite vertices, or refused naming the file."""
    import numpy as np

    with tempfile.TemporaryDirectory(prefix="fuzz_vtp_") as d:
        p = Path(d) / "bone.vtp"
        p.write_text(re.sub(r"[\x00-\x08\x0b\x0c\x0e-\x1f\ud800-\udfff]", "", text), errors="replace")
        out = fuzzing.judge(fuzzing.Seed("mesh", p, "bone.vtp"), lambda: meshes.read_vtp(p))
        read_or_refused(out)
        if out.kind == "read":
            m = meshes.read_vtp(p)
            assert np.isfinite(m.vertices).all() and (m.faces.size == 0 or 0 <= m.faces.min() <= m.faces.max() < len(m.vertices))


# ------------------------------------------------------------------------------ the fuzz script itself

def _fuzz_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("fuzz_readers", Path(__file__).parents[1] / "scripts" / "fuzz_readers.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_fuzz_script_reports_a_hang_and_an_exception_and_saves_both(monkeypatch, tmp_path, capsys):
    """A reader that never answers is killed past --timeout and counted a hang (the next case runs in a new
    worker); one that raises anything but a refusal is other; the files of both are saved."""
    import time

    def hang_or_fail(path):
        if b"steps" in path.read_bytes():  # a lesson still whole enough to name its steps: hang
            time.sleep(120)
        raise ZeroDivisionError("a reader's bug")

    monkeypatch.setitem(fuzzing.READERS, "lesson", hang_or_fail)
    code = _fuzz_script().main(["4", "--reader", "lesson", "--timeout", "0.5", "--save", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 1
    summary = re.search(r"4 cases in .*: read 0, refused 0, other (\d), hang (\d)", out)
    assert summary and int(summary[1]) + int(summary[2]) == 4 and int(summary[2]) >= 1, out
    saved = sorted(p.name for p in tmp_path.iterdir())
    assert len(saved) == 4 and all((tmp_path / s / "CASE.txt").exists() for s in saved)
    texts = [(tmp_path / s / "CASE.txt").read_text() for s in saved]
    assert any("ZeroDivisionError: a reader's bug" in t for t in texts) == (int(summary[1]) > 0)
    assert any("hang: no answer within 0.5 s" in t for t in texts)
