"""Posture: the four sliders (Table 1 ranges, or wider), presets, and the live OpenSim angles."""

from __future__ import annotations

import threading

import numpy as np

from explorer.app.jobs import Quiet
from explorer.app.state import DEFAULT, PRESETS
from explorer.dynamics.grid import TABLE1

SLIDERS = (("theta1", "\u03b81 shank (deg)"), ("theta2", "\u03b82 thigh (deg)"), ("theta3", "\u03b83 HAT (deg)"),
           ("pelvic_tilt", "Pelvic tilt (deg)"))
WIDE = {"theta1": (-60, 40), "theta2": (0, 140), "theta3": (-180, 0), "pelvic_tilt": (-60, 40)}
ANGLE_ROWS = ("ankle", "knee", "hip", "lumbar", "pelvic tilt")


def theta0_text(theta0: float) -> str:
    """The foot angle line under the sliders: 0 when the sliders alone set the posture, a trial frame's own."""
    if theta0 == 0.0:
        return "\u03b80 (foot) = 0\u00b0 fixed (foot flat)"
    return f"\u03b80 (foot) = {theta0:.1f}\u00b0 (from the trial)".replace("-", "\u2212")


def angle_table(res) -> str:
    a, oor, ok = res.opensim_angles[0].tolist(), res.out_of_range[0].tolist(), bool(res.valid[0])  # Python scalars
    flags = ["\u26a0 outside model range" if o else "ok" for o in oor]
    rows = [f"| {n} | {v + 0.0:.0f}\u00b0 | {f} |" for n, v, f in zip(ANGLE_ROWS, a, flags)]
    lines = ["| OpenSim angle | value | |", "|---|---:|---|", *rows,
             f"| foot position | {float(res.foot_position[0]):+.3f} | leg lengths |"]
    if not ok:
        lines.append("\n**\u26a0 Constraint violated: lumbar flexion > 90\u00b0** \u2014 the paper excludes this posture.")
    return "\n".join(lines)


class PosturePanel:
    def __init__(self, gui, state, report):
        self.state, self.report = state, report
        self._silent = Quiet()  # the widgets' echoes of what the state set, per thread
        # A move, a range change and showing the state's posture run one at a time (viser's threads): an older
        # move never lands after a newer one, and the sliders always end showing the state's posture
        self._one = threading.RLock()
        self.wide = None
        self.sliders = {}
        for i, (key, label) in enumerate(SLIDERS):
            lo, hi = TABLE1[key]
            h = gui.add_slider(label, min=float(lo), max=float(hi), step=1.0, initial_value=float(state.posture[i]))
            h.on_update(lambda _, i=i: self._on_slider(i))
            self.sliders[key] = h
        self.theta0 = gui.add_markdown(theta0_text(state.theta0))
        self.derived = gui.add_markdown(angle_table(state.view.result))
        state.subscribe("view", self._on_view)
        state.subscribe("posture", self._on_posture)

    def add_secondary(self, gui):
        """Presets and wider ranges, in a collapsed folder below the first screen."""
        report = self.report
        with gui.add_folder("Presets & ranges", expand_by_default=False):
            self.presets = gui.add_button_group("Preset", tuple(PRESETS))
            self.presets.on_click(lambda _: report.guard("Preset", self._set, PRESETS[self.presets.value]))
            self.reset = gui.add_button("Reset")
            self.reset.on_click(lambda _: report.guard("Reset", self._set, DEFAULT))
            self.wide = gui.add_checkbox("Wider ranges (beyond Table 1)", False)
            self.wide.on_update(lambda _: self._silent or report.guard("Ranges", self._apply_wide, self.wide.value))

    def _on_slider(self, i):
        """Slider i moved: that angle (its newest value) changes, the others stay as the state holds them."""
        with self._one:
            if self._silent:
                return
            values = list(self.state.posture)
            values[i] = list(self.sliders.values())[i].value
            self.report.guard("Posture update", self.state.set_posture, values)

    def _set(self, values):
        self.state.set_posture(values, theta0=0.0, echo=True)  # the sliders describe a flat foot

    def _apply_wide(self, wide):
        with self._one:
            with self._silent:
                for key, h in self.sliders.items():
                    lo, hi = WIDE[key] if wide else TABLE1[key]
                    h.min, h.max = float(lo), float(hi)
                    if not wide:
                        h.value = float(np.clip(h.value, lo, hi))
            self.state.set_posture([h.value for h in self.sliders.values()])

    def _on_posture(self, _posture, _theta0):
        """The state set the posture (preset, trial frame, search result): show it, widening if needed."""
        with self._one, self._silent:
            posture = self.state.posture  # as it is now: a move handled meanwhile is shown too
            out = any(not (h.min <= v <= h.max) for h, v in zip(self.sliders.values(), posture))
            if out and self.wide is not None and not self.wide.value:
                self.wide.value = True
                for key, h in self.sliders.items():
                    h.min, h.max = map(float, WIDE[key])
            for h, v in zip(self.sliders.values(), posture):
                if h.value != v:
                    h.value = float(v)

    def _on_view(self, view):
        t0 = theta0_text(float(view.result.postures[0, 0]))
        if self.theta0.content != t0:
            self.theta0.content = t0
        text = angle_table(view.result)
        if self.derived.content != text:
            self.derived.content = text
