"""Model reading: an OpenSim model (.osim) as plain dataclasses, its functions, the bundled JSON form,
validation on read, bone meshes and the bundled models. Imports nothing of the explorer but `errors`."""
