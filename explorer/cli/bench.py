"""`python -m explorer bench`: the speed figures, ours and OpenSim's, side by side.

Pinned to one core. Medians of repeated runs. OpenSim (where it imports) computes the same moment
arms (every right-side muscle about hip, knee, ankle, lumbar) posture by posture on a sample of
the grid; its full-grid time is that per-posture median times 9,025, and is printed as such.
"""

from __future__ import annotations

import os
import statistics
import time
import tracemalloc

import numpy as np

from explorer.analyses.check3d import opensim_model_path
from explorer.cli.arguments import load_model
from explorer.dynamics.evaluation import evaluate
from explorer.dynamics.grid import momentum_transfer_grid
from explorer.dynamics.posture import INITIAL_POSTURE
from explorer.dynamics.sagittal_model import sagittal_model

# Targets (one posture ms, full grid ms): the issues' figures; LaiUhlrich2022 (wrapping, 40 muscles)
# has its own, and so has any model with wrap cylinders (its scaled forms, Rajagopal2016, ...).
TARGETS = {"LaiUhlrich2022": (2.0, 300.0)}
DEFAULT_TARGETS = (0.5, 60.0)  # gait2354 and gait2392


def targets(model) -> tuple[tuple[float, float], bool]:
    """(one posture ms, full grid ms) for `model`, and whether the gait models' moonshot applies."""
    if model.name in TARGETS:
        return TARGETS[model.name], False
    if any(b.wrap_objects for b in model.bodies.values()):
        return TARGETS["LaiUhlrich2022"], False
    return DEFAULT_TARGETS, True


def _median_ms(fn, repeats: int) -> tuple[float, float]:
    """Median wall-clock and CPU (this thread's) milliseconds of `fn()`. On a loaded machine the
    CPU time is the fairer figure: it leaves out the time spent waiting for the core."""
    wall, cpu = [], []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.thread_time()
        fn()
        cpu.append(time.thread_time() - c)
        wall.append(time.perf_counter() - t)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def _pin_to_one_core() -> str:
    """Every thread of this process onto the first allowed core, and the BLAS pool cut to one
    thread: a pool of two time-slicing one core would double the wall time of every GEMM."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1)
    try:
        core = {sorted(os.sched_getaffinity(0))[0]}
        tasks = [int(t) for t in os.listdir("/proc/self/task")] if os.path.isdir("/proc/self/task") else [0]
        for tid in tasks:
            os.sched_setaffinity(tid, core)
        return f"pinned to core {next(iter(core))} ({len(tasks)} threads)"
    except (AttributeError, OSError):
        return "not pinned (no sched_setaffinity)"


def opensim_moment_arms_ms(path: str, res, postures: np.ndarray, model) -> tuple[float, float]:
    """Median ms per posture for OpenSim (wall, CPU): set the coordinates, realise, every moment arm."""
    import opensim as osim

    osim.Logger.setLevelString("error")
    m = osim.Model(path)
    state = m.initSystem()
    coords = m.getCoordinateSet()
    names = res.coordinate_names
    muscles = [m.getMuscles().get(n) for n in res.muscles]
    hip, knee, ankle, lumbar = (sagittal_model(model).mapping.coordinates[i] for i in (2, 1, 0, 3))
    # The model's own hip, knee and ankle (and lumbar where a right-side muscle crosses it).
    arm_coords = [coords.get(c) for c in (hip, knee, ankle) + ((lumbar,) if res.trunk.any() else ())]
    wall, cpu = [], []
    for row in postures:
        t, c0 = time.perf_counter(), time.thread_time()
        for name, value in zip(names, row):
            coords.get(name).setValue(state, float(value), False)
        m.realizePosition(state)
        for mus in muscles:
            for c in arm_coords:
                mus.computeMomentArm(state, c)
        cpu.append(time.thread_time() - c0)
        wall.append(time.perf_counter() - t)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def run(args) -> None:
    pinned = _pin_to_one_core()
    model = load_model(args.model)
    grid = momentum_transfer_grid()
    one = [INITIAL_POSTURE]
    evaluate(model, one)
    evaluate(model, grid)
    single, single_cpu = _median_ms(lambda: evaluate(model, one), args.repeats)
    grid_ms, grid_cpu = _median_ms(lambda: evaluate(model, grid), 9)
    tracemalloc.start()
    res = evaluate(model, grid)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    (one_target, grid_target), moonshot = targets(model)
    print(f"explorer bench: model {model.name}, {len(res.muscles)} right-side muscles, {pinned}, "
          f"load average {load:.1f} on {os.cpu_count()} cores")
    print("  evaluate() with its defaults; medians, wall clock and (CPU time of this thread)")
    print(f"  one posture, everything (moment arms, M, potentials):     {single:8.3f} ms ({single_cpu:.3f})  (target <= {one_target:g} ms)")
    print(f"  full grid, {len(grid)} postures:                          {grid_ms:8.1f} ms ({grid_cpu:.1f})  "
          f"(target <= {grid_target:g} ms" + (", moonshot <= 30 ms)" if moonshot else ")"))
    print(f"  peak memory for the grid (tracemalloc):                  {peak / 2**20:8.1f} MiB")
    from explorer.trials import trial as tr

    trials = [tr.SYNTHETIC_TRIAL, tr.TRIALS_DIR / "subject01_walk1_ik.mot", tr.DEFAULT_TRIAL]
    for path in trials:
        if path.exists():
            t = tr.read_trial(path)
            ms, cpu = _median_ms(lambda: evaluate(model, t.postures), 20)  # noqa: B023 (called here)
            print(f"  whole trial {path.name} ({len(t.time)} frames):".ljust(59) + f"{ms:8.2f} ms ({cpu:.2f})")
    try:
        import opensim  # noqa: F401
    except ImportError:
        print("  OpenSim: not installed (pip install opensim) - no side-by-side figure")
        return
    path = opensim_model_path(model)
    if path is None:
        print("  OpenSim: the model's .osim file was not found - no side-by-side figure")
        return
    rng = np.random.default_rng(0)
    sample = rng.choice(len(grid), size=min(args.opensim_postures, len(grid)), replace=False)
    per_posture, per_posture_cpu = opensim_moment_arms_ms(str(path), res, res.coordinates[sample], model)
    full, full_cpu = per_posture * len(grid), per_posture_cpu * len(grid)
    n_arms = 4 if res.trunk.any() else 3
    print(f"  OpenSim 4.6, same moment arms ({len(res.muscles)} x {n_arms}), per posture (median of {len(sample)}): "
          f"{per_posture:8.3f} ms ({per_posture_cpu:.3f})  ({per_posture_cpu / single_cpu:.0f} x one explorer posture, everything, CPU)")
    print(f"  OpenSim, full grid (per-posture median x {len(grid)}):          {full / 1e3:8.1f} s ({full_cpu / 1e3:.1f})")
    print(f"  ratio, full grid (OpenSim moment arms only / explorer everything): {full / grid_ms:5.0f} x "
          f"({full_cpu / grid_cpu:.0f} x CPU)  (target >= 500 x)")
