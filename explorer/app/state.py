"""One browser tab's state: the single source of truth of what the tab shows, and its only notifier.

Everything a tab shows follows from these fields: the posture (theta1..3, pelvic tilt) and theta0, the options,
the model, the colouring quantity, the selected muscle, the strength what-if, the trial and its frame (and what
each muscle did along it: state_contributions), and two display choices. Panels change them only through the
methods below and listen to named changes: "view" (a new `View`: the scene, live text), "posture" (set by the
state itself: the sliders), "model", "options", "grid", "trial", "frame", "strength", "quantity", "selected",
"display", "contributions"; state_teaching's.

Many tabs on one small server: a burst of slider moves computes only the newest pending posture (latest wins), one
computation per tab at a time on the server's update threads (app/updates: the postures of the tabs waiting at once
are evaluated in one call), no lock held while listeners draw. No viser here."""

from __future__ import annotations

import contextlib
import logging
import threading
import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

import explorer
from explorer.analyses.groups import default_muscle, names_known
from explorer.analyses.quantities import QUANTITIES, Quantity, any_quantity
from explorer.app.state_contributions import TrialContributions
from explorer.app.state_session import SessionMixin
from explorer.app.state_teaching import TeachingMixin
from explorer.app.updates import thread_runner
from explorer.figures.colors import symmetric_limit

log = logging.getLogger("explorer.app")

# Presets: theta1..3, pelvic tilt (deg). The paper's initial posture; the other two are this GUI's illustrations
# (the paper gives only the tilts: ~15 deg anterior for young adults, ~30 for knee OA, a more posterior KOA foot).
PRESETS = {
    "Initial (paper)": (0.0, 90.0, -90.0, 0.0),
    "Young adult": (-15.0, 95.0, -115.0, -15.0),
    "Knee OA": (-10.0, 90.0, -120.0, -30.0),
}
DEFAULT = PRESETS["Initial (paper)"]
DEFAULT_QUANTITY = "Support potential"
EVENTS = ("view", "posture", "model", "options", "grid", "trial", "frame", "strength", "quantity", "selected",
          "display", "lesson", "caption", "hidden", "session", "draft", "camera", "contributions")


@dataclass(frozen=True)
class View:
    """One consistent snapshot to draw: the evaluated posture and the muscle colouring on it."""

    result: explorer.Result  # one posture (index 0), with muscle paths
    values: np.ndarray  # (M,) the quantity at this posture, core units
    limit: float  # half-width of the symmetric colour scale (core units)
    quantity: Quantity
    selected: str
    strength: dict | None
    grid: object | None  # the shared GridData of this model and options, once computed
    model: explorer.Model
    hidden: bool = False  # predict, then reveal: the muscle values are not shown until the reveal


class TabState(TeachingMixin, SessionMixin):
    def __init__(self, caches, model, run=thread_runner, timing: list | None = None, report=None,
                 load_grid=True, batch=contextlib.nullcontext):
        self.caches, self.batch = caches, batch  # batch(): what the listeners of a view send, sent as one
        self.cache = caches.get(model)
        self.timing = timing if timing is not None else []
        self.report = report or (lambda what, e: log.error("%s failed: %s", what, e))
        self._run = run
        self._lock = threading.RLock()
        self._listeners = defaultdict(list)
        self.posture = tuple(float(v) for v in DEFAULT)
        self.theta0 = 0.0  # foot angle (deg): 0 from the sliders, a trial frame's own value
        self.options = explorer.Options()
        self.quantity = DEFAULT_QUANTITY
        self.strength: dict | None = None
        self.sum_groups, self.presentation = False, False
        self.heat_axes = ("theta1", "theta3")  # the heatmap's x and y grid axes
        self.trial, self.frame, self.grid = None, 0, None
        self.closed, self._scheduled, self._done, self._res = False, False, None, None
        self._trial_res = (None, None)
        self.contributions = TrialContributions(self)  # what each muscle did along the trial, once computed
        self.muscles = list(self._evaluate(self.cache, self.options, self.theta0, self.posture).muscles)
        self.selected = default_muscle(self.muscles)
        self._done = self._inputs()
        self.view = self._compute(self._done)
        if load_grid:
            self._start_grid()

    # ------------------------------------------------------------ listening
    def subscribe(self, event: str, fn):
        if event not in EVENTS:
            raise ValueError(f"no state event {event!r}")
        self._listeners[event].append(fn)

    def _notify(self, event, *args):
        with self.batch() if event == "view" else contextlib.nullcontext():
            for fn in list(self._listeners[event]):
                try:
                    fn(*args)
                except Exception as e:  # noqa: BLE001 - one listener's failure is reported, the others still run
                    self.report(f"Showing {event}", e)

    @property
    def model(self):
        return self.cache.model

    # ------------------------------------------------------------ changes
    def set_posture(self, values, theta0=None, echo=False):
        """theta1..3, pelvic tilt (deg), `theta0` if given; `echo`: tell the posture panel (preset, trial frame...)."""
        p = tuple(float(v) for v in values)
        if len(p) != 4 or not all(np.isfinite(p)):
            raise explorer.InputError(f"posture {values!r}: expected 4 finite angles (deg)")
        with self._lock:
            self.posture = p
            if theta0 is not None:
                self.theta0 = float(theta0)
        if echo:
            self._notify("posture", p, self.theta0)
        self._request()

    def set_options(self, pivot=None, bilateral=None, welded_foot=None):
        o = self.options
        new = explorer.Options(o.pivot if pivot is None else pivot, o.bilateral if bilateral is None else bool(bilateral),
                               o.welded_foot if welded_foot is None else bool(welded_foot))
        if new == o:
            return
        with self._lock:
            self.options, self.grid = new, None
        self._notify("options", new)
        self._start_grid()
        self._request()

    def set_model(self, model):
        cache = self.caches.get(model)
        res = explorer.evaluate(model, [[self.theta0, *self.posture]], options=self.options)  # fails before any change
        with self._lock:
            self.cache, self.grid = cache, None
            self.muscles = list(res.muscles)
            if self.selected not in self.muscles:
                self.selected = default_muscle(self.muscles)
            self.strength = None if self.strength and not names_known(self.strength, self.muscles) else self.strength
        self._notify("model", model)
        self._start_grid()
        self._request()

    def set_quantity(self, label: str):
        """A posture's quantity, or a trial's (its contributions computed first, in the background, if need be)."""
        if any_quantity(label).trial and self.contributions.current() is None:
            self.contributions.start()
        self.quantity = label
        self._notify("quantity", label)
        self._request()

    def select(self, muscle: str):
        if muscle not in self.muscles:
            raise explorer.InputError(f"muscle {muscle!r} is not in {self.model.name}")
        self.selected = muscle
        self._notify("selected", muscle)
        self._request()

    def set_strength(self, group: str, percent: float):
        """F_max of a muscle or group scaled by (1 + percent/100); 0 % is nominal strength."""
        percent = float(percent)
        if not np.isfinite(percent) or percent < -100:
            raise explorer.InputError(f"strength change {percent}%: use a finite value >= -100")
        s = {group: 1.0 + percent / 100.0} if percent != 0 else None
        if s and not names_known(s, self.muscles):
            raise explorer.InputError(f"strength: {group!r} is neither a muscle of this model nor a group in it")
        self.strength = s
        self._notify("strength", s)
        self._request()

    def set_display(self, sum_groups=None, presentation=None, heat_axes=None):
        """Display choices: muscles summed into groups, the presentation look, the heatmap's two axes."""
        if heat_axes is not None:
            x, y = heat_axes
            if x == y or not {x, y} <= {"theta1", "theta2", "theta3", "pelvic_tilt"}:
                raise explorer.InputError(f"heatmap: choose two different axes (got {x}, {y})")
            self.heat_axes = (x, y)
        if sum_groups is not None:
            self.sum_groups = bool(sum_groups)
        if presentation is not None:
            self.presentation = bool(presentation)
        self._notify("display")

    def load_trial(self, trial):
        with self._lock:
            self.trial, self.frame = trial, 0
        self._notify("trial", trial)

    def show_frame(self, f: int):
        """The trial's frame f: its theta0 and posture become the tab's."""
        t = self.trial
        if t is None:
            raise explorer.InputError("no trial loaded")
        f = int(np.clip(f, 0, len(t.time) - 1))
        self.frame = f
        self.set_posture(t.postures[f, 1:], theta0=t.postures[f, 0], echo=True)
        self._notify("frame", f)

    def close(self):
        self.closed = True  # the tab is gone: nothing more is computed or drawn for it
        self._listeners.clear()

    # ------------------------------------------------------------ evaluations (the tab's only calls)
    def evaluate_many(self, postures, paths=False, cache=None):
        """The current model (`cache`'s: one read of a model another thread may switch) and options at many postures."""
        return explorer.evaluate((cache or self.cache).model, postures, options=self.options, paths=paths)

    def trial_result(self):
        """The loaded trial evaluated at every frame (no paths), cached per trial, model and options."""
        t, c, o = self.trial, self.cache, self.options
        if t is not None and self._trial_res[0] != (key := (id(t), id(c), o)):  # one per file: evaluated once for all tabs
            self._trial_res = (key, c.shared(("trial",) + key, lambda: explorer.evaluate(c.model, t.postures, options=o), t))
        return None if t is None else self._trial_res[1]

    def _evaluate(self, cache, options, theta0, posture):
        key, hit = (cache, options, theta0, posture), self._res
        if hit is None or hit[0] != key:
            self._res = hit = (key, explorer.evaluate(cache.model, [[theta0, *posture]], options=options))
        return hit[1]

    def wanted_evaluation(self):
        """(cache, options, theta0, posture) the next draw evaluates, None if at hand (app/updates evaluates it)."""
        with self._lock:
            key = (self.cache, self.options, self.theta0, self.posture)
        return None if self.closed or (self._res is not None and self._res[0] == key) else key

    def take_evaluation(self, key, res):
        self._res = (key, res)

    # ------------------------------------------------------------ the update path (coalesced, latest wins)
    def _inputs(self):
        """Everything the view depends on (objects compare by identity)."""
        st = tuple(sorted(self.strength.items())) if self.strength else None
        trial = (self.frame, id(self.contributions.current())) if QUANTITIES.get(self.quantity) is None else None
        return (self.cache, self.options, self.theta0, self.posture, self.quantity, self.selected, st, self.grid, self.hidden,
                trial)

    def _request(self):
        with self._lock:
            if self._scheduled or self.closed:
                return
            self._scheduled = True
        self._run(self._drain)

    def _drain(self):
        with self._lock:
            want = self._inputs()
            if want == self._done or self.closed:
                self._scheduled = False
                return
        t0, view = time.perf_counter(), None
        try:
            view = self._compute(want)
        except Exception as e:  # noqa: BLE001 - reported; the tab keeps its last good view
            self.report("Posture update", e)
        self._done, self.view = want, view or self.view
        if view is not None:
            self._notify("view", view)
            self.timing.append(time.perf_counter() - t0)
            del self.timing[:-10000]
        with self._lock:
            self._scheduled = more = not self.closed and self._inputs() != self._done
        if more:  # computed once per turn: anything newer queues behind the other tabs (no tab holds a worker)
            self._run(self._drain)

    def _compute(self, inputs) -> View:
        cache, options, theta0, posture, quantity, selected, strength, grid, hidden, trial = inputs
        res = self._evaluate(cache, options, theta0, posture)
        q = any_quantity(quantity)
        strength = dict(strength) if strength else None
        if q.trial:  # the trial frame's, on the trial's fixed scale
            values, limit = self.contributions.at(q, trial[0])
        elif grid is not None and q.key in grid.limits:
            values, limit = q.of(res, cache.model, strength)[0], grid.limits[q.key]  # fixed per model and options
        else:
            values = q.of(res, cache.model, strength)[0]
            limit = symmetric_limit(values, 100.0)
        return View(res, values, limit, q, selected, strength, grid, cache.model, hidden)

    # ------------------------------------------------------------ the shared grid
    def _start_grid(self):
        cache, opts = self.cache, self.options

        def load():
            try:
                g = cache.grid(opts)
            except Exception as e:  # noqa: BLE001
                self.report("Posture grid", e)
                return
            with self._lock:
                if cache is not self.cache or opts != self.options:
                    return  # changed meanwhile: that change loads its own
                self.grid = g
            self._notify("grid", g)
            self._request()

        threading.Thread(target=load, daemon=True, name="grid-load").start()

    @property
    def pending(self) -> bool:  # a newer posture (or setting) is waiting to be drawn, or being drawn
        return self._scheduled

    def wait_idle(self, timeout=10.0):
        """Block until the newest inputs are drawn (tests and benchmarks)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            with self._lock:
                if not self._scheduled and self._done == self._inputs():
                    return True
            time.sleep(0.005)
        return False
