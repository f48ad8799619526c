"""The grid views as matplotlib figures, from a tab's View: the side panel renders them, the export panel
saves them."""

from __future__ import annotations

from explorer.analyses.quantities import QUANTITIES, grid_quantity
from explorer.figures import charts as figures

AXES = ("theta1", "theta2", "theta3", "pelvic_tilt")


def grid_for(view, cache):
    """The grid as the figures show it: capacities at the view's strength what-if."""
    q, grid = view.quantity, view.grid
    if q.capacity and q.key not in grid.values:
        raise ValueError(f"{q.label}: not available for this model's muscles")
    return cache.strength_grid(grid, view.strength) if q.capacity else grid


def figure(which, view, grid, heat_axes, presentation, panel=False):
    """The matplotlib figure of a grid view (also what the export panel saves); `panel`: the side panel's
    shorter heatmap (it shares the first screen with the sliders)."""
    q, res = grid_quantity(view.quantity), view.result  # a trial's colouring: the potential it multiplies
    m = res.muscles.index(view.selected)
    title = f"{view.selected}: {q.label.lower()}"
    posture = dict(zip(AXES, res.postures[0, 1:]))
    if which == "heatmap":
        fig = figures.new_figure(5.0, 3.2, presentation) if panel else None
        return figures.heatmap(grid, q.key, m, heat_axes[0], heat_axes[1], posture, title, q.unit, q.scale,
                               presentation, fig=fig)[0]
    if which == "figure3":
        return figures.figure3(grid, q.key, m, posture["pelvic_tilt"], title, q.unit, q.scale, presentation)[0]
    return figures.bar_chart(res.muscles, res.support[0], res.progression[0], res.trunk, presentation,
                             unit=QUANTITIES["Support potential"].unit)
