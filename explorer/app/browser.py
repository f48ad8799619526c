"""What the page itself needs beyond viser's widgets, sent once per tab as a script.

Arrow keys on a focused slider (or any input) change the value only: viser's camera controls listen to
arrow keys on the whole document, so the key events of form controls stop at <body>, after the
widget (React listens at its root, inside <body>) has handled them."""

from __future__ import annotations

from explorer.app.viser_door import run_javascript

KEYS_STAY_IN_CONTROLS = """
(function () {
  if (window.__stsKeysInControls) return;
  window.__stsKeysInControls = true;
  const stop = (e) => {
    const t = e.target;
    if (t && t.closest && t.closest('[role=slider], input, textarea, select, [role=combobox], [role=option]')) {
      e.stopPropagation();
    }
  };
  document.body.addEventListener('keydown', stop);
  document.body.addEventListener('keyup', stop);
})();
"""


def install(client) -> None:
    run_javascript(client, KEYS_STAY_IN_CONTROLS)
