"""Screenshots of a client's 3D view, robust to a browser canvas smaller than the requested size."""

from __future__ import annotations

import io
import logging

import numpy as np
from PIL import Image

log = logging.getLogger("explorer.app")

SIZES = {"1920\u00d71080": (1920, 1080), "1280\u00d7720": (1280, 720), "2560\u00d71440": (2560, 1440),
         "3840\u00d72160": (3840, 2160)}
MAX_SIZE = (3840, 2160)
TIMEOUT = 20.0


def _blank(img: np.ndarray) -> bool:
    if img.ndim != 3 or img.size == 0:
        return True
    if img.shape[2] == 4 and img[..., 3].max() == 0:
        return True
    rgb = img[..., :3]
    return int(rgb.max()) - int(rgb.min()) < 8


def _render(client, w, h):
    img = client.get_render(h, w, transport_format="png", timeout=TIMEOUT)
    if img is None or img.shape[0] != h or img.shape[1] != w:
        raise RuntimeError(f"render came back {None if img is None else img.shape}, wanted {h}x{w}")
    return img


def screenshot_png(client, width: int, height: int, transparent: bool) -> bytes:
    """PNG bytes of the 3D view (no GUI) at exactly width x height. The browser renders at the requested
    size off screen; if that fails or times out (e.g. a drawing buffer cap), it renders at the largest
    same-aspect size that fits the canvas and resamples (Lanczos). Never blocks longer than 2 x TIMEOUT."""
    width, height = int(width), int(height)
    if not (16 <= width <= MAX_SIZE[0] and 16 <= height <= MAX_SIZE[1]):
        raise ValueError(f"screenshot size {width}x{height}: use 16..{MAX_SIZE[0]} x 16..{MAX_SIZE[1]}")
    img = None
    try:
        img = _render(client, width, height)
        if _blank(img):
            raise RuntimeError("blank render")
    except Exception as e:  # noqa: BLE001 - fall back below
        log.warning("direct %dx%d render failed (%s); rendering at canvas size and resampling", width, height, e)
        cw = int(client.camera.image_width or 0) or 800
        ch = int(client.camera.image_height or 0) or 600
        s = min(cw / width, ch / height, 1.0)
        w2, h2 = max(16, int(width * s)), max(16, int(height * s))
        small = _render(client, w2, h2)
        if _blank(small):
            raise RuntimeError("the browser returned a blank render") from None
        img = np.asarray(Image.fromarray(small).resize((width, height), Image.LANCZOS))
    if img.shape[2] == 3:
        img = np.concatenate([img, np.full(img.shape[:2] + (1,), 255, np.uint8)], axis=2)
    if not transparent:
        a = img[..., 3:4].astype(np.float32) / 255.0
        rgb = img[..., :3].astype(np.float32) * a + 255.0 * (1 - a)
        img = rgb.round().astype(np.uint8)
    buf = io.BytesIO()
    Image.fromarray(img).save(buf, format="PNG")
    return buf.getvalue()
