#!/usr/bin/env python
"""The documentation's command-line page, docs/cli.md, written from the parser itself (every subcommand, its
help and options as `--help` prints them) with one example each. tests/test_docs.py checks the committed page
equals this output and that every example parses, so the page cannot drift from the command.

    python scripts/cli_docs.py [--out docs/cli.md]
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from explorer.cli import serve  # noqa: E402
from explorer.cli.parser import build_parser  # noqa: E402

PROG = "explorer"
# One example per subcommand, as a user types it from a checkout (the bundled files are under assets/).
EXAMPLES = {
    "serve": "serve --host 0.0.0.0 --lesson assets/lessons/2_soleus_knee.yaml",
    "evaluate": "evaluate --theta1 -20 --theta2 90 --theta3 -110 --pelvis-tilt -15 --json",
    "compare": "compare --a -20 90 -110 -20 --b -20 90 -110 -15",
    "search": "search --muscles 'gluteus maximus' hamstrings --strength quadriceps=0.6 --top 5",
    "check3d": "check3d --model LaiUhlrich2022 --theta1 -20 --theta2 90 --theta3 -110 --pelvis-tilt -15",
    "grid": "grid --out grid.csv --workers 2",
    "trial": "trial assets/trials/opencap_sts_mocap.mot --phases --figure4 fig4.png",
    "compare-trials": "compare-trials assets/trials/opencap_sts_mocap.mot assets/trials/opencap_sts_video_mono.mot",
    "explain": "explain --muscle soleus_r --theta1 0 --theta2 90 --theta3 -90 --pelvis-tilt 0 --latex",
    "session": "session assets/sessions/OpenCapData_example --json",
    "report": "report assets/sessions/OpenCapData_example --out report.pdf",
    "bench": "bench --repeats 100",
    "contributions": "contributions assets/trials/opencap_sts_mocap.mot --figure contributions.png --out contributions.csv",
}

INTRO = f"""# Command line

`{PROG}` (or `python -m explorer`, from a checkout `python launch.py` for `serve`) has one subcommand per
task. Bad input is one line on stderr and exit status 2, never a traceback; a port in use, status 1.
This page is written from the parser by `scripts/cli_docs.py` and checked against it by the tests, so what
it shows is what `{PROG} SUBCOMMAND --help` prints.

"""

OUTRO = """## Good to know

Every command takes `--model`. `grid` computes and writes `--chunk` postures at a time (default
10,000), so memory does not grow with the grid; `--workers N` uses N processes; on a terminal a
progress bar runs on stderr and a last line gives the rows, the time and the rate. `.parquet`
needs `pip install 'explorer[parquet]'`, and says so if it is missing.

Bad input gets a one-line error naming the file, element or value, and exit status 2, never a
traceback: a missing or malformed file; an unknown model; an unsupported element (a wrap sphere,
ellipsoid or torus, another constraint, joint or function type); a body whose mass is not > 0, or
whose inertia is not symmetric with positive principal moments, or any non-finite number in a
model; a NaN, non-numeric or beyond-±720° angle; a strength factor outside 0–10; a count that is
not positive; `--out` into a missing folder; a trial with no frames, or a trial or GRF whose time
does not increase; a trial missing a coordinate the 4-link posture needs (naming it) or written for another sign
convention that its names and values do not prove; a hostile or malformed session zip (naming the entry); a bad
lesson (naming the file and field). An angle outside a coordinate's range is computed and flagged
(Table 1 reaches 130° hip flexion, gait2354 stops at 120°). A posture past the paper's 90°
lumbar-flexion constraint is computed and marked `valid: false`. A muscle name that is not the model's
gets the nearest names: `--muscle soleus` answers `nearest: soleus_r`.
"""


def subcommands(ap: argparse.ArgumentParser) -> dict[str, tuple[str, argparse.ArgumentParser]]:
    """{name: (one-line help, parser)} in the order the parser lists them; serve's own parser for serve."""
    sub = next(a for a in ap._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in sub._choices_actions}
    out = {}
    for name, p in sub.choices.items():
        out[name] = (helps.get(name, ""), serve.build_parser(f"{PROG} serve") if name == "serve" else p)
    return out


def help_text(p: argparse.ArgumentParser) -> str:
    os.environ["COLUMNS"] = "110"  # the same wrapping wherever it is generated
    return p.format_help().rstrip()


def page() -> str:
    ap = build_parser(PROG)
    blocks = [INTRO.rstrip(), "```text\n" + help_text(ap) + "\n```"]
    for name, (summary, p) in subcommands(ap).items():
        blocks.append(f"## {name}\n\n{summary[0].upper() + summary[1:]}.")
        if name in EXAMPLES:
            blocks.append(f"```bash\n{PROG} {EXAMPLES[name]}\n```")
        blocks.append("```text\n" + help_text(p) + "\n```")
    blocks.append(OUTRO.rstrip())
    return "\n\n".join(blocks) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "cli.md")
    a = ap.parse_args(argv)
    a.out.write_text(page())
    print(a.out)


if __name__ == "__main__":
    main()
