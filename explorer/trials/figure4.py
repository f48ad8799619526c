"""The paper's Figure 4 with spread: support and progression potentials of chosen muscles over each
sit-to-stand repetition, time-normalised (0-100 % of the rise, onset to standing, or of momentum
transfer, seat-off to maximum ankle dorsiflexion), mean +- SD across repetitions.

A group (explorer.analyses.groups) is one curve: the mean of its members' potentials, the COM acceleration per
newton when the group's force is shared equally among its members.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from explorer.analyses.groups import groups_for, model_muscle
from explorer.errors import InputError
from explorer.trials.phases import EVENTS, Repetitions, normalise

# Figure 4 of the paper (rectus femoris, gluteus maximus, biceps femoris long head) and the two
# muscles it names as the main supporters of momentum transfer (vasti, soleus).
DEFAULT_MUSCLES = ("rect_fem_r", "gluteus maximus", "bifemlh_r", "vasti", "soleus_r")
# window name -> (first event, last event)
WINDOWS = {"rise": ("onset", "standing"), "momentum transfer": ("seat_off", "momentum_transfer_end")}
QUANTITIES = ("support", "progression")
POINTS = 101


@dataclass(frozen=True)
class Figure4:
    window: str  # a WINDOWS key
    percent: np.ndarray  # (P,) 0..100
    labels: list[str]  # (C,) one per curve
    members: list[list[str]]  # (C,) the muscles averaged into each curve
    repetitions: np.ndarray  # (K,) 1-based repetition numbers
    curves: np.ndarray  # (K, 2, C, P) per repetition: [support, progression], m s^-2 N^-1
    chair_contact: np.ndarray  # (K, P) bool: the chair may carry weight at that point

    @property
    def mean(self) -> np.ndarray:
        """(2, C, P) mean over repetitions."""
        return self.curves.mean(axis=0) if len(self.curves) else np.full(self.curves.shape[1:], np.nan)

    @property
    def sd(self) -> np.ndarray:
        """(2, C, P) sample standard deviation over repetitions (NaN with fewer than two)."""
        if len(self.curves) < 2:
            return np.full(self.curves.shape[1:], np.nan)
        return self.curves.std(axis=0, ddof=1)


def resolve(muscles: list[str], names) -> tuple[list[str], list[list[str]]]:
    """Curve labels and members for muscle or group names (a group: its members in the model)."""
    groups = groups_for(muscles)
    labels, members = [], []
    for name in names:
        if name in groups:
            labels.append(f"{name} (mean of {len(groups[name])})" if len(groups[name]) > 1 else name)
            members.append(groups[name])
        elif model_muscle(name, muscles):
            own = model_muscle(name, muscles)
            labels.append(own.removesuffix("_r"))
            members.append([own])
        else:
            raise InputError(f"muscle {name!r}: neither a muscle of this model nor a group with members in it")
    return labels, members


def curve_values(result, members: list[list[str]]) -> np.ndarray:
    """(T, 2, C) support and progression of each curve at every frame (members averaged)."""
    out = np.empty((len(result.postures), 2, len(members)))
    for c, ms in enumerate(members):
        idx = [result.muscles.index(m) for m in ms]
        out[:, 0, c] = result.support[:, idx].mean(axis=1)
        out[:, 1, c] = result.progression[:, idx].mean(axis=1)
    return out


def figure4(result, reps: Repetitions, muscles=DEFAULT_MUSCLES, window: str = "rise", points: int = POINTS) -> Figure4:
    """Figure 4 over `window` of every repetition in `reps` (the trial of `result`, frame by frame)."""
    if window not in WINDOWS:
        raise InputError(f"window {window!r}: use one of {', '.join(WINDOWS)}")
    labels, members = resolve(result.muscles, muscles)
    first, last = (EVENTS.index(e) for e in WINDOWS[window])
    start, end = reps.events[:, first], reps.events[:, last]
    values = curve_values(result, members)
    if reps.count:
        curves = normalise(values, reps.time, start, end, points)  # (K, P, 2, C)
        contact = normalise(reps.chair_contact.astype(float), reps.time, start, end, points) > 0
    else:
        curves, contact = np.zeros((0, points, 2, len(members))), np.zeros((0, points), bool)
    return Figure4(window, np.linspace(0.0, 100.0, points), labels, members, np.arange(1, reps.count + 1),
                   curves.transpose(0, 2, 3, 1), contact)


def table(fig4: Figure4):
    """Long table (pandas): window, percent, quantity, curve, mean, sd, n repetitions."""
    import pandas as pd

    q, c, p = np.meshgrid(np.arange(2), np.arange(len(fig4.labels)), np.arange(len(fig4.percent)), indexing="ij")
    return pd.DataFrame({
        "window": fig4.window, "percent": fig4.percent[p.ravel()],
        "quantity": np.array(QUANTITIES)[q.ravel()], "curve": np.array(fig4.labels, dtype=object)[c.ravel()],
        "mean": fig4.mean.ravel(), "sd": fig4.sd.ravel(), "n": len(fig4.curves),
    })


COLORS = ("#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")


def plot(fig4: Figure4, title: str = "", size=(5.0, 5.0), dpi: int = 100, overlay: dict[str, Figure4] | None = None,
         name: str = ""):
    """A matplotlib Figure: support (top) and progression (bottom), mean line and +-SD band per curve,
    the span where the chair may still carry weight shaded grey. `overlay` {recording name: Figure4 of
    the same curves} draws other recordings over it, dashed and dotted, each with its band."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    axs = fig.subplots(2, 1, sharex=True)
    x = fig4.percent
    contact = fig4.chair_contact.any(axis=0) if len(fig4.chair_contact) else np.zeros(len(x), bool)
    layers = [(name, fig4, "-")] + [(n, f, ("--", ":", "-.")[k % 3]) for k, (n, f) in enumerate((overlay or {}).items())]
    for q, (ax, label_q) in enumerate(zip(axs, ("Support", "Progression"))):
        if contact.any():
            hi = x[np.flatnonzero(contact)[-1]]
            ax.axvspan(x[0], hi, color="#999", alpha=0.18, lw=0, label="chair contact (before seat-off)")
        for _rec, f, style in layers:
            for c, label in enumerate(f.labels):
                m, s = f.mean[q, c] * 1e3, f.sd[q, c] * 1e3
                color = COLORS[c % len(COLORS)]
                ax.plot(x, m, color=color, lw=1.5, ls=style, label=label if q == 0 and style == "-" else None)
                ax.fill_between(x, m - s, m + s, color=color, alpha=0.18 if style == "-" else 0.08, lw=0)
        ax.axhline(0, color="k", lw=0.6)
        ax.set_ylabel(f"{label_q}\n(10\u207b\u00b3 m s\u207b\u00b2 N\u207b\u00b9)", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
        ax.set_xlim(0, 100)
    axs[1].set_xlabel(f"% of {fig4.window} (mean \u00b1 SD of {len(fig4.curves)} repetitions)", fontsize=8)
    axs[0].set_title(title, fontsize=9)
    handles, labels = axs[0].get_legend_handles_labels()
    if overlay:  # one entry per curve (colour) and one per recording (line style)
        from matplotlib.lines import Line2D

        for rec, _, style in layers:
            handles.append(Line2D([], [], color="k", lw=1.2, ls=style))
            labels.append(rec)
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=6.5, frameon=False)
    fig.tight_layout(rect=(0, 0.035 * ((len(labels) + 1) // 2), 1, 1))
    return fig


def export(fig4: Figure4, path: str | Path, title: str = "", overlay: dict[str, Figure4] | None = None,
           name: str = "") -> Path:
    """Write Figure 4 as .png, .svg or .csv (the mean and SD table; one block per recording)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg", ".csv"):
        raise InputError(f"{path}: use a .png, .svg or .csv file name")
    if not path.parent.exists():
        raise InputError(f"{path.parent}: no such directory")
    if suffix == ".csv":
        import pandas as pd

        parts = [(name, fig4), *(overlay or {}).items()]
        pd.concat([table(f).assign(recording=n) for n, f in parts] if overlay else [table(fig4)]).to_csv(path, index=False)
    else:
        plot(fig4, title, overlay=overlay, name=name).savefig(path, dpi=200 if suffix == ".png" else None)
    return path
