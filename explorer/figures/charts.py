"""Matplotlib figures for the side panel and for export (object API, Agg: safe from any thread)."""

from __future__ import annotations

import io
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from explorer.figures.colors import CMAP_NAME, to_rgb

AXIS_LABELS = {"theta1": "\u03b81 (deg)", "theta2": "\u03b82 (deg)", "theta3": "\u03b83 (deg)",
               "pelvic_tilt": "pelvic tilt (deg, \u2212 = anterior)"}
GREY = "#b8b8b8"


def rc_style(presentation: bool):
    return {"font.size": 13 if presentation else 9, "lines.linewidth": 2.5 if presentation else 1.2}


def new_figure(w, h, presentation=False, dpi=100):
    import matplotlib

    with matplotlib.rc_context(rc_style(presentation)):
        fig = Figure(figsize=(w, h), dpi=dpi)
        FigureCanvasAgg(fig)
    return fig


def to_rgba(fig) -> np.ndarray:
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def to_bytes(fig, fmt: str, dpi=None) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


# ---------------------------------------------------------------- bar chart
def bar_chart(muscles, support, progression, trunk, presentation=False, unit="", scale=1e3):
    """Two panels, each sorted: support and progression potentials of every muscle."""
    import matplotlib

    fs = 12 if presentation else 8
    with matplotlib.rc_context(rc_style(presentation)):
        fig = new_figure(6.4, 6.0 if not presentation else 7.5, presentation)
        axs = fig.subplots(1, 2)
        for ax, vals, title in ((axs[0], support, "Support"), (axs[1], progression, "Progression")):
            v = np.asarray(vals) * scale
            order = np.argsort(v)
            lim = max(np.abs(v).max(), 1e-12)
            cols = to_rgb(v[order], lim) / 255.0
            ax.barh(np.arange(len(v)), v[order], color=cols, edgecolor="#333", linewidth=0.4)
            ax.set_yticks(np.arange(len(v)))
            ax.set_yticklabels([muscles[i].removesuffix("_r") + (" *" if trunk[i] else "") for i in order], fontsize=fs)
            ax.axvline(0, color="k", lw=0.8)
            ax.set_title(title, fontsize=fs + 2)
            ax.set_xlabel(unit, fontsize=fs)
            ax.tick_params(axis="x", labelsize=fs)
            ax.set_ylim(-0.6, len(v) - 0.4)
            ax.grid(axis="x", alpha=0.3)
        fig.text(0.01, 0.005, "* trunk muscle (zero by construction)", fontsize=fs - 1, color="#555")
        fig.tight_layout(rect=(0, 0.02, 1, 1))
    return fig


# ---------------------------------------------------------------- heatmaps with a cheap marker
@dataclass
class Raster:
    """A rendered figure and the data->pixel maps of its axes, so a marker can be drawn without matplotlib."""

    image: np.ndarray  # (H, W, 3) uint8
    transforms: list  # per marker axis: matplotlib transData (frozen)

    def with_marker(self, points) -> np.ndarray:
        img = self.image.copy()
        h = img.shape[0]
        for tr, p in zip(self.transforms, points):
            if p is None:
                continue
            x, y = tr.transform(p)
            _ring(img, x, h - y, 7, 3)
        return img


def _ring(img, cx, cy, r, w):
    h, wd = img.shape[:2]
    y0, y1 = int(max(cy - r - w, 0)), int(min(cy + r + w + 1, h))
    x0, x1 = int(max(cx - r - w, 0)), int(min(cx + r + w + 1, wd))
    if y0 >= y1 or x0 >= x1:
        return
    yy, xx = np.mgrid[y0:y1, x0:x1]
    d = np.hypot(yy - cy, xx - cx)
    img[y0:y1, x0:x1][(d <= r + w) & (d >= r - w)] = (0, 0, 0)
    img[y0:y1, x0:x1][(d <= r + w / 2 - 0.5) & (d >= r - w / 2 + 0.5)] = (255, 220, 0)


def heatmap(grid, qkey, muscle_index, xaxis, yaxis, fixed: dict, title, unit, scale, presentation=False,
            fig=None):
    """The selected muscle's quantity over two grid axes, the other two fixed at grid values.
    Returns (figure, axes)."""
    import matplotlib

    names = ("theta1", "theta2", "theta3", "pelvic_tilt")
    idx = []
    for a in names:
        idx.append(slice(None) if a in (xaxis, yaxis) else grid.nearest_index(a, fixed[a]))
    vals = grid.values[qkey][tuple(idx) + (muscle_index,)] * scale
    ok = grid.valid[tuple(idx)]
    if names.index(xaxis) > names.index(yaxis):  # rows = y
        pass
    else:
        vals, ok = vals.T, ok.T
    # now vals[y, x]
    vals = np.where(ok, vals, np.nan)
    lim = grid.limits[qkey] * scale
    mvals = grid.values[qkey][..., muscle_index][grid.valid] * scale
    lim = max(np.abs(mvals).max(), 1e-12)
    xs, ys = grid.axes[xaxis], grid.axes[yaxis]
    with matplotlib.rc_context(rc_style(presentation)):
        fig = fig or new_figure(5.0, 4.0, presentation)
        ax = fig.add_subplot(1, 1, 1)
        ax.set_facecolor(GREY)
        dx, dy = np.diff(xs[:2])[0] / 2, np.diff(ys[:2])[0] / 2
        im = ax.imshow(vals, origin="lower", aspect="auto", cmap=CMAP_NAME, norm=Normalize(-lim, lim),
                       extent=(xs[0] - dx, xs[-1] + dx, ys[0] - dy, ys[-1] + dy), interpolation="nearest")
        ax.set_xlabel(AXIS_LABELS[xaxis])
        ax.set_ylabel(AXIS_LABELS[yaxis])
        fixed_txt = ", ".join(f"{AXIS_LABELS[a].split(' (')[0]} = {grid.axes[a][grid.nearest_index(a, fixed[a])]:g}\u00b0"
                              for a in names if a not in (xaxis, yaxis))
        ax.set_title(f"{title}\n{fixed_txt}", fontsize="medium")
        cb = fig.colorbar(im, ax=ax)
        cb.set_label(unit)
        if (~ok).any():
            ax.text(0.01, 0.01, "grey: lumbar flexion > 90\u00b0 (excluded)", transform=ax.transAxes,
                    fontsize="small", color="#333", va="bottom")
        fig.tight_layout()
    return fig, ax


def figure3(grid, qkey, muscle_index, tilt, title, unit, scale, presentation=False, fig=None):
    """The paper's Figure 3 view: foot position x lumbar angle at the grid pelvic tilt nearest `tilt`."""
    import matplotlib

    it = grid.nearest_index("pelvic_tilt", tilt)
    fp = grid.foot_position[..., it].ravel()
    lum = grid.lumbar[..., it].ravel()
    ok = grid.valid[..., it].ravel()
    v = grid.values[qkey][..., it, muscle_index].ravel() * scale
    mvals = grid.values[qkey][..., muscle_index][grid.valid] * scale
    lim = max(np.abs(mvals).max(), 1e-12)
    with matplotlib.rc_context(rc_style(presentation)):
        fig = fig or new_figure(5.0, 4.0, presentation)
        ax = fig.add_subplot(1, 1, 1)
        ax.scatter(fp[~ok], lum[~ok], c=GREY, s=14, marker="s", label="excluded (lumbar flexion > 90\u00b0)")
        sc = ax.scatter(fp[ok], lum[ok], c=v[ok], cmap=CMAP_NAME, norm=Normalize(-lim, lim), s=14, marker="s")
        ax.set_xlabel("foot position (normalised to leg length)")
        ax.set_ylabel("lumbar angle (deg, \u2212 = flexion)")
        ax.set_title(f"{title}\npelvic tilt = {grid.axes['pelvic_tilt'][it]:g}\u00b0", fontsize="medium")
        cb = fig.colorbar(sc, ax=ax)
        cb.set_label(unit)
        if (~ok).any():
            ax.legend(loc="lower left", fontsize="x-small", framealpha=0.8)
        fig.tight_layout()
    return fig, ax


def colorbar_strip(limit, unit, label, width=4.0):
    fig = new_figure(width, 0.75)
    ax = fig.add_axes((0.05, 0.55, 0.9, 0.25))
    import matplotlib as mpl

    cb = mpl.colorbar.ColorbarBase(ax, cmap=mpl.colormaps[CMAP_NAME], norm=Normalize(-limit, limit),
                                   orientation="horizontal")
    cb.ax.tick_params(labelsize=7)
    ax.set_title(f"{label} ({unit})", fontsize=8)
    return fig
