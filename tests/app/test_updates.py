"""The update threads every tab shares: first come first served, and the postures of the tabs waiting at once
evaluated in one call, each tab given what its own evaluation gives."""

import threading
import time

import numpy as np
import pytest

import explorer
from explorer.app.cache import Caches
from explorer.app.state import TabState
from explorer.app.updates import Updates, evaluate_together


@pytest.fixture()
def counted(monkeypatch):
    """explorer.evaluate's calls, from the states and the update threads alike (not the grid's, which a change
    of options loads on a thread of its own): the postures each got."""
    calls = []
    real = explorer.evaluate

    def spy(model, postures, *a, **k):
        if threading.current_thread().name != "grid-load":
            calls.append(np.asarray(postures, float).copy())
        return real(model, postures, *a, **k)

    monkeypatch.setattr(explorer, "evaluate", spy)
    return calls


class Held:
    """A runner that holds the tabs' drains (a loaded server's queue) until `release(updates)`."""

    def __init__(self):
        self.jobs = []

    def __call__(self, fn):
        self.jobs.append(fn)


def states(gait2354, n, run):
    caches = Caches(gait2354)
    return [TabState(caches, gait2354, run=run, load_grid=False) for _ in range(n)]


def test_jobs_run_in_arrival_order_an_error_is_logged_and_after_shutdown_nothing_runs(caplog):
    u = Updates(1)
    gate, done, order = threading.Event(), threading.Event(), []
    u.submit(gate.wait)  # the thread is busy: the next jobs queue
    for k in range(5):
        u.submit(lambda k=k: order.append(k))
    u.submit(lambda: 1 / 0)
    u.submit(done.set)
    gate.set()
    assert done.wait(10)
    assert order == [0, 1, 2, 3, 4]
    assert "posture update failed" in caplog.text and "ZeroDivisionError" in caplog.text
    u.shutdown(wait=True)
    u.submit(lambda: order.append("late"))
    time.sleep(0.1)
    assert order == [0, 1, 2, 3, 4]


def test_the_tabs_waiting_at_once_are_evaluated_in_one_call_each_as_alone(gait2354, counted):
    held = Held()
    tabs = states(gait2354, 4, held)
    postures = [(-10.0, 85.0, -95.0, 5.0), (-30.0, 95.0, -70.0, -12.0), (-1.0, 80.0, -120.0, 0.0), (-20.0, 90.0, -90.0, 8.0)]
    for st, p in zip(tabs, postures):
        st.set_posture(p)
    counted.clear()
    jobs, held.jobs = held.jobs, []
    assert len(jobs) == 4
    assert evaluate_together(jobs) == 4
    assert len(counted) == 1 and counted[0].shape == (4, 5)  # one call for the four
    for fn in jobs:
        fn()
    assert len(counted) == 1  # the drains found their posture evaluated
    a, b = tabs[0].view.result, tabs[1].view.result
    assert not np.shares_memory(a.path_points, b.path_points) and not np.shares_memory(a.coordinates, b.coordinates)
    for st, p in zip(tabs, postures):
        alone = explorer.evaluate(gait2354, [[0.0, *p]])
        v = st.view.result
        assert tuple(v.postures[0]) == (0.0, *p)
        for f in ("task_potentials", "joint_potentials", "moment_arms", "lengths", "com", "mass_matrix"):
            assert np.allclose(getattr(v, f), getattr(alone, f), atol=1e-12, rtol=0), f
        assert np.allclose(v.path_points, alone.path_points, atol=1e-12, equal_nan=True)
        assert np.array_equal(st.view.values, v.support[0])


def test_one_tab_alone_or_tabs_of_other_models_and_options_are_not_mixed(gait2354, counted):
    held = Held()
    a, b, c = states(gait2354, 3, held)
    other = TabState(Caches(explorer.load_model("gait2392")), explorer.load_model("gait2392"), run=held, load_grid=False)
    a.set_posture((-10.0, 85.0, -95.0, 5.0))
    b.set_posture((-12.0, 85.0, -95.0, 5.0))
    c.set_options(bilateral=True)
    c.set_posture((-14.0, 85.0, -95.0, 5.0))
    other.set_posture((-16.0, 85.0, -95.0, 5.0))
    counted.clear()
    jobs, held.jobs = held.jobs, []
    assert evaluate_together(jobs) == 2  # a and b together; c (its options) and the other model alone
    assert [len(p) for p in counted] == [2]
    for fn in jobs:
        fn()
    assert sorted(len(p) for p in counted) == [1, 1, 2]
    assert c.view.result.options.bilateral and c.view.result.postures[0, 1] == -14.0
    assert other.view.model.name != a.view.model.name and other.view.result.postures[0, 1] == -16.0
    assert evaluate_together([a._drain, b._drain]) == 0  # nothing new wanted: nothing evaluated
    assert [len(p) for p in counted] == [2, 1, 1]


def test_a_batch_that_fails_leaves_each_tab_its_own_evaluation(gait2354, monkeypatch):
    held = Held()
    a, b = states(gait2354, 2, held)
    a.set_posture((-10.0, 85.0, -95.0, 5.0))
    b.set_posture((-12.0, 85.0, -95.0, 5.0))
    real = explorer.evaluate

    def only_one(model, postures, *args, **kw):
        if len(postures) > 1:
            raise explorer.InputError("refused")
        return real(model, postures, *args, **kw)

    monkeypatch.setattr(explorer, "evaluate", only_one)
    jobs, held.jobs = held.jobs, []
    assert evaluate_together(jobs) == 0
    for fn in jobs:
        fn()
    assert a.view.result.postures[0, 1] == -10.0 and b.view.result.postures[0, 1] == -12.0


def test_the_server_threads_draw_every_tab_of_a_burst(gait2354, counted):
    """Through Updates itself: tabs that move while the threads are busy are drawn at their newest posture, and
    their postures went to evaluate together."""
    u = Updates(2)
    tabs = states(gait2354, 12, u.submit)
    gate = threading.Event()
    u.submit(gate.wait)
    u.submit(gate.wait)  # both threads busy: the tabs' updates queue
    counted.clear()
    for k, st in enumerate(tabs):
        st.set_posture((-float(k), 90.0, -90.0, 0.0))
    gate.set()
    for st in tabs:
        assert st.wait_idle(20)
    assert [st.view.result.postures[0, 1] for st in tabs] == [-float(k) for k in range(12)]
    assert max(len(p) for p in counted) >= 2 and sum(len(p) for p in counted) <= 12 + 1
    u.shutdown()


def test_a_failing_shared_evaluation_loses_no_update_and_a_thread_takes_only_its_share(monkeypatch, caplog):
    from explorer.app import updates

    batches = []

    def broken(jobs):
        batches.append(len(jobs))
        raise RuntimeError("broken")

    monkeypatch.setattr(updates, "evaluate_together", broken)
    u = Updates(2)
    gate_a, gate_b, ran = threading.Event(), threading.Event(), []
    u.submit(gate_a.wait)
    u.submit(gate_b.wait)
    assert wait_until(lambda: len(batches) == 2)  # each thread holds its gate
    for k in range(20):
        u.submit(lambda k=k: ran.append(k))
    gate_a.set()  # one thread free, the other still busy: it takes its half of the 20, not all
    assert wait_until(lambda: len(ran) == 20)
    assert batches[2] == 10 and sorted(ran) == list(range(20))  # every job ran despite the failure
    assert "evaluating the waiting tabs' postures together failed" in caplog.text
    gate_b.set()
    u.shutdown(wait=True)


def wait_until(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not predicate():
        time.sleep(0.005)
    return predicate()
