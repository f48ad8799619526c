"""What `pip install .` ships: every package of the source tree and the bundled data it needs."""

import shutil
import subprocess
import sys
import threading
import tomllib
import urllib.request

import pytest

import explorer
from explorer.osim.loading import ASSETS, BUNDLED, bundled_osim
from explorer.trials.trial import DEFAULT_TRIAL, SYNTHETIC_TRIAL
from tests.support import ROOT, free_port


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


@pytest.mark.slow
def test_a_wheel_installed_from_a_clone_serves_the_explorer_from_any_folder(tmp_path):
    """`pip install .` from a clone into a fresh venv, then `explorer serve --port P` run from / serves the
    page, with the package and its bundled data read from the venv (not the checkout)."""
    clone = tmp_path / "clone"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(clone)], check=True)
    # the work tree as it is now (uncommitted changes too), over the committed clone
    for rel in subprocess.run(["git", "ls-files", "-m", "-o", "--exclude-standard"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout.split():
        if (ROOT / rel).is_file():
            (clone / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, clone / rel)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    py, exe = venv / "bin" / "python", venv / "bin" / "explorer"
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps",
                    "--disable-pip-version-check", str(clone)], check=True, capture_output=True)
    shutil.rmtree(clone)  # nothing of the checkout is left to read
    where = subprocess.run([str(py), "-c", "import explorer, explorer.osim.loading as l; print(explorer.__file__); "
                            "print(l.ASSETS)"], cwd="/", check=True, capture_output=True, text=True).stdout.split()
    assert all(w.startswith(str(venv)) for w in where), where
    port = free_port()
    p = subprocess.Popen([str(exe), "serve", "--port", str(port), "--exports", str(tmp_path / "exports")], cwd="/",
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    watchdog = threading.Timer(180, p.kill)  # a server that never says it serves ends the loop below
    watchdog.start()
    try:
        # the line is printed once the App is built (viser answers a little before): wait for it, then the page
        lines = []
        for line in p.stdout:
            lines.append(line)
            if "serving at" in line:
                break
        assert f"serving at http://127.0.0.1:{port}/" in "".join(lines), "".join(lines)[-2000:]
        page = urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30).read(2000).decode()
        assert "<html" in page.lower()
    finally:
        watchdog.cancel()
        p.terminate()
        p.communicate(timeout=30)
