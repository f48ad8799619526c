"""`explorer contributions TRIAL`: what each muscle did along a recording (forces, activations, contributions,
reserves, the floor's moment, the closure residual), from its kinematics alone or from an OpenSim force file.

JSON: the object of explorer.trials.contribution_report.as_json (keys in docs/contributions.md); notes
one a line on stderr; the summary on stdout names the top muscles for support and progression.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

from explorer.analyses.quantities import BY_TRIAL_NAME
from explorer.cli.arguments import _add_model_options, _check_folder, _positive, load_model
from explorer.cli.session import print_notes
from explorer.dynamics.evaluation import Options
from explorer.errors import InputError


def add_parser(sub) -> argparse.ArgumentParser:
    cc = sub.add_parser("contributions", help="what each muscle did along a recording: forces (static optimization "
                        "or a force file), contributions to support and progression, reserves, closure")
    cc.add_argument("trial", type=Path, metavar="TRIAL", help=".mot/.sto coordinates or .csv of sagittal angles; "
                    "with --session, one of its trials by file name")
    cc.add_argument("--session", type=Path, metavar="DIR", help="an OpenCap session (folder or .zip): its model, "
                    "and TRIAL among its trials")
    cc.add_argument("--forces", type=Path, metavar="F.sto", help="an OpenSim force file (StaticOptimization's "
                    "*_force.sto, CMC's *_Actuation_force.sto) used instead of static optimization")
    cc.add_argument("--grf", type=Path, metavar="GRF.mot", help="ground reaction forces: a trial that is not a "
                    "sit-to-stand is computed on its right-foot stance frames")
    cc.add_argument("--exponent", type=_positive(float, "an exponent"), default=2.0, metavar="P",
                    help="static optimization minimises the sum of activations^P (default 2)")
    cc.add_argument("--json", action="store_true", help="print the whole result as JSON")
    cc.add_argument("--out", type=Path, metavar="F.csv", help="per frame and muscle: force, activation, contributions, "
                    "torques, reserves, closure residual")
    cc.add_argument("--figure", type=Path, action="append", default=[], metavar="F.png|svg|pdf",
                    help="the contributions chart over the rises, mean +- SD (repeatable)")
    cc.add_argument("--muscles", nargs="+", metavar="NAME", help="the chart's muscles or groups (default: gluteus "
                    "maximus, vasti, hamstrings, rectus femoris, gastrocnemius, soleus, and gravity)")
    cc.add_argument("--animation", type=Path, action="append", default=[], metavar="F.gif|mp4",
                    help="the recording drawn frame by frame as the sagittal figure, each muscle coloured by what it "
                    "did (--colour), on a scale fixed over the trial (repeatable; MP4 needs PyAV)")
    cc.add_argument("--colour", choices=COLOURS, default=COLOURS[0],
                    help="the animation's colouring (default: support contribution)")
    cc.add_argument("--muscle", metavar="NAME", help="the animation's highlighted muscle (default: rectus femoris)")
    _add_model_options(cc)
    return cc


COLOURS = tuple(BY_TRIAL_NAME)  # "support contribution", "progression contribution", "muscle force"


def _trial_and_model(args):
    from explorer.trials import trial as tr

    if args.session is None:
        model = load_model(args.model)
        return tr.load_trial(args.trial, args.grf, model=model), model
    if args.model is not None or args.grf is not None:
        raise InputError("contributions: --session brings its own model and trials: no --model or --grf with it")
    from explorer.trials.session import read_session

    s = read_session(args.session)
    print_notes(s.notes)
    wanted = args.trial.name
    for name, t in zip(s.trial_files, s.trials):
        if wanted in (name, Path(name).stem):
            return t, s.model
    raise InputError(f"{args.session}: no trial {wanted!r} (it has {', '.join(s.trial_files) or 'none'})")


def cmd_contributions(args) -> None:
    from explorer.figures import contributions_figure as cf
    from explorer.trials import contribution_report as cr
    from explorer.trials.muscle_contributions import muscle_contributions

    if args.welded_foot:
        raise InputError("contributions: the welded-foot chain is always computed beside the pivot chain; "
                         "drop --welded-foot")
    if args.out is not None:
        if args.out.suffix.lower() != ".csv":
            raise InputError(f"--out {args.out}: use a .csv file name")
        _check_folder(args.out)
    for path in args.figure:
        if path.suffix.lower() not in cf.FORMATS:
            raise InputError(f"--figure {path}: use a .png, .svg or .pdf file name")
        _check_folder(path, "--figure")
    for path in args.animation:
        if path.suffix.lower().lstrip(".") not in ("gif", "mp4"):
            raise InputError(f"--animation {path}: use a .gif or .mp4 file name")
        if path.suffix.lower() == ".mp4" and importlib.util.find_spec("av") is None:
            raise InputError(f"--animation {path}: MP4 needs PyAV: pip install 'explorer[video]' (GIF works without it)")
        _check_folder(path, "--animation")
    t, model = _trial_and_model(args)
    print_notes(t.notes)
    selected = _highlighted(args.muscle, model) if args.animation else None
    start = time.perf_counter()
    mc = muscle_contributions(model, t, Options(args.pivot, args.bilateral), args.exponent, args.forces)
    elapsed = time.perf_counter() - start
    names = _chart_names(mc, args.muscles) if args.muscles else None
    print_notes(mc.notes)
    log = sys.stderr if args.json else sys.stdout
    if args.json:
        json.dump(cr.as_json(mc, model.name), sys.stdout, allow_nan=False)
        print()
    else:
        for line in summary_lines(mc, elapsed):
            print(line)
    if args.out is not None:
        cr.frame_table(mc).to_csv(args.out, index=False)
        print(f"{args.out}: {len(mc.time)} frames x {len(mc.muscles)} muscles, {int(mc.computed.sum())} computed", file=log)
    for path in args.figure:
        cf.export(mc, path, names, title=f"{t.name}: contributions ({model.name})")
        print(f"{path}: contributions over {mc.repetitions.count} rises", file=log)
    for path in args.animation:
        path.write_bytes(animation(model, mc, args, selected, path.suffix.lower().lstrip(".")))
        print(f"{path}: {len(mc.time)} frames coloured by {args.colour}", file=log)


def _highlighted(name, model) -> str:
    from explorer.analyses.groups import default_muscle, model_muscle
    from explorer.cli.arguments import unknown_name
    from explorer.dynamics.evaluation import right_side_muscles

    muscles = list(right_side_muscles(model))
    if name is None:
        return default_muscle(muscles)
    own = model_muscle(name, muscles) or model_muscle(f"{name}_r", muscles)
    if own is None:
        raise unknown_name("--muscle", name, f"a right-side muscle of {model.name}", muscles)
    return own


def animation(model, mc, args, selected, fmt) -> bytes:
    """The recording as `fmt` ("gif" or "mp4"), each muscle coloured by --colour at each frame (as the explorer's
    Trial animation under that colouring)."""
    from explorer.dynamics.evaluation import evaluate
    from explorer.figures import animation as an
    from explorer.figures import outlines

    q = BY_TRIAL_NAME[args.colour]
    res = evaluate(model, mc.trial.postures, options=Options(args.pivot, args.bilateral), paths=True)
    values, limit = an.trial_colours(q, contributions=mc)
    outliner = outlines.Outliner(outlines.model_meshes(model, res.bodies), an.ROTATION_STEP)
    return an.trial_animation(res, outliner, values, limit, selected, q.label, q.unit, q.scale, mc.trial.time,
                              mc.trial.name, fmt)


def _chart_names(mc, wanted) -> list[str]:
    import difflib

    from explorer.analyses.groups import groups_for, model_muscle

    groups, out = groups_for(mc.muscles), []
    others = ("gravity", "velocity", "floor")
    for name in wanted:
        own = name if name in groups or name in others else (model_muscle(name, mc.muscles)
                                                             or model_muscle(f"{name}_r", mc.muscles))
        if own is None:
            near = difflib.get_close_matches(name, [*mc.muscles, *groups, *others], n=3, cutoff=0.5)
            hint = f" (nearest: {', '.join(near)})" if near else ""
            raise InputError(f"--muscles {name!r}: neither a muscle of this model, a group with members in it, "
                             f"nor gravity / velocity / floor{hint}")
        out.append(own)
    return out


def summary_lines(mc, elapsed_s: float) -> list[str]:
    """The terminal summary: what was computed, the closure and reserves, the top muscles per phase."""
    import numpy as np

    from explorer.trials import contribution_report as cr

    k = mc.computed
    c = mc.pivot.contributions
    lines = [f"{mc.trial.name}: {len(mc.time)} frames, {int(k.sum())} computed ({mc.repetitions.count} rises); "
             f"forces from {mc.forces_source}; {elapsed_s:.2f} s",
             f"closure residual: max {np.nanmax(c.closure_residual[k]):.2e} m/s^2 over the computed frames"
             if k.any() else "closure residual: no frame computed"]
    if k.any():
        use = cr.reserve_use(mc)
        lines.append("reserves (peak; frames over 1 N m; integral): " + ", ".join(
            f"{name} ({cr.JOINTS[name]}) {u['peak_nm']:.1f} N m; {u['frames_over_threshold']}; {u['integral_nm_s']:.2f} N m s"
            for name, u in use.items()))
        fr = mc.pivot.floor
        lines.append(f"floor: centre of pressure between heel and toe in {100 * fr.on_foot[k].mean():.0f} % of the "
                     f"computed frames (peak moment {np.nanmax(np.abs(fr.moment[k])):.0f} N m)")
    if not mc.repetitions.count:
        return lines
    summ = cr.summary(cr.rise_means(mc))
    for phase in cr.SUMMARY_PHASES:
        for q in cr.QUANTITIES:
            top = cr.top_muscles(summ, mc.muscles, q, phase, 3)
            lines.append(f"{phase}, {q}: " + ", ".join(
                f"{m} {mean:+.2f}" + (f" \u00b1 {sd:.2f}" if sd is not None else "") for m, mean, sd in top) + " m/s^2")
    return lines
