import pytest

import explorer
from tests.support import REFERENCE, ROOT, bundled_osim, opensim_or_skip, random_postures  # noqa: F401


@pytest.fixture(scope="session")
def gait2354():
    return explorer.load_model("gait2354")


@pytest.fixture(scope="session")
def gait2392():
    return explorer.load_model("gait2392")


def pytest_collection_modifyitems(items):
    """Every browser test is `e2e` by where it lives."""
    for item in items:
        if "e2e" in item.path.parts:
            item.add_marker(pytest.mark.e2e)
