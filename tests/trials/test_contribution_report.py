"""The contribution report's pieces (per-rise peaks) and docs/contributions.md kept current: the page is
scripts/contributions_report.py's output, every number computed."""

import subprocess
import sys

import numpy as np
import pytest

from explorer.trials import contribution_report as cr
from explorer.trials import trial as tr
from explorer.trials.muscle_contributions import muscle_contributions
from tests.support import ROOT


def test_rise_peaks_are_each_rises_largest_computed_value(gait2354):
    mc = muscle_contributions(gait2354, tr.DEFAULT_TRIAL)
    peaks = cr.rise_peaks(mc, ["gluteus maximus", "soleus_r"])
    gmax = [mc.muscles.index(f"glut_max{i}_r") for i in (1, 2, 3)]
    f = np.flatnonzero((mc.repetitions.repetition == 3) & mc.computed)
    assert peaks["gluteus maximus"]["force"][2] == pytest.approx(mc.pivot.forces[f][:, gmax].sum(1).max())
    i = mc.muscles.index("soleus_r")
    assert peaks["soleus_r"]["support"][2] == pytest.approx(mc.pivot.contributions.muscles[f, 1, i].max())
    assert len(peaks["soleus_r"]["progression"]) == mc.repetitions.count


@pytest.mark.slow
def test_the_contributions_page_is_current(tmp_path):
    out = tmp_path / "contributions.md"
    subprocess.run([sys.executable, str(ROOT / "scripts" / "contributions_report.py"), "--out", str(out)],
                   check=True, cwd=ROOT, capture_output=True)
    assert out.read_text() == (ROOT / "docs" / "contributions.md").read_text()
