"""A trial as GIF / MP4: frame plan and timing, frames, encoders, progress and cancel (no browser)."""

import io
from fractions import Fraction

import numpy as np
import pytest
from PIL import Image

import explorer
from explorer.analyses.quantities import QUANTITIES
from explorer.figures import animation, outlines
from explorer.trials import trial


def test_gif_plan_plays_in_real_time_at_most_25_fps():
    t100 = np.arange(1328) * 0.01
    p = animation.plan(t100, "gif")
    assert np.array_equal(p.indices, np.arange(0, 1328, 4)) and set(p.durations_ms) == {40.0}
    assert p.fps == 25
    t60 = np.round(np.arange(79) / 59.88, 4)  # the bundled synthetic trial's clock
    p = animation.plan(t60, "gif")
    assert np.array_equal(p.indices, np.arange(0, 79, 3))
    assert np.all(p.durations_ms % 10 == 0) and p.durations_ms.min() >= 20
    assert p.durations_ms.sum() == pytest.approx(1000 * (t60[-1] + 3 / 59.88), abs=10)  # real time, to 1/100 s


def test_mp4_plan_keeps_every_frame_at_the_trials_rate():
    p = animation.plan(np.arange(100) * 0.01, "mp4")
    assert np.array_equal(p.indices, np.arange(100)) and p.fps == Fraction(100)
    assert animation.plan(np.arange(10) / 60, "mp4").fps == Fraction(60)


def test_bad_format_and_clock_are_refused():
    with pytest.raises(ValueError, match="format 'avi'"):
        animation.plan(np.arange(3.0), "avi")
    with pytest.raises(ValueError, match="time must increase"):
        animation.plan(np.zeros(5), "gif")


@pytest.fixture(scope="module")
def short_trial():
    model = explorer.load_model()
    t = trial.read_trial(trial.SYNTHETIC_TRIAL)
    sel = np.arange(0, 79, 6)  # every 6th frame: the whole rise in 14 frames
    res = explorer.evaluate(model, t.postures[sel])
    q = QUANTITIES["Support potential"]
    ol = outlines.Outliner(outlines.model_meshes(model, res.bodies), animation.ROTATION_STEP)
    args = (res, ol, q.of(res, model), float(np.abs(res.support).max()), "rect_fem_r", q.label, q.unit, q.scale,
            t.time[sel], "synthetic")
    return args


def test_frames_move_with_the_trial_and_are_deterministic(short_trial):
    done = []
    frames = list(animation.render_frames(*short_trial, indices=[0, 7, 13], progress=lambda d, n: done.append((d, n))))
    assert done == [(1, 3), (2, 3), (3, 3)]
    assert frames[0].shape == (576, 640, 3) and frames[0].dtype == np.uint8
    changed = np.abs(frames[0].astype(int) - frames[2].astype(int)).sum(axis=2) > 40
    assert changed.mean() > 0.02  # seated vs standing
    again = next(animation.render_frames(*short_trial, indices=[0, 7, 13]))
    assert np.array_equal(again, frames[0])
    # coloured muscles and bone fill present
    f = frames[0].astype(int)
    assert ((f[..., 2] - f[..., 0]) > 80).sum() > 50
    bone = np.all(np.abs(f - [0xEF, 0xE6, 0xD4]) < 6, axis=2)
    assert bone.mean() > 0.005


def test_cancel_stops_between_frames(short_trial):
    n = [0]

    def cancel():
        n[0] += 1
        return n[0] > 2

    with pytest.raises(animation.Cancelled):
        list(animation.render_frames(*short_trial, indices=range(14), cancel=cancel))


def test_gif_holds_the_planned_frames_and_delays(short_trial):
    res, times = short_trial[0], short_trial[8]
    data = animation.trial_animation(*short_trial, "gif")
    im = Image.open(io.BytesIO(data))
    p = animation.plan(times, "gif")
    assert im.format == "GIF" and im.n_frames == len(p.indices)
    delays = []
    for k in range(im.n_frames):
        im.seek(k)
        delays.append(im.info["duration"])
    assert delays == [int(d) for d in p.durations_ms]
    assert sum(delays) == pytest.approx(1000 * (times[-1] - times[0]) + p.durations_ms[-1], abs=10)


def test_mp4_decodes_to_every_frame_at_the_trials_rate(short_trial):
    av = pytest.importorskip("av")
    times = short_trial[8]
    got = []
    data = animation.trial_animation(*short_trial, "mp4", progress=lambda d, n: got.append(d))
    assert got[-1] == len(times)
    with av.open(io.BytesIO(data)) as c:
        s = c.streams.video[0]
        frames = [f.to_ndarray(format="rgb24") for f in c.decode(s)]
        rate = s.average_rate
    assert len(frames) == len(times)
    assert float(rate) == pytest.approx(animation.frame_rate(times), rel=1e-3)
    assert frames[0].shape == (864, 960, 3)
    assert np.abs(frames[0].astype(int) - frames[-1].astype(int)).mean() > 1.0
