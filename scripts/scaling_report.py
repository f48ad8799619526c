"""Write docs/scaling.md: what scaling changes in the potentials, one thing at a time, with the numbers
of the example OpenCap session (its scaled LaiUhlrich2022 against the generic one).

    python scripts/scaling_report.py [--out docs/scaling.md]

Every number is computed here; tests/analyses/test_scaling.py keeps the committed file current.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import explorer
from explorer.analyses import levers
from explorer.analyses.scaling import body_factors, one_at_a_time
from explorer.analyses.subject import compare_to_generic, generic_model_of, total_mass
from explorer.dynamics.grid import momentum_transfer_grid
from explorer.dynamics.posture import INITIAL_POSTURE
from explorer.osim.loading import ASSETS
from explorer.trials import trial as tr

ROOT = Path(__file__).resolve().parents[1]
SESSION = ASSETS / "sessions" / "OpenCapData_example"
MODEL = SESSION / "OpenSimData" / "Model" / "LaiUhlrich2022_scaled.osim"
TRIAL = SESSION / "OpenSimData" / "Kinematics" / "STS1.mot"
BODIES = ("pelvis", "femur_r", "tibia_r", "calcn_r", "torso")


def _pct(v) -> str:
    return "–" if not np.isfinite(v) else f"{v:+.1f} %"


def segment_lengths(model) -> np.ndarray:
    """|AK| (shank), |KH| (thigh) and hip to HAT COM (m) at the paper's initial posture."""
    r = explorer.evaluate(model, [INITIAL_POSTURE])
    a, k, h = r.planar.joints[0, 1:4]
    return np.array([np.linalg.norm(k - a), np.linalg.norm(h - k), np.linalg.norm(r.planar.link_com[0, 3] - h)])


def lever_ratios(cmp, members) -> np.ndarray:
    """(C,) each lever muscle's (group-averaged) support, subject / generic - 1 in %, of the means over the
    postures."""
    out = []
    for ms in members:
        idx = [cmp.muscles.index(m) for m in ms]
        s, g = cmp.subject_support[:, idx].mean(1).mean(), cmp.generic_support[:, idx].mean(1).mean()
        out.append(100 * (s / g - 1))
    return np.array(out)


def grid_ratios(cmp) -> np.ndarray:
    """Support, subject / generic - 1 in %, of every muscle at every posture where |generic| > 1e-5."""
    keep = np.abs(cmp.generic_support) > 1e-5
    return 100 * (cmp.subject_support[keep] / cmp.generic_support[keep] - 1)


def report(model_path=MODEL, trial_path=TRIAL) -> str:
    subject = explorer.load_model(model_path)
    match = generic_model_of(subject)
    generic = match.model
    t = tr.load_trial(trial_path, model=subject)
    res = explorer.evaluate(subject, t.postures, paths=False)
    reps = tr.repetitions(t, res)
    seat = t.postures[reps.events[:, 1]]
    grid = momentum_transfer_grid()
    variants = one_at_a_time(subject, generic)
    members = levers.resolve(res.muscles)
    labels = list(levers.LEVER_LABELS)
    ms, mg = total_mass(subject), total_mass(generic)
    k = ms / mg
    ls, lg = segment_lengths(subject), segment_lengths(generic)
    L = ["# What scaling changes in the potentials\n",
         f"Made by `scripts/scaling_report.py` (a test keeps it current) from the example OpenCap session "
         f"(`assets/sessions/OpenCapData_example`): its model `{Path(model_path).name}`, LaiUhlrich2022 scaled by "
         f"OpenSim 4.6's own `Model.scale` (uniformly, to 72 kg), against the generic model of its family, found by "
         f"`explorer.analyses.subject.generic_model_of`: {match.reason}.\n",
         "## The subject against the generic model\n",
         "| | subject | generic | subject / generic |", "|---|---:|---:|---:|",
         f"| total mass (kg) | {ms:.3f} | {mg:.3f} | {k:.4f} |"]
    for name, (a, b, c) in zip(("shank \\|AK\\|", "thigh \\|KH\\|", "hip to HAT COM"), zip(ls, lg, ls / lg)):
        L.append(f"| {name} (m, initial posture) | {a:.4f} | {b:.4f} | {c:.4f} |")
    L += ["", "| body | mass, subject (kg) | mass, generic (kg) | mass ratio | largest principal inertia ratio |",
          "|---|---:|---:|---:|---:|"]
    for b, (fm, fi) in body_factors(subject, generic, BODIES).items():
        L.append(f"| {b} | {subject.bodies[b].mass:.4f} | {generic.bodies[b].mass:.4f} | {fm:.4f} | {fi:.4f} |")
    L += ["",
          "A potential is J M⁻¹ R (per newton). Scale every length by s and every mass by k, so every inertia by "
          "k s², and R (moment arms) and J (COM Jacobian) grow by s while M grows by k s²: the potential changes by "
          f"exactly 1/k whatever s is. Here 1/k − 1 = **{100 * (1 / k - 1):+.2f} %**: the whole scaled model should "
          "change every muscle's potentials by that at every posture, and it does (below), though each part of "
          "scaling on its own does something else.\n",
          "## One thing at a time\n",
          "Models between the two, built in memory from both files (`explorer.analyses.scaling.one_at_a_time`): "
          "the generic model with only the subject's body **masses**, with only its **inertias**, and the subject's "
          "model with the generic masses and inertias, i.e. only its **lengths** (frame offsets, mass centres, path "
          "points, wrap cylinders, joint translations). Each is evaluated beside the generic model at the same "
          "postures (`compare_to_generic`). The numbers are the change in size, subject / generic − 1, of the support "
          "potential (the API's `share` is the difference over |generic|: the same where the support is positive, "
          "of the opposite sign where it is negative).\n",
          f"At the subject's own {len(seat)} seat-off postures of `{Path(trial_path).name}` (the mean support over the "
          "rises; a group is the mean of its members, as in Figure 4):\n",
          "| muscle | support, generic (10⁻³ m s⁻² N⁻¹) | masses only | inertias only | lengths only | all (the subject) |",
          "|---|---:|---:|---:|---:|---:|"]
    cmps = {name: compare_to_generic(v, generic, seat) for name, v in variants.items()}
    ratios = {name: lever_ratios(c, members) for name, c in cmps.items()}
    any_cmp = next(iter(cmps.values()))
    for c, lab in enumerate(labels):
        idx = [any_cmp.muscles.index(m) for m in members[c]]
        g = any_cmp.generic_support[:, idx].mean() * 1e3
        L.append(f"| {lab} | {g:+.3f} | " + " | ".join(_pct(ratios[p][c]) for p in variants) + " |")
    L += ["", f"Every right-side muscle over the paper's {len(grid):,} momentum-transfer postures (Table 1), where "
          "|generic support| > 10⁻⁵ m s⁻² N⁻¹: median and 5–95 % of subject / generic − 1 over muscles and postures:\n",
          "| | masses only | inertias only | lengths only | all (the subject) |", "|---|---:|---:|---:|---:|"]
    grid_cmps = {name: compare_to_generic(v, generic, grid) for name, v in variants.items()}
    grids = {name: grid_ratios(c) for name, c in grid_cmps.items()}
    for what, f in (("median", lambda r: f"{np.median(r):+.2f} %"),
                    ("5–95 %", lambda r: f"{np.percentile(r, 5):+.2f} … {np.percentile(r, 95):+.2f} %")):
        L.append(f"| {what} | " + " | ".join(f(grids[n]) for n in variants) + " |")
    whole = grid_cmps["all (the subject)"]
    keep = np.abs(whole.generic_support) > 1e-5
    dev = np.where(keep, np.abs(whole.subject_support / np.where(keep, whole.generic_support, 1) - 1 / k), 0).max(0) / (1 / k)
    order = np.argsort(-dev)
    worst = ", ".join(f"{whole.muscles[j]} {dev[j]:.1e}" for j in order[:2])
    if all(whole.muscles[j].startswith("gas") for j in order[:2]):
        worst += " (both gastrocnemii wrap over two cylinders)"
    L += ["",
          f"**The whole subject: {100 * (1 / k - 1):+.2f} % for every muscle at every posture.** The largest relative "
          f"deviation from 1/k over the grid: {worst}, and "
          f"{dev[order[2]]:.0e} for every other muscle. OpenSim's uniform scaling changes the potentials by the mass "
          "alone, as the units say.",
          "",
          "**Each part on its own does not.** Masses alone scale every term of M that a mass multiplies (the links' "
          "translational terms and the parallel-axis parts of their lumped inertias) but not the bodies' own "
          "inertias; inertias alone change only those; lengths alone grow R and J by the length factor and the mass "
          "terms of M by its square, the bodies' own inertias staying generic. So each part moves each muscle by "
          "its own amount, which depends on the posture (the ranges above), and only all three together cancel to "
          "1/k. The cancellation needs one factor for every length: a subject scaled segment by segment (OpenCap "
          "scales each segment from its markers; this example is uniform) keeps muscle-specific differences, which "
          "`report` and `trial --generic` show beside the generic model.\n"]
    return "\n".join(L)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "scaling.md")
    ap.add_argument("--model", type=Path, default=MODEL, help="the subject's model (default: the example session's)")
    ap.add_argument("--trial", type=Path, default=TRIAL, help="its sit-to-stand trial (default: the session's STS1.mot)")
    args = ap.parse_args()
    args.out.write_text(report(args.model, args.trial))
    print(args.out)


if __name__ == "__main__":
    main()
