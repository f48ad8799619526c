"""Muscle path geometry at the coordinate level: forward kinematics over the model's joints, path points,
lengths and moment arms (OpenSim's virtual work), wrapping (`wrap/`). Imports `osim` only."""
