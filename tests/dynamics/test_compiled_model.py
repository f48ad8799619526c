"""explorer/dynamics/compiled_model.py: one compiled form per model, held by it and dropped with it."""

import gc

import numpy as np
import pytest

import explorer
from explorer.dynamics.compiled_model import CompiledModel, compiled_model
from explorer.osim.loading import bundled_osim


def live_compiled_models() -> int:
    gc.collect()
    # type(), not isinstance(): isinstance reads __class__, which raises ReferenceError on a dead weakref.proxy
    # that another test left among the objects
    return sum(type(o) is CompiledModel for o in gc.get_objects())


def test_built_once_per_model_and_evaluated_alike(gait2354):
    cm = compiled_model(gait2354)
    assert compiled_model(gait2354) is cm and cm.model is gait2354
    p = [[-20, 90, -110, -15], [0, 80, -90, 0]]
    a, b = explorer.evaluate(gait2354, p), explorer.evaluate(cm, p)
    assert a.compiled is b.compiled is cm
    assert np.array_equal(a.task_potentials, b.task_potentials) and a.muscles == b.muscles == cm.muscles


@pytest.mark.slow  # memory over time: a soak
def test_twenty_models_read_evaluated_and_dropped_leave_no_compiled_model_behind():
    """Nothing derived from a model outlives it: no cache keyed on models keeps them alive."""
    import tracemalloc

    before = live_compiled_models()
    data = bundled_osim("gait2354").read_bytes()
    tracemalloc.start()
    sizes = []
    for i in range(20):
        # each its own model object, as twenty different uploads would be
        model = explorer.read_osim(bundled_osim("gait2354"))
        explorer.evaluate(model, [[-20, 90 + i, -110, -15]])
        del model
        gc.collect()
        sizes.append(tracemalloc.get_traced_memory()[0])
    tracemalloc.stop()
    assert len(data) > 0
    assert live_compiled_models() == before
    # the memory held after each drop stays flat (a model and its compiled form: ~ a few MB each)
    assert sizes[-1] - sizes[2] < 2e6, [f"{s / 1e6:.1f}" for s in sizes]
