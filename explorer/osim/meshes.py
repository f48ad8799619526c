"""Bone meshes: reading VTK PolyData (.vtp, ASCII) and the bundled converted form (.npz).

A model names its mesh files; those names are not trusted. A name resolves only inside the model's own
folder (its Geometry subfolder first) or the bundled geometry, to a regular file no larger than
MAX_MESH_BYTES: an absolute name, `..`, a link out of the folder, a device or a pipe is refused with a
note and never opened for reading.
"""

from __future__ import annotations

import os
import stat
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path, PurePosixPath

import numpy as np
from defusedxml import ElementTree as SafeET

from explorer.errors import ModelError
from explorer.osim.loading import ASSETS
from explorer.osim.model import Model

MESH_DIR = ASSETS / "meshes"  # the bundled meshes, converted (.npz, by file stem)
GEOMETRY_DIR = ASSETS / "osim" / "Geometry"  # the bundled original meshes (.vtp)
MAX_MESH_BYTES = 16 * 2**20


class MeshRefused(ModelError):
    """A mesh name that points outside the allowed folders, or at something that is not a regular file."""


@dataclass(frozen=True)
class TriMesh:
    vertices: np.ndarray  # (V, 3) m, body frame, scale factors applied
    faces: np.ndarray  # (F, 3) int


def confined(root: Path, name: str, within: Path | None = None) -> Path | None:
    """The file `name` (relative, '/' or '\\' separated) in the folder `root`, links resolved; None if
    there is no such entry. MeshRefused if the name or a link leads out of `within` (default `root`)."""
    rel = PurePosixPath(name.replace("\\", "/"))
    if not rel.parts or rel.is_absolute() or ".." in rel.parts or ":" in rel.parts[0]:
        raise MeshRefused(f"mesh {name!r}: outside the model's folder")
    p = Path(root).joinpath(*rel.parts)
    if not os.path.lexists(p):
        return None
    real, base = p.resolve(), Path(within if within is not None else root).resolve()
    if base not in real.parents:
        raise MeshRefused(f"mesh {name!r}: a link out of the model's folder")
    return real


def read_capped(path: Path, cap: int | None = None) -> bytes:
    """The bytes of a regular file of at most `cap` bytes, checked on the opened file itself (no race between
    the check and the read; a pipe or device is never read, so it cannot block). `cap`: MAX_MESH_BYTES."""
    cap = MAX_MESH_BYTES if cap is None else cap
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOFOLLOW", 0))
    except FileNotFoundError:
        raise ModelError(f"{path}: no such mesh file") from None
    except OSError as e:
        raise MeshRefused(f"mesh {path.name!r}: cannot be opened ({e.strerror})") from None
    st = os.fstat(fd)
    if not stat.S_ISREG(st.st_mode):
        os.close(fd)
        raise MeshRefused(f"mesh {path.name!r}: not a regular file")
    with os.fdopen(fd, "rb") as f:
        if st.st_size > cap:
            raise MeshRefused(f"mesh {path.name!r}: {st.st_size / 1e6:.1f} MB, over the {cap / 1e6:.0f} MB limit")
        data = f.read(cap + 1)
    if len(data) > cap:
        raise MeshRefused(f"mesh {path.name!r}: over the {cap / 1e6:.0f} MB limit")
    return data


def read_vtp(path: Path) -> TriMesh:
    """Points and polygons of an ASCII .vtp (a regular file within MAX_MESH_BYTES); polygons are fanned
    into triangles. ModelError, one line naming the file, for anything else: a number that is not one, a
    vertex not finite or farther than MAX_COORDINATE, offsets that do not run through the connectivity."""
    path = Path(path)
    data = read_capped(path)
    try:
        root = SafeET.fromstring(data)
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
                return _numbers(da.text or "", dtype, f"{path.name}: <{parent}> DataArray {name or ''}".rstrip())
        raise ModelError(f"{path.name}: missing <{parent}> DataArray {name or ''}")

    points = array("Points", None, float)
    if points.size % 3:
        raise ModelError(f"{path.name}: <Points> holds {points.size} numbers, not x y z triples")
    vertices = checked_vertices(points.reshape(-1, 3), path.name)
    conn = array("Polys", "connectivity", np.int64)
    offsets = array("Polys", "offsets", np.int64)
    if len(offsets) and (offsets[0] < 0 or np.any(np.diff(offsets) < 0) or offsets[-1] != len(conn)):
        raise ModelError(f"{path.name}: <Polys> offsets do not run through the {len(conn)} connectivity entries")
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


MAX_COORDINATE = 1e6  # a vertex farther than this from its body's origin (m, or mm scaled by 0.001) is no bone's


def _numbers(text: str, dtype, where: str) -> np.ndarray:
    """The whitespace-separated numbers of a DataArray, or ModelError naming the first that is not one."""
    tokens = text.split()
    try:
        return np.array(tokens, dtype=dtype)
    except (ValueError, OverflowError):
        bad = next((t for t in tokens if not _is(t, dtype)), "")
        raise ModelError(f"{where}: {bad[:20]!r} is not {'a number' if dtype is float else 'an index'}") from None


def _is(token: str, dtype) -> bool:
    try:
        np.array([token], dtype=dtype)
        return True
    except (ValueError, OverflowError):
        return False


def checked_vertices(vertices: np.ndarray, where: str) -> np.ndarray:
    """`vertices`, or ModelError if one is not finite or lies farther than MAX_COORDINATE."""
    bad = ~np.isfinite(vertices) | (np.abs(np.nan_to_num(vertices, nan=0.0)) > MAX_COORDINATE)
    if bad.any():
        i = int(np.argwhere(bad)[0][0])
        raise ModelError(f"{where}: vertex {i} is {vertices[i].tolist()}: not finite, or farther than {MAX_COORDINATE:g}")
    return vertices


def save_npz(mesh: TriMesh, path: Path) -> None:
    np.savez_compressed(path, vertices=mesh.vertices, faces=mesh.faces.astype(np.int32))


@lru_cache(maxsize=64)
def _load_unscaled(file: str, folder: str | None) -> TriMesh:
    """The model's folder (its Geometry subfolder first; the full relative name, confined to the folder),
    then the bundled meshes (by the name's last part)."""
    refused = None
    search = () if folder is None else (Path(folder) / "Geometry", Path(folder))
    for d in search:
        try:
            p = confined(d, file, within=Path(folder))
        except MeshRefused as e:
            refused = e
            continue
        if p is not None:
            return read_vtp(p)
    base = PurePosixPath(file.replace("\\", "/")).name
    if base:
        bundled = MESH_DIR / f"{PurePosixPath(base).stem}.npz"
        if bundled.is_file():
            with np.load(bundled, allow_pickle=False) as z:
                return TriMesh(z["vertices"].astype(float), z["faces"].astype(np.int64))
        p = confined(GEOMETRY_DIR, base)
        if p is not None:
            return read_vtp(p)
    if refused is not None:
        raise refused
    raise ModelError(f"mesh {file!r} not found (looked in {folder or '-'} and the bundled meshes)")


def model_folder(model: Model) -> str | None:
    """The folder of an .osim read from disk: where its own meshes may be (and nowhere outside it)."""
    src = Path(model.source).parent
    return str(src) if model.source.endswith(".osim") and src.is_dir() else None


def body_meshes(model: Model, body: str, notes: list | None = None) -> list[TriMesh]:
    """The meshes attached to a body, scaled, in the body frame. A model's own Geometry folder is
    searched first, then the meshes the project bundles. A mesh that cannot be read (missing, refused,
    malformed) raises ModelError, or, given a `notes` list, is skipped with a one-line note there."""
    folder = model_folder(model)
    out = []
    for m in model.bodies[body].meshes:
        try:
            mesh = _load_unscaled(m.file, folder)
        except ModelError as e:
            if notes is None:
                raise
            notes.append(f"{body}: {str(e).splitlines()[0]} (skipped)")
            continue
        try:
            with np.errstate(over="ignore", invalid="ignore"):  # a scale of 1e308: refused just below
                scaled = mesh.vertices * np.asarray(m.scale)
            vertices = checked_vertices(scaled, f"mesh {m.file!r} scaled by {list(m.scale)}")
        except ModelError as e:
            if notes is None:
                raise
            notes.append(f"{body}: {e} (skipped)")
            continue
        out.append(TriMesh(vertices, mesh.faces))
    return out
