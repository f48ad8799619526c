"""Models and posture grids, computed once per (model, options) and shared by every client."""

from __future__ import annotations

import logging
import threading
import time
import weakref
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

import explorer
from explorer.dynamics.grid import axis_values, full_grid

log = logging.getLogger("explorer.app")

AXES = ("theta1", "theta2", "theta3", "pelvic_tilt")
SHARED = 8  # shared rasters and trial evaluations kept per model (a raster is ~0.5-1 MB), more while tabs hold them


@dataclass(frozen=True, eq=False)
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
    result: object = None  # the core's Result over the grid (for capacities at another strength)

    def nearest_index(self, axis: str, value: float) -> int:
        return int(np.argmin(np.abs(self.axes[axis] - value)))


class Cache:
    def __init__(self, model):
        self.model = model
        self._grids: dict = {}
        self._lock = threading.Lock()
        self._building: dict = {}
        self.meshes: dict = {}  # body -> (vertices, faces) for display, or None (see view_geometry)
        self.moving_meshes: dict = {}  # the same, lighter: drawn while the posture keeps moving
        self._strength: dict = {}  # (id(grid), strength) -> GridData with its capacities at that strength
        self._shared: OrderedDict = OrderedDict()  # key -> (owner, value), see shared()
        self._weak: dict = {}  # key -> (weak owner, weak value): older shared values, while a tab holds them
        self._making: dict = {}  # key -> Event, while one tab makes it
        self._outliners: dict = {}  # rotation step -> the model's sagittal bone outliner

    def shared(self, key, make, owner=None):
        """A read-only value made once per key for every tab of this model (e.g. a figure raster, a trial's
        evaluation): tabs asking at the same time wait for the one that makes it. The SHARED most recent are
        kept; older ones only while a tab still holds them (a class that leaves leaves no figures behind).
        `owner`: an object the key names by id(), kept with the value so that the id cannot be reused."""
        while True:
            with self._lock:
                hit = self._shared.get(key)
                if hit is None:
                    hit = self._revive(key)
                if hit is not None and _same_objects(hit[0], owner):
                    self._shared.move_to_end(key)
                    return hit[1]
                ev = self._making.get(key)
                if ev is None:
                    ev = self._making[key] = threading.Event()
                    break
            ev.wait(60)
        try:
            value = make()
            with self._lock:
                self._shared[key] = (owner, value)
                self._shared.move_to_end(key)
                while len(self._shared) > SHARED:
                    old, (o, v) = self._shared.popitem(last=False)
                    try:
                        self._weak[old] = (_weak(o), weakref.ref(v))
                    except TypeError:  # a value that takes no weak reference (a tuple) is simply dropped
                        pass
                self._weak = {k: w for k, w in self._weak.items() if w[1]() is not None}
            return value
        finally:
            with self._lock:
                self._making.pop(key, None)
            ev.set()

    def _revive(self, key):
        """An older shared value that some tab still holds: back among the recent ones (lock held)."""
        w = self._weak.pop(key, None)
        if w is None:
            return None
        owner, value = _strong(w[0]), w[1]()
        if value is None or owner is _GONE:
            return None
        self._shared[key] = (owner, value)
        return owner, value

    def outliner(self, bodies, rotation_step: float = 0.0):
        """The model's sagittal bone outliner (full-resolution meshes, outlines cached), built once."""
        from explorer.figures.outlines import Outliner, model_meshes

        with self._lock:
            ol = self._outliners.get(rotation_step)
            if ol is None:
                ol = self._outliners[rotation_step] = Outliner(model_meshes(self.model, bodies), rotation_step)
        return ol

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

    def strength_grid(self, grid: GridData, strength: dict | None) -> GridData:
        """`grid` with its capacity values at this strength what-if (computed by the core, cached). The colour
        limits stay the nominal-strength ones: a fixed scale, so a weaker group shows paler."""
        if not strength or grid.result is None or not any(k.endswith("_capacity") for k in grid.values):
            return grid
        from dataclasses import replace

        from explorer.analyses.quantities import QUANTITIES

        key = (id(grid), tuple(sorted(strength.items())))
        with self._lock:
            hit = self._strength.get(key)
        if hit is not None:
            return hit
        values = dict(grid.values)
        for q in QUANTITIES.values():
            if q.capacity and q.key in values:
                values[q.key] = q.of(grid.result, self.model, strength).reshape(values[q.key].shape)
        g = replace(grid, values=values)
        with self._lock:
            if len(self._strength) >= 8:
                self._strength.pop(next(iter(self._strength)))
            self._strength[key] = g
        return g

    def _compute(self, options) -> GridData:
        from explorer.analyses.quantities import QUANTITIES

        t = time.perf_counter()
        pts = full_grid()
        res = explorer.evaluate(self.model, pts, options=options, paths=False)
        axes = {a: axis_values(a) for a in AXES}
        shape = tuple(len(axes[a]) for a in AXES)
        valid = res.valid.reshape(shape)
        values, limits = {}, {}
        for q in QUANTITIES.values():
            try:
                v = q.of(res, self.model)  # capacities at nominal strength: their fixed colour scale
            except explorer.InputError as e:  # e.g. a model whose muscles the capacity does not support
                log.info("grid %s: no %s (%s)", options, q.label.lower(), str(e).splitlines()[0])
                continue
            values[q.key] = v.reshape(shape + (v.shape[1],))
            limits[q.key] = _limit(v[res.valid])
        dt = time.perf_counter() - t
        log.info("grid %s: %d postures in %.2f s", options, len(pts), dt)
        return GridData(axes, pts.reshape(shape + (4,)), valid, res.foot_position.reshape(shape),
                        res.opensim_angles[:, 3].reshape(shape), values, limits, dt, res)


def _limit(v):
    from explorer.figures.colors import symmetric_limit

    return symmetric_limit(v)


class Caches:
    """One Cache per model (by name and source), shared by every tab that chooses that model. The models
    given at start stay; of the others (uploads, the other bundled model) the `keep` most recently used
    are kept (a tab still showing an older one keeps its Cache until it changes model)."""

    def __init__(self, *models, keep: int = 3):
        self._lock = threading.Lock()
        self._pinned: dict[str, Cache] = {}
        self._recent: OrderedDict[str, Cache] = OrderedDict()
        self.keep = keep
        for m in models:
            self._pinned[_key(m)] = Cache(m)

    def get(self, model) -> Cache:
        key = _key(model)
        with self._lock:
            if key in self._pinned:
                return self._pinned[key]
            if key not in self._recent:
                self._recent[key] = Cache(model)
            self._recent.move_to_end(key)
            while len(self._recent) > self.keep:
                self._recent.popitem(last=False)
            return self._recent[key]


_GONE = object()


def _weak(owner):
    """A weak form of a shared value's owner (None, an object, or a tuple of them)."""
    if isinstance(owner, tuple):
        return tuple(_weak(o) for o in owner)
    return None if owner is None else weakref.ref(owner)


def _strong(w):
    """The owner back from _weak, or _GONE if any part of it no longer exists."""
    if isinstance(w, tuple):
        parts = tuple(_strong(x) for x in w)
        return _GONE if any(p is _GONE for p in parts) else parts
    if w is None:
        return None
    o = w()
    return _GONE if o is None else o


def _same_objects(a, b) -> bool:
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(x is y for x, y in zip(a, b))
    return a is b


def _key(model) -> str:
    return f"{model.name}|{model.source}"
