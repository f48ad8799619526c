"""`trial` and `compare-trials`: a recording frame by frame (its rises, phases, Figure 4), and two recordings
of one movement against each other."""

from __future__ import annotations

import json
import math
import sys

from explorer.cli.arguments import _check_folder, check_muscles, load_model
from explorer.cli.generic import add_table_columns, trial_generic
from explorer.cli.session import print_notes
from explorer.dynamics.evaluation import Options, evaluate
from explorer.errors import InputError


def cmd_trial(args) -> None:
    import time

    from explorer.trials import figure4 as f4
    from explorer.trials import trial as tr

    if args.json and not args.phases:
        raise InputError("trial: --json goes with --phases")
    if args.out is None and not args.phases and not args.figure4:
        raise InputError("trial: give --out FILE.csv, --phases and/or --figure4 FILE")
    if args.out is not None and args.out.suffix.lower() != ".csv":
        raise InputError(f"{args.out}: use a .csv file name")
    if args.out is not None:
        _check_folder(args.out)
    for path in args.figure4:
        if not path.parent.exists():
            raise InputError(f"--figure4 {path}: its folder {str(path.parent)!r} does not exist")
        if path.suffix.lower() not in (".png", ".svg", ".csv"):
            raise InputError(f"{path}: use a .png, .svg or .csv file name for --figure4")
    model = load_model(args.model)
    if args.muscles:
        from explorer.analyses.groups import groups_for
        from explorer.dynamics.evaluation import right_side_muscles

        muscles = list(right_side_muscles(model))
        check_muscles("--muscles", args.muscles, muscles, groups_for(muscles))
    t = tr.load_trial(args.file, args.grf, args.threshold, model)  # with the model's own coordinates and signs
    print_notes(t.notes)
    start = time.perf_counter()
    res = evaluate(model, t.postures, options=Options(args.pivot, args.bilateral, args.welded_foot), paths=False)
    elapsed = time.perf_counter() - start
    reps = tr.repetitions(t, res)
    fig4 = f4.figure4(res, reps, args.muscles or f4.DEFAULT_MUSCLES, args.window) if args.figure4 else None
    cmp, overlay = None, None
    if args.generic:
        match, res_g, cmp = trial_generic(model, res, res.options)
        if fig4 is not None:  # the subject's rises, the generic model's potentials at the same postures
            overlay = {f"generic ({match.family})": f4.figure4(res_g, reps, args.muscles or f4.DEFAULT_MUSCLES, args.window)}
    if args.phases:
        _print_phases(args, t, reps)
    if args.out is not None:
        table = tr.trial_table(t, res, reps)
        (add_table_columns(table, cmp) if cmp is not None else table).to_csv(args.out, index=False)
        marked = f", {int(t.marked.sum())} {t.marked_label} frames" if t.marked is not None else ""
        print(f"{args.out}: {len(t.time)} frames x {len(res.muscles)} muscles{marked}, {reps.count} repetitions, "
              f"{int(reps.chair_contact.sum())} chair-contact frames; computed in {elapsed * 1e3:.1f} ms",
              file=sys.stderr if args.json else sys.stdout)
    for path in args.figure4:
        f4.export(fig4, path, title=f"{t.name}: {args.window}", overlay=overlay, name="subject" if overlay else "")
        print(f"{path}: Figure 4 over {reps.count} repetitions ({args.window})", file=sys.stderr if args.json else sys.stdout)


def _print_phases(args, t, reps) -> None:
    from explorer.trials.phases import EVENTS

    if args.json:
        rate = t.rate_hz if math.isfinite(t.rate_hz) else None  # one frame: no rate
        json.dump({"file": str(args.file), "frames": len(t.time), "rate_hz": rate, "sit_to_stand": reps.sit_to_stand,
                   "repetitions": reps.as_dicts(), "chair_contact_frames": int(reps.chair_contact.sum())}, sys.stdout, indent=1)
        print()
        return
    print(f"{args.file}: {len(t.time)} frames at {t.rate_hz:.4g} Hz, {t.time[0]:g} to {t.time[-1]:g} s"
          if len(t.time) > 1 else f"{args.file}: 1 frame at {t.time[0]:g} s")
    if not reps.sit_to_stand:
        print("no rise from a seated rest: not a sit-to-stand (no repetitions)")
        return
    print(f"{'rep':>3s}" + "".join(f"{e.replace('_', ' '):>23s}" for e in EVENTS) + "   (s)")
    for k, row in enumerate(reps.times(), 1):
        print(f"{k:3d}" + "".join(f"{v:23.2f}" for v in row))
    print(f"chair contact (before seat-off, and seated between rises): {int(reps.chair_contact.sum())} frames")


def cmd_compare_trials(args) -> None:
    from explorer.trials import agreement
    from explorer.trials import trial as tr

    if args.figure4 is not None and args.figure4.suffix.lower() not in (".png", ".svg", ".csv"):
        raise InputError(f"{args.figure4}: use a .png, .svg or .csv file name for --figure4")
    if args.figure4 is not None and not args.figure4.parent.exists():
        raise InputError(f"--figure4 {args.figure4}: its folder {str(args.figure4.parent)!r} does not exist")
    model = load_model(args.model)
    a, b = tr.load_trial(args.a, model=model), tr.load_trial(args.b, model=model)
    print_notes(a.notes + b.notes)
    opts = Options(args.pivot, args.bilateral, args.welded_foot)
    cmp = agreement.compare_trials(model, a, b, options=opts)
    if args.figure4 is not None:
        from explorer.trials import figure4 as f4

        figs = []
        for t in (a, b):
            res = evaluate(model, t.postures, options=opts, paths=False)
            figs.append(f4.figure4(res, tr.repetitions(t, res), window=args.window))
        f4.export(figs[0], args.figure4, f"A {a.name}, B {b.name}: {args.window}", overlay={"B": figs[1]}, name="A")
        print(f"{args.figure4}: Figure 4 of both recordings ({args.window})", file=sys.stderr if args.json else sys.stdout)
    if args.json:
        json.dump(agreement.as_dict(cmp, str(args.a), str(args.b)), sys.stdout, indent=1)
        print()
        return
    for line in agreement.report_lines(cmp, str(args.a), str(args.b)):
        print(line)
