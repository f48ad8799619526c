"""`python -m explorer report DIR --out F.pdf|F.html` on the example OpenCap session, as a user runs it."""

import re

import numpy as np
import pytest

from explorer.analyses import levers as lv
from explorer.osim.loading import ASSETS
from explorer.trials import trial as tr
from explorer.trials.session import read_session
from tests.support import ROOT, run_cli

SESSION = ASSETS / "sessions" / "OpenCapData_example"


def run(*args):
    return run_cli(*args, cwd=ROOT)  # main() in this process


@pytest.fixture(scope="module")
def api():
    """What the API says about the session: each trial's rises and the levers at its seat-off postures."""
    s = read_session(SESSION)
    out = {}
    for f, t in zip(s.trial_files, s.trials):
        import explorer

        res = explorer.evaluate(s.model, t.postures)
        reps = tr.repetitions(t, res)
        seat = t.postures[reps.events[:, 1]]
        out[f] = (reps, lv.lever_effects(s.model, seat) if reps.count else None)
    return s, out


def test_report_pdf(tmp_path, api):
    s, per_trial = api
    out = tmp_path / "report.pdf"
    r = run("report", str(SESSION), "--out", str(out))
    assert r.returncode == 0, r.stderr
    sts = [f for f, (reps, _) in per_trial.items() if reps.count]
    pages = len(re.findall(rb"/Type\s*/Page[^s]", out.read_bytes()))
    assert pages == 1 + len(sts) and "STS1.mot" in sts  # the subject, then one page per sit-to-stand trial
    assert r.stdout.strip() == f"{out}: {pages} pages (the subject, {len(sts)} sit-to-stand trial{'s' if len(sts) > 1 else ''})"


def test_report_html_numbers_are_the_apis(tmp_path, api):
    s, per_trial = api
    out = tmp_path / "report.html"
    r = run("report", str(SESSION), "--out", str(out))
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert f"{s.model_file} ({s.model.name})" in text and "72.00 kg" in text and "1.78 m" in text
    assert "LaiUhlrich2022, 75.34 kg" in text
    reps, eff = per_trial["STS1.mot"]
    for k, times in enumerate(reps.times(), 1):
        assert "<tr><td>" + "</td><td>".join([str(k)] + [f"{v:.2f}" for v in times]) in text
    d_feet, _ = eff.change("feet")
    d_tilt, _ = eff.change("tilt")
    for c, label in enumerate(eff.labels):
        base = eff.base[:, c].mean()
        feet = d_feet[:, c].mean()
        assert f"<td>{label}</td><td>{base * 1e3:+.3f}</td><td>{feet * 1e3:+.3f} ({100 * feet / abs(base):+.0f} %)</td>" in text
        assert f"{d_tilt[:, c].mean() * 1e3:+.3f}" in text
    assert np.isfinite(eff.feet).all()


def test_report_bad_input(tmp_path):
    r = run("report", str(SESSION), "--out", str(tmp_path / "r.docx"))
    assert r.returncode == 2 and "use a .pdf or .html" in r.stderr and r.stderr.count("\n") == 1
    r = run("report", str(tmp_path / "nothing"), "--out", str(tmp_path / "r.pdf"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
