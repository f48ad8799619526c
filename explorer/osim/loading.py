"""Where the bundled data is (the models, meshes, trials and lessons in assets/) and `load_model`:
a bundled model by name, an .osim file or a bundled-format .json file."""

from __future__ import annotations

import json
from pathlib import Path

from explorer.errors import ModelError
from explorer.osim.json_form import from_json
from explorer.osim.model import Model
from explorer.osim.reader import read_osim


def _assets_dir() -> Path:
    """The bundled data: explorer/assets in an installed wheel (pyproject maps the checkout's
    assets/ there), ../assets in a checkout or an editable install."""
    here = Path(__file__).resolve().parents[1]  # the explorer package
    for d in (here / "assets", here.parent / "assets"):
        if (d / "models").is_dir():
            return d
    return here.parent / "assets"


ASSETS = _assets_dir()
# Bundled model name -> its original OpenSim file in assets/osim (meshes in assets/osim/Geometry).
BUNDLED = {"gait2354": "gait2354_simbody", "gait2392": "gait2392_thelen2003muscle", "LaiUhlrich2022": "LaiUhlrich2022"}
DEFAULT_MODEL = "gait2354"

def bundled_path(name: str) -> Path:
    return ASSETS / "models" / f"{name}.json"


def bundled_osim(name: str) -> Path:
    """The original .osim file of a bundled model (shipped for the 3D check and the OpenSim tests)."""
    return ASSETS / "osim" / f"{BUNDLED[name]}.osim"


def load_model(model: str | Path | None = None) -> Model:
    """The bundled gait2354 (default), gait2392 or LaiUhlrich2022, an .osim path, or a bundled-format .json path."""
    if model is None:
        model = DEFAULT_MODEL
    key = str(model)
    if key in BUNDLED:
        path = bundled_path(key)
        if not path.exists():
            raise ModelError(f"bundled model {key!r} is missing ({path}); run scripts/build_assets.py")
        return from_json(json.loads(path.read_text()), str(path))
    path = Path(key)
    if path.suffix.lower() == ".json":
        return read_json_model(path)
    if path.suffix.lower() != ".osim":
        raise ModelError(f"unknown model {key!r}: use {', '.join(BUNDLED)} or a path to an .osim file")
    return read_osim(path)


def read_json_model(path: Path) -> Model:
    """A model in the bundled JSON form; ModelError, one line naming the file, for anything else."""
    from explorer.files import read_capped
    from explorer.osim.sizes import MAX_OSIM_BYTES

    raw = read_capped(path, ModelError, MAX_OSIM_BYTES, missing="no such model file")
    try:
        return from_json(json.loads(raw), str(path))
    except ModelError as e:  # a function's own refusal ("SimmSpline: ...") named by the file too
        if str(e).startswith(path.name):
            raise
        raise ModelError(f"{path.name}: {str(e).splitlines()[0]}") from None
    except (ValueError, KeyError, TypeError, AttributeError, IndexError, OverflowError, RecursionError) as e:
        # a missing or mistyped field deep in the file: json's own message, or the field's name
        why = str(e).splitlines()[0][:100] if str(e) else ""
        if isinstance(e, OverflowError):
            why = "a number too large for a float"
        raise ModelError(f"{path.name}: malformed model file ({type(e).__name__}: {why})") from None
