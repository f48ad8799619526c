#!/usr/bin/env python
"""Classroom fan-out: a presenter moving a slider at 20 Hz with N followers. Each follower is a real tab state
(explorer.app.state.TabState, no browser) that mirrors what it receives and evaluates it on the server's shared
update pool, as in the running explorer. Prints the presenter's publish cost, the presenter's own slider
latency (set_posture -> new view) alone and with the followers, and how far behind the followers run.

    python scripts/bench_classroom.py [--followers 30] [--seconds 5] [--rate 20]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import explorer  # noqa: E402
from explorer.app.cache import Caches  # noqa: E402
from explorer.app.server import UPDATE_WORKERS  # noqa: E402
from explorer.app.state import TabState  # noqa: E402
from explorer.teaching.classroom import Classroom  # noqa: E402


def ms(xs, q=None):
    if not xs:
        return float("nan")
    return 1e3 * (statistics.quantiles(xs, n=20)[18] if q == 95 else statistics.median(xs))


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--followers", type=int, default=30)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--rate", type=float, default=20.0, help="presenter slider moves per second")
    a = ap.parse_args(argv)
    model = explorer.load_model()
    caches = Caches(model)
    pool = ThreadPoolExecutor(UPDATE_WORKERS, thread_name_prefix="update")
    hub = Classroom(code="BENCH1")
    make = lambda: TabState(caches, model, run=pool.submit, load_grid=False)  # noqa: E731
    teacher = make()
    hub.join("teacher", lambda v: None, lambda s: None)
    hub.claim("teacher", "BENCH1")
    sent, lags, seen = {}, [], {}
    lock = threading.Lock()

    def follower(k):
        st = make()

        def on_view(view):  # the follower's state draws a new view: when did the presenter send this posture?
            t = sent.get(tuple(view.result.postures[0, 1:]))
            if t is not None:
                with lock:
                    lags.append(time.perf_counter() - t)
                    seen[k] = seen.get(k, 0) + 1
        st.subscribe("view", on_view)
        hub.join(k, st.mirror, lambda s: None)
        return st

    def run(n_moves):
        done, latency = threading.Event(), []
        want = {}

        def on_view(view):
            p = tuple(view.result.postures[0, 1:])
            if p in want:
                latency.append(time.perf_counter() - want.pop(p))
                hub.publish("teacher", teacher.shared_view())
        teacher.subscribe("view", on_view)
        for i in range(n_moves):
            t_next = time.perf_counter() + 1.0 / a.rate
            p = (-20.0 + 0.01 * i, 90.0, -110.0, -15.0)
            now = time.perf_counter()
            want[p] = sent[p] = now
            teacher.set_posture(p)
            time.sleep(max(0.0, t_next - time.perf_counter()))
        teacher.wait_idle(10)
        teacher._listeners["view"].remove(on_view)
        return latency

    n = int(a.seconds * a.rate)
    alone = run(n)
    followers = [follower(k) for k in range(a.followers)]
    for k in range(a.followers):
        hub.follow(k)
    t0 = time.perf_counter()
    pub = []
    real_publish = hub.publish

    def timed_publish(*args):
        t = time.perf_counter()
        r = real_publish(*args)
        pub.append(time.perf_counter() - t)
        return r
    hub.publish = timed_publish
    shared = run(n)
    hub.flush(60)
    for st in followers:
        st.wait_idle(30)
    wall = time.perf_counter() - t0
    pool.shutdown(wait=False, cancel_futures=True)
    hub.close()
    print(f"followers {a.followers} (TabState each, {UPDATE_WORKERS} update workers), presenter at {a.rate:g} Hz "
          f"for {a.seconds:g} s ({n} moves), {wall:.1f} s with followers")
    print(f"presenter publish: median {ms(pub) * 1e3:.0f} us, p95 {ms(pub, 95) * 1e3:.0f} us")
    print(f"presenter slider -> new view: alone median {ms(alone):.1f} ms, p95 {ms(alone, 95):.1f} ms; "
          f"with {a.followers} followers median {ms(shared):.1f} ms, p95 {ms(shared, 95):.1f} ms")
    print(f"follower lag (presenter's move -> follower's view): median {ms(lags):.0f} ms, p95 {ms(lags, 95):.0f} ms; "
          f"views per follower: median {statistics.median(seen.values()) if seen else 0:.0f} of {n} (coalesced)")


if __name__ == "__main__":
    main()
