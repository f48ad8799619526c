"""`explorer contributions TRIAL`: as a user runs it, in a subprocess: the JSON keys the issue names, the CSV, the
chart files, a session's trial, forces from a file, and one-line refusals."""

import json

import numpy as np
import pandas as pd
import pytest

from explorer.osim.loading import ASSETS
from tests.support import run_cli

STS = ASSETS / "trials" / "opencap_sts_mocap.mot"
SESSION = ASSETS / "sessions" / "OpenCapData_example"
PER_FRAME = ("coordinates", "velocities", "accelerations", "torques", "forces", "activations", "reserves")


@pytest.fixture(scope="module")
def sts_json():
    r = run_cli("contributions", str(STS), "--json")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), r.stderr


def test_the_json_has_every_key_per_frame_with_null_where_not_computed(sts_json):
    out, _ = sts_json
    n = len(out["time"])
    assert n == 1328 and len(out["computed"]) == n and sum(out["computed"]) == 434
    for key in PER_FRAME:
        assert out[key], key
        for name, values in out[key].items():
            assert len(values) == n, (key, name)
    assert set(out["torques"]) == {"theta0", "theta1", "theta2", "theta3"}
    assert set(out["reserves"]) == {"theta1", "theta2", "theta3"}
    assert "soleus_r" in out["forces"] and "soleus_r" in out["activations"]
    for q in ("support", "progression"):
        c = out["contributions"][q]
        assert {"gravity", "velocity", "floor", "soleus_r"} <= set(c)
        assert all(len(v) == n for v in c.values())
        assert len(out["com_acceleration"][q]) == n
    assert len(out["closure_residual"]) == n
    off = out["computed"].index(False)
    on = out["computed"].index(True)
    assert out["torques"]["theta1"][off] is None and out["forces"]["soleus_r"][off] is None
    assert out["torques"]["theta1"][on] is not None and out["coordinates"]["theta1"][off] is not None
    assert max(v for v in out["closure_residual"] if v is not None) <= 1e-6
    assert len(out["repetitions"]) == 5
    rep = out["repetitions"][0]
    assert {"seat_off", "standing", "momentum transfer", "extension"} <= set(rep)
    s = out["summary"]["momentum transfer"]["support"]["vas_int_r"]
    assert s["n"] == 5 and s["mean"] == pytest.approx(np.mean([r["momentum transfer"]["support"]["vas_int_r"]
                                                               for r in out["repetitions"]]))
    assert "welded_foot" in out and "floor" not in out["welded_foot"]
    assert out["units"]["torques"] == "N m"
    use = out["reserve_use"]["theta2"]
    knee = [abs(v) for v in out["reserves"]["theta2"] if v is not None]
    assert use["peak_nm"] == pytest.approx(max(knee)) and use["frames_over_threshold"] == sum(v > 1.0 for v in knee)


def test_the_terminal_summary_names_the_top_muscles(sts_json):
    r = run_cli("contributions", str(STS))
    assert r.returncode == 0, r.stderr
    text = r.stdout
    assert "434 computed (5 rises)" in text and "closure residual: max" in text
    assert "momentum transfer, support: vas_int_r +" in text
    assert "extension, progression: soleus_r +" in text
    assert "note: 5 rises: seat-off to standing computed (434 frames)" in r.stderr


def test_csv_and_charts(tmp_path):
    out = tmp_path / "c.csv"
    figs = [tmp_path / f"c.{ext}" for ext in ("png", "svg", "pdf")]
    args = ["contributions", str(STS), "--out", str(out), "--muscles", "vasti", "soleus", "gravity"]
    for f in figs:
        args += ["--figure", str(f)]
    r = run_cli(*args)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert len(df) == 1328 * 27 and {"force", "activation", "support", "progression", "torque_theta0",
                                     "reserve_theta2_support", "closure_residual"} <= set(df.columns)
    assert figs[0].read_bytes()[:4] == b"\x89PNG" and b"<svg" in figs[1].read_bytes()[:500]
    assert figs[2].read_bytes()[:4] == b"%PDF"


def test_a_sessions_trial_with_its_own_model():
    r = run_cli("contributions", "STS1", "--session", str(SESSION), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["trial"] == "STS1" and "vasint_r" in out["forces"]  # LaiUhlrich2022's names
    assert max(v for v in out["closure_residual"] if v is not None) <= 1e-6


def test_forces_from_opensims_cmc():
    model = ASSETS / "osim" / "subject01_simbody.osim"
    r = run_cli("contributions", str(ASSETS / "trials" / "subject01_walk1_ik.mot"), "--model", str(model),
                "--forces", str(ASSETS / "forces" / "subject01_walk1_CMC_Actuation_force.sto"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["forces_source"] == "subject01_walk1_CMC_Actuation_force.sto"
    assert sum(out["computed"]) == 22
    assert "27 muscle(s) of subject01 the chain does not use ignored" in r.stderr
    assert "its own reserves and residuals are not" in r.stderr


@pytest.mark.parametrize("args, says", [
    (["--forces", str(ASSETS / "forces" / "arm26_StaticOptimization_force.sto")], "a force file for another model"),
    (["--out", "x.txt"], "use a .csv file name"),
    (["--figure", "x.gif"], "use a .png, .svg or .pdf file name"),
    (["--welded-foot"], "always computed beside"),
    (["--exponent", "0"], "greater than 0"),
    (["--muscles", "nosuch"], "neither a muscle"),
    (["--animation", "x.avi"], "use a .gif or .mp4 file name"),
    (["--animation", "/no/such/folder/x.gif"], "--animation /no/such/folder/x.gif: its folder"),
    (["--figure", "/no/such/folder/x.png"], "--figure /no/such/folder/x.png: its folder"),
    (["--animation", "x.gif", "--muscle", "vasti"], "--muscle 'vasti': not a right-side muscle"),
    (["--animation", "x.gif", "--colour", "support"], "invalid choice"),
])
def test_bad_input_is_one_line_and_status_2(args, says):
    r = run_cli("contributions", str(STS), *args)
    assert r.returncode == 2, r.stdout
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and says in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_a_walk_is_computed_on_its_right_foot_stance_with_the_grf():
    trials = ASSETS / "trials"
    r = run_cli("contributions", str(trials / "subject01_walk1_ik.mot"), "--grf", str(trials / "subject01_walk1_grf.mot"),
                "--model", str(ASSETS / "osim" / "subject01_simbody.osim"), "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert 0 < sum(out["computed"]) < len(out["time"])
    assert "right-foot stance from the force plates computed" in r.stderr


def test_a_session_trial_it_does_not_have():
    r = run_cli("contributions", "walk9", "--session", str(SESSION))
    assert r.returncode == 2 and "no trial 'walk9'" in r.stderr


def test_an_animation_coloured_by_what_each_muscle_did(tmp_path):
    """The synthetic rise as a GIF coloured by each muscle's force: the seated frame (not computed) has no muscle
    coloured, the rising ones have; the same frames as the explorer's Trial animation under that colouring."""
    from PIL import Image, ImageSequence

    from tests.support import saturated

    out = tmp_path / "rise.gif"
    r = run_cli("contributions", str(ASSETS / "trials" / "synthetic_sit_to_stand.csv"), "--animation", str(out),
                "--colour", "muscle force", "--muscle", "vas_int_r")
    assert r.returncode == 0, r.stderr
    assert f"{out}: 79 frames coloured by muscle force" in r.stdout
    frames = [f.copy() for f in ImageSequence.Iterator(Image.open(out))]
    assert len(frames) > 10
    seated = saturated(frames[0])
    assert seated < 200 and max(saturated(f) for f in frames) > seated + 150


def test_an_mp4_without_pyav_is_refused_before_computing(monkeypatch, capsys, tmp_path):
    import importlib.util

    from explorer.cli import commands

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "av" else real(name, *a))
    assert commands.main(["contributions", str(STS), "--animation", str(tmp_path / "x.mp4")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --animation") and "MP4 needs PyAV" in err and err.count("\n") == 1
