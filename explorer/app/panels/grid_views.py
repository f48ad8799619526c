"""Grid views: the selected muscle's heatmap over two posture axes with the current posture marked (on
the first screen), the paper's Figure 3, and the live bar chart of every muscle with exact values."""

from __future__ import annotations

import numpy as np

from explorer.analyses.quantities import QUANTITIES
from explorer.app import gui_images
from explorer.app.jobs import Latest
from explorer.figures import charts as figures
from explorer.figures import livebars
from explorer.figures.grid_figures import AXES, figure, grid_for

AXIS_CHOICES = {"\u03b81": "theta1", "\u03b82": "theta2", "\u03b83": "theta3", "pelvic tilt": "pelvic_tilt"}
AXIS_LABEL = {v: k for k, v in AXIS_CHOICES.items()}
BLANK = np.full((60, 320, 3), 255, np.uint8)


def value_table(res):
    order = np.argsort(-res.support[0])
    lines = ["| muscle | support | progression |", "|---|---:|---:|"]
    for m in order:
        lines.append(f"| {res.muscles[m]} | {res.support[0, m] * 1e3:+.4f} | {res.progression[0, m] * 1e3:+.4f} |")
    lines.append("\nUnits: 10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9 (sorted by support).")
    return "\n".join(lines)


class GridViewsPanel:
    def __init__(self, gui, state, report):
        self.state = state
        self._rasters = {}
        self._bar_key = None
        self.heat_img = gui.add_image(BLANK, format="png")
        tabs = gui.add_tab_group()
        with tabs.add_tab("Potentials"):
            self.bar_img = gui.add_image(BLANK, format="png")
            with gui.add_folder("Exact values", expand_by_default=False):
                self.table = gui.add_markdown("")
        with tabs.add_tab("Figure 3"):
            self.fig3_img = gui.add_image(BLANK, format="png")
        self._job = Latest(self._render, 0.15, report, "Side panel update",  # after a burst settles
                           alive=lambda: not state.closed)
        for ev in ("view", "display"):
            state.subscribe(ev, lambda *_: self._job.request())
        self._job.request()

    def add_secondary(self, gui, report):
        """The heatmap's axes, in a collapsed folder with the other settings further down."""
        with gui.add_folder("Heatmap axes", expand_by_default=False):
            x, y = self.state.heat_axes
            self.hx = gui.add_dropdown("x axis", tuple(AXIS_CHOICES), initial_value=AXIS_LABEL[x])
            self.hy = gui.add_dropdown("y axis", tuple(AXIS_CHOICES), initial_value=AXIS_LABEL[y])
            for h in (self.hx, self.hy):
                h.on_update(lambda _: report.guard("Heatmap", self._on_axes))

    def _on_axes(self):
        self.state.set_display(heat_axes=(AXIS_CHOICES[self.hx.value], AXIS_CHOICES[self.hy.value]))

    def _render(self):
        s = self.state
        view, pres, (xa, ya) = s.view, s.presentation, s.heat_axes
        if view.grid is None or s.closed:
            return
        if view.hidden:  # predict, then reveal: nothing that gives the answer away
            for img in (self.heat_img, self.fig3_img, self.bar_img):
                img.image = BLANK
            self.table.content = "*Hidden until the reveal.*"
            self._bar_key = None
            return
        grid = grid_for(view, s.cache)
        res = view.result
        post = dict(zip(AXES, res.postures[0, 1:]))
        common = (id(grid), view.quantity.key, view.selected, pres)
        # re-rendered only when its data changes; the marker is drawn on the cached raster
        fixed = tuple(grid.nearest_index(a, post[a]) for a in AXES if a not in (xa, ya))
        heat = self._raster("heat", common + (xa, ya, fixed), view, grid, (xa, ya), pres)
        gui_images.show(self.heat_img, heat.with_marker([(post[xa], post[ya])]))
        key3 = common + (grid.nearest_index("pelvic_tilt", post["pelvic_tilt"]),)
        fig3 = self._raster("fig3", key3, view, grid, (xa, ya), pres)
        gui_images.show(self.fig3_img, fig3.with_marker([(res.foot_position[0], res.opensim_angles[0, 3])]))
        bkey = (id(res), pres)
        if bkey != self._bar_key:
            self._bar_key = bkey
            gui_images.show(self.bar_img, livebars.bar_image(res.muscles, res.support[0], res.progression[0], res.trunk,
                                                             QUANTITIES["Support potential"].unit, presentation=pres))
            self.table.content = value_table(res)

    def _raster(self, which, key, view, grid, axes, pres):
        """The figure without its marker, rendered once per key for every tab of the model (the key names all
        it shows: the grid, quantity, muscle, look, axes and the fixed axes' grid values)."""
        hit = self._rasters.get(which)
        if hit is None or hit[0] != key:
            def make():
                fig = figure("heatmap" if which == "heat" else "figure3", view, grid, axes, pres, panel=True)
                return figures.Raster(figures.to_rgba(fig), [fig.axes[0].transData.frozen()])

            hit = (key, self.state.cache.shared((which,) + key, make, owner=grid))
            self._rasters[which] = hit
        return hit[1]
