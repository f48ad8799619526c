"""explorer.cli.bench: which targets a model is held to."""

import explorer
from explorer.cli import bench
from explorer.osim.loading import ASSETS


def test_a_scaled_or_other_wrapping_model_has_the_wrapping_targets(gait2354):
    scaled = explorer.read_osim(ASSETS / "osim" / "LaiUhlrich2022_scaled.osim")
    assert scaled.name == "LaiUhlrich2022_scaled"
    assert bench.targets(scaled) == ((2.0, 300.0), False)
    assert bench.targets(explorer.read_osim(ASSETS / "osim" / "Rajagopal2016.osim")) == ((2.0, 300.0), False)
    assert bench.targets(gait2354) == ((0.5, 60.0), True)
    assert bench.targets(explorer.read_osim(ASSETS / "osim" / "subject01_simbody.osim")) == ((0.5, 60.0), True)
