#!/usr/bin/env python
"""Hostile uploads while a class moves: one tab uploads 40 hostile files back to back, the others move a slider.

One websocket client (viser's own protocol, as scripts/bench_server.py) sends 40 files through the
model, trial, GRF, lesson and force-file buttons, each as soon as the previous one is sent: designed
attacks (entity expansion, external entities, 10^5 muscles, a 10^4-deep chain, elements nested 10^5 deep,
NaN and 1e308 masses, a 10^6-column .mot, a billion-row header claim, a YAML alias bomb, a mesh at
/dev/zero) and damaged copies of the bundled files (scripts/fuzz_readers.py's mutations), with a valid
model among them. Meanwhile OTHERS tabs move theta1 at 5 Hz. Reported:
  - each upload's answer time: from its last part sent to its notification (loaded, refused, or busy);
  - uploads unanswered, answered twice, answered under another name;
  - the other tabs' slider -> posture text latency during the uploads, and before them (a baseline).

    python scripts/bench_uploads.py [--uploads 40] [--others 10] [--seed 1]

Target (issue #26): every upload answered within 2 s of arriving, the other tabs' latency kept.
"""

from __future__ import annotations

import argparse
import asyncio
import random
import re
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import viser  # noqa: E402
from bench_server import Tab, log_errors, pct, start_server, stop_server  # noqa: E402

from tests.support import fuzzing  # noqa: E402
from tests.support.viser_ws import ViserClient  # noqa: E402

MODEL, TRIAL, GRF, LESSON, FORCES = ("Upload .osim", "Load trial (.mot/.sto/.csv)", "Stance from GRF (.mot)",
                                     "Upload a lesson (.yaml/.json)", "Forces from a file (.sto)")


def _document(bodies: str = "", joints: str = "", forces: str = "") -> str:
    return (f'<?xml version="1.0"?><OpenSimDocument Version="40000"><Model name="big"><BodySet><objects>{bodies}'
            f'</objects></BodySet><JointSet><objects>{joints}</objects></JointSet><ForceSet><objects>{forces}</objects>'
            f'</ForceSet></Model></OpenSimDocument>')


def designed(gait: str) -> list[tuple[str, str, bytes]]:
    """(button, file name, bytes): attacks by design, each refused by a reader (tests/test_hostile_files.py)."""
    laughs = ('<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
              + "".join(f'<!ENTITY lol{i} "{("&lol%s;" % (i - 1 if i > 1 else "")) * 10}">' for i in range(1, 10))
              + ']><OpenSimDocument Version="40000"><Model name="x">&lol9;</Model></OpenSimDocument>')
    external = ('<?xml version="1.0"?><!DOCTYPE m [<!ENTITY x SYSTEM "file:///etc/passwd">]>'
                '<OpenSimDocument Version="40000"><Model name="x">&x;</Model></OpenSimDocument>')
    muscle = '<Thelen2003Muscle name="m"><max_isometric_force>1</max_isometric_force><GeometryPath/></Thelen2003Muscle>'
    bodies = "".join(f'<Body name="b{i}"><mass>1</mass><inertia>1 1 1 0 0 0</inertia></Body>' for i in range(10**4))
    joints = "".join(f'<WeldJoint name="j{i}"><socket_parent_frame>{"ground" if i == 0 else f"b{i - 1}"}'
                     f'</socket_parent_frame><socket_child_frame>b{i}</socket_child_frame></WeldJoint>' for i in range(10**4))
    nested = gait.replace("<max_isometric_force>", "<a>" * 10**5 + "</a>" * 10**5 + "<max_isometric_force>", 1)
    mesh = re.sub(r"<mesh_file>[^<]*</mesh_file>", "<mesh_file>/dev/zero</mesh_file>", gait, count=3)
    header = "nRows=1000000000\nnColumns=3\ninDegrees=yes\nendheader\ntime\tknee_angle_r\thip_flexion_r\n0\t1\t2\n"
    wide = "endheader\n" + "\t".join(["time"] + [f"c{i}" for i in range(10**6)]) + "\n"
    alias = "a: &a [" + ",".join(["x"] * 10) + "]\n" + "".join(
        f"{c}: &{c} [" + ",".join([f"*{p}"] * 10) + "]\n" for p, c in zip("abcdefgh", "bcdefghi"))
    return [
        (MODEL, "laughs.osim", laughs.encode()),
        (MODEL, "external.osim", external.encode()),
        (MODEL, "muscles.osim", _document('<Body name="b"><mass>1</mass></Body>', forces=muscle * 10**5).encode()),
        (MODEL, "deep.osim", _document(bodies, joints).encode()),
        (MODEL, "nested.osim", nested.encode()),
        (MODEL, "nan.osim", gait.replace("<mass>11.776999999999999</mass>", "<mass>nan</mass>", 1).encode()),
        (MODEL, "huge_mass_centre.osim", gait.replace("<mass_center>-0.070699999999999999 0 0</mass_center>",
                                                      "<mass_center>-1e308 0 0</mass_center>", 1).encode()),
        (MODEL, "zero_mesh.osim", mesh.encode()),
        (TRIAL, "billion_rows.mot", header.encode()),
        (TRIAL, "wide.mot", wide.encode()),
        (LESSON, "alias.yaml", alias.encode()),
        (LESSON, "nested.json", ("[" * 10**5 + "]" * 10**5).encode()),
        (GRF, "empty_grf.mot", b"endheader\n"),
        (FORCES, "junk_forces.sto", bytes(random.Random(0).randrange(256) for _ in range(5000))),
        (MODEL, "valid.osim", gait.encode()),
    ]


def damaged(rng: random.Random, n: int) -> list[tuple[str, str, bytes]]:
    """n damaged copies of bundled files (the fuzz script's mutations), each through its own button."""
    buttons = {"osim": MODEL, "trial": TRIAL, "grf": GRF, "lesson": LESSON, "force_file": FORCES}
    seeds = [s for s in fuzzing.seeds() if s.reader in buttons and (s.reader != "trial" or s.model == "gait2354")]
    out = []
    for i in range(n):
        seed = rng.choice(seeds)
        data, how = fuzzing.mutate(fuzzing.seed_bytes(seed), rng)
        suffix = Path(seed.name).suffix
        out.append((buttons[seed.reader], f"damaged{i:02d}_{'_'.join(how)[:30]}{suffix}", data))
    return out


class Uploader:
    """The uploading tab: each answer's time, keyed by the file name the answer starts with."""

    def __init__(self, url):
        self.c = ViserClient(url, viser.__version__)
        self.sent: dict[str, float] = {}
        self.answers: dict[str, list[tuple[float, str, str]]] = {}
        handle = self.c._handle

        def timed(m, t):
            handle(m, t)
            if m.get("type") == "NotificationShowMessage":
                p = m.get("props", {})
                body = str(p.get("body", ""))
                name = body.split(":", 1)[0]
                self.answers.setdefault(name, []).append((t, str(p.get("title", "")), body))

        self.c._handle = timed


async def run(a, url):
    rng = random.Random(a.seed)
    gait = (ROOT / "assets" / "osim" / "gait2354_simbody.osim").read_text()
    files = designed(gait)
    files += damaged(rng, max(0, a.uploads - len(files)))
    files = files[:a.uploads]
    rng.shuffle(files)

    up = Uploader(url)
    await up.c.connect(a.timeout)
    labels = {b for b, _, _ in files}
    if not await up.c.wait(lambda: labels <= set(up.c.uploads) and up.c.rows is not None, a.timeout):
        raise SystemExit(f"the uploading tab has no {sorted(labels - set(up.c.uploads))} buttons")
    tabs = [Tab(k, url, a.rate) for k in range(a.others)]
    await asyncio.gather(*(t.setup(a.timeout) for t in tabs))

    t0 = time.perf_counter()
    baseline = asyncio.gather(*(t.move(t0, a.baseline, random.Random(a.seed + t.k)) for t in tabs))
    await baseline
    split = [len(t.moves) for t in tabs]
    await asyncio.sleep(1.0)

    t1 = time.perf_counter()
    moving = asyncio.gather(*(t.move(t1, a.during, random.Random(a.seed + 100 + t.k)) for t in tabs))
    for button, name, data in files:
        await up.c.upload(button, name, data)
        up.sent[name] = time.perf_counter()
        if a.gap:
            await up.c.wait(lambda: name in up.answers, a.timeout)  # noqa: B023 (waited for here)
            await asyncio.sleep(a.gap)
    await moving
    await up.c.wait(lambda: all(n in up.answers for n in up.sent), a.timeout)
    await asyncio.sleep(2.0)  # late duplicates
    for t in tabs:
        await t.c.close()
    await up.c.close()

    waits = {n: up.answers[n][0][0] - t for n, t in up.sent.items() if n in up.answers}
    kinds = {n: ("busy" if "busy:" in up.answers[n][0][2] else "refused" if up.answers[n][0][1].endswith(" not loaded")
                 else "loaded") for n in waits}

    def latencies(tab_slice):
        out = []
        for t, (lo, hi) in tab_slice:
            out += [ans - sent for (sent, _), ans in zip(t.moves[lo:hi], t.answered[lo:hi]) if ans is not None]
        return [1e3 * x for x in out]

    before = latencies([(t, (0, s)) for t, s in zip(tabs, split)])
    during = latencies([(t, (s, len(t.moves))) for t, s in zip(tabs, split)])
    w = sorted(waits.values())
    print(f"\n{len(files)} uploads back to back from one tab, {a.others} other tabs moving theta1 at {a.rate:g} Hz")
    print(f"  answered                                   {len(waits)} / {len(files)}  "
          f"({sum(v == 'loaded' for v in kinds.values())} loaded, {sum(v == 'refused' for v in kinds.values())} refused, "
          f"{sum(v == 'busy' for v in kinds.values())} busy)")
    print(f"  answered twice                             {sum(len(v) > 1 for n, v in up.answers.items() if n in up.sent)}")
    print(f"  answers naming no file sent                {sum(1 for n in up.answers if n not in up.sent)}")
    if w:
        print(f"  answer time after arriving: median / p95 / max   {statistics.median(w):.2f} s / {pct(w, 95):.2f} s / {w[-1]:.2f} s")
        slow = sorted(((v, n, kinds[n]) for n, v in waits.items()), reverse=True)[:5]
        print("  slowest: " + ", ".join(f"{n} {v:.2f} s ({k})" for v, n, k in slow))
        print(f"  answered within 2 s                        {sum(v <= 2.0 for v in w)} / {len(files)}")
        if a.verbose:
            for _, name, data in files:
                print(f"    {name:50s} {len(data) / 1e6:7.2f} MB  {waits.get(name, float('nan')):6.2f} s  {kinds.get(name, '-')}")
        if a.save:  # the files answered in more than 2 s, to read again
            Path(a.save).mkdir(parents=True, exist_ok=True)
            for _, name, data in files:
                if waits.get(name, 1e9) > 2.0:
                    (Path(a.save) / name).write_bytes(data)
    for label, xs in (("before the uploads", before), ("during the uploads", during)):
        if xs:
            print(f"  other tabs, slider -> posture text, {label}: median {statistics.median(xs):.0f} ms, "
                  f"p95 {pct(xs, 95):.0f} ms ({len(xs)} moves)")
    return 0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--uploads", type=int, default=40)
    ap.add_argument("--others", type=int, default=10)
    ap.add_argument("--rate", type=float, default=5.0)
    ap.add_argument("--baseline", type=float, default=8.0, help="seconds of moves before the uploads")
    ap.add_argument("--during", type=float, default=12.0, help="seconds of moves while the uploads go")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--gap", type=float, default=0.0, help="wait for each answer and this many seconds more (0: back to back)")
    ap.add_argument("--save", default=None, help="a folder to write the uploads answered in more than 2 s into")
    ap.add_argument("--verbose", action="store_true", help="every upload's answer time, in the order sent")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--port", type=int, default=None, help="an already running server")
    a = ap.parse_args()
    if a.port:
        return asyncio.run(run(a, f"ws://127.0.0.1:{a.port}"))
    with tempfile.TemporaryDirectory(prefix="bench_uploads_") as tmp:
        proc, port, log = start_server(Path(tmp), 120.0)
        try:
            return asyncio.run(run(a, f"ws://127.0.0.1:{port}"))
        finally:
            stop_server(proc)
            errors = log_errors(log)
            print(f"  server log ERROR lines                     {len(errors)}" + (f": {errors[:3]}" if errors else ""))

if __name__ == "__main__":
    sys.exit(main())
