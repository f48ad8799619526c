"""explorer/meshes.py: mesh names from a model resolve only inside its own folder or the bundled geometry."""

from __future__ import annotations

import os
import shutil
import threading

import numpy as np
import pytest

import explorer
from explorer.osim import meshes
from explorer.osim.loading import bundled_osim
from explorer.osim.meshes import GEOMETRY_DIR, MeshRefused, body_meshes, confined, read_capped, read_vtp

FEMUR = "<mesh_file>femur_r.vtp</mesh_file>"


@pytest.fixture(autouse=True)
def _fresh_cache():
    meshes._load_unscaled.cache_clear()
    yield
    meshes._load_unscaled.cache_clear()


def model_with_femur_mesh(folder, mesh_name):
    """gait2354 written into `folder`, its right femur's mesh renamed `mesh_name`."""
    folder.mkdir(parents=True, exist_ok=True)
    text = bundled_osim("gait2354").read_text()
    assert text.count(FEMUR) == 1
    p = folder / "m.osim"
    p.write_text(text.replace(FEMUR, f"<mesh_file>{mesh_name}</mesh_file>"))
    return explorer.read_osim(p)


def bundled_femur():
    return read_vtp(GEOMETRY_DIR / "femur_r.vtp")


class Opened:
    """Records every path os.open is asked for."""

    def __init__(self, monkeypatch):
        self.paths = []
        real = os.open

        def spy(path, *a, **k):
            self.paths.append(str(path))
            return real(path, *a, **k)

        monkeypatch.setattr(meshes.os, "open", spy)


TRIANGLE = ("<VTKFile type='PolyData'><PolyData><Piece><Points><DataArray format='ascii'>0 0 0 1 0 0 0 1 0"
            "</DataArray></Points><Polys><DataArray Name='connectivity' format='ascii'>0 1 2</DataArray>"
            "<DataArray Name='offsets' format='ascii'>3</DataArray></Polys></Piece></PolyData></VTKFile>")


def test_own_geometry_folder_first(tmp_path):
    """A mesh in the model's own Geometry folder wins over the bundled one of the same name."""
    (tmp_path / "Geometry").mkdir()
    (tmp_path / "Geometry" / "femur_r.vtp").write_text(TRIANGLE)
    m = model_with_femur_mesh(tmp_path, "femur_r.vtp")
    got = body_meshes(m, "femur_r")
    scale = np.asarray(m.bodies["femur_r"].meshes[0].scale)
    np.testing.assert_allclose(got[0].vertices, np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]) * scale)
    assert got[0].faces.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("name", ["/etc/passwd", "../outside.vtp", "Geometry/../../outside.vtp", "/dev/stdin",
                                  "..\\outside.vtp", "C:\\models\\outside.vtp"])
def test_names_leading_out_are_refused_and_never_opened(tmp_path, monkeypatch, name):
    shutil.copy(GEOMETRY_DIR / "femur_r.vtp", tmp_path / "outside.vtp")  # a real mesh just outside the folder
    m = model_with_femur_mesh(tmp_path / "model", name)
    opened = Opened(monkeypatch)
    with pytest.raises(MeshRefused, match="outside the model's folder"):
        body_meshes(m, "femur_r")
    notes = []
    assert body_meshes(m, "femur_r", notes) == []
    assert len(notes) == 1 and "femur_r" in notes[0] and "skipped" in notes[0]
    assert not any("outside" in p or p.startswith(("/etc", "/dev")) for p in opened.paths), opened.paths


def test_link_out_of_the_folder_is_refused(tmp_path, monkeypatch):
    shutil.copy(GEOMETRY_DIR / "femur_r.vtp", tmp_path / "outside.vtp")
    folder = tmp_path / "model"
    (folder / "Geometry").mkdir(parents=True)
    os.symlink(tmp_path / "outside.vtp", folder / "Geometry" / "leg.vtp")
    os.symlink("/etc/passwd", folder / "Geometry" / "pw.vtp")
    opened = Opened(monkeypatch)
    for name in ("leg.vtp", "pw.vtp"):
        m = model_with_femur_mesh(folder, name)
        with pytest.raises(MeshRefused, match="a link out of the model's folder"):
            body_meshes(m, "femur_r")
    assert not [p for p in opened.paths if not p.endswith(".osim")]  # the model itself is opened (explorer.files)


def test_link_inside_the_folder_is_followed(tmp_path):
    folder = tmp_path / "model"
    (folder / "Geometry").mkdir(parents=True)
    shutil.copy(GEOMETRY_DIR / "femur_r.vtp", folder / "real.vtp")
    os.symlink(folder / "real.vtp", folder / "Geometry" / "leg.vtp")
    m = model_with_femur_mesh(folder, "leg.vtp")
    assert body_meshes(m, "femur_r")[0].vertices.shape == bundled_femur().vertices.shape


def test_pipe_in_the_folder_is_refused_without_blocking(tmp_path):
    folder = tmp_path / "model"
    (folder / "Geometry").mkdir(parents=True)
    os.mkfifo(folder / "Geometry" / "pipe.vtp")
    m = model_with_femur_mesh(folder, "pipe.vtp")
    out = []
    th = threading.Thread(target=lambda: out.append(pytest.raises(MeshRefused, body_meshes, m, "femur_r")),
                          daemon=True)
    th.start()
    th.join(20)
    assert not th.is_alive(), "reading a pipe named as a mesh blocked"
    assert "not a regular file" in str(out[0].value)


def test_folder_named_as_mesh_is_refused(tmp_path):
    folder = tmp_path / "model"
    (folder / "Geometry" / "dir.vtp").mkdir(parents=True)
    m = model_with_femur_mesh(folder, "dir.vtp")
    with pytest.raises(MeshRefused, match="not a regular file"):
        body_meshes(m, "femur_r")


def test_size_cap(tmp_path, monkeypatch):
    folder = tmp_path / "model"
    (folder / "Geometry").mkdir(parents=True)
    shutil.copy(GEOMETRY_DIR / "femur_r.vtp", folder / "Geometry" / "big.vtp")
    monkeypatch.setattr(meshes, "MAX_MESH_BYTES", 1000)
    m = model_with_femur_mesh(folder, "big.vtp")
    with pytest.raises(MeshRefused, match="over the .* limit"):
        body_meshes(m, "femur_r")


def test_missing_mesh_falls_back_to_the_bundled_one_by_name(tmp_path):
    """An uploaded .osim without its Geometry folder still gets the bundled meshes of the same name."""
    m = model_with_femur_mesh(tmp_path, "femur_r.vtp")
    assert body_meshes(m, "femur_r")[0].faces.shape[1] == 3
    m = model_with_femur_mesh(tmp_path, "no_such_bone.vtp")
    with pytest.raises(explorer.ModelError, match="not found"):
        body_meshes(m, "femur_r")


def test_confined_and_read_capped_directly(tmp_path):
    (tmp_path / "a.vtp").write_text("x")
    assert confined(tmp_path, "a.vtp") == (tmp_path / "a.vtp").resolve()
    assert confined(tmp_path, "missing.vtp") is None
    for bad in ("", "/a.vtp", "../a.vtp", "x/../../a.vtp"):
        with pytest.raises(MeshRefused):
            confined(tmp_path, bad)
    assert read_capped(tmp_path / "a.vtp") == b"x"
    with pytest.raises(MeshRefused):
        read_capped(tmp_path / "a.vtp", cap=0)
