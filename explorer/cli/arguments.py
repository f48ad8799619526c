"""The command line's argument types and shared options: angles in degrees, positive counts, strength
factors, the model options; a parser whose errors are one line (InputError, exit status 2)."""

from __future__ import annotations

import argparse
import difflib
import math
import os
import re
import sys
from pathlib import Path

from explorer.dynamics.posture import MAX_ANGLE_DEG
from explorer.errors import InputError
from explorer.osim import loading

# What argparse should read as a negative number, not an option: -20, -1e3, -.5, -inf, -nan.
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*(e[-+]?\d+)?|\.\d+(e[-+]?\d+)?|inf(inity)?|nan)$", re.IGNORECASE)


def load_model(model):
    """loading.load_model, and a note on stderr naming the path forces it read past (not muscles)."""
    m = loading.load_model(model)
    if m.ignored_forces:
        print(f"note: {Path(m.source).name}: not muscles, so not shown: {', '.join(m.ignored_forces)}", file=sys.stderr)
    return m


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


def invoked_as(argv0: str) -> str:
    """The command's name as the user typed it: `explorer`, `python -m explorer` or `python launch.py`."""
    base = os.path.basename(argv0 or "")
    if base in ("__main__.py", "-m", "-c", "") or base.startswith("python"):
        return "python -m explorer"
    if base.endswith(".py"):
        return f"python {base}"
    return base


def model_help() -> str:
    """Every --model's help: the bundled models by name (the first is the default), or an .osim path."""
    names = list(loading.BUNDLED)
    return f"a bundled model, {names[0]} (default), {', '.join(names[1:])}, or a path to an .osim file"


def nearest_names(name: str, names, n: int = 3) -> list[str]:
    """Up to n of `names` closest to a mistyped `name`: those that contain it (soleus -> soleus_r) first, then the
    most similar spellings."""
    key = name.strip().lower()
    names = list(dict.fromkeys(names))
    contains = [m for m in names if key and key in m.lower()]
    close = difflib.get_close_matches(key, [m.lower() for m in names], n=n, cutoff=0.5)
    similar = [next(m for m in names if m.lower() == c) for c in close]
    return list(dict.fromkeys(contains + similar))[:n]


def unknown_name(flag: str, name: str, what: str, names) -> InputError:
    """The one-line error for a name that is not among `names`, suggesting the nearest."""
    near = nearest_names(name, names)
    return InputError(f"{flag} {name!r}: not {what}" + (f"; nearest: {', '.join(near)}" if near else ""))


def check_muscles(flag: str, wanted, muscles, groups=()) -> None:
    """InputError (with the nearest names) for the first of `wanted` that is neither a muscle (under any bundled
    model's name for it) nor a group of this model."""
    from explorer.analyses.groups import model_muscle

    for name in wanted:
        if model_muscle(name, muscles) is None and name not in groups:
            raise unknown_name(flag, name, "a muscle or group of this model", [*muscles, *groups])


def _add_model_options(p: argparse.ArgumentParser) -> None:
    p.add_argument("--model", default=None, help=model_help())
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


def _check_folder(out: Path, flag: str = "--out") -> None:
    if not out.parent.is_dir():
        raise InputError(f"{flag} {out}: its folder {str(out.parent)!r} does not exist")
