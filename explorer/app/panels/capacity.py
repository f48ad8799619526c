"""Capacity & strength: each muscle's COM acceleration at full activation, a strength what-if, and the
polygon of every COM acceleration the muscles reach together (drawn at the COM, off by default)."""

from __future__ import annotations

import numpy as np

from explorer.analyses import capacity
from explorer.analyses.groups import combine, groups_for
from explorer.app import gui_images
from explorer.app.jobs import Latest, one_at_a_time
from explorer.app.view_geometry import PLANE_Z
from explorer.figures import livebars

POLY_SCALE = 0.01  # m drawn per m s^-2 of COM acceleration
GRAVITY = 9.81


def polygon_segments(com, z):
    """(V, 2, 3) closed outline of the zonotope z (V, 2) at the COM, and the gravity arrow (3, 2, 3)."""
    zz = PLANE_Z + 0.03
    p = com + POLY_SCALE * z
    p3 = np.concatenate([p, np.full((len(p), 1), zz)], axis=1)
    g = com + POLY_SCALE * np.array([0.0, -GRAVITY])
    hs = 0.02
    arrow = [(com, g), (g, g + [-hs * 0.6, hs]), (g, g + [hs * 0.6, hs])]
    k = int(np.argmax(z[:, 0]))  # most anterior vertex: the label starts there
    return (np.stack([p3, np.roll(p3, -1, axis=0)], axis=1),
            np.array([[[*a, zz + 0.005], [*b, zz + 0.005]] for a, b in arrow]), (p[k, 0] - 0.02, p[k, 1] - 0.04, zz))


class CapacityPanel:
    def __init__(self, gui, state, report, scene):
        self.state, self.scene = state, scene
        self._bars_key = None
        with gui.add_folder("Capacity & strength", expand_by_default=False):
            groups = tuple(groups_for(state.muscles))
            self.group = gui.add_dropdown("Strength of", groups,
                                          initial_value="quadriceps" if "quadriceps" in groups else groups[0])
            self.pct = gui.add_slider("Strength change (%)", min=-100, max=100, step=5, initial_value=0)
            strength = one_at_a_time(lambda _: report.guard("Strength", state.set_strength, self.group.value,
                                                                   self.pct.value))
            for h in (self.group, self.pct):
                h.on_update(strength)
            self.show_poly = gui.add_checkbox("Acceleration polygon at the COM", False)
            self.show_poly.on_update(lambda _: self._job.request())
            self.text = gui.add_markdown("")
            self.bars = gui.add_image(np.full((60, 320, 3), 255, np.uint8), format="png")
        self._job = Latest(self._refresh, 0.3, report, "Capacity panel update", alive=lambda: not state.closed)
        for ev in ("view", "display"):
            state.subscribe(ev, lambda *_: self._job.request())
        state.subscribe("model", self._on_model)
        self._job.request()

    def _on_model(self, _model):
        groups = tuple(groups_for(self.state.muscles))
        self.group.options = groups
        self.pct.value = 0

    def _refresh(self):
        s = self.state
        view = s.view
        res = view.result
        cap = capacity.maximum_contributions(view.model, res, view.strength)[0]  # (2, M)
        z = capacity.zonotope(cap.T)  # (V, 2) progression, support in m s^-2
        top = float(z[:, 1].max())
        if self.show_poly.value and len(z) > 2:
            segs, grav, at = polygon_segments(np.asarray(res.com[0], float), z)
            self.scene.show_polygon(segs, grav, at, "COM acceleration polygon (1 cm = 1 m/s\u00b2)")
        else:
            self.scene.show_polygon(None, None, None, "")
        st = view.strength or {}
        what = ", ".join(f"{k} {100 * (v - 1):+.0f}%" for k, v in st.items()) or f"{self.group.value} +0%"
        self.text.content = (
            f"Capacity: COM acceleration each muscle gives alone at **full activation** "
            f"(potential \u00d7 F_max \u00d7 force-length \u00d7 cos pennation), m/s\u00b2. Strength: **{what}**.\n\n"
            f"Polygon (teal, at the COM, **1 cm per m/s\u00b2**, tick the box to draw it): every COM acceleration "
            f"all muscles together reach with activations 0\u20131. Black arrow: gravity \u22129.81 m/s\u00b2. "
            f"Highest upward acceleration **{top:.1f} m/s\u00b2**: the muscles "
            f"{'can' if top > GRAVITY else 'cannot'} out-accelerate gravity here.")
        key = (id(res), s.sum_groups, tuple(sorted(st.items())))
        if key != self._bars_key:
            self._bars_key = key
            labels, c = combine(res.muscles, cap, s.sum_groups, "sum")
            trunk = np.zeros(len(labels), bool) if s.sum_groups else res.trunk
            gui_images.show(self.bars, livebars.bar_image(labels, c[1], c[0], trunk,
                                                          unit="capacity, m s\u207b\u00b2 at full activation", scale=1.0))
