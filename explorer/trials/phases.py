"""Sit-to-stand repetitions and their phases from kinematics alone (no chair or floor force).

The phases are Schenkman et al. (1990), "Whole-body movements during rising to standing from
sitting", Phys Ther 70:638-648: I flexion momentum (onset of trunk flexion to seat-off), II momentum
transfer (seat-off to maximum ankle dorsiflexion), III extension (to the end of hip extension), then
standing. Each event from the sagittal angles, low-pass filtered (zero-lag Butterworth, 6 Hz):

- rise: the knee extends through KNEE_MID_DEG after a seated rest: the knee flexed beyond
  SEATED_KNEE_DEG and still (|knee velocity| < REST_SPEED_DEG_S) for REST_S, or from the first frame,
  with the whole-body COM at or behind the rear SEATED_COM_FOOT_FRACTION of the foot, where feet alone
  could not hold it. The sit-downs between rises are knee flexions and are ignored. A squat's bottom
  keeps the COM over the feet: no rise, not a sit-to-stand.
- seat-off: the peak of hip flexion before the hip extends. With chair force plates, trunk forward
  rotation and hip flexion are the only kinematic variables that peak at or before seat-off; all others
  peak after it (Hirschfeld, Thorsteinsdottir & Olsson 1999, J Neurophysiol 82:3021-3029). While
  seated the thigh rests on the seat: the hip can stop flexing and extend only as the buttocks lift.
  docs/readme-notes/trials.md shows it against the pelvis starting to rise in the real trial.
- onset: the start of the forward trunk rotation that leads into seat-off (trunk inclination = pelvic
  tilt + lumbar extension = theta0 + ... + theta3), the first frame at 5 % of that rotation's peak speed.
- momentum-transfer end: the maximum ankle dorsiflexion after seat-off (Schenkman).
- standing: the hip stops extending (hip extension velocity back to zero; Schenkman's end of extension).

Chair contact: before seat-off the chair carries part of the weight, but the potentials assume the feet
are the only contact. `chair_contact` marks every frame before a rise's seat-off and every seated
frame between rises (knee flexed beyond SEATED_KNEE_DEG outside seat-off..standing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.dynamics.posture import opensim_angles
from explorer.errors import InputError

EVENTS = ("onset", "seat_off", "momentum_transfer_end", "standing")
PHASES = ("flexion momentum", "momentum transfer", "extension")
OUTSIDE, SEATED = "none", "seated"  # the phase of a frame outside a rise; seated (chair contact) between rises
CUTOFF_HZ = 6.0
SEATED_KNEE_DEG = 60.0
KNEE_MID_DEG = 45.0
STANDING_KNEE_DEG = 30.0  # the knee must reach this after a rise: the person stood up
REST_S = 0.2
REST_SPEED_DEG_S = 20.0
ONSET_FRACTION = 0.05
# A body balanced on its feet keeps its COM inside the foot; a seated one need not. A rest is seated when
# the COM comes nearer the heel than this fraction of heel-to-toe length, or behind it. Measured on the
# bundled recordings (the rests' nearest approach to the heel): the squats never nearer than 24 % of the
# foot in gait2354 but 11 % in LaiUhlrich2022 and its scaled form (arms and trunk put the COM further
# back); the real sit-to-stand rests reach at most 2 % in front of the heel (smartphone video, gait2354),
# most lie behind it. 7 % lies between the two.
SEATED_COM_FOOT_FRACTION = 0.07


@dataclass(frozen=True)
class Repetitions:
    """The rises of one trial. `events` (K, 4) are frame indices in EVENTS order."""

    time: np.ndarray  # (T,) s
    events: np.ndarray  # (K, 4) int
    repetition: np.ndarray  # (T,) int: 1..K within onset..standing of a rise, 0 elsewhere
    phase: np.ndarray  # (T,) str: one of PHASES; SEATED or OUTSIDE outside a rise
    chair_contact: np.ndarray  # (T,) bool
    sit_to_stand: bool  # False: no rise from a seated rest (a squat, walking, standing still)

    @property
    def count(self) -> int:
        return len(self.events)

    def times(self) -> np.ndarray:
        """(K, 4) event times in the trial's time base (s)."""
        return self.time[self.events] if self.count else np.zeros((0, 4))

    def as_dicts(self) -> list[dict]:
        return [dict(zip(EVENTS, map(float, row))) for row in self.times()]


def rate_hz(time: np.ndarray) -> float:
    """Frames per second from the median frame interval."""
    t = np.asarray(time, float)
    return float(f"{1.0 / np.median(np.diff(t)):.6g}") if len(t) > 1 else float("nan")


def smooth(x: np.ndarray, rate: float, cutoff_hz: float = CUTOFF_HZ) -> np.ndarray:
    """Zero-lag 2nd-order Butterworth low-pass along axis 0 (unchanged where the trial is too short
    or sampled too slowly to filter)."""
    from scipy.signal import butter, filtfilt

    x = np.asarray(x, float)
    wn = cutoff_hz / (rate / 2.0) if np.isfinite(rate) and rate > 0 else np.inf
    if wn >= 0.95 or len(x) < 10:
        return x.copy()
    b, a = butter(2, wn)
    return filtfilt(b, a, x, axis=0)


def sagittal_kinematics(postures: np.ndarray) -> dict[str, np.ndarray]:
    """(T, 5) postures (degrees) -> the angles the events are read from, each (T,) degrees:
    knee flexion, hip flexion, ankle dorsiflexion, trunk inclination (negative = leaning forward)."""
    ankle, knee, hip, lumbar, pelvis = opensim_angles(postures).T
    return {"knee_flexion": -knee, "hip_flexion": hip, "ankle_dorsiflexion": ankle, "trunk": pelvis + lumbar}


def _runs(mask: np.ndarray) -> np.ndarray:
    """(R, 2) [start, stop) of each run of True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.flatnonzero(np.diff(m.astype(np.int8)))
    return d.reshape(-1, 2)


def _run_around(mask: np.ndarray, i: int) -> tuple[int, int]:
    """(first, last) frame of the run of True in `mask` that contains frame i (i, i if mask[i] is False)."""
    if not mask[i]:
        return i, i
    off_before = np.flatnonzero(~mask[:i])
    off_after = np.flatnonzero(~mask[i:])
    return (off_before[-1] + 1 if len(off_before) else 0), (i + off_after[0] - 1 if len(off_after) else len(mask) - 1)


def com_over_foot(result) -> np.ndarray:
    """(T,) where the whole-body COM lies along the foot, as a fraction of heel-to-toe length from the
    heel: 0 above the heel, 1 above the toe, negative behind the heel (from an `evaluate` Result)."""
    heel, toe = result.planar.heel[:, 0], result.planar.toe[:, 0]
    return (result.com[:, 0] - heel) / (toe - heel)


def find_repetitions(time, postures, com_along_foot) -> Repetitions:
    """The rises in a trial of (T,) times (s) and (T, 5) postures (degrees), with their phase events.
    `com_along_foot` (T,) (from `com_over_foot(result)`) tells a seated rest from a squat's bottom."""
    time = np.asarray(time, float)
    n = len(time)
    if len(postures) != n or len(com_along_foot) != n:
        raise InputError(f"find_repetitions: {n} times, {len(postures)} postures, {len(com_along_foot)} COM positions")
    rate = rate_hz(time)
    k = {name: smooth(v, rate) for name, v in sagittal_kinematics(postures).items()}
    vel = {name: np.gradient(v, time) if n > 1 else np.zeros(n) for name, v in k.items()}
    knee, knee_v, hip_v = k["knee_flexion"], vel["knee_flexion"], vel["hip_flexion"]
    seated = knee > SEATED_KNEE_DEG
    rests = _seated_rests(seated & (np.abs(knee_v) < REST_SPEED_DEG_S), rate, com_along_foot)
    # Knee extensions through the midpoint: frames i with knee[i] >= mid > knee[i + 1].
    crossings = np.flatnonzero((knee[:-1] >= KNEE_MID_DEG) & (knee[1:] < KNEE_MID_DEG))
    events = []
    last = -1  # the last frame of the previous rise
    for c in crossings:
        before = rests[(rests[:, 0] < c) & (rests[:, 1] - 1 > last)]
        if c <= last or not len(before):
            continue  # no seated rest since the last rise: a squat's turn, not a rise from a chair
        rest_end = before[-1, 1] - 1
        seg = seated[rest_end:c + 1]
        if seg[int(np.argmax(~seg)):].any():
            continue  # the knee left the seat and came back before this extension
        after = np.flatnonzero(knee[c + 1:] > SEATED_KNEE_DEG)
        stop = c + 1 + after[0] if len(after) else n  # the next sit-down (or the end)
        if knee[c:stop].min() > STANDING_KNEE_DEG:
            continue  # did not stand up
        peak = rest_end + int(np.argmin(hip_v[rest_end:stop]))  # fastest hip extension
        moving = hip_v < ONSET_FRACTION * hip_v[peak]  # extending at more than 5 % of that speed
        first, final = _run_around(moving, peak)
        seat_off, standing = max(first - 1, 0), min(final + 1, n - 1)
        window = k["ankle_dorsiflexion"][seat_off + 1:max(peak, seat_off + 1) + 1]
        mt_end = min(seat_off + 1 + int(np.argmax(window)), n - 1)
        onset = _trunk_flexion_onset(vel["trunk"], seat_off, lower=last + 1)
        events.append((onset, seat_off, mt_end, standing))
        last = max(standing, c)
    ev = np.array(events, dtype=int).reshape(-1, 4)
    return _label(time, ev, seated)


def _seated_rests(still: np.ndarray, rate: float, com_along_foot) -> np.ndarray:
    """(R, 2) [start, stop) runs of a still, flexed knee lasting REST_S (or from the first frame) in
    which the COM comes within SEATED_COM_FOOT_FRACTION of the heel or behind it."""
    runs = _runs(still)
    frames = max(int(round(REST_S * rate)), 2) if np.isfinite(rate) else 2
    keep = (runs[:, 1] - runs[:, 0] >= frames) | (runs[:, 0] == 0)
    c = np.asarray(com_along_foot, float)
    keep &= np.array([c[s:e].min() < SEATED_COM_FOOT_FRACTION for s, e in runs], dtype=bool).reshape(-1)
    return runs[keep]


def _trunk_flexion_onset(trunk_v: np.ndarray, seat_off: int, lower: int) -> int:
    """The first frame of the forward trunk rotation that ends at (or just before) seat-off at which the
    forward speed reaches ONSET_FRACTION of that rotation's peak."""
    end = seat_off
    if trunk_v[end] >= 0:  # the trunk already turned back before seat-off: go back to its flexion
        end = _run_around(trunk_v >= 0, end)[0] - 1
    if end < lower or trunk_v[end] >= 0:
        return max(lower, min(seat_off, end))
    start = max(_run_around(trunk_v < 0, end)[0], lower)
    speed = -trunk_v[start:end + 1]
    return start + int(np.argmax(speed >= ONSET_FRACTION * speed.max()))


def _label(time: np.ndarray, events: np.ndarray, seated: np.ndarray) -> Repetitions:
    n = len(time)
    rep = np.zeros(n, int)
    phase = np.full(n, OUTSIDE, dtype=object)
    rising = np.zeros(n, bool)  # seat-off .. standing: off the chair
    for j, (onset, seat_off, mt_end, standing) in enumerate(events, 1):
        rep[onset:standing + 1] = j
        phase[onset:seat_off] = PHASES[0]
        phase[seat_off:mt_end + 1] = PHASES[1]
        phase[mt_end + 1:standing + 1] = PHASES[2]
        rising[seat_off:standing + 1] = True
    sit_to_stand = len(events) > 0
    contact = np.zeros(n, bool)
    if sit_to_stand:
        contact = seated & ~rising
        for onset, seat_off, _, _ in events:
            contact[onset:seat_off] = True
        phase[contact & (rep == 0)] = SEATED
    return Repetitions(time, events, rep, phase, contact, sit_to_stand)


def normalise(values: np.ndarray, time: np.ndarray, start: np.ndarray, end: np.ndarray, points: int = 101) -> np.ndarray:
    """Time normalisation: (T, ...) values sampled at 0..100 % of each [start_k, end_k] frame span
    (linear interpolation in time) -> (K, points, ...)."""
    values = np.asarray(values, float)
    time = np.asarray(time, float)
    start, end = np.asarray(start, int), np.asarray(end, int)
    frac = np.linspace(0.0, 1.0, points)
    t = time[start, None] + frac[None] * (time[end] - time[start])[:, None]  # (K, P)
    idx = np.clip(np.searchsorted(time, t, side="right") - 1, 0, len(time) - 2)  # left neighbour
    w = (t - time[idx]) / (time[idx + 1] - time[idx])
    w = w.reshape(w.shape + (1,) * (values.ndim - 1))
    return (1 - w) * values[idx] + w * values[idx + 1]
