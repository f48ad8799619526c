"""End to end, the trial panel with real recordings: repetitions on the timeline, chair contact, the
mean +- SD Figure 4, another recording overlaid."""

from __future__ import annotations

import re

from helpers import body, image_of_size, open_folder, wait_change, wait_text

from explorer.trials.trial import TRIALS_DIR

SQUAT = TRIALS_DIR / "opencap_squat_mocap.mot"


def spread_src(page):
    """The mean +- SD Figure 4 (5 x 5 in at 100 dpi: the only 500 x 500 image)."""
    return image_of_size(page, 500, 500)


def test_real_trial_shows_five_repetitions_and_chair_contact(page):
    open_folder(page, "Trial")
    wait_text(page, "opencap_sts_mocap", timeout=20000)
    wait_text(page, "5 repetitions", timeout=20000)
    text = body(page)
    assert "seat-off at 0.52, 3.09, 5.74, 8.40, 10.97 s" in text
    assert re.search(r"mean \u00b1 SD over 5 repetitions of opencap_sts_mocap", text)
    assert "frame 1/1328" in text and "chair contact" in text  # seated at the start
    spread_src(page)


def test_overlay_a_smartphone_recording(page):
    open_folder(page, "Trial")
    wait_text(page, "5 repetitions")
    before = spread_src(page)
    page.locator("input[role=combobox][value='none']").click()
    page.get_by_role("option", name="smartphone video (WHAM)", exact=True).click()
    wait_text(page, "Dashed: opencap_sts_video_wham, 5 repetitions", timeout=30000)
    assert wait_change(page, spread_src, before) != before


def test_squat_is_not_a_sit_to_stand_and_synthetic_has_one_rise(page):
    open_folder(page, "Trial")
    wait_text(page, "5 repetitions")
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name="Load trial (.mot/.sto/.csv)").first.click()
    fc.value.set_files(str(SQUAT))
    wait_text(page, "opencap_squat_mocap", timeout=30000)
    wait_text(page, "not a sit-to-stand")
    page.get_by_role("button", name="Bundled synthetic trial").click()
    wait_text(page, "synthetic_sit_to_stand", timeout=30000)
    wait_text(page, "1 repetition (seat-off")


def test_a_recording_with_a_column_the_model_lacks_says_so(page, tmp_path):
    """The note the CLI prints on stderr is shown in the panel: the bundled trial with its pelvis translations
    renamed as another lab writes them."""
    f = tmp_path / "lab.mot"
    f.write_text((TRIALS_DIR / "opencap_sts_mocap.mot").read_text().replace("pelvis_tx", "pelvis.pos.x", 1))
    open_folder(page, "Trial")
    wait_text(page, "5 repetitions")
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name="Load trial (.mot/.sto/.csv)").first.click()
    fc.value.set_files(str(f))
    wait_text(page, "lab \u2014 frame 1/1328", timeout=30000)
    wait_text(page, "lab.mot: ignored 1 column(s) 3DGaitModel2354 has no coordinate for: pelvis.pos.x", timeout=30000)
