"""`--generic` on evaluate, trial and grid: the generic model of the subject's family beside it
(analyses.subject), and the `report` command (trials.subject_report, figures.report_pages)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from explorer.analyses.subject import GenericMatch, compare_results, compare_to_generic, generic_model_of
from explorer.errors import InputError

GENERIC_HELP = "also the generic model of this model's family at the same postures: its potentials, the difference and its share"


def add_generic_option(p) -> None:
    p.add_argument("--generic", action="store_true", help=GENERIC_HELP)


def generic_for(model) -> GenericMatch:
    """The family's generic model, or a one-line refusal naming why there is none; its reason on stderr."""
    match = generic_model_of(model)
    if match.model is None:
        raise InputError(f"--generic: {match.reason}")
    print(f"note: {match.reason}", file=sys.stderr)
    return match


def generic_json(match: GenericMatch, cmp) -> dict:
    return {"model": cmp.generic, "family": match.family, "reason": match.reason, "same": match.same,
            "mass_kg": cmp.generic_mass, "subject_mass_kg": cmp.subject_mass}


def evaluate_generic(model, res):
    """(match, GenericComparison) of the evaluated `res` against the family's generic model."""
    match = generic_for(model)
    return match, compare_to_generic(model, match.model, res.postures, res.options, subject_result=res)


def print_generic_table(cmp, i: int) -> None:
    """Posture i beside the generic model, sorted by |support difference|."""
    print(f"beside the generic model {cmp.generic} ({cmp.generic_mass:.2f} kg; this model {cmp.subject_mass:.2f} kg):")
    print(f"{'muscle':14s}{'support':>12s}{'generic':>12s}{'difference':>12s}{'share':>9s}   (support, 1e-3 m s^-2 N^-1;"
          " share = difference / |generic|)")
    d, share = cmp.support_difference[i], cmp.support_share[i]
    for j in np.argsort(-np.abs(d), kind="stable"):
        pct = "       -" if np.isnan(share[j]) else f"{share[j]:+7.1f}%"
        print(f"{cmp.muscles[j]:14s}{1e3 * cmp.subject_support[i, j]:12.4f}{1e3 * cmp.generic_support[i, j]:12.4f}"
              f"{1e3 * d[j]:+12.4f}{pct:>9s}")
    print()


def trial_generic(model, res, options):
    """(match, generic Result at the trial's postures, GenericComparison)."""
    from explorer.dynamics.evaluation import evaluate

    match = generic_for(model)
    res_g = evaluate(match.model, res.postures, options=options, paths=False)
    return match, res_g, compare_results(model, match.model, res, res_g)


def add_table_columns(table, cmp):
    """The trial's per-frame, per-muscle table with the generic's support and progression, the differences
    and shares beside the subject's (rows in the table's frame-major, muscle order)."""
    n, m = cmp.subject_support.shape
    if len(table) != n * m or list(table["muscle"].iloc[:m]) != cmp.muscles:
        raise InputError("--generic: the generic model does not have every muscle of this model")
    for q in ("support", "progression"):
        table[f"{q}_generic"] = getattr(cmp, f"generic_{q}").ravel()
        table[f"{q}_difference"] = getattr(cmp, f"{q}_difference").ravel()
        table[f"{q}_share_pct"] = getattr(cmp, f"{q}_share").ravel()
    return table


def add_report_parser(sub) -> None:
    rp = sub.add_parser("report", help="a subject report of an OpenCap session: the subject, each trial's rises and "
                        "phases, Figure 4 beside the generic model, the paper's two levers at seat-off, what each muscle did "
                        "(forces and contributions over the rises) (PDF or HTML)")
    rp.add_argument("session", type=Path, metavar="DIR", help="an OpenCap session folder or its .zip")
    rp.add_argument("--out", type=Path, required=True, metavar="FILE.pdf|FILE.html")
    rp.add_argument("--pivot", choices=["B", "C", "T"], default="B", help="joint 0 at B (default), heel C or toe T")
    rp.add_argument("--bilateral", action="store_true", help="both legs move together (leg masses doubled)")
    rp.add_argument("--welded-foot", action="store_true", help="no joint 0: a 3-DOF chain on a fixed foot")


def cmd_report(args) -> None:
    from explorer.dynamics.evaluation import Options
    from explorer.figures import report_pages
    from explorer.trials.subject_report import session_report

    out = args.out
    if out.suffix.lower() not in (".pdf", ".html", ".htm"):
        raise InputError(f"--out {out}: use a .pdf or .html file name")
    if not out.parent.is_dir():
        raise InputError(f"--out {out}: its folder {str(out.parent)!r} does not exist")
    rep = session_report(args.session, Options(args.pivot, args.bilateral, args.welded_foot))
    for note in rep.notes:
        print(f"note: {note}", file=sys.stderr)
    for t in rep.trials:
        for note in t.notes:
            print(f"note: {t.file}: {note}", file=sys.stderr)
    print(report_pages.write(rep, out))
