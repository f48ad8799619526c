"""Reading an OpenSim model file (.osim, format 40000; 3.x and 2.3 files through `format3`) into the dataclasses
of `model`.

Anything that would change a number (a wrap surface other than a cylinder, another constraint,
joint or function type, a path-point type we do not model) is refused with an error naming the
element and the file, so that no result is silently different from OpenSim's.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from defusedxml import ElementTree as SafeET  # refuses entity expansion and external entities

from explorer.errors import ModelError
from explorer.files import read_capped
from explorer.osim import format3, sizes
from explorer.osim import functions as fn
from explorer.osim import joints as osim_joints
from explorer.osim.model import Body, Coordinate, CoordinateCoupler, Joint, Mesh, Model, TransformAxis, WrapCylinder
from explorer.osim.reader_muscles import MuscleReading
from explorer.osim.validation import validate

_FUNCTION_TAGS = {"Constant", "LinearFunction", "SimmSpline", "NaturalCubicSpline", "GCVSpline",
                  "PiecewiseLinearFunction", "MultiplierFunction", "PolynomialFunction"}
_SCOPED_TAG = re.compile(rb"(</?[A-Za-z_][\w.-]*)::")
_QUADRANTS = {"all", "x", "+x", "-x", "y", "+y", "-y", "z", "+z", "-z"}


class _Reader(MuscleReading):
    """One .osim file's elements read into the model's dataclasses (its muscles: MuscleReading)."""

    def __init__(self, path: Path):
        self.path = path

    def fail(self, what: str) -> ModelError:
        return ModelError(f"{self.path.name}: {what}")

    def text(self, el, tag: str, where: str, default: str | None = None) -> str:
        child = el.find(tag)
        if child is None or child.text is None:
            if default is not None:
                return default
            raise self.fail(f"{where}: missing <{tag}>")
        return child.text.strip()

    def floats(self, el, tag: str, where: str, n: int | None = None, default: str | None = None) -> np.ndarray:
        raw = self.text(el, tag, where, default)
        try:
            v = np.array([float(t) for t in raw.split()], dtype=float)
        except ValueError:
            raise self.fail(f"{where}: <{tag}> is not numeric: {raw[:40]!r}") from None
        if n is not None and v.size != n:
            raise self.fail(f"{where}: <{tag}> needs {n} numbers, got {v.size}")
        if not np.all(np.isfinite(v)):
            raise self.fail(f"{where}: <{tag}> has a non-finite value: {raw[:40]!r}")
        return v

    def number(self, el, tag: str, where: str, default: str | None = None) -> float:
        return float(self.floats(el, tag, where, 1, default)[0])

    def function(self, el, where: str):
        """The single function element inside `el` (a TransformAxis or a moving-point axis)."""
        found = _function_elements(el)
        if not found:
            raise self.fail(f"{where}: no function")
        f = found[0]
        where = f"{where} <{f.tag}>"
        if f.tag not in _FUNCTION_TAGS:
            raise self.fail(f"{where}: unsupported function type {f.tag}")
        try:
            if f.tag == "Constant":
                return fn.Constant(self.number(f, "value", where))
            if f.tag == "LinearFunction":
                c = self.floats(f, "coefficients", where, 2)
                return fn.LinearFunction(float(c[0]), float(c[1]))
            if f.tag == "PolynomialFunction":
                return fn.PolynomialFunction(tuple(float(c) for c in self.floats(f, "coefficients", where)))
            if f.tag == "MultiplierFunction":
                inner = f.find("function")
                inner = inner if inner is not None else f
                return fn.MultiplierFunction(self.number(f, "scale", where, "1"), self.function(inner, where))
            x = self.floats(f, "x", where)
            y = self.floats(f, "y", where)
            if f.tag == "GCVSpline":
                return self.gcv_spline(f, x, y, where)
            if f.tag == "PiecewiseLinearFunction":
                return fn.PiecewiseLinearFunction(x, y)
            return fn.simm_spline(x, y) if f.tag == "SimmSpline" else fn.natural_cubic_spline(x, y)
        except ModelError as e:
            if str(e).startswith(self.path.name):
                raise
            raise self.fail(f"{where}: {e}") from None

    def gcv_spline(self, f, x, y, where):
        """OpenSim fits a GCVSpline again on load (SimTK SplineFitter): with error_variance 0, its
        default, the interpolating natural spline of degree 2 half_order - 1 (functions.gcv_spline)."""
        half = self.number(f, "half_order", where, "0")
        if half != round(half):
            raise self.fail(f"{where}: <half_order> must be an integer, got {half:g}")
        variance = self.number(f, "error_variance", where, "0")
        if variance != 0.0:
            raise self.fail(f"{where}: <error_variance> {variance:g}: a smoothing fit is not modelled (0, interpolation, is)")
        return fn.gcv_spline(x, y, int(half))

    def read(self) -> Model:
        data = read_capped(self.path, ModelError, sizes.MAX_OSIM_BYTES, missing="no such model file")
        sizes.refuse_oversized_text(data, self.fail)
        try:
            # OpenSim writes some nested property names with C++ scope (HuntCrossleyForce::ContactParametersSet),
            # which its own parser takes and a namespace-aware XML parser does not: spelt A__B here, read as before.
            root = SafeET.fromstring(_SCOPED_TAG.sub(rb"\1__", data))
        except SafeET.ParseError as e:
            raise ModelError(f"{self.path.name}: not well-formed XML ({e})") from None
        except Exception as e:  # defusedxml's entity refusals and the like
            raise ModelError(f"{self.path.name}: refused ({type(e).__name__}: {e})") from None
        model_el = root.find("Model")
        if root.tag != "OpenSimDocument" or model_el is None:
            raise self.fail("not an OpenSim model (<OpenSimDocument><Model> expected)")
        version = root.get("Version", "")
        if not version.isdigit() or int(version) < format3.OLDEST:
            raise self.fail(f"OpenSimDocument Version={version!r}: only format {format3.OLDEST}+ (OpenSim 2.3 and later) "
                            f"is read; open it in OpenSim 4 and save it again")
        sizes.refuse_oversized(model_el, self.fail)
        format3.rename_old_types(model_el)
        if int(version) < 40000:
            format3.upgrade(model_el, self.fail)  # the 3.x layout rewritten into 4.x's, as OpenSim does on load

        bodies = self.bodies(model_el)
        joints, coordinates = self.joints(model_el, bodies)
        muscles, ignored = self.muscles(model_el, bodies, coordinates)
        constraints = self.constraints(model_el, coordinates)
        gravity = self.floats(model_el, "gravity", "Model", 3, "0 -9.80665 0")
        return Model(model_el.get("name", self.path.stem), str(self.path), bodies, joints, coordinates, muscles, gravity,
                     constraints, ignored_forces=ignored)

    def constraints(self, model_el, coordinates) -> tuple[CoordinateCoupler, ...]:
        out = []
        for c in model_el.findall("ConstraintSet/objects/*"):
            where = f"<{c.tag} name={c.get('name')!r}>"
            if c.tag != "CoordinateCouplerConstraint":
                raise self.fail(f"ConstraintSet: {where} is not supported")
            if self.text(c, "isEnforced", where, "true").lower() != "true":
                continue  # OpenSim ignores a constraint that is not enforced
            independent = self.text(c, "independent_coordinate_names", where).split()
            dependent = self.text(c, "dependent_coordinate_name", where)
            if len(independent) != 1:
                raise self.fail(f"{where}: a coupler of {len(independent)} independent coordinates is not supported")
            for name in (*independent, dependent):
                if name not in coordinates:
                    raise self.fail(f"{where}: unknown coordinate {name!r}")
            if dependent == independent[0] or any(k.dependent in (dependent, independent[0]) for k in out):
                raise self.fail(f"{where}: coordinate {dependent!r} is already constrained (chained couplers are not supported)")
            holder = c.find("coupled_coordinates_function")
            if holder is None:
                raise self.fail(f"{where}: missing <coupled_coordinates_function>")
            out.append(CoordinateCoupler(c.get("name"), dependent, independent[0], self.function(holder, where),
                                         self.number(c, "scale_factor", where, "1")))
        for k in out:
            if any(k.independent == other.dependent for other in out):
                raise self.fail(f"<CoordinateCouplerConstraint name={k.name!r}>: chained couplers are not supported")
        return tuple(out)

    def wrap_objects(self, b, body: str, where: str) -> tuple[WrapCylinder, ...]:
        out = []
        for w in b.findall("WrapObjectSet/objects/*"):
            ww = f"{where} <{w.tag} name={w.get('name')!r}>"
            if w.tag != "WrapCylinder":
                raise self.fail(f"{where}: wrap object <{w.tag} name={w.get('name')!r}> is not supported")
            quadrant = self.text(w, "quadrant", ww, "all").lower()
            quadrant = "all" if quadrant == "unassigned" else quadrant
            if quadrant not in _QUADRANTS:
                raise self.fail(f"{ww}: <quadrant> {quadrant!r} is not one of all, +x, -x, +y, -y, +z, -z")
            radius = self.number(w, "radius", ww, "1")
            if radius <= 0:
                raise self.fail(f"{ww}: <radius> must be positive, got {radius}")
            if self.number(w, "length", ww, "1") < 0:  # as OpenSim refuses it
                raise self.fail(f"{ww}: <length> must not be negative")
            out.append(WrapCylinder(w.get("name"), body, radius, self.number(w, "length", ww, "1"),
                                    "+" + quadrant if quadrant in ("x", "y", "z") else quadrant,
                                    self.floats(w, "translation", ww, 3, "0 0 0"),
                                    self.floats(w, "xyz_body_rotation", ww, 3, "0 0 0"),
                                    self.text(w, "active", ww, "true").lower() == "true"))
        return tuple(out)

    def bodies(self, model_el) -> dict[str, Body]:
        out = {}
        ground = model_el.find("Ground/WrapObjectSet/objects")
        if ground is not None and len(ground):
            raise self.fail(f"Ground: wrap object <{ground[0].tag} name={ground[0].get('name')!r}> is not supported")
        for b in model_el.findall("BodySet/objects/Body"):
            name = b.get("name")
            where = f"Body {name!r}"
            wrap_objects = self.wrap_objects(b, name, where)
            i = self.floats(b, "inertia", where, 6, "0 0 0 0 0 0")
            inertia = np.array([[i[0], i[3], i[4]], [i[3], i[1], i[5]], [i[4], i[5], i[2]]])
            meshes = []
            for g in b.findall("attached_geometry/Mesh"):
                meshes.append(Mesh(self.text(g, "mesh_file", where), tuple(self.floats(g, "scale_factors", where, 3, "1 1 1"))))
            out[name] = Body(name, self.number(b, "mass", where), self.floats(b, "mass_center", where, 3, "0 0 0"),
                             inertia, tuple(meshes), wrap_objects)
        if not out:
            raise self.fail("no <BodySet> bodies")
        names = [w.name for b in out.values() for w in b.wrap_objects]
        if len(set(names)) != len(names):
            dup = next(n for n in names if names.count(n) > 1)
            raise self.fail(f"wrap object name {dup!r} is used twice")
        return out

    def joints(self, model_el, bodies):
        joints, coordinates = [], {}
        for j in model_el.findall("JointSet/objects/*"):
            name = j.get("name")
            where = f"{j.tag} {name!r}"
            frames = {}
            for fr in j.findall("frames/PhysicalOffsetFrame"):
                frames[fr.get("name")] = (
                    self.text(fr, "socket_parent", where).rsplit("/", 1)[-1],
                    self.floats(fr, "translation", where, 3, "0 0 0"),
                    self.floats(fr, "orientation", where, 3, "0 0 0"),
                )

            def frame(sock, j=j, where=where, frames=frames):  # this joint's, bound now
                ref = self.text(j, sock, where)
                key = ref.rsplit("/", 1)[-1]
                if key in frames:
                    return frames[key]
                if key == "ground" or key in bodies:
                    return key, np.zeros(3), np.zeros(3)
                raise self.fail(f"{where}: <{sock}> names unknown frame {ref!r}")

            parent, pt, po = frame("socket_parent_frame")
            child, ct, co = frame("socket_child_frame")
            if child not in bodies:
                raise self.fail(f"{where}: child {child!r} is not a body")
            coords = []
            for c in j.findall("coordinates/Coordinate"):
                cname = c.get("name")
                cw = f"{where} Coordinate {cname!r}"
                rng = self.floats(c, "range", cw, 2, "-1e9 1e9")
                coords.append(cname)
                coordinates[cname] = Coordinate(cname, self.number(c, "default_value", cw, "0"), (float(rng[0]), float(rng[1])),
                                                self.text(c, "locked", cw, "false").lower() == "true")
            axes = (self.transform_axes(j, where, coords) if j.tag == "CustomJoint"
                    else osim_joints.fixed_axes(self, j, where, coords, coordinates))
            for ax in axes:  # a coordinate that only translates is a length, not an angle
                if ax.coordinate and ax.name.startswith("translation"):
                    c = coordinates[ax.coordinate]
                    if not any(a.coordinate == c.name and a.name.startswith("rotation") for a in axes):
                        coordinates[c.name] = Coordinate(c.name, c.default, c.range, c.locked, rotational=False)
            joints.append(Joint(name, parent, child, pt, po, ct, co, tuple(coords), axes,
                                held=j.tag if j.tag in osim_joints.HELD else None))
        return sizes.topological(joints, self.fail), coordinates

    def transform_axes(self, j, where, coords) -> tuple[TransformAxis, ...]:
        """A CustomJoint's six axes; a constant one (no coordinate: Scale writes every one wrapped
        in a MultiplierFunction) as its Constant value, left out where that is 0."""
        st = j.find("SpatialTransform")
        if st is None:
            raise self.fail(f"{where}: missing <SpatialTransform>")
        axes = []
        for ta in st.findall("TransformAxis"):
            aname = ta.get("name")
            aw = f"{where} TransformAxis {aname!r}"
            cs = self.text(ta, "coordinates", aw, "").split()
            if len(cs) > 1:
                raise self.fail(f"{aw}: a function of {len(cs)} coordinates is not supported")
            if cs and cs[0] not in coords:
                raise self.fail(f"{aw}: coordinate {cs[0]!r} is not one of this joint's")
            axis = self.floats(ta, "axis", aw, 3)
            largest = np.abs(axis).max()
            if largest == 0:
                raise self.fail(f"{aw}: zero axis")
            if largest > 1e100:  # a component of 1e308 would overflow the norm (a unit-sized axis is left bit for bit)
                axis = axis / largest
            norm = np.linalg.norm(axis)
            if _function_elements(ta):
                f = self.function(ta, aw)
            else:  # as OpenSim's SpatialTransform: the identity of its coordinate, or 0 without one
                f = fn.LinearFunction(1.0, 0.0) if cs else fn.Constant(0.0)
            if not cs and not f.is_constant:
                raise self.fail(f"{aw}: a function of no coordinate that is not constant ({type(f).__name__})")
            if not cs:
                f = fn.Constant(float(f(np.zeros(()))))
            if isinstance(f, fn.Constant) and f.value == 0.0:
                continue  # identity: skipping it changes no number and saves work on every update
            axes.append(TransformAxis(aname, cs[0] if cs else None, axis / norm, f))
        return tuple(axes)


def _function_elements(el) -> list:
    return [c for c in el if c.tag in _FUNCTION_TAGS or c.tag.endswith("Function") or c.tag.endswith("Spline")]


def read_osim(path: str | Path) -> Model:
    """Parse an OpenSim 4.x (or 3.x, 2.3-2.4) model file."""
    path = Path(path)
    try:
        return validate(_Reader(path).read())
    except RecursionError:  # elements nested thousands deep (a muscle's curve parameters are read recursively)
        raise ModelError(f"{path.name}: elements nested too deeply to be a model") from None
