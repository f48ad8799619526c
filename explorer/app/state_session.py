"""The OpenCap-session part of a tab's state (a mixin of TabState, kept apart to keep each file small).

Event: "session" (the Session, explorer.trials.session): heard once its model is the tab's; the trial
panel lists its trials, the model panel names its model.
"""

from __future__ import annotations


class SessionMixin:
    session = None  # the OpenCap session opened in this tab, if any

    def load_session(self, session):
        """An OpenCap session: its model becomes the tab's (evaluated first: a session whose model cannot be
        evaluated changes nothing), then the panels hear of its trials."""
        if session.model is not self.model:
            self.set_model(session.model)
        with self._lock:
            self.session = session
        self._notify("session", session)
