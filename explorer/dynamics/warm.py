"""Importing this module loads every compiled loop the bundled models use (from numba's disk cache, or
compiling them the first time on a machine): the forkserver of the upload readers preloads it, so
that each reader forks with them in memory and spends its time limit on the uploaded file alone."""

from explorer.dynamics.evaluation import evaluate
from explorer.osim.loading import BUNDLED, load_model


def warm_up() -> None:
    """One evaluation of each bundled model at the paper's seated posture (what an upload's reader does)."""
    for name in BUNDLED:
        model = load_model(name)
        evaluate(model, [(0.0, 90.0, -90.0, 0.0)])


warm_up()
