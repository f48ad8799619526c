"""The command line's parser, in process: it names itself as invoked, shows three examples, lists the bundled
models in every --model, and answers a mistyped muscle with the nearest names."""

import argparse

import pytest

from explorer.cli import serve
from explorer.cli.arguments import InputError, check_muscles, invoked_as, nearest_names
from explorer.cli.commands import main
from explorer.cli.parser import EXAMPLES, build_parser
from explorer.osim.loading import BUNDLED


def subparsers(ap):
    for action in ap._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


@pytest.mark.parametrize("argv0, name", [("/usr/local/bin/explorer", "explorer"), ("/x/explorer/__main__.py", "python -m explorer"),
                                         ("launch.py", "python launch.py"), ("", "python -m explorer")])
def test_the_command_names_itself_as_invoked(argv0, name):
    assert invoked_as(argv0) == name


def test_help_shows_three_examples_under_the_name_it_was_invoked_as(capsys):
    with pytest.raises(SystemExit):
        main(["--help"], prog="explorer")
    out = capsys.readouterr().out
    assert out.startswith("usage: explorer ")
    assert len(EXAMPLES) == 3
    for cmd, _ in EXAMPLES:
        assert f"  explorer {cmd}\n" in out
    with pytest.raises(SystemExit):
        main(["serve", "--help"], prog="explorer")
    assert capsys.readouterr().out.startswith("usage: explorer serve ")


def test_every_example_parses():
    ap = build_parser("explorer")
    for cmd, _ in EXAMPLES:
        words = cmd.split()
        if words[0] == "serve":
            serve.build_parser().parse_args(words[1:])
        else:
            assert ap.parse_args(words).command == words[0]


def test_every_model_option_lists_the_bundled_models():
    parsers = {f"explorer {k}": p for k, p in subparsers(build_parser("explorer")).items()}
    parsers["explorer serve"] = serve.build_parser()
    seen = 0
    for name, p in parsers.items():
        for action in p._actions:
            if "--model" in action.option_strings:
                seen += 1
                assert action.help and all(m in action.help for m in BUNDLED), f"{name} --model: {action.help!r}"
    assert seen >= 9


def test_a_mistyped_muscle_gets_the_nearest_names():
    muscles = ["glut_med1_r", "glut_med2_r", "bifemlh_r", "rect_fem_r", "vas_lat_r", "soleus_r", "med_gas_r"]
    assert nearest_names("soleus", muscles)[0] == "soleus_r"
    assert nearest_names("solues", muscles)[0] == "soleus_r"
    assert nearest_names("rectfem_r", muscles)[0] == "rect_fem_r"
    assert nearest_names("zzzz", muscles) == []
    with pytest.raises(InputError, match=r"^--muscles 'solues': not a muscle or group of this model; nearest: soleus_r"):
        check_muscles("--muscles", ["solues"], muscles, {"vasti": ["vas_lat_r"]})
    check_muscles("--muscles", ["vasti", "recfem_r", "soleus_r"], muscles, {"vasti": ["vas_lat_r"]})  # a group, another model's name


def test_explain_with_a_mistyped_muscle_names_the_nearest(capsys):
    assert main(["explain", "--muscle", "soleus", "--theta1", "0", "--theta2", "90", "--theta3", "-90",
                 "--pelvis-tilt", "0"]) == 2
    err = capsys.readouterr().err
    assert err == "error: --muscle 'soleus': not a right-side muscle of 3DGaitModel2354; nearest: soleus_r\n"
