"""The subject report's contributions page (trials.subject_report.ContributionsReport drawn): the
contributions chart over the rises (figures.contributions_figure), the top muscles and groups for support
and progression in momentum transfer and in extension, the reserves' peaks and the closure residual's
max, and what was computed. An A4 page of the PDF, or an HTML section; the report's look (report_pages)."""

from __future__ import annotations

import html
import io
import textwrap

from explorer.figures import contributions_figure as cf
from explorer.trials.contribution_report import QUANTITIES, SUMMARY_PHASES
from explorer.trials.muscle_contributions import RESERVE_NOTE_NM
from explorer.trials.subject_report import TOP_N, ContributionsReport, SubjectReport, TrialReport

PHASE_LABELS = {"momentum transfer": "MT", "extension": "extension"}
MS2 = "m s\u207b\u00b2"
WRAP = 122  # characters a line of 8.5 pt type across the page


def title(t: TrialReport) -> str:
    return f"{t.file}: what each muscle did ({t.contributions.mc.repetitions.count} rises)"


def about(rep: SubjectReport, t: TrialReport) -> str:
    """What was computed, in a sentence or two."""
    c, o = t.contributions, rep.options
    legs = "both legs sharing the torques" if o.bilateral else "one leg"
    s = (f"Computed from seat-off to standing of each rise ({c.computed} of {len(c.mc.time)} frames: before seat-off "
         f"the chair carries an unknown part of the weight), with forces by static optimization (sum of "
         f"activations\u00b2, one penalised reserve per joint) on the sagittal 4-link chain on its pivot {o.pivot} "
         f"({legs}) built from this subject's model ({rep.model_name}, {rep.mass_kg:.2f} kg): from the kinematics "
         f"alone, not force plates. A muscle's contribution is its potential \u00d7 its force (right leg), {MS2}.")
    if o.welded_foot:
        s += " Not the welded-foot chain the report's option asks for: `explorer contributions --json` gives it beside."
    return s


def top_table(c: ContributionsReport, sep: str = " ") -> tuple[list[str], list[list[str]]]:
    """Rows: the TOP_N muscles, then groups; columns: each phase's support and progression, mean \u00b1 SD over the
    rises (`sep` between a name and its numbers: a new line on the PDF's narrow cells)."""
    keys = [(ph, q) for ph in SUMMARY_PHASES for q in QUANTITIES]
    head = [""] + [f"{PHASE_LABELS[ph]}: {q}" for ph, q in keys]
    rows = []
    for kind in ("muscles", "groups"):
        for i in range(TOP_N):
            row = [f"{kind[:-1]} {i + 1}"]
            for key in keys:
                top = c.top[key][kind]
                row.append(entry(*top[i], sep) if i < len(top) else "\u2013")
            rows.append(row)
    return head, rows


def entry(name: str, mean: float, sd: float | None, sep: str = " ") -> str:
    return f"{name}{sep}{mean:+.2f}" + (f" \u00b1 {sd:.2f}" if sd is not None else "")


def check_table(c: ContributionsReport) -> tuple[list[str], list[list[str]]]:
    """Each joint's reserve: its peak and the frames it exceeds RESERVE_NOTE_NM (over the computed frames)."""
    return [""] + list(c.reserve_peaks), [
        ["reserve peak (N m)"] + [f"{v:.1f}" for v in c.reserve_peaks.values()],
        [f"frames with the reserve > {RESERVE_NOTE_NM:g} N m (of {c.computed})"] + [str(v) for v in c.reserve_frames.values()]]


def closure_line(c: ContributionsReport) -> str:
    return (f"Closure residual: max {c.closure_max:.1e} {MS2} over the computed frames (muscles + reserves + gravity + "
            "velocity terms + floor against the recording's own COM acceleration).")


def closing_lines(c: ContributionsReport) -> list[str]:
    """The closure, what a reserve is, and the floor."""
    return [closure_line(c), f"A reserve is torque the muscles could not produce alone (orange on the chart where one "
            f"exceeds {RESERVE_NOTE_NM:g} N m). The floor's moment at the pivot (no muscle moves the foot) puts its "
            f"centre of pressure between heel and toe in {c.cop_on_foot_pct:.0f} % of the computed frames."]


def page(rep: SubjectReport, t: TrialReport, text, table):
    """The PDF page: `text` and `table` are report_pages' helpers (the report's type and tables)."""
    from matplotlib.figure import Figure

    c = t.contributions
    fig = Figure(figsize=(8.27, 11.69))
    y = text(fig, 0.965, title(t), 14, weight="bold")
    about_text = textwrap.fill(about(rep, t), WRAP)
    y = text(fig, y, about_text, 8.5, linespacing=1.5) - 0.055
    h = 0.14 - 0.009 * max(0, about_text.count("\n") - 3)  # a longer paragraph: a lower chart, the page unchanged
    axs = [fig.add_axes((0.12, y - h, 0.83, h)), fig.add_axes((0.12, y - 2 * h - 0.02, 0.83, h))]
    axs[1].sharex(axs[0])
    axs[0].tick_params(labelbottom=False)
    handles, labels = cf.draw(axs, c.mc, label_size=8.5, tick_size=8)
    axs[0].legend(handles, labels, fontsize=8, ncol=4, loc="lower left", bbox_to_anchor=(0, 1.02), frameon=False)
    y -= 2 * h + 0.08
    y = text(fig, y, f"Top muscles and groups, mean \u00b1 SD over the {c.mc.repetitions.count} rises ({MS2})", 11,
             weight="bold")
    y = text(fig, y, "MT: momentum transfer, seat-off to peak dorsiflexion; extension: to standing. Groups: "
             "non-overlapping sums of their muscles.", 8.5) - 0.005
    head, rows = top_table(c, "\n")
    y = table(fig, y, head, rows, left=0.04, width=0.92, widths=[0.1] + [0.225] * 4, size=8, row_h=0.03) - 0.025
    y = text(fig, y, "Reserves and closure", 11, weight="bold")
    y = table(fig, y, *check_table(c), width=0.6, widths=[0.55, 0.15, 0.15, 0.15], size=8.5) - 0.015
    text(fig, y, "\n".join(textwrap.fill(s, WRAP) for s in closing_lines(c)), 8.5, linespacing=1.5)
    return fig


def svg(t: TrialReport) -> str:
    """The chart as inline SVG (the report's HTML)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8.0, 6.0))
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 1, sharex=True)
    handles, labels = cf.draw(axs, t.contributions.mc, label_size=8.5, tick_size=8)
    axs[0].legend(handles, labels, fontsize=8, ncol=4, loc="lower left", bbox_to_anchor=(0, 1.02), frameon=False)
    fig.subplots_adjust(top=0.86, left=0.12, right=0.97, bottom=0.1)
    buf = io.StringIO()
    fig.savefig(buf, format="svg")
    s = buf.getvalue()
    return s[s.index("<svg"):]


def section(rep: SubjectReport, t: TrialReport, table) -> str:
    """The HTML section; `table` is report_pages' _html_table."""
    c = t.contributions
    return "".join([
        f"<section class='contributions' id='{html.escape(t.name)}-contributions'><h2>{html.escape(title(t))}</h2>",
        "<p>" + html.escape(about(rep, t)) + "</p>", svg(t),
        f"<h3>Top muscles and groups, mean \u00b1 SD over the {c.mc.repetitions.count} rises ({MS2})</h3>",
        "<p>MT: momentum transfer, seat-off to peak dorsiflexion; extension: to standing. Groups: non-overlapping "
        "sums of their muscles.</p>", table(*top_table(c)),
        "<h3>Reserves and closure</h3>", table(*check_table(c)),
        *(f"<p>{html.escape(s)}</p>" for s in closing_lines(c)), "</section>"])
