"""`explorer serve` (and `python -m explorer serve`, and `python launch.py`): the explorer in the browser.

    explorer serve [--host 127.0.0.1] [--port 8080] [--model PATH|NAME] [--exports DIR] [--trial PATH [--grf PATH]]
                   [--session DIR|ZIP] [--lesson FILE] [--presenter] [--presenter-code CODE] [--workers N]

Bad input is one line on stderr and exit status 2; a port in use, status 1.
"""

from __future__ import annotations

import argparse
import logging
import signal
import socket
import sys
import time
from pathlib import Path

from explorer.cli.arguments import model_help


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, status 2 (argparse prints its usage first)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(2)


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a port number (1-65535)") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"{port} is not a port number (1-65535)")
    return port


def _workers(text: str) -> int:
    from explorer.app.workers import MAX_WORKERS

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number of worker processes (1-{MAX_WORKERS})") from None
    if not 1 <= n <= MAX_WORKERS:
        raise argparse.ArgumentTypeError(f"{n} worker processes: use 1 to {MAX_WORKERS}")
    return n


def _host(text: str) -> str:
    """An address of this machine to listen on: resolvable, and bindable (checked on a free port,
    so that a bad host is never reported as the port being in use)."""
    try:
        infos = socket.getaddrinfo(text, None, type=socket.SOCK_STREAM)
    except (socket.gaierror, UnicodeError, ValueError):
        raise argparse.ArgumentTypeError(f"{text!r} is not a host name or address this machine can resolve") from None
    for family, kind, proto, _, addr in infos:
        try:
            with socket.socket(family, kind, proto) as s:
                s.bind((addr[0], 0) + tuple(addr[2:]))
            return text
        except OSError:
            continue
    raise argparse.ArgumentTypeError(f"{text!r} is not an address of this machine (use 127.0.0.1, or 0.0.0.0 for all)")


def _session(a):
    """--session: the OpenCap session read (trials/session.py) and its model evaluated once; 2 (after one line
    on stderr) if it cannot be, or if --model/--trial came with it."""
    if a.model or a.trial:
        print("error: --session: the session gives the model and the trials (no --model or --trial with it)",
              file=sys.stderr)
        return 2
    import explorer
    from explorer.trials.session import read_session

    try:
        session = read_session(a.session)
        explorer.evaluate(session.model, [[0.0, 90.0, -90.0, 0.0]])  # fail now, not in the browser
    except (explorer.ModelError, explorer.InputError, OSError) as e:
        print(f"error: --session {a.session}: {str(e).splitlines()[0] if str(e) else type(e).__name__}", file=sys.stderr)
        return 2
    for n in session.notes:
        print(f"note: {n}", file=sys.stderr)
    print(f"Session {session.name}: {session.model_file}, {len(session.trials)} trial(s)", flush=True)
    return session


def build_parser(prog: str = "explorer serve") -> argparse.ArgumentParser:
    """`explorer serve`'s options (launch.py's)."""
    ap = _Parser(prog=prog, description="Interactive posture explorer (Induced Acceleration Analysis, sit-to-stand).")
    ap.add_argument("--host", type=_host, default="127.0.0.1", help="interface to bind (default 127.0.0.1, loopback only)")
    ap.add_argument("--port", type=_port, default=8080, help="port (default 8080); exits if it is taken")
    ap.add_argument("--model", default=None, help=model_help())
    ap.add_argument("--exports", default="exports", help="folder that keeps every exported file (default: exports in the current "
                    "folder; its full path is printed at start)")
    ap.add_argument("--trial", default=None, help="initial trial (.mot/.sto OpenSim coordinates or .csv of sagittal "
                    "angles); default: the bundled motion-capture sit-to-stand (five rises)")
    ap.add_argument("--grf", default=None, help="ground reaction forces (.mot) marking the right foot's stance "
                    "(default: a *_grf.mot beside an *_ik.mot trial)")
    ap.add_argument("--session", default=None, metavar="DIR|ZIP", help="an OpenCap session as it downloads (folder or "
                    ".zip): the subject's scaled model, its trials listed in the Trial folder")
    ap.add_argument("--lesson", default=None, help="a lesson (.yaml/.json, see docs/lessons.md) to step through; "
                    "the bundled ones are in assets/lessons/")
    ap.add_argument("--presenter", action="store_true", help="the first tab opened from this machine (127.0.0.1) "
                    "presents without the code")
    ap.add_argument("--presenter-code", default=None, metavar="CODE", help="the presenter's code (4-32 letters or "
                    "digits; default: a random one, printed at start)")
    ap.add_argument("--workers", type=_workers, default=1, metavar="N", help="worker processes serving the tabs "
                    "behind the one port (default 1; 2 on two cores for a lecture hall of 100 tabs)")
    ap.add_argument("--log-level", default="INFO")
    return ap


def main(argv=None, prog: str = "explorer serve") -> int:
    """Serve the explorer until interrupted; 0, or 2 for bad input (one line), 1 for a port in use."""
    a = build_parser(prog).parse_args(argv)
    logging.basicConfig(level=getattr(logging, a.log_level.upper(), logging.INFO),
                        format="%(asctime)s %(levelname)s " + ("%(processName)s " if a.workers > 1 else "")
                        + "%(name)s: %(message)s")
    for noisy in ("websockets", "asyncio", "matplotlib", "PIL"):
        logging.getLogger(noisy).setLevel(logging.WARNING)

    import explorer

    session = _session(a) if a.session else None
    if session == 2:
        return 2
    try:
        model = session.model if session else explorer.load_model(a.model) if a.model else explorer.load_model()
        explorer.evaluate(model, [[0.0, 90.0, -90.0, 0.0]])  # fail now, not in the browser
    except (explorer.ModelError, explorer.InputError, OSError) as e:
        print(f"error: --model {a.model}: {str(e).splitlines()[0] if str(e) else type(e).__name__}", file=sys.stderr)
        return 2
    if a.trial or a.grf:
        from explorer.trials import trial as trials

        try:
            trials.load_trial(a.trial or trials.DEFAULT_TRIAL, a.grf)
        except (explorer.InputError, OSError) as e:
            print(f"error: --trial/--grf: {str(e).splitlines()[0] if str(e) else type(e).__name__}", file=sys.stderr)
            return 2
    lesson = None
    if a.lesson:
        from explorer.analyses.quantities import QUANTITIES
        from explorer.teaching import lessons

        try:
            lesson = lessons.read_lesson(a.lesson, muscles=explorer.right_side_muscles(model), quantities=QUANTITIES)
        except explorer.InputError as e:
            print(f"error: --lesson: {e}", file=sys.stderr)
            return 2
        print(f"Lesson: {lesson.title} ({len(lesson.steps)} steps)", flush=True)
    code = a.presenter_code
    if code is not None and not (4 <= len(code) <= 32 and code.isascii() and code.isalnum()):
        print(f"error: --presenter-code {code!r}: use 4-32 letters or digits", file=sys.stderr)
        return 2
    from explorer.app.server import App, BadHost, PortInUse  # (viser and the figures: imported once the input is good)

    kwargs = dict(host=a.host, port=a.port, exports_dir=a.exports, trial=a.trial, grf=a.grf, lesson=lesson,
                  session=session)
    code = code.upper() if code else None
    try:
        if a.workers > 1:
            from explorer.app.workers import Room, WorkerFailed

            try:
                app = Room(model, a.workers, code=code, presenter=a.presenter, **kwargs)
            except WorkerFailed as e:
                print(f"error: {e}", file=sys.stderr)
                return 1
        else:
            app = App(model, presenter=a.presenter, code=code, **kwargs)
    except BadHost as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except PortInUse as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    workers = f" by {a.workers} worker processes" if a.workers > 1 else ""
    print(f"Explorer ({model.name}) serving at {app.url}{workers}", flush=True)
    print(f"Exports are kept in {Path(a.exports).expanduser().resolve()}", flush=True)
    print(f"Presenter code: {app.classroom.code}"
          + (" (or open the first tab on this machine: --presenter)" if a.presenter else ""), flush=True)
    try:
        if a.workers > 1:
            signal.signal(signal.SIGTERM, lambda *_: app.stop_soon())  # a room stops its workers first
            app.watch()
        else:
            while True:
                time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        app.stop()
    return 0
