"""A MuscleContributions in the forms people read: a per-frame table, each rise's means by phase and their
mean +- SD over the rises, the top muscles, the time-normalised curves of a chart, and the JSON object of
`explorer contributions --json` (its keys are listed in docs/contributions.md and checked by its test).

Conventions: the chain's generalised coordinates theta0..theta3 (rad, counter-clockwise, theta0 the foot on
the floor; POSTURE_COLUMNS), rates rad/s, accelerations rad/s^2, torques N m (theta0's: the floor's moment
about the pivot), forces N, contributions m s^-2 (support = up, progression = forward). A muscle's
contribution is that of the right leg's muscle; with both legs (bilateral) the closure counts it twice.
A group's contribution is the sum of its members'.
"""

from __future__ import annotations

import numpy as np

from explorer.analyses.contributions import group_sums
from explorer.analyses.groups import groups_for, model_muscle
from explorer.trials.phases import EVENTS, PHASES, normalise

QUANTITIES = ("support", "progression")  # rows 1 and 0 of the (.., 2, ..) arrays
_ROW = {"support": 1, "progression": 0}
SUMMARY_PHASES = PHASES[1:]  # momentum transfer, extension: the computed part of a rise


def _list(values, mask=None):
    """A JSON list: None where not finite (or where `mask` is False)."""
    v = np.asarray(values, float)
    ok = np.isfinite(v) if mask is None else np.isfinite(v) & mask
    return [float(x) if k else None for x, k in zip(v, ok)]


def others(chain) -> dict[str, np.ndarray]:
    """{name: (T, 2)} the contributions beside the muscles': gravity, velocity terms, floor, each reserve."""
    c = chain.contributions
    out = {"gravity": c.gravity, "velocity": c.velocity}
    if chain.floor is not None:
        out["floor"] = c.floor
    for j, name in enumerate(chain.coordinates[i] for i in chain.actuated):
        out[f"reserve {name}"] = c.reserves[..., j]
    return out


def phase_frames(mc, rep: int, phase: str) -> np.ndarray:
    """Frame indices of one phase of rise `rep` (1-based) that were computed."""
    return np.flatnonzero((mc.repetitions.repetition == rep) & (mc.repetitions.phase == phase) & mc.computed)


def rise_means(mc, chain=None) -> list[dict]:
    """Per rise: its events (s) and, per computed phase, the mean over its frames of each muscle's, group's and
    other force's contribution {quantity: {name: m s^-2}} and each muscle's mean force (N)."""
    chain = chain or mc.pivot
    c = chain.contributions
    groups = {q: group_sums(c.muscles[:, _ROW[q]], mc.muscles) for q in QUANTITIES}
    rest = others(chain)
    out = []
    for k, times in enumerate(mc.repetitions.times(), 1):
        row = {"repetition": k, **dict(zip(EVENTS, map(float, times)))}
        for phase in SUMMARY_PHASES:
            f = phase_frames(mc, k, phase)
            mean = _mean_over(f)
            row[phase] = {q: {**{m: mean(c.muscles[:, _ROW[q], i]) for i, m in enumerate(mc.muscles)},
                              **{g: mean(v) for g, v in groups[q].items()},
                              **{n: mean(v[:, _ROW[q]]) for n, v in rest.items()}} for q in QUANTITIES}
            row[phase]["force"] = {m: mean(chain.forces[:, i]) for i, m in enumerate(mc.muscles)}
        out.append(row)
    return out


def _mean_over(frames):
    """A function: the mean of a (T,) series over `frames`, its unknown values left out (None if none is known)."""
    def mean(v):
        x = v[frames]
        x = x[np.isfinite(x)]
        return float(x.mean()) if len(x) else None
    return mean


def reserve_use(mc, threshold_nm: float = 1.0) -> dict:
    """Where static optimization (or a force file's muscles) fell short: per joint, the frames whose reserve is over
    `threshold_nm`, its peak |r| (N m) and its integral over time of |r| (N m s), over the computed frames."""
    k = mc.computed
    r = np.abs(np.nan_to_num(mc.pivot.reserves))
    dt = np.gradient(mc.time) if len(mc.time) > 1 else np.ones(1)
    return {mc.pivot.coordinates[a]: {"frames_over_threshold": int((r[k, j] > threshold_nm).sum()),
                                      "peak_nm": float(r[k, j].max(initial=0.0)),
                                      "integral_nm_s": float((r[k, j] * dt[k]).sum()), "threshold_nm": threshold_nm}
            for j, a in enumerate(mc.pivot.actuated)}


def summary(rises: list[dict]) -> dict:
    """{phase: {quantity or "force": {name: {"mean", "sd", "n"}}}} over the rises (SD with ddof 1; None with fewer than two)."""
    out = {}
    for phase in SUMMARY_PHASES:
        out[phase] = {}
        for key in (*QUANTITIES, "force"):
            names = rises[0][phase][key] if rises else {}
            out[phase][key] = {}
            for name in names:
                v = np.array([r[phase][key][name] for r in rises if r[phase][key][name] is not None], float)
                out[phase][key][name] = {"mean": float(v.mean()) if len(v) else None,
                                         "sd": float(v.std(ddof=1)) if len(v) > 1 else None, "n": int(len(v))}
    return out


def top_muscles(summ: dict, muscles: list[str], quantity: str, phase: str, n: int = 5) -> list[tuple[str, float, float | None]]:
    """The n muscles with the largest mean contribution (m s^-2) in `quantity` over `phase`: (name, mean, sd)."""
    rows = [(m, s["mean"], s["sd"]) for m, s in summ[phase][quantity].items() if m in muscles and s["mean"] is not None]
    return sorted(rows, key=lambda r: -r[1])[:n]


def frame_table(mc):
    """One row per frame and muscle (pandas): time, computed, repetition, phase, the muscle's force, activation and
    contributions, and the frame's torques, reserves, other contributions, COM acceleration and closure residual."""
    import pandas as pd

    p, t, m = mc.pivot, len(mc.time), len(mc.muscles)
    c = p.contributions
    rep = lambda v: np.repeat(np.where(mc.computed, v, np.nan), m)  # noqa: E731
    cols = {"frame": np.repeat(np.arange(t), m), "time": np.repeat(mc.time, m), "computed": np.repeat(mc.computed, m),
            "repetition": np.repeat(mc.repetitions.repetition, m), "phase": np.repeat(mc.repetitions.phase, m),
            "muscle": np.tile(np.array(mc.muscles, dtype=object), t), "force": p.forces.reshape(-1),
            "activation": mc.activations.reshape(-1), "support": c.muscles[:, 1].reshape(-1),
            "progression": c.muscles[:, 0].reshape(-1)}
    for j, name in enumerate(p.coordinates):
        cols[f"torque_{name}"] = rep(p.torques[:, j])
    for name, v in others(p).items():
        key = name.replace(" ", "_")
        cols[f"{key}_support"], cols[f"{key}_progression"] = rep(v[:, 1]), rep(v[:, 0])
    cols["com_acceleration_support"] = rep(c.com_acceleration[:, 1])
    cols["com_acceleration_progression"] = rep(c.com_acceleration[:, 0])
    cols["closure_residual"] = rep(c.closure_residual)
    return pd.DataFrame(cols)


def _chain_json(mc, chain) -> dict:
    k = mc.computed
    c = chain.contributions
    contributions = {}
    for q in QUANTITIES:
        r = _ROW[q]
        d = {m: _list(c.muscles[:, r, i], k) for i, m in enumerate(mc.muscles)}
        d.update({n: _list(v[:, r], k) for n, v in others(chain).items()})
        contributions[q] = d
    out = {
        "coordinates": {n: _list(chain.q[:, j]) for j, n in enumerate(chain.coordinates)},
        "velocities": {n: _list(chain.qdot[:, j]) for j, n in enumerate(chain.coordinates)},
        "accelerations": {n: _list(chain.qddot[:, j]) for j, n in enumerate(chain.coordinates)},
        "torques": {n: _list(chain.torques[:, j], k) for j, n in enumerate(chain.coordinates)},
        "forces": {m: _list(chain.forces[:, i], k) for i, m in enumerate(mc.muscles)},
        "reserves": {chain.coordinates[a]: _list(chain.reserves[:, j], k) for j, a in enumerate(chain.actuated)},
        "contributions": contributions,
        "groups": {q: {g: _list(v, k) for g, v in group_sums(c.muscles[:, _ROW[q]], mc.muscles).items()} for q in QUANTITIES},
        "com_acceleration": {q: _list(c.com_acceleration[:, _ROW[q]], k) for q in QUANTITIES},
        "closure_residual": _list(c.closure_residual, k),
    }
    if chain.floor is not None:
        fr = chain.floor
        out["floor"] = {"moment": _list(fr.moment, k), "cop_x": _list(fr.cop[:, 0], k),
                        "cop_along_foot": _list(fr.cop_along_foot, k),
                        "cop_on_foot": [bool(v) if ok else None for v, ok in zip(fr.on_foot, k)]}
    return out


def as_json(mc, model_name: str = "") -> dict:
    """The `explorer contributions --json` object (module docstring; docs/contributions.md lists the keys)."""
    sm = mc.pivot.result.compiled.sagittal.mapping
    rises = rise_means(mc)
    out = {"trial": mc.trial.name, "model": model_name, "forces_source": mc.forces_source,
           "options": {"pivot": mc.pivot.result.options.pivot, "bilateral": mc.sides == 2.0},
           "units": {"coordinates": "rad", "velocities": "rad/s", "accelerations": "rad/s^2", "torques": "N m",
                     "forces": "N", "reserves": "N m", "contributions": "m/s^2"},
           "opensim_coordinates": dict(zip(("theta1", "theta2", "theta3", "pelvic_tilt"),
                                           (sm.coordinates[0], sm.coordinates[1], sm.coordinates[2], sm.coordinates[4]))),
           "notes": list(mc.notes), "time": _list(mc.time), "computed": [bool(v) for v in mc.computed],
           "repetition": [int(v) for v in mc.repetitions.repetition], "phase": [str(v) for v in mc.repetitions.phase]}
    out.update(_chain_json(mc, mc.pivot))
    out["activations"] = {m: _list(mc.activations[:, i], mc.computed) for i, m in enumerate(mc.muscles)}
    out["reserve_use"] = reserve_use(mc)
    out["repetitions"] = rises
    out["summary"] = summary(rises)
    out["welded_foot"] = _chain_json(mc, mc.welded)
    return out


def rise_curves(mc, names: list[str], points: int = 101, chain=None) -> np.ndarray:
    """(K, 2, C, P) the contributions of `names` (muscles, groups, or gravity / velocity / floor / reserve ...)
    over each rise, seat-off to standing time-normalised: rows support, progression (m s^-2)."""
    chain = chain or mc.pivot
    c = chain.contributions
    groups = {q: group_sums(c.muscles[:, _ROW[q]], mc.muscles) for q in QUANTITIES}
    rest = others(chain)
    series = np.empty((len(mc.time), 2, len(names)))
    for j, name in enumerate(names):
        for r, q in enumerate(QUANTITIES):
            if name in mc.muscles:
                v = c.muscles[:, _ROW[q], mc.muscles.index(name)]
            elif name in groups[q]:
                v = groups[q][name]
            else:
                v = rest[name][:, _ROW[q]]
            series[:, r, j] = np.where(mc.computed, v, np.nan)
    reps = mc.repetitions
    if not reps.count:
        return np.zeros((0, 2, len(names), points))
    start, end = reps.events[:, EVENTS.index("seat_off")], reps.events[:, EVENTS.index("standing")]
    # interpolated where both neighbours are known (a zero weight on an unknown frame keeps it known)
    values = normalise(np.nan_to_num(series), mc.time, start, end, points)
    unknown = normalise(np.isnan(series).astype(float), mc.time, start, end, points) > 1e-12
    return np.where(unknown, np.nan, values).transpose(0, 2, 3, 1)


# The chart's default curves: the muscles the sit-to-stand literature names (Caruthers et al. 2016; the paper's
# Figure 4), and gravity.
DEFAULT_CURVES = ("gluteus maximus", "vasti", "hamstrings", "rect_fem_r", "gastrocnemius", "soleus_r", "gravity")


def default_curves(mc) -> list[str]:
    """DEFAULT_CURVES as this model names them (a group with members in it, a muscle under its own name)."""
    groups = groups_for(mc.muscles)
    out = []
    for name in DEFAULT_CURVES:
        own = name if name in groups or name == "gravity" else model_muscle(name, mc.muscles)
        if own is not None:
            out.append(own)
    return out


def rise_peaks(mc, names: list[str], chain=None) -> dict[str, dict[str, np.ndarray]]:
    """{name: {"force", "support", "progression": (K,)}}: per rise, the largest value over its computed frames,
    seat-off to standing, of each muscle's or group's force (N, members summed) and contributions (m s^-2)."""
    chain = chain or mc.pivot
    c = chain.contributions
    groups = groups_for(mc.muscles)
    out = {}
    for name in names:
        idx = [mc.muscles.index(m) for m in groups.get(name, [name])]
        series = {"force": np.nansum(chain.forces[:, idx], axis=1),
                  "support": np.nansum(c.muscles[:, 1, idx], axis=1), "progression": np.nansum(c.muscles[:, 0, idx], axis=1)}
        out[name] = {}
        for key, v in series.items():
            peaks = []
            for k in range(1, mc.repetitions.count + 1):
                f = np.flatnonzero((mc.repetitions.repetition == k) & mc.computed)
                peaks.append(float(v[f].max()) if len(f) else np.nan)
            out[name][key] = np.array(peaks)
    return out
