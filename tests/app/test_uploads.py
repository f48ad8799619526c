"""explorer/app/uploads.py: uploaded models are bounded in size and time, leave no file, and are cached by content."""

from __future__ import annotations

import multiprocessing
import tempfile
import time

import numpy as np
import pytest

import explorer
from explorer.app.uploads import UploadCache, read_model_upload, read_stance_upload, read_trial_upload, safe_name
from explorer.osim.loading import bundled_osim

FEMUR = b"<mesh_file>femur_r.vtp</mesh_file>"
TIBIA = b"<mesh_file>tibia_r.vtp</mesh_file>"


@pytest.fixture()
def tmpdir_watch(tmp_path, monkeypatch):
    """Temporary files go to a folder of this test's own, to be checked empty afterwards."""
    d = tmp_path / "tmp"
    d.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(d))
    yield d
    # (pymp-*: multiprocessing's one folder per server process for the forkserver's socket, not an upload's)
    left = [p.name for p in d.iterdir() if not p.name.startswith("pymp-")]
    assert left == [], f"an upload left a temporary file behind: {left}"
    assert not multiprocessing.active_children(), "an upload left a child process behind"


def osim_bytes() -> bytes:
    return bundled_osim("gait2354").read_bytes()


def test_valid_upload_reads_the_same_model(tmpdir_watch):
    data = osim_bytes()
    up = read_model_upload("folder/../My model.osim", data, cache=None)
    ref = explorer.read_osim(bundled_osim("gait2354"))
    assert up.name == "My model.osim"
    assert [m.name for m in up.model.muscles] == [m.name for m in ref.muscles]
    assert up.model.source == f"upload/{up.digest[:16]}/My model.osim"
    assert up.notes == ()
    assert set(up.meshes) == set(ref.bodies) and len(up.meshes["femur_r"]) == 1
    a = explorer.evaluate(up.model, [[0.0, 90.0, -90.0, 0.0]])
    b = explorer.evaluate(ref, [[0.0, 90.0, -90.0, 0.0]])
    assert (a.support == b.support).all()


def test_hostile_mesh_names_are_skipped_with_notes(tmpdir_watch):
    data = osim_bytes().replace(FEMUR, b"<mesh_file>/etc/passwd</mesh_file>")
    data = data.replace(TIBIA, b"<mesh_file>/dev/stdin</mesh_file>")
    assert b"/dev/stdin" in data and b"/etc/passwd" in data
    t = time.perf_counter()
    up = read_model_upload("evil.osim", data, cache=None)
    assert time.perf_counter() - t < 30  # never blocked on stdin (the limit would have refused it)
    assert up.meshes["femur_r"] == () and len(up.meshes["tibia_r"]) == 1  # tibia_r keeps its fibula
    assert any("/etc/passwd" in n and "outside" in n for n in up.notes), up.notes
    assert any("/dev/stdin" in n and "outside" in n for n in up.notes), up.notes


def test_size_limit_refuses_before_writing_anything(tmpdir_watch):
    with pytest.raises(explorer.InputError, match=r"big.osim: .*over the .* upload limit"):
        read_model_upload("big.osim", b" " * 2001, max_bytes=2000, cache=None)


def test_time_limit_kills_the_reader(tmpdir_watch):
    with pytest.raises(explorer.ModelError, match=r"slow.osim: reading took longer than"):
        read_model_upload("slow.osim", osim_bytes(), seconds=0.001, cache=None)


def test_garbage_is_refused_in_one_line_naming_the_file(tmpdir_watch):
    with pytest.raises(explorer.ModelError) as e:
        read_model_upload("junk.osim", b"\x00\xff garbage" * 5000, cache=None)
    msg = str(e.value)
    assert msg.startswith("junk.osim: ") and "\n" not in msg and "explorer_upload_" not in msg, msg


def test_valid_xml_that_is_not_a_model_is_refused(tmpdir_watch):
    with pytest.raises(explorer.ModelError, match="notmodel.osim"):
        read_model_upload("notmodel.osim", b"<OpenSimDocument><Model/></OpenSimDocument>", cache=None)


def test_only_osim_names(tmpdir_watch):
    with pytest.raises(explorer.InputError, match="passwd: not a .osim file"):
        read_model_upload("/etc/passwd", b"x", cache=None)
    assert safe_name("..\\..\\a b.osim") == "a b.osim"
    assert safe_name("x<script>.osim") == "x_script_.osim"


def test_identical_uploads_share_one_result(tmpdir_watch):
    cache = UploadCache(entries=4)
    data = osim_bytes()
    first = read_model_upload("a.osim", data, cache=cache)
    again = [read_model_upload(f"copy{k}.osim", data, cache=cache) for k in range(5)]
    assert all(u.model is first.model and u.meshes is first.meshes for u in again)  # read once, shared
    assert [u.name for u in again] == [f"copy{k}.osim" for k in range(5)]  # each under the name it was given
    assert read_model_upload("a.osim", data, cache=cache) is first
    assert len(cache) == 1


def test_cache_is_bounded_least_recently_used_first(tmpdir_watch):
    cache = UploadCache(entries=2)
    base = osim_bytes()
    variants = [base + f"<!-- {k} -->".encode() for k in range(3)]
    ups = [read_model_upload(f"v{k}.osim", d, cache=cache) for k, d in enumerate(variants)]
    assert len(cache) == 2
    assert cache.get(ups[0].digest) is None  # the oldest went first
    assert cache.get(ups[2].digest) is ups[2]
    assert len({u.digest for u in ups}) == 3


def test_trial_and_stance_uploads(tmpdir_watch):
    from explorer.trials import trial as trials

    csv = trials.SYNTHETIC_TRIAL
    t = read_trial_upload("../my trial.csv", csv.read_bytes())
    ref = trials.read_trial(csv)
    assert (t.postures == ref.postures).all() and (t.time == ref.time).all()
    ik = sorted(trials.TRIALS_DIR.glob("*_ik.mot"))
    grf = sorted(trials.TRIALS_DIR.glob("*_grf.mot"))
    if ik and grf:
        t = read_trial_upload(ik[0].name, ik[0].read_bytes())
        marked = read_stance_upload(grf[0].name, grf[0].read_bytes(), t.time)
        assert (marked == trials.right_foot_stance(grf[0], t.time)).all()
    with pytest.raises(explorer.InputError, match="bad.csv"):
        read_trial_upload("bad.csv", b"not,a\ntrial,at all\n")
    with pytest.raises(explorer.InputError, match="x.txt: not a .mot or .sto or .csv file"):
        read_trial_upload("x.txt", b"")


@pytest.mark.opensim
def test_uploaded_model_can_be_3d_checked_and_leaves_no_file(tmpdir_watch, gait2354):
    """The upload's file is gone once read; the 3D check writes the kept bytes out just for OpenSim to read."""
    from dataclasses import replace

    from explorer.analyses import check3d as opensim3d
    from tests.support import opensim_or_skip

    opensim_or_skip()
    data = osim_bytes()
    up = read_model_upload("mine.osim", data, cache=None)
    assert up.model.osim_bytes is data and opensim3d.opensim_model_path(up.model) is None
    posture = [-20, 90, -110, -15]
    c = opensim3d.check(up.model, posture)
    assert [p.name for p in tmpdir_watch.iterdir() if not p.name.startswith("pymp-")] == []  # removed once read
    ref = opensim3d.check(gait2354, posture)  # the bundled original, read from its own folder
    assert c.muscles == ref.muscles
    assert np.allclose(c.three.task, ref.three.task, rtol=1e-9, atol=1e-12)
    assert c.correlation > 0.95
    from explorer.trials import trial as trials

    ik = trials.TRIALS_DIR / "subject01_walk1_ik.mot"  # a trial read with the uploaded model's coordinates
    t = read_trial_upload(ik.name, ik.read_bytes(), up.model)
    assert np.allclose(t.postures, trials.read_trial(ik, gait2354).postures)
    with pytest.raises(explorer.InputError, match="mine: its .osim file is not available"):
        opensim3d.check(replace(up.model, name="mine", osim_bytes=None), posture)


def _session_zip(extra=()) -> bytes:
    """The example session zipped as OpenCap does (one top folder)."""
    import io
    import zipfile

    from explorer.trials.session import EXAMPLE_SESSION

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for p in sorted(EXAMPLE_SESSION.rglob("*")):
            if p.is_file():
                z.write(p, f"OpenCapData_x/{p.relative_to(EXAMPLE_SESSION).as_posix()}")
        for name, data in extra:
            z.writestr(name, data)
    return buf.getvalue()


def test_session_uploads(tmpdir_watch):
    """A session .zip is read in a child process like a model (nothing left behind), its model named by the
    upload; identical zips share one Session; a hostile zip or another kind of file is refused in one line."""
    from explorer.app.uploads import read_session_upload

    data = _session_zip()
    cache = UploadCache(2)
    s = read_session_upload("download.zip", data, cache=cache)
    assert s.name == "OpenCapData_x" and s.source == "download.zip" and s.trial_files == ("squats1.mot", "STS1.mot")
    digest = __import__("hashlib").sha256(data).hexdigest()
    assert s.model.source == f"upload/{digest[:16]}/LaiUhlrich2022_scaled.osim"
    from explorer.trials.session import EXAMPLE_SESSION

    own = (EXAMPLE_SESSION / "OpenSimData" / "Model" / "LaiUhlrich2022_scaled.osim").read_bytes()
    assert s.model.osim_bytes == own and [len(t.time) for t in s.trials] == [1346, 1328]
    assert read_session_upload("download.zip", data, cache=cache) is s
    again = read_session_upload("again.zip", data, cache=cache)
    assert again.source == "again.zip" and again.model is s.model and again.trials is s.trials
    with pytest.raises(explorer.InputError, match="^evil.zip: entry '../../x' points outside the session folder; refused$"):
        read_session_upload("evil.zip", _session_zip([("../../x", b"x")]), cache=None)
    with pytest.raises(explorer.InputError, match="s.osim: not a .zip file"):
        read_session_upload("s.osim", data, cache=None)
    with pytest.raises(explorer.InputError, match="over the 0 MB upload limit"):
        read_session_upload("big.zip", data, max_bytes=1000, cache=None)


def test_an_upload_is_read_under_a_temp_folder_too_long_for_a_socket(tmp_path):
    """multiprocessing binds the forkserver's socket in its temp folder: under a deep TMPDIR (here 170
    characters) the socket path would pass AF_UNIX's ~107 bytes and every upload fail; it is read."""
    import subprocess
    import sys

    deep = tmp_path / ("d" * 60) / ("e" * 60)
    deep.mkdir(parents=True)
    assert len(str(deep)) > 110
    code = ("import tempfile, sys; tempfile.tempdir = sys.argv[1]\n"
            "from explorer.osim.loading import bundled_osim\n"
            "from explorer.app.uploads import read_model_upload\n"
            "up = read_model_upload('deep.osim', bundled_osim('gait2354').read_bytes())\n"
            "print(len(up.model.muscles))\n")
    out = subprocess.run([sys.executable, "-c", code, str(deep)], capture_output=True, text=True, timeout=240)
    assert out.returncode == 0, out.stderr[-800:]
    assert int(out.stdout.split()[-1]) == len(explorer.read_osim(bundled_osim("gait2354")).muscles)


def test_the_readers_import_the_same_explorer_as_the_server(tmp_path):
    """A server run from a checkout (launch.py puts it on sys.path) reads uploads with that checkout's code,
    not with another `explorer` the default path would find (Python 3.11's forkserver ignores sys.path)."""
    import os
    import subprocess
    import sys

    from tests.support import ROOT

    code = (f"import sys; sys.path.insert(0, {str(ROOT)!r})\n"
            "from explorer.app import uploads\n"
            "import os\n"
            "with uploads._context().Pool(1) as pool:\n"
            "    print(pool.apply(eval, (\"__import__('explorer').__file__\",)))\n"
            "print(os.environ.get('PYTHONPATH'))\n")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=240, cwd=tmp_path, env=env)
    assert out.returncode == 0, out.stderr[-800:]
    child, own = out.stdout.split()[-2:]
    assert child == str(ROOT / "explorer" / "__init__.py")
    assert own == "None"  # the server's own environment is left as it was: its other children inherit nothing
