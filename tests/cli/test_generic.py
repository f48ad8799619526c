"""`--generic` on evaluate, trial and grid: as a user runs them, on an .osim whose masses were changed."""

import json
import re

import numpy as np
import pandas as pd
import pytest

import explorer
from explorer.osim.loading import bundled_osim
from tests.support import ROOT, run_cli

K = 0.9  # every mass and inertia of the test subject, times this


def run(*args):
    return run_cli(*args, cwd=ROOT)  # main() in this process


@pytest.fixture(scope="module")
def lighter(tmp_path_factory):
    """gait2354's .osim with every <mass> and <inertia> times K: a lighter subject of the same family."""
    text = bundled_osim("gait2354").read_text()
    scale = lambda m: f"{m.group(1)}{' '.join(repr(float(v) * K) for v in m.group(2).split())}{m.group(3)}"  # noqa: E731
    text = re.sub(r"(<mass>)([^<]+)(</mass>)", scale, text)
    text = re.sub(r"(<inertia>)([^<]+)(</inertia>)", scale, text)
    path = tmp_path_factory.mktemp("subject") / "lighter.osim"
    path.write_text(text)
    return path


def test_evaluate_generic_json(lighter):
    r = run("evaluate", "--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15", "--json",
            "--model", str(lighter), "--generic")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["generic"]["family"] == "gait2354" and not out["generic"]["same"]
    assert out["generic"]["subject_mass_kg"] == pytest.approx(K * out["generic"]["mass_kg"])
    assert "note: " in r.stderr and "scaled from gait2354" in r.stderr
    row = out["rows"][0]
    res = explorer.evaluate(explorer.load_model("gait2354"), [[-20, 90, -110, -15]])
    for j, m in enumerate(res.muscles):
        g = row["generic"][m]
        assert g["support_generic"] == pytest.approx(res.support[0, j], rel=1e-12, abs=1e-18)
        assert row["support"][m] == pytest.approx(res.support[0, j] / K, rel=1e-9, abs=1e-18)
        assert g["support_difference"] == pytest.approx(row["support"][m] - g["support_generic"], abs=1e-15)
        if abs(res.support[0, j]) > 1e-9:
            assert g["support_share_pct"] == pytest.approx(np.sign(res.support[0, j]) * 100 * (1 / K - 1), rel=1e-6)
        else:
            assert g["support_share_pct"] is None  # the trunk muscles: zero in both


def test_evaluate_generic_table_and_an_unknown_family(lighter, tmp_path):
    r = run("evaluate", "--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15",
            "--model", str(lighter), "--generic")
    assert r.returncode == 0, r.stderr
    assert "beside the generic model 3DGaitModel2354" in r.stdout and f"{100 * (1 / K - 1):+.1f}%" in r.stdout
    odd = tmp_path / "odd.osim"
    odd.write_text(lighter.read_text().replace('"soleus_r"', '"soleus_x"'))
    r = run("evaluate", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0", "--model", str(odd),
            "--generic")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert "--generic: " in r.stderr and "no generic model of the explorer" in r.stderr and "soleus_x" in r.stderr


def test_trial_generic_table_and_figure4(lighter, tmp_path):
    out, fig = tmp_path / "t.csv", tmp_path / "f.csv"
    r = run("trial", str(ROOT / "assets" / "trials" / "opencap_sts_mocap.mot"), "--model", str(lighter), "--generic",
            "--out", str(out), "--figure4", str(fig))
    assert r.returncode == 0, r.stderr
    t = pd.read_csv(out)
    moving = t.support_generic.abs() > 1e-9
    np.testing.assert_allclose(t.support[moving], t.support_generic[moving] / K, rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(t.support_difference, t.support - t.support_generic, atol=1e-15)
    f = pd.read_csv(fig)
    assert set(f.recording) == {"subject", "generic (gait2354)"}
    a = f[f.recording == "subject"].set_index(["quantity", "curve", "percent"])["mean"]
    b = f[f.recording == "generic (gait2354)"].set_index(["quantity", "curve", "percent"])["mean"]
    np.testing.assert_allclose(a.values, b.loc[a.index].values / K, rtol=1e-9, atol=1e-15)


def test_grid_generic_columns(lighter, tmp_path):
    out = tmp_path / "g.csv"
    r = run("grid", "--out", str(out), "--model", str(lighter), "--generic", "--step", "20")
    assert r.returncode == 0, r.stderr
    g = pd.read_csv(out)
    assert {"support_generic", "support_difference", "support_share_pct", "progression_share_pct"} <= set(g.columns)
    moving = g.support_generic.abs() > 1e-9
    assert moving.sum() > 100
    np.testing.assert_allclose(g.support_share_pct[moving], np.sign(g.support_generic[moving]) * 100 * (1 / K - 1), rtol=1e-6)
    assert g.support_share_pct[~moving].isna().all()
