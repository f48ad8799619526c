"""`python -m explorer`: as a user runs it, in a subprocess."""

import json
import subprocess
import sys

import numpy as np
import pytest

import explorer
from tests.support import ROOT, run_cli


def run(*args, cwd=ROOT):
    return run_cli(*args, cwd=cwd)


def test_evaluate_json_one_posture():
    r = run("evaluate", "--theta1", "-20", "--theta2", "90", "--theta3", "-100", "--pelvis-tilt", "-15", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["muscles"]) == 27 and len(out["rows"]) == 1
    row = out["rows"][0]
    assert row["posture"] == {"theta0": 0.0, "theta1": -20.0, "theta2": 90.0, "theta3": -100.0, "pelvic_tilt": -15.0}
    assert row["opensim_angles"] == {"ankle": 20.0, "knee": -90.0, "hip": 85.0, "lumbar": -15.0, "pelvic_tilt": -15.0}
    assert set(row["moment_arms"]["rect_fem_r"]) == {"hip_flexion_r", "knee_angle_r", "ankle_angle_r", "lumbar_extension"}
    assert len(row["mass_matrix"]) == 4 and len(row["com"]) == 2
    assert row["valid"] and row["out_of_range"] == []
    for key in ("lengths", "support", "progression"):
        assert set(row[key]) == set(out["muscles"])


def test_evaluate_many_postures_with_options(tmp_path):
    f = tmp_path / "p.json"
    f.write_text(json.dumps([[0, 90, -90, 0], [-40, 75, -150, 10], [-10, 95, -60, -30]]))
    r = run("evaluate", "--postures", str(f), "--json", "--welded-foot", "--pivot", "C", "--model", "gait2392")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["rows"]) == 3 and len(out["muscles"]) == 46
    assert len(out["rows"][0]["mass_matrix"]) == 3
    assert out["rows"][1]["valid"] is False  # lumbar flexion 125 deg: computed, flagged


def test_evaluate_table_flags_out_of_range():
    r = run("evaluate", "--theta1", "0", "--theta2", "100", "--theta3", "-60", "--pelvis-tilt", "-30")
    assert r.returncode == 0, r.stderr
    assert "hip 130 (outside the model's range)" in r.stdout


@pytest.mark.parametrize("args, message", [
    (["evaluate", "--theta1", "x", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0"], "'x' is not a number"),
    (["evaluate", "--theta1", "nan", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0"], "not a finite angle"),
    (["evaluate", "--theta1", "inf", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0"], "not a finite angle"),
    (["evaluate", "--theta1", "0", "--theta2", "90"], "missing --theta3, --pelvis-tilt"),
    (["evaluate", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0", "--model", "nope"], "unknown model 'nope'"),
    (["evaluate", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0", "--model", "/no/such.osim"],
     "no such model file"),
    (["evaluate", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0", "--pivot", "Q"], "invalid choice"),
    (["evaluate", "--postures", "/no/such.json"], "no such file"),
    (["grid", "--out", "/tmp/x.txt"], "use a .csv or .parquet"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_input_is_one_line_exit_2(args, message):
    r = run(*args)
    assert r.returncode == 2
    assert message in r.stderr and "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("content, message", [
    ("not json", "not valid JSON"),
    ("[[0, 90, -90]]", "entry 0 is [0, 90, -90]"),
    ('[[0, 90, "a", 0]]', "non-numeric value \"a\""),
    ("[]", "non-empty list"),
    ("[[0, 90, -90, NaN]]", "row 0 pelvic_tilt is nan"),
])
def test_bad_postures_file(tmp_path, content, message):
    f = tmp_path / "bad.json"
    f.write_text(content)
    r = run("evaluate", "--postures", str(f))
    assert r.returncode == 2 and message in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_malformed_model_file(tmp_path):
    f = tmp_path / "broken.osim"
    f.write_text("<OpenSimDocument Version='40000'><Model>")
    r = run("evaluate", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0", "--model", str(f))
    assert r.returncode == 2 and "broken.osim: not well-formed XML" in r.stderr


def test_evaluate_with_capacity_and_strength():
    r = run("evaluate", "--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15", "--json",
            "--capacity", "--strength", "quadriceps=0.6")
    assert r.returncode == 0, r.stderr
    row = json.loads(r.stdout)["rows"][0]
    full = json.loads(run("evaluate", "--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15",
                          "--json", "--capacity").stdout)["rows"][0]
    assert row["capacity"]["support"]["vas_int_r"] == pytest.approx(0.6 * full["capacity"]["support"]["vas_int_r"])
    assert row["capacity"]["support"]["glut_max1_r"] == full["capacity"]["support"]["glut_max1_r"]
    assert len(row["polygon"]) >= 3


def test_compare_and_search():
    r = run("compare", "--a", "-20", "90", "-110", "-20", "--b", "-20", "90", "-110", "-15", "--json")
    assert r.returncode == 0, r.stderr
    rows = {x["muscle"]: x for x in json.loads(r.stdout)["rows"]}
    g = rows["glut_max1_r"]
    assert g["support_change"] == pytest.approx(g["support_b"] - g["support_a"]) and g["support_change_pct"] > 0
    r = run("search", "--muscles", "gluteus maximus", "--quantity", "support", "--top", "3", "--json")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert len(out["postures"]) == 3 and out["scores"] == sorted(out["scores"], reverse=True)
    r = run("search", "--muscles", "nobody")
    assert r.returncode == 2 and r.stderr == "error: --muscles 'nobody': not a muscle or group of this model\n"


@pytest.mark.opensim
def test_check3d_needs_or_uses_opensim():
    r = run("check3d", "--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15", "--json")
    try:
        import opensim  # noqa: F401
    except ImportError:
        assert r.returncode == 2 and "needs OpenSim" in r.stderr
        return
    assert r.returncode == 0, r.stderr
    rows = {x["muscle"]: x for x in json.loads(r.stdout)["rows"]}
    assert rows["vas_int_r"]["support_3d"] > 0 and rows["glut_max3_r"]["support_3d"] > 0


# ---------------------------------------------------------------------------------------------
# Every bad input of issue 7: a one-line error naming the value, exit status 2, no traceback.

POSTURE = ["--theta1", "-20", "--theta2", "90", "--theta3", "-110", "--pelvis-tilt", "-15"]


def one_line_exit_2(r, *messages):
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    for m in messages:
        assert m in r.stderr, r.stderr


def _osim_with(tmp_path, body, tag, value):
    """The bundled gait2354 .osim with one element of one body replaced."""
    import re

    from tests.support import bundled_osim

    text = bundled_osim("gait2354").read_text()
    start = text.index(f'<Body name="{body}">')
    end = text.index("</Body>", start)
    part = re.sub(f"<{tag}>[^<]*</{tag}>", f"<{tag}>{value}</{tag}>", text[start:end], count=1)
    f = tmp_path / "edited.osim"
    f.write_text(text[:start] + part + text[end:])
    return f


def test_negative_body_mass_osim(tmp_path):
    f = _osim_with(tmp_path, "talus_r", "mass", "-1.25")
    r = run("evaluate", *POSTURE, "--model", str(f))
    one_line_exit_2(r, "edited.osim", "Body 'talus_r': mass -1.25 kg, must not be negative")


def test_a_massless_body_is_read_as_opensim_reads_it_but_not_a_massless_link(tmp_path):
    """A body of 0 kg (OpenSim 4.6 loads it: the Soccer Kick model's swivel) adds nothing to its
    link; a link whose bodies are all massless would make the 4-link mass matrix meaningless."""
    model = explorer.read_osim(_osim_with(tmp_path, "talus_r", "mass", "0"))
    res = explorer.evaluate(model, [[0, -20, 90, -110, -15]])
    feet = [model.bodies[b].mass for b in ("calcn_r", "toes_r")]
    assert np.isclose(res.planar.link_mass[0], sum(feet))  # the foot link: calcn and toes only
    assert np.all(np.isfinite(res.task_potentials)) and res.valid.all()
    full = explorer.evaluate(explorer.read_osim(_osim_with(tmp_path, "talus_r", "mass", "0.1")), [[0, -20, 90, -110, -15]])
    assert not np.array_equal(full.mass_matrix, res.mass_matrix)
    r = run("evaluate", *POSTURE, "--model", str(_osim_with(tmp_path, "tibia_r", "mass", "0")))
    one_line_exit_2(r, "the shank link (tibia_r) has no mass: its bodies are all 0 kg")


@pytest.mark.parametrize("inertia, message", [
    ("0.001 0.001 -0.001 0 0 0", "none may be negative"),
    ("0.001 -0.002 0.001 0 0 0", "none may be negative"),
    ("0.001 0.001 nan 0 0 0", "non-finite"),
])
def test_physically_impossible_inertia_osim(tmp_path, inertia, message):
    f = _osim_with(tmp_path, "calcn_r", "inertia", inertia)
    r = run("evaluate", *POSTURE, "--model", str(f))
    one_line_exit_2(r, "edited.osim", "calcn_r", message)


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["bodies"][2].update(mass=0.0), "the shank link (tibia_r) has no mass"),
    (lambda d: d["bodies"][3].update(mass=-2.0), "Body 'talus_r': mass -2 kg, must not be negative"),
    (lambda d: d["bodies"][4].update(inertia=[[1e-4, 0, 0], [0, 2e-4, 0], [0, 0, -1e-3]]), "'calcn_r': inertia principal"),
    (lambda d: d["bodies"][1].update(mass_center=[0, float("nan"), 0]), "Body 'femur_r' mass_center: non-finite"),
    (lambda d: d["coordinates"][0].update(default=float("inf")), "non-finite"),
])
def test_bundled_json_model_is_validated(tmp_path, edit, message):
    from explorer.osim.loading import bundled_path

    d = json.loads(bundled_path("gait2354").read_text())
    edit(d)
    f = tmp_path / "edited.json"
    f.write_text(json.dumps(d))
    r = run("evaluate", *POSTURE, "--model", str(f))
    one_line_exit_2(r, "edited.json", message)


def test_the_bundled_models_pass_validation():
    from explorer.osim.loading import bundled_osim
    from explorer.osim.reader import read_osim
    from explorer.osim.validation import validate

    for name in ("gait2354", "gait2392"):
        validate(explorer.load_model(name))
        read_osim(bundled_osim(name))


@pytest.mark.parametrize("args, message", [
    (["--theta1", "1e308", "--theta2", "1e308", "--theta3", "-110", "--pelvis-tilt", "-15"], "'1e308' is beyond +-720"),
    (["--theta1", "-20", "--theta2", "90", "--theta3", "-721", "--pelvis-tilt", "-15"], "'-721' is beyond +-720"),
    (["--theta1", "-20", "--theta2", "90", "--theta3", "-inf", "--pelvis-tilt", "-15"], "--theta3: '-inf' is not a finite"),
    (["--theta1", "-20", "--theta2", "90", "--theta3", "-nan", "--pelvis-tilt", "-15"], "--theta3: '-nan' is not a finite"),
])
def test_angles_bounded_and_negative_words_read_as_numbers(args, message):
    one_line_exit_2(run("evaluate", *args), message)


def test_negative_exponent_angle_is_a_number():
    r = run("evaluate", "--theta1", "-2e1", "--theta2", "90", "--theta3", "-1.1e2", "--pelvis-tilt", "-15", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["rows"][0]["posture"]["theta3"] == -110.0


def test_huge_angles_in_a_postures_file(tmp_path):
    f = tmp_path / "p.json"
    f.write_text("[[1e308, 1e308, -90, 0]]")
    one_line_exit_2(run("evaluate", "--postures", str(f)), "p.json: row 0 theta1 is 1e+308 deg, beyond +-720")


@pytest.mark.parametrize("value", ["1e308", "-1", "nan", "11"])
def test_strength_factor_bounded(value):
    r = run("evaluate", *POSTURE, "--json", "--strength", f"quadriceps={value}")
    one_line_exit_2(r, "quadriceps")
    assert r.stdout == ""


@pytest.mark.parametrize("args, message", [
    (["bench", "--repeats", "0"], "--repeats: '0': use a number of repetitions greater than 0"),
    (["bench", "--repeats", "-3"], "--repeats: '-3'"),
    (["bench", "--opensim-postures", "0"], "--opensim-postures: '0'"),
    (["grid", "--step", "0", "--out", "g.csv"], "--step: '0'"),
    (["grid", "--step", "-inf", "--out", "g.csv"], "--step: '-inf'"),
    (["grid", "--step", "0.001", "--out", "g.csv"], "grid step 0.001"),
    (["grid", "--workers", "0", "--out", "g.csv"], "--workers: '0'"),
    (["grid", "--chunk", "1.5", "--out", "g.csv"], "--chunk: '1.5' is not a whole number"),
])
def test_bad_numbers_for_bench_and_grid(tmp_path, args, message):
    one_line_exit_2(run(*args, cwd=tmp_path), message)
    assert not (tmp_path / "g.csv").exists()


@pytest.mark.parametrize("args", [
    ["grid", "--out", "/no/such/folder/grid.csv"],
    ["grid", "--out", "/no/such/folder/grid.parquet"],
    ["trial", "assets/trials/synthetic_sit_to_stand.csv", "--out", "/no/such/folder/trial.csv"],
])
def test_out_into_a_missing_folder(args):
    one_line_exit_2(run(*args), "--out /no/such/folder/", "its folder '/no/such/folder' does not exist")


def test_parquet_without_pyarrow_names_the_extra(tmp_path):
    code = ("import sys; sys.modules['pyarrow'] = None; sys.modules['pyarrow.parquet'] = None; "
            "from explorer.cli.commands import main; sys.exit(main(['grid', '--out', 'g.parquet']))")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=120,
                       env={**__import__("os").environ, "PYTHONPATH": str(ROOT)})
    one_line_exit_2(r, "needs pyarrow", "explorer[parquet]")
    assert not (tmp_path / "g.parquet").exists()


def launch(*args):
    return subprocess.run([sys.executable, str(ROOT / "launch.py"), *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)


@pytest.mark.parametrize("args, message", [
    (["--port", "99999"], "--port: 99999 is not a port number (1-65535)"),
    (["--port", "0"], "--port: 0 is not a port number"),
    (["--port", "http"], "--port: 'http' is not a port number"),
    (["--host", "no-such-host.invalid"], "--host: 'no-such-host.invalid' is not a host name"),
    (["--host", "192.0.2.1"], "--host: '192.0.2.1' is not an address of this machine"),  # TEST-NET-1
])
def test_launch_argument_errors(args, message):
    r = launch(*args)
    one_line_exit_2(r, message)
    assert "in use" not in r.stderr


def test_a_path_force_that_is_not_a_muscle_is_noted_and_not_evaluated(tmp_path):
    from explorer.app.panels.model import model_info
    from tests.support import bundled_osim

    assist = ('<PathActuator name="assist"><GeometryPath name="path"><PathPointSet><objects>'
              '<PathPoint name="a1"><socket_parent_frame>/bodyset/pelvis</socket_parent_frame><location>0 0 0</location></PathPoint>'
              '<PathPoint name="a2"><socket_parent_frame>/bodyset/tibia_r</socket_parent_frame><location>0 0 0</location></PathPoint>'
              '</objects></PathPointSet></GeometryPath><optimal_force>300</optimal_force></PathActuator>')
    text = bundled_osim("gait2354").read_text()
    at = text.index("<ForceSet")
    at = text.index("<objects>", at) + len("<objects>")
    f = tmp_path / "assisted.osim"
    f.write_text(text[:at] + assist + text[at:])
    r = run("evaluate", *POSTURE, "--model", str(f), "--json")
    assert r.returncode == 0, r.stderr
    assert r.stderr.strip() == "note: assisted.osim: not muscles, so not shown: PathActuator 'assist'"
    plain = run("evaluate", *POSTURE, "--json")
    assert json.loads(r.stdout) == json.loads(plain.stdout)  # the bundled gait2354's numbers, unchanged by it
    assert "Not muscles, so not shown: PathActuator 'assist'." in model_info(explorer.read_osim(f))
