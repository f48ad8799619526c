"""Export: the 3D view as a slide-ready PNG (framed for the image, optional legend and caption), the
sagittal figure (SVG/PDF, bone outlines), the loaded trial as an animation (GIF/MP4, with progress), the
grid views and the bar chart, the posture's table (CSV). Files are downloaded by the browser and kept in
the exports folder."""

from __future__ import annotations

import contextlib
import csv
import io
import logging
import threading
import time
from pathlib import Path

from explorer.app import exporting, exports_folder
from explorer.app.exports_folder import export_name, trial_export_name
from explorer.app.view_geometry import CAMERA_FOV, PLANE_Z, meshes_for
from explorer.figures import animation
from explorer.figures import charts as figures
from explorer.figures import sagittal_figure as sagittal
from explorer.figures.grid_figures import figure, grid_for

log = logging.getLogger("explorer.app")


def table_csv(res) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf)
    p, a = res.postures[0], res.opensim_angles[0]
    w.writerow(["# theta0..3, pelvic tilt (deg)"] + [f"{x:g}" for x in p])
    w.writerow(["# ankle, knee, hip, lumbar, pelvic tilt (deg)"] + [f"{x:g}" for x in a])
    w.writerow(["# options", f"pivot={res.options.pivot}", f"bilateral={res.options.bilateral}",
                f"welded_foot={res.options.welded_foot}", f"valid={bool(res.valid[0])}",
                f"foot_position={res.foot_position[0]:.6g}"])
    w.writerow(["muscle", "trunk", "support_m_s-2_N-1", "progression_m_s-2_N-1", "moment_arm_hip_m",
                "moment_arm_knee_m", "moment_arm_ankle_m", "moment_arm_lumbar_m"])
    for m, name in enumerate(res.muscles):
        w.writerow([name, bool(res.trunk[m]), f"{res.support[0, m]:.8g}", f"{res.progression[0, m]:.8g}",
                    *(f"{x:.8g}" for x in res.moment_arms[0, m])])
    return buf.getvalue().encode()


def folder_text(folder: Path) -> str:
    """The Export folder's first line: where the server keeps every export."""
    return f"Downloaded by your browser, and kept on the server in `{folder}`"


class ExportPanel:
    def __init__(self, gui, state, report, client, exports_dir: Path, scene=None):
        self.state, self.report, self.client, self.exports_dir = state, report, client, Path(exports_dir)
        # the 3D view's lines are drawn in screen pixels, and lighter bones while moving: an export renders the
        # lines in metres and the full bones (Scene.for_export)
        self._lines_for_export = scene.for_export if scene is not None else contextlib.nullcontext
        self._animating = False
        with gui.add_folder("Export", expand_by_default=False):
            self.where = gui.add_markdown(folder_text(self.exports_dir))
            self.size = gui.add_dropdown("Size", tuple(exporting.SIZES), initial_value="1920\u00d71080")
            self.bg = gui.add_dropdown("Background", ("white", "transparent"), initial_value="white")
            self.annotate = gui.add_checkbox("Legend and caption", True)
            self.shot = gui.add_button("Screenshot (PNG)")
            self.shot.on_click(lambda _: report.guard("Screenshot", self._screenshot))
            self.vec = gui.add_button_group("Sagittal figure", ("SVG", "PDF"))
            self.vec.on_click(lambda e: report.guard("Sagittal figure", self._vector, e.target.value.lower()))
            self.anim = gui.add_button_group("Trial animation", ("GIF", "MP4"))
            self.anim.on_click(lambda e: report.guard("Trial animation", self._animation, e.target.value.lower()))
            self.anim_progress = gui.add_progress_bar(0.0, visible=False)
            for which, label in (("heatmap", "Heatmap"), ("figure3", "Figure 3"), ("bars", "Bar chart")):
                b = gui.add_button_group(label, ("PNG", "SVG"))
                b.on_click(lambda e, w=which, lab=label: report.guard(f"{lab} export", self._figure, w,
                                                                       e.target.value.lower()))
            self.csv = gui.add_button("Posture table (CSV)")
            self.csv.on_click(lambda _: report.guard("CSV export", self._csv))

    def deliver(self, name: str, data: bytes):
        exports_folder.save(self.exports_dir, name, data)  # bounded: the oldest exports go first
        self.client.send_file_download(name, data, save_immediately=True)
        log.info("client %s: exported %s (%d bytes)", self.client.client_id, name, len(data))
        self.client.add_notification("Exported", f"{name} (also in {self.exports_dir}/)", auto_close_seconds=4.0)

    @staticmethod
    def _name(view, stem, ext):
        """Named after the posture of the view the content was made from (theta0 too, when not 0)."""
        return export_name(stem, view.result.postures[0], ext)

    def _screenshot(self):
        """The 3D view framed for the image's own aspect (body centred, 80 % of the height), the user's camera
        untouched; with "Legend and caption", the colour bar and a line naming model, posture, quantity."""
        w, h = exporting.SIZES[self.size.value]
        view, s = self.state.view, self.state
        q = view.quantity
        pts = exporting.body_points(view.result, meshes_for(s.cache, view.result.bodies), PLANE_Z)
        legend = text = None
        if self.annotate.value:
            legend = (view.limit * q.scale, q.label, q.unit)
            text = exporting.caption(view.model.name, s.posture, q.label.lower(), q.unit, s.theta0)
        note = self.client.add_notification("Rendering screenshot", f"{w}\u00d7{h}", loading=True,
                                            with_close_button=False)
        t0 = time.perf_counter()
        try:
            with self._lines_for_export():
                data = exporting.screenshot_png(self.client, w, h, self.bg.value == "transparent", points=pts,
                                                fov=CAMERA_FOV, legend=legend, caption_text=text)
        finally:
            note.remove()
        log.info("client %s: %dx%d PNG rendered in %.2f s", self.client.client_id, w, h, time.perf_counter() - t0)
        self.deliver(self._name(view, f"view_{w}x{h}", "png"), data)

    def vector_figure(self, fmt, view=None):
        view, s = view or self.state.view, self.state
        outlines = s.cache.outliner(view.result.bodies).at(view.result, 0)
        q = view.quantity
        fig = sagittal.sagittal_figure(view.result, outlines, view.values, view.limit, view.selected, q.label, q.unit,
                               q.scale, s.presentation)
        return figures.to_bytes(fig, fmt)

    def _animation(self, fmt):
        """Start rendering the loaded trial as `fmt` in a thread; its progress on a bar and a notification."""
        s = self.state
        if s.trial is None:
            raise ValueError("no trial loaded: load one in the Trial panel first")
        if self._animating:
            self.client.add_notification("Animation", "one is already rendering", auto_close_seconds=3.0)
            return
        self._animating = True
        bar = self.anim_progress
        bar.value, bar.visible = 0.0, True
        note = self.client.add_notification(f"Rendering {fmt.upper()} animation", "starting\u2026", loading=True,
                                            with_close_button=False)

        def progress(done, total):
            bar.value = 100.0 * done / total
            if done == total or done % 10 == 0:
                note.body = f"frame {done} of {total}"

        def job():
            try:
                self.report.guard("Trial animation", self._render_animation, fmt, progress)
            finally:
                note.remove()
                bar.visible = False
                self._animating = False

        threading.Thread(target=job, daemon=True, name="animation").start()

    def _render_animation(self, fmt, progress):
        s, view = self.state, self.state.view
        trial, q = s.trial, view.quantity
        t0 = time.perf_counter()
        res = s.evaluate_many(trial.postures, paths=True)
        if q.trial:  # what each muscle did, frame by frame, on the trial's fixed scale (as the timeline shows it)
            values, limit = s.contributions.along(q)
            if len(values) != len(trial.time):
                raise RuntimeError(f"the trial changed while {trial.name}'s animation was being prepared: export it again")
        else:
            values, limit = q.of(res, view.model, view.strength), view.limit
        outliner = s.cache.outliner(res.bodies, animation.ROTATION_STEP)
        data = animation.trial_animation(res, outliner, values, limit, view.selected, q.label, q.unit,
                                         q.scale, trial.time, trial.name, fmt, s.presentation, progress,
                                         cancel=lambda: s.closed)
        log.info("client %s: %s of %d trial frames in %.1f s", self.client.client_id, fmt, len(trial.time),
                 time.perf_counter() - t0)
        self.deliver(trial_export_name(trial.name, q.key, fmt), data)

    def _vector(self, fmt):
        view = self.state.view
        self.deliver(self._name(view, "sagittal", fmt), self.vector_figure(fmt, view))

    def _figure(self, which, fmt):
        view, s = self.state.view, self.state
        if view.grid is None and which != "bars":
            raise RuntimeError("the posture grid is still being computed")
        grid = grid_for(view, s.cache) if view.grid is not None else None
        fig = figure(which, view, grid, s.heat_axes, s.presentation)
        self.deliver(self._name(view, which, fmt), figures.to_bytes(fig, fmt, dpi=200))

    def _csv(self):
        view = self.state.view
        self.deliver(self._name(view, "potentials", "csv"), table_csv(view.result))
