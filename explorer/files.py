"""A user's file read whole, within a size cap, as every reader of the explorer reads one (a model, a
trial, a lesson, a session's metadata): a regular file only, checked on the opened file itself, so that a
device (/dev/zero), a pipe or a folder is refused in one line without blocking, and never more than the
cap is read."""

from __future__ import annotations

import os
import stat
from pathlib import Path

MAX_FILE_BYTES = 64 * 2**20  # a trial, a model: the session zip's cap for a .mot (explorer.trials.session)


def size_text(n: int) -> str:
    return f"{n / 2**20:.1f} MB" if n >= 2**20 else f"{n} bytes"


def read_capped(path: str | Path, error: type[Exception], cap: int = MAX_FILE_BYTES, missing: str = "no such file") -> bytes:
    """The bytes of the regular file at `path` (links followed), at most `cap`; `error` (one line naming the
    file) for a missing file (`missing` says what), a folder, a device or pipe, or a file over `cap`."""
    path = Path(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except IsADirectoryError:
        raise error(f"{path}: a folder, not a file") from None
    except OSError as e:
        raise error(f"{path.name}: cannot read ({e.strerror or type(e).__name__})") from None
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise error(f"{path}: a folder, not a file")
        if not stat.S_ISREG(st.st_mode):
            raise error(f"{path.name}: not a regular file (a device or a pipe); refused")
        if st.st_size > cap:
            raise error(f"{path.name}: {size_text(st.st_size)}, over the {size_text(cap)} limit")
        data = f.read(cap + 1)
    if len(data) > cap:  # it grew while read
        raise error(f"{path.name}: over the {size_text(cap)} limit")
    return data


MAX_FLOW_DEPTH = 64  # [ and { nested deeper than this: no lesson or metadata; PyYAML's scanner is quadratic in it


def flow_depth(text: str) -> int:
    """How deep YAML/JSON brackets ([ and {) nest in `text`, counted on the characters alone (vectorized):
    a bound checked before PyYAML, which takes seconds over a few thousand and minutes over 10^4."""
    import numpy as np

    codes = np.frombuffer(text.encode("utf-32-le", "surrogatepass"), dtype=np.uint32)
    step = np.isin(codes, (ord("["), ord("{"))).astype(np.int32) - np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(step).max(initial=0))
