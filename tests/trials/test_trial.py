"""Whole trials: reading (and refusing) files, sit-to-stand repetitions and phases on the real
recordings, chair contact, Figure 4 with spread, video against motion capture, and the CLI."""

import json

import numpy as np
import pandas as pd
import pytest

import explorer
from explorer.errors import InputError
from explorer.trials import agreement, phases, trial
from explorer.trials import figure4 as f4
from explorer.trials.trial import TRIALS_DIR
from tests.support import ROOT, run_cli, run_script

WALK = TRIALS_DIR / "subject01_walk1_ik.mot"
GRF = TRIALS_DIR / "subject01_walk1_grf.mot"
STS = {name: TRIALS_DIR / f"{name}.mot" for name in ("opencap_sts_mocap", "opencap_sts_video_mono", "opencap_sts_video_wham")}
SQUAT = TRIALS_DIR / "opencap_squat_mocap.mot"
# Seat-off, found by the detector on the motion capture (s); pinned.
MOCAP_SEAT_OFF = (0.52, 3.09, 5.74, 8.40, 10.97)


def _cli(*args):
    return run_cli(*args, cwd=ROOT)


@pytest.fixture(scope="module")
def analysed(gait2354):
    """name -> (trial, result, repetitions) for the three sit-to-stand recordings and the squat."""
    out = {}
    for name, path in {**STS, "squat": SQUAT}.items():
        t = trial.read_trial(path)
        res = explorer.evaluate(gait2354, t.postures, paths=False)
        out[name] = (t, res, trial.repetitions(t, res))
    return out


# ---------------------------------------------------------------- reading

def test_walking_trial_inverts_equations_17_to_20_without_a_flat_foot(gait2354):
    t = trial.read_mot(WALK)
    assert len(t.time) == 73 and t.time[0] == pytest.approx(0.4) and t.rate_hz == pytest.approx(60, rel=1e-3)
    res = explorer.evaluate(gait2354, t.postures)
    raw = pd.read_csv(WALK, sep=r"\s+", skiprows=10)
    for col, k in (("ankle_angle_r", 0), ("knee_angle_r", 1), ("hip_flexion_r", 2), ("lumbar_extension", 3), ("pelvis_tilt", 4)):
        assert np.allclose(res.opensim_angles[:, k], raw[col].to_numpy())
    assert np.abs(t.postures[:, 0]).max() > 10  # the foot is not flat in swing: theta0 != 0 handled
    for i in (0, 20, 40, 72):  # frame by frame equals the batch, to round-off (different summation orders)
        one = explorer.evaluate(gait2354, t.postures[i])
        assert np.abs(one.support[0] - res.support[i]).max() < 1e-12


def test_walking_stance_from_ground_reaction_forces(gait2354):
    t = trial.load_trial(WALK, GRF)
    frames = np.flatnonzero(t.marked)
    assert t.marked_label == "stance" and 30 < len(frames) < 60 and np.all(np.diff(frames) == 1)
    res = explorer.evaluate(gait2354, t.postures)
    early, late = frames[: len(frames) // 3], frames[-len(frames) // 3:]
    sup = lambda m, f: res.support[f, res.muscles.index(m)].mean()  # noqa: E731
    assert sup("vas_int_r", early) > 0
    assert sup("soleus_r", late) > 0 and sup("soleus_r", late) > sup("soleus_r", early)


@pytest.mark.parametrize("content, message", [
    ("time,theta1\n0,1\n", "missing column(s) theta2, theta3, pelvic_tilt"),
    ("time,theta1,theta2,theta3,pelvic_tilt\n0,1,2,x,4\n", "non-numeric"),
    ("time,theta1,theta2,theta3,pelvic_tilt\n0,1,2,nan,4\n", "row 0 theta3 is nan"),
    ("time,theta1,theta2,theta3,pelvic_tilt\n", "no frames (only a header)"),
    ("# a comment\ntime,theta1,theta2,theta3,pelvic_tilt\n", "no frames (only a header)"),
    ("time,theta1,theta2,theta3,pelvic_tilt\n0,1,90,-90,0\n0.1,1,90,-90,0\n0.1,1,90,-90,0\n", "time does not increase at data row 3"),
])
def test_bad_trial_csv(tmp_path, content, message):
    f = tmp_path / "t.csv"
    f.write_text(content)
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace(")", r"\)")):
        trial.read_trial(f)


MOT_HEADER = "Coordinates\ninDegrees=yes\nendheader\ntime\tpelvis_tilt\thip_flexion_r\tknee_angle_r\tankle_angle_r\tlumbar_extension\n"


def test_bad_mot(tmp_path):
    f = tmp_path / "t.mot"
    f.write_text("Coordinates\ninDegrees=yes\nendheader\ntime\tpelvis_tilt\n0\t1\n")
    with pytest.raises(InputError, match="missing coordinate column"):
        trial.read_trial(f)
    f.write_text("no header here\n")
    with pytest.raises(InputError, match="no 'endheader'"):
        trial.read_trial(f)
    f.write_text(MOT_HEADER)
    with pytest.raises(InputError, match=r"t.mot: no frames \(only a header\)"):
        trial.read_trial(f)
    f.write_text(MOT_HEADER + "0.1\t0\t80\t-90\t10\t-20\n0.0\t0\t80\t-90\t10\t-20\n")
    with pytest.raises(InputError, match=r"time does not increase at data row 2 \(0.1 s, then 0 s\)"):
        trial.read_trial(f)


def test_a_mot_frame_beyond_720_deg_is_refused_naming_the_file(tmp_path):
    """A speeds file (OpenSim's *_Kinematics_u.sto) read as coordinates: plausible medians, one frame's
    knee far beyond any angle (opensim-models' Hamner CMC results)."""
    f = tmp_path / "speeds_u.sto"
    f.write_text(MOT_HEADER + "".join(f"{t / 10}\t0\t80\t-90\t10\t-20\n" for t in range(5)) + "0.5\t0\t80\t-900\t10\t-20\n")
    for model in (None, explorer.load_model("gait2354")):  # the paper's columns, or the model's own
        with pytest.raises(InputError, match=r"^speeds_u.sto: row 5 theta0 is -810 deg, beyond \+-720 deg$"):
            trial.read_trial(f, model)


def test_grf_whose_time_does_not_increase_is_refused_and_nothing_is_loaded(tmp_path):
    lines = GRF.read_text().splitlines()
    end = next(i for i, ln in enumerate(lines) if ln.strip() == "endheader") + 2
    rows = lines[end:]
    bad = tmp_path / "grf.mot"
    bad.write_text("\n".join(lines[:end] + rows[::-1]) + "\n")  # time runs backwards
    with pytest.raises(InputError, match="grf.mot: time does not increase at data row 2"):
        trial.right_foot_stance(bad, trial.read_trial(WALK).time)
    with pytest.raises(InputError, match="time does not increase"):
        trial.load_trial(WALK, bad)  # the trial is read, the GRF fails: no Trial comes back
    r = _cli("trial", WALK, "--out", tmp_path / "x.csv", "--grf", bad)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "time does not increase" in r.stderr
    assert not (tmp_path / "x.csv").exists()


def test_header_only_trial_on_the_command_line(tmp_path):
    f = tmp_path / "empty.csv"
    f.write_text("time,theta1,theta2,theta3,pelvic_tilt\n")
    r = _cli("trial", f, "--phases", "--json")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.strip() == "error: empty.csv: no frames (only a header)"


# ---------------------------------------------------------------- repetitions and phases

def test_five_rises_in_each_recording_with_agreeing_seat_offs(analysed):
    seat_offs = []
    for name in STS:
        _, _, reps = analysed[name]
        assert reps.sit_to_stand and reps.count == 5, name
        t = reps.times()
        assert np.all(np.diff(t, axis=1) > 0), name  # onset < seat-off < momentum-transfer end < standing
        assert np.all(t[1:, 0] > t[:-1, 3]), name  # one rise after another
        seat_offs.append(t[:, 1])
    seat_offs = np.array(seat_offs)
    assert np.ptp(seat_offs, axis=0).max() <= 0.2  # the criterion; measured 0.08 s
    assert seat_offs[0] == pytest.approx(MOCAP_SEAT_OFF, abs=0.011)
    t = analysed["opencap_sts_mocap"][2].times()
    assert t[:, 0] == pytest.approx([0.02, 2.66, 5.41, 8.09, 10.75], abs=0.011)
    assert t[:, 2] == pytest.approx([0.61, 3.23, 5.88, 8.52, 11.03], abs=0.011)
    assert t[:, 3] == pytest.approx([1.22, 3.97, 6.65, 9.33, 11.84], abs=0.011)


def test_seat_off_follows_the_pelvis_starting_to_rise(analysed):
    """pelvis_ty is not used by the detector: the pelvis starts to rise (> 0.1 m/s) shortly before the
    detected seat-off, and the pelvis is still low at seat-off (the chair flag errs towards 'loaded')."""
    t, _, reps = analysed["opencap_sts_mocap"]
    raw = pd.read_csv(STS["opencap_sts_mocap"], sep="\t", skiprows=6)
    y = phases.smooth(raw["pelvis_ty"].to_numpy(), 100.0)
    vy = np.gradient(y, t.time)
    for onset, seat_off, _, standing in reps.events:
        lift = onset + np.flatnonzero(vy[onset:standing] > 0.1)[0]
        assert 0 < t.time[seat_off] - t.time[lift] <= 0.15
        rise = y[standing] - y[onset]
        assert y[seat_off] - y[onset] < 0.15 * rise


def test_squat_is_not_a_sit_to_stand(analysed):
    _, _, reps = analysed["squat"]
    assert not reps.sit_to_stand and reps.count == 0 and not reps.chair_contact.any()
    assert set(reps.phase) == {phases.OUTSIDE}


@pytest.mark.parametrize("model_name", ["gait2354", "LaiUhlrich2022"])
def test_the_squats_are_not_sit_to_stands_whatever_the_model(model_name):
    """LaiUhlrich2022's COM comes within 11 % of the foot from the heel at the squat's bottom (gait2354's:
    24 %): still balanced on the feet, no seated rest (phases.SEATED_COM_FOOT_FRACTION); every real
    sit-to-stand still gives its five rises with that model."""
    model = explorer.load_model(model_name)
    for name in ("opencap_squat_mocap.mot",) + tuple(f"{n}.mot" for n in STS):
        t = trial.load_trial(trial.TRIALS_DIR / name, model=model, bundled_as_written=True)
        reps = trial.repetitions(t, explorer.evaluate(model, t.postures, paths=False))
        assert reps.count == (0 if "squat" in name else 5), (name, reps.count)


def test_walking_and_a_single_frame_are_not_sit_to_stands(gait2354, tmp_path):
    t = trial.read_trial(WALK)
    assert trial.repetitions(t, explorer.evaluate(gait2354, t.postures, paths=False)).count == 0
    f = tmp_path / "one.csv"
    f.write_text("time,theta1,theta2,theta3,pelvic_tilt\n0,0,90,-90,0\n")
    r = _cli("trial", f, "--phases", "--json")
    assert r.returncode == 0 and json.loads(r.stdout)["rate_hz"] is None and json.loads(r.stdout)["repetitions"] == []


def test_a_single_rise_is_one_repetition(gait2354, analysed):
    t, res, whole = analysed["opencap_sts_mocap"]
    cut = t.time <= 1.6  # the first rise and no sit-down: a sit-to-walk's start
    one = phases.find_repetitions(t.time[cut], t.postures[cut], phases.com_over_foot(res)[cut])
    assert one.count == 1 and np.array_equal(one.events[0], whole.events[0])
    s = trial.read_trial(trial.SYNTHETIC_TRIAL)
    reps = trial.repetitions(s, explorer.evaluate(gait2354, s.postures))
    assert reps.count == 1


def test_chair_contact_before_every_seat_off_and_none_while_rising(analysed):
    for name in STS:
        _, _, reps = analysed[name]
        for k, (onset, seat_off, mt_end, standing) in enumerate(reps.events, 1):
            assert reps.chair_contact[onset:seat_off].all()
            assert not reps.chair_contact[seat_off:standing + 1].any()
            assert (reps.repetition[onset:standing + 1] == k).all()
            assert set(reps.phase[onset:seat_off]) == {"flexion momentum"}
            assert set(reps.phase[seat_off:mt_end + 1]) == {"momentum transfer"}
            assert set(reps.phase[mt_end + 1:standing + 1]) == {"extension"}
        assert reps.chair_contact[:reps.events[0, 0]].all()  # seated from the start
        assert set(reps.phase[reps.repetition == 0]) <= {phases.SEATED, phases.OUTSIDE}


def test_normalise_is_linear_interpolation_in_time():
    time = np.linspace(0, 1, 11) ** 2 * 3  # uneven frames
    values = np.stack([2 * time + 1, -time], axis=1)
    out = phases.normalise(values, time, np.array([2, 5]), np.array([7, 10]), points=5)
    for k, (a, b) in enumerate(((2, 7), (5, 10))):
        t = np.linspace(time[a], time[b], 5)
        assert np.allclose(out[k, :, 0], 2 * t + 1) and np.allclose(out[k, :, 1], -t)


# ---------------------------------------------------------------- Figure 4

def test_figure4_mean_and_sd_over_repetitions(analysed, tmp_path):
    t, res, reps = analysed["opencap_sts_mocap"]
    fig = f4.figure4(res, reps)
    assert fig.curves.shape == (5, 2, 5, 101) and fig.labels[1] == "gluteus maximus (mean of 3)"
    # 0 % and 100 % are the onset and standing frames; the group is its members' mean.
    g = [res.muscles.index(m) for m in ("glut_max1_r", "glut_max2_r", "glut_max3_r")]
    assert np.allclose(fig.curves[:, 0, 1, 0], res.support[reps.events[:, 0]][:, g].mean(axis=1))
    assert np.allclose(fig.curves[:, 1, 0, -1], res.progression[reps.events[:, 3], res.muscles.index("rect_fem_r")])
    assert np.allclose(fig.mean, fig.curves.mean(axis=0)) and np.allclose(fig.sd, fig.curves.std(axis=0, ddof=1))
    assert fig.chair_contact[:, 0].all() and not fig.chair_contact[:, -1].any()
    mt = f4.figure4(res, reps, ["vasti", "soleus_r"], window="momentum transfer")
    assert np.allclose(mt.curves[:, 0, 1, 0], res.support[reps.events[:, 1], res.muscles.index("soleus_r")])
    assert not mt.chair_contact.any()
    for suffix in ("png", "svg", "csv"):
        assert f4.export(fig, tmp_path / f"f.{suffix}", "title").stat().st_size > 1000
    table = pd.read_csv(tmp_path / "f.csv")
    assert len(table) == 2 * 5 * 101 and set(table.n) == {5}
    row = table[(table.quantity == "support") & (table.curve == "soleus") & (table.percent == 50)]
    assert row["mean"].item() == pytest.approx(fig.mean[0, 4, 50]) and row["sd"].item() == pytest.approx(fig.sd[0, 4, 50])
    with pytest.raises(InputError, match="'nonsense': neither a muscle"):
        f4.figure4(res, reps, ["nonsense"])
    with pytest.raises(InputError, match="use a .png, .svg or .csv"):
        f4.export(fig, tmp_path / "f.gif")


def test_figure4_of_a_squat_is_empty(analysed):
    _, res, reps = analysed["squat"]
    fig = f4.figure4(res, reps)
    assert fig.curves.shape[0] == 0 and np.isnan(fig.mean).all()


# ---------------------------------------------------------------- video against motion capture

def test_a_recording_agrees_with_itself(gait2354):
    a = trial.read_trial(STS["opencap_sts_mocap"])
    c = agreement.compare_trials(gait2354, a, a)
    assert len(c.pairs) == 5 and np.all(c.seat_off_difference == 0)
    assert np.all(c.rms == 0) and np.all(c.angle_rms_difference == 0)
    live = np.isfinite(c.r[0])
    assert live.sum() == 24 and np.allclose(c.r[:, live], 1)


def test_a_pelvic_tilt_offset_is_named_as_the_cause(gait2354):
    """B = A with the pelvis tilted 3 deg more (the other OpenSim angles held): the linearised
    attribution names pelvic tilt and explains the difference."""
    import dataclasses

    from explorer.dynamics.posture import opensim_angles, sagittal_angles

    a = trial.read_trial(STS["opencap_sts_mocap"])
    q = opensim_angles(a.postures)
    q[:, 4] += 3.0
    b = dataclasses.replace(a, postures=sagittal_angles(q))
    c = agreement.compare_trials(gait2354, a, b)
    assert c.angle_mean_difference == pytest.approx([0, 0, 0, 0, 3.0], abs=1e-9)
    moved = c.rms[0] > 1e-6
    assert moved.sum() > 15
    assert np.all(np.argmax(c.attribution[0, moved], axis=1) == 4)
    assert np.all(c.linear_residual[0, moved] < 0.01 * c.rms[0, moved])


def test_compare_trials_cli(tmp_path):
    r = _cli("compare-trials", STS["opencap_sts_mocap"], STS["opencap_sts_video_mono"], "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["window"] == "momentum transfer" and len(d["pairs"]) == 5
    assert all(abs(p["seat_off_difference"]) < 0.2 for p in d["pairs"])
    soleus = next(m for m in d["muscles"] if m["muscle"] == "soleus_r")
    assert set(soleus["support"]) >= {"rms_difference", "correlation", "angle_contributions", "main_cause"}
    assert set(d["angles"]) == {"ankle", "knee", "hip", "lumbar", "pelvic_tilt"}
    r = _cli("compare-trials", STS["opencap_sts_mocap"], STS["opencap_sts_video_wham"], "--figure4", tmp_path / "o.csv")
    assert r.returncode == 0 and "matched repetitions (A-B): 1-1, 2-2, 3-3, 4-4, 5-5" in r.stdout
    overlay = pd.read_csv(tmp_path / "o.csv")
    assert set(overlay.recording) == {"A", "B"} and len(overlay) == 2 * 2 * 5 * 101
    r = _cli("compare-trials", STS["opencap_sts_mocap"], tmp_path / "missing.mot")
    assert r.returncode == 2 and "no such file" in r.stderr


def test_video_vs_mocap_report_is_current(tmp_path):
    out = tmp_path / "video_vs_mocap.md"
    run_script("video_vs_mocap_report.py", "--out", out)
    assert out.read_text() == (ROOT / "docs" / "video_vs_mocap.md").read_text()


# ---------------------------------------------------------------- CLI

def test_trial_phases_json_contract():
    r = _cli("trial", STS["opencap_sts_mocap"], "--phases", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["file"].endswith("opencap_sts_mocap.mot") and d["frames"] == 1328 and d["rate_hz"] == 100.0
    assert len(d["repetitions"]) == 5
    assert set(d["repetitions"][0]) == {"onset", "seat_off", "momentum_transfer_end", "standing"}
    assert [rep["seat_off"] for rep in d["repetitions"]] == pytest.approx(MOCAP_SEAT_OFF, abs=0.011)
    table = _cli("trial", STS["opencap_sts_mocap"], "--phases")
    assert table.returncode == 0 and "seat off" in table.stdout and len(table.stdout.splitlines()) == 8
    squat = _cli("trial", SQUAT, "--phases")
    assert squat.returncode == 0 and "not a sit-to-stand" in squat.stdout


def test_trial_csv_has_repetition_phase_and_chair_contact(tmp_path, analysed):
    out = tmp_path / "t.csv"
    r = _cli("trial", STS["opencap_sts_video_wham"], "--out", out, "--figure4", tmp_path / "f.svg")
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(out, keep_default_na=False)
    frames = table.groupby("frame").first()
    _, _, reps = analysed["opencap_sts_video_wham"]
    assert np.array_equal(frames.repetition.to_numpy(), reps.repetition)
    assert np.array_equal(frames.chair_contact.to_numpy(), reps.chair_contact)
    assert list(frames.phase) == list(reps.phase)
    assert (tmp_path / "f.svg").exists()


def test_synthetic_trial_and_cli(tmp_path, gait2354):
    t = trial.read_trial(trial.SYNTHETIC_TRIAL)
    assert t.marked is not None and t.marked.any() and t.marked_label == "momentum transfer"
    res = explorer.evaluate(gait2354, t.postures)
    assert res.valid.all()
    out = tmp_path / "trial.csv"
    r = _cli("trial", trial.SYNTHETIC_TRIAL, "--out", out)
    assert r.returncode == 0, r.stderr
    table = pd.read_csv(out)
    assert len(table) == len(t.time) * 27 and {"momentum_transfer", "repetition", "phase", "chair_contact"} <= set(table.columns)
    assert np.allclose(table.support.to_numpy().reshape(len(t.time), 27), res.support)


@pytest.mark.parametrize("args, message", [
    (["--phases", "--out", "x.txt"], "use a .csv file name"),
    (["--json"], "--json goes with --phases"),
    ([], "give --out FILE.csv, --phases and/or --figure4"),
    (["--figure4", "f.gif"], "use a .png, .svg or .csv file name for --figure4"),
    (["--figure4", "nodir/f.png"], "its folder 'nodir' does not exist"),
])
def test_trial_cli_bad_options(args, message):
    r = _cli("trial", STS["opencap_sts_mocap"], *args)
    assert r.returncode == 2 and message in r.stderr and r.stderr.count("\n") == 1


def test_default_trial_is_the_real_motion_capture():
    assert trial.DEFAULT_TRIAL.name == "opencap_sts_mocap.mot" and trial.DEFAULT_TRIAL.exists()
    assert trial.SYNTHETIC_TRIAL.exists()


def test_the_explorer_reads_a_bundled_trial_in_its_own_convention_whatever_the_model(tmp_path):
    """The default trial is written in gait2354's names and signs (knee flexion negative): read
    `bundled_as_written` for LaiUhlrich2022 (knee flexion positive) it gives the same postures, and
    so does the copy written for LaiUhlrich2022 at 50 Hz. Without it, or for the same file outside
    the bundle, the file is read with the model given and refused as another sign convention."""
    lai = explorer.load_model("LaiUhlrich2022")
    assert trial.written_for(trial.DEFAULT_TRIAL) == "gait2354"
    assert trial.written_for(TRIALS_DIR / "opencap_sts_mocap_LaiUhlrich2022.mot") == "LaiUhlrich2022"
    assert trial.written_for(trial.SYNTHETIC_TRIAL) is None  # sagittal angles: no model's convention
    ours = trial.load_trial(trial.DEFAULT_TRIAL)
    for_lai = trial.load_trial(trial.DEFAULT_TRIAL, model=lai, bundled_as_written=True)
    np.testing.assert_array_equal(for_lai.postures, ours.postures)
    at_50hz = trial.load_trial(TRIALS_DIR / "opencap_sts_mocap_LaiUhlrich2022.mot", bundled_as_written=True)
    same = np.searchsorted(ours.time, at_50hz.time)
    np.testing.assert_allclose(at_50hz.postures, ours.postures[same], atol=1e-4)
    copy = tmp_path / trial.DEFAULT_TRIAL.name
    copy.write_bytes(trial.DEFAULT_TRIAL.read_bytes())
    assert trial.written_for(copy) is None
    for path, flag in ((trial.DEFAULT_TRIAL, False), (copy, True)):
        with pytest.raises(InputError, match="knee_angle_r is -.* deg .*another sign convention"):
            trial.load_trial(path, model=lai, bundled_as_written=flag)


def test_figure4_finds_the_papers_muscles_under_another_models_names():
    """Figure 4's default curves name gait2354's muscles (rect_fem_r, bifemlh_r, soleus_r): for
    LaiUhlrich2022 they resolve to its own (recfem_r, bflh_r, soleus_r), and the curves are those
    muscles' potentials."""
    lai = explorer.load_model("LaiUhlrich2022")
    t = trial.load_trial(trial.DEFAULT_TRIAL, model=lai, bundled_as_written=True)
    res = explorer.evaluate(lai, t.postures)
    fig = f4.figure4(res, trial.repetitions(t, res))
    assert fig.members[0] == ["recfem_r"] and fig.members[2] == ["bflh_r"] and fig.members[4] == ["soleus_r"]
    assert fig.labels[0] == "recfem" and len(fig.members[1]) == 3  # gluteus maximus: glmax1..3
    assert fig.curves.shape[0] == 5  # five rises
    values = f4.curve_values(res, fig.members)
    np.testing.assert_array_equal(values[:, 0, 0], res.support[:, res.muscles.index("recfem_r")])
