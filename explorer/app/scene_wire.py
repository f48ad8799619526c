"""Scene node changes sent to one browser for a few microseconds each: the tab's scene sends ~30 of them
per posture update, and 30 tabs dragging sliders send ~4,500 a second through one Python process.

viser's property setters re-check and re-cast every value (np.allclose, type hints, two copies): ~75 us
of the ~90 us a changed position costs. The scene has already decided that the value changed, so
`send` queues the very message viser's setter would queue (SetPositionMessage, SetOrientationMessage,
SceneNodeUpdateMessage, through the node's own scene API, so it is owner-stamped and coalesced the same
way) and keeps the handle's server-side value in step (reading `handle.points` still gives what the
browser shows). Anything else, or a viser whose internals differ, goes through the ordinary setter.
"""

from __future__ import annotations

import numpy as np
from viser import _messages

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
    current = getattr(impl.props, prop, None) if prop in _ARRAYS else None
    if not isinstance(current, np.ndarray):
        setattr(handle, prop, value)
        return
    wire = np.array(value, dtype=current.dtype)  # a private copy for the wire, in the declared dtype
    setattr(impl.props, prop, wire.copy())  # the server's own copy (never the one being serialised)
    api._queue_scene_message(_messages.SceneNodeUpdateMessage(impl.name, {prop: wire}))
