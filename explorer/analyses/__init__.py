"""Recipes on the potentials that the CLI and the GUI share: quantities, groups, capacity, what-if,
joint accelerations, the step-by-step explanation, the 3D check against OpenSim."""
