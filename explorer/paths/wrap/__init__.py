"""OpenSim's cylinder wrapping: one and two cylinders, spirals, the wrap rounds (numba)."""
