"""A tab's "what each muscle did": computed on demand and shared, the muscles coloured by a trial frame's
contribution or force on the trial's fixed scale, and kept apart per trial, model and options."""

import numpy as np
import pytest

import explorer
from explorer.analyses.quantities import TRIAL_QUANTITIES, any_quantity, grid_quantity
from explorer.app.cache import Caches
from explorer.app.state import TabState
from explorer.errors import InputError
from explorer.trials import trial as tr


@pytest.fixture(scope="module")
def caches():
    return Caches()


@pytest.fixture()
def state(caches):
    s = TabState(caches, explorer.load_model(), load_grid=False)
    s.load_trial(tr.load_trial(tr.DEFAULT_TRIAL, model=s.model))
    return s


def test_a_trial_colouring_needs_a_trial(caches):
    s = TabState(caches, explorer.load_model(), load_grid=False)
    with pytest.raises(InputError, match="load a trial first"):
        s.set_quantity("Support contribution (trial)")


def test_the_muscles_show_the_frames_contribution_on_a_fixed_scale(state):
    heard = []
    state.subscribe("contributions", heard.append)
    mc = state.contributions.compute()
    assert heard == [mc] and state.contributions.current() is mc
    state.set_quantity("Support contribution (trial)")
    k = np.flatnonzero(mc.computed)
    limits = []
    for f in (k[10], k[200], 0):
        state.show_frame(f)
        assert state.wait_idle()
        want = np.nan_to_num(mc.pivot.contributions.muscles[f, 1])
        assert np.allclose(state.view.values, want)
        limits.append(state.view.limit)
    assert limits[0] == limits[1] == limits[2] > 0  # the trial's scale, not the frame's
    assert np.all(state.view.values == 0)  # frame 0: seated, not computed
    state.set_quantity("Muscle force (trial)")
    state.show_frame(k[10])
    assert state.wait_idle()
    assert np.allclose(state.view.values, mc.pivot.forces[k[10]])


def test_the_same_trial_model_and_options_share_one_computation(state, caches):
    other = TabState(caches, state.model, load_grid=False)
    other.load_trial(state.trial)
    assert other.contributions.compute() is state.contributions.compute()
    state.set_options(bilateral=True)
    assert state.contributions.current() is None  # another posture: computed again when asked
    assert state.contributions.compute().sides == 2.0


def test_asking_for_a_trial_colouring_computes_in_the_background(state):
    state.set_quantity("Progression contribution (trial)")
    for _ in range(400):
        if state.contributions.current() is not None:
            break
        __import__("time").sleep(0.05)
    mc = state.contributions.current()
    assert mc is not None
    f = int(np.flatnonzero(mc.computed)[5])
    state.show_frame(f)
    assert state.wait_idle()
    assert np.allclose(state.view.values, mc.pivot.contributions.muscles[f, 0])


def test_trial_quantities_are_named_and_refused_on_a_posture():
    for label, q in TRIAL_QUANTITIES.items():
        assert any_quantity(label) is q and q.trial
        assert not grid_quantity(q).trial
        with pytest.raises(InputError, match="recorded trial"):
            q.of(None)
    with pytest.raises(InputError, match="use one of"):
        any_quantity("nothing")


def test_along_the_trial_is_what_each_frame_shows_and_is_computed_when_asked(caches):
    s = TabState(caches, explorer.load_model(), load_grid=False)
    s.load_trial(tr.load_trial(tr.DEFAULT_TRIAL, model=s.model))
    s.set_options(bilateral=True)  # not yet computed for these options: `along` computes it
    assert s.contributions.current() is None
    q = TRIAL_QUANTITIES["Progression contribution (trial)"]
    values, limit = s.contributions.along(q)
    mc = s.contributions.current()
    assert mc is not None and mc.sides == 2.0
    assert values.shape == (len(s.trial.time), len(s.muscles)) and np.isfinite(values).all()
    for f in (0, *np.flatnonzero(mc.computed)[[3, 150, -1]]):
        at, lim = s.contributions.at(q, f)
        assert lim == limit > 0 and np.array_equal(values[f], at)
    assert np.all(values[~mc.computed] == 0) and np.abs(values[mc.computed]).max() > 0
