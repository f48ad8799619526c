"""Trial: a whole recorded or synthetic sit-to-stand (timeline with its repetitions, playback, the paper's
Figure 4 over time and as mean +- SD over the repetitions, another recording overlaid)."""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import replace
from functools import lru_cache
from pathlib import Path

import numpy as np

from explorer.app import gui_images, sessions, uploads
from explorer.app.generic_overlay import GENERIC, GenericOverlay
from explorer.app.jobs import Latest, Quiet, one_at_a_time
from explorer.app.upload_answers import answer_uploads
from explorer.figures.trial_figures import CURVE_CHOICES, curve_members, frame_phase, potentials_over_time, repetitions_note, spread_image
from explorer.trials import figure4 as fig4
from explorer.trials import trial as trials

# Recordings to overlay: label -> bundled file (the same movement, measured other ways).
OVERLAYS = {"none": None, "smartphone video (OpenCap mono)": "opencap_sts_video_mono.mot",
            "smartphone video (WHAM)": "opencap_sts_video_wham.mot", "motion capture": "opencap_sts_mocap.mot",
            "the generic model of this model's family": GENERIC}

log = logging.getLogger("explorer.app")


def read_trial(path, grf_path=None, model=None):
    """A trial file (a .mot read with `model`'s own coordinates and signs), with its stance from a GRF file
    (given, or a *_grf.mot beside an *_ik.mot); read once per file version and model, and shared, read-only,
    by every tab that shows it."""
    return _read_trial(_stamp(Path(path)), None if grf_path is None else _stamp(Path(grf_path)), model)


def _stamp(p: Path):
    return str(p), p.stat().st_mtime_ns if p.exists() else None


@lru_cache(maxsize=8)
def _read_trial(path_key, grf_key, model):
    path = Path(path_key[0])
    grf_path = None if grf_key is None else Path(grf_key[0])
    if grf_path is None and path.suffix.lower() in (".mot", ".sto"):
        guess = path.with_name(path.name.replace("_ik", "_grf"))
        if guess != path and guess.exists():
            grf_path = guess
    # both files read whole before anything changes; a bundled recording in its own names and signs
    return trials.load_trial(path, grf_path, model=model, bundled_as_written=True)


class TrialPanel:
    def __init__(self, gui, state, report, client, trial_path=None, grf_path=None):
        self.state, self.report, self.client = state, report, client
        self.raster = self.raster_key = self.spread_key = None
        self.reps = None
        self.other = None  # the overlay recording (a panel display choice, like the curves)
        self._other_res = (None, None)
        self._generic = GenericOverlay()
        self.playing = False
        self.play_stats = (0, 0.0)
        self._silent = Quiet()  # the widgets' echoes of what the state set, per thread
        self._dragging = False
        with gui.add_folder("Trial", expand_by_default=False) as self.folder:  # "What each muscle did" sits in it
            self.info = gui.add_markdown("")
            self.session_note = gui.add_markdown("")
            self.session_pick = gui.add_dropdown("Session trial", ("-",), initial_value="-", visible=False)
            self.session_pick.on_update(lambda _: self._silent or report.guard("Session trial", self._on_session_pick))
            self.frame_slider = gui.add_slider("Frame", min=0, max=1, step=1, initial_value=0)
            self.frame_slider.on_update(one_at_a_time(self._on_frame_slider))
            self.play = gui.add_button("Play")
            self.play.on_click(lambda _: report.guard("Play/pause", self.toggle_play))
            self.loop = gui.add_checkbox("Loop", True)
            self.curves = gui.add_dropdown("Curves", CURVE_CHOICES, initial_value=CURVE_CHOICES[0])
            self.curves.on_update(lambda _: report.guard("Curves", self._render))
            self.fig4 = gui.add_image(np.full((60, 320, 3), 255, np.uint8), format="png")
            self.note = gui.add_markdown("")
            self.window = gui.add_dropdown("Mean \u00b1 SD over", tuple(fig4.WINDOWS), initial_value="rise")
            self.window.on_update(lambda _: report.guard("Figure 4 spread", self._render_spread))
            self.overlay = gui.add_dropdown("Overlay recording", tuple(OVERLAYS), initial_value="none")
            self.overlay.on_update(lambda _: report.guard("Overlay", self._pick_overlay))
            self.upload_overlay = gui.add_upload_button("Overlay a recording (.mot/.sto/.csv)", mime_type=".mot,.sto,.csv")
            answer_uploads(self.upload_overlay, state, client, "Overlay", self._on_overlay_upload)
            self.spread = gui.add_image(np.full((60, 320, 3), 255, np.uint8), format="png")
            self.spread_note = gui.add_markdown("")
            self.upload = gui.add_upload_button("Load trial (.mot/.sto/.csv)", mime_type=".mot,.sto,.csv")
            answer_uploads(self.upload, state, client, "Trial", self._on_upload)
            sessions.add_upload(gui, state, report, client)
            self.upload_grf = gui.add_upload_button("Stance from GRF (.mot)", mime_type=".mot,.sto")
            answer_uploads(self.upload_grf, state, client, "GRF", self._on_grf, loaded="Stance marked",
                           refused="Stance not marked")
            self.real = gui.add_button("Bundled sit-to-stand (motion capture)")
            self.real.on_click(lambda _: report.guard("Trial", self.load, trials.DEFAULT_TRIAL, None, True))
            self.synthetic = gui.add_button("Bundled synthetic trial")
            self.synthetic.on_click(lambda _: report.guard("Trial", self.load, trials.SYNTHETIC_TRIAL, None, True))
        # The figures are drawn off the thread that changed the tab (an upload is answered, a model switched,
        # before they are), one drawing at a time (self._drawing), the newest request only.
        self._drawing = threading.RLock()
        self._redraw = Latest(self._render, 0.0, report, "Figure 4", alive=lambda: not state.closed, daemon=False)
        for ev in ("model", "options", "selected", "display"):
            state.subscribe(ev, lambda *_: self._redraw.request())
        state.subscribe("frame", lambda f: self._show_marker(echo=True))
        state.subscribe("session", lambda ses: report.guard("Session", self._take_session, ses))
        if state.session is not None and trial_path is None:
            self._take_session(state.session, show=False)
        else:
            self.load(trial_path or trials.DEFAULT_TRIAL, grf_path, show=False)

    def load(self, path, grf_path=None, show=True):
        self.show_trial(read_trial(path, grf_path, self.state.model), show)

    def show_trial(self, t, show=True):
        """A trial read completely: only now does the tab take it."""
        self.playing = False
        self.play.label = "Play"
        self.raster = self.raster_key = None  # the previous figure: no marker drawn on it meanwhile
        self.state.load_trial(t)
        with self._silent:
            self.frame_slider.max = max(len(t.time) - 1, 1)
            self.frame_slider.value = 0
        if show:  # the tab takes frame 0 before the (slow) figures: a frame picked meanwhile is not undone
            self.state.show_frame(0)
        self._redraw.request()  # ends with the marker at the tab's current frame

    def _take_session(self, s, show=True):
        """An OpenCap session's trials listed (the state already holds its model); the first shown."""
        first = sessions.first_trial(s)
        with self._silent:
            self.session_pick.options = s.trial_files
            self.session_pick.value = s.trial_files[first]
            self.session_pick.visible = True
        self.session_note.content = sessions.describe(s)
        self.show_trial(s.trials[first], show)

    def _on_session_pick(self):
        s = self.state.session
        if s is None or self.session_pick.value not in s.trial_files:
            return
        self.show_trial(s.trials[s.trial_files.index(self.session_pick.value)])

    def _on_upload(self, f):
        t = uploads.read_trial_upload(f.name, f.content, self.state.model)  # no file stays behind
        self.show_trial(t)
        notes = f" Note: {' '.join(t.notes)}" if t.notes else ""
        return f"{len(self.state.trial.time)} frames.{notes}"

    def _on_grf(self, f):
        t = self.state.trial
        if t is None:
            raise ValueError("load a trial first")
        marked = uploads.read_stance_upload(f.name, f.content, t.time)
        self.show_trial(replace(t, marked=marked, marked_label="stance"))
        return f"{int(self.state.trial.marked.sum())} frames with the right foot on the ground"

    def _render(self):
        with self._drawing:
            self._draw()

    def _draw(self):
        s = self.state
        t, res = s.trial, s.trial_result()
        if t is None:
            return
        key = (id(t), id(res), self.curves.value, s.selected, s.sum_groups)
        if key == self.raster_key:
            return
        curves = curve_members(self.curves.value, s.selected, res.muscles, s.sum_groups)
        self.reps = s.cache.shared(("repetitions", id(t), id(res)), lambda: trials.repetitions(t, res), owner=(t, res))
        self.raster = s.cache.shared(("over time", id(t), id(res)) + key[2:], lambda: potentials_over_time(
            t, res, curves, t.marked_label or "marked", f"{t.name}: potentials over the trial", self.reps),
            owner=(t, res))
        self.raster_key = key
        note = repetitions_note(self.reps)
        if t.marked is not None:
            note += f"Shaded red: **{t.marked_label}** frames. "
        elif not self.reps.count:
            note += "No phase marked in this trial (a CSV `momentum_transfer` column or a GRF file marks one). "
        if t.notes:
            note += "".join(f"_Note: {n}_ " for n in t.notes)
        if "synthetic" in t.name:
            note += "The bundled trial is **synthetic** (generated, not recorded). "
        if s.sum_groups:
            note += "Groups: mean potential of the members (per newton). "
        self.note.content = note + "Black line: current frame."
        self._render_spread()
        self._show_marker()

    def _render_spread(self):
        """Figure 4 as mean +- SD over the repetitions, with the overlay recording's when there is one."""
        with self._drawing:
            self._draw_spread()

    def _draw_spread(self):
        s = self.state
        t, res, reps = s.trial, s.trial_result(), self.reps
        if t is None or reps is None:
            return
        ores = self._other_result()
        key = (self.raster_key, self.window.value, id(ores))
        if key == self.spread_key:
            return
        window, other_trial = self.window.value, self.other
        note = ""
        if self.other is GENERIC:  # the same postures and rises on the generic model
            other_trial, oreps, note = self._generic.label(t, reps, ores)
        elif ores is not None:
            oreps = trials.repetitions(other_trial, ores)
            note = f" Dashed: **{other_trial.name}**, {oreps.count} repetitions."

        def make():  # the same trial, window and overlay look the same in every tab: drawn once for all
            main = fig4.figure4(res, reps, window=window)
            other = {} if ores is None else {other_trial.name: fig4.figure4(ores, oreps, window=window)}
            return spread_image(main, other, t.name, f"{t.name}: {window}")

        self.spread.image = s.cache.shared(("spread", id(t), id(res), id(reps), window, id(ores)), make,
                                           owner=(t, res, reps, ores))
        self.spread_key = key
        self.spread_note.content = (f"Figure 4, mean \u00b1 SD over **{reps.count} repetitions** of {t.name} "
                                    f"(0\u2013100 % of {self.window.value}).{note}" if reps.count else
                                    "No sit-to-stand repetitions in this trial: no mean \u00b1 SD figure.")

    def _other_result(self):
        """The overlay recording evaluated by the state (the only evaluate caller), cached per model and options."""
        if self.other is None:
            return None
        if self.other is GENERIC:
            return self._generic.result(self.state)
        cache = self.state.cache  # one read of the model another thread may switch
        key = (id(self.other), id(cache.model), self.state.options)
        if self._other_res[0] != key:
            self._other_res = (key, self.state.evaluate_many(self.other.postures, cache=cache))
        return self._other_res[1]

    def _set_overlay(self, t):
        self.other = t
        self._render_spread()

    def _pick_overlay(self):
        name = OVERLAYS[self.overlay.value]
        self._set_overlay(name if name in (None, GENERIC) else trials.load_trial(
            trials.TRIALS_DIR / name, model=self.state.model, bundled_as_written=True))

    def _on_overlay_upload(self, f):
        t = uploads.read_trial_upload(f.name, f.content, self.state.model)  # no file stays behind
        self._set_overlay(t)
        return f"{len(t.time)} frames overlaid"

    def _show_marker(self, echo=False):
        """The current frame's marker and text; `echo`: the frame changed here (playback, a presenter), so the
        Frame slider is moved to it (never while the user's own slider is being followed)."""
        t, r = self.state.trial, self.raster
        if t is None or r is None:
            return
        f = int(np.clip(self.state.frame, 0, len(t.time) - 1))
        gui_images.show(self.fig4, r.at(float(t.time[f])))
        mark = frame_phase(self.reps, f) if self.reps is not None and len(self.reps.time) == len(t.time) else ""
        if t.marked is not None:
            mark += f" \u00b7 **{t.marked_label}**" if t.marked[f] else f" \u00b7 not {t.marked_label}"
        n, secs = self.play_stats
        fps = f" \u00b7 last playback {n / secs:.0f} frames/s" if secs > 0.5 else ""
        self.info.content = (f"**{t.name}** \u2014 frame {f + 1}/{len(t.time)}, t = {t.time[f]:.3f} s, "
                             f"\u03b80 = {float(t.postures[f, 0]):+.1f}\u00b0{mark}{fps}")
        if echo and not self._dragging and int(self.frame_slider.value) != f:  # never fight the user's own slider
            with self._silent:
                self.frame_slider.value = f

    def _on_frame_slider(self, e):
        if self._silent or e.client is None:
            return
        self.playing = False
        self.play.label = "Play"
        self._dragging = True  # one callback at a time (one_at_a_time): no older frame is echoed meanwhile
        try:
            self.report.guard("Frame", self.state.show_frame, int(self.frame_slider.value))
        finally:
            self._dragging = False

    def toggle_play(self):
        if self.playing:
            self.playing = False
            self.play.label = "Play"
            return
        if self.state.trial is None or len(self.state.trial.time) < 2:
            return
        self.playing = True
        self.play.label = "Pause"
        threading.Thread(target=self._play_loop, daemon=True, name="play").start()

    def _play_loop(self):
        s, t = self.state, self.state.trial
        times = np.asarray(t.time, float)
        start = 0 if s.frame >= len(times) - 1 else s.frame
        wall0 = began = time.perf_counter()
        shown = 0
        try:
            while self.playing and not s.closed and s.trial is t:
                f = int(np.searchsorted(times, times[start] + (time.perf_counter() - wall0), side="right") - 1)
                if f >= len(times) - 1:
                    s.show_frame(len(times) - 1)
                    shown += 1
                    if not self.loop.value:
                        break
                    start, wall0 = 0, time.perf_counter()
                    continue
                if f != s.frame:
                    s.show_frame(f)
                    shown += 1
                nxt = times[min(f + 1, len(times) - 1)] - times[start]
                time.sleep(max(0.002, min(0.05, nxt - (time.perf_counter() - wall0))))
        finally:
            secs = time.perf_counter() - began
            self.play_stats = (shown, secs)
            if secs > 0.5:
                log.info("playback %d frames in %.2f s (%.1f frames/s)", shown, secs, shown / secs)
            if s.trial is t and not s.closed:
                self.playing = False
                self.play.label = "Play"
                self._show_marker()
