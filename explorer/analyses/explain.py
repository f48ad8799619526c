"""How the number is computed: one muscle's potential at one posture, step by step, with units and the
paper's equation numbers, rendered as Markdown or as LaTeX for slides.

    posture (Eqs. 17-20) -> moment arms r -> R (Eqs. 1, 3) -> M (Eq. 5) -> M^-1 R (Eq. 4)
    -> J (Eq. 14) -> J M^-1 R (Eq. 16): progression (x) and support (y)

Every value shown is the Result's own array (nothing is recomputed here), rounded to `digits`
significant figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from explorer.analyses import joint_accelerations as ja
from explorer.dynamics.posture import OPENSIM_COLUMNS

DIGITS = 4
_SUP = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")
_THETAS = ("θ0", "θ1", "θ2", "θ3")


@dataclass(frozen=True)
class Step:
    title: str
    equation: str  # the paper's equation number(s), e.g. "Eq. 5"
    formula: str  # plain text (Unicode)
    formula_tex: str
    unit: str  # Unicode
    unit_tex: str
    values: np.ndarray  # (rows, cols)
    rows: tuple[str, ...]
    cols: tuple[str, ...]
    note: str = ""


@dataclass(frozen=True)
class Explanation:
    muscle: str
    heading: str
    steps: tuple[Step, ...]


def explain(res, muscle: str, i: int = 0) -> Explanation:
    """The steps from posture to potential for `muscle` at posture i of a Result."""
    if muscle not in res.muscles:
        raise ValueError(f"muscle {muscle!r}: not in this model's right-side muscles")
    m = res.muscles.index(muscle)
    o = res.options
    free = res.planar.free_joints
    th = tuple(_THETAS[j] for j in free)
    p = res.postures[i]
    heading = (f"{muscle} at θ0..θ3 = ({', '.join(f'{v:g}' for v in p[:4])})°, pelvic tilt {p[4]:g}°; "
               f"pivot {o.pivot}{', bilateral' if o.bilateral else ''}{', welded foot' if o.welded_foot else ''}")
    jp = res.joint_potentials[i, :, m:m + 1]
    acc = ja.joint_accelerations(jp[None])[0]
    steps = (
        Step("Posture: the 2D angles as OpenSim coordinates", "Eqs. 17–20",
             "ankle = −θ1, knee = −θ2, hip = θ2 + θ1 + θ0 − tilt, lumbar = hip + θ3",
             r"q_\mathrm{ankle} = -\theta_1,\ q_\mathrm{knee} = -\theta_2,\ "
             r"q_\mathrm{hip} = \theta_2 + \theta_1 + \theta_0 - \theta_\mathrm{pelvis},\ "
             r"q_\mathrm{lumbar} = q_\mathrm{hip} + \theta_3",
             "°", r"^\circ", res.opensim_angles[i][None], ("q",),
             tuple(c.replace("_", " ") for c in OPENSIM_COLUMNS)),
        Step("Moment arms about the OpenSim coordinates", "", "r = −∂ℓ/∂q", r"r = -\partial\ell/\partial q",
             "m", r"\mathrm{m}", res.moment_arms[i, m][None], ("r",), ("hip", "knee", "ankle", "lumbar"),
             "a positive arm turns the coordinate its positive way: hip flexion, knee extension, ankle dorsiflexion"),
        Step("Generalised force per newton, the column of R", "Eqs. 1, 3",
             f"R = ({'' if o.welded_foot else '0, '}−r_ankle, −r_knee, −r_hip)",
             "R = (" + ("" if o.welded_foot else r"0,\ ") + r"-r_\mathrm{ankle},\ -r_\mathrm{knee},\ -r_\mathrm{hip})^T",
             "N m N⁻¹", r"\mathrm{N\,m\,N^{-1}}", res.generalized_forces[i, :, m:m + 1], th, ("R",),
             "the HAT is rigid: the torque is an internal pair between the links a joint connects"),
        Step("Mass matrix", "Eq. 5", "M = Σᵢ mᵢ J_vᵢᵀ J_vᵢ + J_ωᵢᵀ ᶜIᵢ J_ωᵢ",
             r"M = \sum_i m_i J_{v_i}^T J_{v_i} + J_{\omega_i}^T\,{}^cI_i\,J_{\omega_i}",
             "kg m²", r"\mathrm{kg\,m^2}", res.mass_matrix[i], th, th),
        Step("Potential to accelerate each joint angle", "Eq. 4", "θ̈ = M⁻¹ R", r"\ddot\theta = M^{-1}R",
             "rad s⁻² N⁻¹", r"\mathrm{rad\,s^{-2}\,N^{-1}}", jp, th, ("M⁻¹R",)),
        Step("The same at the anatomical joints", "Eqs. 17–20, differentiated",
             "ankle'' = −θ̈1, knee'' = −θ̈2, hip'' = −θ̈3 (lumbar held: the HAT is rigid)",
             r"\ddot q_\mathrm{ankle} = -\ddot\theta_1,\ \ddot q_\mathrm{knee} = -\ddot\theta_2,\ "
             r"\ddot q_\mathrm{hip} = -\ddot\theta_3",
             "rad s⁻² N⁻¹", r"\mathrm{rad\,s^{-2}\,N^{-1}}", acc.T, ("q̈",), ja.JOINTS,
             "positive: ankle dorsiflexion, knee extension, hip flexion"),
        Step("COM Jacobian", "Eq. 14", "Ẋ = J θ̇", r"\dot X = J\dot\theta", "m rad⁻¹", r"\mathrm{m\,rad^{-1}}",
             res.com_jacobian[i], ("x (anterior)", "y (up)"), th),
        Step("COM acceleration per newton: the potentials", "Eq. 16", "Ẍ = J M⁻¹ R (static: θ̇ = 0)",
             r"\ddot X = J M^{-1} R\quad(\dot\theta = 0)", "m s⁻² N⁻¹", r"\mathrm{m\,s^{-2}\,N^{-1}}",
             res.task_potentials[i, :, m:m + 1], ("progression (x)", "support (y)"), ("J M⁻¹R",)),
    )
    return Explanation(muscle, heading, steps)


# ------------------------------------------------------------ numbers
def _split(v: float, digits: int) -> tuple[str, int]:
    """v -> (mantissa text, power of ten), the power 0 unless |v| < 0.01 or >= 10^4."""
    if v == 0 or not math.isfinite(v):
        return ("0" if v == 0 else str(v)), 0
    e = math.floor(math.log10(abs(v)))
    if -2 <= e < 4:
        return f"{v:.{max(digits - 1 - e, 0)}f}", 0
    mant = v / 10.0 ** e
    if round(abs(mant), digits - 1) >= 10:
        mant, e = mant / 10, e + 1
    return f"{mant:.{digits - 1}f}", e


def format_number(v: float, digits: int = DIGITS) -> str:
    """Unicode: 4 significant figures, −4.508×10⁻³."""
    mant, e = _split(float(v), digits)
    mant = mant.replace("-", "\u2212")
    return mant if e == 0 else f"{mant}×10{str(e).translate(_SUP)}"


def format_number_tex(v: float, digits: int = DIGITS) -> str:
    mant, e = _split(float(v), digits)
    return mant if e == 0 else rf"{mant}\times10^{{{e}}}"


def parse_number(text: str) -> float:
    """The inverse of `format_number` and `format_number_tex` (for tests and copy-paste)."""
    t = text.strip().replace("\u2212", "-").replace("\u207b", "-")
    for tex in (r"\times10^{", "}"):
        t = t.replace(tex, "×10" if tex.startswith("\\") else "")
    if "×10" not in t:
        return float(t)
    mant, exp = t.split("×10")
    digits = exp.translate(str.maketrans("\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079",
                                         "0123456789"))
    return float(mant) * 10.0 ** int(digits)


# ------------------------------------------------------------ rendering
def to_markdown(ex: Explanation, digits: int = DIGITS) -> str:
    out = [f"## How it is computed: {ex.heading}", ""]
    for k, s in enumerate(ex.steps, 1):
        eq = f" ({s.equation})" if s.equation else ""
        out += [f"**{k}. {s.title}**{eq} — {s.unit}", "", f"`{s.formula}`", ""]
        out.append("| | " + " | ".join(s.cols) + " |")
        out.append("|---" * (len(s.cols) + 1) + "|")
        for name, row in zip(s.rows, s.values):
            out.append(f"| {name} | " + " | ".join(format_number(v, digits) for v in row) + " |")
        if s.note:
            out += ["", f"*{s.note}*"]
        out.append("")
    return "\n".join(out)


def _tex_label(text: str) -> str:
    """A row or column label: math where it has symbols (θ0, M⁻¹R, q̈), upright text otherwise."""
    math_text = text
    for a, b in ((" ", r"\,"), ("θ", r"\theta_"), ("⁻¹", "^{-1}"), ("q̈", r"\ddot{q}")):
        math_text = math_text.replace(a, b)
    if any(c in text for c in "θ⁻̈") or text in ("q", "r", "R"):
        return math_text
    return rf"\text{{{text.replace('_', chr(92) + '_')}}}"


def to_latex(ex: Explanation, digits: int = DIGITS) -> str:
    """Body text for a LaTeX document or a Beamer frame (needs amsmath)."""
    heading = ex.heading.replace("_", r"\_").replace("θ", r"$\theta$").replace("°", r"$^\circ$")
    out = [rf"\paragraph{{How it is computed: {heading}}}", ""]
    for k, s in enumerate(ex.steps, 1):
        eq = f" ({s.equation.replace('–', '--')})" if s.equation else ""
        out.append(rf"\noindent {k}. {s.title}{eq}: ${s.formula_tex}$")
        spec = "r" * (len(s.cols) + 1)
        header = " & ".join(_tex_label(c) for c in s.cols)
        body = [" & ".join([_tex_label(n)] + [format_number_tex(v, digits) for v in row]) for n, row in zip(s.rows, s.values)]
        out += [r"\[", rf"\begin{{array}}{{{spec}}}", rf" & {header} \\ \hline",
                " \\\\\n".join(body), r"\end{array}\ " + s.unit_tex, r"\]", ""]
    return "\n".join(out)
