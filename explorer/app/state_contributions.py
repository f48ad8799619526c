"""What each muscle did along a tab's trial, held for the tab's state (composition: TabState.contributions).

Computed on demand (explorer.muscle_contributions: about a second for a 13 s recording), once per trial,
model, pivot, bilateral posture and force file, and shared read-only by every tab that asks the same (the
model's cache). Event "contributions" (the MuscleContributions) once it is the tab's. The colourings of
TRIAL_QUANTITIES read a frame of it, on a colour scale fixed over the trial (98th percentile of the
computed frames), so that scrubbing the timeline costs a lookup, not a computation.
"""

from __future__ import annotations

import threading

import numpy as np

import explorer
from explorer.analyses.quantities import Quantity
from explorer.figures.animation import trial_colours


class TrialContributions:
    def __init__(self, state):
        self._state = state
        self._lock = threading.Lock()
        self._held = (None, None)  # (key, MuscleContributions)
        self._forces = None  # an uploaded ForceFile, used instead of static optimization
        self._scales = {}

    def _key(self):
        s = self._state
        return id(s.trial), id(s.cache), s.options.pivot, s.options.bilateral, id(self._forces)

    @property
    def forces(self):
        return self._forces

    def current(self):
        """The tab's trial's contributions if computed for its model and options, else None."""
        key, mc = self._held
        return mc if key == self._key() else None

    def start(self):
        """`compute` in the background (a colouring asked for before the contributions were there)."""
        if self._state.trial is None:
            raise explorer.InputError("load a trial first: contributions are a recording's")

        def run():
            try:
                self.compute()
            except Exception as e:  # noqa: BLE001 - reported on the tab; the tab keeps serving
                self._state.report("Contributions", e)

        threading.Thread(target=run, daemon=True, name="contributions").start()

    def compute(self, forces=False):
        """Compute (or take the shared) contributions of the tab's trial; blocking, from a panel's worker.
        `forces`: a ForceFile to use from now on, None to go back to static optimization, False to keep."""
        s = self._state
        if s.trial is None:
            raise explorer.InputError("load a trial first: contributions are a recording's")
        if forces is not False:
            self._forces = forces
        trial, model, options, ff = s.trial, s.model, explorer.Options(s.options.pivot, s.options.bilateral), self._forces
        key = self._key()
        mc = s.cache.shared(("contributions",) + key, lambda: explorer.muscle_contributions(model, trial, options,
                                                                                            forces=ff), owner=(trial, ff))
        with self._lock:
            self._held = (key, mc)
        s._notify("contributions", mc)
        s._request()
        return mc

    def at(self, q: Quantity, frame: int) -> tuple[np.ndarray, float]:
        """(M,) a TRIAL_QUANTITIES quantity at the trial's `frame` (0 where not computed) and the trial's colour
        scale; zeros and 1 before the contributions are computed."""
        mc = self.current()
        if mc is None:
            return np.zeros(len(self._state.muscles)), 1.0
        values, limit = self._scaled(q, mc)
        f = int(np.clip(frame, 0, len(values) - 1))
        return values[f].copy(), limit

    def along(self, q: Quantity) -> tuple[np.ndarray, float]:
        """(T, M) a TRIAL_QUANTITIES quantity at every frame of the tab's trial (0 where not computed) and the
        trial's colour scale: what `at` gives frame by frame (a trial animation's colours). Computed first if it
        is not yet (blocking, from a panel's worker)."""
        return self._scaled(q, self.current() or self.compute())

    def _scaled(self, q, mc):
        """(T, M) the quantity, 0 where not computed, and its scale over the computed frames (animation.trial_colours),
        kept for the trial: scrubbing the timeline is a lookup."""
        welded = self._state.options.welded_foot
        key = (id(mc), q.key, welded)
        hit = self._scales.get(key)
        if hit is None or hit[0] is not mc:
            hit = (mc, *trial_colours(q, contributions=mc, welded_foot=welded))
            self._scales = {key: hit}
        return hit[1], hit[2]
