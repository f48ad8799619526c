"""The sagittal figure (x anterior, y up): bone outlines, the 4-link chain, COMs and coloured muscles, for
the vector export (SVG/PDF) and, redrawn in place, for each frame of a trial animation."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from matplotlib.colors import Normalize

from explorer.figures import muscle_paths
from explorer.figures.charts import new_figure, rc_style
from explorer.figures.colors import CMAP_NAME

BONE_FACE, BONE_EDGE = "#efe6d4", "#8a7a5a"


def outline_path(geom):
    """A matplotlib compound Path of a shapely (Multi)Polygon, holes kept."""
    from matplotlib.path import Path

    from explorer.figures.outlines import rings

    verts, codes = [], []
    for ext, holes in rings(geom):
        for r in (ext, *holes):
            verts.append(r)
            codes.append([Path.MOVETO] + [Path.LINETO] * (len(r) - 2) + [Path.CLOSEPOLY])
    if not verts:
        return Path(np.zeros((1, 2)), [Path.MOVETO])
    return Path(np.concatenate(verts), np.concatenate(codes))


def sagittal_bounds(res, outlines, frames=None, margin=0.08):
    """((xmin, xmax), (ymin, ymax)) m holding the bone outlines, links and muscles of `frames` of `res`."""
    frames = range(len(res.postures)) if frames is None else frames
    pts = [res.planar.joints[list(frames)].reshape(-1, 2), res.planar.toe[list(frames)], res.planar.heel[list(frames)]]
    for ol in outlines:
        for _, g in ol:
            if not g.is_empty:
                b = g.bounds
                pts.append(np.array([b[:2], b[2:]]))
    pts.append(muscle_paths.drawn_paths(res)[0][list(frames)][..., :2].reshape(-1, 2))
    p = np.concatenate(pts)
    lo, hi = p.min(axis=0) - margin, p.max(axis=0) + margin
    return (lo[0], hi[0]), (min(lo[1], -0.05), hi[1])


@dataclass
class SagittalView:
    """The artists of one sagittal figure (x anterior, y up), redrawn in place for each frame."""

    fig: object
    ax: object
    bones: object
    muscles: object
    edges: object
    chain: object
    joints: object
    seg_coms: object
    body_com: object
    labels: list
    norm: object
    cmap: object
    lw: float

    def moving(self) -> list:
        """The artists that change from frame to frame (the rest can be drawn once and blitted)."""
        return [self.bones, self.edges, self.muscles, self.chain, self.joints, *self.labels, self.seg_coms,
                self.body_com]

    def show(self, res, i, outlines, values, selected, limit_scale=1.0):
        """Draw posture `i` of `res`: `outlines` [(body, geometry)], muscles coloured by `values` (M,)."""
        self.bones.set_paths([outline_path(g) for _, g in outlines])
        segs, cols, widths = [], [], []
        for m, name in enumerate(res.muscles):
            p = muscle_paths.drawn_path(res, i, name)
            if len(p) < 2:
                continue
            segs.append(p[:, :2])
            cols.append(self.cmap(self.norm(values[m] * limit_scale)))
            widths.append((3.5 if name == selected else 1.6) * self.lw)
        self.muscles.set_segments(segs)
        self.muscles.set_color(cols)
        self.muscles.set_linewidths(widths)
        self.edges.set_segments(segs)
        self.edges.set_linewidths([w + 1.0 * self.lw for w in widths])
        j = res.planar.joints[i]
        chain = np.concatenate([j, res.planar.link_com[i, 3:4]])
        self.chain.set_data(chain[:, 0], chain[:, 1])
        self.joints.set_data(j[:, 0], j[:, 1])
        for lab, p in zip(self.labels, j):
            lab.xy = p
        lcom = res.planar.link_com[i]
        self.seg_coms.set_data(lcom[:, 0], lcom[:, 1])
        self.body_com.set_data([res.com[i, 0]], [res.com[i, 1]])


def sagittal_view(xlim, ylim, limit, qlabel, unit, scale, presentation=False, size=(6.5, 7.0), dpi=100,
                  colorbar=True, legend=True):
    """An empty sagittal figure with fixed axes (m) and a colour bar over [-limit, limit] * scale."""
    import matplotlib as mpl
    from matplotlib.collections import LineCollection, PathCollection

    lw = 2.0 if presentation else 1.0
    with mpl.rc_context(rc_style(presentation)):
        fig = new_figure(*size, presentation, dpi=dpi)
        ax = fig.add_subplot(1, 1, 1)
        bones = PathCollection([], facecolors=BONE_FACE, edgecolors=BONE_EDGE, linewidths=0.6 * lw, zorder=2)
        ax.add_collection(bones)
        norm = Normalize(-limit * scale, limit * scale)
        cmap = mpl.colormaps[CMAP_NAME]
        edges = LineCollection([], zorder=3, colors="#555", capstyle="round")  # keeps pale muscles visible
        ax.add_collection(edges)
        muscles = LineCollection([], zorder=3, capstyle="round")
        ax.add_collection(muscles)
        (chain,) = ax.plot([], [], "-", color="#222", lw=2.5 * lw, zorder=4, solid_capstyle="round")
        (joints,) = ax.plot([], [], "o", ms=6 * lw, mfc="white", mec="#222", zorder=5)
        labels = [ax.annotate(n, (0, 0), xytext=(6, -10), textcoords="offset points", fontsize="small", zorder=6)
                  for n in ("pivot", "A", "K", "H")]
        (seg_coms,) = ax.plot([], [], "o", ms=4 * lw, color="#149c3c", zorder=5, label="segment COM")
        (body_com,) = ax.plot([], [], "o", ms=8 * lw, color="#e69600", mec="k", zorder=6, label="whole-body COM")
        ax.axhline(0, color="#555", lw=1.5 * lw, zorder=1)
        ax.set_xlim(*xlim)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.set_xlabel("x, anterior (m)")
        ax.set_ylabel("y, up (m)")
        if colorbar:
            cb = fig.colorbar(mpl.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, shrink=0.7)
            cb.set_label(f"{qlabel} ({unit})")
        if legend:
            ax.legend(loc="upper right", fontsize="small")
    return SagittalView(fig, ax, bones, muscles, edges, chain, joints, seg_coms, body_com, labels, norm, cmap, lw)


def posture_title(res, i, selected):
    a, p = res.opensim_angles[i] + 0.0, res.postures[i] + 0.0  # no "-0"
    return (f"\u03b81 {p[1]:g}\u00b0, \u03b82 {p[2]:g}\u00b0, \u03b83 {p[3]:g}\u00b0, tilt {p[4]:g}\u00b0  |  "
            f"ankle {a[0]:.0f}\u00b0 knee {a[1]:.0f}\u00b0 hip {a[2]:.0f}\u00b0 lumbar {a[3]:.0f}\u00b0"
            f"\nselected: {selected}")


def sagittal_figure(res, outlines, values, limit, selected, qlabel, unit, scale, presentation=False):
    """Sagittal view of posture 0 of `res`: bone outlines [(body, shapely geometry)] (the union of each
    bone's projected triangles, explorer.figures.outlines), links, COMs, muscles coloured by `values` (M,), colour bar."""
    import matplotlib

    xlim, ylim = sagittal_bounds(res, [outlines], [0])
    with matplotlib.rc_context(rc_style(presentation)):
        view = sagittal_view(xlim, ylim, limit, qlabel, unit, scale, presentation)
        view.show(res, 0, outlines, values, selected, scale)
        view.ax.set_title(posture_title(res, 0, selected), fontsize="small")
        view.fig.tight_layout()
    return view.fig
