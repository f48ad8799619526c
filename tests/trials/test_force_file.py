"""Forces from elsewhere (explorer.trials.force_file): the two force files OpenSim wrote (assets/forces:
CMC on subject01's walk, Static Optimization on arm26) read and matched, checked against the files'
own columns and numbers (and against OpenSim's own Storage where it is installed); hostile files
written here refused in one line naming the file."""

from __future__ import annotations

import numpy as np
import pytest

import explorer
from explorer.errors import InputError
from explorer.osim.loading import ASSETS
from explorer.trials import force_file as ffm
from explorer.trials import trial
from tests.support import opensim_or_skip

FORCES = ASSETS / "forces"
CMC_FILE = FORCES / "subject01_walk1_CMC_Actuation_force.sto"
ARM26_FILE = FORCES / "arm26_StaticOptimization_force.sto"
SUBJECT01 = ASSETS / "osim" / "subject01_simbody.osim"
WALK = ASSETS / "trials" / "subject01_walk1_ik.mot"


@pytest.fixture(scope="module")
def subject01():
    return explorer.load_model(SUBJECT01)


@pytest.fixture(scope="module")
def gait():
    return explorer.load_model("gait2354")


@pytest.fixture(scope="module")
def cmc():
    return ffm.read_force_file(CMC_FILE)


@pytest.fixture(scope="module")
def matched(cmc, subject01):
    return ffm.match_forces(cmc, subject01, explorer.right_side_muscles(subject01))


def raw_columns(path) -> tuple[list[str], np.ndarray]:
    """The file's own column row and numbers, read here without the explorer's reader."""
    lines = path.read_text().splitlines()
    end = next(i for i, ln in enumerate(lines) if ln.strip() == "endheader")
    return lines[end + 1].split("\t"), np.array([ln.split() for ln in lines[end + 2:] if ln.strip()], dtype=float)


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return path


def sto(columns, rows, title="Static Optimization") -> str:
    head = f"{title}\nversion=1\nnRows={len(rows)}\nnColumns={len(columns)}\ninDegrees=no\nendheader\n"
    return head + "\t".join(columns) + "\n" + "\n".join("\t".join(f"{v:.8f}" for v in r) for r in rows) + "\n"


def refusal(path, *expect, model=None, muscles=None):
    """The one-line InputError reading (and, with a model, matching) `path` gives, checked to name the file."""
    with pytest.raises(InputError) as e:
        ff = ffm.read_force_file(path)
        if model is not None:
            ffm.match_forces(ff, model, muscles or explorer.right_side_muscles(model))
    text = str(e.value)
    assert "\n" not in text and text.startswith(path.name), text
    for word in expect:
        assert word in text, text
    return text


def test_the_cmc_file_is_read_as_written(cmc):
    columns, numbers = raw_columns(CMC_FILE)
    assert cmc.kind == ffm.CMC and cmc.name == CMC_FILE.name
    assert columns[0] == "time" and cmc.columns == tuple(columns[1:])
    assert cmc.values.shape == (int(cmc.header["nRows"]), int(cmc.header["nColumns"]) - 1)
    np.testing.assert_array_equal(cmc.time, numbers[:, 0])
    np.testing.assert_array_equal(cmc.values, numbers[:, 1:])


def test_the_static_optimization_file_is_read_as_written():
    ff = ffm.read_force_file(ARM26_FILE)
    columns, numbers = raw_columns(ARM26_FILE)
    assert ff.kind == ffm.STATIC_OPTIMIZATION and ff.columns == tuple(columns[1:]) == (
        "TRIlong", "TRIlat", "TRImed", "BIClong", "BICshort", "BRA")
    np.testing.assert_array_equal(ff.values, numbers[:, 1:])


def test_cmc_columns_classified_against_subject01(cmc, matched, subject01):
    """Counts from the file's own column row: chain = the right-side muscles, unused = the left side's,
    FX..MZ residuals, the *_reserve actuators on their coordinates; nothing unknown, nothing missing."""
    columns = raw_columns(CMC_FILE)[0][1:]
    names = {m.name for m in subject01.muscles}
    right = [c for c in columns if c in names and c.endswith("_r")]
    left = [c for c in columns if c in names and c.endswith("_l")]
    reserves = [c for c in columns if c.endswith("_reserve")]
    assert len(right) + len(left) + 6 + len(reserves) == len(columns)
    assert (len(right), len(left), len(reserves)) == (27, 27, 17)
    assert list(matched.muscles) == explorer.right_side_muscles(subject01) and set(matched.muscles) == set(right)
    assert matched.missing == () and matched.unknown == ()
    assert matched.unused == tuple(left)
    assert matched.residuals == ("FX", "FY", "FZ", "MX", "MY", "MZ")
    assert matched.reserves == tuple(reserves)
    assert matched.reserve_coordinates == tuple(c.removesuffix("_reserve") for c in reserves)
    assert "knee_angle_r" in matched.reserve_coordinates and "pelvis_tx" not in matched.reserve_coordinates
    for j, m in enumerate(matched.muscles):
        np.testing.assert_array_equal(matched.forces[:, j], cmc.values[:, cmc.columns.index(m)])
    np.testing.assert_array_equal(matched.residual_values, cmc.values[:, [cmc.columns.index(c) for c in "FX FY FZ MX MY MZ".split()]])
    text = "\n".join(matched.notes)
    assert "27 muscle(s) of subject01 the chain does not use ignored" in text
    assert "17 reserve(s)" in text and "knee_angle_r_reserve" in text and "6 residual(s), not muscles: FX, FY" in text


def test_forces_equal_the_file_at_its_times_and_interpolate_between(matched):
    at = ffm.forces_at(matched, matched.time)
    assert at.covered.all()
    np.testing.assert_array_equal(at.forces, matched.forces)
    np.testing.assert_array_equal(at.reserves, matched.reserve_values)
    mid = 0.5 * (matched.time[:-1] + matched.time[1:])
    between = ffm.forces_at(matched, mid)
    np.testing.assert_allclose(between.forces, 0.5 * (matched.forces[:-1] + matched.forces[1:]), rtol=1e-12, atol=1e-9)
    quarter = matched.time[3] + 0.25 * (matched.time[4] - matched.time[3])
    one = ffm.forces_at(matched, [quarter]).forces[0]
    np.testing.assert_allclose(one, 0.75 * matched.forces[3] + 0.25 * matched.forces[4], rtol=1e-12)


def test_the_walking_trial_is_covered_where_the_cmc_file_ran(matched, subject01):
    """The IK trial (0.4-1.6 s at 60 Hz) and CMC's run (0.83-1.19 s): covered = within half a frame of it."""
    walk = trial.read_trial(WALK, subject01)
    at = ffm.forces_at(matched, walk.time, walk.name)
    half = 0.5 / 60
    expect = (walk.time >= 0.83 - half) & (walk.time <= 1.19 + half)
    np.testing.assert_array_equal(at.covered, expect)
    assert at.covered.sum() == 22 and at.forces.shape == (len(walk.time), 27)
    assert np.isnan(at.forces[~at.covered]).all() and np.isfinite(at.forces[at.covered]).all()
    assert "covers 22 of subject01_walk1_ik's 73 frames" in at.note


def test_the_arm26_file_is_refused_against_gait2354_in_one_line(gait):
    text = refusal(ARM26_FILE, "another model", gait.name, "TRIlong", "BRA", model=gait)
    assert len(text) < 300


def test_an_opensim4_file_of_paths_is_matched_with_missing_muscles_nan(tmp_path, gait):
    columns = ["time", "/forceset/soleus_r", "/forceset/tib_ant_r", "/forceset/soleus_l", "/forceset/knee_angle_r_reserve",
               "/forceset/reserve_jointset_hip_r_hip_flexion_r", "/forceset/reserve_pelvis_tilt", "/forceset/soleus_r/activation"]
    rows = [[0.01 * i, 100 + i, 20, 50, 1.5, -2.0, 3.0, 0.2] for i in range(11)]
    path = write(tmp_path, "moco_solution.sto", sto(columns, rows, title="MocoStudy"))
    ff = ffm.read_force_file(path)
    muscles = explorer.right_side_muscles(gait)
    m = ffm.match_forces(ff, gait, muscles)
    assert ff.kind == ffm.UNKNOWN
    assert m.unused == ("/forceset/soleus_l",) and m.unknown == ("/forceset/soleus_r/activation",)
    assert m.reserve_coordinates == ("knee_angle_r", "hip_flexion_r")
    assert m.residuals == ("/forceset/reserve_pelvis_tilt",)
    assert set(m.missing) == set(muscles) - {"soleus_r", "tib_ant_r"}
    soleus = muscles.index("soleus_r")
    np.testing.assert_array_equal(m.forces[:, soleus], [r[1] for r in rows])
    missing = [muscles.index(n) for n in m.missing]
    assert np.isnan(m.forces[:, missing]).all()  # unknown, never 0
    assert any(n.startswith(f"{path.name}: {len(m.missing)} chain muscle(s) missing") for n in m.notes)


def test_a_csv_space_separated_and_model_actuator_names(tmp_path, gait):
    csv = write(tmp_path, "forces.csv", "time,soleus_r,FX,pelvis_tx_residual,hip_flexion_r\n0,10,1,2,3\n0.1,20,1,2,3\n0.2,30,1,2,3\n")
    m = ffm.match_forces(ffm.read_force_file(csv), gait, explorer.right_side_muscles(gait))
    assert m.residuals == ("FX", "pelvis_tx_residual") and m.reserves == ("hip_flexion_r",)
    spaced = write(tmp_path, "spaced.mot", "name\nendheader\ntime soleus_r\n0 10\n0.1 20\n")
    np.testing.assert_array_equal(ffm.read_force_file(spaced).values[:, 0], [10, 20])
    lai = explorer.load_model("LaiUhlrich2022")
    lai_file = sto(["time", "soleus_r", "lumbar_ext", "shoulder_flex_r"], [[0, 1, 2, 3], [1, 1, 2, 3]])
    ff = ffm.read_force_file(write(tmp_path, "lai.sto", lai_file))  # LaiUhlrich2022's own CoordinateActuators
    lm = ffm.match_forces(ff, lai, explorer.right_side_muscles(lai))
    assert lm.reserves == ("lumbar_ext", "shoulder_flex_r") and lm.reserve_coordinates == ("lumbar_extension", "arm_flex_r")


def test_hostile_files_refused_in_one_line(tmp_path, gait):
    good = [[0.01 * i, 100.0, 1.0] for i in range(10)]
    cols = ["time", "soleus_r", "knee_angle_r_reserve"]
    gap = [r for r in good if not 0.03 < r[0] < 0.08]
    refusal(write(tmp_path, "gap.sto", sto(cols, gap)), "a gap in time", "0.03 s to 0.08 s", "5x the median step")
    dropped = [r for i, r in enumerate(good) if i != 4]  # one frame dropped (2x): interpolated over, not a gap
    assert len(ffm.read_force_file(write(tmp_path, "dropped.sto", sto(cols, dropped))).time) == 9
    refusal(write(tmp_path, "back.sto", sto(cols, good[:5] + good[3:])), "time does not increase")
    nan = sto(cols, good).replace("100.00000000", "nan", 1)
    refusal(write(tmp_path, "nan.sto", nan), "'soleus_r'", "nan")
    refusal(write(tmp_path, "huge.sto", sto(cols, [[r[0], 2e7, 1.0] for r in good])), "'soleus_r'", "2e+07")
    refusal(write(tmp_path, "notime.sto", sto(["t", "soleus_r"], [[0, 1]])), "no 'time' column")
    refusal(write(tmp_path, "model.sto", "<OpenSimDocument>\n</OpenSimDocument>\n"), "endheader")
    refusal(write(tmp_path, "only_time.sto", sto(["time"], [[0], [1]])), "no force columns")
    refusal(write(tmp_path, "left.sto", sto(["time", "soleus_l"], [[0, 1], [1, 1]])), "none of the chain's", "soleus_l", model=gait)
    refusal(write(tmp_path, "twice.sto", sto(["time", "soleus_r", "/forceset/soleus_r"], [[0, 1, 1], [1, 1, 1]])),
            "two columns hold muscle 'soleus_r'", model=gait)


def test_a_trial_outside_the_file_is_refused_naming_both_ranges(matched):
    with pytest.raises(InputError) as e:
        ffm.forces_at(matched, np.arange(2.0, 3.0, 0.01), "walk2")
    text = str(e.value)
    assert text.startswith(CMC_FILE.name) and "0.83-1.19 s" in text and "walk2's 2-2.99 s" in text and "\n" not in text
    edge = ffm.forces_at(matched, 1.164 + 0.01 * np.arange(6), "edge")  # 100 Hz: covered to 1.19 + 0.005 s
    np.testing.assert_array_equal(edge.covered, [True, True, True, True, False, False])
    np.testing.assert_array_equal(edge.forces[3], matched.forces[-1])  # 1.194 s: the file's last values held


@pytest.mark.opensim
@pytest.mark.parametrize("path", [CMC_FILE, ARM26_FILE], ids=lambda p: p.name)
def test_opensim_storage_reads_the_same_columns_and_numbers(path):
    osim = opensim_or_skip()
    storage = osim.Storage(str(path))
    labels = storage.getColumnLabels()
    ff = ffm.read_force_file(path)
    assert [labels.get(i) for i in range(labels.getSize())] == ["time", *ff.columns]
    assert storage.getSize() == len(ff.time)
    for r in range(storage.getSize()):
        row = storage.getStateVector(r)
        assert row.getTime() == pytest.approx(ff.time[r], abs=1e-12)
        data = row.getData()
        np.testing.assert_allclose([data.get(k) for k in range(data.getSize())], ff.values[r], rtol=1e-12, atol=1e-12)
