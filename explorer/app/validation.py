"""Every GUI value a browser sends is checked here, before viser applies it to its handle and before any
callback (so before the tab's state and the core): a number is finite and within its slider's range, a
choice is one of its options, a checkbox is a bool, a text is a bounded string. A refused value is
dropped (the previous state stays), the browser's widget is set back to the server's value, and the tab
gets a one-line notification naming the widget and the value. Browsers only ever send a widget's
"value"; any other property a client tries to set (say a slider's max) is dropped too, as are values for
disabled widgets and uploads announced larger than the upload limit.

viser has no public hook in front of its handlers; `install` puts one first in the client connection's
handler list through `viser_door.guard_gui_messages` (viser's internals; tests/app/test_validation.py checks it
against the installed viser).
"""

from __future__ import annotations

import logging
import math
import numbers

from explorer.app import viser_door

log = logging.getLogger("explorer.app")
MAX_TEXT = 2000
MAX_UPLOAD_BYTES = 20 * 2**20  # explorer.app.uploads.MAX_BYTES: refused before any part is buffered


def problem(handle, value) -> str | None:
    """Why `value` cannot be `handle`'s value (None if it can)."""
    current = handle.value
    options = getattr(handle, "options", None)
    if options is not None and not callable(options):
        return None if isinstance(value, str) and value in tuple(options) else "not one of its choices"
    if isinstance(current, bool):
        return None if isinstance(value, bool) else "not true/false"
    if isinstance(current, numbers.Real):
        if isinstance(value, bool) or not isinstance(value, numbers.Real):
            return "not a number"
        if not math.isfinite(value):
            return "not a finite number"
        lo, hi = getattr(handle, "min", None), getattr(handle, "max", None)
        tol = 1e-9 * max(1.0, abs(value))
        if (lo is not None and value < lo - tol) or (hi is not None and value > hi + tol):
            return f"outside its range {lo:g}..{hi:g}"
        return None
    if isinstance(current, str):
        return None if isinstance(value, str) and len(value) <= MAX_TEXT else "not a short text"
    if isinstance(current, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(current):
            return f"not {len(current)} values"
        if any(isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) for v in value):
            return "not finite numbers"
        return None
    return None  # buttons (their value only says "pressed") and other kinds viser casts itself


def install(client, notify) -> None:
    """Check this client's GUI messages before viser does. `notify(title, body)` tells the tab."""

    def check_update(handle, updates: dict):
        extra = [k for k in updates if k != "value"]
        for k in extra:
            del updates[k]
        if extra:
            log.warning("client %s: dropped GUI properties %s of %r", client.client_id, extra, handle.label)
        if "value" not in updates:
            return
        value = updates["value"]
        why = "disabled" if handle.disabled else problem(handle, value)
        if why is None:
            return
        del updates["value"]
        viser_door.resend_value(handle)  # the browser's widget back to the server's value
        log.warning("client %s: refused %r = %r (%s)", client.client_id, handle.label, value, why)
        if why != "disabled":
            notify("Value refused", f"{handle.label}: {value!r} is {why}; kept {handle.value!r}")

    def check_upload(filename, size_bytes, part_count) -> bool:
        if size_bytes > MAX_UPLOAD_BYTES or part_count < 0:
            log.warning("client %s: upload %r of %d bytes refused", client.client_id, filename, size_bytes)
            notify("Upload refused", f"{filename}: {size_bytes / 1e6:.1f} MB, over the "
                                     f"{MAX_UPLOAD_BYTES / 1e6:.0f} MB upload limit")
            return False
        return True

    viser_door.guard_gui_messages(client, check_update, check_upload)
