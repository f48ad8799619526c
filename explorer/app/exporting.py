"""Slide-ready PNGs of a client's 3D view: a camera framed for the export's own aspect ratio (the body
centred, filling most of the height), rendered off screen without moving the user's camera, with an
optional colour legend and one-line caption composited on it."""

from __future__ import annotations

import io
import logging

import numpy as np
from PIL import Image

from explorer.figures import muscle_paths

log = logging.getLogger("explorer.app")

SIZES = {"1920\u00d71080": (1920, 1080), "3840\u00d72160": (3840, 2160), "1280\u00d7720": (1280, 720),
         "2560\u00d71440": (2560, 1440)}
MAX_SIZE = (3840, 2160)
TIMEOUT = 20.0
FILL_HEIGHT = 0.8  # share of the image height the body's projected box spans
FILL_WIDTH = 0.9  # at most this share of the width (0.72 with the legend, which sits at the right)
LEGEND_FILL_WIDTH = 0.72


# ---------------------------------------------------------------- the export camera (pure)
def quat_to_matrix(wxyz) -> np.ndarray:
    w, x, y, z = np.asarray(wxyz, float) / np.linalg.norm(wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


SAGITTAL_WXYZ = (0.0, 1.0, 0.0, 0.0)  # on +Z looking at -Z, image up = +Y (viser's OpenCV camera axes)


def project(points, wxyz, position, fov, aspect) -> np.ndarray:
    """(P, 2) image coordinates in [0, 1] (x right, y down) of world points (P, 3) seen by a pinhole camera
    (viser's convention: camera x right, y down, z forward; `fov` vertical, rad; aspect = width / height)."""
    r = quat_to_matrix(wxyz)
    c = (np.asarray(points, float) - np.asarray(position, float)) @ r
    t = np.tan(fov / 2)
    return np.stack([0.5 + c[:, 0] / c[:, 2] / (2 * t * aspect), 0.5 + c[:, 1] / c[:, 2] / (2 * t)], axis=1)


def export_camera(points, aspect: float, fov: float, wxyz=SAGITTAL_WXYZ, fill_height=FILL_HEIGHT,
                  fill_width=FILL_WIDTH, iterations=30):
    """(position (3,), look_at (3,)) of a camera with orientation `wxyz` whose image (aspect = width / height,
    vertical `fov` rad) has the points' projected box centred and spanning `fill_height` of the height, or
    `fill_width` of the width if that binds first. Perspective makes the box slightly asymmetric; a few
    fixed-point steps on the camera's lateral offset and distance centre it exactly."""
    if not (np.isfinite(aspect) and aspect > 0 and 0 < fov < np.pi):
        raise ValueError(f"export camera: aspect {aspect!r} and fov {fov!r} must be positive (fov < pi)")
    p = np.asarray(points, float).reshape(-1, 3)
    r = quat_to_matrix(wxyz)
    c0 = (p.min(axis=0) + p.max(axis=0)) / 2
    q = (p - c0) @ r  # camera axes: x right, y down, z forward
    tv, tu = np.tan(fov / 2) * fill_height, np.tan(fov / 2) * aspect * fill_width
    a = b = 0.0
    d = 1.0
    for _ in range(iterations):
        # distance: the binding point just touches the allowed half-extent
        d = max(float(np.max(np.maximum(np.abs(q[:, 1] - b) / tv, np.abs(q[:, 0] - a) / tu) - q[:, 2])), 1e-3)
        z = q[:, 2] + d
        u, v = (q[:, 0] - a) / z, (q[:, 1] - b) / z
        du, dv = (u.max() + u.min()) / 2, (v.max() + v.min()) / 2
        if abs(du) < 1e-9 and abs(dv) < 1e-9:
            break
        zc = float(np.median(z))
        a, b = a + du * zc, b + dv * zc
    position = c0 + r @ np.array([a, b, -d])
    look_at = position + r[:, 2] * d
    return position, look_at


def body_points(res, mesh_cache, plane_z: float, frame: int = 0, per_body: int = 400) -> np.ndarray:
    """(P, 3) world points of everything the 3D view draws for posture `frame`: a few hundred vertices of
    each bone mesh, the muscle path points, the 4-link joints and COMs (drawn in the plane z = plane_z)."""
    pts = [np.c_[res.planar.joints[frame], np.full(len(res.planar.joints[frame]), plane_z)],
           np.c_[res.planar.link_com[frame], np.full(len(res.planar.link_com[frame]), plane_z)]]
    pts.append(muscle_paths.drawn_paths(res)[0][frame])
    for bi, b in enumerate(res.bodies):
        m = mesh_cache.get(b)
        if m is None:
            continue
        v = np.asarray(m[0][:: max(1, len(m[0]) // per_body)], float)
        x = res.body_transforms[frame, bi]
        pts.append(v @ x[:3, :3].T + x[:3, 3])
    return np.concatenate(pts)


# ---------------------------------------------------------------- legend and caption (matplotlib + PIL)
def caption(model_name: str, posture, quantity: str, unit: str, theta0: float = 0.0) -> str:
    """One line: model, posture (degrees), quantity."""
    t1, t2, t3, tilt = (float(v) + 0.0 for v in posture)
    foot = f"\u03b80 {theta0:.0f}\u00b0, " if theta0 else ""
    s = (f"{model_name}  \u00b7  {foot}\u03b81 {t1:.0f}\u00b0, \u03b82 {t2:.0f}\u00b0, \u03b83 {t3:.0f}\u00b0, "
         f"pelvic tilt {tilt:.0f}\u00b0  \u00b7  muscle colour: {quantity} ({unit}), red +, blue \u2212")
    return s.replace("-", "\u2212").replace("\u2212\u2212", "--")


def overlay(width: int, height: int, limit: float | None, label: str = "", unit: str = "",
            caption_text: str | None = None) -> np.ndarray:
    """(H, W, 4) uint8 transparent image with a vertical colour bar over [-limit, limit] at the right
    (None: no bar) and a caption line at the bottom left (None: none), sized for the image height."""
    import matplotlib as mpl
    from matplotlib.colors import Normalize

    from explorer.figures.charts import new_figure
    from explorer.figures.colors import CMAP_NAME

    dpi = 100.0 * height / 1080.0
    fig = new_figure(width / dpi, height / dpi, dpi=dpi)
    fig.patch.set_alpha(0.0)
    if limit is not None:
        ax = fig.add_axes((0.90, 0.25, 0.018, 0.5))
        cb = mpl.colorbar.ColorbarBase(ax, cmap=mpl.colormaps[CMAP_NAME], norm=Normalize(-limit, limit),
                                       orientation="vertical")
        cb.ax.tick_params(labelsize=15)
        cb.set_label(f"{label} ({unit})", fontsize=17)
    if caption_text:
        fig.text(0.02, 0.025, caption_text, fontsize=18, color="#222", ha="left", va="bottom")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba()).copy()


def composite(img: np.ndarray, over: np.ndarray) -> np.ndarray:
    """`over` (H, W, 4) alpha-composited on `img` (H, W, 4), both uint8."""
    out = Image.alpha_composite(Image.fromarray(img, "RGBA"), Image.fromarray(over, "RGBA"))
    return np.asarray(out)


def finish(img: np.ndarray, transparent: bool, over: np.ndarray | None = None) -> bytes:
    """PNG bytes of a render (H, W, 3|4): the overlay composited, on white unless `transparent`."""
    if img.shape[2] == 3:
        img = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], axis=2)
    if over is not None:
        img = composite(img, over)
    if not transparent:
        a = img[..., 3:4].astype(np.float32) / 255.0
        rgb = img[..., :3].astype(np.float32) * a + 255.0 * (1 - a)
        img = rgb.round().astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()


# ---------------------------------------------------------------- the render (a browser does it)
def _blank(img: np.ndarray) -> bool:
    if img.ndim != 3 or img.size == 0:
        return True
    if img.shape[2] == 4 and img[..., 3].max() == 0:
        return True
    rgb = img[..., :3]
    return int(rgb.max()) - int(rgb.min()) < 8


def _render(client, w, h, camera):
    img = client.get_render(h, w, transport_format="png", timeout=TIMEOUT, **camera)
    if img is None or img.shape[0] != h or img.shape[1] != w:
        raise RuntimeError(f"render came back {None if img is None else img.shape}, wanted {h}x{w}")
    return img


def render(client, width: int, height: int, camera: dict) -> np.ndarray:
    """(H, W, 3|4) render of the 3D view at exactly width x height from `camera` (get_render's wxyz,
    position, fov): the user's own camera is not moved. The browser renders at the requested size off
    screen; if that fails or times out (e.g. a drawing buffer cap), it renders at the largest same-aspect
    size that fits the canvas and resamples (Lanczos). Never blocks longer than 2 x TIMEOUT."""
    width, height = int(width), int(height)
    if not (16 <= width <= MAX_SIZE[0] and 16 <= height <= MAX_SIZE[1]):
        raise ValueError(f"screenshot size {width}x{height}: use 16..{MAX_SIZE[0]} x 16..{MAX_SIZE[1]}")
    try:
        img = _render(client, width, height, camera)
        if _blank(img):
            raise RuntimeError("blank render")
        return img
    except Exception as e:  # noqa: BLE001 - fall back below
        log.warning("direct %dx%d render failed (%s); rendering at canvas size and resampling", width, height, e)
    cw = int(client.camera.image_width or 0) or 800
    ch = int(client.camera.image_height or 0) or 600
    s = min(cw / width, ch / height, 1.0)
    w2, h2 = max(16, int(width * s)), max(16, int(height * s))
    small = _render(client, w2, h2, camera)
    if _blank(small):
        raise RuntimeError("the browser returned a blank render") from None
    return np.asarray(Image.fromarray(small).resize((width, height), Image.LANCZOS))


def screenshot_png(client, width: int, height: int, transparent: bool, points=None, fov=None,
                   legend: tuple | None = None, caption_text: str | None = None) -> bytes:
    """PNG bytes of the 3D view (no GUI) at width x height. With `points` (P, 3) the camera is framed for
    this image (export_camera, keeping the user's viewing direction); without, the user's camera is used.
    legend: (limit, label, unit) for a colour bar; caption_text: a line at the bottom."""
    width, height = int(width), int(height)
    cam = client.camera
    if points is not None:
        try:
            fov, wxyz = float(fov or cam.fov), np.asarray(cam.wxyz, float)
        except AssertionError:  # the browser has not reported its camera yet: the default sagittal view
            fov, wxyz = float(fov or np.radians(40.0)), np.asarray(SAGITTAL_WXYZ, float)
        pos, _ = export_camera(points, width / height, fov, wxyz,
                               fill_width=LEGEND_FILL_WIDTH if legend else FILL_WIDTH)
        camera = {"wxyz": tuple(wxyz), "position": tuple(pos), "fov": fov}
    else:
        camera = {}
    img = render(client, width, height, camera)
    over = None
    if legend is not None or caption_text:
        lim, label, unit = legend if legend is not None else (None, "", "")
        over = overlay(width, height, lim, label, unit, caption_text)
    return finish(img, transparent, over)
