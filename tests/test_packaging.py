"""What `pip install .` ships: every package of the source tree and the bundled data it needs."""

import tomllib

import explorer
from explorer.osim.loading import ASSETS, BUNDLED, bundled_osim
from explorer.trials.trial import DEFAULT_TRIAL, SYNTHETIC_TRIAL

from tests.support import ROOT


def test_every_package_directory_is_listed_in_pyproject():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "explorer").rglob("__init__.py")}
    missing = found - listed
    assert not missing, f"pyproject.toml [tool.setuptools] packages lacks {sorted(missing)}: a wheel would not ship them"
    assert "explorer.assets" in listed


def test_bundled_models_meshes_and_trials_are_inside_the_assets():
    for name in BUNDLED:
        assert bundled_osim(name).is_file()
        assert explorer.load_model(name).bodies  # the converted JSON loads
    geometry = ASSETS / "osim" / "Geometry"
    for name in BUNDLED:
        for body in explorer.load_model(name).bodies.values():
            for mesh in body.meshes:
                assert (geometry / mesh.file).is_file() or (ASSETS / "meshes" / f"{mesh.file.rsplit('.', 1)[0]}.npz").is_file(), mesh.file
    assert DEFAULT_TRIAL.is_file() and SYNTHETIC_TRIAL.is_file()
    assert (ASSETS / "CREDITS.md").is_file() and (ASSETS / "licenses" / "Apache-2.0.txt").is_file()
