"""What each muscle did: the loaded trial's forces and contributions to rising (explorer.muscle_contributions),
computed on demand; the muscles coloured by contribution or force along the timeline; the contributions chart
over the rises (mean +- SD) with the reserves flagged; the frame's closure, reserves and floor; exports for
slides; forces from an OpenSim force file instead of static optimization."""

from __future__ import annotations

import logging
import threading

import numpy as np

from explorer.analyses.quantities import TRIAL_QUANTITIES
from explorer.app import exports_folder, uploads
from explorer.app.jobs import Quiet
from explorer.app.upload_answers import answer_uploads
from explorer.figures import charts
from explorer.figures import contributions_figure as cf
from explorer.trials import contribution_report as cr

log = logging.getLogger("explorer.app")
COLOURINGS = ("potentials (as before)", *TRIAL_QUANTITIES)
EXPORTS = ("PNG", "SVG", "PDF", "CSV")


def chart_image(mc, title: str) -> np.ndarray:
    """The contributions chart as an RGB(A) image for the panel (drawn once per result for every tab)."""
    return charts.to_rgba(cf.plot(mc, title=title, size=(5.2, 4.8), dpi=80))


def summary_markdown(mc) -> str:
    k = mc.computed
    c = mc.pivot.contributions
    lines = [f"**{mc.trial.name}**: {int(k.sum())} of {len(mc.time)} frames computed ({mc.repetitions.count} rises, "
             f"seat-off to standing); forces from **{mc.forces_source}**."]
    if k.any():
        peak = np.abs(np.nan_to_num(mc.pivot.reserves[k])).max(axis=0)
        flag = " \u26a0" if peak.max() > cf.RESERVE_FLAG_NM else ""
        lines.append(f"Closure residual \u2264 {np.nanmax(c.closure_residual[k]):.1e} m/s\u00b2. Reserves (peak){flag}: "
                     + ", ".join(f"{mc.pivot.coordinates[a]} {p:.1f} N m" for a, p in zip(mc.pivot.actuated, peak)) + ".")
    lines += [f"_Note: {n}_" for n in mc.notes]
    return "\n\n".join(lines)


def frame_markdown(mc, f: int) -> str:
    """The frame's top muscles, reserves, floor and closure; or why it is not computed."""
    if not mc.computed[f]:
        return f"Frame {f + 1}: **not computed** (the chair may still carry weight, or no forces for it)."
    p = mc.pivot
    c = p.contributions
    top = lambda row: ", ".join(f"{mc.muscles[i].removesuffix('_r')} {c.muscles[f, row, i]:+.2f}"  # noqa: E731
                                for i in np.argsort(-np.nan_to_num(c.muscles[f, row]))[:3])
    fr = p.floor
    return (f"Frame {f + 1}: support **{top(1)}**; progression **{top(0)}** m/s\u00b2 \u00b7 gravity "
            f"{c.gravity[f, 1]:+.2f} \u00b7 floor {c.floor[f, 1]:+.2f} up \u00b7 reserves "
            + ", ".join(f"{v:+.1f}" for v in p.reserves[f]) + " N m \u00b7 centre of pressure "
            + (f"{100 * fr.cop_along_foot[f]:.0f} % heel\u2192toe" if fr.on_foot[f] else "**off the foot**")
            + f" \u00b7 closure {c.closure_residual[f]:.1e}")


class ContributionsPanel:
    def __init__(self, gui, state, report, client, exports_dir):
        self.state, self.report, self.client, self.exports_dir = state, report, client, exports_dir
        self._silent = Quiet()
        self._busy = threading.Lock()
        with gui.add_folder("What each muscle did", expand_by_default=False):
            self.intro = gui.add_markdown(
                "Forces by static optimization on the 4-link chain (torques from the recording's kinematics, no "
                "force plates), each muscle's contribution = its potential \u00d7 its force. Computed seat-off to "
                "standing: before it the chair carries an unknown part of the weight.")
            self.compute = gui.add_button("Compute forces and contributions")
            self.compute.on_click(lambda _: self._start())
            self.colour = gui.add_dropdown("Colour muscles by", COLOURINGS, initial_value=COLOURINGS[0])
            self.colour.on_update(lambda _: self._silent or report.guard("Colour muscles by", self._on_colour))
            self.status = gui.add_markdown("_Not computed yet for this trial._")
            self.chart = gui.add_image(np.full((60, 320, 3), 255, np.uint8), format="png", visible=False)
            self.frame_text = gui.add_markdown("")
            self.export = gui.add_button_group("Export contributions", EXPORTS)
            self.export.on_click(lambda e: report.guard("Contributions export", self._export, e.target.value.lower()))
            self.upload = gui.add_upload_button("Forces from a file (.sto)", mime_type=".sto,.mot,.csv")
            answer_uploads(self.upload, state, client, "Forces", self._on_forces)
            self.back = gui.add_button("Back to static optimization", visible=False)
            self.back.on_click(lambda _: self._start(forces=None))
        state.subscribe("contributions", lambda mc: report.guard("Contributions", self._show, mc))
        state.subscribe("frame", lambda f: report.guard("Contributions frame", self._show_frame))
        state.subscribe("quantity", lambda label: self._show_colouring(label))
        for ev in ("trial", "model", "options"):
            state.subscribe(ev, lambda *_: report.guard("Contributions", self._stale))

    def _start(self, forces=False):
        def run():
            if not self._busy.acquire(blocking=False):
                return  # one computation at a time per tab
            try:
                self.compute.disabled = True
                self.status.content = "_Computing the torques, the forces and the contributions\u2026_"
                self.state.contributions.compute(forces)
            except Exception as e:  # noqa: BLE001 - one line on the tab; it keeps serving
                self.status.content = f"**Not computed**: {str(e).splitlines()[0] if str(e) else type(e).__name__}"
                self.report("Contributions", e)
            finally:
                self.compute.disabled = False
                self._busy.release()

        threading.Thread(target=run, daemon=True, name="contributions").start()

    def _on_forces(self, f):
        ff = uploads.read_forces_upload(f.name, f.content)  # read in a child process, nothing stays behind
        mc = self.state.contributions.compute(ff)
        return f"{int(mc.computed.sum())} frames with {mc.forces_source}'s forces"

    def _on_colour(self):
        label = self.colour.value
        self.state.set_quantity("Support potential" if label == COLOURINGS[0] else label)

    def _show_colouring(self, label):
        want = label if label in TRIAL_QUANTITIES else COLOURINGS[0]
        if self.colour.value != want:
            with self._silent:
                self.colour.value = want

    def _show(self, mc):
        s = self.state
        key = ("contributions chart", id(mc))
        self.chart.image = s.cache.shared(key, lambda: chart_image(mc, f"{mc.trial.name}: contributions"), owner=mc)
        self.chart.visible = True
        self.status.content = summary_markdown(mc)
        self.back.visible = s.contributions.forces is not None
        self._show_frame()

    def _show_frame(self):
        mc = self.state.contributions.current()
        if mc is not None:
            self.frame_text.content = frame_markdown(mc, int(np.clip(self.state.frame, 0, len(mc.time) - 1)))

    def _stale(self):
        if self.state.contributions.current() is None:
            self.chart.visible = False
            self.frame_text.content = ""
            self.status.content = "_Not computed yet for this trial, model and options._"
            if self.state.quantity in TRIAL_QUANTITIES and self.state.trial is not None:
                self._start()  # the muscles are coloured by it: computed for the new trial, model or options

    def _export(self, ext):
        mc = self.state.contributions.current()
        if mc is None:
            raise ValueError("compute the contributions first")
        if ext == "csv":
            data = cr.frame_table(mc).to_csv(index=False).encode()
        else:
            data = charts.to_bytes(cf.plot(mc, title=f"{mc.trial.name}: contributions"), ext, dpi=200)
        name = exports_folder.trial_figure_name(mc.trial.name, "contributions", ext)
        exports_folder.save(self.exports_dir, name, data)
        self.client.send_file_download(name, data, save_immediately=True)
        self.client.add_notification("Exported", f"{name} (also in {self.exports_dir}/)", auto_close_seconds=4.0)
