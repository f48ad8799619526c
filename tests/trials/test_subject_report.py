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


@pytest.fixture(scope="module")
def session():
    """The bundled OpenCap session's report, and its STS1 computed on its own with the session's model."""
    from explorer.trials.muscle_contributions import muscle_contributions
    from explorer.trials.session import EXAMPLE_SESSION, read_session

    s = read_session(EXAMPLE_SESSION)
    mc = muscle_contributions(s.model, s.trials[s.trial_files.index("STS1.mot")])
    return s, mc, sr.session_report(EXAMPLE_SESSION)


def test_the_sessions_sit_to_stand_has_its_contributions(session):
    from explorer.analyses.groups import PARTITION
    from explorer.trials import contribution_report as cr

    s, mc, rep = session
    by_file = {t.file: t for t in rep.trials}
    c = by_file["STS1.mot"].contributions
    assert c is not None and by_file["STS1.mot"].contributions_note == ""
    assert c.mc.muscles == mc.muscles and c.mc.repetitions.count == mc.repetitions.count == 5
    summ = cr.summary(cr.rise_means(mc))
    assert c.summary == summ  # the API's numbers, the session's own model
    for phase in cr.SUMMARY_PHASES:
        for q in cr.QUANTITIES:
            for kind, names in (("muscles", mc.muscles), ("groups", PARTITION)):
                ranked = sorted(((n, v["mean"], v["sd"]) for n, v in summ[phase][q].items() if n in names),
                                key=lambda r: -r[1])
                assert c.top[(phase, q)][kind] == ranked[:sr.TOP_N]
    assert c.top[("momentum transfer", "support")]["groups"][0][0] == "vasti"
    k = mc.computed
    assert c.computed == int(k.sum()) == 434
    reserves = np.abs(mc.pivot.reserves[k])
    assert list(c.reserve_peaks) == ["ankle", "knee", "hip"]
    np.testing.assert_allclose(list(c.reserve_peaks.values()), reserves.max(axis=0))
    assert list(c.reserve_frames.values()) == list((reserves > 1.0).sum(axis=0))
    assert c.closure_max == pytest.approx(mc.pivot.contributions.closure_residual[k].max()) and c.closure_max < 1e-6
    assert c.cop_on_foot_pct == pytest.approx(100 * mc.pivot.floor.on_foot[k].mean())


def test_a_trial_that_is_not_a_sit_to_stand_has_none(session, report):
    _, _, rep = session
    squat = {t.file: t for t in rep.trials}["squats1.mot"]
    assert squat.contributions is None and squat.contributions_note == "not a sit-to-stand"
    sts, squat = report[2].trials  # the heavier generic: the sit-to-stand's computed with the subject's model
    assert squat.contributions is None and sts.contributions is not None and squat.contributions_note == "not a sit-to-stand"


def test_a_sit_to_stand_too_coarse_for_accelerations_says_so(report):
    sub, trials, _ = report
    t = trials[0][1]
    coarse = replace(t, time=t.time[::7], postures=t.postures[::7],
                     marked=None if t.marked is None else t.marked[::7])  # 14 frames a second: still 5 rises
    tr_rep = sr.trial_report(sub, None, coarse, "coarse.mot", explorer.Options())
    assert len(tr_rep.rises) == 5 and tr_rep.figure4 is not None
    assert tr_rep.contributions is None and "frames per second" in tr_rep.contributions_note
