"""Colouring: which quantity the muscles show, which muscle is selected (searchable), and the legend."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from explorer.analyses.quantities import QUANTITIES, TRIAL_QUANTITIES
from explorer.app.jobs import Quiet
from explorer.figures import charts as figures


def legend_text(view) -> str:
    q, lim = view.quantity, view.limit * view.quantity.scale
    if q.trial:
        scale = (f"at the trial's current frame, from what each muscle did (Trial › What each muscle did); fixed "
                 f"scale ±{lim:.3g} {q.unit} (98th percentile over the trial's computed frames); white where a frame "
                 f"is not computed (the chair still carries weight)")
    elif q.capacity:
        st = view.strength
        what = ("nominal strength" if not st else
                ", ".join(f"{k} {100 * (v - 1):+.0f}%" for k, v in st.items()).replace("-", "\u2212"))
        scale = (f"at full activation, strength: {what}; fixed symmetric scale \u00b1{lim:.3g} {q.unit} "
                 f"(98th percentile over the valid grid at nominal strength: a weaker group shows paler)")
    elif view.grid is not None:
        scale = f"symmetric scale \u00b1{lim:.3g} {q.unit} (98th percentile over the valid grid)"
    else:
        scale = f"scale \u00b1{lim:.3g} {q.unit} (this posture's largest, until the grid is ready)"
    return (f"Muscle colour: **{q.label}** at this posture, {scale}; beyond it saturates. Red +, blue \u2212. "
            f"White spheres: joints; green: segment COMs; orange: whole-body COM; purple arrow: COM "
            f"acceleration of the selected muscle (direction).")


@lru_cache(maxsize=32)
def legend_strip(limit: float, label: str, unit: str) -> np.ndarray:
    """The colour bar image (±limit, display units), drawn once for every tab showing the same scale."""
    img = figures.to_rgba(figures.colorbar_strip(limit, unit, label, 4.0))
    img.flags.writeable = False  # shared by the tabs: read-only
    return img


class ColouringPanel:
    def __init__(self, gui, state, report):
        self.state = state
        self._silent = Quiet()  # the widgets' echoes of what the state set, per thread
        self._legend_key = None
        self.quantity = gui.add_dropdown("Quantity", (*QUANTITIES, *TRIAL_QUANTITIES),
                                        initial_value=state.quantity)
        self.quantity.on_update(lambda _: self._silent or report.guard("Quantity", state.set_quantity,
                                                                        self.quantity.value))
        self.muscle = gui.add_dropdown("Muscle (type to search)", tuple(state.muscles), initial_value=state.selected)
        self.muscle.on_update(lambda _: self._silent or report.guard("Muscle", state.select, self.muscle.value))
        self.legend_img = gui.add_image(np.full((40, 400, 3), 255, np.uint8), format="png")
        self.legend = None
        state.subscribe("view", self._on_view)
        state.subscribe("model", self._on_model)
        state.subscribe("selected", self._on_selected)
        state.subscribe("quantity", self._on_quantity)  # set by the state itself: a lesson step, the presenter
        self._on_view(state.view)

    def add_secondary(self, gui):
        """The legend's full text, in a collapsed folder below the first screen."""
        with gui.add_folder("Legend", expand_by_default=False):
            self.legend = gui.add_markdown(legend_text(self.state.view))

    def _on_model(self, _model):
        with self._silent:
            self.muscle.options = tuple(self.state.muscles)
            self.muscle.value = self.state.selected

    def _on_selected(self, _muscle):
        self._show(self.muscle, self.state.selected)

    def _on_quantity(self, _label):
        self._show(self.quantity, self.state.quantity)

    def _show(self, handle, value):
        """A value the state set itself (a lesson step, the presenter, a model change) shown without echo: the
        state's value as it is now (a pick in another thread meanwhile is shown, not undone)."""
        if handle.value != value:
            with self._silent:
                handle.value = value

    def _on_view(self, view):
        q = view.quantity
        key = (round(view.limit * q.scale, 12), q.label)
        if key != self._legend_key:
            self._legend_key = key
            self.legend_img.image = legend_strip(*key, q.unit)
        text = legend_text(view)
        if self.legend is not None and self.legend.content != text:
            self.legend.content = text
