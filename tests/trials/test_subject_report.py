"""A subject report's content: every number is the API's (repetitions, Figure 4, levers, the generic model)."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.analyses import levers as lv
from explorer.trials import figure4 as f4
from explorer.trials import subject_report as sr
from explorer.trials import trial as tr

K = 1.1


@pytest.fixture(scope="module")
def report():
    g = explorer.load_model("gait2354")
    sub = replace(g, name="heavier", bodies={n: replace(b, mass=b.mass * K, inertia=b.inertia * K) for n, b in g.bodies.items()})
    trials = [(f.name, tr.load_trial(f, model=sub), ()) for f in (tr.DEFAULT_TRIAL, tr.TRIALS_DIR / "opencap_squat_mocap.mot")]
    return sub, trials, sr.build_report(sub, trials, "test session", "heavier.osim", 1.8, 80.0)


def test_the_subject(report):
    sub, _, rep = report
    assert rep.session == "test session" and rep.model_file == "heavier.osim" and rep.height_m == 1.8
    assert rep.mass_kg == pytest.approx(K * 75.1646) and rep.generic_mass_kg == pytest.approx(75.1646)
    assert rep.generic.family == "gait2354" and not rep.generic.same and rep.metadata_mass_kg == 80.0


def test_each_trial_is_the_api(report):
    sub, trials, rep = report
    sts, squat = rep.trials
    res = explorer.evaluate(sub, trials[0][1].postures)
    reps = tr.repetitions(trials[0][1], res)
    np.testing.assert_array_equal(sts.rises, reps.times())
    assert sts.sit_to_stand and len(sts.rises) == 5 and sts.frames == 1328
    np.testing.assert_array_equal(sts.seat_off, trials[0][1].postures[reps.events[:, 1]])
    fig = f4.figure4(res, reps, sr.REPORT_MUSCLES, "rise")
    np.testing.assert_array_equal(sts.figure4.mean, fig.mean)
    # the generic model at the subject's postures: masses and inertias / K, so every potential x K
    np.testing.assert_allclose(sts.figure4.mean, sts.figure4_generic.mean / K, rtol=1e-9, atol=1e-15)
    lev = lv.lever_effects(sub, sts.seat_off)
    np.testing.assert_array_equal(sts.levers.feet, lev.feet)
    np.testing.assert_array_equal(sts.levers.tilt, lev.tilt)
    assert not squat.sit_to_stand and squat.figure4 is None and squat.levers is None and len(squat.rises) == 0


def test_lever_rows_are_means_over_the_rises(report):
    _, _, rep = report
    sts = rep.trials[0]
    rows = sr.lever_rows(sts)
    assert [r["muscle"] for r in rows] == list(lv.LEVER_LABELS)
    d, _ = sts.levers.change("feet")
    for c, r in enumerate(rows):
        assert r["support"] == pytest.approx(sts.levers.base[:, c].mean())
        assert r["feet_change"] == pytest.approx(d[:, c].mean())
        assert r["feet_pct"] == pytest.approx(100 * d[:, c].mean() / abs(sts.levers.base[:, c].mean()))
        assert r["generic_support"] == pytest.approx(r["support"] * K, rel=1e-9)
    assert sr.lever_rows(rep.trials[1]) == []
