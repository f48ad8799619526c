"""The one door to viser's private API: everything the explorer needs that viser has no public call for.

viser is pinned to the range tested here (pyproject.toml, `TESTED`); `check_version` refuses any other
at start-up, naming both, so that a new viser release cannot change the explorer's behaviour silently.
Every name below that starts with an underscore, and viser's `_messages`, is internal to viser.

- Scene changes as viser's own messages (`send`): the scene sends ~30 per posture update and a class
  of 30 dragging sliders ~4,500 a second through one process; viser's property setters re-check and
  re-cast every value (np.allclose, type hints, two copies): ~75 us of the ~90 us a changed position
  costs. `send` queues the very message the setter would queue (SetPositionMessage,
  SetOrientationMessage, SceneNodeUpdateMessage, through the node's own scene API, so it is
  owner-stamped and coalesced the same way) and keeps the handle's server-side value in step; `send_arrays`
  sends several array properties of one node in one such message.
- A script run once in the page (`run_javascript`).
- Checks in front of viser's own handlers of a tab's GUI messages (`guard_gui_messages`).
- An image handle that keeps no copy of its pixels (`drop_image_pixels`).
- A tab's remote address (`remote_address`).
- The port shared by a room's worker processes (`share_port`).
- Every file uploaded through a button, once each (`upload_files`): viser sets the button's value and then
  hands the callback only the button, so a callback reading the value can get the next upload's file.
- Type hints once per props class (`share_prop_hints`): each handle computes the type hints of its props
  class (typing.get_type_hints, 0.03-0.05 ms) the first time a property is set, once per handle, not per
  class: a tab has ~250 handles.
"""

from __future__ import annotations

import functools
import typing
from importlib.metadata import PackageNotFoundError, version

import numpy as np
from viser import _assignable_props_api, _messages

TESTED = ("1.1.1", "1.2")  # viser >= TESTED[0], < TESTED[1]: the range the test suite ran on


class ViserVersionError(RuntimeError):
    pass


def _parts(v: str) -> tuple[int, ...]:
    out = []
    for p in v.split("."):
        digits = "".join(ch for ch in p if ch.isdigit()) if p else ""
        if not digits:
            break
        out.append(int(digits))
        if not p.isdigit():
            break
    return tuple(out)


def installed_version() -> str:
    try:
        return version("viser")
    except PackageNotFoundError:
        import viser

        return getattr(viser, "__version__", "0")


def check_version(found: str | None = None) -> None:
    """ViserVersionError unless the installed viser is in the tested range."""
    found = installed_version() if found is None else found
    lo, hi = TESTED
    if not _parts(lo) <= _parts(found) < _parts(hi):
        raise ViserVersionError(f"viser {found} is installed; the explorer is tested with viser >= {lo}, < {hi} "
                                f"(pip install 'viser>={lo},<{hi}')")


# ---------------------------------------------------------------- type hints once per props class
_HINTS: dict = {}


def _prop_hints(handle) -> dict:
    """viser's `_prop_hints`, computed once per props class (viser: once per handle)."""
    cls = type(handle._impl.props)
    hints = _HINTS.get(cls)
    if hints is None:
        hints = _HINTS[cls] = typing.get_type_hints(cls)
    return hints


def share_prop_hints() -> None:
    """viser's handles find their props' type hints in one table per props class."""
    base = _assignable_props_api.AssignablePropsBase
    if isinstance(base.__dict__.get("_prop_hints"), functools.cached_property):
        base._prop_hints = property(_prop_hints)


# ---------------------------------------------------------------- scene changes as viser's own messages
_POSE = {"position": (3, _messages.SetPositionMessage), "wxyz": (4, _messages.SetOrientationMessage)}
_ARRAYS = frozenset({"points", "colors", "vertices", "batched_positions", "batched_wxyzs", "batched_scales"})


def send(handle, prop: str, value) -> None:
    """`handle.prop = value`, sent at once (the caller knows it changed)."""
    impl = getattr(handle, "_impl", None)
    api = getattr(impl, "api", None)
    if api is None or getattr(impl, "removed", True) or not hasattr(api, "_queue_scene_message"):
        setattr(handle, prop, value)  # not a viser scene node as we know it (or removed: viser says so)
        return
    if prop in _POSE:
        n, message = _POSE[prop]
        v = np.asarray(value, np.float64).reshape(-1)
        current = getattr(impl, prop, None)
        if v.shape != (n,) or not isinstance(current, np.ndarray) or current.shape != (n,):
            setattr(handle, prop, value)
            return
        current[:] = v
        api._queue_scene_message(message(impl.name, tuple(v.tolist())))
        return
    if not send_arrays(handle, {prop: value}):
        setattr(handle, prop, value)


def send_arrays(handle, values: dict) -> bool:
    """`handle.prop = value` for each array property of `values` at once: one SceneNodeUpdateMessage (viser's
    setter sends one per property). False, and nothing sent, where one of them is not an array property of
    a live viser scene node as we know it."""
    impl = getattr(handle, "_impl", None)
    api = getattr(impl, "api", None)
    if api is None or getattr(impl, "removed", True) or not hasattr(api, "_queue_scene_message"):
        return False
    wires = {}
    for prop, value in values.items():
        current = getattr(impl.props, prop, None) if prop in _ARRAYS else None
        if not isinstance(current, np.ndarray):
            return False
        wires[prop] = np.array(value, dtype=current.dtype)  # a private copy for the wire, in the declared dtype
    for prop, wire in wires.items():
        setattr(impl.props, prop, wire.copy())  # the server's own copy (never the one being serialised)
    api._queue_scene_message(_messages.SceneNodeUpdateMessage(impl.name, wires))
    return True


# ---------------------------------------------------------------- the page
def run_javascript(client, source: str) -> None:
    """Run `source` once in this tab's page."""
    client.gui._websock_interface.queue_message(_messages.RunJavascriptMessage(source=source))


# ---------------------------------------------------------------- a tab's GUI messages, checked first
def guard_gui_messages(client, on_update, on_upload) -> None:
    """Call, before viser applies them, `on_update(handle, updates)` for each GUI value message of this
    tab (`updates`: the dict of properties the browser sent, which the call may edit: a key it deletes
    is not applied) and `on_upload(filename, size_bytes, part_count) -> bool` for each upload start
    (False: viser ignores the transfer).

    A tab's widgets are its own (client.gui): viser's echo of each value a browser sends to the
    widget's other clients (`sync_cb`) has none to reach, and queued a message per slider move that
    woke the tab's sender only to skip it: dropped for the widgets of this tab."""
    gui = client.gui

    def check_update(_client_id, msg: _messages.GuiUpdateMessage):
        handle = gui._gui_input_handle_from_uuid.get(msg.uuid)
        if handle is not None:
            handle._impl.sync_cb = None  # see below
            on_update(handle, msg.updates)

    def check_upload(_client_id, msg: _messages.FileTransferStartUpload):
        if not on_upload(msg.filename, msg.size_bytes, msg.part_count):
            msg.source_component_uuid = "\0refused"  # viser ignores a transfer for an unknown widget

    handlers = client._websock_connection._incoming_handlers
    handlers.setdefault(_messages.GuiUpdateMessage, []).insert(0, check_update)
    handlers.setdefault(_messages.FileTransferStartUpload, []).insert(0, check_upload)


def resend_value(handle) -> None:
    """Send the handle's server-side value to the browser again (its widget shows it once more)."""
    handle._queue_update("value", handle.value)


# ---------------------------------------------------------------- images and addresses
def drop_image_pixels(handle, image) -> None:
    """Leave the image handle holding one pixel broadcast to the image's shape, not its own copy."""
    img = np.asarray(image)
    if img.ndim == 3 and img.size and hasattr(handle, "_image"):
        handle._image = np.broadcast_to(img[:1, :1].copy(), img.shape)


_upload_classes: dict = {}


def upload_files(button):
    """A function giving, once each and oldest first, the files viser set on the upload `button` (viser's
    `_finish_file_upload` sets `handle._impl.value`, then submits one callback per file). Falls back to the
    button's current value where viser's handle is not as expected."""
    from collections import deque

    impl = getattr(button, "_impl", None)
    files: deque = deque()
    try:
        cls = type(impl)
        sub = _upload_classes.get(cls)
        if sub is None:
            sub = _upload_classes[cls] = type(f"Captured{cls.__name__}", (cls,), {"value": property(_get, _put)})
        impl.__dict__["_captured"] = files
        impl.__class__ = sub
    except (TypeError, AttributeError):
        return lambda: button.value
    return lambda: files.popleft() if files else button.value


def _get(impl):
    return impl.__dict__["value"]


def _put(impl, v):
    impl.__dict__["value"] = v
    if v is not None and hasattr(v, "content"):
        impl.__dict__["_captured"].append(v)


def remote_address(server, client_id) -> str:
    """The tab's remote IP; '' when viser does not say."""
    try:
        return str(server._websock_server._live_connections[client_id].remote_address[0])
    except (AttributeError, KeyError, IndexError, TypeError):
        return ""


def share_port() -> None:
    """This process's viser server binds its port with SO_REUSEPORT (a room's worker processes, each with a server
    on the one port: Linux hands each new connection, a browser tab's websocket, to one of them). viser calls
    websockets' `serve` by its module attribute; the keyword reaches asyncio's `create_server`."""
    import websockets.asyncio.server as ws_server

    serve = ws_server.serve
    if getattr(serve, "shares_port", False):
        return

    @functools.wraps(serve)
    def shared(*args, **kwargs):
        kwargs.setdefault("reuse_port", True)
        return serve(*args, **kwargs)

    shared.shares_port = True
    ws_server.serve = shared
