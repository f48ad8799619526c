"""What scaling changes, one thing at a time: models between a generic model and a subject's model of
its family that take only the subject's masses, only its inertias, or only its lengths (everything
else: frame offsets, mass centres, path points, wrap objects, muscle lengths, joint functions).

Why the parts matter: a potential is J M^-1 R. Scale every length by s and every mass by k (inertias
by k s^2) and R and J grow by s while M grows by k s^2: the potential changes by exactly 1/k, whatever
s is. Scaling is not uniform in general (each segment its own factors, masses to a total), and each
part on its own changes M and R differently; docs/scaling.md has the numbers of the example session.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from explorer.errors import InputError
from explorer.osim.model import Model

PARTS = ("masses", "inertias", "lengths")


def _check(subject: Model, generic: Model) -> None:
    if set(subject.bodies) != set(generic.bodies):
        raise InputError(f"{subject.name} and {generic.name}: not the same bodies, not one family")


def with_parts(subject: Model, generic: Model, parts) -> Model:
    """A model with the subject's `parts` (a subset of PARTS) and the generic model's everything else."""
    _check(subject, generic)
    parts = set(parts)
    if parts - set(PARTS):
        raise InputError(f"scaling parts {sorted(parts - set(PARTS))}: use {', '.join(PARTS)}")
    base = subject if "lengths" in parts else generic
    masses = subject if "masses" in parts else generic
    inertias = subject if "inertias" in parts else generic
    bodies = {name: replace(body, mass=masses.bodies[name].mass, inertia=inertias.bodies[name].inertia)
              for name, body in base.bodies.items()}
    label = "+".join(p for p in PARTS if p in parts) or "none"
    return replace(base, name=f"{generic.name} with {subject.name}'s {label}", bodies=bodies)


def one_at_a_time(subject: Model, generic: Model) -> dict[str, Model]:
    """{"masses only", "inertias only", "lengths only", "all (the subject)"}: each part on its own."""
    out = {f"{p} only": with_parts(subject, generic, {p}) for p in PARTS}
    out["all (the subject)"] = subject
    return out


def body_factors(subject: Model, generic: Model, bodies) -> dict[str, tuple[float, float]]:
    """{body: (subject / generic mass, subject / generic largest principal inertia)}."""
    _check(subject, generic)
    return {b: (subject.bodies[b].mass / generic.bodies[b].mass,
                float(np.linalg.eigvalsh(subject.bodies[b].inertia).max() / np.linalg.eigvalsh(generic.bodies[b].inertia).max()))
            for b in bodies}
