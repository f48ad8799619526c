"""The paper's 4-link sagittal model: postures (Eqs. 17-20), the link decomposition, the contact, mass
matrix, Jacobians, potentials J M^-1 R, `evaluate` over postures, the Table 1 grid and streaming.
Imports `osim` and `paths`."""
