"""explorer/__init__.py: the public API named in one place; moved names warn with the date they go."""

import importlib
import re
import warnings

import pytest

import explorer


def test_every_public_name_exists():
    assert sorted(set(explorer.__all__)) == sorted(explorer.__all__)
    for name in explorer.__all__:
        assert getattr(explorer, name) is not None, name


def test_the_unreleased_flat_names_are_gone():
    for name in ("trial", "opensim3d", "model", "posture", "grid", "bench"):  # (explorer.cli is a real package)
        with pytest.raises(AttributeError, match=f"no attribute '{name}'"):
            getattr(explorer, name)


def test_a_moved_module_warns_naming_its_new_place_and_a_date():
    with pytest.warns(DeprecationWarning, match=r"explorer.uploads moved to explorer.app.uploads; the old name goes on "
                                                r"\d{4}-\d\d-\d\d"):
        from explorer import uploads
    assert uploads is importlib.import_module("explorer.app.uploads")
    for _new, until in explorer._DEPRECATED.values():
        assert re.fullmatch(r"\d{4}-\d\d-\d\d", until)


def test_the_package_itself_imports_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        importlib.reload(explorer)
