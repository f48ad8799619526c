"""The PNG export without a browser: the export camera, the body's points, legend and caption."""

import io

import numpy as np
import pytest
from PIL import Image

import explorer
from explorer.app import exporting
from explorer.app.view_geometry import CAMERA_FOV, PLANE_Z, merged_body_meshes


def box_of(uv):
    return uv.min(axis=0), uv.max(axis=0)


def test_sagittal_quaternion_is_the_camera_on_plus_z_looking_down_minus_z():
    r = exporting.quat_to_matrix(exporting.SAGITTAL_WXYZ)
    assert np.allclose(r, np.diag([1, -1, -1]))  # columns: right = +x, down = -y, forward = -z
    # a point straight ahead projects to the centre, one above it to the upper half
    uv = exporting.project([[0, 0, 0], [0, 0.1, 0], [0.1, 0, 0]], exporting.SAGITTAL_WXYZ, (0, 0, 2), 0.7, 1.5)
    assert np.allclose(uv[0], 0.5) and uv[1, 1] < 0.5 and uv[2, 0] > 0.5


@pytest.mark.parametrize("aspect", [16 / 9, 4 / 3, 1.0])
def test_export_camera_centres_the_body_and_fills_the_height(aspect):
    # a tall, off-centre, deep cloud (a seated body is 1.3 m tall, 0.7 m long, 0.4 m deep)
    rng = np.random.default_rng(0)
    pts = rng.random((500, 3)) * [0.7, 1.3, 0.4] + [-0.6, 0.0, -0.1]
    pos, look = exporting.export_camera(pts, aspect, CAMERA_FOV)
    uv = exporting.project(pts, exporting.SAGITTAL_WXYZ, pos, CAMERA_FOV, aspect)
    lo, hi = box_of(uv)
    assert (lo + hi) / 2 == pytest.approx([0.5, 0.5], abs=1e-6)
    assert hi[1] - lo[1] == pytest.approx(exporting.FILL_HEIGHT, abs=1e-6)
    assert hi[0] - lo[0] <= exporting.FILL_WIDTH + 1e-9
    assert np.allclose((look - pos) / np.linalg.norm(look - pos), [0, 0, -1])


def test_a_wide_body_is_bounded_by_the_width_instead():
    pts = np.array([[-2.0, 0, 0], [2.0, 0.5, 0], [0, 0, 0.1]])
    pos, _ = exporting.export_camera(pts, 16 / 9, CAMERA_FOV)
    lo, hi = box_of(exporting.project(pts, exporting.SAGITTAL_WXYZ, pos, CAMERA_FOV, 16 / 9))
    assert hi[0] - lo[0] == pytest.approx(exporting.FILL_WIDTH, abs=1e-6)
    assert hi[1] - lo[1] < exporting.FILL_HEIGHT
    assert (lo + hi) / 2 == pytest.approx([0.5, 0.5], abs=1e-6)


def test_an_orbited_view_is_framed_too():
    q = np.array([np.cos(0.4), 0.3, np.sin(0.4), 0.1])  # some 3/4 view
    pts = np.random.default_rng(2).random((300, 3)) * [0.7, 1.3, 0.4]
    pos, _ = exporting.export_camera(pts, 16 / 9, CAMERA_FOV, q)
    lo, hi = box_of(exporting.project(pts, q, pos, CAMERA_FOV, 16 / 9))
    assert (lo + hi) / 2 == pytest.approx([0.5, 0.5], abs=1e-5)
    assert max(hi[1] - lo[1], (hi[0] - lo[0]) * exporting.FILL_HEIGHT / exporting.FILL_WIDTH) == \
        pytest.approx(exporting.FILL_HEIGHT, abs=1e-5)


def test_bad_aspect_is_refused():
    with pytest.raises(ValueError, match="aspect"):
        exporting.export_camera(np.zeros((3, 3)), 0.0, CAMERA_FOV)


def test_body_points_cover_bones_muscles_and_links():
    model = explorer.load_model()
    res = explorer.evaluate(model, [[0, 0, 90, -90, 0]])
    meshes = {b: merged_body_meshes(model, b) for b in res.bodies}
    p = exporting.body_points(res, meshes, PLANE_Z)
    lo, hi = p.min(0), p.max(0)
    # seated: head top above 1.2 m, feet on the floor, knees ahead of the hips
    assert hi[1] > 1.2 and lo[1] < 0.02 and -0.05 < hi[0] - 0.15 < 0.2
    assert hi[2] >= PLANE_Z  # the 4-link model drawn in front
    assert len(p) > 1000


def test_caption_names_model_posture_and_quantity():
    c = exporting.caption("gait10dof18musc", (0, 90, -90, -15), "Support potential", "u")
    assert c.startswith("gait10dof18musc")
    assert "\u03b81 0\u00b0" in c and "\u03b83 \u221290\u00b0" in c and "pelvic tilt \u221215\u00b0" in c
    assert "Support potential" in c and "\n" not in c


def test_overlay_draws_a_bar_at_the_right_and_a_caption_at_the_bottom():
    o = exporting.overlay(1920, 1080, 5.0, "Support potential", "u", "a caption line")
    assert o.shape == (1080, 1920, 4)
    ink = o[..., 3] > 0
    rows, cols = np.nonzero(ink)
    bar = ink[:, 1700:]
    assert bar[300:800].mean() > 0.05  # the colour bar and its ticks
    assert ink[1000:, :600].any() and not ink[100:900, 300:1500].any()  # caption low, centre free
    plain = exporting.overlay(1920, 1080, None, caption_text=None)
    assert plain[..., 3].max() == 0


def test_finish_composites_on_white_or_keeps_transparency():
    render = np.zeros((40, 60, 4), np.uint8)
    render[10:30, 20:40] = (200, 30, 30, 255)  # a red body on a transparent background
    over = np.zeros_like(render)
    over[0:5, 0:5] = (0, 0, 0, 255)
    white = np.asarray(Image.open(io.BytesIO(exporting.finish(render, False, over))))
    assert white.shape == (40, 60, 3) and tuple(white[35, 55]) == (255, 255, 255)
    assert tuple(white[20, 30]) == (200, 30, 30) and tuple(white[2, 2]) == (0, 0, 0)
    clear = np.asarray(Image.open(io.BytesIO(exporting.finish(render, True, None))))
    assert clear.shape == (40, 60, 4) and clear[35, 55, 3] == 0 and clear[20, 30, 3] == 255


class FakeCamera:
    fov = CAMERA_FOV
    wxyz = exporting.SAGITTAL_WXYZ
    image_width, image_height = 1000, 700


class FakeClient:
    """Renders the projected points as black dots: what a browser would draw for the camera it was given."""

    def __init__(self, points, cap=None):
        self.camera, self.points, self.cap, self.calls = FakeCamera(), points, cap, []

    def get_render(self, h, w, transport_format, timeout, wxyz, position, fov):
        self.calls.append((w, h))
        if self.cap and w > self.cap:
            raise TimeoutError("drawing buffer too large")
        img = np.full((h, w, 4), 255, np.uint8)
        uv = exporting.project(self.points, wxyz, position, fov, w / h)
        x = np.clip((uv[:, 0] * w).astype(int), 0, w - 1)
        y = np.clip((uv[:, 1] * h).astype(int), 0, h - 1)
        img[y, x] = (0, 0, 0, 255)
        return img


@pytest.mark.parametrize("cap", [None, 1200])
def test_screenshot_frames_the_body_for_the_image_not_the_window(cap):
    rng = np.random.default_rng(3)
    pts = rng.random((3000, 3)) * [0.7, 1.3, 0.4] + [-1.5, 0, 0]  # far left of the user's view
    client = FakeClient(pts, cap)
    png = exporting.screenshot_png(client, 1920, 1080, False, points=pts)
    img = np.asarray(Image.open(io.BytesIO(png)).convert("L"))
    assert img.shape == (1080, 1920)
    ys, xs = np.nonzero(img < 128)
    assert abs((xs.min() + xs.max()) / 2 - 960) < 0.02 * 1920
    assert (ys.max() - ys.min()) > 0.75 * 1080
    assert client.calls[-1] == ((1920, 1080) if cap is None else (1000, 562))
