"""3D check: the current posture's 2D potentials beside the full 3D OpenSim model's (explorer.analyses.check3d)."""

from __future__ import annotations

import logging

import numpy as np

from explorer.analyses import check3d as opensim3d
from explorer.analyses.groups import combine
from explorer.app.jobs import in_background

log = logging.getLogger("explorer.app")


def check_table(c, sum_groups: bool, pivot: str) -> str:
    labels, a = combine(c.muscles, c.pinned.support[0], sum_groups, "mean")
    _, b = combine(c.muscles, c.welded.support[0], sum_groups, "mean")
    _, d = combine(c.muscles, c.three.task[0, 1], sum_groups, "mean")
    lines = [f"At \u03b80..3, tilt = {', '.join(f'{x:.0f}' for x in c.posture)}\u00b0; OpenSim took "
             f"**{float(c.three.seconds.sum()):.2f} s**. 2D numbers: **bilateral** (both legs), pivot {pivot}. "
             f"Support potential, 10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9. Welded 2D vs 3D correlation "
             f"r = {c.correlation:.3f}.", "", "| muscle | 2D pinned | 2D welded | 3D OpenSim |", "|---|---:|---:|---:|"]
    for i in np.argsort(-np.abs(d), kind="stable"):
        lines.append(f"| {labels[i]} | {a[i] * 1e3:+.3f} | {b[i] * 1e3:+.3f} | {d[i] * 1e3:+.3f} |")
    return "\n".join(lines)


class Check3DPanel:
    def __init__(self, gui, state, report, client):
        self.state, self.report, self.client = state, report, client
        with gui.add_folder("3D check", expand_by_default=False):
            avail = opensim3d.available()
            self.button = gui.add_button("Check against 3D OpenSim", disabled=not avail)
            self.button.on_click(lambda _: report.guard("3D check", self._start))
            self.out = gui.add_markdown(
                "Both legs posed alike, feet welded, one muscle at 1 N; the 2D numbers use **bilateral** "
                "(both legs, as the 3D body has two)." if avail else
                "**OpenSim is not installed here** (`pip install opensim`): the 3D check is unavailable.")

    def _start(self):
        in_background(self.client, self.button, "3D OpenSim", "computing the 3D potentials...", "3D check", self._run,
                      self.report)

    def _run(self):
        s = self.state
        pivot = s.options.pivot
        c = opensim3d.check(s.model, [s.theta0, *s.posture], pivot)
        self.out.content = check_table(c, s.sum_groups, pivot)
        log.info("3D check in %.2f s", float(c.three.seconds.sum()))
