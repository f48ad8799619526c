"""Latest: the newest request only, after a burst settles, and paced while requests keep coming; AfterQuiet;
one_at_a_time."""

from __future__ import annotations

import threading
import time

import pytest

from explorer.app.jobs import Latest

pytestmark = pytest.mark.serial  # measures time or load: run alone (bash scripts/test.sh)


def _run(pace, interval, duration, delay=0.02):
    calls, done = [], threading.Event()
    job = Latest(lambda k: (calls.append((time.monotonic(), k)), done.set()), delay, lambda *_: None, "test",
                 pace=pace)
    end, k = time.monotonic() + duration, 0
    while time.monotonic() < end:
        k += 1
        job.request(k)
        time.sleep(interval)
    last = k
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and (not calls or calls[-1][1] != last):
        time.sleep(0.01)
    return calls, last


def test_moves_slower_than_the_delay_are_paced():
    calls, last = _run(pace=0.4, interval=0.05, duration=1.2)
    assert calls[-1][1] == last  # the final state is always drawn
    assert 2 <= len(calls) <= 5  # ~1.2 s / 0.4 s, not one per move (24 moves)
    gaps = [b[0] - a[0] for a, b in zip(calls, calls[1:])]
    assert min(gaps) >= 0.4 - 0.02


def test_without_pace_every_settled_move_is_drawn():
    calls, last = _run(pace=0.0, interval=0.08, duration=0.8)
    assert calls[-1][1] == last
    assert len(calls) >= 6  # each move settles (80 ms apart, delay 20 ms): drawn after each


def test_after_quiet_runs_once_after_a_burst_and_again_after_the_next():
    from explorer.app.jobs import AfterQuiet

    calls, errors = [], []
    job = AfterQuiet(lambda: calls.append(time.monotonic()), 0.15, lambda what, e: errors.append(e), "test")
    t0 = time.monotonic()
    for _ in range(10):  # a burst 0.5 s long, requests 50 ms apart: never 0.15 s quiet
        job.request()
        time.sleep(0.05)
    time.sleep(0.4)
    assert len(calls) == 1 and calls[0] - t0 >= 0.45 + 0.15 - 0.02  # once, after the burst went quiet
    job.request()
    time.sleep(0.4)
    assert len(calls) == 2 and not errors
    bad = AfterQuiet(lambda: 1 / 0, 0.01, lambda what, e: errors.append((what, type(e))), "Bones")
    bad.request()
    time.sleep(0.3)
    assert errors == [("Bones", ZeroDivisionError)]  # reported, not raised in a thread


def test_one_at_a_time_never_overlaps_and_returns_each_result():
    from explorer.app.jobs import one_at_a_time

    inside, most, lock = [0], [0], threading.Lock()

    def work(k):
        with lock:
            inside[0] += 1
            most[0] = max(most[0], inside[0])
        time.sleep(0.01)
        with lock:
            inside[0] -= 1
        return 2 * k

    serial, out = one_at_a_time(work), []
    threads = [threading.Thread(target=lambda k=k: out.append(serial(k))) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert most[0] == 1 and sorted(out) == [2 * k for k in range(8)]


def test_one_at_a_time_lets_a_callback_run_the_callbacks_it_triggers():
    """A widget value set inside a callback runs the widget's callbacks at once in the same thread: no deadlock."""
    from explorer.app.jobs import one_at_a_time

    out = []
    serial = one_at_a_time(lambda k: out.append(k) if k == 0 else serial(k - 1))
    t = threading.Thread(target=serial, args=(3,), daemon=True)
    t.start()
    t.join(5)
    assert not t.is_alive() and out == [0]


def test_quiet_holds_in_its_own_thread_only_and_nests():
    """Echoes are ignored in the thread setting the widgets; a user's move in another thread meanwhile is not."""
    from explorer.app.jobs import Quiet

    quiet, seen, inside, done = Quiet(), [], threading.Event(), threading.Event()

    def echo():
        with quiet:
            with quiet:
                seen.append(("nested", bool(quiet)))
            seen.append(("outer", bool(quiet)))
            inside.set()
            done.wait(5)
        seen.append(("after", bool(quiet)))

    t = threading.Thread(target=echo)
    t.start()
    assert inside.wait(5)
    seen.append(("other thread", bool(quiet)))
    done.set()
    t.join(5)
    assert seen == [("nested", True), ("outer", True), ("other thread", False), ("after", False)]
