"""Recordings as labs write them (explorer.trials.recording), each checked against the same recording as
the bundled .mot: the bundled motion-capture sit-to-stand rewritten in radians, with OpenSim 4 state
paths, 3.x and 4.x headers, CSV, extra and renamed columns; written by OpenSim 4.6 itself where it is
installed. The rises and postures must come out the same; what was ignored is said in one note."""

from __future__ import annotations

import json

import numpy as np
import pytest

import explorer
from explorer.errors import InputError
from explorer.trials import recording, trial
from tests.support import ROOT, run_cli

TRIALS = trial.TRIALS_DIR
MOT = TRIALS / "opencap_sts_mocap.mot"
LAI_MOT = TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot"
TRANSLATIONS = ("pelvis_tx", "pelvis_ty")


@pytest.fixture(scope="module")
def gait():
    return explorer.load_model("gait2354")


@pytest.fixture(scope="module")
def source():
    return recording.read_table(MOT)


@pytest.fixture(scope="module")
def reference(gait):
    """The bundled .mot as read today: its postures and its rises (seat-off times, s)."""
    t = trial.read_trial(MOT, gait)
    return t, trial.repetitions(t, explorer.evaluate(gait, t.postures, paths=False)).times()


def write(path, columns, data, header=("Coordinates", "version=1", "inDegrees=no"), sep="\t"):
    lines = [] if header is None else list(header) + ["endheader"]
    lines.append(sep.join(columns))
    lines += [sep.join(repr(float(v)) for v in row) for row in data]
    path.write_text("\n".join(lines) + "\n")
    return path


def in_radians(table):
    d = table.data.copy()
    for j, c in enumerate(table.columns):
        if c != "time" and c not in TRANSLATIONS:
            d[:, j] = np.radians(d[:, j])
    return d


def _cli(*args):
    return run_cli(*args, cwd=ROOT)


def test_extra_columns_renamed_translations_and_radians_give_the_rises_with_one_note(tmp_path, source, reference):
    """The issue's done-when, through the command line: stdout is the contract's JSON with the same rises
    as the .mot; stderr one note naming the three columns gait2354 does not have."""
    names = [{"pelvis_tx": "pelvis.pos.x", "pelvis_ty": "pelvis.pos.y"}.get(c, c) for c in source.columns]
    data = np.hstack([in_radians(source), np.full((len(source.data), 1), 0.25)])
    f = write(tmp_path / "lab.sto", names + ["EMG_vastus_lateralis"], data)
    r = _cli("trial", f, "--phases", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) == {"file", "frames", "rate_hz", "sit_to_stand", "repetitions", "chair_contact_frames"}
    assert out["frames"] == 1328 and out["rate_hz"] == 100.0 and out["sit_to_stand"] is True
    events = ("onset", "seat_off", "momentum_transfer_end", "standing")
    got = np.array([[rep[e] for e in events] for rep in out["repetitions"]])
    np.testing.assert_array_equal(got, reference[1])
    notes = r.stderr.splitlines()
    assert len(notes) == 1 and notes[0].startswith("note: lab.sto: ignored 3 column(s)")
    assert all(c in notes[0] for c in ("pelvis.pos.x", "pelvis.pos.y", "EMG_vastus_lateralis"))


def _state_columns(model, columns):
    joint_of = {c: j.name for j in model.joints for c in j.coordinates}
    return [c if c == "time" else f"/jointset/{joint_of[c]}/{c}/value" for c in columns]


def test_opensim4_state_paths_in_radians_without_indegrees(tmp_path, gait, source, reference):
    """A StatesTrajectory .sto: `/jointset/J/C/value` columns, `/speed` and muscle states beside them, no
    inDegrees line (OpenSim writes states in radians). Same postures as the .mot."""
    cols = _state_columns(gait, source.columns)
    speeds = [c.replace("/value", "/speed") for c in cols[1:]]
    data = np.hstack([in_radians(source), np.zeros((len(source.data), len(speeds) + 1))])
    f = write(tmp_path / "states.sto", cols + speeds + ["/forceset/soleus_r/activation"], data,
              header=("DataType=double", "version=3", "OpenSimVersion=4.6"))
    t = trial.read_trial(f, gait)
    np.testing.assert_allclose(t.postures, reference[0].postures, atol=1e-9)
    assert len(t.notes) == 1 and "ignored 11 state column(s) that are not coordinate values" in t.notes[0]
    bare = write(tmp_path / "bare.sto", [c.lstrip("/") for c in cols], in_radians(source), header=("version=1",))
    np.testing.assert_allclose(trial.read_trial(bare, gait).postures, reference[0].postures, atol=1e-9)
    with_degrees = write(tmp_path / "deg.sto", cols, source.data, header=("inDegrees=yes",))
    np.testing.assert_allclose(trial.read_trial(with_degrees, gait).postures, reference[0].postures, atol=1e-9)
    assert trial.read_trial(with_degrees, gait).notes == ()


@pytest.mark.parametrize("header", [
    ("name opencap_sts", "datacolumns 11", "datarows 1328", "range 0 13.27"),  # SIMM / OpenSim 2-3 .mot
    ("Coordinates", "version=1", "nRows=1328", "nColumns=11", "inDegrees=yes", "", "Units are S.I. units "
     "(second, meters, Newtons, ...)", "Angles are in degrees.", ""),  # OpenSim 3.x IK
    ("Coordinates", "version=1", "nRows=1328", "nColumns=11", "inDegrees=yes", "", "Units are S.I. units "
     "(second, meters, Newtons, ...)", "If the header above contains a line with 'inDegrees', this indicates "
     "whether rotational values are in degrees (yes) or radians (no).", ""),  # OpenSim 4.x IK
])
def test_headers_of_opensim_3_and_4(tmp_path, gait, source, reference, header):
    f = write(tmp_path / "h.mot", source.columns, source.data, header=header)
    np.testing.assert_allclose(trial.read_trial(f, gait).postures, reference[0].postures, atol=1e-9)


def test_csv_with_a_header_row(tmp_path, gait, source, reference):
    """Plain (a header row, degrees), in radians by OpenSim's own key=value header (as CSVFileAdapter
    writes it), with a BOM and `#` comments; a CSV of sagittal angles is still read as one."""
    plain = write(tmp_path / "plain.csv", source.columns, source.data, header=None, sep=",")
    opensim = write(tmp_path / "os.csv", source.columns, in_radians(source), sep=",",
                    header=("opencap_sts_mocap", "inDegrees=no", "nColumns=11", "DataType=double"))
    commented = tmp_path / "c.csv"
    commented.write_text("\ufeff# from the lab's own export\n# inDegrees=no\n" + opensim.read_text().split("endheader\n")[1])
    for f in (plain, opensim, commented):
        t = trial.read_trial(f, gait)
        np.testing.assert_allclose(t.postures, reference[0].postures, atol=1e-9, err_msg=f.name)
    assert trial.read_trial(trial.SYNTHETIC_TRIAL).marked is not None  # sagittal angles with momentum transfer


def test_radians_without_indegrees_get_a_note_and_quoted_csv_names_are_read(tmp_path, gait, source, reference):
    """A file in radians with no inDegrees line reads as degrees (OpenSim's default) with a note saying how to
    say otherwise; a CSV whose header row quotes its names reads as without the quotes."""
    f = write(tmp_path / "rad.mot", source.columns, in_radians(source), header=("Coordinates",))
    t = trial.read_trial(f, gait)
    assert len(t.notes) == 1 and "rad.mot: no inDegrees line and every sagittal angle within +-3.19" in t.notes[0]
    assert "add inDegrees=no" in t.notes[0]
    degrees = write(tmp_path / "deg.mot", source.columns, source.data, header=("Coordinates",))
    assert trial.read_trial(degrees, gait).notes == ()
    quoted = write(tmp_path / "q.csv", [f'"{c}"' for c in source.columns], source.data, header=None, sep=",")
    np.testing.assert_allclose(trial.read_trial(quoted, gait).postures, reference[0].postures, atol=1e-9)


def test_a_missing_sagittal_coordinate_is_refused_in_one_line(tmp_path, gait, source):
    keep = [j for j, c in enumerate(source.columns) if c != "knee_angle_r"]
    f = write(tmp_path / "noknee.sto", [source.columns[j] for j in keep], source.data[:, keep], header=("inDegrees=yes",))
    with pytest.raises(InputError, match=r"noknee.sto: does not match model 3DGaitModel2354: missing coordinate "
                                         r"column\(s\) knee_angle_r$"):
        trial.read_trial(f, gait)
    r = _cli("trial", f, "--phases", "--json")
    assert r.returncode == 2 and r.stdout == "" and r.stderr.count("\n") == 1 and "knee_angle_r" in r.stderr


@pytest.mark.parametrize("header, message", [
    (("inDegrees=perhaps",), "inDegrees='perhaps' \\(yes or no\\)"),
])
def test_bad_units_header(tmp_path, gait, source, header, message):
    f = write(tmp_path / "u.mot", source.columns, source.data, header=header)
    with pytest.raises(InputError, match=message):
        trial.read_trial(f, gait)


def test_two_columns_for_one_coordinate_are_refused(tmp_path, gait, source):
    cols = source.columns + [_state_columns(gait, ["knee_angle_r"])[0]]
    f = write(tmp_path / "twice.sto", cols, np.hstack([source.data, source.data[:, [5]]]), header=("inDegrees=yes",))
    with pytest.raises(InputError, match="twice.sto: two columns hold coordinate 'knee_angle_r'"):
        trial.read_trial(f, gait)


def test_a_file_written_for_laiuhlrich2022_is_read_with_its_signs_when_it_proves_it(tmp_path, gait, reference):
    """LaiUhlrich2022's knee flexion is positive, gait2354's negative. Its knee_angle_r_beta column and its
    knee inside LaiUhlrich2022's range prove the convention: read with LaiUhlrich2022's signs, the same
    postures as the gait2354 file (the 50 Hz copy: every other frame), and a note saying so."""
    t = trial.read_trial(LAI_MOT, gait)
    np.testing.assert_allclose(t.postures, reference[0].postures[::2], atol=1e-4)
    said = [n for n in t.notes if "sign convention" in n]
    assert len(said) == 1 and all(w in said[0] for w in ("LaiUhlrich2022", "knee_angle_r_beta", "knee_angle_r reversed"))
    # Without the proving column: the same values stay one refusal.
    lai = recording.read_table(LAI_MOT)
    keep = [j for j, c in enumerate(lai.columns) if not c.startswith("knee_angle_") or not c.endswith("_beta")]
    f = write(tmp_path / "unproved.mot", [lai.columns[j] for j in keep], lai.data[:, keep], header=("inDegrees=yes",))
    with pytest.raises(InputError, match="knee_angle_r is 83 deg \\(median\\), outside its range .*another sign convention"):
        trial.read_trial(f, gait)
    # With it, but values that fit neither model: one refusal too (gait2354's own message).
    bad = lai.data.copy()
    bad[:, lai.columns.index("ankle_angle_r")] += 90
    f = write(tmp_path / "neither.mot", lai.columns, bad, header=("inDegrees=yes",))
    with pytest.raises(InputError, match="does not match model 3DGaitModel2354: ankle_angle_r is .* outside its range"):
        trial.read_trial(f, gait)


@pytest.fixture(scope="module")
def opensim_files(tmp_path_factory):
    """A StatesTrajectory .sto and a CSVFileAdapter .csv written by OpenSim 4.6 itself from the bundled .mot."""
    osim = pytest.importorskip("opensim")
    from explorer.osim.loading import bundled_osim

    out = tmp_path_factory.mktemp("opensim")
    model = osim.Model(str(bundled_osim("gait2354")))
    state = model.initSystem()
    table = osim.TimeSeriesTable(str(MOT))
    labels, times = list(table.getColumnLabels()), np.array(table.getIndependentColumn())
    coords = model.getCoordinateSet()
    traj = osim.StatesTrajectory()
    for i in range(0, len(times), 4):  # 25 Hz keeps the test quick; the rises are found at that rate too
        row = table.getRowAtIndex(i)
        state.setTime(float(times[i]))
        for j, name in enumerate(labels):
            c = coords.get(name)
            c.setValue(state, np.radians(row[j]) if c.getMotionType() == 1 else row[j], False)
        traj.append(osim.State(state))
    osim.STOFileAdapter.write(traj.exportToTable(model), str(out / "states.sto"))
    osim.CSVFileAdapter.write(table, str(out / "coordinates.csv"))
    return out / "states.sto", out / "coordinates.csv"


@pytest.mark.opensim
def test_files_written_by_opensim_itself(opensim_files, gait, reference):
    states, csv = opensim_files
    assert "inDegrees" not in states.read_text()[:500] and "/jointset/" in states.read_text()[:2000]
    t = trial.read_trial(states, gait)
    np.testing.assert_allclose(t.postures, reference[0].postures[::4], atol=1e-9)
    reps = trial.repetitions(t, explorer.evaluate(gait, t.postures, paths=False))
    assert reps.count == 5 and np.abs(reps.times()[:, 1] - reference[1][:, 1]).max() <= 0.04 + 1e-9  # one frame at 25 Hz
    np.testing.assert_allclose(trial.read_trial(csv, gait).postures, reference[0].postures, atol=1e-9)
