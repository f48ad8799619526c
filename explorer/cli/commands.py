"""Command line: `python -m explorer serve | evaluate | grid | trial | compare-trials | compare | search | check3d | explain
| bench | session | report`.

Bad input (a missing or malformed file, an unknown model, a NaN or non-numeric angle) ends with a
one-line error on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from pathlib import Path

import numpy as np

from explorer.cli.generic import (add_generic_option, add_report_parser, add_table_columns, cmd_report, evaluate_generic,
                                   generic_for, generic_json, print_generic_table, trial_generic)
from explorer.cli.session import add_parser as add_session_parser, cmd_session, print_notes
from explorer.errors import InputError, ModelError
from explorer.dynamics.evaluation import Options, Result, evaluate
from explorer.osim.loading import load_model
from explorer.paths.muscles import MOMENT_ARM_COORDINATES
from explorer.dynamics.posture import MAX_ANGLE_DEG, OPENSIM_COLUMNS, POSTURE_COLUMNS

EXIT_BAD_INPUT = 2


# What argparse should read as a negative number, not an option: -20, -1e3, -.5, -inf, -nan.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*(e[-+]?\d+)?|\.\d+(e[-+]?\d+)?|inf(inity)?|nan)$", re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        # argparse's own pattern misses -1e3 and -inf, so `--theta3 -inf` read as a missing value
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message):  # argparse's own errors: one line, status 2
        raise InputError(message)


def _angle(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number (degrees)") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite angle (degrees)")
    if abs(v) > MAX_ANGLE_DEG:
        raise argparse.ArgumentTypeError(f"{text!r} is beyond +-{MAX_ANGLE_DEG:g} degrees")
    return v


def _positive(kind, unit: str):
    """An argparse type: a finite number > 0 of `kind` (int or float)."""
    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a {'whole ' if kind is int else ''}number ({unit})") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{text!r}: use a number of {unit} greater than 0")
        return v
    return parse


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", default=None, help="gait2354 (default), gait2392, LaiUhlrich2022, or a path to an .osim file")
    p.add_argument("--pivot", choices=["B", "C", "T"], default="B", help="joint 0 at B (default), heel C or toe T")
    p.add_argument("--bilateral", action="store_true", help="both legs move together (leg masses doubled)")
    p.add_argument("--welded-foot", action="store_true", help="no joint 0: a 3-DOF chain on a fixed foot")


def _strength(text: str) -> tuple[str, float]:
    name, sep, value = text.rpartition("=")
    try:
        factor = float(value)
    except ValueError:
        factor = math.nan
    if not sep or not name or not math.isfinite(factor):
        raise argparse.ArgumentTypeError(f"{text!r}: use NAME=FACTOR, e.g. quadriceps=0.6")
    return name, factor


def _add_strength_option(p: argparse.ArgumentParser) -> None:
    p.add_argument("--strength", type=_strength, action="append", default=[], metavar="NAME=FACTOR",
                   help="scale a muscle's or group's F_max, e.g. quadriceps=0.6 (repeatable)")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="python -m explorer", description="Muscle potentials of the 4-link sit-to-stand model.")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    ev = sub.add_parser("evaluate", help="potentials at one or many postures")
    for name in ("theta1", "theta2", "theta3"):
        ev.add_argument(f"--{name}", type=_angle, metavar="DEG")
    ev.add_argument("--theta0", type=_angle, default=0.0, metavar="DEG", help="foot angle (default 0, foot flat)")
    ev.add_argument("--pelvis-tilt", type=_angle, metavar="DEG", help="pelvic tilt, positive = posterior")
    ev.add_argument("--postures", type=Path, metavar="FILE.json", help="a JSON list of [theta1, theta2, theta3, pelvic_tilt]")
    ev.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ev.add_argument("--capacity", action="store_true", help="also each muscle's maximum contribution (m s^-2) and the polygon")
    _add_strength_option(ev)
    _add_model_options(ev)
    add_generic_option(ev)

    cp = sub.add_parser("compare", help="posture A against posture B: every muscle's change in potential and capacity")
    cp.add_argument("--a", type=_angle, nargs=4, required=True, metavar=("T1", "T2", "T3", "TILT"))
    cp.add_argument("--b", type=_angle, nargs=4, required=True, metavar=("T1", "T2", "T3", "TILT"))
    cp.add_argument("--json", action="store_true")
    _add_strength_option(cp)
    _add_model_options(cp)

    se = sub.add_parser("search", help="the grid postures that maximise a muscle group's support (capacity)")
    se.add_argument("--muscles", nargs="+", required=True, metavar="NAME", help="muscles or groups, e.g. 'gluteus maximus'")
    se.add_argument("--quantity", default="support capacity", help="support | progression | support capacity | progression capacity")
    se.add_argument("--top", type=int, default=10)
    se.add_argument("--json", action="store_true")
    _add_strength_option(se)
    _add_model_options(se)

    c3 = sub.add_parser("check3d", help="the 2D potentials beside the full 3D OpenSim model's (needs opensim)")
    for name in ("theta1", "theta2", "theta3"):
        c3.add_argument(f"--{name}", type=_angle, required=True, metavar="DEG")
    c3.add_argument("--pelvis-tilt", type=_angle, required=True, metavar="DEG")
    c3.add_argument("--model", default=None)
    c3.add_argument("--json", action="store_true")

    gr = sub.add_parser("grid", help="the momentum-transfer grid (9,025 postures at 5 deg) to CSV or Parquet, streamed")
    gr.add_argument("--out", type=Path, required=True, metavar="FILE.csv|FILE.parquet")
    gr.add_argument("--step", type=_positive(float, "degrees"), default=5.0, metavar="DEG",
                    help="grid step over Table 1's box (default 5; 1 gives about 3.9 million postures)")
    gr.add_argument("--chunk", type=_positive(int, "postures"), default=10_000, metavar="N",
                    help="box postures per chunk (memory scales with it; default 10000)")
    gr.add_argument("--workers", type=_positive(int, "processes"), default=1, metavar="N",
                    help="worker processes (default 1)")
    _add_model_options(gr)
    add_generic_option(gr)

    tr = sub.add_parser("trial", help="a trial frame by frame: potentials, sit-to-stand repetitions and phases, Figure 4")
    tr.add_argument("file", type=Path, metavar="FILE", help=".mot/.sto coordinates or .csv of sagittal angles")
    tr.add_argument("--out", type=Path, metavar="FILE.csv", help="potentials per frame and muscle, with repetition, phase, chair contact")
    tr.add_argument("--phases", action="store_true", help="print the repetitions and their phase events")
    tr.add_argument("--json", action="store_true", help="with --phases: print JSON")
    tr.add_argument("--figure4", type=Path, action="append", default=[], metavar="FILE.png|svg|csv",
                    help="Figure 4, mean +- SD over the repetitions (repeatable)")
    tr.add_argument("--window", choices=["rise", "momentum transfer"], default="rise", help="Figure 4's 0-100 %% span")
    tr.add_argument("--muscles", nargs="+", metavar="NAME", help="Figure 4's muscles or groups (default: rectus femoris, "
                    "gluteus maximus, biceps femoris LH, vasti, soleus)")
    tr.add_argument("--grf", type=Path, metavar="GRF.mot", help="ground reaction forces: mark right-foot stance frames")
    tr.add_argument("--threshold", type=float, default=20.0, metavar="N", help="vertical force for stance (default 20 N)")
    _add_model_options(tr)
    add_generic_option(tr)

    ct = sub.add_parser("compare-trials", help="two recordings of the same movement: potentials over momentum transfer")
    ct.add_argument("a", type=Path, metavar="A", help="the reference recording (e.g. motion capture)")
    ct.add_argument("b", type=Path, metavar="B", help="the recording compared with it (e.g. smartphone video)")
    ct.add_argument("--json", action="store_true")
    ct.add_argument("--figure4", type=Path, metavar="FILE.png|svg|csv", help="Figure 4 of both recordings overlaid")
    ct.add_argument("--window", choices=["rise", "momentum transfer"], default="rise", help="the overlay's 0-100 %% span")
    _add_model_options(ct)

    ex = sub.add_parser("explain", help="how one muscle's potential is computed at a posture, step by step, "
                        "with units and the paper's equations (Markdown, or LaTeX for slides)")
    ex.add_argument("--muscle", required=True, help="e.g. soleus_r")
    for name in ("theta1", "theta2", "theta3"):
        ex.add_argument(f"--{name}", type=_angle, required=True, metavar="DEG")
    ex.add_argument("--theta0", type=_angle, default=0.0, metavar="DEG", help="foot angle (default 0, foot flat)")
    ex.add_argument("--pelvis-tilt", type=_angle, required=True, metavar="DEG", help="pelvic tilt, positive = posterior")
    ex.add_argument("--latex", action="store_true", help="LaTeX (amsmath) instead of Markdown")
    ex.add_argument("--digits", type=int, choices=range(2, 10), default=4, metavar="2..9", help="significant figures (default 4)")
    _add_model_options(ex)

    sub.add_parser("serve", add_help=False, help="the explorer in the browser (explorer serve --help for its options)")
    add_session_parser(sub)
    add_report_parser(sub)

    be = sub.add_parser("bench", help="time one posture, the whole grid, and OpenSim doing the same")
    be.add_argument("--repeats", type=_positive(int, "repetitions"), default=200,
                    help="single-posture repetitions (median reported)")
    be.add_argument("--opensim-postures", type=_positive(int, "postures"), default=300,
                    help="grid postures OpenSim is timed on")
    be.add_argument("--model", default=None)
    return ap


def _read_postures(path: Path) -> np.ndarray:
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise InputError(f"{path}: not valid JSON ({e})") from None
    if not isinstance(data, list) or not data:
        raise InputError(f"{path}: expected a non-empty list of [theta1, theta2, theta3, pelvic_tilt]")
    for i, row in enumerate(data):
        if not isinstance(row, list) or len(row) not in (4, 5):
            raise InputError(f"{path}: entry {i} is {json.dumps(row)[:60]}, expected [theta1, theta2, theta3, pelvic_tilt]")
        for v in row:
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise InputError(f"{path}: entry {i} has a non-numeric value {json.dumps(v)[:40]}")
    from explorer.dynamics.posture import as_postures

    return as_postures(data, where=str(path))


def _rows(res: Result) -> list[dict]:
    rows = []
    for i in range(len(res.postures)):
        rows.append({
            "posture": dict(zip(POSTURE_COLUMNS, res.postures[i].tolist())),
            "opensim_angles": dict(zip(OPENSIM_COLUMNS, res.opensim_angles[i].tolist())),
            "valid": bool(res.valid[i]),
            "out_of_range": [c for c, o in zip(OPENSIM_COLUMNS, res.out_of_range[i]) if o],
            "lengths": dict(zip(res.muscles, res.lengths[i].tolist())),
            "moment_arms": {m: dict(zip(MOMENT_ARM_COORDINATES, res.moment_arms[i, j].tolist()))
                            for j, m in enumerate(res.muscles)},
            "support": dict(zip(res.muscles, res.support[i].tolist())),
            "progression": dict(zip(res.muscles, res.progression[i].tolist())),
            "mass_matrix": res.mass_matrix[i].tolist(),
            "com": res.com[i].tolist(),
            "foot_position": float(res.foot_position[i]),
        })
    return rows


def _print_table(res: Result, caps: np.ndarray | None = None) -> None:
    for i in range(len(res.postures)):
        p = ", ".join(f"{c} {v:g}" for c, v in zip(POSTURE_COLUMNS, res.postures[i]))
        a = ", ".join(f"{c} {v:g}" + (" (outside the model's range)" if o else "")
                      for c, v, o in zip(OPENSIM_COLUMNS, res.opensim_angles[i], res.out_of_range[i]))
        print(f"posture: {p}  [deg]")
        print(f"OpenSim: {a}  [deg]")
        if not res.valid[i]:
            print("WARNING: lumbar flexion exceeds 90 deg: outside the paper's constraint")
        print(f"COM ({res.com[i, 0]:.4f}, {res.com[i, 1]:.4f}) m, foot position {res.foot_position[i]:.4f}")
        cap_head = f"{'capacity':>10s}" if caps is not None else ""
        print(f"{'muscle':14s}{'support':>12s}{'progression':>13s}{cap_head}  moment arms hip/knee/ankle/lumbar [m]"
              "   (potentials: m s^-2 N^-1" + ("; support capacity: m s^-2)" if caps is not None else ")"))
        order = np.argsort(-res.support[i])
        for j in order:
            r = " ".join(f"{v:8.4f}" for v in res.moment_arms[i, j])
            cap = f"{caps[i, 1, j]:10.3f}" if caps is not None else ""
            print(f"{res.muscles[j]:14s}{res.support[i, j]:12.3e}{res.progression[i, j]:13.3e}{cap}  {r}")
        print()


def cmd_evaluate(args) -> None:
    single = [args.theta1, args.theta2, args.theta3, args.pelvis_tilt]
    if args.postures is not None:
        if any(v is not None for v in single):
            raise InputError("give either --postures FILE or --theta1/--theta2/--theta3/--pelvis-tilt, not both")
        postures = _read_postures(args.postures)
    else:
        missing = [n for n, v in zip(("--theta1", "--theta2", "--theta3", "--pelvis-tilt"), single) if v is None]
        if missing:
            raise InputError(f"missing {', '.join(missing)} (or give --postures FILE.json)")
        postures = [[args.theta0] + single]
    model = load_model(args.model)
    res = evaluate(model, postures, options=Options(args.pivot, args.bilateral, args.welded_foot))
    caps = None
    if args.capacity or args.strength:
        from explorer.analyses.capacity import maximum_contributions, zonotope

        caps = maximum_contributions(model, res, dict(args.strength))
    match, cmp = evaluate_generic(model, res) if args.generic else (None, None)
    if args.json:
        rows = _rows(res)
        if caps is not None:
            for i, row in enumerate(rows):
                row["capacity"] = {"support": dict(zip(res.muscles, caps[i, 1].tolist())),
                                   "progression": dict(zip(res.muscles, caps[i, 0].tolist()))}
                row["polygon"] = zonotope(caps[i].T).tolist()
        out = {"model": model.name, "options": vars(res.options), "muscles": res.muscles, "rows": rows}
        if cmp is not None:
            out["generic"] = generic_json(match, cmp)
            for i, row in enumerate(rows):
                row["generic"] = cmp.row(i)
        json.dump(out, sys.stdout, indent=1)
        print()
    else:
        _print_table(res, caps)
        for i in range(len(res.postures) if cmp is not None else 0):
            print(f"posture {i + 1}: " if len(res.postures) > 1 else "", end="")
            print_generic_table(cmp, i)


def _check_folder(out: Path) -> None:
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: its folder {str(out.parent)!r} does not exist")


def cmd_grid(args) -> None:
    import time

    from tqdm import tqdm

    from explorer.dynamics import grid
    from explorer.dynamics import streaming

    writer = streaming.TableWriter(args.out)  # checks the name, the folder and pyarrow first
    model = load_model(args.model)  # and the model, before any worker starts
    generic = generic_for(model).spec if args.generic else None
    options = Options(args.pivot, args.bilateral, args.welded_foot)
    begin = time.perf_counter()
    with tqdm(total=grid.box_size(args.step), unit=" postures", unit_scale=True, disable=None, file=sys.stderr,
              desc=f"grid {args.step:g} deg") as bar:
        try:
            for block in streaming.grid_blocks(args.model, args.step, args.chunk, options, args.workers, bar.update,
                                               generic):
                writer.write(block)
        finally:
            writer.close()
    elapsed = time.perf_counter() - begin
    m = writer.rows // max(writer.postures, 1)
    print(f"{args.out}: {writer.postures} postures x {m} muscles = {writer.rows} rows in {elapsed:.1f} s "
          f"({writer.postures / elapsed:,.0f} postures/s, {args.workers} worker{'s' if args.workers > 1 else ''})")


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


def cmd_compare(args) -> None:
    from explorer.analyses.whatif import compare

    model = load_model(args.model)
    cmp, res = compare(model, args.a, args.b, Options(args.pivot, args.bilateral, args.welded_foot),
                       dict(args.strength))
    d_pot, pct_pot = cmp.support_change
    d_cap, pct_cap = cmp.capacity_change
    rows = [{"muscle": m, "support_a": cmp.support_a[j], "support_b": cmp.support_b[j], "support_change": d_pot[j],
             "support_change_pct": None if np.isnan(pct_pot[j]) else pct_pot[j], "capacity_a": cmp.capacity_a[j],
             "capacity_b": cmp.capacity_b[j], "capacity_change": d_cap[j],
             "capacity_change_pct": None if np.isnan(pct_cap[j]) else pct_cap[j]} for j, m in enumerate(res.muscles)]
    if args.json:
        json.dump({"a": args.a, "b": args.b, "valid": res.valid.tolist(), "rows": rows}, sys.stdout, indent=1)
        print()
        return
    pct = lambda v: "     -" if v is None else f"{v:+6.0f}%"  # noqa: E731
    print(f"A = {args.a}, B = {args.b} (theta1, theta2, theta3, pelvic tilt; deg)")
    print(f"{'muscle':14s}{'support A':>11s}{'support B':>11s}{'change':>9s}{'capacity A':>12s}{'capacity B':>12s}{'change':>9s}"
          "   (potential 1e-3 m s^-2 N^-1, capacity m s^-2)")
    for r in sorted(rows, key=lambda r: -abs(r["support_change"])):
        print(f"{r['muscle']:14s}{1e3 * r['support_a']:11.3f}{1e3 * r['support_b']:11.3f}{pct(r['support_change_pct']):>9s}"
              f"{r['capacity_a']:12.3f}{r['capacity_b']:12.3f}{pct(r['capacity_change_pct']):>9s}")


def cmd_search(args) -> None:
    from explorer.analyses.whatif import posture_search

    if args.top < 1:
        raise InputError(f"--top {args.top}: use 1 or more")
    model = load_model(args.model)
    found = posture_search(model, args.muscles, args.quantity, Options(args.pivot, args.bilateral, args.welded_foot),
                           dict(args.strength), args.top)
    if args.json:
        json.dump({"objective": found.objective, "postures": found.postures.tolist(), "scores": found.scores.tolist()},
                  sys.stdout, indent=1)
        print()
        return
    print(f"maximising the {found.objective} over the momentum-transfer grid")
    print(f"{'rank':>4s} {'theta1':>7s} {'theta2':>7s} {'theta3':>7s} {'tilt':>6s} {'score':>10s}")
    for k, (p, v) in enumerate(zip(found.postures, found.scores), 1):
        print(f"{k:4d} {p[0]:7.0f} {p[1]:7.0f} {p[2]:7.0f} {p[3]:6.0f} {v:10.4g}")


def cmd_check3d(args) -> None:
    from explorer.analyses import check3d as opensim3d

    model = load_model(args.model)
    posture = [[args.theta1, args.theta2, args.theta3, args.pelvis_tilt]]
    c = opensim3d.check(model, posture[0])
    pinned, welded, three = c.pinned, c.welded, c.three
    rows = [{"muscle": m, "support_2d_pinned": pinned.support[0, j], "support_2d_welded": welded.support[0, j],
             "support_3d": three.task[0, 1, j], "progression_2d_pinned": pinned.progression[0, j],
             "progression_2d_welded": welded.progression[0, j], "progression_3d": three.task[0, 0, j]}
            for j, m in enumerate(pinned.muscles)]
    if args.json:
        json.dump({"posture": posture[0], "seconds_3d": float(three.seconds[0]), "rows": rows}, sys.stdout, indent=1)
        print()
        return
    print(f"posture {posture[0]} (deg); 2D bilateral (the 3D body has two legs); 3D: both feet welded, one muscle at 1 N;"
          f" OpenSim took {three.seconds[0]:.2f} s")
    print(f"{'muscle':14s}{'2D pinned':>11s}{'2D welded':>11s}{'3D':>9s}   support, 1e-3 m s^-2 N^-1")
    for r in rows:
        print(f"{r['muscle']:14s}{1e3 * r['support_2d_pinned']:11.3f}{1e3 * r['support_2d_welded']:11.3f}{1e3 * r['support_3d']:9.3f}")


def cmd_explain(args) -> None:
    from explorer.analyses import explain

    model = load_model(args.model)
    res = evaluate(model, [[args.theta0, args.theta1, args.theta2, args.theta3, args.pelvis_tilt]],
                   options=Options(args.pivot, args.bilateral, args.welded_foot))
    if args.muscle not in res.muscles:
        raise InputError(f"--muscle {args.muscle!r}: not a right-side muscle of {model.name} (e.g. {', '.join(res.muscles[:4])})")
    ex = explain.explain(res, args.muscle)
    print((explain.to_latex if args.latex else explain.to_markdown)(ex, args.digits))


def cmd_bench(args) -> None:
    from explorer.cli.bench import run

    run(args)


COMMANDS = {"report": cmd_report, "evaluate": cmd_evaluate, "grid": cmd_grid, "trial": cmd_trial, "compare-trials": cmd_compare_trials,
            "compare": cmd_compare, "search": cmd_search, "check3d": cmd_check3d, "explain": cmd_explain,
            "bench": cmd_bench, "session": cmd_session}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["serve"]:  # the GUI: its own parser (launch.py's), its own exit statuses
        from explorer.cli.serve import main as serve

        return serve(argv[1:])
    try:
        args = build_parser().parse_args(argv)
        COMMANDS[args.command](args)
        return 0
    except (InputError, ModelError) as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except OSError as e:
        print(f"error: {e.filename}: {e.strerror or e}" if e.filename else f"error: {e.strerror or e}", file=sys.stderr)
        return EXIT_BAD_INPUT
