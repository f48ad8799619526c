"""scripts/: every script imports what it needs (a script that fails at import is found here, not by its next user).

Each is loaded as a module, not as __main__: its imports and definitions run, its main() does not."""

import importlib.util
import sys

import pytest

from tests.support import ROOT

SCRIPTS = sorted(p for p in (ROOT / "scripts").glob("*.py"))


@pytest.mark.parametrize("path", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_the_script_imports(path, monkeypatch):
    monkeypatch.setattr(sys, "path", list(sys.path))  # the scripts put their own folders first
    spec = importlib.util.spec_from_file_location(f"script_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert callable(getattr(module, "main", None)), "no main(): its work would run on import"
