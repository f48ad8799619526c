"""The per-tab state object, without a browser: its update path, its notifications, its recipes."""

import numpy as np
import pytest

import explorer
from explorer.app.cache import Caches
from explorer.app.state import DEFAULT, TabState


class Deferred:
    """A runner that holds the jobs until the test runs them (a loaded server's queue)."""

    def __init__(self):
        self.jobs = []

    def __call__(self, fn):
        self.jobs.append(fn)

    def run(self):
        jobs, self.jobs = self.jobs, []
        for fn in jobs:
            fn()
        return len(jobs)


@pytest.fixture()
def counted(monkeypatch):
    """Count the state's calls of explorer.evaluate (and the postures each got)."""
    calls = []
    real = explorer.evaluate

    def spy(model, postures, *a, **k):
        calls.append(np.asarray(postures, float).copy())
        return real(model, postures, *a, **k)

    monkeypatch.setattr("explorer.app.state.explorer.evaluate", spy)
    return calls


def make(gait2354, run=None, **kw):
    errors = []
    st = TabState(Caches(gait2354), gait2354, run=run or (lambda fn: fn()), report=lambda w, e: errors.append((w, e)),
                  load_grid=False, **kw)
    return st, errors


def test_initial_view_is_the_papers_posture(gait2354):
    st, errors = make(gait2354)
    v = st.view
    assert tuple(v.result.postures[0]) == (0.0, *DEFAULT) and v.selected == "rect_fem_r"
    assert np.array_equal(v.values, v.result.support[0]) and v.limit > 0 and not errors


def test_a_slider_burst_computes_only_the_newest_posture(gait2354, counted):
    run = Deferred()
    st, _ = make(gait2354, run=run)
    views = []
    st.subscribe("view", views.append)
    counted.clear()
    for t1 in range(-1, -21, -1):  # 20 moves arrive before the worker gets to run
        st.set_posture([t1, 90, -90, 0])
    assert run.run() == 1  # one job queued for the whole burst
    assert len(counted) == 1 and counted[0][0].tolist() == [0, -20, 90, -90, 0]
    assert len(views) == 1 and views[0].result.postures[0, 1] == -20
    assert run.run() == 0


def test_a_move_during_a_computation_is_queued_behind_the_other_tabs(gait2354, counted):
    """A tab that keeps moving never holds a worker: its next computation waits behind the other tabs'."""
    run = Deferred()
    st, _ = make(gait2354, run=run)
    other, _ = make(gait2354, run=run)
    seen = []

    def listener(view):
        seen.append(("a", view.result.postures[0, 1]))
        if len(seen) == 1:
            st.set_posture([-30, 90, -90, 0])  # arrives while the first view is being drawn

    st.subscribe("view", listener)
    other.subscribe("view", lambda v: seen.append(("b", v.result.postures[0, 1])))
    st.set_posture([-10, 90, -90, 0])
    other.set_posture([-20, 90, -90, 0])
    assert run.run() == 2 and seen == [("a", -10), ("b", -20)]  # b before a's second posture
    assert run.run() == 1 and seen[-1] == ("a", -30) and not run.jobs


def test_recolouring_does_not_evaluate_again(gait2354, counted):
    st, _ = make(gait2354)
    counted.clear()
    st.set_quantity("Support capacity")
    st.select("vas_int_r")
    st.set_strength("quadriceps", -40)
    assert counted == []  # the posture did not change: its result is reused
    v = st.view
    from explorer.analyses import capacity

    cap = capacity.maximum_contributions(gait2354, v.result, {"quadriceps": 0.6})[0, 1]
    assert v.selected == "vas_int_r" and np.allclose(v.values, cap) and v.strength == {"quadriceps": 0.6}


def test_notifications_are_named(gait2354):
    st, _ = make(gait2354)
    got = []
    for ev in ("posture", "options", "quantity", "selected", "strength", "display"):
        st.subscribe(ev, lambda *a, ev=ev: got.append(ev))
    st.set_posture([-5, 90, -90, 0])  # the sliders' own move: not echoed back to them
    st.set_posture([-6, 90, -90, 0], echo=True)
    st.set_options(pivot="C")
    st.set_options(pivot="C")  # no change: no notification
    st.set_quantity("Progression potential")
    st.select("soleus_r")
    st.set_strength("vasti", 10)
    st.set_display(sum_groups=True)
    assert got == ["posture", "options", "quantity", "selected", "strength", "display"]
    with pytest.raises(ValueError):
        st.subscribe("nonsense", print)


def test_bad_input_is_refused_with_the_state_unchanged(gait2354):
    st, errors = make(gait2354)
    before = st.view
    for call, match in ((lambda: st.set_posture([0, 90, float("nan"), 0]), "finite"),
                        (lambda: st.set_quantity("Speed"), "quantity 'Speed'"),
                        (lambda: st.select("biceps"), "biceps"),
                        (lambda: st.set_strength("wings", -10), "wings"),
                        (lambda: st.set_display(heat_axes=("theta1", "theta1")), "two different axes")):
        with pytest.raises(explorer.InputError, match=match):
            call()
    assert st.view is before and not errors


def test_a_failing_listener_is_reported_and_the_others_still_run(gait2354):
    st, errors = make(gait2354)
    got = []
    st.subscribe("view", lambda v: 1 / 0)
    st.subscribe("view", lambda v: got.append(v))
    st.set_posture([-5, 90, -90, 0])
    assert len(got) == 1 and errors and isinstance(errors[0][1], ZeroDivisionError)


def test_trial_frames_set_theta0_and_the_posture(gait2354):
    from explorer.trials import trial as trials

    st, _ = make(gait2354)
    t = trials.read_trial(trials.SYNTHETIC_TRIAL)
    st.load_trial(t)
    echoed = []
    st.subscribe("posture", lambda p, th0: echoed.append((p, th0)))
    st.show_frame(12)
    assert tuple(st.view.result.postures[0]) == tuple(t.postures[12]) and echoed[0][1] == t.postures[12, 0]
    res = st.trial_result()
    assert res is st.trial_result() and res.support.shape[0] == len(t.time)  # cached


def test_options_and_model_reload_the_grid(gait2354, gait2392):
    st = TabState(Caches(gait2354), gait2354, run=lambda fn: fn())
    assert st.wait_idle(30)
    import time

    deadline = time.time() + 60
    while st.view.grid is None and time.time() < deadline:
        time.sleep(0.05)
    assert st.view.grid is not None and st.view.limit == st.view.grid.limits["support"]
    st.set_model(gait2392)
    g = st.view.grid  # never the old model's grid
    assert st.view.model is gait2392 and (g is None or g.result.muscles == st.view.result.muscles)
    assert set(st.view.result.muscles) == set(explorer.right_side_muscles(gait2392))


def test_a_session_gives_the_tab_its_model_and_then_its_trials(gait2354):
    """load_session: the model first (evaluated: a model that cannot be evaluated changes nothing), then
    "session" is heard with the state already holding it."""
    from explorer.trials.session import EXAMPLE_SESSION, read_session

    ses = read_session(EXAMPLE_SESSION)
    s = TabState(Caches(gait2354), gait2354, load_grid=False)
    heard = []
    s.subscribe("model", lambda m: heard.append(("model", m)))
    s.subscribe("session", lambda x: heard.append(("session", x, s.session, s.model)))
    s.load_session(ses)
    assert heard == [("model", ses.model), ("session", ses, ses, ses.model)]
    bad = type(ses)(**{**ses.__dict__, "model": explorer.load_model("gait2392")})
    monkey = pytest.MonkeyPatch()
    monkey.setattr("explorer.app.state.explorer.evaluate", lambda *a, **k: (_ for _ in ()).throw(explorer.ModelError("no")))
    with pytest.raises(explorer.ModelError):
        s.load_session(bad)
    monkey.undo()
    assert s.session is ses and s.model is ses.model
