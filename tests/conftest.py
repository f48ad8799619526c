from pathlib import Path

import numpy as np
import pytest

import explorer

ROOT = Path(__file__).resolve().parent.parent
SHARED_MODELS = ROOT.parent / "shared" / "models"
REFERENCE = ROOT / "tests" / "reference"
OSIM = {"gait2354": "gait2354_simbody.osim", "gait2392": "gait2392_thelen2003muscle.osim"}


@pytest.fixture(scope="session")
def gait2354():
    return explorer.load_model("gait2354")


@pytest.fixture(scope="session")
def gait2392():
    return explorer.load_model("gait2392")


def shared_osim(name: str) -> Path:
    path = SHARED_MODELS / OSIM[name]
    if not path.exists():
        pytest.skip(f"{path} not present (tests may read ../shared where it exists)")
    return path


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
