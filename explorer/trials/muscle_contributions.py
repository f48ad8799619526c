"""What each muscle did along a recording: its force and its contribution to the COM's acceleration.

The recipe, from a trial to contributions, without force plates:
1. the sagittal angles, low-pass filtered as the phase detection filters them (phases.smooth, 6 Hz
   zero-lag Butterworth), differentiated twice in time (central differences): q, q', q'' of the chain;
2. the potentials at the filtered postures (`evaluate`), for the chain on its pivot and, beside it, the
   welded-foot chain (3 DOF on a fixed foot);
3. inverse dynamics (dynamics.inverse_dynamics): the joint torques, and on the pivot chain the floor's
   moment at joint 0 with the centre of pressure it implies;
4. static optimization (analyses.static_optimization) on the ankle, knee and hip torques, with the rigid
   tendon's force-length-velocity curves; or the forces of an OpenSim force file (force_file);
5. contributions (analyses.contributions): each muscle's potential times its force, beside gravity's,
   the velocity terms', the reserves' and the floor's, and the closure residual.

Frames computed: where the feet are the only contact, so that the chain's torques follow from its
kinematics. In a sit-to-stand, seat-off to standing of each rise (before seat-off the chair carries an
unknown part of the weight); in a trial with right-foot stance marked from force plates, the stance
frames; in any other trial (a squat), every frame, with a note.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.analyses import static_optimization as so
from explorer.analyses.capacity import fibre_state
from explorer.analyses.contributions import Contributions, contributions
from explorer.analyses.muscle_curves import fiber_damping, force_velocity, passive_force_length
from explorer.dynamics import inverse_dynamics as inv
from explorer.dynamics.evaluation import Options, Result, evaluate
from explorer.dynamics.posture import POSTURE_COLUMNS
from explorer.errors import InputError
from explorer.osim.model import Model
from explorer.trials import phases
from explorer.trials.trial import Trial, load_trial, repetitions

# Too few frames, or too few per second, to differentiate twice after a 6 Hz filter.
MIN_FRAMES = 10
MIN_RATE_HZ = 20.0
GAP_FACTOR = 3.0  # a frame interval over 3 median ones is a gap
CHAIN_COORDINATES = POSTURE_COLUMNS[:4]  # theta0..theta3
RESERVE_NOTE_NM = 1.0  # a reserve above this is named in the notes


@dataclass(frozen=True)
class Chain:
    """One chain's dynamics along the trial (the pivot chain, or the welded-foot chain)."""

    result: Result  # evaluate at the filtered postures
    coordinates: tuple[str, ...]  # the free joints' names (theta0.. or theta1..)
    q: np.ndarray  # (T, n) rad
    qdot: np.ndarray  # (T, n) rad/s
    qddot: np.ndarray  # (T, n) rad/s^2
    torques: np.ndarray  # (T, n) N m, tau = M q'' + c + g (NaN where not computed)
    actuated: np.ndarray  # (J,) indices into the free joints: ankle, knee, hip
    floor: inv.FloorReaction | None  # the pivot chain's floor reaction
    optimization: so.StaticOptimization | None  # None when the forces came from a file
    forces: np.ndarray  # (T, M) N
    reserves: np.ndarray  # (T, J) N m
    contributions: Contributions


@dataclass(frozen=True)
class MuscleContributions:
    trial: Trial
    time: np.ndarray  # (T,) s
    postures: np.ndarray  # (T, 5) the filtered postures (deg)
    computed: np.ndarray  # (T,) bool
    repetitions: phases.Repetitions
    muscles: list[str]
    pivot: Chain
    welded: Chain
    activations: np.ndarray  # (T, M) the pivot chain's (NaN with forces from a file)
    forces_source: str  # "static optimization (p = 2, daqp)" or the force file's name
    sides: float  # 2 with both legs together
    notes: tuple[str, ...]


def check_sampling(time: np.ndarray, where: str) -> None:
    """Refuse a recording too short, too coarse or with a gap for accelerations (one line naming it)."""
    if len(time) < MIN_FRAMES:
        raise InputError(f"{where}: {len(time)} frames: accelerations need at least {MIN_FRAMES}")
    rate = phases.rate_hz(time)
    if rate < MIN_RATE_HZ:
        raise InputError(f"{where}: {rate:g} frames per second: accelerations after a {phases.CUTOFF_HZ:g} Hz filter "
                         f"need at least {MIN_RATE_HZ:g}")
    dt = np.diff(time)
    gaps = np.flatnonzero(dt > GAP_FACTOR * np.median(dt))
    if len(gaps):
        i = gaps[0]
        raise InputError(f"{where}: a gap in time of {dt[i]:g} s after {time[i]:g} s (frames are {np.median(dt):g} s "
                         f"apart elsewhere)")


def joint_motion(time: np.ndarray, postures: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T, 5) postures (deg) -> the filtered postures (deg) and theta0..theta3's rates (rad/s) and
    accelerations (rad/s^2), each (T, 4)."""
    smooth = phases.smooth(postures, phases.rate_hz(time))
    theta = np.radians(smooth[:, :4])
    qdot = np.gradient(theta, time, axis=0)
    return smooth, qdot, np.gradient(qdot, time, axis=0)


def feet_only_frames(trial: Trial, reps: phases.Repetitions) -> tuple[np.ndarray, str]:
    """(T,) the frames whose only contact is the floor under the feet, and a note saying how they were found."""
    if reps.sit_to_stand:
        rising = np.isin(reps.phase, phases.PHASES[1:])
        return rising, f"{reps.count} rises: seat-off to standing computed ({int(rising.sum())} frames)"
    if trial.marked is not None and trial.marked_label == "stance":
        return trial.marked.copy(), (f"not a sit-to-stand: right-foot stance from the force plates computed "
                                     f"({int(trial.marked.sum())} frames)")
    return np.ones(len(trial.time), bool), ("not a sit-to-stand: every frame taken as standing on both feet alone (a squat; "
                                            "for walking, mark the stance with a GRF file)")


def muscle_forces_at_full_activation(model: Model, res: Result, time: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, M) F_act = F_max f_L f_V cos(alpha) and F_pas = F_max (f_PE + beta v~) cos(alpha) (N), rigid tendon, the
    fibre velocity from the fibre length's rate. As OpenSim's StaticOptimization: the active force is full
    activation's (Thelen's force-velocity, which depends on activation, at a = 1), scaled by a; beta is a
    Millard muscle's fiber_damping (0 for Thelen's)."""
    fs = fibre_state(model, res.muscles, res.lengths)
    ms = [model.muscle(m) for m in res.muscles]
    f_max = np.array([m.max_isometric_force for m in ms])
    v_max = np.array([m.parameter("max_contraction_velocity", 10.0) * m.optimal_fiber_length for m in ms])
    velocity = np.gradient(fs.length, time, axis=0) / v_max
    damping = np.array([fiber_damping(m) for m in ms])
    cos = np.cos(fs.pennation)
    f_v = force_velocity(model, res.muscles, velocity)
    f_pe = passive_force_length(model, res.muscles, fs.normalized)
    return f_max * fs.active_force_length * f_v * cos, f_max * (f_pe + damping * velocity) * cos


def _chain(model, res, time, smooth, qdot4, qddot4, computed, sides, exponent, solver, file_forces):
    options = res.options
    free = res.planar.free_joints
    qd, qdd = qdot4[:, free], qddot4[:, free]
    tau = inv.inverse_dynamics(res.planar, qd, qdd)
    tau[~computed] = np.nan
    actuated = np.flatnonzero(free >= 1)
    arms = res.generalized_forces[:, actuated]  # (T, J, M)
    a_com = inv.com_acceleration(res.planar, qd, qdd)
    floor = None if options.welded_foot else inv.floor_reaction(res.planar, tau[:, 0], a_com)
    if file_forces is None:
        f_act, f_pas = muscle_forces_at_full_activation(model, res, time)
        opt = so.static_optimization(arms, f_act, f_pas, tau[:, actuated], computed, sides, exponent, solver=solver)
        forces, reserves = opt.forces, opt.reserves
    else:  # the file's muscles; what they leave of each torque is the chain's reserve
        opt, forces = None, np.where(computed[:, None], file_forces, np.nan)
        reserves = tau[:, actuated] - sides * np.einsum("njm,nm->nj", arms, np.nan_to_num(forces))
    c = contributions(res, forces, reserves, None if floor is None else np.nan_to_num(tau[:, 0]), qd, qdd, actuated, sides)
    names = tuple(CHAIN_COORDINATES[j] for j in free)
    return Chain(res, names, np.radians(smooth[:, free]), qd, qdd, tau, actuated, floor, opt, forces, reserves, c)


def muscle_contributions(model: Model, trial: Trial | str | Path, options: Options | None = None, exponent: float = 2.0,
                         forces=None, solver: str = so.DEFAULT_SOLVER) -> MuscleContributions:
    """Forces, activations and contributions of every right-side muscle of `model` along `trial` (see the module
    docstring). `options`: pivot and bilateral posture (both legs sharing the torques); the welded-foot chain
    is computed beside the pivot chain whatever `options.welded_foot` says. `forces`: an OpenSim force file
    (StaticOptimization's *_force.sto, CMC's *_Actuation_force.sto; a path or a force_file.ForceFile) used in
    place of static optimization. `trial`: a Trial, or a recording's path (read with the model's coordinates and signs).

        mc = explorer.muscle_contributions(explorer.load_model(), "STS1.mot")
        mc.pivot.forces, mc.pivot.contributions.muscles   # (T, M) N, (T, 2, M) m s^-2
        explorer.contributions_table(mc)                  # pandas, one row per frame and muscle
    """
    if not isinstance(trial, Trial):
        trial = load_trial(trial, model=model)
    opts = options or Options()
    check_sampling(trial.time, trial.name)
    smooth, qdot, qddot = joint_motion(trial.time, trial.postures)
    pivot_opts = Options(opts.pivot, opts.bilateral, False)
    probe = evaluate(model, smooth, options=pivot_opts)  # the pivot chain's; its COM tells a seated rest
    reps = repetitions(trial, probe)
    computed, how = feet_only_frames(trial, reps)
    notes = [how]
    file_forces, source = None, f"static optimization (p = {exponent:g}, {solver if exponent == 2 else 'SLSQP'})"
    if forces is not None:
        from explorer.trials import force_file as ff

        read = forces if isinstance(forces, ff.ForceFile) else ff.read_force_file(forces)
        matched = ff.match_forces(read, model, probe.muscles)
        sampled = ff.forces_at(matched, trial.time, trial.name)
        file_forces, source = sampled.forces, read.name
        computed = computed & sampled.covered
        notes += [*matched.notes, sampled.note, f"{read.name}: its muscles' forces are used; its own reserves and "
                  "residuals are not: the chain's reserves are what those muscles leave of each torque"]
        if not computed.any():
            raise InputError(f"{read.name}: covers none of {trial.name}'s computed frames "
                             f"({trial.time[0]:g} to {trial.time[-1]:g} s)")
    sides = 2.0 if opts.bilateral else 1.0
    welded = evaluate(model, smooth, options=Options(opts.pivot, opts.bilateral, True))
    chains = [_chain(model, r, trial.time, smooth, qdot, qddot, computed, sides, exponent, solver, file_forces)
              for r in (probe, welded)]
    pivot = chains[0]
    activations = pivot.optimization.activations if pivot.optimization is not None else np.full_like(pivot.forces, np.nan)
    peak = np.abs(np.nan_to_num(pivot.reserves[computed])).max(axis=1, initial=0.0)
    if (peak > RESERVE_NOTE_NM).any():
        notes.append(f"reserves above {RESERVE_NOTE_NM:g} N m in {int((peak > RESERVE_NOTE_NM).sum())} frames (peak "
                     f"{peak.max():.1f} N m): the muscles could not produce those torques alone")
    return MuscleContributions(trial, trial.time, smooth, computed, reps, list(probe.muscles), pivot, chains[1],
                               activations, source, sides, tuple(notes))
