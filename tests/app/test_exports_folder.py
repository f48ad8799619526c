"""explorer/app/exports_folder.py: export names from the content's posture; a bounded exports folder."""

from __future__ import annotations

import os

import pytest

from explorer.app.exports_folder import export_name, is_export, prune, save


def test_names_from_the_posture():
    assert export_name("sagittal", (-10, 90, -90, 5), "svg") == "sagittal_t1-10_t2+90_t3-90_tilt+5.svg"
    assert export_name("view_1920x1080", (0, -10, 90, -90, 5), "png") == "view_1920x1080_t1-10_t2+90_t3-90_tilt+5.png"
    assert export_name("bars", (12.4, -10, 90, -90, 5), "png") == "bars_t0+12_t1-10_t2+90_t3-90_tilt+5.png"
    for bad in ((float("nan"), 90, -90, 0), (1e9, 90, -90, 0), (0, 90, -90)):
        with pytest.raises(ValueError):
            export_name("bars", bad, "png")
    with pytest.raises(ValueError):
        export_name("../x", (0, 90, -90, 0), "png")
    with pytest.raises(ValueError):
        export_name("bars", (0, 90, -90, 0), "exe")


def test_folder_bounded_oldest_first_and_other_files_kept(tmp_path):
    (tmp_path / "notes.txt").write_text("mine")
    (tmp_path / "holiday.png").write_bytes(b"mine")
    names = [export_name("bars", (-k, 90, -90, 0), "png") for k in range(8)]
    for k, n in enumerate(names):
        save(tmp_path, n, b"x" * 100, max_files=5)
        os.utime(tmp_path / n, (1000 + k, 1000 + k))  # distinct ages, oldest first
    left = sorted(p.name for p in tmp_path.iterdir())
    assert sorted(set(left) - {"notes.txt", "holiday.png"}) == sorted(names[3:])
    assert "notes.txt" in left and "holiday.png" in left
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".export_")]


def test_folder_bounded_in_size(tmp_path):
    for k in range(4):
        save(tmp_path, export_name("potentials", (-k, 90, -90, 0), "csv"), b"x" * 1000, max_bytes=2500)
    assert sum(p.stat().st_size for p in tmp_path.iterdir()) <= 2500
    assert (tmp_path / export_name("potentials", (-3, 90, -90, 0), "csv")).exists()  # the newest stays


def test_same_posture_same_file(tmp_path):
    for _ in range(3):
        save(tmp_path, export_name("bars", (0, 90, -90, 0), "svg"), b"<svg/>")
    assert len(list(tmp_path.iterdir())) == 1


def test_only_export_names_are_saved_or_pruned(tmp_path):
    assert is_export("figure3_t1+0_t2+90_t3-90_tilt+0.png")
    assert not is_export("../etc_t1+0_t2+90_t3-90_tilt+0.png") and not is_export("a.png")
    with pytest.raises(ValueError):
        save(tmp_path, "../escape.png", b"")
    (tmp_path / "keep.csv").write_text("x")
    assert prune(tmp_path, max_files=0, max_bytes=0) == []


def test_trial_animation_names():
    from explorer.app.exports_folder import trial_export_name

    name = trial_export_name("my trial (1)", "support", "gif")
    assert name == "my_trial__1__support.gif" and is_export(name)
    assert not is_export("holiday.gif")  # a user's own file in the folder is never pruned
    for key in ("support_contribution", "progression_contribution", "muscle_force"):  # coloured by what each did
        assert is_export(trial_export_name("opencap sts", key, "mp4"))
    assert not is_export("opencap_sts_holiday.mp4")
    with pytest.raises(ValueError):
        trial_export_name("t", "support", "exe")
