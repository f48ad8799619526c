"""How it is computed: each step's numbers are the Result's own, to the digits shown."""

import math
import re

import numpy as np
import pytest

import explorer
from explorer.analyses import explain
from explorer.dynamics.posture import INITIAL_POSTURE


def _close_to_shown(shown: float, value: float, digits: int):
    """`shown` is `value` rounded to `digits` significant figures (0 shown only for an exact 0)."""
    if value == 0:
        assert shown == 0
        return
    e = math.floor(math.log10(abs(value)))
    assert abs(shown - value) <= 0.5 * 10.0 ** (e - digits + 1) * (1 + 1e-9), (shown, value)


def _markdown_tables(md: str):
    """Each step's table as a list of rows of numbers (first column, the row name, dropped)."""
    tables, cur = [], None
    for line in md.splitlines():
        if line.startswith("| |"):
            cur = []
            tables.append(cur)
        elif line.startswith("|---"):
            continue
        elif line.startswith("| ") and cur is not None:
            cur.append([explain.parse_number(c) for c in line.strip("|").split("|")[1:]])
        else:
            cur = None if not line.startswith("|") else cur
    return tables


def _latex_tables(tex: str):
    tables = []
    for body in re.findall(r"\\hline\n(.*?)\n\\end\{array\}", tex, flags=re.S):
        tables.append([[explain.parse_number(c) for c in row.split("&")[1:]] for row in body.split(" \\\\\n")])
    return tables


@pytest.mark.parametrize("opts", [dict(), dict(welded_foot=True), dict(pivot="T", bilateral=True)],
                         ids=["default", "welded", "T bilateral"])
@pytest.mark.parametrize("muscle", ["soleus_r", "rect_fem_r", "glut_max2_r"])
@pytest.mark.parametrize("digits", [3, 4, 6])
def test_shown_numbers_are_the_api_to_the_shown_digits(gait2354, opts, muscle, digits):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE, [0, -15, 95, -115, -15]], **opts)
    i, m = 1, res.muscles.index(muscle)
    ex = explain.explain(res, muscle, i)
    expected = [
        res.opensim_angles[i][None],
        res.moment_arms[i, m][None],
        res.generalized_forces[i, :, m:m + 1],
        res.mass_matrix[i],  # Eq. 5
        res.joint_potentials[i, :, m:m + 1],  # Eq. 4
        None,  # the anatomical joints: checked in test_joint_accelerations against joint_potentials
        res.com_jacobian[i],  # Eq. 14
        np.array([[res.progression[i, m]], [res.support[i, m]]]),  # Eq. 16
    ]
    n = 3 if opts.get("welded_foot") else 4
    assert res.mass_matrix.shape[1:] == (n, n)
    for tables in (_markdown_tables(explain.to_markdown(ex, digits)), _latex_tables(explain.to_latex(ex, digits))):
        assert len(tables) == len(expected)
        for shown, want in zip(tables, expected):
            if want is None:
                continue
            assert np.shape(shown) == want.shape
            for s, v in zip(np.ravel(shown), np.ravel(want)):
                _close_to_shown(s, float(v), digits)


def test_equation_numbers_and_units(gait2354):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    md = explain.to_markdown(explain.explain(res, "soleus_r"))
    for text in ("(Eq. 5) — kg m²", "(Eq. 4) — rad s⁻² N⁻¹", "(Eq. 14) — m rad⁻¹", "(Eq. 16) — m s⁻² N⁻¹",
                 "(Eqs. 17–20)", "| support (y) |", "| progression (x) |"):
        assert text in md
    tex = explain.to_latex(explain.explain(res, "soleus_r"))
    assert r"\mathrm{kg\,m^2}" in tex and "(Eq. 5)" in tex and "−" not in tex  # no Unicode minus in LaTeX


@pytest.mark.parametrize("v", [0.0, 1.0, -4.50808e-3, 9.99951e-3, 48.5794, -0.033904, 123456.0, 2.06405e-5, -99999.9])
def test_format_and_parse_round_trip(v):
    for digits in (3, 4):
        for text in (explain.format_number(v, digits), explain.format_number_tex(v, digits)):
            _close_to_shown(explain.parse_number(text), v, digits)


def test_unknown_muscle(gait2354):
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    with pytest.raises(ValueError, match="muscle 'biceps'"):
        explain.explain(res, "biceps")


def test_cli_explain(capsys, gait2354):
    from explorer.cli import commands as cli

    args = ["explain", "--muscle", "soleus_r", "--theta1", "0", "--theta2", "90", "--theta3", "-90", "--pelvis-tilt", "0"]
    assert cli.main(args) == 0
    md = capsys.readouterr().out
    res = explorer.evaluate(gait2354, [INITIAL_POSTURE])
    assert md.strip() == explain.to_markdown(explain.explain(res, "soleus_r")).strip()
    assert cli.main(args + ["--latex", "--digits", "3", "--welded-foot"]) == 0
    assert r"\begin{array}" in capsys.readouterr().out
    assert cli.main(args[:2] + ["nope_r"] + args[3:]) == 2
    assert "--muscle 'nope_r': not a right-side muscle" in capsys.readouterr().err
