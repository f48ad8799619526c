"""The Table 1 grid, its long table, and the directions of the paper's findings that the model
reproduces (docs/replication.md has the full comparison, disagreements included)."""

import subprocess
import sys

import numpy as np
import pytest

import explorer
from explorer.dynamics import grid, posture
from tests.support import ROOT, run_cli, run_script


@pytest.fixture(scope="module")
def grid_result(gait2354):
    return explorer.evaluate(gait2354, explorer.momentum_transfer_grid(), paths=False)


def test_grid_has_the_papers_9025_postures():
    g = explorer.momentum_transfer_grid()
    assert g.shape == (9025, 4)
    full = grid.full_grid()
    assert len(full) == 9 * 6 * 19 * 9
    lumbar = posture.opensim_angles(posture.as_postures(full))[:, 3]
    assert np.sum(lumbar < -90) == len(full) - 9025  # the constraint is what removes the rest
    assert len(np.unique(g, axis=0)) == 9025
    for k, name in enumerate(("theta1", "theta2", "theta3", "pelvic_tilt")):
        assert set(g[:, k]) == set(grid.axis_values(name))


def test_equations_17_to_20():
    a = posture.opensim_angles(np.array([[0.0, 0.0, 90.0, -90.0, 0.0], [5.0, -20.0, 80.0, -100.0, -15.0]]))
    assert a[0].tolist() == [0.0, -90.0, 90.0, 0.0, 0.0]  # the paper's initial position, seated
    ankle, knee, hip, lumbar, tilt = a[1]
    assert (ankle, knee, hip, lumbar, tilt) == (20.0, -80.0, 5 - 20 + 80 + 15, 80.0 - 100.0, -15.0)
    assert np.allclose(posture.sagittal_angles(a), [[0, 0, 90, -90, 0], [5, -20, 80, -100, -15]])


def test_grid_result_is_consistent(grid_result, gait2354):
    res = grid_result
    assert res.valid.all() and res.support.shape == (9025, 27)
    assert np.isfinite(res.support).all() and np.isfinite(res.progression).all()
    # The hip reaches 130 deg on Table 1's grid: computed, and flagged against gait2354's 120.
    hip = res.opensim_angles[:, 2]
    assert hip.max() == 130 and np.array_equal(res.out_of_range[:, 2], hip > 120 + 1e-9)
    # The grouped computation for many postures gives the very numbers of the direct one.
    some = explorer.momentum_transfer_grid()[::97]
    direct = explorer.evaluate(gait2354, some)
    assert np.abs(direct.support - res.support[::97]).max() < 1e-15
    assert np.abs(direct.moment_arms - res.moment_arms[::97]).max() < 1e-15


def test_long_table(grid_result):
    table = grid.long_table(grid_result)
    assert len(table) == 9025 * 27
    for col in ("theta1", "pelvic_tilt", "opensim_hip", "com_x", "foot_position", "muscle", "support",
                "progression", "moment_arm_knee"):
        assert col in table.columns
    row = table[(table.posture == 5) & (table.muscle == "vas_int_r")].iloc[0]
    j = grid_result.muscles.index("vas_int_r")
    assert row.support == grid_result.support[5, j]


def _tilt_pairs(res, muscle):
    """Support before and after +5 deg of pelvic tilt with theta1..3 fixed (both in the grid)."""
    j = res.muscles.index(muscle)
    key = {tuple(p): i for i, p in enumerate(res.postures[:, 1:].tolist())}
    before, after = [], []
    for i, p in enumerate(res.postures[:, 1:].tolist()):
        k = key.get((p[0], p[1], p[2], p[3] + 5))
        if k is not None:
            before.append(res.support[i, j])
            after.append(res.support[k, j])
    return np.array(before), np.array(after)


@pytest.mark.parametrize("muscle, posterior_helps", [
    ("glut_max1_r", True), ("glut_max2_r", True), ("glut_max3_r", True), ("bifemlh_r", True), ("rect_fem_r", False),
])
def test_table2_pelvic_tilt_directions(grid_result, muscle, posterior_helps):
    before, after = _tilt_pairs(grid_result, muscle)
    assert len(before) > 7000
    rises = after > before
    # In nearly every pair (a few gluteus maximus 2 postures past 117 deg hip flexion, where its
    # moment arm turns flexor, and rectus femoris near zero support go the other way).
    assert rises.mean() > 0.98 if posterior_helps else rises.mean() < 0.02


def _within_tilt_foot_correlation(res, muscle):
    j = res.muscles.index(muscle)
    rs = []
    for t in np.unique(res.postures[:, 4]):
        sel = res.postures[:, 4] == t
        a = np.argsort(np.argsort(res.foot_position[sel]))
        b = np.argsort(np.argsort(res.support[sel, j]))
        rs.append(np.corrcoef(a, b)[0, 1])
    return float(np.mean(rs))


@pytest.mark.parametrize("muscle", ["glut_max1_r", "glut_max2_r", "glut_max3_r", "med_gas_r", "vas_int_r"])
def test_table2_posterior_foot_raises_support(grid_result, muscle):
    assert _within_tilt_foot_correlation(grid_result, muscle) < -0.3


def test_gluteus_maximus_outdoes_rectus_femoris(grid_result):
    res = grid_result
    gmax = res.support[:, [res.muscles.index(f"glut_max{i}_r") for i in (1, 2, 3)]].sum(1)
    assert np.mean(gmax > res.support[:, res.muscles.index("rect_fem_r")]) > 0.9


def test_replication_report_is_current(tmp_path):
    out = tmp_path / "replication.md"
    run_script("replication_report.py", "--out", out)
    assert out.read_text() == (ROOT / "docs" / "replication.md").read_text()


# ---------------------------------------------------------------------------------------------
# Any size: the grid in chunks and streamed to a file give the very rows of the whole grid.

def test_grid_chunks_are_the_grid_in_order():
    for step in (5.0, 7.5):
        whole = grid.momentum_transfer_grid(step)
        chunks = list(grid.grid_chunks(step, chunk=1234))
        assert max(len(c) for c in chunks) <= 1234
        assert np.array_equal(np.concatenate(chunks), whole)
    assert grid.box_size(1.0) == 41 * 26 * 91 * 41  # Table 1's box at 1 degree, before the constraint
    # The box's first 10 rows: theta1 -40, theta2 75, theta3 -150, tilt -30..-21; lumbar flexion
    # is 85 + (tilt + 30), so the constraint keeps tilt -30..-25.
    first = grid.box_postures(1.0, 0, 10)
    assert first.tolist() == [[-40, 75, -150, t] for t in range(-30, -24)]


@pytest.mark.parametrize("step", [0.0, -1.0, float("nan"), 1e-4])
def test_bad_grid_steps(step):
    with pytest.raises(explorer.InputError, match="grid step"):
        grid.box_size(step)


def _run(*args, cwd):
    return run_cli(*args, cwd=cwd)


def _run_process(*args, cwd):  # worker processes: a real process
    return subprocess.run([sys.executable, "-m", "explorer", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300, env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})


def test_grid_csv_streamed_in_chunks_equals_the_whole(tmp_path, grid_result):
    import pandas as pd

    r = _run("grid", "--out", "g.csv", "--chunk", "2500", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "9025 postures x 27 muscles = 243675 rows in" in r.stdout and "postures/s" in r.stdout
    assert r.stderr == ""  # no progress bar without a terminal
    streamed = pd.read_csv(tmp_path / "g.csv")
    assert len(streamed) == 9025 * 27 and streamed.posture.nunique() == 9025
    assert {"support", "progression", "muscle", "foot_position", "opensim_lumbar"} <= set(streamed.columns)
    whole = grid.long_table(grid_result)
    assert list(streamed.columns) == list(whole.columns)
    assert np.array_equal(streamed.posture, whole.posture) and (streamed.muscle == whole.muscle).all()
    for c in ("theta1", "pelvic_tilt", "support", "progression", "moment_arm_knee", "foot_position"):
        assert np.allclose(streamed[c], whole[c], rtol=1e-12, atol=1e-15), c


def test_grid_parquet_with_workers_equals_one_process(tmp_path, grid_result):
    pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow (the parquet extra) is not installed")
    r = _run_process("grid", "--out", "w.parquet", "--chunk", "3000", "--workers", "2", "--step", "5", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "2 workers" in r.stdout
    table = pq.read_table(tmp_path / "w.parquet").to_pandas()
    whole = grid.long_table(grid_result)
    assert len(table) == len(whole) == 9025 * 27
    assert np.array_equal(table.posture, whole.posture)
    assert (table.muscle.astype(str).to_numpy() == whole.muscle.to_numpy()).all()
    for c in ("theta3", "opensim_lumbar", "valid"):
        assert np.array_equal(table[c].to_numpy(), whole[c].to_numpy()), c
    for c in ("support", "length", "moment_arm_hip"):  # chunks group the geometry differently: 1e-15
        assert np.abs(table[c].to_numpy() - whole[c].to_numpy()).max() < 1e-15, c
