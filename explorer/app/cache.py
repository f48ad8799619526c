"""Models and posture grids, computed once per (model, options) and shared by every client."""

from __future__ import annotations

import logging
import threading
import time
from dataclasses import dataclass

import numpy as np

import explorer
from explorer.grid import axis_values, full_grid

log = logging.getLogger("explorer.app")

AXES = ("theta1", "theta2", "theta3", "pelvic_tilt")


@dataclass(frozen=True)
class GridData:
    """The Table-1 grid (every combination, 5-degree steps) evaluated once; the constraint is the core's
    `valid` flag, so postures it excludes can be drawn grey. Arrays are indexed [i1, i2, i3, i_tilt, ...]."""

    axes: dict  # name -> (n,) degrees
    postures: np.ndarray  # (n1, n2, n3, nt, 4)
    valid: np.ndarray  # (n1, n2, n3, nt) bool
    foot_position: np.ndarray  # (n1, n2, n3, nt)
    lumbar: np.ndarray  # (n1, n2, n3, nt) OpenSim lumbar extension, degrees
    values: dict  # quantity key -> (n1, n2, n3, nt, M) core units
    limits: dict  # quantity key -> symmetric colour limit over valid postures (core units)
    seconds: float

    def nearest_index(self, axis: str, value: float) -> int:
        return int(np.argmin(np.abs(self.axes[axis] - value)))


class Cache:
    def __init__(self, model):
        self.model = model
        self._grids: dict = {}
        self._lock = threading.Lock()
        self._building: dict = {}
        meshes = {}
        self.meshes = meshes

    def grid(self, options: explorer.Options) -> GridData:
        """Blocks until the grid for these options exists (computing it at most once)."""
        with self._lock:
            if options in self._grids:
                return self._grids[options]
            ev = self._building.get(options)
            owner = ev is None
            if owner:
                ev = self._building[options] = threading.Event()
        if not owner:
            ev.wait()
            with self._lock:
                if options in self._grids:
                    return self._grids[options]
            return self.grid(options)
        try:
            g = self._compute(options)
            with self._lock:
                self._grids[options] = g
            return g
        finally:
            with self._lock:
                self._building.pop(options, None)
            ev.set()

    def _compute(self, options) -> GridData:
        from .colors import QUANTITIES

        t = time.perf_counter()
        pts = full_grid()
        res = explorer.evaluate(self.model, pts, options=options)
        axes = {a: axis_values(a) for a in AXES}
        shape = tuple(len(axes[a]) for a in AXES)
        valid = res.valid.reshape(shape)
        values, limits = {}, {}
        for q in QUANTITIES.values():
            v = q.of(res)
            values[q.key] = v.reshape(shape + (v.shape[1],))
            limits[q.key] = _limit(v[res.valid])
        dt = time.perf_counter() - t
        log.info("grid %s: %d postures in %.2f s", options, len(pts), dt)
        return GridData(axes, pts.reshape(shape + (4,)), valid, res.foot_position.reshape(shape),
                        res.opensim_angles[:, 3].reshape(shape), values, limits, dt)


def _limit(v):
    from .colors import symmetric_limit

    return symmetric_limit(v)
