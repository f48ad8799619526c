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


def test_pdf_one_page_for_the_subject_and_one_per_sit_to_stand(report, tmp_path):
    out = tmp_path / "r.pdf"
    msg = rp.write(report, out)
    assert pdf_pages(out) == 2 and msg == f"{out}: 2 pages (the subject, 1 sit-to-stand trial)"


def test_html_sections_and_numbers(report, tmp_path):
    out = tmp_path / "r.html"
    rp.write(report, out)
    text = out.read_text()
    assert text.count("<section") == 2 and "id='opencap_sts_mocap'" in text and text.count("<svg") == 1
    assert "Height</td><td>not given" in text and "gait2354, 75.16 kg" in text
    sts = report.trials[0]
    for row in sr.lever_rows(sts):  # every lever number as the API gives it
        assert f"<td>{row['muscle']}</td><td>{row['support'] * 1e3:+.3f}</td>" in text
        assert f"{row['feet_change'] * 1e3:+.3f} ({row['feet_pct']:+.0f} %)" in text
        assert f"{row['tilt_change'] * 1e3:+.3f}" in text
    for k, times in enumerate(sts.rises, 1):
        assert "<tr><td>" + "</td><td>".join([str(k)] + [f"{v:.2f}" for v in times]) in text
    assert "opencap_squat_mocap.mot</td><td>1" in text  # listed on the subject's page, no page of its own


def test_bad_names(report, tmp_path):
    with pytest.raises(InputError, match="use a .pdf or .html"):
        rp.write(report, tmp_path / "r.docx")
    with pytest.raises(InputError, match="does not exist"):
        rp.write(report, tmp_path / "no" / "r.pdf")
