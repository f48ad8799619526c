"""OpenCap sessions as they download (explorer.trials.session): the bundled example session as a folder
and as a zip, through `read_session` and `python -m explorer session`; zips built to be hostile."""

from __future__ import annotations

import json
import shutil
import stat
import zipfile

import numpy as np
import pytest

import explorer
from explorer.errors import InputError
from explorer.trials import session, trial
from tests.support import ROOT, run_cli

EXAMPLE = session.EXAMPLE_SESSION


def _cli(*args):
    return run_cli(*args, cwd=ROOT)


def zip_folder(folder, dest, top=None, extra=()):
    """`folder` zipped as OpenCap does (under one top folder, `top` or its own name), plus `extra`
    (name, bytes) entries."""
    top = folder.name if top is None else top
    with zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as z:
        for p in sorted(folder.rglob("*")):
            if p.is_file():
                z.write(p, f"{top}/{p.relative_to(folder).as_posix()}" if top else p.relative_to(folder).as_posix())
        for name, data in extra:
            z.writestr(name, data)
    return dest


@pytest.fixture(scope="module")
def layout():
    return EXAMPLE


@pytest.fixture(scope="module")
def example(layout):
    return session.read_session(layout)


def test_the_example_session(layout, example):
    s = example
    assert s.name == "OpenCapData_example" and s.model_file == "LaiUhlrich2022_scaled.osim" and s.height_m == 1.78
    assert s.metadata["mass_kg"] == 72.0 and s.metadata["openSimModel"] == "LaiUhlrich2022"
    assert abs(s.mass_kg - 72.0) < 1e-9 and s.notes == ()  # OpenSim's Model.scale to the metadata's 72 kg
    assert s.trial_files == ("squats1.mot", "STS1.mot") and [t.name for t in s.trials] == ["squats1", "STS1"]
    assert [len(t.time) for t in s.trials] == [1346, 1328]
    own = trial.read_trial(layout / "OpenSimData" / "Kinematics" / "STS1.mot", s.model)
    np.testing.assert_array_equal(s.trials[1].postures, own.postures)  # read with the session's own model


def test_the_example_session_on_the_command_line(tmp_path, layout):
    r = _cli("session", layout, "--json")
    assert r.returncode == 0, r.stderr
    assert r.stderr == ""
    out = json.loads(r.stdout)
    assert list(out) == ["session", "model", "mass_kg", "height_m", "trials"]
    assert out["session"] == "OpenCapData_example" and out["model"] == "LaiUhlrich2022_scaled.osim"
    assert abs(out["mass_kg"] - 72.0) < 1e-9 and out["height_m"] == 1.78
    assert [list(t) for t in out["trials"]] == [["file", "frames", "rate_hz", "sit_to_stand", "repetitions"]] * 2
    squat, sts = out["trials"]
    assert (squat["file"], squat["frames"], squat["rate_hz"], squat["sit_to_stand"], squat["repetitions"]) == \
        ("squats1.mot", 1346, 100.0, False, [])  # squats: no rise from a seated rest
    assert (sts["file"], sts["frames"], sts["rate_hz"], sts["sit_to_stand"]) == ("STS1.mot", 1328, 100.0, True)
    one = _cli("trial", layout / "OpenSimData" / "Kinematics" / "STS1.mot", "--model",
               layout / "OpenSimData" / "Model" / "LaiUhlrich2022_scaled.osim", "--phases", "--json")
    assert one.returncode == 0, one.stderr
    assert sts["repetitions"] == json.loads(one.stdout)["repetitions"] and len(sts["repetitions"]) == 5
    text = _cli("session", layout)
    assert text.returncode == 0 and "session OpenCapData_example: model LaiUhlrich2022_scaled.osim" in text.stdout
    assert "STS1.mot: 1328 frames at 100 Hz; 5 rises, seat-off at 0.52" in text.stdout
    zipped = _cli("session", zip_folder(layout, tmp_path / "download.zip"), "--json")
    assert zipped.returncode == 0 and json.loads(zipped.stdout) == out


def test_a_zip_reads_as_its_folder(tmp_path, layout, example):
    """OpenCap's zip (one top folder), or the files at the zip's top; Videos/ and MarkerData/ never read."""
    extra = [("OpenCapData_example/Videos/Cam0/InputMedia/STS1/STS1.mov", b"\0" * 4096),
             ("OpenCapData_example/MarkerData/STS1.trc", b"not read")]
    for top, name in (("OpenCapData_example", "OpenCapData_example"), ("", "flat")):
        z = session.read_session(zip_folder(layout, tmp_path / f"{name}.zip", top, extra if top else ()))
        assert z.name == name and z.trial_files == example.trial_files and z.height_m == example.height_m
        assert z.model.source == f"{name}.zip/OpenSimData/Model/LaiUhlrich2022_scaled.osim"
        assert z.model.osim_bytes == (layout / "OpenSimData" / "Model" / "LaiUhlrich2022_scaled.osim").read_bytes()
        for a, b in zip(z.trials, example.trials):
            np.testing.assert_array_equal(a.postures, b.postures)
    assert not list(tmp_path.glob("explorer_session_*"))


def _zip(tmp_path, entries, name="s.zip"):
    f = tmp_path / name
    with zipfile.ZipFile(f, "w", zipfile.ZIP_DEFLATED) as z:
        for entry, data in entries:
            if isinstance(entry, zipfile.ZipInfo):
                z.writestr(entry, data)
            else:
                z.writestr(entry, data)
    return f


def _link(name, target):
    info = zipfile.ZipInfo(name)
    info.external_attr = (stat.S_IFLNK | 0o777) << 16
    return info, target


MOT = (EXAMPLE / "OpenSimData" / "Kinematics" / "STS1.mot").read_bytes()


@pytest.mark.parametrize("entries, message", [
    ([("S/OpenSimData/Kinematics/STS1.mot", MOT), ("S/../../evil.txt", b"x")], "'S/../../evil.txt' points outside"),
    ([("/etc/evil", b"x"), ("S/OpenSimData/Kinematics/STS1.mot", MOT)], "'/etc/evil' points outside"),
    ([("C:/evil", b"x")], "'C:/evil' points outside"),
    ([_link("S/OpenSimData/Model/m.osim", b"/etc/passwd")], "'S/OpenSimData/Model/m.osim' is a link"),
    ([("S/OpenSimData/Kinematics/a.mot", MOT), ("S/OpenSimData/Kinematics/a.mot", MOT)], "appears twice"),
    ([("S/readme.txt", b"x")], "no OpenSimData folder"),
    ([("A/OpenSimData/Kinematics/a.mot", MOT), ("B/OpenSimData/Kinematics/a.mot", MOT)], "2 sessions in one .zip"),
])
def test_hostile_zips_are_refused_in_one_line(tmp_path, entries, message):
    with pytest.raises(InputError, match=message) as e:
        session.read_session(_zip(tmp_path, entries))
    assert "\n" not in str(e.value) and str(e.value).startswith("s.zip: ")
    assert not list(tmp_path.glob("explorer_session_*"))


def test_not_a_zip(tmp_path):
    f = tmp_path / "s.zip"
    f.write_bytes(b"PK\3\4 but no more")
    with pytest.raises(InputError, match="s.zip: not a readable .zip"):
        session.read_session(f)
    r = _cli("session", f)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_size_limits_at_the_boundary(tmp_path, monkeypatch):
    """A file exactly at its kind's cap is read, one byte more is refused, counted on the bytes inflated
    (a bomb: a few kB of zip inflating far past the cap), and so is the total; so is the number of entries."""
    at = _zip(tmp_path, [("S/OpenSimData/Kinematics/a.mot", b"x" * 1000)], "at.zip")
    over = _zip(tmp_path, [("S/OpenSimData/Kinematics/a.mot", b"x" * 1001)], "over.zip")
    monkeypatch.setitem(session.MAX_BYTES, ".mot", 1000)
    with pytest.raises(InputError, match="no model"):  # extracted: the session then lacks a model
        session.read_session(at)
    with pytest.raises(InputError, match="over.zip: 'S/OpenSimData/Kinematics/a.mot' is 1001 bytes, over the 1000 "
                                         "bytes limit for a .mot file"):
        session.read_session(over)
    monkeypatch.setitem(session.MAX_BYTES, ".mot", 64 * 2**20)
    bomb = _zip(tmp_path, [("S/OpenSimData/Kinematics/a.mot", b"\0" * (65 * 2**20))], "bomb.zip")
    assert bomb.stat().st_size < 200_000
    with pytest.raises(InputError, match="bomb.zip: .* is 65.0 MB, over the 64.0 MB limit for a .mot file"):
        session.read_session(bomb)
    monkeypatch.setattr(session, "MAX_TOTAL_BYTES", 1999)
    two = _zip(tmp_path, [(f"S/OpenSimData/Kinematics/{n}.mot", b"x" * 1000) for n in "ab"], "two.zip")
    with pytest.raises(InputError, match="two.zip: 'S/OpenSimData/Kinematics/b.mot' inflates past the 1999 bytes "
                                         "limit in all"):
        session.read_session(two)
    monkeypatch.setattr(session, "MAX_TOTAL_BYTES", 2000)
    with pytest.raises(InputError, match="no model"):
        session.read_session(two)
    monkeypatch.setattr(session, "MAX_ENTRIES", 1)
    with pytest.raises(InputError, match="two.zip: 2 entries, over the 1 limit"):
        session.read_session(two)


def test_a_lying_header_is_caught_by_the_bytes_inflated(tmp_path, monkeypatch):
    """An entry whose declared size is under the cap but whose data inflates past it."""
    f = _zip(tmp_path, [("S/OpenSimData/Kinematics/a.mot", b"y" * 5000)], "lies.zip")
    raw = bytearray(f.read_bytes())
    with zipfile.ZipFile(f) as z:
        info = z.infolist()[0]
    real = info.file_size.to_bytes(4, "little")
    for at in [i for i in range(len(raw) - 3) if raw[i:i + 4] == real]:  # local and central headers
        raw[at:at + 4] = (100).to_bytes(4, "little")
    f.write_bytes(bytes(raw))
    monkeypatch.setitem(session.MAX_BYTES, ".mot", 1000)
    with pytest.raises(InputError, match="lies.zip: 'S/OpenSimData/Kinematics/a.mot' (inflates past|cannot be read)"):
        session.read_session(f)


def _folder(tmp_path, models=("LaiUhlrich2022_scaled.osim",), trials=("STS1.mot",), metadata=None):
    root = tmp_path / "sess"
    (root / "OpenSimData" / "Model").mkdir(parents=True)
    (root / "OpenSimData" / "Kinematics").mkdir(parents=True)
    src = EXAMPLE / "OpenSimData"
    for m in models:
        shutil.copy(src / "Model" / "LaiUhlrich2022_scaled.osim", root / "OpenSimData" / "Model" / m)
    for t in trials:
        shutil.copy(src / "Kinematics" / "STS1.mot", root / "OpenSimData" / "Kinematics" / t)
    if metadata is not None:
        (root / session.METADATA).write_text(metadata)
    return root


def test_metadata_and_its_faults(tmp_path):
    s = session.read_session(_folder(tmp_path))
    assert s.height_m is None and s.metadata == {} and s.notes == ()  # no metadata: no height
    shutil.rmtree(tmp_path / "sess")
    s = session.read_session(_folder(tmp_path, metadata="mass_kg: 90\nheight_m: tall\n"))
    assert s.height_m is None and len(s.notes) == 2
    assert "height_m 'tall' is not a positive number" in s.notes[0]
    assert "mass_kg 90, but the model's bodies weigh 72.0 kg" in s.notes[1]
    for text, message in (("a: &x [1]\nb: *x\n", "YAML aliases are not accepted"), ("- 1\n- 2\n", "not a mapping"),
                          ("a: [\n", "not valid YAML")):
        shutil.rmtree(tmp_path / "sess")
        with pytest.raises(InputError, match=message):
            session.read_session(_folder(tmp_path, metadata=text))


def test_models_and_trials_of_a_session(tmp_path):
    """Two models: the one the metadata names; a trial that cannot be read: left out with a note."""
    root = _folder(tmp_path, models=("LaiUhlrich2022_scaled.osim", "other.osim"), trials=("STS1.mot", "b.mot"),
                   metadata="openSimModel: LaiUhlrich2022\n")
    (root / "OpenSimData" / "Kinematics" / "b.mot").write_text("not a motion\n")
    s = session.read_session(root)
    assert s.model_file == "LaiUhlrich2022_scaled.osim" and s.trial_files == ("STS1.mot",)
    assert s.notes == ("b.mot: left out (no 'endheader' line (not an OpenSim .mot/.sto file))",)
    (root / session.METADATA).unlink()
    with pytest.raises(InputError, match="sess: 2 models in OpenSimData/Model \\(LaiUhlrich2022_scaled.osim, other.osim\\)"):
        session.read_session(root)
    shutil.rmtree(root)
    with pytest.raises(InputError, match="sess: no trials \\(no OpenSimData/Kinematics/\\*.mot\\)"):
        session.read_session(_folder(tmp_path, trials=()))
    shutil.rmtree(root)
    with pytest.raises(InputError, match="sess: no model \\(no OpenSimData/Model/\\*.osim\\)"):
        session.read_session(_folder(tmp_path, models=()))
    with pytest.raises(InputError, match="no such session folder or .zip"):
        session.read_session(tmp_path / "nothing")


@pytest.mark.opensim
def test_an_older_opencap_session_reads_too(tmp_path):
    """Older sessions carry LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim: the generic (bundled)
    scaled here by OpenSim 4.6's own Model.scale (1.1 uniformly, to 70 kg), as OpenCap's pipeline writes it."""
    osim = pytest.importorskip("opensim")
    from explorer.osim.loading import ASSETS

    root = _folder(tmp_path, models=(), metadata="mass_kg: 70.0\nheight_m: 1.7\n"
                   "openSimModel: LaiArnoldModified2017_poly_withArms_weldHand\n")
    model = osim.Model(str(ASSETS / "osim" / "LaiArnoldModified2017_poly_withArms_weldHand.osim"))
    state = model.initSystem()
    scales = osim.ScaleSet()
    for i in range(model.getBodySet().getSize()):
        sc = osim.Scale()
        sc.setSegmentName(model.getBodySet().get(i).getName())
        sc.setScaleFactors(osim.Vec3(1.1))
        sc.setApply(True)
        scales.cloneAndAppend(sc)
    assert model.scale(state, scales, True, 70.0)
    model.printToXML(str(root / "OpenSimData" / "Model" / "LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim"))
    s = session.read_session(root)
    assert s.model_file == "LaiArnoldModified2017_poly_withArms_weldHand_scaled.osim" and s.notes == ()
    assert abs(s.mass_kg - 70.0) < 1e-6 and s.height_m == 1.7 and s.trial_files == ("STS1.mot",)
    reps = trial.repetitions(s.trials[0], explorer.evaluate(s.model, s.trials[0].postures, paths=False))
    assert reps.count == 5
