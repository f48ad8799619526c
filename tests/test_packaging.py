"""What `pip install .` ships: every package of the source tree and the bundled data it needs."""

import os
import shutil
import subprocess
import sys
import threading
import tomllib
import urllib.request
from pathlib import Path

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


def _clone_of_the_work_tree(dest):
    """A git clone of the checkout with the work tree's uncommitted changes copied over it."""
    subprocess.run(["git", "clone", "-q", str(ROOT), str(dest)], check=True)
    for rel in subprocess.run(["git", "ls-files", "-m", "-o", "--exclude-standard"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout.split():
        if (ROOT / rel).is_file():
            (dest / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / rel, dest / rel)
    return dest


def _venv_reusing_this_environment(venv):
    """A fresh venv whose own site-packages comes first and which sees this interpreter's installed
    packages (numpy, numba, viser...) after it, through a .pth line: it needs nothing in the base
    interpreter, and installing into it downloads nothing but the build backend. (A path in a .pth
    file is only appended to sys.path: the .pth files there, e.g. an editable explorer's, do not run.)"""
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py = venv / "bin" / "python"
    own = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         check=True, capture_output=True, text=True).stdout.strip()
    here = [p for p in sys.path if p.endswith("-packages") and Path(p).is_dir()]
    Path(own, "_reuse_running_environment.pth").write_text("\n".join(here) + "\n")
    return py, Path(own)


def _pip(py, *args):
    subprocess.run([str(py), "-m", "pip", "install", "-q", "--no-deps", "--disable-pip-version-check", *args],
                   check=True, capture_output=True)


@pytest.fixture(scope="module")
def wheel_venv(tmp_path_factory):
    """`pip install .` from a clone into a fresh venv; the clone is then removed."""
    tmp = tmp_path_factory.mktemp("wheel")
    clone = _clone_of_the_work_tree(tmp / "clone")
    py, site = _venv_reusing_this_environment(tmp / "venv")
    _pip(py, str(clone))
    shutil.rmtree(clone)  # nothing of the checkout is left to read
    return tmp, py, site


_COMPUTE = ("import explorer; r = explorer.evaluate(explorer.load_model(), [[0, 90, -90, 0]]); "
            "print(r.support.shape[1], explorer.jit.CACHE_DIR)")


@pytest.mark.slow
def test_a_read_only_install_computes_and_writes_nothing_into_itself(wheel_venv):
    """The installed package made read-only: it loads, compiles its loops (cached in the user's cache
    folder, here the wheel venv's own, fresh: this test runs before the serving one) and computes; no file
    appears inside the package."""
    tmp_path, py, site = wheel_venv
    pkg = site / "explorer"
    before = {p for p in pkg.rglob("*")}
    subprocess.run(["chmod", "-R", "a-w", str(pkg)], check=True)
    try:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "user-cache")}
        for _ in range(2):  # compile, then load from the cache
            out = subprocess.run([str(py), "-c", _COMPUTE], cwd="/", env=env, capture_output=True, text=True, timeout=600)
            assert out.returncode == 0, out.stderr[-2000:]
            assert out.stdout.split()[1].startswith(str(tmp_path / "user-cache")), out.stdout
        assert list((tmp_path / "user-cache").rglob("*.nbi")), "nothing was cached in the user's cache folder"
        assert {p for p in pkg.rglob("*")} - before == set()
    finally:
        subprocess.run(["chmod", "-R", "u+w", str(pkg)], check=True)


@pytest.mark.slow
def test_a_wheel_installed_from_a_clone_serves_the_explorer_from_any_folder(wheel_venv):
    """`explorer serve --port P` run from / serves the page, with the package and its bundled data read
    from the venv (not the checkout)."""
    tmp_path, py, _ = wheel_venv
    venv = py.parent.parent
    exe = venv / "bin" / "explorer"
    where = subprocess.run([str(py), "-c", "import explorer, explorer.osim.loading as l; print(explorer.__file__); "
                            "print(l.ASSETS)"], cwd="/", check=True, capture_output=True, text=True).stdout.split()
    assert all(w.startswith(str(venv)) for w in where), where
    port = free_port()
    # the wheel's own user cache folder: run after the read-only test on one worker, its compiled loops load here
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "user-cache")}
    p = subprocess.Popen([str(exe), "serve", "--port", str(port), "--exports", str(tmp_path / "exports")], cwd="/",
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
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


@pytest.mark.slow
def test_pip_install_then_editable_install_leaves_nothing_of_the_first_behind(tmp_path):
    """Trying the wheel (`pip install .`, then running it), then developing (`pip install -e .`): pip's
    uninstall removes the whole installed package, so from any folder `import explorer` is the checkout's."""
    clone = _clone_of_the_work_tree(tmp_path / "clone")
    py, site = _venv_reusing_this_environment(tmp_path / "venv")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "user-cache")}
    _pip(py, str(clone))
    run = subprocess.run([str(py), "-c", _COMPUTE], cwd="/", env=env, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    _pip(py, "-e", str(clone))
    assert not (site / "explorer").exists(), sorted(str(p) for p in (site / "explorer").rglob("*"))[:10]
    where = subprocess.run([str(py), "-c", "import explorer; print(explorer.__file__, explorer.load_model().name)"],
                           cwd="/", env=env, capture_output=True, text=True, timeout=300)
    assert where.returncode == 0, where.stderr[-2000:]
    assert where.stdout.startswith(str(clone / "explorer" / "__init__.py")), where.stdout
