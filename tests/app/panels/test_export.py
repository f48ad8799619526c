"""The Export panel's trial animation under a colouring of what each muscle did: the frames coloured by each
frame's contribution on the trial's fixed scale (computed first if not yet), through the server as a tab asks."""

import asyncio
import io
import time

import numpy as np
from PIL import Image, ImageSequence

from explorer.app.exports_folder import trial_export_name
from explorer.trials.trial import SYNTHETIC_TRIAL
from tests.support import saturated
from tests.support.viser_ws import client_for, run_isolated, running_app

QUANTITY = "Support contribution (trial)"


def test_a_trial_animation_coloured_by_contributions(tmp_path):
    with running_app(tmp_path / "exports", trial=str(SYNTHETIC_TRIAL)) as app:  # one rise in 1.3 s
        async def go():
            c = client_for(app)
            await c.connect(60)
            assert await c.wait(lambda: c.rows is not None and "Trial animation" in c.widgets, 60)
            await c.set_value(c.widget("Quantity"), QUANTITY)
            assert await c.wait(lambda: any(t.state.quantity == QUANTITY for t in app.tabs.values()), 30)
            await c.set_value(c.widget("Trial animation"), "GIF")
            tab = next(iter(app.tabs.values()))
            name = trial_export_name(tab.state.trial.name, "support_contribution", "gif")
            path = tmp_path / "exports" / name
            end = time.time() + 240
            while not path.exists() and time.time() < end and not c.red_notifications:
                await asyncio.sleep(0.2)
            assert not c.red_notifications, c.red_notifications
            await c.close()
            return path, tab.state.contributions.current(), tab.state.trial

        path, mc, trial = run_isolated(go())
    assert mc is not None  # computed for the animation
    frames = [f.copy() for f in ImageSequence.Iterator(Image.open(io.BytesIO(path.read_bytes())))]
    k = np.arange(0, len(trial.time), len(trial.time) // len(frames) or 1)[:len(frames)]  # the GIF's frames
    done = [i for i, f in enumerate(k) if mc.computed[f]]
    assert len(frames) > 10 and done and not mc.computed[0]
    # seated (frame 0, not computed): no muscle coloured, only the COM and its legend (under the potentials,
    # the seated muscles are coloured too); rising: muscles coloured by what they did
    seated = saturated(frames[0])
    assert seated < 200
    assert max(saturated(frames[i]) for i in done) > seated + 150
