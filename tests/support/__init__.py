"""What many tests share: the checkout's paths, the bundled .osim files, OpenSim where it imports,
random postures over Table 1's ranges, a free port. (`synthetic`: hand-written models;
`viser_ws`: a websocket client that speaks viser's protocol without a browser.)"""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

from explorer.osim import loading

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "reference"


def bundled_osim(name: str) -> Path:
    """The original .osim of a bundled model, shipped in assets/osim."""
    return loading.bundled_osim(name)


def opensim_or_skip():
    try:
        import opensim
    except ImportError:
        pytest.skip("opensim is not installed: live comparison skipped (the committed reference still runs)")
    opensim.Logger.setLevelString("error")
    return opensim


def worst_against_opensim(osim, path, res) -> tuple[float, float, float]:
    """OpenSim 4.6 loads `path` and is set to each posture of `res` (an explorer Result of that file):
    the largest |length - OpenSim|, |moment arm - OpenSim| (about MOMENT_ARM_COORDINATES) and |body
    origin - OpenSim| (m; our ground is OpenSim's with pelvis_tx/ty moved to put the pivot at the origin)."""
    from explorer.paths import muscles

    m = osim.Model(str(path))
    state = m.initSystem()
    coords = m.getCoordinateSet()
    arm_coords = [coords.get(c) for c in muscles.MOMENT_ARM_COORDINATES]
    couplers = [osim.CoordinateCouplerConstraint.safeDownCast(m.getConstraintSet().get(i))
                for i in range(m.getConstraintSet().getSize())]
    worst_len = worst_arm = worst_origin = 0.0
    for i in range(len(res.postures)):
        for c, v in zip(res.coordinate_names, res.coordinates[i]):
            coords.get(c).setValue(state, float(v), False)
        for cc in couplers:  # a coupled coordinate (a patella) by OpenSim's own coupler function
            x = coords.get(cc.getIndependentCoordinateNames().get(0)).getValue(state)
            scale = float(cc.getPropertyByName("scale_factor").toString())
            coords.get(cc.getDependentCoordinateName()).setValue(state, scale * cc.getFunction().calcValue(osim.Vector(1, x)), False)
        m.realizePosition(state)
        for j, name in enumerate(res.muscles):
            mus = m.getMuscles().get(name)
            worst_len = max(worst_len, abs(mus.getLength(state) - res.lengths[i, j]))
            for k, c in enumerate(arm_coords):
                worst_arm = max(worst_arm, abs(mus.computeMomentArm(state, c) - res.moment_arms[i, j, k]))
        for b, body in enumerate(res.bodies):
            p = m.getBodySet().get(body).getTransformInGround(state).p()
            worst_origin = max(worst_origin, np.abs(np.array([p[0], p[1], p[2]]) - res.body_transforms[i, b, :3, 3]).max())
    return worst_len, worst_arm, worst_origin


def random_postures(n: int, seed: int = 0, wide: bool = False) -> np.ndarray:
    """(n, 5) theta0..3, pelvic tilt (deg) over Table 1's ranges, or beyond them with wide=True."""
    rng = np.random.default_rng(seed)
    lo = np.array([0, -40, 75, -150, -30], float)
    hi = np.array([0, 0, 100, -60, 10], float)
    if wide:
        lo, hi = lo - [15, 15, 15, 20, 15], hi + [15, 15, 15, 20, 15]
    return rng.uniform(lo, hi, size=(n, 5))


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_cli(*args, cwd=None):
    """`python -m explorer ARGS` run in this process (main(), its stdout and stderr captured): what a
    subprocess would give, without the interpreter and numba start-up of ~1 s each time. Tests of what
    only a real process shows (worker processes, the launcher) run one."""
    import contextlib
    import io
    import os
    import subprocess

    from explorer.cli.commands import main

    argv = [str(a) for a in args]
    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = main(argv)
    finally:
        os.chdir(here)
    return subprocess.CompletedProcess(["explorer", *argv], code, out.getvalue(), err.getvalue())


def run_script(script, *args):
    """`python scripts/SCRIPT ARGS` (check=True) run in this process (runpy, as `__main__`, its stdout captured):
    the same script and arguments without a fresh interpreter's start-up and numba's loading (~2 s of CPU each
    time). A failure raises, as check=True would."""
    import contextlib
    import io
    import os
    import runpy
    import sys

    path = ROOT / "scripts" / script
    argv, out, here = sys.argv, io.StringIO(), os.getcwd()
    sys.argv = [str(path), *(str(a) for a in args)]
    try:
        os.chdir(ROOT)  # where the tests ran it
        with contextlib.redirect_stdout(out):
            runpy.run_path(str(path), run_name="__main__")
    except SystemExit as e:
        if e.code not in (None, 0):
            raise AssertionError(f"{script} exited {e.code}: {out.getvalue()[-2000:]}") from None
    finally:
        sys.argv = argv
        os.chdir(here)
    return out.getvalue()


def run_launch(*args, cwd=None):
    """`python launch.py ARGS` for arguments it refuses before serving, run in this process: its main()
    (explorer.cli.serve, prog "python launch.py"), stdout and stderr captured, the logging it sets up writing to
    that stderr as in a process of its own and put back afterwards. tests/app/test_server.py starts real ones."""
    import contextlib
    import io
    import logging
    import os
    import subprocess

    from explorer.cli.serve import main

    argv = [str(a) for a in args]
    root, noisy = logging.getLogger(), ("websockets", "asyncio", "matplotlib", "PIL")
    saved = root.handlers[:], root.level, {n: logging.getLogger(n).level for n in noisy}
    out, err, here = io.StringIO(), io.StringIO(), os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        root.handlers = []  # main's logging.basicConfig adds its handler, on the captured stderr
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = main(argv, prog="python launch.py")
            except SystemExit as e:  # argparse's refusals
                code = e.code
    finally:
        os.chdir(here)
        root.handlers, root.level = saved[0], saved[1]
        for n, level in saved[2].items():
            logging.getLogger(n).setLevel(level)
    return subprocess.CompletedProcess(["python", "launch.py", *argv], code, out.getvalue(), err.getvalue())


def saturated(frame) -> int:
    """Pixels of a strong colour left of the colour bar in a sagittal-figure frame (PIL image): the muscles doing
    much (the colour map's ends, not the grey of zero), and the orange whole-body COM with its legend in every frame."""
    f = np.asarray(frame.convert("RGB"), int)[:, :int(0.8 * frame.width)]
    return int((np.abs(f[..., 0] - f[..., 2]) > 80).sum())
