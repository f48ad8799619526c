"""The foot's contact with the floor: where joint 0 (the pivot) sits and which joints are free.

The paper pivots the 4-link chain about B, the foot of the perpendicular from the ankle to the sole
line heel-toe; the heel C or the toe T are the alternatives. With the foot welded to the floor there
is no joint 0: a 3-DOF chain theta1..theta3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.errors import InputError

PIVOTS = ("B", "C", "T")
PIVOT_NAMES = {"B": "below the ankle", "C": "heel", "T": "toe"}


@dataclass(frozen=True)
class Contact:
    pivot: str = "B"  # joint 0 on the floor: B (below the ankle), C (heel) or T (toe)
    welded_foot: bool = False  # no joint 0: the foot is fixed to the floor

    def __post_init__(self):
        if self.pivot not in PIVOTS:
            raise InputError(f"pivot {self.pivot!r}: use one of {', '.join(PIVOTS)}")

    @property
    def free_joints(self) -> np.ndarray:
        """Indices of the free joints among 0 (pivot), 1 (ankle), 2 (knee), 3 (hip)."""
        return np.arange(1, 4) if self.welded_foot else np.arange(4)

    @property
    def dof(self) -> int:
        return len(self.free_joints)

    def __str__(self) -> str:
        return f"pivot {self.pivot} ({PIVOT_NAMES[self.pivot]})" + (", welded foot" if self.welded_foot else "")
