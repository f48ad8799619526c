"""A subject report (trials.subject_report) drawn: a PDF of A4 pages (matplotlib PdfPages: the subject,
then per sit-to-stand trial its page and its contributions page, figures.report_contributions) or one
HTML file (the same sections, figures inline as SVG).
Type is at least 8 pt on the page, so the printed pages read."""

from __future__ import annotations

import html
import io
from pathlib import Path

import numpy as np

from explorer.errors import InputError
from explorer.figures import report_contributions as rc
from explorer.trials.subject_report import SubjectReport, TrialReport, lever_rows

A4 = (8.27, 11.69)  # inches
COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b")
EVENT_LABELS = ("onset", "seat-off", "MT end", "standing")
SCALE = 1e3  # potentials shown in 10^-3 m s^-2 N^-1
UNIT = "10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9"


def _f(v, fmt="{:.1f}", none="\u2013"):
    return none if v is None or (isinstance(v, float) and not np.isfinite(v)) else fmt.format(v)


def subject_lines(rep: SubjectReport) -> list[tuple[str, str]]:
    """(label, value) rows describing the subject."""
    meta = f" (session metadata: {rep.metadata_mass_kg:g} kg)" if rep.metadata_mass_kg is not None else ""
    rows = [("Session", rep.session), ("Model", f"{rep.model_file} ({rep.model_name})"),
            ("Mass", f"{rep.mass_kg:.2f} kg, the model's total{meta}"),
            ("Height", _f(rep.height_m, "{:.2f} m", "not given"))]
    g = rep.generic
    if g.model is not None:
        rows.append(("Generic model", f"{g.family}, {rep.generic_mass_kg:.2f} kg" + (" (this is it)" if g.same else "")))
    else:
        rows.append(("Generic model", "none: " + g.reason))
    o = rep.options
    rows.append(("Options", f"pivot {o.pivot}, {'bilateral' if o.bilateral else 'one leg'}, "
                 f"{'welded foot' if o.welded_foot else 'foot free'}"))
    rows += [("Note", n) for n in rep.notes]
    return rows


TRIAL_HEAD = ["file", "frames", "rate (Hz)", "sit-to-stand", "rises", "contributions"]


def trial_summary_rows(rep: SubjectReport) -> list[list[str]]:
    return [[t.file, str(t.frames), _f(t.rate_hz, "{:.4g}"), "yes" if t.sit_to_stand else "no",
             str(len(t.rises)), "yes" if t.contributions is not None else f"none: {t.contributions_note}"]
            for t in rep.trials]


def rise_rows(t: TrialReport) -> list[list[str]]:
    return [[str(k)] + [f"{v:.2f}" for v in row] + [f"{row[2] - row[1]:.2f}"] for k, row in enumerate(t.rises, 1)]


def lever_table(t: TrialReport, generic: bool) -> tuple[list[str], list[list[str]]]:
    head = ["muscle", "support", "feet 5 cm posterior", "Table 2", "pelvis 5\u00b0 anterior", "Table 2"]
    if generic:
        head += ["generic", "generic: feet", "generic: pelvis"]
    rows = []
    for r in lever_rows(t):
        row = [r["muscle"], f"{r['support'] * SCALE:+.3f}",
               f"{r['feet_change'] * SCALE:+.3f} ({_f(r['feet_pct'], '{:+.0f} %')})", r["paper_feet"] or "",
               f"{r['tilt_change'] * SCALE:+.3f} ({_f(r['tilt_pct'], '{:+.0f} %')})", r["paper_tilt"] or ""]
        if generic and "generic_support" in r:
            row += [f"{r['generic_support'] * SCALE:+.3f}", f"{r['generic_feet_change'] * SCALE:+.3f}",
                    f"{r['generic_tilt_change'] * SCALE:+.3f}"]
        rows.append(row)
    return head, rows


def _draw_figure4(axs, t: TrialReport, generic_label: str | None):
    fig4, gen = t.figure4, t.figure4_generic
    x = fig4.percent
    contact = fig4.chair_contact.any(axis=0)
    for q, (ax, name) in enumerate(zip(axs, ("Support", "Progression"))):
        if contact.any():
            ax.axvspan(0, x[np.flatnonzero(contact)[-1]], color="#999", alpha=0.18, lw=0)
        for c, label in enumerate(fig4.labels):
            col = COLORS[c % len(COLORS)]
            m, s = fig4.mean[q, c] * SCALE, fig4.sd[q, c] * SCALE
            ax.plot(x, m, color=col, lw=1.6, label=label if q == 0 else None)
            if np.isfinite(s).all():
                ax.fill_between(x, m - s, m + s, color=col, alpha=0.15, lw=0)
            if gen is not None:
                ax.plot(x, gen.mean[q, c] * SCALE, color=col, lw=1.2, ls="--")
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel(f"{name} ({UNIT})", fontsize=8.5)
        ax.tick_params(labelsize=8)
        ax.grid(alpha=0.3)
        ax.set_xlim(0, 100)
    axs[1].set_xlabel(f"% of the rise, onset to standing (mean \u00b1 SD of {len(fig4.curves)} rises; grey: chair "
                      "contact possible)", fontsize=8.5)
    handles, labels = axs[0].get_legend_handles_labels()
    if gen is not None:
        from matplotlib.lines import Line2D

        handles += [Line2D([], [], color="k", lw=1.6), Line2D([], [], color="k", lw=1.2, ls="--")]
        labels += ["subject", f"generic ({generic_label})"]
    axs[0].legend(handles, labels, fontsize=8, ncol=4, loc="lower left", bbox_to_anchor=(0, 1.02), frameon=False)


def _table(fig, top, head, rows, left=0.07, width=0.86, widths=None, size=8.5, row_h=0.024) -> float:
    """A table whose top edge is at `top` (figure fraction); returns its bottom edge."""
    h = row_h * (len(rows) + (1 if head else 0))
    ax = fig.add_axes((left, top - h, width, h))
    ax.axis("off")
    if rows:
        tab = ax.table(cellText=rows, colLabels=head or None, loc="upper left", cellLoc="center", colWidths=widths,
                       bbox=(0, 0, 1, 1))
        tab.auto_set_font_size(False)
        tab.set_fontsize(size)
        for (r, c), cell in tab.get_celld().items():
            cell.set_linewidth(0.4)
            if head and r == 0:
                cell.set_facecolor("#eeeeee")
            if c == 0:
                cell.set_text_props(ha="left")
                cell.PAD = 0.03
    return top - h


def _text(fig, y, s, size=9, **kw) -> float:
    """Text from `y` down; returns the y below it."""
    fig.text(0.07, y, s, fontsize=size, va="top", **kw)
    return y - (s.count("\n") + 1) * size * 1.5 / 72 / A4[1]


def scaling_rows(rep: SubjectReport) -> list[list[str]]:
    """Each lever muscle's support at seat-off, subject against generic, over every rise of every trial."""
    pairs = [(t.levers, t.levers_generic) for t in rep.trials if t.levers is not None and t.levers_generic is not None]
    if not pairs:
        return []
    s = np.concatenate([a.base for a, _ in pairs])
    g = np.concatenate([b.base for _, b in pairs])
    rows = []
    for c, label in enumerate(pairs[0][0].labels):
        ms, mg = s[:, c].mean(), g[:, c].mean()
        rows.append([label, f"{ms * SCALE:+.3f}", f"{mg * SCALE:+.3f}", f"{(ms - mg) * SCALE:+.3f}",
                     _f(100 * (ms - mg) / abs(mg) if abs(mg) > 1e-9 else None, "{:+.1f} %")])
    return rows


def _summary_page(rep: SubjectReport):
    from matplotlib.figure import Figure

    fig = Figure(figsize=A4)
    y = _text(fig, 0.95, f"Subject report: {rep.session}", 16, weight="bold") - 0.01
    y = _table(fig, y, [], [[a, b] for a, b in subject_lines(rep)], widths=[0.2, 0.8], size=9) - 0.03
    y = _text(fig, y, "Trials", 12, weight="bold")
    y = _table(fig, y, TRIAL_HEAD, trial_summary_rows(rep), widths=[0.24, 0.1, 0.11, 0.13, 0.08, 0.34], size=9) - 0.03
    rows = scaling_rows(rep)
    if rows:
        n = sum(len(t.rises) for t in rep.trials)
        y = _text(fig, y, f"Subject and generic model at the seat-off postures ({n} rises)",
                  12, weight="bold")
        y = _text(fig, y, f"Support potential, {UNIT}; share = difference / |generic|.", 8.5)
        y = _table(fig, y, ["muscle", "subject", "generic", "difference", "share"], rows,
                   widths=[0.32, 0.17, 0.17, 0.17, 0.17], size=9) - 0.03
    y = _text(fig, y, "How to read it", 12, weight="bold")
    _text(fig, y, "\n".join(_about(rep)), 9, linespacing=1.5)
    return fig


def _about(rep: SubjectReport) -> list[str]:
    return [
        "Potentials: the COM acceleration per newton of muscle force (the paper's J M\u207b\u00b9 R), right leg,",
        "4-link sagittal model built from the subject's own model; support = vertical, progression = horizontal.",
        "Figure 4: subject solid (mean \u00b1 SD over the rises), generic model dashed at the same postures.",
        "Levers at each rise's seat-off posture (mean over the rises): feet 5 cm more posterior relative to",
        "the whole-body COM with the hip at its height and the trunk and pelvis as they were; pelvis 5\u00b0",
        "more anterior with the body held (the paper's Figure 3). Change in 10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9 and in % of",
        "the support at seat-off. Before seat-off the chair may carry weight: the potentials assume it does not.",
        "Contributions (the page after each trial's): what each muscle did from seat-off to standing, its force by",
        "static optimization on the same chain times its potential, m s\u207b\u00b2; reserves and closure beside them.",
    ]


def _trial_page(rep: SubjectReport, t: TrialReport):
    from matplotlib.figure import Figure

    fig = Figure(figsize=A4)
    y = _text(fig, 0.965, f"{t.file}: {len(t.rises)} rises", 14, weight="bold")
    y = _text(fig, y, f"{t.frames} frames at {t.rate_hz:.4g} Hz. Phase events (s), Schenkman et al. 1990; "
              "MT: momentum transfer, seat-off to peak dorsiflexion.", 8.5) - 0.005
    y = _table(fig, y, ["rise"] + list(EVENT_LABELS) + ["MT duration"], rise_rows(t), size=8.5)
    y -= 0.06
    axs = [fig.add_axes((0.12, y - 0.2, 0.83, 0.2)), fig.add_axes((0.12, y - 0.43, 0.83, 0.2))]
    axs[1].sharex(axs[0])
    axs[0].tick_params(labelbottom=False)
    _draw_figure4(axs, t, rep.generic.family)
    y -= 0.49
    n = len(t.rises)
    y = _text(fig, y, f"The paper's two levers at this subject's seat-off postures (mean of {n} rises)", 11,
              weight="bold")
    y = _text(fig, y, f"Support and its change, {UNIT}; in brackets % of |support|. Table 2: the paper's prediction "
              "(support more, less or neutral).", 8.5) - 0.005
    head, rows = lever_table(t, t.levers_generic is not None)
    widths = [0.17, 0.08, 0.15, 0.07, 0.15, 0.07] + ([0.08, 0.11, 0.12] if len(head) > 6 else [])
    _table(fig, y, head, rows, left=0.04, width=0.92, widths=widths, size=8)
    return fig


def write_pdf(rep: SubjectReport, path: str | Path) -> int:
    """Write the report as a PDF; returns the number of pages."""
    from matplotlib.backends.backend_pdf import PdfPages

    pages = [_summary_page(rep)]
    for t in rep.trials:
        if t.figure4 is not None:
            pages.append(_trial_page(rep, t))
        if t.contributions is not None:
            pages.append(rc.page(rep, t, _text, _table))
    with PdfPages(path, metadata={"Title": f"Subject report: {rep.session}"}) as pdf:
        for fig in pages:
            pdf.savefig(fig)
    return len(pages)


def _html_table(head, rows) -> str:
    h = "".join(f"<th>{html.escape(c)}</th>" for c in head)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{h}</tr></thead><tbody>{body}</tbody></table>"


def _svg(t: TrialReport, label) -> str:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 6.0))
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 1, sharex=True)
    _draw_figure4(axs, t, label)
    fig.subplots_adjust(top=0.86, left=0.12, right=0.97, bottom=0.1)
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    s = buf.getvalue()
    return s[s.index("<svg"):]


def write_html(rep: SubjectReport, path: str | Path) -> None:
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>Subject report: {html.escape(rep.session)}</title>",
             "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}table{border-collapse:collapse;"
             "margin:.5em 0}td,th{border:1px solid #bbb;padding:.2em .6em;text-align:right}td:first-child{text-align:left}"
             "section{page-break-after:always}</style></head><body>",
             f"<section id='subject'><h1>Subject report: {html.escape(rep.session)}</h1>",
             _html_table(["", ""], subject_lines(rep)), "<h2>Trials</h2>",
             _html_table(TRIAL_HEAD, trial_summary_rows(rep)),
             *(["<h2>The subject against the generic model at its seat-off postures</h2>",
                _html_table(["muscle", "subject", "generic", "difference", "share"], scaling_rows(rep))]
               if scaling_rows(rep) else []),
             "<p>" + html.escape(" ".join(_about(rep))) + "</p></section>"]
    for t in rep.trials:
        if t.figure4 is None:
            continue
        parts += [f"<section class='trial' id='{html.escape(t.name)}'><h2>{html.escape(t.file)}: {len(t.rises)} rises</h2>",
                  _html_table(["rise"] + list(EVENT_LABELS) + ["MT duration"], rise_rows(t)),
                  "<h3>Figure 4, subject and generic model</h3>", _svg(t, rep.generic.family),
                  f"<h3>The paper's two levers at the seat-off postures ({UNIT})</h3>",
                  _html_table(*lever_table(t, t.levers_generic is not None)), "</section>"]
        if t.contributions is not None:
            parts.append(rc.section(rep, t, _html_table))
    Path(path).write_text("".join(parts) + "</body></html>", encoding="utf-8")


def write(rep: SubjectReport, path: str | Path) -> str:
    """Write .pdf or .html by the name's suffix; returns a one-line summary."""
    path = Path(path)
    if path.suffix.lower() not in (".pdf", ".html", ".htm"):
        raise InputError(f"{path}: use a .pdf or .html file name")
    if not path.parent.is_dir():
        raise InputError(f"--out {path}: its folder {str(path.parent)!r} does not exist")
    if path.suffix.lower() == ".pdf":
        n = write_pdf(rep, path)
        return f"{path}: {n} pages (the subject, {_trials_said(rep)})"
    write_html(rep, path)
    return f"{path}: the subject and {_trials_said(rep)}"


def _trials_said(rep: SubjectReport) -> str:
    k = sum(t.figure4 is not None for t in rep.trials)
    c = sum(t.contributions is not None for t in rep.trials)
    return f"{k} sit-to-stand trial{'s' if k != 1 else ''}, {c} with a contributions page"
