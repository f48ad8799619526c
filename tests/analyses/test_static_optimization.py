"""Static optimization: the optimum against a second, independent QP solver, the KKT conditions, the torque
match on every frame, and the reserves reported where the muscles cannot make the torque."""

import numpy as np
import pytest

import explorer
from explorer.analyses import static_optimization as so
from explorer.analyses.capacity import fibre_state
from explorer.errors import InputError
from tests.support import random_postures


@pytest.fixture(scope="module")
def problem():
    """30 postures of gait2354's chain: the ankle, knee and hip rows of R, F_max f_L cos(alpha), and torques
    that a mid-level activation would make (plus some noise), so that some muscles sit at their bounds."""
    model = explorer.load_model("gait2354")
    res = explorer.evaluate(model, random_postures(30, seed=11))
    arms = res.generalized_forces[:, 1:]
    fs = fibre_state(model, res.muscles, res.lengths)
    f_max = np.array([model.muscle(m).max_isometric_force for m in res.muscles])
    f_act = f_max * fs.active_force_length * np.cos(fs.pennation)
    f_pas = 0.02 * f_act
    rng = np.random.default_rng(4)
    a = rng.uniform(0, 0.6, f_act.shape)
    tau = np.einsum("njm,nm->nj", arms, a * f_act + f_pas) + rng.normal(0, 20, (len(arms), 3))
    return arms, f_act, f_pas, tau


def kkt_residual(x, a_eq, b_eq, lb, ub, tol=1e-7):
    """The largest violation of the KKT conditions of min |x|^2, A x = b, lb <= x <= ub at x."""
    grad = 2 * x
    free = (x > lb + tol) & (x < ub - tol)
    lam = np.linalg.lstsq(a_eq[:, free].T, -grad[free], rcond=None)[0]
    stationarity = grad + a_eq.T @ lam  # = mu_lower - mu_upper
    worst = np.abs(stationarity[free]).max(initial=0.0)
    at_lower, at_upper = x <= lb + tol, x >= ub - tol
    worst = max(worst, -stationarity[at_lower].min(initial=0.0), stationarity[at_upper].max(initial=0.0))
    worst = max(worst, np.abs(a_eq @ x - b_eq).max(), (lb - x).max(initial=0.0), (x - ub).max(initial=0.0))
    return worst


def test_the_optimum_is_a_second_solvers_and_meets_the_kkt_conditions(problem):
    arms, f_act, f_pas, tau = problem
    ours = so.static_optimization(arms, f_act, f_pas, tau)
    assert ours.solved.all() and ours.solver == "daqp"
    other = so.static_optimization(arms, f_act, f_pas, tau, solver="quadprog")  # Goldfarb-Idnani, another method
    m = f_act.shape[1]
    assert np.abs(ours.activations - other.activations).max() < 1e-6
    assert np.abs(ours.reserves - other.reserves).max() < 1e-6
    for k in range(len(tau)):
        a_eq, b_eq, lb, ub = so._problem(arms[k], f_act[k], f_pas[k], tau[k], 1.0, so.RESERVE_SCALE_NM)
        x = np.concatenate([ours.activations[k], ours.reserves[k] / so.RESERVE_SCALE_NM])
        scale = np.abs(a_eq).max()
        assert kkt_residual(x, a_eq / scale, b_eq / scale, lb, ub) < 1e-6, k
    assert ((ours.activations < 1e-9) | (ours.activations > 1 - 1e-9)).any()  # bounds active somewhere
    assert ours.activations.shape == (len(tau), m)


def test_the_forces_reproduce_the_torques_on_every_frame(problem):
    arms, f_act, f_pas, tau = problem
    for sides in (1.0, 2.0):
        r = so.static_optimization(arms, f_act, f_pas, tau, sides=sides)
        made = sides * np.einsum("njm,nm->nj", arms, r.forces) + r.reserves
        assert np.abs(made - tau).max() < 1e-6
        assert np.abs(r.torque_error).max() < 1e-6
        assert np.all(r.activations >= -1e-9) and np.all(r.activations <= 1 + 1e-9)
        assert np.allclose(r.forces, r.activations * f_act + f_pas)


def test_both_legs_share_the_torque(problem):
    arms, f_act, f_pas, tau = problem
    one = so.static_optimization(arms, f_act, f_pas, tau)
    two = so.static_optimization(arms, f_act, f_pas, tau, sides=2.0)
    assert np.nanmean(two.activations) < np.nanmean(one.activations)


def test_torques_beyond_the_muscles_are_left_to_the_reserves_and_reported(problem):
    arms, f_act, f_pas, tau = problem
    big = tau.copy()
    big[0] = [5e4, -5e4, 5e4]  # N m: no muscle set makes this
    r = so.static_optimization(arms, f_act, f_pas, big)
    assert r.solved.all()
    assert np.abs(r.reserves[0]).max() > 1e3
    assert np.abs(r.torque_error[0]).max() < 1e-6
    assert np.abs(r.reserves[1:]).max() < np.abs(r.reserves[0]).max()


def test_frames_not_asked_for_are_not_solved(problem):
    arms, f_act, f_pas, tau = problem
    frames = np.zeros(len(tau), bool)
    frames[::3] = True
    r = so.static_optimization(arms, f_act, f_pas, tau, frames)
    assert np.array_equal(r.solved, frames)
    assert np.isnan(r.forces[~frames]).all() and np.isfinite(r.forces[frames]).all()


def test_another_exponent_is_solved_and_beats_the_quadratic_optimum_on_its_own_cost(problem):
    arms, f_act, f_pas, tau = problem
    sl = slice(0, 6)
    quad = so.static_optimization(arms[sl], f_act[sl], f_pas[sl], tau[sl])
    cube = so.static_optimization(arms[sl], f_act[sl], f_pas[sl], tau[sl], exponent=3.0)
    assert cube.solved.all() and cube.solver == "SLSQP"
    assert np.abs(cube.torque_error).max() < 1e-4
    cost = lambda r: (np.abs(r.activations) ** 3).sum(1) + (np.abs(r.reserves / so.RESERVE_SCALE_NM) ** 3).sum(1)
    assert np.all(cost(cube) <= cost(quad) * (1 + 1e-6))


@pytest.mark.parametrize("kw, says", [({"exponent": 0.5}, "exponent"), ({"reserve_scale": 0.0}, "reserve scale")])
def test_bad_options_are_refused_in_one_line(problem, kw, says):
    arms, f_act, f_pas, tau = problem
    with pytest.raises(InputError, match=says):
        so.static_optimization(arms, f_act, f_pas, tau, **kw)
