from pathlib import Path

import numpy as np
import pytest

import explorer

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "tests" / "reference"


@pytest.fixture(scope="session")
def gait2354():
    return explorer.load_model("gait2354")


@pytest.fixture(scope="session")
def gait2392():
    return explorer.load_model("gait2392")


def bundled_osim(name: str) -> Path:
    """The original .osim of a bundled model, shipped in assets/osim."""
    return explorer.osim.loading.bundled_osim(name)


def opensim_or_skip():
    try:
        import opensim
    except ImportError:
        pytest.skip("opensim is not installed: live comparison skipped (the committed reference still runs)")
    opensim.Logger.setLevelString("error")
    return opensim


def random_postures(n: int, seed: int = 0, wide: bool = False) -> np.ndarray:
    """(n, 5) theta0..3, pelvic tilt (deg) over Table 1's ranges, or beyond them with wide=True."""
    rng = np.random.default_rng(seed)
    lo = np.array([0, -40, 75, -150, -30], float)
    hi = np.array([0, 0, 100, -60, 10], float)
    if wide:
        lo, hi = lo - [15, 15, 15, 20, 15], hi + [15, 15, 15, 20, 15]
    return rng.uniform(lo, hi, size=(n, 5))
