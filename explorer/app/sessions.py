"""An OpenCap session in a tab: given at launch (`--session DIR`) or uploaded as a .zip from the Trial or
the Model folder (read by explorer.app.uploads in a child process, within size and time limits). Its model
becomes the tab's and its trials are listed in the Trial folder."""

from __future__ import annotations

import logging
import re
import time
from pathlib import Path

from explorer.app import uploads
from explorer.app.upload_answers import answer_uploads

log = logging.getLogger("explorer.app")
UPLOAD_LABEL = "Open an OpenCap session (.zip)"
_STS = re.compile(r"sts|sit", re.IGNORECASE)


def add_upload(gui, state, report, client):
    """The session upload button, in whichever folder is being built."""
    button = gui.add_upload_button(UPLOAD_LABEL, mime_type=".zip")
    answer_uploads(button, state, client, "Session", lambda f: open_upload(state, f), loaded="Session opened",
                   refused="Session not opened")
    return button


def open_upload(state, f) -> str:
    """On the upload workers: the zip read safely, then the tab takes its model and trials; what the
    answer says of it."""
    began = time.perf_counter()
    s = uploads.read_session_upload(f.name, f.content)
    read = time.perf_counter()
    state.load_session(s)
    log.info("session %s opened: read in %.2f s, model and trials taken in %.2f s", s.name, read - began,
             time.perf_counter() - read)
    more = f" Note: {s.notes[0]}" + (f" (+{len(s.notes) - 1} more)" if len(s.notes) > 1 else "") if s.notes else ""
    return f"{s.model_file}, {len(s.trials)} trial(s).{more}"


def model_label(s) -> str:
    """The Model dropdown's entry for a session's model."""
    return f"{Path(s.model_file).stem} (session)"


def first_trial(s) -> int:
    """The trial shown first: the first whose name says sit-to-stand (STS, sit), else the first."""
    return next((i for i, name in enumerate(s.trial_files) if _STS.search(name)), 0)


def describe(s) -> str:
    """One paragraph: the subject and the trials (Markdown)."""
    height = f", {s.height_m:g} m" if s.height_m is not None else ""
    notes = "".join(f"\n\n_Note: {n}_" for n in s.notes)
    return (f"Session **{s.name}**: model `{s.model_file}`, {s.mass_kg:.1f} kg{height}; "
            f"{len(s.trials)} trial(s): " + ", ".join(f"`{n}`" for n in s.trial_files) + notes)
