"""OpenSim 3.x files (format 30000) and 2.3's (20303, the same layout): read as OpenSim 4.6 converts
them. The oracle is OpenSim twice: its own 4.0 conversion of the same file, committed (opensim-models'
Models/Gait2392_Simbody/subject01.osim of its notebooks' 3.x subject01; for the notebooks' 2.3 gait2354,
the bundled gait2354), and, where `opensim` imports, OpenSim reading the old file live."""

import gzip

import numpy as np
import pytest

import explorer
from explorer.errors import ModelError
from tests.support import REFERENCE, opensim_or_skip, random_postures, worst_against_opensim

FIELDS = ("lengths", "moment_arms", "mass_matrix", "com_jacobian", "joint_potentials", "task_potentials", "com",
          "body_transforms")


@pytest.fixture(scope="module")
def format3_text() -> str:
    return gzip.decompress((REFERENCE / "subject01_format30000.osim.gz").read_bytes()).decode()


def _write(tmp_path, text: str, name: str = "subject01_3x.osim"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_3x_file_reads_as_opensim_converts_it(tmp_path, format3_text):
    assert 'OpenSimDocument Version="30000"' in format3_text
    ours = explorer.read_osim(_write(tmp_path, format3_text))
    converted = gzip.decompress((REFERENCE / "subject01_format40000.osim.gz").read_bytes()).decode()
    assert 'OpenSimDocument Version="40000"' in converted
    theirs = explorer.read_osim(_write(tmp_path, converted, "subject01_4x.osim"))
    assert set(ours.bodies) == set(theirs.bodies) and "ground" not in ours.bodies
    assert [j.name for j in ours.joints] == [j.name for j in theirs.joints]
    assert [m.name for m in ours.muscles] == [m.name for m in theirs.muscles]
    for name, body in ours.bodies.items():
        assert body.mass == theirs.bodies[name].mass and np.array_equal(body.inertia, theirs.bodies[name].inertia)
        assert len(body.meshes) == len(theirs.bodies[name].meshes)  # (a 2018 commit renamed some files in theirs)
    post = random_postures(200, seed=5, wide=True)
    a, b = explorer.evaluate(ours, post), explorer.evaluate(theirs, post)
    assert a.muscles == b.muscles and len(a.muscles) == 46
    for field in FIELDS:  # the same doubles: offsets and inertias rounded as OpenSim rounds them
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


def _format2_text() -> str:
    return gzip.decompress((REFERENCE / "gait2354_format20303.osim.gz").read_bytes()).decode()


def test_a_2_3_file_reads_as_the_bundled_gait2354(tmp_path):
    text = _format2_text()
    assert 'OpenSimDocument Version="20303"' in text and "<MovingPathPoint" in text
    post = random_postures(200, seed=6, wide=True)
    a = explorer.evaluate(explorer.read_osim(_write(tmp_path, text, "gait2354_2x.osim")), post)
    b = explorer.evaluate(explorer.load_model("gait2354"), post)
    assert a.muscles == b.muscles and len(a.muscles) == 27
    for field in FIELDS:
        assert np.array_equal(getattr(a, field), getattr(b, field)), field


@pytest.mark.opensim
@pytest.mark.parametrize("which", ["3.x subject01", "2.3 gait2354"])
def test_live_opensim_reads_the_same_old_file(tmp_path, format3_text, which):
    osim = opensim_or_skip()
    path = _write(tmp_path, format3_text if which.startswith("3") else _format2_text())
    res = explorer.evaluate(explorer.read_osim(path), random_postures(25, seed=8, wide=True))
    worst_length, worst_arm, worst_origin = worst_against_opensim(osim, path, res)
    assert worst_length < 1e-12 and worst_arm < 1e-12 and worst_origin < 1e-9, (worst_length, worst_arm, worst_origin)


def _edited(text: str, old: str, new: str, count: int = 1) -> str:
    assert old in text
    return text.replace(old, new, count)


def test_a_missing_inertia_component_is_opensims_default_and_meshes_are_scaled(tmp_path, format3_text):
    start = format3_text.index('<Body name="femur_r">')
    xx = format3_text.index("<inertia_xx>", start)
    text = format3_text[:xx] + format3_text[format3_text.index("</inertia_xx>", xx) + len("</inertia_xx>"):]
    model = explorer.read_osim(_write(tmp_path, text))
    assert model.bodies["femur_r"].inertia[0, 0] == 1.0  # OpenSim 4.6 converts a missing one to 1, 1, 1, 0, 0, 0
    assert model.bodies["femur_r"].inertia[1, 1] == explorer.read_osim(_write(tmp_path, format3_text)).bodies["femur_r"].inertia[1, 1]
    femur = model.bodies["femur_r"].meshes
    assert [m.file for m in femur] == ["femur_r.vtp"]
    assert femur[0].scale == (1.14724, 1.14724, 1.14724)  # the VisibleObject's (the scaled subject's) times its own 1


def test_old_type_names_are_read_as_opensim_renames_them(tmp_path, format3_text):
    old = format3_text.replace("<ConditionalPathPoint", "<MuscleViaPoint").replace("</ConditionalPathPoint>", "</MuscleViaPoint>")
    old = old.replace("Millard2012EquilibriumMuscle", "Schutte1993Muscle")
    assert "<MuscleViaPoint" in old and "<Schutte1993Muscle " in old
    model = explorer.read_osim(_write(tmp_path, old))
    semimem = model.muscle("semimem_r")
    assert semimem.kind == "Schutte1993Muscle_Deprecated" and any(p.condition for p in semimem.points)


def test_a_moving_point_axis_without_a_function_is_zero(tmp_path, format3_text):
    start = format3_text.index('<MovingPathPoint name="rect_fem_r-P3">')
    z0, z1 = format3_text.index("<z_location>", start), format3_text.index("</z_coordinate>", start)
    text = format3_text[:z0] + format3_text[z1 + len("</z_coordinate>"):]
    point = next(p for p in explorer.read_osim(_write(tmp_path, text)).muscle("rect_fem_r").points
                 if p.name == "rect_fem_r-P3")
    assert point.moving[2][0] == "knee_angle_r" and point.moving[2][1](np.array(0.3)) == 0.0


@pytest.mark.parametrize("old, new, message", [
    ("<reverse>false</reverse>", "<reverse>true</reverse>", "CustomJoint 'ground_pelvis': a reversed joint (<reverse>true) is not read"),
    ("<parent_body>ground</parent_body>", "", "CustomJoint 'ground_pelvis': missing <parent_body>"),
    ("<location_in_parent>0 0 0</location_in_parent>", "<location_in_parent>0 x 0</location_in_parent>",
     "CustomJoint 'ground_pelvis': <location_in_parent> is not numeric: '0 x 0'"),
    ("<inertia_xx>0.104233092183605</inertia_xx>", "<inertia_xx>inf</inertia_xx>", "Body 'pelvis': <inertia_xx> needs 1 finite numbers"),
    ("<body>pelvis</body>", "<body>nowhere</body>", "PathPoint 'glut_med1_r-P1': unknown body 'nowhere'"),
    ('<OpenSimDocument Version="30000">', '<OpenSimDocument Version="20001">',
     "OpenSimDocument Version='20001': only format 20302+ (OpenSim 2.3 and later) is read; open it in OpenSim 4 and save it again"),
])
def test_a_broken_3x_file_is_refused_in_one_line(tmp_path, format3_text, old, new, message):
    with pytest.raises(ModelError) as e:
        explorer.read_osim(_write(tmp_path, _edited(format3_text, old, new)))
    text = str(e.value)
    assert text.startswith("subject01_3x.osim: ") and message in text and "\n" not in text
