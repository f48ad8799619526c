"""Uploaded model files, treated as hostile.

An upload is bytes and a name. It is refused if over `max_bytes`; otherwise it is written into a fresh
temporary folder and read there by a child process (a clean fork of a small server process) that must
finish within `seconds` or is killed: a file crafted to be slow or memory-hungry costs the server
nothing that lasts. The model (holding the uploaded bytes, for the 3D check's OpenSim), its meshes (read
while the folder exists, each confined to it or the bundled geometry, see explorer.osim.meshes) and the
notes on what was skipped come back; the folder is removed as soon as the child is done. Identical
uploads share one result: an LRU cache keyed by the content's SHA-256, bounded in entries (a hit comes back
under the name it was uploaded with this time).
"""

from __future__ import annotations

import contextlib
import hashlib
import multiprocessing
import os
import re
import shutil
import tempfile
import threading
from collections import OrderedDict
from dataclasses import dataclass, replace
from pathlib import Path, PurePosixPath

from explorer.errors import InputError, ModelError
from explorer.osim.model import Model

MAX_BYTES = 20 * 2**20  # an .osim of the bundled kind is ~0.5 MB
SECONDS = 30.0  # reading, meshes and one evaluation, in the child process (counted once it is ready)
START_SECONDS = 180.0  # the child's start: a fork of the preloaded forkserver (the first one imports and warms up)
CACHE_ENTRIES = 4
PARALLEL = 2  # child processes at once; further uploads wait for a slot (within their own time limit)
CHECK_POSTURE = ((0.0, 90.0, -90.0, 0.0),)  # the paper's seated posture: a model must evaluate there
# An OpenCap session .zip: the model, the trials, maybe meshes (its videos are never read: better left out).
SESSION_MAX_BYTES = 200 * 2**20
SESSION_SECONDS = 60.0


@dataclass(frozen=True)
class Upload:
    name: str  # the file's own name, no folders
    digest: str  # SHA-256 of the bytes, hex
    model: Model  # source: "upload/<digest[:16]>/<name>" (the file itself is gone); osim_bytes: data
    meshes: dict  # body -> tuple of TriMesh (scaled, body frame), read while the upload existed
    notes: tuple  # one line per thing skipped (a mesh refused or missing, ...)
    data: bytes  # the file, for what needs it again later (e.g. the 3D check writes it out for OpenSim)


def safe_name(name: str, suffixes=(".osim",)) -> str:
    """The file's own name (folders dropped, odd characters replaced); InputError unless it ends in `suffixes`."""
    base = PurePosixPath(str(name).replace("\\", "/")).name
    base = re.sub(r"[^\w.\-+ ()]", "_", base).strip(" .") or "upload"
    if not base.lower().endswith(tuple(s.lower() for s in suffixes)):
        raise InputError(f"{base}: not a {' or '.join(suffixes)} file")
    return base[-120:]


class UploadCache:
    """At most `entries` uploads, least recently used dropped first, keyed by content hash."""

    def __init__(self, entries: int = CACHE_ENTRIES):
        self.entries = entries
        self._items: OrderedDict[str, Upload] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, digest: str) -> Upload | None:
        with self._lock:
            hit = self._items.get(digest)
            if hit is not None:
                self._items.move_to_end(digest)
            return hit

    def put(self, up: Upload) -> None:
        with self._lock:
            self._items[up.digest] = up
            self._items.move_to_end(up.digest)
            while len(self._items) > self.entries:
                self._items.popitem(last=False)

    def __len__(self):
        return len(self._items)


CACHE = UploadCache()
SESSIONS = UploadCache(2)
_slots = threading.BoundedSemaphore(PARALLEL)
_ctx = None
_ctx_lock = threading.Lock()


def _context():
    """A forkserver: children fork from a small single-threaded process, never from the threaded server."""
    global _ctx
    with _ctx_lock:
        if _ctx is None:
            ctx = multiprocessing.get_context("forkserver")
            # the readers fork from a process that holds the explorer and its compiled loops already
            ctx.set_forkserver_preload(["explorer.app.uploads", "explorer.dynamics.warm"])
            _short_socket_folder()
            with _same_package_in_children():
                from multiprocessing import forkserver

                forkserver.ensure_running()  # started now, with this package first on its path
            _ctx = ctx
        return _ctx


def start_readers() -> None:
    """The readers' forkserver started now (it imports and warms up for seconds): the first upload waits for none."""
    try:
        _context()
    except Exception:  # noqa: BLE001, S110 - the first upload tries again and answers with the reason
        pass


@contextlib.contextmanager
def _same_package_in_children():
    """The forkserver is a fresh interpreter, and Python 3.11's does not take the server's sys.path: a child
    would import whichever `explorer` its default path finds (an installed copy, not the checkout launch.py
    runs from). This package's folder goes first on PYTHONPATH while the forkserver starts (it and every
    reader forked from it keep it); this process's own environment is then put back as it was, so that no
    other process it starts inherits the change."""
    root = str(Path(__file__).resolve().parents[2])
    old = os.environ.get("PYTHONPATH")
    paths = [p for p in (old or "").split(os.pathsep) if p]
    os.environ["PYTHONPATH"] = os.pathsep.join([root, *(p for p in paths if p != root)])
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old


def _short_socket_folder():
    """multiprocessing binds the forkserver's socket in its temp folder, made on first use in tempfile's
    folder; an AF_UNIX path over ~107 bytes cannot be bound, and every upload would fail. Under a long
    temp folder (a deep TMPDIR, a test runner's) that folder is made in /tmp instead."""
    from multiprocessing import util

    if len(tempfile.gettempdir()) > 60 and os.path.isdir("/tmp"):
        old, tempfile.tempdir = tempfile.tempdir, "/tmp"
        try:
            util.get_temp_dir()  # made now and kept for the process
        finally:
            tempfile.tempdir = old


def _model_job(path: str):
    """In the child: the model at `path`, its meshes (notes for those skipped), and one evaluation."""
    import explorer
    from explorer.osim.meshes import body_meshes

    model = explorer.read_osim(path)
    notes: list[str] = []
    meshes = {b: tuple(body_meshes(model, b, notes)) for b in model.bodies}
    explorer.evaluate(model, CHECK_POSTURE)
    return model, meshes, notes


def _trial_job(path: str, model=None):
    from explorer.trials import trial

    return trial.read_trial(path, model)


def _stance_job(path: str, time):
    from explorer.trials import trial

    return trial.right_foot_stance(path, time)


def _forces_job(path: str):
    from explorer.trials import force_file

    return force_file.read_force_file(path)


def _session_job(path: str):
    """In the child: the OpenCap session .zip at `path` (checked and extracted by read_session, which removes
    what it extracted), its model evaluated once."""
    import explorer
    from explorer.trials.session import read_session

    s = read_session(path)
    explorer.evaluate(s.model, CHECK_POSTURE)
    return s


def _child(conn, job, path: str, args):
    try:
        conn.send(("ready",))  # the time limit counts from here: the file's own reading, not the start-up
        conn.send(("ok", job(path, *args)))
    except (ModelError, InputError) as e:
        conn.send(("refused", str(e).splitlines()[0] if str(e) else type(e).__name__))
    except Exception as e:  # noqa: BLE001 - a hostile file may break a reader in any way: a refusal
        conn.send(("refused", f"not a file this explorer can read ({type(e).__name__}: {str(e)[:160]})"))
    finally:
        conn.close()


def _checked(name: str, data: bytes, max_bytes: int, suffixes) -> str:
    name = safe_name(name, suffixes)
    if len(data) > max_bytes:
        raise InputError(f"{name}: {len(data) / 1e6:.1f} MB, over the {max_bytes / 1e6:.0f} MB upload limit")
    return name


def read_model_upload(name: str, data: bytes, *, max_bytes: int = MAX_BYTES, seconds: float = SECONDS,
                      cache: UploadCache | None = CACHE) -> Upload:
    """The uploaded .osim `data` read safely (see the module docstring). ModelError/InputError, one line
    naming the file, if it is too large, too slow, or not a model the explorer can evaluate."""
    name = _checked(name, data, max_bytes, (".osim",))
    digest = hashlib.sha256(data).hexdigest()
    hit = cache.get(digest) if cache is not None else None
    if hit is not None:  # the same content, under the name this upload was given (not the first one's)
        return hit if hit.name == name else replace(hit, name=name)
    model, meshes, notes = run_reader(_model_job, name, data, seconds, ModelError)
    model = replace(model, source=f"upload/{digest[:16]}/{name}", osim_bytes=data)  # the same bytes, not a copy
    up = Upload(name, digest, model, meshes, tuple(notes), data)
    if cache is not None:
        cache.put(up)
    return up


def read_trial_upload(name: str, data: bytes, model=None, *, max_bytes: int = MAX_BYTES, seconds: float = SECONDS):
    """An uploaded trial (.mot/.sto coordinates, read with `model`'s own coordinates and signs, or a .csv of
    sagittal angles), read like a model upload."""
    name = _checked(name, data, max_bytes, (".mot", ".sto", ".csv"))
    if model is not None and model.osim_bytes is not None:
        model = replace(model, osim_bytes=None)  # the child needs the model, not its file's bytes too
    return run_reader(_trial_job, name, data, seconds, InputError, model)


def read_forces_upload(name: str, data: bytes, *, max_bytes: int = MAX_BYTES, seconds: float = SECONDS):
    """An uploaded OpenSim force file (.sto/.mot/.csv: StaticOptimization's, CMC's), read like a trial upload:
    an explorer.trials.force_file.ForceFile."""
    name = _checked(name, data, max_bytes, (".sto", ".mot", ".csv"))
    return run_reader(_forces_job, name, data, seconds, InputError)


def read_session_upload(name: str, data: bytes, *, max_bytes: int = SESSION_MAX_BYTES, seconds: float = SESSION_SECONDS,
                        cache: UploadCache | None = SESSIONS):
    """An uploaded OpenCap session .zip (explorer.trials.session: entry names, sizes and inflated bytes
    checked), read like a model upload: a Session whose model's source is "upload/<digest[:16]>/<model file>"
    and holds its .osim bytes. Identical zips share one Session."""
    name = _checked(name, data, max_bytes, (".zip",))
    digest = hashlib.sha256(data).hexdigest()
    hit = cache.get(digest) if cache is not None else None
    if hit is not None:  # the same Session (one model, one cache entry), under this upload's name
        return hit.session if hit.session.source == name else replace(hit.session, source=name)
    s = run_reader(_session_job, name, data, seconds, InputError)
    s = replace(s, source=name, model=replace(s.model, source=f"upload/{digest[:16]}/{s.model_file}"))
    if cache is not None:
        cache.put(SessionUpload(digest, s))
    return s


@dataclass(frozen=True)
class SessionUpload:
    digest: str
    session: object  # explorer.trials.session.Session


def read_stance_upload(name: str, data: bytes, time, *, max_bytes: int = MAX_BYTES, seconds: float = SECONDS):
    """(T,) bool right-foot stance at the trial's `time` from an uploaded GRF .mot/.sto."""
    name = _checked(name, data, max_bytes, (".mot", ".sto"))
    return run_reader(_stance_job, name, data, seconds, InputError, time)


def run_reader(job, name: str, data: bytes, seconds: float, error=ModelError, *args):
    """job(path, *args) in a child process on `data` saved as `name` in a fresh temporary folder, within
    `seconds` (killed past them, and while waiting for a free slot); the folder is removed at once.
    `error`(one line naming the file) on any refusal."""
    if not _slots.acquire(timeout=seconds):
        raise error(f"{name}: the server is busy reading other uploads; try again")
    try:
        return _run(job, name, data, seconds, error, args)
    finally:
        _slots.release()


def _run(job, name, data, seconds, error, args):
    folder = Path(tempfile.mkdtemp(prefix="explorer_upload_"))
    proc = None
    try:
        path = folder / name
        path.write_bytes(data)
        ctx = _context()
        parent, child = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_child, args=(child, job, str(path), args), daemon=True)
        proc.start()
        child.close()
        try:
            # a busy machine may be slow to start the reader: that is not the file's doing
            msg = parent.recv() if parent.poll(START_SECONDS) else ("not started",)
            if msg == ("ready",):
                msg = parent.recv() if parent.poll(seconds) else None
        except EOFError:  # the child died (e.g. out of memory)
            msg = ("refused", "the reader stopped before finishing (file too complex?)")
        finally:
            parent.close()
        if msg is None:
            raise error(f"{name}: reading took longer than {seconds:.0f} s; refused")
        if msg == ("not started",):
            raise error(f"{name}: the server is too busy to start a reader (none within {START_SECONDS:.0f} s); try again")
        if msg[0] != "ok":
            why = msg[1].replace(str(path), name).replace(str(folder), "")
            raise error(why if why.startswith(name) else f"{name}: {why}")
        return msg[1]
    finally:
        if proc is not None:
            if proc.is_alive():
                proc.kill()
            proc.join(5)
            proc.close()
        shutil.rmtree(folder, ignore_errors=True)
