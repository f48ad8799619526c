"""How it is computed: the selected muscle's potential at the current posture, step by step with units and
the paper's equation numbers (explorer.analyses.explain), and one click to copy it as Markdown or LaTeX."""

from __future__ import annotations

import json

from explorer.analyses import explain
from explorer.app.jobs import Latest

HIDDEN = "*Hidden until the reveal.*"
# Copies on the page (the click's user activation is still fresh): the Clipboard API where the page is a
# secure context (localhost, https), else a hidden textarea and execCommand (plain http on a classroom LAN).
# The text is also left on window.__stsCopied (for tests and for a manual copy from the console).
COPY_JS = """
(function (text) {
  window.__stsCopied = text;
  const fallback = () => {
    const t = document.createElement('textarea');
    t.value = text; t.style.position = 'fixed'; t.style.opacity = '0';
    document.body.appendChild(t); t.select();
    try { document.execCommand('copy'); } catch (e) {}
    document.body.removeChild(t);
  };
  if (navigator.clipboard && window.isSecureContext) {
    navigator.clipboard.writeText(text).catch(fallback);
  } else { fallback(); }
})(%s);
"""


def copy_to_clipboard(client, text: str):
    from explorer.app.viser_door import run_javascript

    run_javascript(client, COPY_JS % json.dumps(text))


class HowComputedPanel:
    def __init__(self, gui, state, report, client):
        self.state, self.client, self.report = state, client, report
        with gui.add_folder("How it is computed", expand_by_default=False):
            self.copy_md = gui.add_button("Copy as Markdown")
            self.copy_tex = gui.add_button("Copy as LaTeX")
            self.text = gui.add_markdown("")
        self.copy_md.on_click(lambda _: report.guard("Copy as Markdown", self._copy, explain.to_markdown, "Markdown"))
        self.copy_tex.on_click(lambda _: report.guard("Copy as LaTeX", self._copy, explain.to_latex, "LaTeX"))
        self._job = Latest(self._render, 0.1, report, "How it is computed")
        state.subscribe("view", lambda _: self._job.request())

    def start(self):
        """The first rendering, once the tab is built (it runs on a worker thread)."""
        self._job.request()

    def _explanation(self):
        view = self.state.view
        if view.hidden or view.selected not in view.result.muscles:
            return None
        return explain.explain(view.result, view.selected)

    def _render(self):
        ex = self._explanation()
        text = HIDDEN if ex is None else explain.to_markdown(ex)
        if self.text.content != text:
            self.text.content = text

    def _copy(self, render, what):
        ex = self._explanation()
        if ex is None:
            raise ValueError("nothing to copy until the reveal")
        copy_to_clipboard(self.client, render(ex))
        self.client.add_notification(f"Copied as {what}", f"{ex.muscle}: paste it into your slides",
                                     auto_close_seconds=3.0)
