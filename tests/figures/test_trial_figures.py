"""The trial panel's drawing helpers, without a browser: the timeline with repetitions and the note."""

import numpy as np

import explorer
from explorer.figures import trial_figures as trial_view
from explorer.trials import trial


def test_timeline_and_notes_of_the_real_trial(gait2354):
    t = trial.read_trial(trial.DEFAULT_TRIAL)
    res = explorer.evaluate(gait2354, t.postures, paths=False)
    reps = trial.repetitions(t, res)
    curves = trial_view.curve_members(trial_view.CURVE_CHOICES[0], "rect_fem_r", res.muscles, True)
    plain = trial_view.potentials_over_time(t, res, curves, "marked", "x")
    marked = trial_view.potentials_over_time(t, res, curves, "marked", "x", reps)
    assert plain.image.shape == marked.image.shape == (480, 460, 3)
    assert not np.array_equal(plain.image, marked.image)  # the repetitions are drawn
    note = trial_view.repetitions_note(reps)
    assert note.startswith("**5 repetitions** (seat-off at 0.52, 3.09, 5.74, 8.40, 10.97 s")
    assert trial_view.frame_phase(reps, 0) == " \u00b7 **chair contact**"
    f = reps.events[1, 1]  # the second seat-off
    assert trial_view.frame_phase(reps, f) == " \u00b7 rep 2, momentum transfer"
    squat = trial.read_trial(trial.TRIALS_DIR / "opencap_squat_mocap.mot")
    none = trial.repetitions(squat, explorer.evaluate(gait2354, squat.postures, paths=False))
    assert "not a sit-to-stand" in trial_view.repetitions_note(none)
