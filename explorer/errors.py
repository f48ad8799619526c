"""The two kinds of bad input, each reported as one line naming what is wrong."""


class ModelError(ValueError):
    """A model file or element the reader cannot represent exactly (names the file and element)."""


class InputError(ValueError):
    """A posture, option or data file the explorer cannot use (names the value and where it came from)."""
