"""The camera of one tab's 3D view: framed on a box, kept until the browser shows it, and Reset view."""

from __future__ import annotations

import numpy as np

from explorer.app.view_geometry import CAMERA_FOV, INITIAL_CAMERA, framing


class CameraFraming:
    """Where one client's camera looks (owned by the tab's Scene). The browser's canvas, once mounted,
    starts from viser's initial camera over anything sent before; so until the browser reports the
    framed camera, each camera report it sends is answered with the framing again (at most 10 times).
    Afterwards the camera is the user's, except that a report of viser's initial camera itself (its canvas
    mounted again, which no orbit lands on exactly) is answered with the framing again (at most 3 times)."""

    def __init__(self, client):
        self.client = client
        self.target = None  # (look_at, position) of the framing, for Reset view
        self._box = None
        self._confirm = 0  # re-framings left until the browser reports the framed camera
        self._remounts = 3  # viser's initial camera reported after the framing was shown: framed again this often

    def frame(self, lo, hi):
        if self._box is None:  # the first framing: listen to the browser's camera reports
            self.client.camera.on_update(self._reported)
        self._box, self._confirm = (lo, hi), 10
        self._aim()

    def _aim(self):
        cam = self.client.camera
        try:
            aspect = cam.image_width / cam.image_height if cam.image_height > 0 else None
        except AssertionError:  # no camera message from the client yet
            aspect = None
        self.target = framing(*self._box, aspect)
        self.reset_view()

    def _reported(self, cam):
        if self._confirm <= 0:
            if self._remounts <= 0 or not _at(cam, *INITIAL_CAMERA):
                return  # the user's camera
            self._remounts -= 1
            self._confirm = 10  # viser's client put its initial camera back: the framing again
        look, pos = self.target
        if _at(cam, pos, look):
            self._confirm = 0  # the browser shows the framing: from now on the camera is the user's
        else:
            self._confirm -= 1
            self._aim()  # again, with the canvas's aspect now known

    def reset_view(self):
        if self.target is None:
            return
        look, pos = self.target
        cam = self.client.camera
        with self.client.atomic():
            cam.up_direction = (0.0, 1.0, 0.0)
            cam.fov = CAMERA_FOV
            cam.position = pos
            cam.look_at = look


def _at(cam, position, look_at) -> bool:
    """The reported camera is at `position` looking at `look_at` (m, to 0.1 mm)."""
    return bool(np.allclose(cam.position, position, atol=1e-4) and np.allclose(cam.look_at, look_at, atol=1e-4))
