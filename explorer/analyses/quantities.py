"""What a muscle can be coloured, plotted, compared or searched by: one registry for the CLI and the GUI.

Potentials (per newton, the paper's), capacities (at full activation, beyond the paper: the core's
`capacity.maximum_contributions`, optionally at a strength what-if), moment arms and each muscle's
induced angular acceleration at the ankle, knee and hip (M^-1 R, joint_accelerations), each (N, M)
from a `Result` in core units, with the display unit and scale beside it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.analyses import capacity
from explorer.analyses.joint_accelerations import UNIT as ACCELERATION_UNIT  # rad s^-2 N^-1: a joint's angular acceleration
from explorer.analyses.joint_accelerations import induced_acceleration
from explorer.errors import InputError

MOMENT_AXES = ("hip", "knee", "ankle", "lumbar")  # the order of Result.moment_arms[..., k]
POTENTIAL_UNIT = "10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9"
CAPACITY_UNIT = "m s\u207b\u00b2"


@dataclass(frozen=True)
class Quantity:
    key: str  # e.g. "support", "support_capacity", "moment_arm_hip"
    label: str  # what it is, e.g. "Support potential"
    unit: str  # what the displayed numbers are in (after `scale`)
    scale: float  # core units (m s^-2 N^-1, m s^-2 or m) -> displayed units

    @property
    def name(self) -> str:
        """The CLI's spelling: "support", "support capacity", "moment arm hip"."""
        return self.key.replace("_", " ")

    @property
    def trial(self) -> bool:
        """What a muscle did along a recorded trial (TRIAL_QUANTITIES), not a posture's quantity."""
        return self.key in ("support_contribution", "progression_contribution", "muscle_force")

    @property
    def capacity(self) -> bool:
        """Needs the model and a strength what-if (the core's capacity), not the result alone."""
        return self.key.endswith("_capacity")

    def of(self, result, model=None, strength: dict[str, float] | None = None) -> np.ndarray:
        """(N, M) this quantity in core units at every posture of `result`."""
        if self.trial:
            raise InputError(f"{self.label} is a recorded trial's (explorer.muscle_contributions), not a posture's")
        if self.capacity:
            if model is None:
                raise InputError(f"{self.label} needs the model")
            c = capacity.maximum_contributions(model, result, strength)
            return c[:, 1] if self.key.startswith("support") else c[:, 0]
        if self.key == "support":
            return result.support
        if self.key == "progression":
            return result.progression
        if self.key.startswith("induced_acceleration_"):  # M^-1 R at the joint (joint_accelerations)
            return induced_acceleration(result, self.key.rsplit("_", 1)[-1])
        return result.moment_arms[..., MOMENT_AXES.index(self.key.split("_")[-1])]


QUANTITIES: dict[str, Quantity] = {
    q.label: q
    for q in (
        Quantity("support", "Support potential", POTENTIAL_UNIT, 1e3),
        Quantity("progression", "Progression potential", POTENTIAL_UNIT, 1e3),
        Quantity("support_capacity", "Support capacity", CAPACITY_UNIT, 1.0),
        Quantity("progression_capacity", "Progression capacity", CAPACITY_UNIT, 1.0),
        *(Quantity(f"moment_arm_{a}", f"Moment arm about {a}", "cm", 1e2) for a in MOMENT_AXES),
        *(Quantity(f"induced_acceleration_{j}", f"Induced acceleration at {j}", ACCELERATION_UNIT, 1.0)
          for j in ("ankle", "knee", "hip")),
    )
}
BY_NAME: dict[str, Quantity] = {q.name: q for q in QUANTITIES.values()}


def lookup(name: str) -> Quantity:
    """A quantity by its label ("Support capacity") or CLI name ("support capacity")."""
    q = QUANTITIES.get(name) or BY_NAME.get(name)
    if q is None:
        raise InputError(f"quantity {name!r}: use one of {', '.join(BY_NAME)}")
    return q


# Colourings of a recorded trial's frame: what each muscle did (explorer.muscle_contributions), not what the
# posture alone gives; read from a MuscleContributions at a frame (`trial_values`), never from a Result.
TRIAL_QUANTITIES: dict[str, Quantity] = {
    q.label: q
    for q in (
        Quantity("support_contribution", "Support contribution (trial)", CAPACITY_UNIT, 1.0),
        Quantity("progression_contribution", "Progression contribution (trial)", CAPACITY_UNIT, 1.0),
        Quantity("muscle_force", "Muscle force (trial)", "kN", 1e-3),
    )
}


BY_TRIAL_NAME: dict[str, Quantity] = {q.name.replace("_", " "): q for q in TRIAL_QUANTITIES.values()}  # "muscle force"


def any_quantity(label: str) -> Quantity:
    """A posture's quantity (QUANTITIES) or a trial's (TRIAL_QUANTITIES), by label."""
    q = QUANTITIES.get(label) or TRIAL_QUANTITIES.get(label)
    if q is None:
        raise InputError(f"quantity {label!r}: use one of {', '.join([*QUANTITIES, *TRIAL_QUANTITIES])}")
    return q


def grid_quantity(q: Quantity) -> Quantity:
    """The posture quantity a grid view (heatmap, Figure 3) shows for `q`: itself, or for a trial's, the potential
    its force multiplies (the support potential for a muscle's force)."""
    if not q.trial:
        return q
    return QUANTITIES["Progression potential" if q.key == "progression_contribution" else "Support potential"]


def trial_values(q: Quantity, contributions, welded_foot: bool = False) -> np.ndarray:
    """(T, M) a TRIAL_QUANTITIES quantity at every frame of a MuscleContributions (core units: m s^-2, N), of the
    welded-foot chain or the pivot chain; NaN where not computed."""
    chain = contributions.welded if welded_foot else contributions.pivot
    if q.key == "muscle_force":
        return chain.forces
    return chain.contributions.muscles[:, 1 if q.key == "support_contribution" else 0]
