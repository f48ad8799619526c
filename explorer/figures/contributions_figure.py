"""The contributions chart (like the paper's Figure 4, for forces instead of potentials): each curve's
contribution to support (top) and progression (bottom) over the rise, seat-off to standing time-normalised,
mean +- SD over the repetitions; the frames where static optimization needed its reserves marked."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from explorer.errors import InputError
from explorer.trials.contribution_report import default_curves, rise_curves

COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
FORMATS = (".png", ".svg", ".pdf")
RESERVE_FLAG_NM = 1.0  # a reserve above this is marked on the chart


def plot(mc, names: list[str] | None = None, title: str = "", size=(6.0, 5.4), dpi: int = 100):
    """A matplotlib Figure of the contributions of `names` (default: contribution_report.default_curves)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 1, sharex=True)
    handles, labels = draw(axs, mc, names)
    axs[0].set_title(title, fontsize=9)
    fig.legend(handles, labels, loc="lower center", ncol=4, fontsize=6.5, frameon=False)
    fig.tight_layout(rect=(0, 0.03 * ((len(labels) + 3) // 4), 1, 1))
    return fig


def draw(axs, mc, names: list[str] | None = None, label_size: float = 8, tick_size: float = 7):
    """The chart on two axes (support, progression) sharing x; returns the legend's (handles, labels) for the
    caller to place (plot: below the chart; the subject report: above it)."""
    names = list(names or default_curves(mc))
    curves = rise_curves(mc, names)  # (K, 2, C, P)
    k = len(curves)
    x = np.linspace(0.0, 100.0, curves.shape[-1])
    with warnings.catch_warnings():  # a point no rise covers stays blank
        warnings.simplefilter("ignore", RuntimeWarning)
        mean = np.nanmean(curves, axis=0) if k else np.full(curves.shape[1:], np.nan)
        sd = np.nanstd(curves, axis=0, ddof=1) if k > 1 else np.zeros_like(mean)
    reserve = np.abs(np.nan_to_num(np.where(mc.computed[:, None], mc.pivot.reserves, 0.0))).max(axis=1)
    flagged = rise_curves_of(mc, reserve > RESERVE_FLAG_NM)
    for q, (ax, label) in enumerate(zip(axs, ("Support", "Progression"))):
        for c, name in enumerate(names):
            color = "#555555" if name == "gravity" else COLORS[c % len(COLORS)]
            ax.plot(x, mean[q, c], color=color, lw=1.6, ls="--" if name == "gravity" else "-",
                    label=name.removesuffix("_r") if q == 0 else None)
            ax.fill_between(x, mean[q, c] - sd[q, c], mean[q, c] + sd[q, c], color=color, alpha=0.16, lw=0)
        if flagged.any():
            ax.fill_between(x, 0, 1, where=flagged, transform=ax.get_xaxis_transform(), color="#f0a000", alpha=0.15,
                            lw=0, label="reserve > 1 N m" if q == 0 else None)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel(f"{label}\n(m s\u207b\u00b2)", fontsize=label_size)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=tick_size)
        ax.set_xlim(0, 100)
    axs[1].set_xlabel(f"% of seat-off to standing (mean \u00b1 SD of {k} rises); forces: {mc.forces_source}",
                      fontsize=label_size)
    return axs[0].get_legend_handles_labels()


def rise_curves_of(mc, mask: np.ndarray, points: int = 101) -> np.ndarray:
    """(P,) True where `mask` (T,) holds in any rise at that % of seat-off to standing."""
    from explorer.trials.phases import EVENTS, normalise

    reps = mc.repetitions
    if not reps.count:
        return np.zeros(points, bool)
    start, end = reps.events[:, EVENTS.index("seat_off")], reps.events[:, EVENTS.index("standing")]
    return (normalise(mask.astype(float), mc.time, start, end, points) > 0).any(axis=0)


def export(mc, path: str | Path, names: list[str] | None = None, title: str = "") -> Path:
    """Write the chart as .png (200 dpi), .svg or .pdf."""
    path = Path(path)
    if path.suffix.lower() not in FORMATS:
        raise InputError(f"{path}: use a {', '.join(FORMATS)} file name for the contributions chart")
    if not path.parent.is_dir():
        raise InputError(f"{path}: its folder {str(path.parent)!r} does not exist")
    plot(mc, names, title).savefig(path, dpi=200 if path.suffix.lower() == ".png" else None)
    return path
