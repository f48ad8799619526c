"""A subject report's content: the subject (mass, height, model and its generic family), each trial's
rises and phases, Figure 4 for the subject beside the generic model, the paper's two levers at the
subject's own seat-off postures, and what each muscle did over the rises (trials.muscle_contributions
with the subject's model: forces by static optimization, contributions from seat-off to standing).
Numbers only; figures.report_pages draws them (PDF, HTML).

Each trial is read with the subject's model (its coordinates and signs), and the generic model is
evaluated at the very same postures: what differs between the two curves is the scaling alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.analyses import levers as lv
from explorer.analyses.groups import PARTITION
from explorer.analyses.subject import GenericMatch, generic_model_of, total_mass
from explorer.dynamics.evaluation import Options, evaluate
from explorer.errors import InputError
from explorer.osim.model import Model
from explorer.trials import contribution_report as cr
from explorer.trials import figure4 as f4
from explorer.trials import trial as tr
from explorer.trials.muscle_contributions import RESERVE_NOTE_NM, MuscleContributions, muscle_contributions

# Figure 4's curves in the report: the paper's Figure 4 muscles and the lever muscles' vasti and soleus.
REPORT_MUSCLES = f4.DEFAULT_MUSCLES
TOP_N = 3  # the contributions page's top muscles and groups per phase and quantity
JOINTS = {"theta1": "ankle", "theta2": "knee", "theta3": "hip"}  # the chain's actuated coordinates


@dataclass(frozen=True)
class ContributionsReport:
    """What each muscle did over a sit-to-stand trial's rises (m s^-2; forces N, reserves N m)."""

    mc: MuscleContributions  # the whole computation (the chart draws its curves)
    summary: dict  # contribution_report.summary of the rises: {phase: {quantity: {name: {mean, sd, n}}}}
    top: dict  # {(phase, quantity): {"muscles": [(name, mean, sd)], "groups": [...]}}, TOP_N each, largest first
    reserve_peaks: dict  # {"ankle" | "knee" | "hip": the peak |reserve| over the computed frames}
    reserve_frames: dict  # {joint: computed frames where its reserve exceeds RESERVE_NOTE_NM}
    closure_max: float  # the closure residual's max over the computed frames
    cop_on_foot_pct: float  # % of the computed frames whose floor centre of pressure lies between heel and toe
    computed: int  # frames computed (seat-off to standing of each rise)


@dataclass(frozen=True)
class TrialReport:
    name: str  # the file's stem
    file: str  # the file's name
    frames: int
    rate_hz: float
    sit_to_stand: bool
    rises: np.ndarray  # (K, 4) event times (s): onset, seat-off, momentum-transfer end, standing
    seat_off: np.ndarray  # (K, 5) the posture at each seat-off (deg)
    figure4: f4.Figure4 | None  # the subject over the rise
    figure4_generic: f4.Figure4 | None  # the generic model at the same postures
    levers: lv.LeverEffects | None  # at the seat-off postures, subject
    levers_generic: lv.LeverEffects | None  # the same postures, generic model
    notes: tuple[str, ...] = ()
    contributions: ContributionsReport | None = None  # a sit-to-stand's; None otherwise
    contributions_note: str = ""  # why there is none


@dataclass(frozen=True)
class SubjectReport:
    session: str
    model_file: str
    model_name: str
    mass_kg: float  # the model's total mass
    metadata_mass_kg: float | None
    height_m: float | None
    generic: GenericMatch
    generic_mass_kg: float | None
    trials: list[TrialReport]
    options: Options
    notes: tuple[str, ...] = ()  # the session's: trials left out, columns ignored, ...


def contributions_report(model: Model, trial: tr.Trial, options: Options | None = None) -> ContributionsReport:
    """`model`'s muscles over `trial`'s rises (the pivot chain; options' pivot and bilateral posture)."""
    o = options or Options()
    mc = muscle_contributions(model, trial, Options(o.pivot, o.bilateral))
    summ = cr.summary(cr.rise_means(mc))
    groups = [g for g in PARTITION if g in summ[cr.SUMMARY_PHASES[0]][cr.QUANTITIES[0]]]  # non-overlapping
    top = {(ph, q): {"muscles": cr.top_muscles(summ, mc.muscles, q, ph, TOP_N),
                     "groups": cr.top_muscles(summ, groups, q, ph, TOP_N)}
           for ph in cr.SUMMARY_PHASES for q in cr.QUANTITIES}
    k, p = mc.computed, mc.pivot
    reserves = np.abs(p.reserves[k])
    joints = [JOINTS.get(p.coordinates[a], p.coordinates[a]) for a in p.actuated]
    peaks = {n: float(np.nanmax(reserves[:, j], initial=0.0)) for j, n in enumerate(joints)}
    over = {n: int((np.nan_to_num(reserves[:, j]) > RESERVE_NOTE_NM).sum()) for j, n in enumerate(joints)}
    return ContributionsReport(mc, summ, top, peaks, over,
                               float(np.nanmax(np.abs(p.contributions.closure_residual[k]), initial=0.0)),
                               float(100.0 * p.floor.on_foot[k].mean()) if k.any() else float("nan"), int(k.sum()))


def trial_report(model: Model, generic: Model | None, trial: tr.Trial, file: str, options: Options,
                 notes=()) -> TrialReport:
    res = evaluate(model, trial.postures, options=options, paths=False)
    reps = tr.repetitions(trial, res)
    fig, fig_g, lev, lev_g, con, why = None, None, None, None, None, "not a sit-to-stand"
    seat = trial.postures[reps.events[:, 1]] if reps.count else np.zeros((0, 5))
    if reps.count:
        fig = f4.figure4(res, reps, REPORT_MUSCLES, "rise")
        lev = lv.lever_effects(model, seat, options)
        if generic is not None:
            res_g = evaluate(generic, trial.postures, options=options, paths=False)
            fig_g = f4.figure4(res_g, reps, REPORT_MUSCLES, "rise")  # the subject's rises, the generic's potentials
            lev_g = lv.lever_effects(generic, seat, options)
        try:
            con, why = contributions_report(model, trial, options), ""
        except InputError as e:  # a recording too short or too coarse for accelerations: said, not fatal
            why = str(e)
        if con is not None and not con.mc.repetitions.count:
            con, why = None, "no rise found on the filtered angles"
    return TrialReport(trial.name, file, len(trial.time), trial.rate_hz, reps.sit_to_stand, reps.times(), seat,
                       fig, fig_g, lev, lev_g, tuple(notes), con, why)


def build_report(model: Model, trials: list[tuple[str, tr.Trial, tuple]], session: str, model_file: str,
                 height_m: float | None = None, metadata_mass_kg: float | None = None,
                 options: Options | None = None, notes=()) -> SubjectReport:
    """The report of a subject's `model` over `trials` [(file name, Trial read with the model, notes)]."""
    options = options or Options()
    match = generic_model_of(model)
    generic = None if match.same else match.model
    sections = [trial_report(model, generic, t, file, options, notes) for file, t, notes in trials]
    return SubjectReport(session, model_file, model.name, total_mass(model), metadata_mass_kg, height_m, match,
                         None if match.model is None else total_mass(match.model), sections, options, tuple(notes))


def session_report(path: str | Path, options: Options | None = None) -> SubjectReport:
    """The report of an OpenCap session folder or zip (trials.session.read_session)."""
    from explorer.trials.session import read_session

    s = read_session(path)
    trials = [(Path(f).name, t, tuple(getattr(t, "notes", ()))) for f, t in zip(s.trial_files, s.trials)]
    mass = s.metadata.get("mass_kg") if isinstance(s.metadata, dict) else None
    return build_report(s.model, trials, s.name, s.model_file, s.height_m,
                        float(mass) if isinstance(mass, (int, float)) and not isinstance(mass, bool) else None,
                        options, s.notes)


def lever_rows(t: TrialReport) -> list[dict]:
    """Per lever muscle: support at seat-off and each lever's change, mean over the rises (subject, and
    the generic's where there is one), m s^-2 N^-1, and the mean change in % of |mean support|."""
    rows = []
    if t.levers is None:
        return rows
    d_f, _ = t.levers.change("feet")
    d_t, _ = t.levers.change("tilt")
    for c, label in enumerate(t.levers.labels):
        base = float(t.levers.base[:, c].mean())
        row = {"muscle": label, "support": base,
               "feet_change": float(d_f[:, c].mean()), "feet_pct": _pct(d_f[:, c].mean(), base),
               "tilt_change": float(d_t[:, c].mean()), "tilt_pct": _pct(d_t[:, c].mean(), base),
               "paper_feet": lv.PAPER_TABLE2.get(label, (None, None))[0],
               "paper_tilt": lv.PAPER_TABLE2.get(label, (None, None))[1]}
        if t.levers_generic is not None:
            g = t.levers_generic
            row.update(generic_support=float(g.base[:, c].mean()),
                       generic_feet_change=float(g.change("feet")[0][:, c].mean()),
                       generic_tilt_change=float(g.change("tilt")[0][:, c].mean()))
        rows.append(row)
    return rows


def _pct(change: float, base: float) -> float | None:
    """The mean change in % of the mean support's magnitude (None where that is ~0)."""
    return float(100.0 * change / abs(base)) if abs(base) > 1e-9 else None
