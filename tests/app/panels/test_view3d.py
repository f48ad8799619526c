"""explorer/app/panels/view3d.py: the full bones come back once the posture rests, not while a newer posture waits."""

from types import SimpleNamespace

from explorer.app.panels.view3d import ViewPanel


def test_the_bones_settle_only_when_no_newer_posture_waits():
    calls = []
    panel = SimpleNamespace(state=SimpleNamespace(pending=True, closed=False),
                            scene=SimpleNamespace(settle=lambda: calls.append("settle")),
                            _settle=SimpleNamespace(request=lambda: calls.append("later")))
    ViewPanel._settle_if_resting(panel)
    assert calls == ["later"]  # the slider still moves (its answer is late): asked again after SETTLE_S
    panel.state.pending = False
    ViewPanel._settle_if_resting(panel)
    assert calls == ["later", "settle"]
    calls.clear()
    panel.state.pending, panel.state.closed = True, True
    ViewPanel._settle_if_resting(panel)  # a closed tab is not asked again
    assert calls == ["settle"]
