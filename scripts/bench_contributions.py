#!/usr/bin/env python
"""What each muscle did, timed: a whole bundled recording from its file to every muscle's force and contribution
on ONE core (pinned, one BLAS thread), step by step, beside the paper's "at least 4-6 hours to obtain IAA
results for a single trial" (Cullen 2015, with force plates); and a tab scrubbing the timeline with the muscles
coloured by contribution against the same scrub coloured by potential (the state's update, no browser).

    python scripts/bench_contributions.py [--trial FILE] [--model NAME] [--repeats 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def pin_one_core() -> str:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    if hasattr(os, "sched_setaffinity"):
        core = min(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {core})
        return f"pinned to core {core}, one BLAS thread"
    return "not pinned"


def steps(model, path):
    """The recipe's steps, each timed once (s): what muscle_contributions does, in its order."""
    import numpy as np

    from explorer.analyses import static_optimization as so
    from explorer.analyses.contributions import contributions
    from explorer.dynamics import inverse_dynamics as inv
    from explorer.dynamics.evaluation import Options, evaluate
    from explorer.trials import trial as tr
    from explorer.trials.muscle_contributions import feet_only_frames, joint_motion, muscle_forces_at_full_activation

    out = {}
    t0 = time.perf_counter()
    t = tr.load_trial(path, model=model)
    out["read the file"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    smooth, qd, qdd = joint_motion(t.time, t.postures)
    out["filter, differentiate"] = time.perf_counter() - t0
    for welded in (False, True):
        name = "welded-foot chain" if welded else "pivot chain"
        t0 = time.perf_counter()
        res = evaluate(model, smooth, options=Options(welded_foot=welded))
        out[f"{name}: potentials (evaluate)"] = time.perf_counter() - t0
        if not welded:
            computed, _ = feet_only_frames(t, tr.repetitions(t, res))
        free = res.planar.free_joints
        t0 = time.perf_counter()
        tau = inv.inverse_dynamics(res.planar, qd[:, free], qdd[:, free])
        out[f"{name}: inverse dynamics"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        f_act, f_pas = muscle_forces_at_full_activation(model, res, t.time)
        out[f"{name}: fibre forces (f_L, f_V, f_PE)"] = time.perf_counter() - t0
        act = np.flatnonzero(free >= 1)
        t0 = time.perf_counter()
        opt = so.static_optimization(res.generalized_forces[:, act], f_act, f_pas, tau[:, act], computed)
        out[f"{name}: static optimization ({int(computed.sum())} QPs)"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        contributions(res, opt.forces, opt.reserves, None if welded else tau[:, 0], qd[:, free], qdd[:, free], act)
        out[f"{name}: contributions"] = time.perf_counter() - t0
    return t, out


def scrub(model, trial, quantity, frames):
    """Median seconds of the state's update after a timeline move, over `frames`."""
    from explorer.app.cache import Caches
    from explorer.app.state import TabState

    s = TabState(Caches(), model, run=lambda fn: fn(), load_grid=False)
    s.load_trial(trial)
    if "trial" in quantity:
        s.contributions.compute()
    s.set_quantity(quantity)
    times = []
    for f in frames:
        t0 = time.perf_counter()
        s.show_frame(int(f))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=Path, default=None)
    ap.add_argument("--model", default="gait2354")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    how = pin_one_core()
    import numpy as np

    import explorer
    from explorer.trials import trial as tr
    from explorer.trials.muscle_contributions import muscle_contributions

    path = args.trial or tr.DEFAULT_TRIAL
    model = explorer.load_model(args.model)
    t0 = time.perf_counter()
    muscle_contributions(model, path)  # the first call: the QP solver imported, the curves tabulated
    first = time.perf_counter() - t0
    t, parts = steps(model, path)
    whole = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        mc = muscle_contributions(model, path)
        whole.append(time.perf_counter() - t0)
    best = min(whole)
    print(f"{path.name}: {len(t.time)} frames, {t.time[-1] - t.time[0]:.1f} s at {t.rate_hz:g} Hz; model {model.name}; {how}")
    print(f"  {int(mc.computed.sum())} frames computed ({mc.repetitions.count} rises), {len(mc.muscles)} muscles, "
          f"closure residual max {np.nanmax(mc.pivot.contributions.closure_residual[mc.computed]):.1e} m/s^2")
    for name, sec in parts.items():
        print(f"    {name:48s} {sec * 1e3:8.1f} ms")
    print(f"  file to contributions (muscle_contributions, best of {args.repeats}): {best:.2f} s "
          f"(median {statistics.median(whole):.2f} s; the process's first call {first:.2f} s)")
    print(f"  the paper's traditional IAA: at least 4-6 h per trial -> {4 * 3600 / best:,.0f}-{6 * 3600 / best:,.0f} x faster")
    k = np.flatnonzero(mc.computed)
    frames = k[np.linspace(0, len(k) - 1, min(200, len(k))).astype(int)]
    pot = scrub(model, t, "Support potential", frames)
    con = scrub(model, t, "Support contribution (trial)", frames)
    print(f"  scrubbing the timeline (state update per frame, median of {len(frames)}): potentials {pot * 1e3:.2f} ms, "
          f"contributions {con * 1e3:.2f} ms")


if __name__ == "__main__":
    main()
