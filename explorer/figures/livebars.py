"""The live bar chart of the side panel, drawn with PIL in a few milliseconds (matplotlib takes ~300 ms,
which would compete with slider updates on a small machine). Exports use figures.bar_chart."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from explorer.figures.colors import to_rgb


@lru_cache(maxsize=8)
def _font(size):
    import matplotlib

    path = Path(matplotlib.get_data_path()) / "fonts" / "ttf" / "DejaVuSans.ttf"
    try:
        return ImageFont.truetype(str(path), size)
    except OSError:
        return ImageFont.load_default()


def _nice_ticks(lim):
    raw = lim / 2.0
    mag = 10 ** np.floor(np.log10(raw)) if raw > 0 else 1.0
    step = min((s * mag for s in (1, 2, 2.5, 5, 10) if s * mag >= raw), default=mag)
    n = int(np.floor(lim / step))
    return [k * step for k in range(-n, n + 1)]


def bar_image(muscles, support, progression, trunk, unit, scale=1e3, presentation=False, width=640):
    fs = 15 if presentation else 12
    row = fs + 8
    top, bottom = fs * 2 + 6, fs * 3 + 10
    n = len(muscles)
    h = top + n * row + bottom
    img = Image.new("RGB", (width, h), "white")
    d = ImageDraw.Draw(img)
    f, fb = _font(fs), _font(fs + 2)
    labels = [m.removesuffix("_r") + (" *" if t else "") for m, t in zip(muscles, trunk)]
    lab_w = max(d.textlength(s, font=f) for s in labels) + 8
    panel_w = width / 2
    for p, (vals, title) in enumerate(((support, "Support"), (progression, "Progression"))):
        v = np.asarray(vals, float) * scale
        order = np.argsort(-v)
        lim = max(float(np.abs(v).max()), 1e-12) * 1.05
        x0 = p * panel_w + lab_w
        x1 = (p + 1) * panel_w - 10
        zero = (x0 + x1) / 2
        sx = (x1 - x0) / 2 / lim
        d.text(((x0 + x1) / 2, 4), title, fill="black", font=fb, anchor="mt")
        for t in _nice_ticks(lim):
            x = zero + t * sx
            d.line([(x, top - 2), (x, top + n * row)], fill=(225, 225, 225))
            d.text((x, top + n * row + 4), f"{t:g}", fill="black", font=f, anchor="mt")
        cols = to_rgb(v, lim)
        for r, m in enumerate(order):
            y = top + r * row
            d.text((x0 - 6, y + row / 2), labels[m], fill="black", font=f, anchor="rm")
            xa, xb = sorted((zero, zero + v[m] * sx))
            d.rectangle([xa, y + 3, max(xb, xa + 1), y + row - 3], fill=tuple(int(c) for c in cols[m]),
                        outline=(60, 60, 60))
        d.line([(zero, top - 2), (zero, top + n * row)], fill="black", width=1)
        d.text(((x0 + x1) / 2, top + n * row + fs + 8), unit, fill="black", font=f, anchor="mt")
    d.text((6, h - fs - 4), "* trunk muscle (zero by construction); each panel sorted", fill=(90, 90, 90), font=f)
    return np.asarray(img)
