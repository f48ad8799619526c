"""explorer/app/camera.py: the framing is sent again on each browser camera report until the browser
reports it, then the camera is the user's; Reset view returns to it."""

from contextlib import nullcontext

import numpy as np

from explorer.app.camera import CameraFraming


class FakeCamera:
    def __init__(self):
        object.__setattr__(self, "position", np.array([0.05, 0.75, 2.8]))
        object.__setattr__(self, "look_at", np.array([0.05, 0.75, 0.08]))
        self.up_direction = self.fov = None
        self.image_width = self.image_height = 0
        self.listeners, self.sent = [], []

    def on_update(self, fn):
        self.listeners.append(fn)

    def __setattr__(self, name, value):
        if name == "position" and hasattr(self, "sent"):
            self.sent.append(np.asarray(value, float))
        object.__setattr__(self, name, np.asarray(value, float) if name in ("position", "look_at") else value)

    def report(self, position, look_at, width=1000, height=800):
        """The browser sends its camera."""
        object.__setattr__(self, "position", np.asarray(position, float))
        object.__setattr__(self, "look_at", np.asarray(look_at, float))
        self.image_width, self.image_height = width, height
        for fn in self.listeners:
            fn(self)


class FakeClient:
    def __init__(self):
        self.camera = FakeCamera()

    def atomic(self):
        return nullcontext()


def test_framing_is_repeated_until_the_browser_shows_it_then_left_to_the_user():
    client = FakeClient()
    cam, framing = client.camera, CameraFraming(client)
    framing.frame(np.array([-0.5, 0.0, 0.0]), np.array([0.5, 1.8, 0.3]))
    look, pos = framing.target
    assert len(cam.sent) == 1 and np.allclose(cam.sent[-1], pos)
    initial = ([0.05, 0.75, 2.8], [0.05, 0.75, 0.08])
    cam.report(*initial)  # the canvas mounted on viser's initial camera: framed again, with its aspect
    assert len(cam.sent) == 2
    look, pos = framing.target
    cam.report(pos, look)  # the browser shows the framing
    cam.report([0.9, 1.1, 2.0], look)  # the user moves the camera afterwards: left alone
    assert len(cam.sent) == 2
    framing.reset_view()
    assert np.allclose(cam.sent[-1], pos) and np.allclose(cam.look_at, look)


def test_viser_s_initial_camera_reported_after_the_framing_is_framed_again():
    """viser's client may put its initial camera back after it showed the framing (its canvas mounted again):
    that exact camera is answered with the framing until shown again, a few times per tab at most; any other
    camera stays the user's."""
    from explorer.app.view_geometry import INITIAL_CAMERA

    client = FakeClient()
    cam, framing = client.camera, CameraFraming(client)
    framing.frame(np.array([-0.5, 0.0, 0.0]), np.array([0.5, 1.8, 0.3]))
    cam.report(*INITIAL_CAMERA)
    look, pos = framing.target
    cam.report(pos, look)  # shown
    sent = len(cam.sent)
    cam.report(*INITIAL_CAMERA)  # the canvas mounted again
    assert len(cam.sent) == sent + 1 and np.allclose(cam.sent[-1], pos)
    cam.report(pos, look)  # shown again
    cam.report([0.9, 1.1, 2.0], look)  # the user's orbit
    assert len(cam.sent) == sent + 1
    for _ in range(40):  # a browser that keeps going back to the initial camera: answered a bounded number of times
        cam.report(*INITIAL_CAMERA)
    assert len(cam.sent) <= sent + 1 + 2 * 10


def test_a_browser_that_never_shows_the_framing_is_answered_ten_times_at_most():
    client = FakeClient()
    cam, framing = client.camera, CameraFraming(client)
    framing.frame(np.zeros(3), np.ones(3))
    for _ in range(30):
        cam.report([9.0, 9.0, 9.0], [0.0, 0.0, 0.0])
    assert len(cam.sent) == 1 + 10
