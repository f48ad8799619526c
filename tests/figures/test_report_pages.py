"""A subject report drawn: the PDF's pages and the HTML's sections, with the content's numbers."""

import re
from dataclasses import replace

import pytest

import explorer
from explorer.errors import InputError
from explorer.figures import report_pages as rp
from explorer.trials import subject_report as sr
from explorer.trials import trial as tr


@pytest.fixture(scope="module")
def report():
    g = explorer.load_model("gait2354")
    sub = replace(g, name="heavier", bodies={n: replace(b, mass=b.mass * 1.1, inertia=b.inertia * 1.1)
                                             for n, b in g.bodies.items()})
    trials = [(f.name, tr.load_trial(f, model=sub), ()) for f in (tr.DEFAULT_TRIAL, tr.TRIALS_DIR / "opencap_squat_mocap.mot")]
    return sr.build_report(sub, trials, "test session", "heavier.osim", None, None)


def pdf_pages(path) -> int:
    return len(re.findall(rb"/Type\s*/Page[^s]", path.read_bytes()))


def test_pdf_one_page_for_the_subject_and_two_per_sit_to_stand(report, tmp_path):
    out = tmp_path / "r.pdf"
    msg = rp.write(report, out)  # the subject; the sit-to-stand's page and its contributions page
    assert pdf_pages(out) == 3 and msg == f"{out}: 3 pages (the subject, 1 sit-to-stand trial, 1 with a contributions page)"
    without = tmp_path / "without.pdf"  # the same report with no contributions: one page fewer
    rp.write(replace(report, trials=[replace(t, contributions=None) for t in report.trials]), without)
    assert pdf_pages(without) == 2


def test_html_sections_and_numbers(report, tmp_path):
    out = tmp_path / "r.html"
    rp.write(report, out)
    text = out.read_text()
    assert text.count("<section") == 3 and "id='opencap_sts_mocap'" in text and text.count("<svg") == 2
    assert "id='opencap_sts_mocap-contributions'" in text
    assert "Height</td><td>not given" in text and "gait2354, 75.16 kg" in text
    sts = report.trials[0]
    for row in sr.lever_rows(sts):  # every lever number as the API gives it
        assert f"<td>{row['muscle']}</td><td>{row['support'] * 1e3:+.3f}</td>" in text
        assert f"{row['feet_change'] * 1e3:+.3f} ({row['feet_pct']:+.0f} %)" in text
        assert f"{row['tilt_change'] * 1e3:+.3f}" in text
    for k, times in enumerate(sts.rises, 1):
        assert "<tr><td>" + "</td><td>".join([str(k)] + [f"{v:.2f}" for v in times]) in text
    assert "opencap_squat_mocap.mot</td><td>1" in text  # listed on the subject's page, no page of its own
    assert "<td>0</td><td>none: not a sit-to-stand</td></tr>" in text and "<td>5</td><td>yes</td></tr>" in text


def test_html_contributions_table(report, tmp_path):
    """The top muscles and groups, the reserves' peaks and the closure, as the report's numbers give them."""
    out = tmp_path / "r.html"
    rp.write(report, out)
    text = out.read_text()
    c = report.trials[0].contributions
    section = text[text.index("<section class='contributions'"):]
    assert "MT: support</th><th>MT: progression</th><th>extension: support</th><th>extension: progression" in section
    for i, kind in enumerate(("muscle", "group")):
        for rank in range(sr.TOP_N):
            cells = []
            for phase in ("momentum transfer", "extension"):
                for q in ("support", "progression"):
                    name, mean, sd = c.top[(phase, q)][kind + "s"][rank]
                    assert mean == c.summary[phase][q][name]["mean"] and sd == c.summary[phase][q][name]["sd"]
                    cells.append(f"{name} {mean:+.2f} \u00b1 {sd:.2f}")
            assert f"<tr><td>{kind} {rank + 1}</td><td>" + "</td><td>".join(cells) + "</td></tr>" in section
    peaks = [f"{v:.1f}" for v in c.reserve_peaks.values()]
    assert "<th>ankle</th><th>knee</th><th>hip</th>" in section
    assert "<td>reserve peak (N m)</td><td>" + "</td><td>".join(peaks) + "</td>" in section
    assert f"Closure residual: max {c.closure_max:.1e} m s\u207b\u00b2" in section
    assert f"{c.computed} of {len(c.mc.time)} frames" in section and "not force plates" in section
    assert "static optimization" in section and "4-link chain" in section and f"{report.mass_kg:.2f} kg" in section


def test_bad_names(report, tmp_path):
    with pytest.raises(InputError, match="use a .pdf or .html"):
        rp.write(report, tmp_path / "r.docx")
    with pytest.raises(InputError, match="does not exist"):
        rp.write(report, tmp_path / "no" / "r.pdf")
