#!/usr/bin/env python
"""What N postures cost in one `evaluate` call, with the caches cold as they are between two tabs' updates.

    python scripts/bench_together.py [--model gait2354] [--rounds 60]

Why the server evaluates the waiting tabs' postures together (app/updates.py): for N = 1, 2, 5, 10, 20, 50
random postures inside Table 1, each call made after 64 MB of memory were touched (the CPU caches flushed, as
the other tabs' work flushes them), prints the median time of the call and per posture; then the same for one
posture in a tight loop (caches warm), the figure `explorer bench` prints; and what handing each tab its own
Result from a shared call costs (`evaluation.take`).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import explorer
from explorer.dynamics.evaluation import take


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--model", default="gait2354")
    ap.add_argument("--rounds", type=int, default=60)
    a = ap.parse_args(argv)
    model = explorer.compiled_model(explorer.load_model(a.model))
    rng = np.random.default_rng(0)
    junk = np.ones(8_000_000)
    print(f"{a.model}: one evaluate call of N postures, caches flushed before each (median of {a.rounds})")
    for n in (1, 2, 5, 10, 20, 50):
        times = []
        for _ in range(a.rounds + 5):
            p = np.column_stack([np.zeros(n), rng.uniform(-40, 0, n), rng.uniform(75, 100, n),
                                 rng.uniform(-150, -60, n), rng.uniform(-30, 10, n)])
            junk += 1.0
            t = time.perf_counter()
            explorer.evaluate(model, p)
            times.append(time.perf_counter() - t)
        t = float(np.median(times[5:]))
        print(f"  N = {n:2d}: {1e3 * t:6.3f} ms a call, {1e3 * t / n:6.3f} ms a posture")
    res = explorer.evaluate(model, np.column_stack([np.zeros(20), np.linspace(-40, 0, 20), np.full(20, 90.0),
                                                    np.full(20, -90.0), np.zeros(20)]))
    t = time.perf_counter()
    for _ in range(50):
        for i in range(20):
            take(res, [i])
    print(f"  each tab's own Result taken from a call of 20 (evaluation.take): {1e3 * (time.perf_counter() - t) / 1000:.3f} ms")
    p = [[0.0, -10.0, 90.0, -90.0, 0.0]]
    for _ in range(20):
        explorer.evaluate(model, p)
    best = min(_timed(lambda: explorer.evaluate(model, p)) for _ in range(200))
    print(f"  one posture, caches warm (best of 200): {1e3 * best:.3f} ms")


def _timed(fn) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


if __name__ == "__main__":
    main()
