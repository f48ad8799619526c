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


@pytest.fixture(scope="module")
def sts1_contributions(api):
    """STS1's contributions with the session's model: the summary over its rises (contribution_report)."""
    from explorer.trials import contribution_report as cr
    from explorer.trials.muscle_contributions import muscle_contributions

    s, _ = api
    mc = muscle_contributions(s.model, s.trials[s.trial_files.index("STS1.mot")])
    return mc, cr.summary(cr.rise_means(mc))


@pytest.fixture(scope="module")
def html_report(tmp_path_factory):
    """`report SESSION --out report.html` run once: the two HTML tests below read the same page."""
    out = tmp_path_factory.mktemp("html_report") / "report.html"
    r = run("report", str(SESSION), "--out", str(out))
    return r, out.read_text() if r.returncode == 0 else ""


def test_report_pdf(tmp_path, api):
    s, per_trial = api
    out = tmp_path / "report.pdf"
    r = run("report", str(SESSION), "--out", str(out))
    assert r.returncode == 0, r.stderr
    sts = [f for f, (reps, _) in per_trial.items() if reps.count]
    pages = len(re.findall(rb"/Type\s*/Page[^s]", out.read_bytes()))
    # the subject, then per sit-to-stand trial its page and its contributions page; the squats none
    assert pages == 1 + 2 * len(sts) and sts == ["STS1.mot"] and "squats1.mot" in per_trial
    assert r.stdout.strip() == f"{out}: {pages} pages (the subject, 1 sit-to-stand trial, 1 with a contributions page)"


def test_report_html_numbers_are_the_apis(html_report, api):
    s, per_trial = api
    r, text = html_report
    assert r.returncode == 0, r.stderr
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


def test_report_html_contributions_are_the_apis(html_report, sts1_contributions):
    from explorer.trials import contribution_report as cr

    mc, summ = sts1_contributions
    r, text = html_report
    assert r.returncode == 0, r.stderr
    assert text.count("class='contributions'") == 1 and "id='STS1-contributions'" in text
    section = text[text.index("id='STS1-contributions'"):]
    assert "<td>squats1.mot</td><td>1346</td><td>100</td><td>no</td><td>0</td><td>none: not a sit-to-stand</td>" in text
    for phase in cr.SUMMARY_PHASES:
        for q in cr.QUANTITIES:
            for name, mean, sd in cr.top_muscles(summ, mc.muscles, q, phase, 3):
                assert f"<td>{name} {mean:+.2f} \u00b1 {sd:.2f}</td>" in section
    vasti = summ["momentum transfer"]["support"]["vasti"]
    assert f"<tr><td>group 1</td><td>vasti {vasti['mean']:+.2f} \u00b1 {vasti['sd']:.2f}</td>" in section
    k = mc.computed
    peaks = np.abs(mc.pivot.reserves[k]).max(axis=0)
    assert "<td>reserve peak (N m)</td><td>" + "</td><td>".join(f"{v:.1f}" for v in peaks) + "</td>" in section
    residual = mc.pivot.contributions.closure_residual[k].max()
    assert f"Closure residual: max {residual:.1e} m s\u207b\u00b2" in section and residual < 1e-6
    assert "LaiUhlrich2022_scaled, 72.00 kg" in section and "not force plates" in section


def test_report_bad_input(tmp_path):
    r = run("report", str(SESSION), "--out", str(tmp_path / "r.docx"))
    assert r.returncode == 2 and "use a .pdf or .html" in r.stderr and r.stderr.count("\n") == 1
    r = run("report", str(tmp_path / "nothing"), "--out", str(tmp_path / "r.pdf"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
