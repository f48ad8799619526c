"""`python -m explorer session DIR [--json]`: an OpenCap session (folder or .zip) at a glance.

JSON (exactly these keys): {"session", "model" (file name), "mass_kg" (the model's total), "height_m"
(the metadata's, or null), "trials": [{"file", "frames", "rate_hz", "sit_to_stand", "repetitions"}]}, the
repetitions as `trial FILE --phases --json` gives them. What was left out or read otherwise: one note a
line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from explorer.dynamics.evaluation import Options, evaluate


def add_parser(sub) -> argparse.ArgumentParser:
    ss = sub.add_parser("session", help="an OpenCap session (folder or .zip): the subject's model, mass, height "
                        "and each trial's sit-to-stand repetitions")
    ss.add_argument("dir", type=Path, metavar="DIR", help="the session folder as OpenCap downloads it, or its .zip")
    ss.add_argument("--json", action="store_true", help="print JSON")
    return ss


def print_notes(notes) -> None:
    """What a reader left out or read otherwise: one line each, on stderr (stdout stays the result)."""
    for n in notes:
        print(f"note: {n}", file=sys.stderr)


def summary(s) -> dict:
    """The session's JSON form (module docstring): every trial evaluated with the subject's model."""
    from explorer.trials.trial import repetitions

    rows = []
    for name, t in zip(s.trial_files, s.trials):
        reps = repetitions(t, evaluate(s.model, t.postures, options=Options(), paths=False))
        rows.append({"file": name, "frames": len(t.time), "rate_hz": t.rate_hz if math.isfinite(t.rate_hz) else None,
                     "sit_to_stand": reps.sit_to_stand, "repetitions": reps.as_dicts()})
    return {"session": s.name, "model": s.model_file, "mass_kg": s.mass_kg, "height_m": s.height_m, "trials": rows}


def cmd_session(args) -> None:
    from explorer.trials.session import read_session

    s = read_session(args.dir)
    print_notes(s.notes)
    out = summary(s)
    if args.json:
        json.dump(out, sys.stdout, indent=1)
        print()
        return
    height = f", {s.height_m:g} m tall" if s.height_m is not None else ""
    print(f"session {s.name}: model {s.model_file} ({s.model.name}), {s.mass_kg:.1f} kg{height}")
    for r in out["trials"]:
        reps = r["repetitions"]
        what = (f"{len(reps)} rise{'s' if len(reps) != 1 else ''}, seat-off at "
                + ", ".join(f"{x['seat_off']:.2f}" for x in reps) + " s") if r["sit_to_stand"] else "not a sit-to-stand"
        rate = f" at {r['rate_hz']:.4g} Hz" if r["rate_hz"] else ""
        print(f"  {r['file']}: {r['frames']} frames{rate}; {what}")
