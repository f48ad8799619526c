"""Whole trials in the GUI: the paper's Figure 4 (potentials over one trial, the momentum-transfer or
stance frames shaded) rendered once per trial and choice, with a cheap current-frame marker, and the
curve choices (single muscles, groups as means or apart)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from explorer.analyses.groups import groups_for, model_muscle
from explorer.figures import charts as figures

# Figure 4 of the paper: A) rectus femoris, B) gluteus maximus, C) long head of the biceps femoris.
FIGURE4 = ("rect_fem_r", "gluteus maximus", "bifemlh_r")
CURVE_CHOICES = ("Figure 4 (rect. fem., glut. max., bifem. LH)", "Selected muscle", "quadriceps", "hamstrings",
                 "gluteus maximus", "plantarflexors")
COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")


def curve_members(choice: str, selected: str, muscles: list[str], sum_groups: bool) -> list[tuple[str, list[str]]]:
    """[(label, member muscles)] to plot: a group is one curve (mean of its members) or one per member."""
    groups = groups_for(muscles)
    if choice.startswith("Figure 4"):
        names = FIGURE4
    elif choice == "Selected muscle":
        names = (selected,)
    else:
        names = (choice,)
    out = []
    for n in names:
        if n in groups:
            if sum_groups:
                out.append((f"{n} (mean of {len(groups[n])})", groups[n]))
            else:
                out.extend((m.removesuffix("_r"), [m]) for m in groups[n])
        elif model_muscle(n, muscles):
            own = model_muscle(n, muscles)
            out.append((own.removesuffix("_r"), [own]))
    return out


def runs(mask) -> list[tuple[int, int]]:
    """[(first, last)] index runs where mask is True."""
    if mask is None:
        return []
    m = np.asarray(mask, bool)
    out, start = [], None
    for i, v in enumerate(m):
        if v and start is None:
            start = i
        if not v and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(m) - 1))
    return out


def _draw_repetitions(ax, t, reps, label_numbers: bool):
    half = (t[1] - t[0]) / 2 if len(t) > 1 else 0.0
    for k, (a, b) in enumerate(runs(reps.chair_contact)):
        ax.axvspan(t[a] - half, t[b] + half, color="#888", alpha=0.16, lw=0,
                   label="chair contact (before seat-off)" if k == 0 else None)
    for k, (onset, seat_off, mt_end, standing) in enumerate(reps.events):
        ax.axvspan(t[seat_off], t[mt_end], facecolor=(0.85, 0.1, 0.1, 0.10), edgecolor="#c00", lw=1.0,
                   label="momentum transfer" if k == 0 else None)
        for f in (onset, standing):
            ax.axvline(t[f], color="#555", lw=0.6, ls=":")
        if label_numbers:
            ax.text((t[onset] + t[standing]) / 2, 0.97, str(k + 1), transform=ax.get_xaxis_transform(),
                    ha="center", va="top", fontsize=7, color="#333", fontweight="bold")


@dataclass
class TimeRaster:
    """Figure 4 rendered once; `at(t)` draws the current-time line over each axes without matplotlib."""

    image: np.ndarray  # (H, W, 3) uint8
    x_of_t: tuple  # (t0, px0, t1, px1): linear map time -> pixel column
    spans: list  # per axes (row_top, row_bottom) in pixels

    def at(self, t: float) -> np.ndarray:
        img = self.image.copy()
        t0, p0, t1, p1 = self.x_of_t
        x = int(round(p0 + (t - t0) * (p1 - p0) / (t1 - t0 if t1 != t0 else 1.0)))
        x = int(np.clip(x, 0, img.shape[1] - 2))
        for top, bottom in self.spans:
            img[top:bottom, max(x - 1, 0):x + 2] = (0, 0, 0)
            img[top:top + 8, max(x - 4, 0):x + 5] = (0, 0, 0)  # a tab at the top: easy to see
        return img


def potentials_over_time(trial, result, curves, marked_label: str, title: str, reps=None) -> TimeRaster:
    """Support (top) and progression (bottom) potentials over the trial's time; with `reps`
    (explorer.trials.phases.Repetitions) each rise numbered, its momentum transfer boxed and the frames where
    the chair may carry weight shaded grey."""
    import matplotlib

    with matplotlib.rc_context({"font.size": 8, "lines.linewidth": 1.4}):
        fig = figures.new_figure(4.6, 4.8)
        axs = fig.subplots(2, 1, sharex=True)
        t = np.asarray(trial.time, float)
        for ax, key, name in ((axs[0], "support", "Support"), (axs[1], "progression", "Progression")):
            vals = getattr(result, key) * 1e3
            for k, (label, members) in enumerate(curves):
                idx = [result.muscles.index(m) for m in members]
                ax.plot(t, vals[:, idx].mean(axis=1), color=COLORS[k % len(COLORS)], label=label)
            for a, b in runs(trial.marked):
                lo = t[a] - (t[1] - t[0]) / 2 if len(t) > 1 else t[a]
                hi = t[b] + (t[1] - t[0]) / 2 if len(t) > 1 else t[b]
                ax.axvspan(lo, hi, facecolor=(1, 0, 0, 0.08), edgecolor="red", lw=1.2,
                           label=marked_label if (a, b) == runs(trial.marked)[0] else None)
            if reps is not None and reps.count:
                _draw_repetitions(ax, t, reps, label_numbers=ax is axs[0])
            invalid = ~np.asarray(result.valid, bool)
            for a, b in runs(invalid):
                ax.axvspan(t[a], t[b], color="#bbb", alpha=0.4, lw=0,
                           label="lumbar flexion > 90\u00b0" if (a, b) == runs(invalid)[0] else None)
            ax.axhline(0, color="k", lw=0.6)
            ax.set_ylabel(f"{name}\n(10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9)")
            ax.grid(alpha=0.3)
            ax.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1)
        axs[1].set_xlabel("time (s)")
        axs[0].set_title(title, fontsize=9)
        handles, labels = axs[0].get_legend_handles_labels()
        fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=6, frameon=False)
        fig.tight_layout(rect=(0, 0.032 * ((len(labels) + 1) // 2), 1, 1))
        img = figures.to_rgba(fig)
        h = img.shape[0]
        tr = axs[0].transData
        x0, x1 = axs[0].get_xlim()
        p0, p1 = tr.transform((x0, 0))[0], tr.transform((x1, 0))[0]
        spans = []
        for ax in axs:
            bb = ax.get_window_extent()
            spans.append((int(h - bb.y1), int(h - bb.y0)))
    return TimeRaster(img, (x0, p0, x1, p1), spans)


def repetitions_note(reps) -> str:
    """One line naming the rises found (and what the shading means), or that there are none."""
    if not reps.sit_to_stand:
        return "No rise from a seated rest: **not a sit-to-stand** (no repetitions). "
    seat = ", ".join(f"{v:.2f}" for v in reps.times()[:, 1])
    return (f"**{reps.count} repetition{'s' if reps.count != 1 else ''}** (seat-off at {seat} s; numbered on the "
            "timeline). Grey: **chair contact** (before seat-off the chair carries part of the weight; the "
            "potentials assume the feet alone). Red boxes: momentum transfer. ")


def frame_phase(reps, f: int) -> str:
    """' . rep 2, momentum transfer . chair contact' for frame f (empty outside a rise)."""
    out = f" \u00b7 rep {reps.repetition[f]}, {reps.phase[f]}" if reps.repetition[f] else ""
    return out + (" \u00b7 **chair contact**" if reps.chair_contact[f] else "")


def spread_image(main, overlay: dict, name: str, title: str) -> np.ndarray:
    """explorer.trials.figure4's mean +- SD plot as an RGB image (the overlay recordings dashed)."""
    from explorer.trials import figure4 as fig4

    return figures.to_rgba(fig4.plot(main, title, size=(5.0, 5.0), overlay=overlay or None, name=name))
