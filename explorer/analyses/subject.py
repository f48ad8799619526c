"""A subject's model beside the generic model of its family: which bundled model it was scaled from,
and each muscle's potentials for both at the same postures, the difference and its share.

OpenSim's Scale tool (and OpenCap, which runs it) changes masses, inertias, frame offsets, path points,
wrap objects and muscle lengths, and keeps every name: bodies, joints (with their parent and child),
coordinates and muscles, and each muscle's maximum isometric force. So a model's family is found by
those names and that tree, not by its file name; the forces only add a note when they differ (a
strength change does not change a potential, which is per newton). docs/scaling.md shows what each
part of scaling does to the potentials.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from explorer.dynamics.evaluation import Options, Result, evaluate
from explorer.errors import InputError
from explorer.osim.loading import ASSETS, load_model
from explorer.osim.model import Model

# The generic models a subject's model can be scaled from, in the order they are tried: family name ->
# what load_model takes (the bundled names, and generic .osim files shipped in assets/osim).
GENERIC_MODELS = {
    "gait2354": "gait2354", "gait2392": "gait2392", "LaiUhlrich2022": "LaiUhlrich2022",
    "LaiArnoldModified2017": str(ASSETS / "osim" / "LaiArnoldModified2017_poly_withArms_weldHand.osim"),
    "Rajagopal2016": str(ASSETS / "osim" / "Rajagopal2016.osim"),
}
# Share of the generic potential (in %) left undefined where |generic| is below this (m s^-2 N^-1).
SHARE_FLOOR = 1e-9


@dataclass(frozen=True)
class Fingerprint:
    """What scaling keeps: names, the joint tree, each muscle's maximum isometric force."""

    bodies: frozenset
    joints: frozenset  # (name, parent, child, coordinates)
    coordinates: frozenset
    forces: tuple  # ((muscle, F_max), ...) sorted by name
    ranges: tuple  # ((coordinate, (lo, hi)), ...) sorted by name: scaling keeps them too

    @property
    def muscles(self) -> frozenset:
        return frozenset(m for m, _ in self.forces)


def fingerprint(model: Model) -> Fingerprint:
    return Fingerprint(frozenset(model.bodies), frozenset((j.name, j.parent, j.child, j.coordinates) for j in model.joints),
                       frozenset(model.coordinates), tuple(sorted((m.name, m.max_isometric_force) for m in model.muscles)),
                       tuple(sorted((c.name, tuple(c.range)) for c in model.coordinates.values())))


@cache
def _generic(name: str) -> tuple[Model, Fingerprint]:
    model = load_model(GENERIC_MODELS[name])
    return model, fingerprint(model)


@dataclass(frozen=True)
class GenericMatch:
    model: Model | None  # the generic model of the family; None when the family is unknown
    family: str | None  # its family's name (a GENERIC_MODELS key)
    reason: str  # one line: why this family, or why none
    same: bool = False  # the model is the generic itself (every difference is zero)

    @property
    def spec(self) -> str | None:
        """What load_model takes to load the generic model (a worker process loads it again)."""
        return GENERIC_MODELS.get(self.family)


def _differences(fp: Fingerprint, other: Fingerprint) -> list[str]:
    out = []
    for what, a, b in (("bodies", fp.bodies, other.bodies), ("coordinates", fp.coordinates, other.coordinates),
                       ("muscles", fp.muscles, other.muscles)):
        extra, missing = sorted(a - b), sorted(b - a)
        if extra or missing:
            part = f"{what}: " + ", ".join(filter(None, (
                f"{len(extra)} not in it ({', '.join(extra[:3])}{', ...' if len(extra) > 3 else ''})" if extra else "",
                f"{len(missing)} missing ({', '.join(missing[:3])}{', ...' if len(missing) > 3 else ''})" if missing else "")))
            out.append(part)
    if not out and fp.joints != other.joints:
        changed = sorted(j[0] for j in fp.joints - other.joints)
        out.append(f"joints placed differently in the tree: {', '.join(changed[:3])}")
    return out


def _same_numbers(a: Model, b: Model) -> bool:
    """Every mass, inertia, mass centre and joint offset equal: the model is the generic itself."""
    for name, body in a.bodies.items():
        other = b.bodies[name]
        if not (body.mass == other.mass and np.array_equal(body.inertia, other.inertia)
                and np.array_equal(body.mass_center, other.mass_center)):
            return False
    joints = {j.name: j for j in b.joints}
    return all(np.array_equal(j.parent_offset, joints[j.name].parent_offset)
               and np.array_equal(j.child_offset, joints[j.name].child_offset) for j in a.joints)


def _found(model: Model, fp: Fingerprint, name: str, generic: Model, gfp: Fingerprint) -> GenericMatch:
    if fp.ranges == gfp.ranges and _same_numbers(model, generic):
        return GenericMatch(generic, name, f"{model.name} is the generic {name} itself", same=True)
    forces = dict(gfp.forces)
    changed = [m for m, f in fp.forces if f != forces[m]]
    ranges = dict(gfp.ranges)
    moved = [c for c, r in fp.ranges if r != ranges[c]]
    note = "".join((f"; {len(changed)} muscles' maximum isometric force differs from the generic's (potentials are per "
                    "newton: no effect)" if changed else "",
                    f"; {len(moved)} coordinate ranges differ ({', '.join(moved[:3])}{', ...' if len(moved) > 3 else ''})"
                    if moved else ""))
    return GenericMatch(generic, name, f"{model.name} has {name}'s bodies, joints, coordinates and "
                        f"{len(fp.muscles)} muscles: scaled from {name}{note}")


def generic_model_of(model: Model) -> GenericMatch:
    """The generic model `model` belongs to (was scaled from, GENERIC_MODELS): the one with the same bodies,
    joint tree, coordinates and muscles, and among those the one with its coordinate ranges. None, with the
    nearest family and what differs, if no generic model has them."""
    fp = fingerprint(model)
    best, named = None, None
    for name in GENERIC_MODELS:
        generic, gfp = _generic(name)
        diffs = _differences(fp, gfp)
        if not diffs:
            if fp.ranges == gfp.ranges:
                return _found(model, fp, name, generic, gfp)
            named = named or (name, generic, gfp)  # the names agree, the ranges not: a later family may have both
            continue
        score = len(fp.bodies & gfp.bodies) + len(fp.coordinates & gfp.coordinates) + len(fp.muscles & gfp.muscles)
        if best is None or score > best[0]:
            best = (score, name, diffs)
    if named is not None:
        return _found(model, fp, *named)
    _, name, diffs = best
    return GenericMatch(None, None, f"{model.name}: no generic model of the explorer has its bodies, coordinates and muscles "
                        f"(nearest {name}; {'; '.join(diffs)})")


@dataclass(frozen=True)
class GenericComparison:
    """The subject's potentials beside the generic model's at the same N postures, per muscle
    (m s^-2 N^-1); difference = subject - generic; share = difference / |generic| in % (NaN where
    the generic's is ~0)."""

    subject: str  # model names
    generic: str
    postures: np.ndarray  # (N, 5) deg
    muscles: list[str]  # (M,) the muscles both have, in the subject's order
    subject_support: np.ndarray  # (N, M)
    generic_support: np.ndarray
    subject_progression: np.ndarray
    generic_progression: np.ndarray
    subject_mass: float  # kg, the whole model
    generic_mass: float

    @staticmethod
    def _change(s, g):
        d = s - g
        with np.errstate(divide="ignore", invalid="ignore"):
            return d, np.where(np.abs(g) > SHARE_FLOOR, 100.0 * d / np.abs(g), np.nan)

    @property
    def support_difference(self) -> np.ndarray:
        return self._change(self.subject_support, self.generic_support)[0]

    @property
    def support_share(self) -> np.ndarray:
        """(N, M) % of |generic|."""
        return self._change(self.subject_support, self.generic_support)[1]

    @property
    def progression_difference(self) -> np.ndarray:
        return self._change(self.subject_progression, self.generic_progression)[0]

    @property
    def progression_share(self) -> np.ndarray:
        return self._change(self.subject_progression, self.generic_progression)[1]

    def table(self):
        """Long table (pandas): one row per posture and muscle, the posture's angles, both models' support
        and progression, the differences and shares."""
        import pandas as pd

        from explorer.dynamics.posture import POSTURE_COLUMNS

        n, m = self.subject_support.shape
        cols = {"posture": np.repeat(np.arange(n), m)}
        for i, c in enumerate(POSTURE_COLUMNS):
            cols[c] = np.repeat(self.postures[:, i], m)
        cols["muscle"] = np.tile(np.array(self.muscles, dtype=object), n)
        for q in ("support", "progression"):
            cols[f"{q}_subject"] = getattr(self, f"subject_{q}").ravel()
            cols[f"{q}_generic"] = getattr(self, f"generic_{q}").ravel()
            cols[f"{q}_difference"] = getattr(self, f"{q}_difference").ravel()
            cols[f"{q}_share_pct"] = getattr(self, f"{q}_share").ravel()
        return pd.DataFrame(cols)

    def row(self, i: int) -> dict[str, dict[str, float | None]]:
        """Posture i as {muscle: {support_generic, support_difference, support_share_pct, progression_...}}
        (a share that is undefined is None): the CLI's JSON."""
        out = {}
        for j, mu in enumerate(self.muscles):
            d = {}
            for q in ("support", "progression"):
                share = float(getattr(self, f"{q}_share")[i, j])
                d[f"{q}_generic"] = float(getattr(self, f"generic_{q}")[i, j])
                d[f"{q}_difference"] = float(getattr(self, f"{q}_difference")[i, j])
                d[f"{q}_share_pct"] = None if np.isnan(share) else share
            out[mu] = d
        return out


def total_mass(model: Model) -> float:
    return float(sum(b.mass for b in model.bodies.values()))


def compare_results(subject: Model, generic: Model, res_s: Result, res_g: Result) -> GenericComparison:
    """A GenericComparison from both models' Results at the same postures."""
    if res_s.postures.shape != res_g.postures.shape or not np.array_equal(res_s.postures, res_g.postures):
        raise InputError("compare to the generic model: the two results are not at the same postures")
    have = set(res_g.muscles)
    names = [m for m in res_s.muscles if m in have]
    if not names:
        raise InputError(f"{subject.name} and {generic.name}: no right-side muscle in common")
    i_s = [res_s.muscles.index(m) for m in names]
    i_g = [res_g.muscles.index(m) for m in names]
    return GenericComparison(subject.name, generic.name, res_s.postures, names,
                             res_s.support[:, i_s], res_g.support[:, i_g], res_s.progression[:, i_s],
                             res_g.progression[:, i_g], total_mass(subject), total_mass(generic))


def generic_result(model: Model, postures, options: Options | None = None) -> tuple[GenericMatch, Result | None]:
    """The family's generic model evaluated at `postures` (no paths), beside a subject's result at the same
    postures (a trial's Figure 4); None when there is no generic model or `model` is it."""
    match = generic_model_of(model)
    if match.model is None or match.same:
        return match, None
    return match, evaluate(match.model, postures, options=options, paths=False)


def compare_to_generic(subject: Model, generic: Model | None, postures, options: Options | None = None,
                       subject_result: Result | None = None) -> GenericComparison:
    """Each muscle's support and progression for `subject` and for `generic` (default: its family's,
    generic_model_of) at the same postures ((N, 4) or (N, 5) degrees, batched), with the same options.
    `subject_result`: the subject already evaluated at those postures (not recomputed)."""
    if generic is None:
        match = generic_model_of(subject)
        if match.model is None:
            raise InputError(match.reason)
        generic = match.model
    res_s = subject_result if subject_result is not None else evaluate(subject, postures, options=options)
    opts = options if options is not None else res_s.options
    res_g = evaluate(generic, res_s.postures, options=opts)
    return compare_results(subject, generic, res_s, res_g)
