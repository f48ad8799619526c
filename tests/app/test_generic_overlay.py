"""The Trial panel's generic overlay: this trial on the generic model of the family, with the subject's rises."""

from dataclasses import replace
from types import SimpleNamespace

import numpy as np

import explorer
from explorer.app.generic_overlay import GenericOverlay
from explorer.trials import trial as tr


def test_the_trial_on_the_generic_model(gait2354):
    sub = replace(gait2354, name="heavier", bodies={n: replace(b, mass=b.mass * 1.2, inertia=b.inertia * 1.2)
                                                    for n, b in gait2354.bodies.items()})
    t = tr.load_trial(tr.DEFAULT_TRIAL, model=sub)
    state = SimpleNamespace(trial=t, model=sub, options=explorer.Options())
    over = GenericOverlay()
    res = over.result(state)
    np.testing.assert_array_equal(res.support, explorer.evaluate(gait2354, t.postures, paths=False).support)
    assert over.result(state) is res  # cached for the same trial, model and options
    reps = object()
    trial, oreps, note = over.label(t, reps, res)
    assert trial.name == "generic gait2354" and oreps is reps and "at the same postures and rises" in note
    state.model = gait2354  # the generic itself: nothing to overlay, and the note says why
    assert over.result(state) is None
    assert "itself" in over.label(t, reps, None)[2]
