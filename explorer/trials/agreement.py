"""Two recordings of the same movement (motion capture and smartphone video): how far apart are the
muscle potentials they give, and which joint-angle differences make them so.

Repetitions are matched by seat-off time (the recordings share a time base); each matched pair is
time-normalised over the window (momentum transfer by default), and every muscle's support and
progression potential compared point by point: RMS difference (B - A) and Pearson correlation over all
pairs and points. The cause: the potential difference linearised in the joint-angle differences,
dp ~ sum_k (dp/dq_k) dq_k over the OpenSim angles q = ankle, knee, hip, lumbar, pelvic tilt (central
differences midway between A's and B's postures); each angle's share is the RMS of its term, and the linearisation's own
error is reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.dynamics.evaluation import Options, evaluate
from explorer.dynamics.posture import OPENSIM_COLUMNS, opensim_angles, sagittal_angles
from explorer.trials.figure4 import WINDOWS
from explorer.trials.phases import EVENTS, Repetitions, normalise
from explorer.trials.trial import Trial, repetitions

MATCH_TOLERANCE_S = 1.0  # seat-offs further apart than this are different repetitions
STEP_DEG = 0.5  # central-difference step for dp/dq
POINTS = 101
QUANTITIES = ("support", "progression")


@dataclass(frozen=True)
class Comparison:
    window: str
    pairs: np.ndarray  # (K, 2) matched repetition numbers (1-based) in A and B
    seat_off_difference: np.ndarray  # (K,) s, B - A
    unmatched: tuple[list[int], list[int]]  # repetition numbers of A and of B left without a partner
    muscles: list[str]
    rms: np.ndarray  # (2, M) RMS of B - A, support and progression, m s^-2 N^-1
    reference_rms: np.ndarray  # (2, M) RMS of A itself (the scale of the RMS difference)
    r: np.ndarray  # (2, M) Pearson correlation of B with A
    angle_mean_difference: np.ndarray  # (5,) deg, B - A, OPENSIM_COLUMNS order
    angle_rms_difference: np.ndarray  # (5,) deg
    attribution: np.ndarray  # (2, M, 5) RMS of each angle's linear term, m s^-2 N^-1
    linear_residual: np.ndarray  # (2, M) RMS of (B - A) minus the sum of the linear terms

    @property
    def relative_rms(self) -> np.ndarray:
        """(2, M) RMS difference / RMS of A (NaN where A is zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.reference_rms > 0, self.rms / self.reference_rms, np.nan)


def match_repetitions(a: Repetitions, b: Repetitions, tolerance_s: float = MATCH_TOLERANCE_S) -> np.ndarray:
    """(K, 2) 0-based indices of repetitions of `a` and `b` paired one to one by nearest seat-off."""
    ta, tb = a.times()[:, 1], b.times()[:, 1]
    d = np.abs(ta[:, None] - tb[None, :])
    pairs = []
    while d.size and np.isfinite(d).any() and d[np.unravel_index(np.nanargmin(d), d.shape)] <= tolerance_s:
        i, j = np.unravel_index(np.nanargmin(d), d.shape)
        pairs.append((i, j))
        d[i, :], d[:, j] = np.inf, np.inf
    return np.array(sorted(pairs), dtype=int).reshape(-1, 2)


def _pearson(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Column-wise correlation of (P, M) arrays (NaN where either is constant)."""
    x, y = x - x.mean(axis=0), y - y.mean(axis=0)
    den = np.sqrt((x ** 2).sum(axis=0) * (y ** 2).sum(axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, (x * y).sum(axis=0) / den, np.nan)


def _rms(x: np.ndarray, axis=0) -> np.ndarray:
    return np.sqrt(np.mean(x ** 2, axis=axis))


def compare_trials(model, a: Trial, b: Trial, options: Options | None = None, window: str = "momentum transfer",
                   points: int = POINTS) -> Comparison:
    """Recording `b` against the reference `a` over `window` of their matched repetitions."""
    opts = options or Options()
    res_a, res_b = evaluate(model, a.postures, options=opts, paths=False), evaluate(model, b.postures, options=opts, paths=False)
    reps_a, reps_b = repetitions(a, res_a), repetitions(b, res_b)
    pairs = match_repetitions(reps_a, reps_b)
    first, last = (EVENTS.index(e) for e in WINDOWS[window])
    qa = normalise(opensim_angles(a.postures), a.time, reps_a.events[pairs[:, 0], first],
                   reps_a.events[pairs[:, 0], last], points).reshape(-1, 5)
    qb = normalise(opensim_angles(b.postures), b.time, reps_b.events[pairs[:, 1], first],
                   reps_b.events[pairs[:, 1], last], points).reshape(-1, 5)
    n = len(qa)
    # One batch: A, B, and the midway posture with each angle stepped down and up (the gradient at the
    # midpoint makes the linearisation exact to second order).
    mid = (qa + qb) / 2
    steps = np.concatenate([mid + s * STEP_DEG * np.eye(5)[k] for k in range(5) for s in (-1, 1)]) if n else qa
    res = evaluate(model, sagittal_angles(np.concatenate([qa, qb, steps])), options=opts, paths=False)
    pot = res.task_potentials[:, ::-1]  # (., 2, M): support, progression
    pa, pb = pot[:n], pot[n:2 * n]
    stepped = pot[2 * n:].reshape(5, 2, n, 2, -1)  # angle, down/up, point, quantity, muscle
    grad = (stepped[:, 1] - stepped[:, 0]) / (2 * STEP_DEG)  # (5, n, 2, M) per degree
    dq = qb - qa  # (n, 5)
    terms = grad * dq.T[:, :, None, None]  # (5, n, 2, M)
    diff = pb - pa
    m = len(res.muscles)
    empty = np.full((2, m), np.nan)
    return Comparison(
        window=window, pairs=pairs + 1,
        seat_off_difference=reps_b.times()[pairs[:, 1], 1] - reps_a.times()[pairs[:, 0], 1],
        unmatched=([int(i) + 1 for i in range(reps_a.count) if i not in pairs[:, 0]],
                   [int(j) + 1 for j in range(reps_b.count) if j not in pairs[:, 1]]),
        muscles=list(res.muscles),
        rms=_rms(diff) if n else empty, reference_rms=_rms(pa) if n else empty,
        r=np.stack([_pearson(pa[:, q], pb[:, q]) for q in range(2)]) if n else empty,
        angle_mean_difference=dq.mean(axis=0) if n else np.full(5, np.nan),
        angle_rms_difference=_rms(dq) if n else np.full(5, np.nan),
        attribution=_rms(terms, axis=1).transpose(1, 2, 0) if n else np.full((2, m, 5), np.nan),
        linear_residual=_rms(diff - terms.sum(axis=0)) if n else empty,
    )


def as_dict(c: Comparison, name_a: str, name_b: str) -> dict:
    """JSON-ready: the pairs, per-muscle agreement and the angle differences."""
    def num(v):
        return None if not np.isfinite(v) else float(v)

    muscles = []
    for j, name in enumerate(c.muscles):
        row = {"muscle": name}
        for q, qn in enumerate(QUANTITIES):
            row[qn] = {"rms_difference": num(c.rms[q, j]), "relative_rms": num(c.relative_rms[q, j]),
                       "correlation": num(c.r[q, j]), "linear_residual": num(c.linear_residual[q, j]),
                       "angle_contributions": {k: num(v) for k, v in zip(OPENSIM_COLUMNS, c.attribution[q, j])},
                       "main_cause": _main_cause(c, q, j)}
        muscles.append(row)
    return {
        "a": name_a, "b": name_b, "window": c.window, "units": "m s^-2 N^-1; angles deg; times s",
        "pairs": [{"a": int(i), "b": int(k), "seat_off_difference": float(d)} for (i, k), d in zip(c.pairs, c.seat_off_difference)],
        "unmatched": {"a": c.unmatched[0], "b": c.unmatched[1]},
        "angles": {k: {"mean_difference": num(m), "rms_difference": num(r)}
                   for k, m, r in zip(OPENSIM_COLUMNS, c.angle_mean_difference, c.angle_rms_difference)},
        "muscles": muscles,
    }


def _main_cause(c: Comparison, q: int, j: int) -> str | None:
    a = c.attribution[q, j]
    return OPENSIM_COLUMNS[int(np.argmax(a))] if np.isfinite(a).all() and a.max() > 0 else None


def report_lines(c: Comparison, name_a: str, name_b: str) -> list[str]:
    """A readable table: pairs, angle differences, then every muscle by support agreement."""
    out = [f"B = {name_b} against A = {name_a}, over {c.window}",
           f"matched repetitions (A-B): {', '.join(f'{i}-{k}' for i, k in c.pairs) or 'none'}; "
           f"seat-off B - A: {', '.join(f'{d:+.2f}' for d in c.seat_off_difference)} s"]
    if c.unmatched[0] or c.unmatched[1]:
        out.append(f"unmatched: A {c.unmatched[0]}, B {c.unmatched[1]}")
    out.append("joint angles B - A (deg): " + ", ".join(
        f"{k} {m:+.1f} (RMS {r:.1f})" for k, m, r in zip(OPENSIM_COLUMNS, c.angle_mean_difference, c.angle_rms_difference)))
    out.append(f"{'muscle':14s}{'support r':>10s}{'RMS':>8s}{'rel':>7s}{'cause':>12s}"
               f"{'progr. r':>10s}{'RMS':>8s}{'rel':>7s}{'cause':>12s}   (RMS 1e-3 m s^-2 N^-1; rel = RMS / RMS of A)")
    order = np.argsort(-np.nan_to_num(c.r[0], nan=-2))
    for j in order:
        cells = []
        for q in range(2):
            cells.append(f"{c.r[q, j]:10.2f}{1e3 * c.rms[q, j]:8.3f}{c.relative_rms[q, j]:7.2f}{_main_cause(c, q, j) or '-':>12s}")
        out.append(f"{c.muscles[j]:14s}" + "".join(cells))
    return out
