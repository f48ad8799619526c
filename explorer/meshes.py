"""Bone meshes: reading VTK PolyData (.vtp, ASCII) and the bundled converted form (.npz)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
from defusedxml import ElementTree as SafeET

from .errors import ModelError
from .model import ASSETS, Model

MESH_DIR = ASSETS / "meshes"


@dataclass(frozen=True)
class TriMesh:
    vertices: np.ndarray  # (V, 3) m, body frame, scale factors applied
    faces: np.ndarray  # (F, 3) int


def read_vtp(path: Path) -> TriMesh:
    """Points and polygons of an ASCII .vtp; polygons are fanned into triangles."""
    try:
        root = SafeET.parse(path).getroot()
    except FileNotFoundError:
        raise ModelError(f"{path}: no such mesh file") from None
    except Exception as e:
        raise ModelError(f"{path.name}: not a readable VTK PolyData file ({e})") from None
    piece = root.find("PolyData/Piece")
    if piece is None:
        raise ModelError(f"{path.name}: no <PolyData><Piece>")

    def array(parent: str, name: str | None, dtype):
        for da in piece.findall(f"{parent}/DataArray"):
            if name is None or da.get("Name") == name:
                if da.get("format", "ascii") != "ascii":
                    raise ModelError(f"{path.name}: <{parent}> DataArray format {da.get('format')!r} (only ascii is read)")
                return np.array((da.text or "").split(), dtype=dtype)
        raise ModelError(f"{path.name}: missing <{parent}> DataArray {name or ''}")

    vertices = array("Points", None, float).reshape(-1, 3)
    conn = array("Polys", "connectivity", np.int64)
    offsets = array("Polys", "offsets", np.int64)
    tris = []
    start = 0
    for end in offsets:
        poly = conn[start:end]
        tris.extend((poly[0], poly[i], poly[i + 1]) for i in range(1, len(poly) - 1))
        start = end
    faces = np.array(tris, dtype=np.int64).reshape(-1, 3)
    if faces.size and (faces.max() >= len(vertices) or faces.min() < 0):
        raise ModelError(f"{path.name}: polygon index out of range")
    return TriMesh(vertices, faces)


def save_npz(mesh: TriMesh, path: Path) -> None:
    np.savez_compressed(path, vertices=mesh.vertices, faces=mesh.faces.astype(np.int32))


@lru_cache(maxsize=64)
def _load_unscaled(file: str, search: tuple[str, ...]) -> TriMesh:
    stem = Path(file).stem
    for d in search:
        p = Path(d) / file
        if p.exists():
            return read_vtp(p)
    bundled = MESH_DIR / f"{stem}.npz"
    if bundled.exists():
        with np.load(bundled) as z:
            return TriMesh(z["vertices"].astype(float), z["faces"].astype(np.int64))
    raise ModelError(f"mesh {file!r} not found (looked in {', '.join(search) or '-'} and {MESH_DIR})")


def body_meshes(model: Model, body: str) -> list[TriMesh]:
    """The meshes attached to a body, scaled, in the body frame. A model's own Geometry folder is
    searched first, then the meshes the project bundles."""
    src = Path(model.source).parent
    search = tuple(str(d) for d in (src / "Geometry", src) if model.source.endswith(".osim"))
    out = []
    for m in model.bodies[body].meshes:
        mesh = _load_unscaled(m.file, search)
        out.append(TriMesh(mesh.vertices * np.asarray(m.scale), mesh.faces))
    return out
