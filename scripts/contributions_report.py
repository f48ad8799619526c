#!/usr/bin/env python
"""docs/contributions.md: what each muscle did in the bundled real sit-to-stand recordings (forces and contributions,
mean +- SD over the rises) beside Caruthers et al. 2016's young adults, and how it is computed. Every number is
computed here; only the published values (CARUTHERS) are typed in. tests/trials/test_contribution_report.py
checks that the page is this script's output.

    python scripts/contributions_report.py [--out docs/contributions.md]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import explorer  # noqa: E402
import explorer.trials.trial  # noqa: E402, F401
from explorer.analyses.groups import model_muscle  # noqa: E402
from explorer.dynamics.evaluation import Options  # noqa: E402
from explorer.osim.loading import ASSETS  # noqa: E402
from explorer.trials import contribution_report as cr  # noqa: E402
from explorer.trials.session import read_session  # noqa: E402

TRIALS = ASSETS / "trials"
# (label, model, trial file or (session folder, trial name))
RECORDINGS = (
    ("motion capture, gait2354", "gait2354", TRIALS / "opencap_sts_mocap.mot"),
    ("motion capture, LaiUhlrich2022 (50 Hz)", "LaiUhlrich2022", TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot"),
    ("smartphone video (OpenCap mono), gait2354", "gait2354", TRIALS / "opencap_sts_video_mono.mot"),
    ("smartphone video (WHAM), gait2354", "gait2354", TRIALS / "opencap_sts_video_wham.mot"),
    ("OpenCap session STS1, its scaled LaiUhlrich2022", None, (ASSETS / "sessions" / "OpenCapData_example", "STS1.mot")),
)
# Caruthers, Thompson, Chaudhari, Schmitt, Best, Saul, Siston (2016), J Biomech: young adults, 3D model, static
# optimization and IAA with force plates (as the issue quotes them).
CARUTHERS = {"gluteus maximus force (N)": (2009, 277), "gluteus maximus progression (m/s²)": (0.62, 0.18),
             "soleus support (m/s²)": (2.56, 0.74)}
MEANS = ("gluteus maximus", "vasti", "hamstrings", "rect_fem_r", "gastrocnemius", "soleus_r")



def closure(residual: float) -> str:
    """The closure residual as a bound: below 1e-10 m/s² it is round-off, whose last digit moves with the order of
    the arithmetic (a compiled loop, a BLAS thread count); the page states the bound, a test keeps the page current."""
    return "< 1e-10" if residual < 1e-10 else f"{residual:.0e}"

def recordings():
    for label, model_name, what in RECORDINGS:
        if model_name is None:
            s = read_session(what[0])
            yield label, s.model, s.trials[s.trial_files.index(what[1])]
        else:
            model = explorer.load_model(model_name)
            yield label, model, explorer.trials.trial.load_trial(what, model=model)


def pm(v, digits) -> str:
    v = np.asarray(v, float)
    v = v[np.isfinite(v)]
    if not len(v):
        return "–"
    sd = f" ± {v.std(ddof=1):.{digits}f}" if len(v) > 1 else ""
    return f"{v.mean():+.{digits}f}{sd}" if digits else f"{v.mean():.0f}{sd}"


def tables() -> list[str]:
    head = ["| recording | legs | rises | GMax peak force (N) | GMax peak progression (m/s²) | soleus peak support "
            "(m/s²) | vasti peak support (m/s²) | closure max (m/s²) | reserve peak (N m) |",
            "|---|---|---|---|---|---|---|---|---|",
            "| **Caruthers et al. 2016, young adults** (3D, force plates) | two | – | "
            f"{CARUTHERS['gluteus maximus force (N)'][0]} ± {CARUTHERS['gluteus maximus force (N)'][1]} | "
            f"+{CARUTHERS['gluteus maximus progression (m/s²)'][0]:.2f} ± {CARUTHERS['gluteus maximus progression (m/s²)'][1]:.2f} | "
            f"+{CARUTHERS['soleus support (m/s²)'][0]:.2f} ± {CARUTHERS['soleus support (m/s²)'][1]:.2f} | – | – | – |"]
    means = ["| recording | legs | phase | " + " | ".join(m.removesuffix("_r") for m in MEANS) + " |",
             "|---|---|---|" + "---|" * len(MEANS)]
    for label, model, trial in recordings():
        for bilateral in (False, True):
            mc = explorer.muscle_contributions(model, trial, Options(bilateral=bilateral))
            soleus = model_muscle("soleus_r", mc.muscles)
            peaks = cr.rise_peaks(mc, ["gluteus maximus", "vasti", soleus])
            k = mc.computed
            legs = "two" if bilateral else "one"
            reserve = np.abs(np.nan_to_num(mc.pivot.reserves[k])).max()
            head.append(f"| {label} | {legs} | {mc.repetitions.count} | {pm(peaks['gluteus maximus']['force'], 0)} | "
                        f"{pm(peaks['gluteus maximus']['progression'], 2)} | {pm(peaks[soleus]['support'], 2)} | "
                        f"{pm(peaks['vasti']['support'], 2)} | {closure(np.nanmax(mc.pivot.contributions.closure_residual[k]))} | "
                        f"{reserve:.1f} |")
            if label.startswith("motion capture, gait2354"):
                summ = cr.summary(cr.rise_means(mc))
                for phase in cr.SUMMARY_PHASES:
                    for q in cr.QUANTITIES:
                        cells = []
                        for m in MEANS:
                            s = summ[phase][q].get(model_muscle(m, mc.muscles) or m)
                            cells.append("–" if s is None or s["mean"] is None else
                                         f"{s['mean']:+.2f}" + (f" ± {s['sd']:.2f}" if s["sd"] is not None else ""))
                        means.append(f"| {label} | {legs} | {phase}, {q} | " + " | ".join(cells) + " |")
    return head, means


PAGE = """# What each muscle did: forces and contributions from a recording

The potentials say what a muscle *could* do per newton. Along a recording, `explorer contributions` says what each
muscle *did*: its force, and its contribution to lifting the body (support) and moving it forward (progression),
from the kinematics alone, without force plates, in well under a second.

```text
explorer contributions TRIAL [--model M | --session DIR] [--bilateral] [--pivot B|C|T] [--json] [--out F.csv]
                       [--figure F.png|svg|pdf] [--forces F.sto] [--exponent P] [--grf GRF.mot] [--muscles NAME ...]
                       [--animation F.gif|mp4 [--colour "support contribution"|"progression contribution"|"muscle force"]
                        [--muscle NAME]]
```

```bash
explorer contributions assets/trials/opencap_sts_mocap.mot --figure contributions.png
explorer contributions assets/trials/opencap_sts_mocap.mot --animation rises.gif --colour "muscle force"
explorer contributions STS1 --session assets/sessions/OpenCapData_example --bilateral --json
explorer contributions assets/trials/subject01_walk1_ik.mot --model assets/osim/subject01_simbody.osim --forces assets/forces/subject01_walk1_CMC_Actuation_force.sto
```

In Python, `mc = explorer.muscle_contributions(model, "STS1.mot")` returns arrays (`mc.pivot.forces` (T, M) N,
`mc.pivot.contributions.muscles` (T, 2, M) m/s², ...) and `explorer.contributions_table(mc)` a DataFrame. In the
GUI, **Trial › What each muscle did**: *Compute forces and contributions*, then *Colour muscles by* a contribution or
the force, the chart over the rises, the frame's numbers, exports, and *Forces from a file*; under such a colouring,
**Export › Trial animation** draws the recording frame by frame coloured by what each muscle did, as `--animation`
does (on a scale fixed over the trial; grey where not computed).

![Trial › What each muscle did at 1440×900: the muscles coloured by their support contribution during the first rise's momentum transfer (the vasti red), the summary with the closure and the reserves, the chart over the rises](contributions.png)

(`python scripts/screenshot_explorer.py` makes it.)

## How it is computed

1. **Kinematics.** The sagittal angles θ0..θ3 and pelvic tilt, low-pass filtered as the phase detection filters them
   (zero-lag 2nd-order Butterworth at 6 Hz), then differentiated twice in time (central differences): q, q̇, q̈ of
   the chain. A recording of fewer than 10 frames, under 20 frames per second, or with a gap (an interval over three
   times the median) is refused in one line naming it.
2. **Inverse dynamics** of the 4-link chain (`explorer/dynamics/inverse_dynamics.py`):
   τ = M(q) q̈ + c(q, q̇) + g(q), with c = Σᵢ mᵢ Jvᵢᵀ (J̇vᵢ q̇) the Coriolis and centrifugal terms and
   g = −Σᵢ mᵢ Jvᵢᵀ g⃗ gravity's. The chain's shape is the one at each frame (the HAT rigid at that frame's lumbar
   angle, as in the potentials).
3. **Which frames.** Before seat-off the chair carries an unknown part of the weight, so only seat-off to standing of
   each rise is computed; every other frame is marked *not computed* (`computed` false, `null` in the JSON). A
   trial that is not a sit-to-stand is computed on its right-foot stance frames when a GRF file marks them
   (`--grf`), else on every frame (right for a squat on both feet; not for walking).
4. **The floor.** Joint 0, the foot on the floor at the pivot (B, C or T), is moved by no muscle. Its τ₀ is the
   floor's moment on the foot about the pivot, reported per frame as the floor's (`floor.moment`), never as a
   muscle's or a hidden reserve, with the centre of pressure it implies: the point on the sole line where the floor's
   force F = m (a_COM − g⃗) gives that moment (`floor.cop_x`, `cop_along_foot` 0 at the heel and 1 at the toe,
   `cop_on_foot`). In the contributions the floor's moment is one more generalised force, `floor`, and it is in the
   closure. The **welded-foot chain** (3 DOF on a fixed foot, no floor moment: the floor's constraint holds the foot)
   is computed beside it (`welded_foot` in the JSON).
5. **Static optimization** (`explorer/analyses/static_optimization.py`) on the ankle, knee and hip torques:
   F = a · F_act + F_pas with F_act = F_max f_L(l̃) f_V(ṽ) cos α and F_pas = F_max (f_PE(l̃) + β ṽ) cos α (rigid
   tendon; Thelen 2003's and Millard 2012's curves as OpenSim 4.6 computes them, checked live; Thelen's f_V at full
   activation, as OpenSim's StaticOptimization takes it; β a Millard muscle's fibre damping: OpenSim's default 0.1 where the file has none, 0 below 0.001; and, as OpenSim's rigid-tendon Millard muscle holds it, its active force–length curve's minimum value 0 whatever the file says), minimising
   Σ aᵖ + Σ |r/1 N m|ᵖ with 0 ≤ a ≤ 1 and one reserve r per joint, reported frame by frame. p = 2 (the default) is a
   strictly convex QP solved by DAQP through qpsolvers; another p (`--exponent`) by SciPy's SLSQP, warm-started.
   With `--bilateral` both legs carry the torques: each leg's muscle i carries Fᵢ.
6. **Contributions** (`explorer/analyses/contributions.py`): each muscle's = its potential × its force
   (J M⁻¹ Rᵢ Fᵢ), beside gravity's (J M⁻¹ (−g)), the velocity terms' (J M⁻¹ (−c) + J̇ q̇), each reserve's and the
   floor's. Groups sum their members. **Closure**: muscles + reserves + gravity + velocity terms + floor = J q̈ + J̇ q̇,
   the COM acceleration of the recording's own (filtered) kinematics; `closure_residual` is the difference per frame.
   With both legs, each muscle's contribution is that of one leg's muscle and the closure counts it twice.
7. **Forces from elsewhere** (`--forces F.sto`, or an upload in the GUI): StaticOptimization's `*_force.sto` or CMC's
   `*_Actuation_force.sto` for the same trial: the chain's muscles matched by name, the others (left side, trunk),
   the file's reserves and residual actuators named as such and not added; the chain's own reserves are then what
   the file's muscles leave of each torque, so the closure still holds. A file for another model or another time
   range is refused in one line.

### Conventions

Generalised coordinates θ0..θ3 (rad, counter-clockwise seen from the right, θ0 the foot's angle to the floor;
`opensim_coordinates` names the model coordinate each stands for), rates rad/s, accelerations rad/s², torques N m
(θ0's is the floor's), forces N, contributions m/s² (support up, progression forward). The JSON object has `time`,
`computed`, `repetition`, `phase`, `coordinates`, `velocities`, `accelerations`, `torques`, `forces`, `activations`,
`reserves`, `contributions` → `support` / `progression` → each muscle, `gravity`, `velocity`, `floor`,
`reserve theta1..3`; `groups`, `com_acceleration`, `closure_residual`, `floor`, `repetitions` (per rise: its events,
and per phase the mean of each contribution and force), `summary` (mean ± SD over the rises), `welded_foot`, `notes`,
`units`; each per-frame list as long as `time`, `null` where not computed.

## The bundled recordings beside Caruthers et al. 2016

Per rise, the largest value over seat-off to standing, then mean ± SD over the rises (gluteus maximus: its three
parts summed). Caruthers et al.'s young adults as the issue quotes them.

{head}

Phase means of the default recording (mean over each phase's frames, then mean ± SD over the 5 rises, m/s²):

{means}

### Why the numbers differ

- **Sagittal 4-link chain vs a 3D model.** The chain has three muscle-driven joints in one plane; hip abduction,
  rotation and the frontal-plane balance that the gluteus maximus and medius also serve in 3D are not there, and
  the HAT is one rigid body. Static optimization then shares the hip extension torque among all hip extensors by
  their strength: in gait2354 the adductor magnus (a strong hip extensor in the sagittal plane) takes much of it
  (`explorer contributions` names it among the top muscles for support), and the gluteus maximus less.
- **One leg vs two.** By default the chain's single leg carries the whole body (the paper's model): its muscles
  make twice the torque each leg makes. The vasti's peak support about halves with both legs; the gluteus
  maximus's falls far more (in gait2354 from about 1900 N to 150 N), because static optimization recruits it only
  once stronger hip extensors carry a share. The reserves: gait2354's knee reserve (up to 35 N m with one leg,
  where even the vasti at full activation fall short) vanishes with two; LaiUhlrich2022's ankle reserve (up to
  61 N m, in 11 frames just after seat-off) stays, for there the floor's centre of pressure sits at the heel or
  behind it: the feet alone barely hold the body and its dorsiflexors cannot pull it forward enough. The rows marked
  *two* are the like-for-like comparison with a per-leg 3D result; LaiUhlrich2022's muscles (Rajagopal's strengths)
  come closest to Caruthers et al.'s gluteus maximus.
- **No force plates.** The torques come from the kinematics and the chain's inertia alone; the floor's moment is
  what the recording's motion implies. Where the recorded foot rotates (θ0 is not constant in a projected
  recording) the pivot chain's torques include that motion; the welded-foot chain shows what it adds.
- **The recordings.** One person, five rises, from a public OpenCap sample (markers or smartphone video projected on
  the sagittal plane), against a study's group of young adults; the smartphone-video rows show how much the
  kinematics alone change the answer.

## What proves it (tests that can fail)

- Inverse dynamics against a recursive Newton–Euler pass, the Christoffel symbols of M, the COM's finite-difference
  acceleration, a forward simulation driven by the computed torques that recovers the motion, and OpenSim's
  `InverseDynamicsSolver` on the same chain built with OpenSim's API (`tests/dynamics/test_inverse_dynamics*.py`).
- Static optimization against a second solver (quadprog, Goldfarb–Idnani) and the KKT conditions, and the torque
  match R·F + reserves = τ on every frame (`tests/analyses/test_static_optimization.py`,
  `tests/trials/test_muscle_contributions.py`).
- The force-velocity and passive curves against OpenSim 4.6 live (`tests/analyses/test_muscle_curves.py`).
- Closure ≤ 1e-6 m/s² on the bundled recordings, both chains; OpenSim's CMC forces for subject01's walk read and
  used; bad input refused in one line (`tests/trials/`, `tests/cli/test_contributions.py`).
- In the browser, the muscles coloured by contribution along the timeline, down to their pixels
  (`tests/e2e/test_contributions.py`).

Speed: `python scripts/bench_contributions.py` times a whole 13 s recording at 100 Hz from file to contributions on
one core, step by step, beside the paper's 4–6 h per trial.
"""


def page() -> str:
    head, means = tables()
    return PAGE.replace("{head}", "\n".join(head)).replace("{means}", "\n".join(means))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "contributions.md")
    args = ap.parse_args()
    args.out.write_text(page())
    print(args.out)


if __name__ == "__main__":
    main()
