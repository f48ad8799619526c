"""End to end: a subject's model uploaded, the generic model of its family shown beside it."""

from __future__ import annotations

import re

from helpers import open_folder, wait_text

from explorer.osim.loading import bundled_osim

K = 0.9


def lighter_osim(tmp_path):
    """gait2354's .osim with every mass and inertia times K: a lighter subject of the same family."""
    text = bundled_osim("gait2354").read_text()
    scale = lambda m: f"{m.group(1)}{' '.join(repr(float(v) * K) for v in m.group(2).split())}{m.group(3)}"  # noqa: E731
    text = re.sub(r"(<mass>)([^<]+)(</mass>)", scale, text)
    text = re.sub(r"(<inertia>)([^<]+)(</inertia>)", scale, text)
    path = tmp_path / "lighter.osim"
    path.write_text(text)
    return path


def show_generic(page):
    page.get_by_text("Show the generic model beside it", exact=True) \
        .locator("xpath=ancestor::*[.//input[@type='checkbox']][1]").locator("input[type=checkbox]").first.check()


def test_generic_model_beside_an_uploaded_subject(page, tmp_path):
    open_folder(page, "Model & groups")
    show_generic(page)
    wait_text(page, "This is the generic model gait2354 itself")  # the bundled default is its own generic
    with page.expect_file_chooser() as fc:
        page.get_by_role("button", name="Upload .osim").first.click()
    fc.value.set_files(str(lighter_osim(tmp_path)))
    wait_text(page, "Model lighter (", timeout=30000)
    wait_text(page, "beside the generic", timeout=20000)
    text = page.evaluate("() => document.body.innerText")
    # every moving muscle: 1/K - 1 of the generic's support, with the support's sign
    shares = re.findall(r"([+-]\d+\.\d) %", text[text.index("beside the generic"):])
    assert shares and {abs(float(s)) for s in shares} == {round(100 * (1 / K - 1), 1)}


def test_launched_on_a_subject_model(browser_context, tmp_path):
    """`launch.py --model subject.osim`: the model is listed (viser refused the dropdown before) and its generic shown."""
    from conftest import open_page, start_server

    proc, url, _ = start_server(tmp_path, "--model", str(lighter_osim(tmp_path)))
    try:
        page = open_page(browser_context, url)
        open_folder(page, "Model & groups")
        wait_text(page, "Model lighter (")  # the panel was built: its dropdown took the --model file
        show_generic(page)
        wait_text(page, "beside the generic", timeout=20000)
        text = page.evaluate("() => document.body.innerText")
        assert f"+{100 * (1 / K - 1):.1f} %" in text[text.index("beside the generic"):]
        # Figure 4 of the trial with the generic model dashed at the same postures and rises
        open_folder(page, "Trial")
        wait_text(page, "repetitions of opencap_sts_mocap", timeout=30000)
        page.locator("input[role=combobox][value='none']").click()
        page.get_by_role("option", name="the generic model of this model's family", exact=True).click()
        wait_text(page, "Dashed: the generic model gait2354 at the same postures and rises", timeout=30000)
        page.close()
    finally:
        proc.terminate()
        proc.wait(10)
