"""Reading an .osim file's muscles: each muscle's path (points, conditional and moving points, the wrap
objects it wraps over) and parameters. Part of the reader (`reader._Reader` reads with these methods)."""

from __future__ import annotations

import numpy as np

from explorer.osim.model import ActiveForceLength, Muscle, PathPoint, PathWrap

_WRAP_METHODS = {"hybrid", "midpoint", "axial"}
_SUPPORTED_POINTS = {"PathPoint", "ConditionalPathPoint", "MovingPathPoint"}
_SUPPORTED_MUSCLES = {"Thelen2003Muscle", "Millard2012EquilibriumMuscle", "Millard2012AccelerationMuscle",
                      "Schutte1993Muscle_Deprecated", "Delp1990Muscle_Deprecated", "RigidTendonMuscle",
                      "DeGrooteFregly2016Muscle"}


class MuscleReading:
    """The muscle part of the reader: needs the reader's `fail`, `text`, `floats`, `number`, `function`."""

    def muscles(self, model_el, bodies, coordinates) -> tuple[tuple[Muscle, ...], tuple[str, ...]]:
        """The muscles, and the path forces read past: those that are not muscles (no
        max_isometric_force: a PathActuator, PathSpring, Ligament, ...). A muscle class not known here
        is refused: its force-length curves would change a capacity."""
        out, ignored = [], []
        forces = model_el.find("ForceSet/objects")
        for m in list(forces) if forces is not None else []:
            path_el = m.find("GeometryPath")
            if path_el is None:
                continue  # not a path actuator (e.g. a coordinate actuator): no potential to compute
            name = m.get("name")
            where = f"{m.tag} {name!r}"
            if m.tag not in _SUPPORTED_MUSCLES and m.find("max_isometric_force") is None:
                ignored.append(where)
                continue
            if m.tag not in _SUPPORTED_MUSCLES:
                raise self.fail(f"{where}: muscle type {m.tag} is not supported")
            points = []
            for p in path_el.findall("PathPointSet/objects/*"):
                points.append(self.path_point(p, f"{where} {p.tag} {p.get('name')!r}", bodies, coordinates))
            if len(points) < 2:
                raise self.fail(f"{where}: a path needs at least two points")
            wraps = self.path_wraps(path_el, where, bodies, len(points))
            out.append(Muscle(
                name,
                self.number(m, "max_isometric_force", where),
                self.number(m, "optimal_fiber_length", where),
                self.number(m, "tendon_slack_length", where),
                self.number(m, "pennation_angle_at_optimal", where, "0"),
                tuple(points),
                m.tag,
                self.number(m, "KshapeActive", where, "0.45"),
                wraps,
                self.active_force_length(m, where) if m.tag.startswith("Millard2012") else None,
                self.scalar_parameters(m),
            ))
        return tuple(out), tuple(ignored)

    def path_wraps(self, path_el, where, bodies, n_points: int) -> tuple[PathWrap, ...]:
        known = {w.name for b in bodies.values() for w in b.wrap_objects}
        out = []
        for w in path_el.findall("PathWrapSet/objects/*"):
            ww = f"{where} <{w.tag} name={w.get('name')!r}>"
            if w.tag != "PathWrap":
                raise self.fail(f"{ww}: path wrap type {w.tag} is not supported")
            obj = self.text(w, "wrap_object", ww)
            if obj not in known:
                raise self.fail(f"{ww}: unknown wrap object {obj!r}")
            method = self.text(w, "method", ww, "hybrid").lower()
            if method not in _WRAP_METHODS:
                raise self.fail(f"{ww}: <method> {method!r} is not one of hybrid, midpoint, axial")
            rng = self.floats(w, "range", ww, 2, "-1 -1")
            if np.any(rng != np.round(rng)):
                raise self.fail(f"{ww}: <range> must be two integers, got {rng.tolist()}")
            lo, hi = (int(r) - 1 if r >= 1 else d for r, d in zip(rng, (0, n_points - 1)))
            if not 0 <= lo <= hi < n_points:  # 1-based; below 1 means the path's first / last point
                raise self.fail(f"{ww}: <range> {int(rng[0])} {int(rng[1])} is outside the path's {n_points} points")
            out.append(PathWrap(obj, method, (int(rng[0]), int(rng[1]))))
        return tuple(out)

    def active_force_length(self, m, where) -> ActiveForceLength:
        curve = m.find("ActiveForceLengthCurve")
        if curve is None:
            return ActiveForceLength()
        d = ActiveForceLength()
        cw = f"{where} <ActiveForceLengthCurve>"
        return ActiveForceLength(*(self.number(curve, k, cw, repr(getattr(d, k))) for k in ActiveForceLength.__dataclass_fields__))

    @staticmethod
    def scalar_parameters(m) -> tuple[tuple[str, float], ...]:
        out = []

        def visit(el, prefix):
            for c in el:
                if c.tag in ("GeometryPath", "Appearance"):
                    continue
                if len(c):
                    visit(c, f"{prefix}{c.tag}.")
                    continue
                try:
                    out.append((prefix + c.tag, float((c.text or "").strip())))
                except ValueError:
                    if (c.text or "").strip().lower() in ("true", "false"):
                        out.append((prefix + c.tag, float(c.text.strip().lower() == "true")))
        visit(m, "")
        return tuple(out)

    def path_point(self, p, where, bodies, coordinates) -> PathPoint:
        if p.tag not in _SUPPORTED_POINTS:
            raise self.fail(f"{where}: path point type {p.tag} is not supported")
        body = self.text(p, "socket_parent_frame", where).rsplit("/", 1)[-1]
        if body not in bodies:
            raise self.fail(f"{where}: unknown body {body!r}")

        def coordinate(tag):
            ref = self.text(p, tag, where).rsplit("/", 1)[-1]
            if ref not in coordinates:
                raise self.fail(f"{where}: <{tag}> names unknown coordinate {ref!r}")
            return ref

        if p.tag == "PathPoint":
            return PathPoint(p.get("name"), body, self.floats(p, "location", where, 3))
        if p.tag == "ConditionalPathPoint":
            rng = self.floats(p, "range", where, 2)
            return PathPoint(p.get("name"), body, self.floats(p, "location", where, 3),
                             condition=(coordinate("socket_coordinate"), float(rng[0]), float(rng[1])))
        moving = []
        for axis in "xyz":  # OpenSim requires all three sockets, even for a constant axis
            loc = p.find(f"{axis}_location")
            if loc is None:
                raise self.fail(f"{where}: missing <{axis}_location>")
            moving.append((coordinate(f"socket_{axis}_coordinate"), self.function(loc, f"{where} <{axis}_location>")))
        if len({c for c, _ in moving}) != 1:  # as OpenSim's MovingPathPoint demands
            raise self.fail(f"{where}: x, y and z must follow the same coordinate")
        location = np.array([f(np.array(coordinates[c].default)) for c, f in moving], dtype=float)
        return PathPoint(p.get("name"), body, location, moving=tuple(moving))
