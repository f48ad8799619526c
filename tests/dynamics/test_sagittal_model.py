"""The 4-link model read off each model's own joints (explorer/sagittal.py): links, the signs of
the sagittal coordinates, and the round trip posture -> coordinates -> forward kinematics ->
the link frames' sagittal angles, for every bundled model."""

import numpy as np
import pytest

import explorer
from explorer.dynamics import posture
from explorer.dynamics import sagittal_model as sagittal
from explorer.errors import ModelError
from explorer.osim.loading import ASSETS
from explorer.paths import kinematics
from tests.support import opensim_or_skip, random_postures

LAI_OSIM = ASSETS / "osim" / "LaiUhlrich2022.osim"


def _model(name):
    try:
        return explorer.load_model(name)
    except ModelError:  # not bundled yet: the original file
        return explorer.read_osim(LAI_OSIM)


@pytest.fixture(scope="module", params=["gait2354", "gait2392", "LaiUhlrich2022"])
def model(request):
    return _model(request.param)


@pytest.fixture(scope="module")
def lai():
    return _model("LaiUhlrich2022")


def _frames_show(model, postures_deg):
    sm = sagittal.sagittal_model(model)
    sk = kinematics.skeleton(model, sm.bodies)
    q = kinematics.default_coordinates(sk, len(postures_deg))
    q[:, [sk.coordinate_index(c) for c in sm.mapping.coordinates]] = np.radians(sagittal.model_coordinates(sm, postures_deg))
    return sagittal.link_angles(sk, kinematics.forward_kinematics(sk, q), sm)


@pytest.mark.parametrize("wide", [False, True])
def test_round_trip_within_one_degree(model, wide):
    p = random_postures(3000, seed=3, wide=wide)
    p[:, 0] = np.random.default_rng(4).uniform(-20, 20, len(p))
    err = np.abs(_frames_show(model, p) - p).max(axis=0)
    assert err.max() < 1.0, err
    assert err[2:].max() < 0.25  # thigh, HAT, pelvis: planar joints, or the walker knee's 0.2 deg
    if sagittal.sagittal_model(model).ankle_reference is None:  # gait2354/2392: the oblique ankle axis alone tilts the foot
        assert 0.4 < err[0] < 0.6 and err[2:].max() < 1e-9


@pytest.mark.parametrize("name", ["gait2354", "gait2392"])
def test_gait_models_keep_equations_17_to_20(name):
    model = explorer.load_model(name)
    sm = sagittal.sagittal_model(model)
    assert sm.mapping == posture.PAPER_MAPPING and sm.ankle_reference is None
    p = random_postures(200, seed=5, wide=True)
    assert np.array_equal(sagittal.model_coordinates(sm, p), posture.opensim_angles(p))
    assert sm.links == (("talus_r", "calcn_r", "toes_r"), ("tibia_r",), ("femur_r",), ("pelvis", "torso"))


def test_laiuhlrich_signs_and_links_come_from_its_joints(lai):
    sm = sagittal.sagittal_model(lai)
    assert sm.mapping.coordinates == posture.OPENSIM_COORDINATES
    assert sm.mapping.signs == (1.0, -1.0, 1.0, 1.0, 1.0)  # knee flexion positive, range 0-140 deg
    assert lai.coordinates["knee_angle_r"].range[0] == 0.0
    assert sm.links[2] == ("femur_r", "patella_r")
    assert set(sm.links[3]) == {"pelvis", "torso", "humerus_r", "ulna_r", "radius_r", "hand_r",
                                "humerus_l", "ulna_l", "radius_l", "hand_l"}
    assert sm.ankle_reference is not None  # the walker knee turns the tibia out of the plane
    seated = sagittal.model_coordinates(sm, np.array([posture.INITIAL_POSTURE]))[0]
    assert seated[1] == pytest.approx(90.0) and seated[2] == pytest.approx(90.0)  # knee +90, hip +90
    assert abs(seated[0]) < 0.2


def test_posture_of_inverts_model_coordinates(model):
    sm = sagittal.sagittal_model(model)
    p = random_postures(500, seed=6, wide=True)
    assert np.abs(sagittal.posture_of(sm, sagittal.model_coordinates(sm, p)) - p).max() < 1e-6


@pytest.mark.opensim
def test_round_trip_in_opensim(lai):
    """The same check on OpenSim's own forward kinematics (a few postures)."""
    osim = opensim_or_skip()
    sm = sagittal.sagittal_model(lai)
    p = random_postures(6, seed=7)
    coords = sagittal.model_coordinates(sm, p)
    m = osim.Model(str(LAI_OSIM))
    state = m.initSystem()
    cs = m.getCoordinateSet()
    roots = ("talus_r", "tibia_r", "femur_r", "torso", "pelvis")
    for row, want in zip(coords, p):
        for name, v in zip(sm.mapping.coordinates, row):
            cs.get(name).setValue(state, float(np.radians(v)), False)
        cs.get("knee_angle_r_beta").setValue(state, float(np.radians(row[1])), False)
        m.realizePosition(state)
        phi = []
        for b in roots:
            r = m.getBodySet().get(b).getTransformInGround(state).R()
            phi.append(np.degrees(np.arctan2(r.get(1, 0), r.get(0, 0))))
        shown = np.array([phi[0], phi[1] - phi[0], phi[2] - phi[1], phi[3] - phi[2], phi[4]])
        assert np.abs((shown - want + 180) % 360 - 180).max() < 1.0


def test_a_model_without_the_links_bodies_is_refused(tmp_path):
    src = (ASSETS / "osim" / "gait2354_simbody.osim").read_text()
    f = tmp_path / "renamed.osim"
    f.write_text(src.replace('"toes_r"', '"toes_right"').replace("/toes_r<", "/toes_right<"))
    with pytest.raises(ModelError, match="toes_r"):
        sagittal.sagittal_model(explorer.read_osim(f))


TRIALS = ASSETS / "trials"


def test_opencap_file_for_laiuhlrich_is_read_with_its_own_signs(lai):
    """A .mot as OpenCap writes it for LaiUhlrich2022 (knee positive, *_beta and arm columns) gives
    the postures of the same trial in gait2354's signs read with gait2354: no manual flip."""
    from explorer.trials import trial

    gait = explorer.load_model("gait2354")
    ours = trial.read_trial(TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot", lai)
    same = trial.read_trial(TRIALS / "opencap_sts_mocap.mot", gait)
    assert np.abs(ours.postures - same.postures[::2]).max() < 1e-4  # the file's 5 decimals
    res = explorer.evaluate(lai, ours.postures[:50])
    assert np.abs(res.opensim_angles[:, 1] - np.loadtxt(TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot", skiprows=7,
                                                         usecols=10)[:50]).max() < 1e-4  # knee_angle_r, positive
    assert (res.opensim_angles[:, 1] > 0).all()


# (A LaiUhlrich2022 file into gait2354 proves its convention and is read with its signs since issue 17:
# tests/trials/test_recording.py.)
@pytest.mark.parametrize("file, model_name, message", [
    ("opencap_sts_mocap.mot", "LaiUhlrich2022", "knee_angle_r is -83 deg \\(median\\), outside its range 0..140"),
    ("subject01_walk1_ik.mot", "LaiUhlrich2022", "knee_angle_r is -17 deg"),
])
def test_a_file_for_another_model_is_refused_in_one_line(file, model_name, message):
    from explorer.errors import InputError
    from explorer.trials import trial

    with pytest.raises(InputError, match=message) as e:
        trial.read_trial(TRIALS / file, explorer.load_model(model_name))
    assert "\n" not in str(e.value) and "does not match model" in str(e.value)


def test_a_file_missing_a_sagittal_coordinate_names_it(tmp_path, lai):
    from explorer.errors import InputError
    from explorer.trials import trial

    src = (TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot").read_text().replace("lumbar_extension", "lumbar_ext")
    f = tmp_path / "renamed.mot"
    f.write_text(src)
    with pytest.raises(InputError, match="missing coordinate column\\(s\\) lumbar_extension; .* no coordinate\\(s\\) lumbar_ext"):
        trial.read_trial(f, lai)


def test_cli_trial_reads_with_the_chosen_model(tmp_path):
    from tests.support import ROOT, run_cli

    out = tmp_path / "t.csv"
    ok = run_cli("trial", TRIALS / "opencap_sts_mocap_LaiUhlrich2022.mot", "--model", "LaiUhlrich2022", "--out", out, cwd=ROOT)
    assert ok.returncode == 0, ok.stderr
    bad = run_cli("trial", TRIALS / "opencap_sts_mocap.mot", "--model", "LaiUhlrich2022", "--out", out, cwd=ROOT)
    assert bad.returncode == 2 and "does not match model" in bad.stderr and "Traceback" not in bad.stderr


def test_cli_evaluate_laiuhlrich_json():
    """The issue's command: knee flexion comes out positive, as the model defines it."""
    import json

    from tests.support import ROOT, run_cli

    out = run_cli("evaluate", "--model", "LaiUhlrich2022", "--theta1", "-20", "--theta2", "90", "--theta3", "-110",
                  "--pelvis-tilt", "-15", "--json", cwd=ROOT)
    assert out.returncode == 0, out.stderr
    row = json.loads(out.stdout)["rows"][0]
    a = row["opensim_angles"]
    assert (a["knee"], a["hip"], a["lumbar"], a["pelvic_tilt"]) == (90.0, 85.0, -25.0, -15.0)
    assert a["ankle"] == pytest.approx(20.0, abs=0.5) and row["valid"]
    assert len(row["support"]) == 40 and row["support"]["vasint_r"] > 0


def test_cached_and_whole_batch_ankles_agree(lai):
    """Small batches go through the per-model cache of solved ankles, large ones are solved whole:
    the same numbers either way (and the same again on a repeat)."""
    sm = sagittal.sagittal_model(lai)
    p = random_postures(1500, seed=12)
    whole = sagittal.model_coordinates(sm, p)
    parts = np.concatenate([sagittal.model_coordinates(sm, p[i:i + 100]) for i in range(0, len(p), 100)])
    assert np.abs(whole - parts).max() < 1e-12
    assert np.array_equal(parts[:100], sagittal.model_coordinates(sm, p[:100]))


def _without(text: str, body: str, joint_tag: str, joint: str) -> str:
    """The .osim text without one <Body> and its joint."""
    import re

    text = re.sub(rf'<Body name="{body}">.*?</Body>', "", text, count=1, flags=re.S)
    text = re.sub(rf'<{joint_tag} name="{joint}">.*?</{joint_tag}>', "", text, count=1, flags=re.S)
    muscles = re.findall(r'<Thelen2003Muscle name="[^"]+">.*?</Thelen2003Muscle>', text, flags=re.S)
    for m in muscles:  # and the muscles on it
        if f"/bodyset/{body}<" in m:
            text = text.replace(m, "")
    return text


def test_a_model_without_a_torso_is_refused_in_one_line(tmp_path):
    """A leg-only model (no trunk above the pelvis): refused, naming the torso (README, Models)."""
    text = (ASSETS / "osim" / "gait2354_simbody.osim").read_text()
    path = tmp_path / "legs.osim"
    path.write_text(_without(text, "torso", "CustomJoint", "back"))
    with pytest.raises(ModelError) as e:
        sagittal.sagittal_model(explorer.read_osim(path))  # the file itself reads
    assert "no body 'torso'" in str(e.value) and "without a torso is not read" in str(e.value) and "\n" not in str(e.value)


def test_a_held_joint_in_the_chain_is_refused_naming_it(tmp_path):
    """An EllipsoidJoint is read at its defaults only: as the knee it is refused."""
    import re

    text = (ASSETS / "osim" / "gait2354_simbody.osim").read_text()
    knee = re.search(r'<CustomJoint name="knee_r">.*?</CustomJoint>', text, flags=re.S).group(0)
    frames = "".join(re.search(rf"<{tag}>.*?</{tag}>", knee, flags=re.S).group(0)
                     for tag in ("socket_parent_frame", "socket_child_frame", "frames"))
    coords = ("<coordinates>" + "".join(f'<Coordinate name="{n}"><default_value>0</default_value><range>-2 2</range></Coordinate>'
                                        for n in ("knee_angle_r", "knee_e2", "knee_e3")) + "</coordinates>")
    ellipsoid = f'<EllipsoidJoint name="knee_r">{frames}{coords}<radii_x_y_z>0.01 0.01 0.01</radii_x_y_z></EllipsoidJoint>'
    path = tmp_path / "ell.osim"
    path.write_text(text.replace(knee, ellipsoid))
    model = explorer.read_osim(path)  # reads (the knee held at its defaults) ...
    with pytest.raises(ModelError) as e:  # ... but the 4-link model needs it to move
        sagittal.sagittal_model(model)
    assert "EllipsoidJoint 'knee_r' gives the knee angle" in str(e.value) and "\n" not in str(e.value)


def test_a_model_standing_on_its_foot_is_refused_saying_so(tmp_path):
    """A chain rooted at a welded foot (Moco's squatToStand_3dof9musc: ground -> calcn_r -> talus_r ->
    tibia_r -> femur_r -> pelvis) has its foot above the leg, not below: refused, naming the root."""
    import re

    text = (ASSETS / "osim" / "gait2354_simbody.osim").read_text()
    subtalar = re.search(r'<CustomJoint name="subtalar_r">.*?</CustomJoint>', text, flags=re.S).group(0)
    assert subtalar.count("<socket_parent>/bodyset/talus_r</socket_parent>") == 1
    path = tmp_path / "standing.osim"
    path.write_text(text.replace(subtalar, subtalar.replace("<socket_parent>/bodyset/talus_r</socket_parent>",
                                                            "<socket_parent>/ground</socket_parent>")))
    with pytest.raises(ModelError) as e:
        sagittal.sagittal_model(explorer.read_osim(path))
    assert str(e.value) == ("3DGaitModel2354 (standing.osim): 'calcn_r' and 'toes_r' must hang below 'talus_r' "
                            "(it is rooted at 'calcn_r': a chain standing on its foot is not read)")
