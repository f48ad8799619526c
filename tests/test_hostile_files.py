"""Files built to break a reader, each refused in one line naming the file, fast and in bounded memory.

Already refused and tested elsewhere (not repeated here): entity expansion in an .osim
(tests/osim/test_reader.py), a zip whose header says 65 MB, a lying header, zip-slip names, links and
duplicates (tests/trials/test_session.py), mesh names leading out of the model's folder, links out of it,
pipes (tests/osim/test_meshes.py), a tiny YAML alias in sessionMetadata.yaml (test_session.py).
"""

from __future__ import annotations

import os
import time
import zipfile
import zlib
from pathlib import Path

import numpy as np
import pytest

import explorer
from explorer.errors import InputError, ModelError
from explorer.osim import meshes
from explorer.osim.loading import bundled_osim
from explorer.teaching import lessons
from explorer.trials import recording, session, trial
from tests.support import fuzzing

GAIT = bundled_osim("gait2354").read_text()
MOT = (fuzzing.SESSION / "OpenSimData" / "Kinematics" / "STS1.mot").read_bytes()


def refused(error, call, name: str, match: str | None = None, seconds: float = 5.0) -> str:
    """The one-line refusal of `call()`, naming `name`, within `seconds`."""
    t0 = time.perf_counter()
    with pytest.raises(error, match=match) as e:
        call()
    text = str(e.value)
    assert "\n" not in text and name in text, text
    assert time.perf_counter() - t0 < seconds, f"{time.perf_counter() - t0:.1f} s"
    return text


def write(folder: Path, name: str, data: str | bytes) -> Path:
    p = folder / name
    p.write_bytes(data.encode() if isinstance(data, str) else data)
    return p


# ------------------------------------------------------------------------------------- XML entities

@pytest.mark.parametrize("entity", ['SYSTEM "file:///etc/passwd"', 'SYSTEM "http://127.0.0.1:9/x"', 'SYSTEM "/dev/zero"',
                                    'PUBLIC "-//x//y" "file:///etc/hostname"'])
def test_external_entities_in_an_osim_and_a_mesh_are_never_fetched(tmp_path, entity):
    doctype = f'<?xml version="1.0"?><!DOCTYPE d [<!ENTITY e {entity}>]>'
    osim = write(tmp_path, "evil.osim", GAIT.replace('<?xml version="1.0" encoding="UTF-8" ?>', doctype, 1)
                 .replace("<mass>11.776999999999999</mass>", "<mass>&e;</mass>", 1))
    assert "&e;" in osim.read_text()
    refused(ModelError, lambda: explorer.read_osim(osim), "evil.osim", "refused")
    vtp = write(tmp_path, "evil.vtp", doctype + "<VTKFile><PolyData><Piece>&e;</Piece></PolyData></VTKFile>")
    refused(ModelError, lambda: meshes.read_vtp(vtp), "evil.vtp", "not a readable VTK PolyData file")


# ---------------------------------------------------------------------------------------- zip bombs

def _deflated_zeros(n_mib: int) -> bytes:
    """A raw deflate stream of n_mib MiB of zeros, made from one MiB compressed once (a full flush makes
    each block stand alone, so the block repeats): 2 GiB in ~2 MB, built in milliseconds."""
    c = zlib.compressobj(9, zlib.DEFLATED, -15)
    block = c.compress(b"\0" * 2**20) + c.flush(zlib.Z_FULL_FLUSH)
    return block * n_mib + zlib.compressobj(9, zlib.DEFLATED, -15).flush()


def _bomb_zip(path: Path, member: str, declared: int) -> Path:
    """A zip of one deflated entry inflating to 2 GiB of zeros whose headers say `declared` bytes."""
    data = _deflated_zeros(2048)
    assert len(zlib.decompressobj(-15).decompress(data[:3 * 2**10], 2**22)) > 0  # a valid stream
    with zipfile.ZipFile(path, "w") as z:
        info = zipfile.ZipInfo(member)
        info.compress_type = zipfile.ZIP_STORED
        z.writestr(info, b"")
    raw = bytearray(path.read_bytes())
    name = member.encode()
    local = raw.index(b"PK\x03\x04")
    central = raw.index(b"PK\x01\x02")
    end = raw.index(b"PK\x05\x06")
    head = bytearray(raw[local:local + 30 + len(name)])
    head[8:10] = (8).to_bytes(2, "little")  # deflated
    head[18:22] = len(data).to_bytes(4, "little")
    head[22:26] = declared.to_bytes(4, "little")
    cd = bytearray(raw[central:end])
    cd[10:12] = (8).to_bytes(2, "little")
    cd[20:24] = len(data).to_bytes(4, "little")
    cd[24:28] = declared.to_bytes(4, "little")
    eocd = bytearray(raw[end:])
    eocd[16:20] = (len(head) + len(data)).to_bytes(4, "little")  # where the central directory starts
    path.write_bytes(bytes(head) + data + bytes(cd) + bytes(eocd))
    return path


@pytest.mark.parametrize("declared", [2**31, 1000], ids=["honest header", "lying header"])
def test_a_2_gb_zip_bomb_is_refused_without_inflating_it(tmp_path, declared):
    """2 GiB of zeros in a 2 MB session zip: refused by its header, or (a header saying 1000 bytes) by the
    bytes actually inflated, which stop at the cap; nothing is left in the temporary folder."""
    bomb = _bomb_zip(tmp_path / "bomb.zip", "S/OpenSimData/Kinematics/a.mot", declared)
    assert bomb.stat().st_size < 4 * 2**20
    with zipfile.ZipFile(bomb) as z:
        assert z.infolist()[0].file_size == declared
    before = set(Path(os.environ.get("TMPDIR", "/tmp")).glob("explorer_session_*"))
    text = refused(InputError, lambda: session.read_session(bomb), "bomb.zip", seconds=10)
    assert ("2048.0 MB, over the 64.0 MB limit" in text) if declared > 2**30 else ("inflates past" in text or "cannot be read" in text)
    assert set(Path(os.environ.get("TMPDIR", "/tmp")).glob("explorer_session_*")) <= before


@pytest.mark.parametrize("name", ["..\\..\\evil.mot", "S\\..\\..\\evil.mot", "S/OpenSimData/Kinematics/../../../../evil.mot",
                                  "\\\\server\\share\\evil.mot"])
def test_zip_slip_by_backslashes_is_refused(tmp_path, name):
    f = tmp_path / "slip.zip"
    with zipfile.ZipFile(f, "w") as z:
        z.writestr("S/OpenSimData/Kinematics/STS1.mot", MOT)
        z.writestr(zipfile.ZipInfo(name), b"x")
    refused(InputError, lambda: session.read_session(f), "slip.zip", "points outside the session folder")
    assert not (tmp_path.parent / "evil.mot").exists()


# ------------------------------------------------------------------------------------- YAML aliases

BILLION_LAUGHS = "a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8))


def test_a_yaml_alias_bomb_in_session_metadata_and_in_a_lesson(tmp_path):
    """9^9 strings if expanded: refused before anything is built, from the event stream."""
    root = tmp_path / "sess"
    (root / "OpenSimData" / "Model").mkdir(parents=True)
    write(root, session.METADATA, BILLION_LAUGHS)
    refused(InputError, lambda: session.read_session(root), session.METADATA, "YAML aliases are not accepted")
    bomb = write(tmp_path, "bomb.yaml", "title: t\n" + BILLION_LAUGHS.replace("a: &a", "summary: &a"))
    refused(lessons.LessonError, lambda: lessons.read_lesson(bomb), "bomb.yaml", "YAML aliases")
    refused(lessons.LessonError, lambda: lessons.loads(bomb.read_bytes(), "up.yaml"), "up.yaml", "YAML aliases")


# ---------------------------------------------------------------------------------- huge tables

def test_a_mot_of_ten_million_columns_is_refused_before_it_is_split(tmp_path):
    f = write(tmp_path, "wide.mot", b"endheader\ntime" + b"\tc" * 10**7 + b"\n0" + b"\t0" * 10**7 + b"\n")
    refused(InputError, lambda: recording.read_table(f), "wide.mot", "more than 100000 columns")
    refused(InputError, lambda: trial.read_trial(f), "wide.mot", "more than 100000 columns")


@pytest.mark.parametrize("claim", ["nRows=1000000000\nnColumns=1000000000\n", "datarows 1000000000\ndatacolumns 10000000\n"])
def test_a_header_claiming_a_billion_rows_is_read_for_the_rows_there_are(tmp_path, claim):
    text = MOT.decode()
    head, rest = text.split("endheader", 1)
    f = write(tmp_path, "claim.mot", claim + head + "endheader" + "\n".join(rest.splitlines()[:6]) + "\n")
    t = trial.read_trial(f, explorer.load_model("LaiUhlrich2022"))
    assert len(t.time) == 4


def test_a_sagittal_csv_row_of_three_million_values_never_reaches_pandas(tmp_path):
    """pandas takes minutes over a row far wider than its header; the CSV is refused before it."""
    head = b"time,theta1,theta2,theta3,pelvic_tilt\n"
    f = write(tmp_path, "wide.csv", head + b"0,1,2,3,4" + b",5" * 3 * 10**6 + b"\n")
    refused(InputError, lambda: trial.read_trial(f), "wide.csv", "line 2 has 3000005 values for 5 columns")
    f = write(tmp_path, "names.csv", head.rstrip() + b",x" * 3 * 10**6 + b"\n0,1,2,3,4\n")
    refused(InputError, lambda: trial.read_trial(f), "names.csv", "more than 100000 columns")


@pytest.mark.parametrize("column", ["theta2", "momentum_transfer"])
def test_a_400_digit_integer_in_a_sagittal_csv(tmp_path, column):
    """pandas keeps it a Python int, which no float holds (found by scripts/fuzz_readers.py)."""
    names = ["time", "theta1", "theta2", "theta3", "pelvic_tilt", "momentum_transfer"]
    row = ["1" + "0" * 400 if c == column else "0" for c in names]
    f = write(tmp_path, "big.csv", ",".join(names) + "\n" + ",".join(row) + "\n")
    refused(InputError, lambda: trial.read_trial(f), "big.csv", "non-numeric")


def test_a_billion_empty_lines_are_not_split(tmp_path):
    f = write(tmp_path, "tall.mot", b"endheader\ntime\tq\n" + b"\n" * (3 * 10**6))
    refused(InputError, lambda: recording.read_table(f), "tall.mot", "lines, more than the 2000000 read")


# ------------------------------------------------------------------------------------ /dev/zero

def test_a_mesh_at_dev_zero_is_never_read(tmp_path):
    """Named as /dev/zero, or a link in the model's own Geometry folder pointing there: refused, never opened."""
    (tmp_path / "Geometry").mkdir()
    os.symlink("/dev/zero", tmp_path / "Geometry" / "zero.vtp")
    for name in ("/dev/zero", "zero.vtp", "../../../../../dev/zero"):
        meshes._load_unscaled.cache_clear()
        p = write(tmp_path, "m.osim", GAIT.replace("<mesh_file>femur_r.vtp</mesh_file>", f"<mesh_file>{name}</mesh_file>"))
        model = explorer.read_osim(p)
        refused(meshes.MeshRefused, lambda: meshes.body_meshes(model, "femur_r"), "zero", "outside the model's folder|a link out")
    refused(meshes.MeshRefused, lambda: meshes.read_vtp(Path("/dev/zero")), "zero", "not a regular file", seconds=2)


@pytest.mark.parametrize("suffix, call, error", [
    (".osim", explorer.read_osim, ModelError),
    (".json", explorer.load_model, ModelError),
    (".mot", trial.read_trial, InputError),
    (".csv", trial.read_trial, InputError),
    (".yaml", lessons.read_lesson, lessons.LessonError),
], ids=["osim", "json model", "mot", "csv", "lesson"])
def test_a_user_file_that_is_dev_zero_is_refused_without_blocking(tmp_path, suffix, call, error):
    link = tmp_path / f"zero{suffix}"
    os.symlink("/dev/zero", link)
    refused(error, lambda: call(link), f"zero{suffix}", "not a regular file", seconds=2)


def test_session_metadata_nested_twenty_thousand_deep(tmp_path):
    root = tmp_path / "sess"
    root.mkdir()
    write(root, session.METADATA, "[" * 20000 + "]" * 20000)
    refused(InputError, lambda: session.read_session(root), session.METADATA, "nested more than 64 deep", seconds=2)


def test_session_metadata_linked_to_dev_zero_is_never_read(tmp_path):
    """Not a regular file: no metadata (the session is then refused for what it lacks), without blocking."""
    root = tmp_path / "sess"
    root.mkdir()
    os.symlink("/dev/zero", root / session.METADATA)
    refused(InputError, lambda: session.read_session(root), "sess", "no model", seconds=2)
    assert session._metadata(root / session.METADATA, "sess") == {}


# --------------------------------------------------------------------------- huge and deep models

def _document(bodies: str = "", joints: str = "", forces: str = "") -> str:
    return (f'<?xml version="1.0"?><OpenSimDocument Version="40000"><Model name="big"><BodySet><objects>{bodies}'
            f'</objects></BodySet><JointSet><objects>{joints}</objects></JointSet><ForceSet><objects>{forces}</objects>'
            f'</ForceSet></Model></OpenSimDocument>')


def test_a_model_of_a_hundred_thousand_muscles_is_refused_before_they_are_read(tmp_path):
    muscle = '<Thelen2003Muscle name="m"><max_isometric_force>1</max_isometric_force><GeometryPath/></Thelen2003Muscle>'
    f = write(tmp_path, "muscles.osim", _document('<Body name="b"><mass>1</mass></Body>', forces=muscle * 10**5))
    refused(ModelError, lambda: explorer.read_osim(f), "muscles.osim", "100000 forces .*, more than the 10000 read", seconds=15)


def test_a_muscle_of_thirty_thousand_points_and_a_spline_of_a_hundred_thousand_knots(tmp_path):
    """Each point costs every evaluation (10^4 take a second), a GCVSpline's fit is a dense solve over its
    knots: both refused before they are built."""
    import re

    point = re.search(r"<PathPoint name=[^>]*>.*?</PathPoint>", GAIT, re.S).group(0)
    f = write(tmp_path, "points.osim", GAIT.replace(point, point * 30_000, 1))  # 13 MB (10^5 would be over the size cap)
    refused(ModelError, lambda: explorer.read_osim(f), "points.osim", "path points, more than the 20000 read", seconds=15)
    spline = re.search(r"<SimmSpline[^>]*>\s*<x>[^<]*</x>\s*<y>[^<]*</y>", GAIT).group(0)
    x = " ".join(f"{-2.1 + 2.3 * k / 10**5:.7f}" for k in range(10**5))
    knots = f"<SimmSpline name=\"function\"><x>{x}</x><y>{' '.join(['0.001'] * 10**5)}</y>"
    f = write(tmp_path, "knots.osim", GAIT.replace(spline, knots, 1))
    refused(ModelError, lambda: explorer.read_osim(f), "knots.osim", "SimmSpline.*100000 points, more than the 1000 read")


def _chain(n: int) -> str:
    bodies = "".join(f'<Body name="b{i}"><mass>1</mass><inertia>1 1 1 0 0 0</inertia></Body>' for i in range(n))
    joints = "".join(f'<WeldJoint name="j{i}"><socket_parent_frame>{"ground" if i == 0 else f"b{i - 1}"}</socket_parent_frame>'
                     f'<socket_child_frame>b{i}</socket_child_frame></WeldJoint>' for i in reversed(range(n)))
    return _document(bodies, joints)


def test_a_ten_thousand_deep_body_chain_is_refused_and_a_long_one_read_in_linear_time(tmp_path):
    f = write(tmp_path, "deep.osim", _chain(10**4))
    refused(ModelError, lambda: explorer.read_osim(f), "deep.osim", "10000 bodies, more than the 2000 read")
    t0 = time.perf_counter()
    model = explorer.read_osim(write(tmp_path, "long.osim", _chain(2000)))  # joints in reverse: the worst order
    assert [j.child for j in model.joints[:3]] == ["b0", "b1", "b2"] and len(model.joints) == 2000
    assert time.perf_counter() - t0 < 5
    refused(ModelError, lambda: explorer.evaluate(model, fuzzing.CHECK_POSTURE), "big")  # no 4-link chain in it


@pytest.mark.serial  # its time limits are on ~2 s of parsing (blocks.yaml: 2.1 s of CPU, limit 5 s): beside the other worker
# and another user's work on a 2-core machine it took 11-14 s and failed; run alone, as the other time limits are
def test_elements_nested_a_hundred_thousand_deep(tmp_path):
    deep = "<a>" * 10**5 + "</a>" * 10**5
    f = write(tmp_path, "nested.osim", GAIT.replace("<max_isometric_force>", deep + "<max_isometric_force>", 1))
    refused(ModelError, lambda: explorer.read_osim(f), "nested.osim", "nested too deeply", seconds=15)
    for name in ("nested.json", "nested.yaml"):  # PyYAML's scanner would take minutes over them
        lesson = write(tmp_path, name, "[" * 10**5 + "]" * 10**5)
        refused(lessons.LessonError, lambda: lessons.read_lesson(lesson), name, "nested more than 64 deep", seconds=2)
    lesson = write(tmp_path, "blocks.yaml", "- " * 10**5 + "x\n")  # block sequences, one line
    refused(lessons.LessonError, lambda: lessons.read_lesson(lesson), "blocks.yaml", "nested too deeply", seconds=5)


# ------------------------------------------------------------------------------- masses, inertias

@pytest.mark.parametrize("old, new, message", [
    ("<mass>11.776999999999999</mass>", "<mass>nan</mass>", "Body 'pelvis': <mass> has a non-finite value: 'nan'"),
    ("<mass>11.776999999999999</mass>", "<mass>1e308</mass>", "Body 'pelvis' mass: 1e\\+308 kg, beyond the \\+-10000 kg"),
    ("<mass>11.776999999999999</mass>", "<mass>-1e308</mass>", "Body 'pelvis' mass: -1e\\+308 kg, beyond"),
    ("<mass_center>-0.070699999999999999 0 0</mass_center>", "<mass_center>-1e308 0 0</mass_center>",
     "Body 'pelvis' mass_center: -1e\\+308 m, beyond the \\+-100 m"),
    ("<inertia>0.1028 0.087099999999999997 0.0579 0 0 0</inertia>", "<inertia>1e308 0.087099999999999997 0.0579 0 0 0</inertia>",
     "Body 'pelvis' inertia: 1e\\+308 kg m\\^2, beyond"),
    ("<inertia>0.1028 0.087099999999999997 0.0579 0 0 0</inertia>", "<inertia>0.1028 nan 0.0579 0 0 0</inertia>",
     "Body 'pelvis': <inertia> has a non-finite value"),
    ("<inertia>0.1028 0.087099999999999997 0.0579 0 0 0</inertia>", "<inertia>0.1028 0.087099999999999997 0.0579 1e308 0 0</inertia>",
     "Body 'pelvis' inertia: 1e\\+308 kg m\\^2"),
])
def test_nan_and_1e308_masses_and_inertias_are_refused_on_read_naming_the_body(tmp_path, old, new, message):
    """A mass centre at -1e308 once ended in numpy's LinAlgError ('mass matrix is not positive definite')
    after overflow warnings, at the first evaluation."""
    assert GAIT.count(old) >= 1, old
    f = write(tmp_path, "m.osim", GAIT.replace(old, new, 1))
    refused(ModelError, lambda: explorer.read_osim(f), "m.osim", message)


def test_the_json_form_refuses_them_too(tmp_path):
    import json

    d = json.loads((fuzzing.ASSETS / "models" / "gait2354.json").read_text())
    d["bodies"][1]["mass_center"][0] = -1e308
    f = write(tmp_path, "m.json", json.dumps(d))
    refused(ModelError, lambda: explorer.load_model(f), "m.json", "mass_center: -1e\\+308 m")
    d["bodies"][1]["mass_center"][0] = 10**400
    f = write(tmp_path, "m.json", json.dumps(d))
    refused(ModelError, lambda: explorer.load_model(f), "m.json", "malformed model file \\(OverflowError")


@pytest.mark.parametrize("where, old, new, message", [
    ("joints", "hip_flexion_r", "hip_flexion_x", "unknown coordinate 'hip_flexion_x'"),
    ("joints", "pelvis", "pelvic", "child 'pelvic' is not a body"),
    ("muscles", "femur_r", "femur_x", "unknown body 'femur_x'"),
])
def test_the_json_form_checks_the_names_it_uses(tmp_path, where, old, new, message):
    """A name in the JSON form renamed (a KeyError deep in the dynamics before): refused naming the file."""
    import json

    d = json.loads((fuzzing.ASSETS / "models" / "gait2354.json").read_text())
    d[where] = json.loads(json.dumps(d[where]).replace(f'"{old}"', f'"{new}"', 1))
    f = write(tmp_path, "m.json", json.dumps(d))
    refused(ModelError, lambda: explorer.load_model(f), "m.json", message)


@pytest.mark.parametrize("change, message", [
    (lambda d: d["muscles"][10]["points"][3]["location"].append(0.04), r"point '[^']+' location: \[.*\] is not three numbers"),
    (lambda d: d["bodies"][1]["mass_center"].pop(), r"Body '[^']+' mass_center: \[.*\] is not three numbers"),
    (lambda d: d["joints"][2].update(child_offset=[[0.0, 0.0, 0.0]]), r"Joint '[^']+': \[\[0.0, 0.0, 0.0\]\] is not three"),
    (lambda d: d["joints"][2]["axes"][0].update(axis=[0.0, 0.0, 1.0, 0.0]), r"axis: \[0.0, 0.0, 1.0, 0.0\] is not three"),
    (lambda d: d.update(gravity=[0.0, -9.81]), r"gravity: \[0.0, -9.81\] is not three numbers"),
], ids=["point", "mass centre", "offset", "axis", "gravity"])
def test_the_json_form_refuses_a_vector_of_another_length(tmp_path, change, message):
    """A location of four numbers (found by the fuzz script: a ValueError deep in the muscle paths before), a
    mass centre of two, a nested offset: refused naming the file, the element and what is wrong."""
    import json

    d = json.loads((fuzzing.ASSETS / "models" / "gait2354.json").read_text())
    change(d)
    f = write(tmp_path, "m.json", json.dumps(d))
    refused(ModelError, lambda: explorer.load_model(f), "m.json", message)


@pytest.mark.parametrize("axis", [[0.0, 0.0, 2.0], [0.0, 0.0, 1e308], [0.0, 0.0, 3e-290]],
                         ids=["twice", "1e308", "tiny"])
def test_a_json_form_joint_axis_of_any_length_is_its_direction(tmp_path, axis):
    """The hip's flexion axis written at another length (a JSON form's axis was used as written: a rotation
    that was not one; at 1e308 its norm overflowed): read as the .osim reader reads an axis, its direction,
    with the same potentials as the bundled model and no warning."""
    import json
    import warnings

    d = json.loads((fuzzing.ASSETS / "models" / "gait2354.json").read_text())
    assert d["joints"][1]["name"] == "hip_r" and d["joints"][1]["axes"][0]["axis"] == [0.0, 0.0, 1.0]
    d["joints"][1]["axes"][0]["axis"] = axis
    f = write(tmp_path, "m.json", json.dumps(d))
    posture = [[0.0, -20.0, 80.0, -100.0, 5.0]]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = explorer.evaluate(explorer.load_model(f), posture)
    want = explorer.evaluate(explorer.load_model("gait2354"), posture)
    assert np.allclose(got.task_potentials, want.task_potentials, rtol=1e-12, atol=1e-15)
