"""What-if: pin posture A and compare the current posture B with it; search the grid for the postures
that maximise a muscle group's support (the core's recipes, explorer.analyses.whatif)."""

from __future__ import annotations

import time

import numpy as np

from explorer.analyses import capacity, whatif
from explorer.analyses.groups import groups_for
from explorer.app.jobs import Latest, in_background

HINT = "Pin a posture as A, then move the sliders (B)."


def fmt_pct(p):
    return "\u2014" if not np.isfinite(p) else f"{p:+.0f}%"


def compare_table(cmp, pinned, posture_b, sum_groups) -> str:
    ds, ps = cmp.support_change
    dc, pc = cmp.capacity_change
    st = pinned["strength"] or {}
    lines = [f"A: \u03b80..3, tilt = {', '.join(f'{x:.0f}' for x in pinned['posture'])}\u00b0"
             + (f" (strength {', '.join(f'{k} {100 * (v - 1):+.0f}%' for k, v in st.items())})" if st else ""),
             f"B: {', '.join(f'{x:.0f}' for x in posture_b)}\u00b0 (now). Sorted by |\u0394 capacity|.",
             "", "| muscle | \u0394 support (10\u207b\u00b3) | % | \u0394 capacity (m/s\u00b2) | % |",
             "|---|---:|---:|---:|---:|"]
    for i in np.argsort(-np.abs(dc), kind="stable"):
        lines.append(f"| {cmp.labels[i]} | {ds[i] * 1e3:+.3f} | {fmt_pct(ps[i])} | {dc[i]:+.2f} | {fmt_pct(pc[i])} |")
    lines.append("\nSupport potential in 10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9" + (" (group: mean)" if sum_groups else "")
                 + "; support capacity in m s\u207b\u00b2" + (" (group: sum)" if sum_groups else "")
                 + "; % of |A|, \u2014 where A is ~0.")
    return "\n".join(lines)


class WhatIfPanel:
    def __init__(self, gui, state, report, client):
        self.state, self.report, self.client = state, report, client
        self.pinned = None
        self.found = None
        with gui.add_folder("What-if: A/B and search", expand_by_default=False):
            self.pin = gui.add_button("Pin as A")
            self.pin.on_click(lambda _: report.guard("Pin as A", self.pin_a))
            self.compare = gui.add_markdown(HINT)
            gui.add_markdown("**Posture search** (momentum-transfer grid, current options and strength)")
            self.objective = gui.add_dropdown("Objective", whatif.QUANTITIES, initial_value="support capacity")
            self.group = gui.add_dropdown("Of muscles", tuple(groups_for(state.muscles)) + tuple(state.muscles),
                                          initial_value="gluteus maximus")
            self.search = gui.add_button("Search postures")
            self.search.on_click(lambda _: report.guard("Posture search", self._start_search))
            self.results = gui.add_markdown("")
            self.pick = gui.add_dropdown("Result", ("-",), initial_value="-")
            self.jump = gui.add_button("Jump to result")
            self.jump.on_click(lambda _: report.guard("Jump", self._jump))
        self._job = Latest(self._show_compare, 0.3, report, "A/B compare", alive=lambda: not state.closed)
        for ev in ("view", "display"):  # nothing to compare (no thread, no redraw) until A is pinned
            state.subscribe(ev, lambda *_: self.pinned is not None and self._job.request())
        state.subscribe("model", self._on_model)

    def pin_a(self):
        view = self.state.view
        cap = capacity.maximum_contributions(view.model, view.result, view.strength)[0]
        self.pinned = {"posture": [float(x) for x in view.result.postures[0]], "support": view.result.support[0].copy(),
                       "capacity": cap[1].copy(), "muscles": list(view.result.muscles), "strength": view.strength}
        self.client.add_notification("Pinned as A", "\u03b8 = " + ", ".join(f"{x:.0f}" for x in self.pinned["posture"])
                                     + "\u00b0", auto_close_seconds=3.0)
        self._job.request()

    def _show_compare(self):
        a, view = self.pinned, self.state.view
        if a is None:
            return
        res = view.result
        if a["muscles"] != list(res.muscles):
            self.compare.content = "A was pinned on another model: pin A again."
            return
        cap = capacity.maximum_contributions(view.model, res, view.strength)[0, 1]
        sg = self.state.sum_groups
        cmp = whatif.comparison(res.muscles, a["support"], res.support[0], a["capacity"], cap, sg)
        self.compare.content = compare_table(cmp, a, res.postures[0], sg)

    def _on_model(self, _model):
        groups = tuple(groups_for(self.state.muscles))
        self.group.options = groups + tuple(self.state.muscles)
        self.pinned = None
        self.compare.content = HINT

    def _start_search(self):
        in_background(self.client, self.search, "Searching postures", "momentum-transfer grid", "Posture search",
                      self._search, self.report)

    def _search(self):
        s = self.state
        t0 = time.perf_counter()
        r = whatif.posture_search(s.model, [self.group.value], self.objective.value, options=s.options,
                                  strength=s.strength, top=10)
        dt = time.perf_counter() - t0
        self.found = r
        unit, sc = ("m/s\u00b2", 1.0) if "capacity" in r.objective else ("10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9", 1e3)
        lines = [f"Top {len(r.scores)}: {r.objective} ({unit}), {dt:.2f} s", "",
                 "| # | \u03b81 | \u03b82 | \u03b83 | tilt | score |", "|---:|---:|---:|---:|---:|---:|"]
        labels = []
        for k, (p, v) in enumerate(zip(r.postures, r.scores)):
            lines.append(f"| {k + 1} | {p[0]:.0f} | {p[1]:.0f} | {p[2]:.0f} | {p[3]:.0f} | {v * sc:.3f} |")
            labels.append(f"{k + 1}: {p[0]:.0f}, {p[1]:.0f}, {p[2]:.0f}, {p[3]:.0f}")
        self.results.content = "\n".join(lines)
        self.pick.options = tuple(labels)
        self.pick.value = labels[0]

    def _jump(self):
        if self.found is None:
            raise RuntimeError("search first")
        k = int(self.pick.value.split(":")[0]) - 1
        self.state.set_posture(self.found.postures[k], theta0=0.0, echo=True)
