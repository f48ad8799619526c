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
    def capacity(self) -> bool:
        """Needs the model and a strength what-if (the core's capacity), not the result alone."""
        return self.key.endswith("_capacity")

    def of(self, result, model=None, strength: dict[str, float] | None = None) -> np.ndarray:
        """(N, M) this quantity in core units at every posture of `result`."""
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
