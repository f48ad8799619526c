"""Command line: `python -m explorer serve | evaluate | grid | trial | compare-trials | compare | search | check3d | explain
| bench | session | report | contributions`.

Bad input (a missing or malformed file, an unknown model, a NaN or non-numeric angle) ends with a
one-line error on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from explorer.cli.arguments import _check_folder, _Parser, check_muscles, invoked_as, load_model, unknown_name  # noqa: F401
from explorer.cli.contribution_commands import cmd_contributions
from explorer.cli.generic import cmd_report, evaluate_generic, generic_for, generic_json, print_generic_table
from explorer.cli.parser import build_parser
from explorer.cli.session import cmd_session
from explorer.cli.trial_commands import _print_phases, cmd_compare_trials, cmd_trial  # noqa: F401
from explorer.dynamics.evaluation import Options, Result, evaluate
from explorer.dynamics.posture import OPENSIM_COLUMNS, POSTURE_COLUMNS
from explorer.errors import InputError, ModelError
from explorer.paths.muscles import MOMENT_ARM_COORDINATES

EXIT_BAD_INPUT = 2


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


def cmd_grid(args) -> None:
    import time

    from tqdm import tqdm

    from explorer.dynamics import grid, streaming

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
    from explorer.analyses.groups import groups_for

    muscles = explorer_muscles(model)
    check_muscles("--muscles", args.muscles, muscles, groups_for(muscles))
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
        raise unknown_name("--muscle", args.muscle, f"a right-side muscle of {model.name}", res.muscles)
    ex = explain.explain(res, args.muscle)
    print((explain.to_latex if args.latex else explain.to_markdown)(ex, args.digits))


def cmd_bench(args) -> None:
    from explorer.cli.bench import run

    run(args)


COMMANDS = {"report": cmd_report, "evaluate": cmd_evaluate, "grid": cmd_grid, "trial": cmd_trial, "compare-trials": cmd_compare_trials,
            "compare": cmd_compare, "search": cmd_search, "check3d": cmd_check3d, "explain": cmd_explain,
            "bench": cmd_bench, "session": cmd_session, "contributions": cmd_contributions}


def explorer_muscles(model) -> list[str]:
    """The right-side muscles a command's --muscle/--muscles names (the model's own names)."""
    from explorer.dynamics.evaluation import right_side_muscles

    return list(right_side_muscles(model))


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """The command line; `prog`: the name it was invoked as (default: from sys.argv[0])."""
    prog = prog or invoked_as(sys.argv[0])
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["serve"]:  # the GUI: its own parser (launch.py's), its own exit statuses
        from explorer.cli.serve import main as serve

        return serve(argv[1:], prog=f"{prog} serve")
    try:
        args = build_parser(prog).parse_args(argv)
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
