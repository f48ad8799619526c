"""Convert the OpenSim models and bone meshes into the project's bundled assets.

    python scripts/build_assets.py [--models-dir assets/osim]

Writes assets/models/<model>.json for every bundled model (the parsed models: numbers only) and
assets/meshes/<mesh>.npz (vertices and triangles of every mesh the 2D model's bodies carry: the
links' bodies of each model, sagittal.sagittal_model). Credits: assets/CREDITS.md.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from explorer.dynamics.sagittal_model import sagittal_model
from explorer.osim.json_form import to_json
from explorer.osim.loading import BUNDLED, bundled_path
from explorer.osim.meshes import MESH_DIR, read_vtp, save_npz
from explorer.osim.reader import read_osim

ROOT = Path(__file__).resolve().parent.parent
# The credit line each converted model carries (assets/CREDITS.md has the full text).
CREDIT = {
    "gait2354": "Derived from Delp et al., OpenSim gait2354 model, CC BY 3.0",
    "gait2392": "Derived from Delp et al., OpenSim gait2392 model, CC BY 3.0",
    "LaiUhlrich2022": "Derived from OpenCap's LaiUhlrich2022 model (Rajagopal et al. 2016, Lai et al. 2017, "
                      "Uhlrich et al. 2022; stanfordnmbl/opencap-core), Apache-2.0 (assets/licenses/Apache-2.0.txt)",
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--models-dir", type=Path, default=ROOT / "assets" / "osim")
    args = ap.parse_args()
    MESH_DIR.mkdir(parents=True, exist_ok=True)
    for key, stem in BUNDLED.items():
        model = read_osim(args.models_dir / f"{stem}.osim")
        out = bundled_path(key)
        out.parent.mkdir(parents=True, exist_ok=True)
        data = to_json(model)
        data["credit"] = CREDIT[key]
        out.write_text(json.dumps(data, separators=(",", ":")))
        print(f"{out.relative_to(ROOT)}: {len(model.muscles)} muscles, {out.stat().st_size / 1e3:.0f} kB")
        for body in sagittal_model(model).bodies:
            for mesh in model.bodies[body].meshes:
                dst = MESH_DIR / f"{Path(mesh.file).stem}.npz"
                if not dst.exists():
                    save_npz(read_vtp(args.models_dir / "Geometry" / mesh.file), dst)
                    print(f"{dst.relative_to(ROOT)}: {dst.stat().st_size / 1e3:.0f} kB")


if __name__ == "__main__":
    main()
