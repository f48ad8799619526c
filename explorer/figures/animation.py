"""A trial as an animation: the sagittal figure (bone outlines, links, COMs, coloured muscles) of each
frame, drawn by matplotlib (Agg: deterministic, no browser, any thread) and encoded as GIF (Pillow) or
MP4 (PyAV: FFmpeg's H.264 encoder, shipped in its wheels), in the trial's own time.

MP4 holds every frame at the trial's frame rate. GIF's delays are whole hundredths of a second and
browsers slow down delays under 2/100 s, so a GIF holds every k-th frame, k the smallest step that
keeps it at or under GIF_MAX_FPS, each frame shown for its own share of the trial's time (cumulative
rounding): it plays in real time (100 Hz: every 4th frame, 40 ms each; 60 Hz: every 3rd, 50 ms)."""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from explorer.figures import sagittal_figure as sagittal
from explorer.figures.charts import rc_style

GIF_MAX_FPS = 25.0
FIG_SIZE_IN = (6.4, 5.76)  # 640 x 576 px at the GIF's 100 dpi, 960 x 864 at the MP4's 150 dpi
DPI = {"gif": 100, "mp4": 150}
ROTATION_STEP = 0.01  # outline reuse for the foot's out-of-plane tilt (explorer.figures.outlines): < 2.2 mm, ~1 px
FORMATS = ("gif", "mp4")


class Cancelled(Exception):
    """The caller's cancel() returned True between two frames."""


@dataclass(frozen=True)
class Plan:
    """Which trial frames the animation shows and for how long."""

    indices: np.ndarray  # (K,) trial frame indices
    durations_ms: np.ndarray  # (K,) display time of each (GIF: multiples of 10 ms)
    fps: Fraction  # the encoder's frame rate (MP4: the trial's)


def frame_rate(time_s) -> float:
    """Frames per second of a trial: 1 / the median time step."""
    t = np.asarray(time_s, float)
    if len(t) < 2:
        return 1.0
    dt = float(np.median(np.diff(t)))
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"trial time must increase (median step {dt!r} s)")
    return 1.0 / dt


def plan(time_s, fmt: str) -> Plan:
    """The frames and their timing for `fmt` ("gif" or "mp4") of a trial sampled at `time_s` (T,) s."""
    if fmt not in FORMATS:
        raise ValueError(f"animation format {fmt!r}: use one of {', '.join(FORMATS)}")
    t = np.asarray(time_s, float)
    rate = frame_rate(t)
    if fmt == "mp4":
        idx = np.arange(len(t))
        return Plan(idx, np.full(len(t), 1000.0 / rate), Fraction(rate).limit_denominator(1001))
    k = max(1, math.ceil(rate / GIF_MAX_FPS - 1e-9))
    idx = np.arange(0, len(t), k)
    ends = np.append(t[idx[1:]], t[idx[-1]] + k / rate) - t[0]
    cs = np.round(ends * 100).astype(int)
    d = np.maximum(np.diff(np.r_[0, cs]), 2)  # hundredths of a second, never under 2
    return Plan(idx, d * 10.0, Fraction(rate / k).limit_denominator(1001))


def render_frames(res, outliner, values, limit, selected, qlabel, unit, scale, times, title, indices,
                  dpi=100, presentation=False, progress=None, cancel=None):
    """Yield (H, W, 3) uint8 sagittal frames of `res` at `indices`; muscles coloured by values (N, M) on
    [-limit, limit] (core units, shown times `scale`). The axes hold every frame of the animation.
    progress(done, total) after each frame; cancel() -> True stops with Cancelled."""
    import matplotlib

    indices = np.asarray(indices, int)
    outlines = [outliner.at(res, int(i)) for i in indices[:: max(1, len(indices) // 40)]]
    xlim, ylim = sagittal.sagittal_bounds(res, outlines, indices)
    with matplotlib.rc_context(rc_style(presentation)):
        view = sagittal.sagittal_view(xlim, ylim, limit, qlabel, unit, scale, presentation, FIG_SIZE_IN, dpi)
        head = view.ax.set_title("\n\n", fontsize="small")  # room for three lines
        view.fig.tight_layout()
        moving = [*view.moving(), head]
        for a in moving:
            a.set_animated(True)
        canvas = view.fig.canvas
        canvas.draw()  # axes, ticks, floor, colour bar, legend: drawn once
        background = canvas.copy_from_bbox(view.fig.bbox)
        for n, i in enumerate(indices):
            if cancel is not None and cancel():
                raise Cancelled()
            view.show(res, int(i), outliner.at(res, int(i)), values[i], selected, scale)
            head.set_text(f"{title}   t = {times[i] - times[0]:.2f} s\n" + sagittal.posture_title(res, int(i), selected))
            canvas.restore_region(background)
            for a in moving:
                view.ax.draw_artist(a)
            yield np.asarray(canvas.buffer_rgba())[..., :3].copy()
            if progress is not None:
                progress(n + 1, len(indices))


def encode_gif(frames, durations_ms) -> bytes:
    """GIF bytes (looping) of an iterable of (H, W, 3) frames, one shared palette (from the first frame,
    which holds every colour of the map in its colour bar)."""
    from PIL import Image

    it = iter(frames)
    first = Image.fromarray(next(it)).quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    rest = [Image.fromarray(f).quantize(palette=first, dither=Image.Dither.NONE) for f in it]
    buf = io.BytesIO()
    first.save(buf, format="GIF", save_all=True, append_images=rest, loop=0,
               duration=[int(d) for d in durations_ms[: 1 + len(rest)]], disposal=1, optimize=False)
    return buf.getvalue()


def encode_mp4(frames, fps: Fraction, crf: int = 20) -> bytes:
    """H.264 MP4 bytes (yuv420p: plays in browsers and presentation software) of (H, W, 3) frames at fps."""
    try:
        import av
    except ImportError:
        raise RuntimeError("MP4 export needs PyAV: pip install 'explorer[video]' (GIF works without it)") from None
    import tempfile
    from pathlib import Path

    with tempfile.TemporaryDirectory(prefix="explorer_mp4_") as d:
        path = Path(d) / "trial.mp4"  # a real file: +faststart rewrites it (index first, for streaming)
        _encode_mp4(av, frames, fps, crf, str(path))
        return path.read_bytes()


def _encode_mp4(av, frames, fps, crf, path):
    with av.open(path, mode="w", format="mp4", options={"movflags": "+faststart"}) as out:
        stream = None
        for f in frames:
            if stream is None:
                stream = out.add_stream("libx264", rate=fps)
                stream.height, stream.width = f.shape[0] // 2 * 2, f.shape[1] // 2 * 2
                stream.pix_fmt = "yuv420p"
                stream.options = {"crf": str(crf), "preset": "veryfast"}
            frame = av.VideoFrame.from_ndarray(np.ascontiguousarray(f[: stream.height, : stream.width]), format="rgb24")
            for packet in stream.encode(frame):
                out.mux(packet)
        if stream is None:
            raise ValueError("no frames to encode")
        for packet in stream.encode():
            out.mux(packet)


def trial_colours(q, res=None, model=None, strength=None, contributions=None, welded_foot=False) -> tuple[np.ndarray, float]:
    """(T, M) what colours each muscle at each frame of a trial (core units) and the colour scale fixed over the
    trial (`symmetric_limit`): a posture's quantity (explorer.analyses.quantities) from `res`, the trial evaluated
    at every frame; a recorded trial's (TRIAL_QUANTITIES: contribution, force) from its MuscleContributions, 0
    where not computed, the scale over the computed frames (the welded-foot chain's with `welded_foot`)."""
    from explorer.analyses.quantities import trial_values
    from explorer.errors import InputError
    from explorer.figures.colors import symmetric_limit

    if q.trial:
        if contributions is None:
            raise InputError(f"{q.label}: compute the trial's contributions first")
        values = trial_values(q, contributions, welded_foot)
        return np.nan_to_num(values), symmetric_limit(values[contributions.computed])
    values = q.of(res, model, strength)
    return values, symmetric_limit(values)


def trial_animation(res, outliner, values, limit, selected, qlabel, unit, scale, times, title, fmt,
                    presentation=False, progress=None, cancel=None) -> bytes:
    """The whole trial `res` (evaluated with paths at every frame of `times`) as GIF or MP4 bytes."""
    p = plan(times, fmt)
    frames = render_frames(res, outliner, values, limit, selected, qlabel, unit, scale, np.asarray(times, float),
                           title, p.indices, DPI[fmt], presentation, progress, cancel)
    return encode_gif(frames, p.durations_ms) if fmt == "gif" else encode_mp4(frames, p.fps)
