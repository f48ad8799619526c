"""What each muscle did along the bundled recordings: the closure, the torque match, the frames computed, the floor,
forces from an OpenSim force file, and the one-line refusals."""

from dataclasses import replace

import numpy as np
import pytest

import explorer
from explorer.analyses.groups import GROUPS
from explorer.dynamics import inverse_dynamics as inv
from explorer.dynamics.evaluation import Options
from explorer.errors import InputError
from explorer.osim.loading import ASSETS
from explorer.trials import contribution_report as cr
from explorer.trials import trial as tr
from explorer.trials.muscle_contributions import muscle_contributions
from explorer.trials.phases import PHASES

TRIALS = ASSETS / "trials"
FORCES = ASSETS / "forces"


@pytest.fixture(scope="module")
def sts(gait2354):
    return muscle_contributions(gait2354, tr.load_trial(tr.DEFAULT_TRIAL, model=gait2354))


@pytest.fixture(scope="module")
def sts_lai():
    """OpenCap's model (Millard muscles, a walker knee), its own recording of the same rises at 50 Hz."""
    model = explorer.load_model("LaiUhlrich2022")
    return muscle_contributions(model, TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot")


@pytest.mark.parametrize("which", ["sts", "sts_lai"])
def test_the_contributions_close_on_the_recordings_own_com_acceleration(which, request):
    mc = request.getfixturevalue(which)
    k = mc.computed
    assert k.sum() > 100
    for chain in (mc.pivot, mc.welded):
        c = chain.contributions
        assert np.nanmax(c.closure_residual[k]) <= 1e-6
        # the COM acceleration is the chain's own: J q'' + J' q' at the filtered kinematics
        assert np.allclose(c.com_acceleration, inv.com_acceleration(chain.result.planar, chain.qdot, chain.qddot))


@pytest.mark.parametrize("which", ["sts", "sts_lai"])
def test_the_forces_and_reserves_reproduce_the_torques_on_every_computed_frame(which, request):
    mc = request.getfixturevalue(which)
    k = mc.computed
    for chain in (mc.pivot, mc.welded):
        arms = chain.result.generalized_forces[:, chain.actuated]
        made = mc.sides * np.einsum("njm,nm->nj", arms, chain.forces) + chain.reserves
        assert np.abs(made[k] - chain.torques[k][:, chain.actuated]).max() < 1e-5  # N m, solver tolerance
        assert chain.optimization.solved[k].all()
        a = chain.optimization.activations[k]
        assert np.all(a >= -1e-9) and np.all(a <= 1 + 1e-9)
        # the torques are the inverse dynamics of the filtered kinematics
        tau = inv.inverse_dynamics(chain.result.planar, chain.qdot, chain.qddot)
        assert np.allclose(chain.torques[k], tau[k])


def test_only_seat_off_to_standing_is_computed_and_the_rest_is_marked(sts):
    rising = np.isin(sts.repetitions.phase, PHASES[1:])
    assert np.array_equal(sts.computed, rising)
    assert sts.repetitions.count == 5
    assert np.isnan(sts.pivot.torques[~sts.computed]).all()
    assert np.isnan(sts.pivot.forces[~sts.computed]).all()
    assert np.isfinite(sts.pivot.forces[sts.computed]).all()
    assert not sts.computed[sts.repetitions.chair_contact].any()


def test_the_floor_moment_is_the_foots_own_and_its_centre_of_pressure_mostly_under_the_foot(sts):
    k = sts.computed
    fr = sts.pivot.floor
    assert np.allclose(fr.moment[k], sts.pivot.torques[k, 0])  # theta0: no muscle, the floor's
    assert np.allclose(sts.pivot.result.generalized_forces[:, 0], 0.0)
    assert fr.on_foot[k].mean() > 0.8  # measured: 88 % of the rising frames
    assert sts.welded.floor is None and np.all(sts.welded.contributions.floor == 0)
    # the floor's share is in the closure: without it the sum misses the COM acceleration
    c = sts.pivot.contributions
    assert np.nanmax(np.linalg.norm(c.total - c.floor - c.com_acceleration, axis=1)[k]) > 0.1


def test_a_muscles_contribution_is_its_potential_times_its_force(sts):
    c, k = sts.pivot.contributions, sts.computed
    i = sts.muscles.index("soleus_r")
    assert np.allclose(c.muscles[k, 1, i], sts.pivot.result.support[k, i] * sts.pivot.forces[k, i])
    assert np.allclose(c.muscles[k, 0, i], sts.pivot.result.progression[k, i] * sts.pivot.forces[k, i])


def test_groups_sum_their_members(sts):
    vasti = [sts.muscles.index(m) for m in GROUPS["vasti"] if m in sts.muscles]
    j = cr.as_json(sts)
    k = np.flatnonzero(sts.computed)[10]
    assert j["groups"]["support"]["vasti"][k] == pytest.approx(sts.pivot.contributions.muscles[k, 1, vasti].sum())


def test_both_legs_share_the_torques(gait2354, sts):
    both = muscle_contributions(gait2354, sts.trial, Options(bilateral=True))
    k = both.computed
    assert both.sides == 2.0
    assert np.nanmax(both.pivot.contributions.closure_residual[k]) <= 1e-6
    assert np.nanmean(both.pivot.forces[k]) < np.nanmean(sts.pivot.forces[k])


def test_another_solver_is_named_and_agrees(gait2354, sts):
    short = replace(sts.trial, time=sts.trial.time[:400], postures=sts.trial.postures[:400])
    ours, other = (muscle_contributions(gait2354, short, solver=s) for s in ("daqp", "quadprog"))
    assert other.forces_source == "static optimization (p = 2, quadprog)"
    k = ours.computed
    assert np.abs(ours.pivot.forces[k] - other.pivot.forces[k]).max() < 1e-3  # N


def test_another_exponent(gait2354, sts):
    short = replace(sts.trial, time=sts.trial.time[:400], postures=sts.trial.postures[:400])
    p3 = muscle_contributions(gait2354, short, exponent=3.0)
    assert p3.pivot.optimization.solver == "SLSQP"
    assert np.nanmax(p3.pivot.contributions.closure_residual[p3.computed]) <= 1e-6


def test_forces_from_opensims_cmc_for_its_own_model_and_trial():
    model = explorer.load_model(str(ASSETS / "osim" / "subject01_simbody.osim"))
    mc = muscle_contributions(model, TRIALS / "subject01_walk1_ik.mot", forces=FORCES / "subject01_walk1_CMC_Actuation_force.sto")
    assert mc.forces_source == "subject01_walk1_CMC_Actuation_force.sto"
    assert mc.computed.sum() == 22  # the frames of the walk the CMC file covers
    k = mc.computed
    i = mc.muscles.index("soleus_r")
    assert np.isfinite(mc.pivot.forces[k, i]).all() and np.nanmax(mc.pivot.forces[k, i]) > 100
    assert np.isnan(mc.activations).all()  # not estimated here
    # the chain's reserves are what the file's muscles leave of each torque, so the closure holds
    assert np.nanmax(mc.pivot.contributions.closure_residual[k]) <= 1e-6
    assert any("covers 22" in n for n in mc.notes)


def test_a_force_file_of_another_model_is_refused_in_one_line(gait2354, sts):
    with pytest.raises(InputError) as e:
        muscle_contributions(gait2354, sts.trial, forces=FORCES / "arm26_StaticOptimization_force.sto")
    assert "arm26_StaticOptimization_force.sto" in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize("edit, says", [
    (lambda t: replace(t, time=t.time[:6], postures=t.postures[:6]), "6 frames"),
    (lambda t: replace(t, time=t.time[::10], postures=t.postures[::10]), "10 frames per second"),
    (lambda t: replace(t, time=np.where(np.arange(len(t.time)) > 500, t.time + 1.0, t.time)), "a gap in time of 1.01 s"),
])
def test_a_recording_unfit_for_accelerations_is_refused_naming_it(gait2354, sts, edit, says):
    with pytest.raises(InputError, match=says) as e:
        muscle_contributions(gait2354, edit(sts.trial))
    assert str(e.value).startswith("opencap_sts_mocap:") and "\n" not in str(e.value)


def test_a_squat_is_computed_on_every_frame_with_a_note(gait2354):
    mc = muscle_contributions(gait2354, TRIALS / "opencap_squat_mocap.mot")
    assert mc.computed.all() and not mc.repetitions.sit_to_stand
    assert any("every frame" in n for n in mc.notes)
    assert np.nanmax(mc.pivot.contributions.closure_residual) <= 1e-6


def test_the_table_has_a_row_per_frame_and_muscle(sts):
    df = explorer.contributions_table(sts)
    assert len(df) == len(sts.time) * len(sts.muscles)
    row = df[(df.frame == np.flatnonzero(sts.computed)[0]) & (df.muscle == "vas_int_r")].iloc[0]
    k, i = np.flatnonzero(sts.computed)[0], sts.muscles.index("vas_int_r")
    assert row.force == pytest.approx(sts.pivot.forces[k, i]) and row.support == pytest.approx(sts.pivot.contributions.muscles[k, 1, i])
    assert row.closure_residual == pytest.approx(sts.pivot.contributions.closure_residual[k])


def test_the_rise_summary_is_mean_and_sd_over_the_rises(sts):
    rises = cr.rise_means(sts)
    assert len(rises) == 5
    summ = cr.summary(rises)
    v = [r["momentum transfer"]["support"]["vas_int_r"] for r in rises]
    assert summ["momentum transfer"]["support"]["vas_int_r"]["mean"] == pytest.approx(np.mean(v))
    assert summ["momentum transfer"]["support"]["vas_int_r"]["sd"] == pytest.approx(np.std(v, ddof=1))
    f = cr.phase_frames(sts, 2, "extension")
    i = sts.muscles.index("soleus_r")
    assert rises[1]["extension"]["progression"]["soleus_r"] == pytest.approx(sts.pivot.contributions.muscles[f, 0, i].mean())
