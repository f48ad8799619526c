"""The command line's parser: every subcommand and its options."""

from __future__ import annotations

import argparse
from pathlib import Path

from explorer.cli.arguments import _add_model_options, _add_strength_option, _angle, _Parser, _positive, model_help
from explorer.cli.contribution_commands import add_parser as add_contributions_parser
from explorer.cli.generic import add_generic_option, add_report_parser
from explorer.cli.session import add_parser as add_session_parser

# `explorer --help`'s examples: one for each of the three uses (explore, what-if, slides).
EXAMPLES = (
    ("serve", "the explorer in the browser, at http://127.0.0.1:8080"),
    ("compare --a 0 90 -90 0 --b 0 90 -90 -10", "what-if: every muscle at posture A against posture B"),
    ("explain --muscle soleus_r --theta1 0 --theta2 90 --theta3 -90 --pelvis-tilt 0 --latex",
     "for a slide: one muscle's potential, step by step, in LaTeX"),
)


def examples_text(prog: str) -> str:
    return "examples:\n" + "\n".join(f"  {prog} {cmd}\n      {what}" for cmd, what in EXAMPLES)


def build_parser(prog: str = "python -m explorer") -> argparse.ArgumentParser:
    ap = _Parser(prog=prog, description="Muscle potentials of the 4-link sit-to-stand model.", epilog=examples_text(prog),
                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    ev = sub.add_parser("evaluate", help="potentials at one or many postures")
    for name in ("theta1", "theta2", "theta3"):
        ev.add_argument(f"--{name}", type=_angle, metavar="DEG")
    ev.add_argument("--theta0", type=_angle, default=0.0, metavar="DEG", help="foot angle (default 0, foot flat)")
    ev.add_argument("--pelvis-tilt", type=_angle, metavar="DEG", help="pelvic tilt, positive = posterior")
    ev.add_argument("--postures", type=Path, metavar="FILE.json", help="a JSON list of [theta1, theta2, theta3, pelvic_tilt]")
    ev.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ev.add_argument("--capacity", action="store_true", help="also each muscle's maximum contribution (m s^-2) and the polygon")
    _add_strength_option(ev)
    _add_model_options(ev)
    add_generic_option(ev)

    cp = sub.add_parser("compare", help="posture A against posture B: every muscle's change in potential and capacity")
    cp.add_argument("--a", type=_angle, nargs=4, required=True, metavar=("T1", "T2", "T3", "TILT"))
    cp.add_argument("--b", type=_angle, nargs=4, required=True, metavar=("T1", "T2", "T3", "TILT"))
    cp.add_argument("--json", action="store_true")
    _add_strength_option(cp)
    _add_model_options(cp)

    se = sub.add_parser("search", help="the grid postures that maximise a muscle group's support (capacity)")
    se.add_argument("--muscles", nargs="+", required=True, metavar="NAME", help="muscles or groups, e.g. 'gluteus maximus'")
    se.add_argument("--quantity", default="support capacity", help="support | progression | support capacity | progression capacity")
    se.add_argument("--top", type=int, default=10)
    se.add_argument("--json", action="store_true")
    _add_strength_option(se)
    _add_model_options(se)

    c3 = sub.add_parser("check3d", help="the 2D potentials beside the full 3D OpenSim model's (needs opensim)")
    for name in ("theta1", "theta2", "theta3"):
        c3.add_argument(f"--{name}", type=_angle, required=True, metavar="DEG")
    c3.add_argument("--pelvis-tilt", type=_angle, required=True, metavar="DEG")
    c3.add_argument("--model", default=None, help=model_help())
    c3.add_argument("--json", action="store_true")

    gr = sub.add_parser("grid", help="the momentum-transfer grid (9,025 postures at 5 deg) to CSV or Parquet, streamed")
    gr.add_argument("--out", type=Path, required=True, metavar="FILE.csv|FILE.parquet")
    gr.add_argument("--step", type=_positive(float, "degrees"), default=5.0, metavar="DEG",
                    help="grid step over Table 1's box (default 5; 1 gives about 3.9 million postures)")
    gr.add_argument("--chunk", type=_positive(int, "postures"), default=10_000, metavar="N",
                    help="box postures per chunk (memory scales with it; default 10000)")
    gr.add_argument("--workers", type=_positive(int, "processes"), default=1, metavar="N",
                    help="worker processes (default 1)")
    _add_model_options(gr)
    add_generic_option(gr)

    tr = sub.add_parser("trial", help="a trial frame by frame: potentials, sit-to-stand repetitions and phases, Figure 4")
    tr.add_argument("file", type=Path, metavar="FILE", help=".mot/.sto coordinates or .csv of sagittal angles")
    tr.add_argument("--out", type=Path, metavar="FILE.csv", help="potentials per frame and muscle, with repetition, phase, chair contact")
    tr.add_argument("--phases", action="store_true", help="print the repetitions and their phase events")
    tr.add_argument("--json", action="store_true", help="with --phases: print JSON")
    tr.add_argument("--figure4", type=Path, action="append", default=[], metavar="FILE.png|svg|csv",
                    help="Figure 4, mean +- SD over the repetitions (repeatable)")
    tr.add_argument("--window", choices=["rise", "momentum transfer"], default="rise", help="Figure 4's 0-100 %% span")
    tr.add_argument("--muscles", nargs="+", metavar="NAME", help="Figure 4's muscles or groups (default: rectus femoris, "
                    "gluteus maximus, biceps femoris LH, vasti, soleus)")
    tr.add_argument("--grf", type=Path, metavar="GRF.mot", help="ground reaction forces: mark right-foot stance frames")
    tr.add_argument("--threshold", type=float, default=20.0, metavar="N", help="vertical force for stance (default 20 N)")
    _add_model_options(tr)
    add_generic_option(tr)

    ct = sub.add_parser("compare-trials", help="two recordings of the same movement: potentials over momentum transfer")
    ct.add_argument("a", type=Path, metavar="A", help="the reference recording (e.g. motion capture)")
    ct.add_argument("b", type=Path, metavar="B", help="the recording compared with it (e.g. smartphone video)")
    ct.add_argument("--json", action="store_true")
    ct.add_argument("--figure4", type=Path, metavar="FILE.png|svg|csv", help="Figure 4 of both recordings overlaid")
    ct.add_argument("--window", choices=["rise", "momentum transfer"], default="rise", help="the overlay's 0-100 %% span")
    _add_model_options(ct)

    ex = sub.add_parser("explain", help="how one muscle's potential is computed at a posture, step by step, "
                        "with units and the paper's equations (Markdown, or LaTeX for slides)")
    ex.add_argument("--muscle", required=True, help="e.g. soleus_r")
    for name in ("theta1", "theta2", "theta3"):
        ex.add_argument(f"--{name}", type=_angle, required=True, metavar="DEG")
    ex.add_argument("--theta0", type=_angle, default=0.0, metavar="DEG", help="foot angle (default 0, foot flat)")
    ex.add_argument("--pelvis-tilt", type=_angle, required=True, metavar="DEG", help="pelvic tilt, positive = posterior")
    ex.add_argument("--latex", action="store_true", help="LaTeX (amsmath) instead of Markdown")
    ex.add_argument("--digits", type=int, choices=range(2, 10), default=4, metavar="2..9", help="significant figures (default 4)")
    _add_model_options(ex)

    add_contributions_parser(sub)

    sub.add_parser("serve", add_help=False, help="the explorer in the browser (explorer serve --help for its options)")
    add_session_parser(sub)
    add_report_parser(sub)

    be = sub.add_parser("bench", help="time one posture, the whole grid, and OpenSim doing the same")
    be.add_argument("--repeats", type=_positive(int, "repetitions"), default=200,
                    help="single-posture repetitions (median reported)")
    be.add_argument("--opensim-postures", type=_positive(int, "postures"), default=300,
                    help="grid postures OpenSim is timed on")
    be.add_argument("--model", default=None, help=model_help())
    return ap
