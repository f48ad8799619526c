#!/usr/bin/env python
"""viser's own floor for scripts/bench_server.py: the same clients against a bare viser server that computes nothing.

Each tab of the bare server has the sliders the bench moves and one markdown text in the explorer's angle-table
form; a move re-writes that text and moves SCENE scene nodes (frame positions, sent as the explorer sends its
nodes: `viser_door.send`, no per-property comparison), in one atomic batch, in viser's callback thread. What it costs per update is what viser itself costs per update (reading the move, queuing,
serialising, compressing and sending the answer) with no physics, no panels and no redraws: the floor under the
explorer's CPU per update. The explorer sends 12 scene messages and about 2 GUI updates per posture update.

    python scripts/bench_viser_floor.py [--clients 100] [--scene 12] [--duration 20]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT))

TEXT = ("OpenSim angles\n\n| joint | angle |\n|---|---|\n| ankle | %d\u00b0 |\n| knee | %d\u00b0 |\n| hip | 0\u00b0 |\n"
        "| pelvic tilt | %d\u00b0 |\n")


def serve(port: int, scene: int) -> None:
    """The bare server (run in a process of its own by main)."""
    import viser

    from explorer.app.viser_door import send

    server = viser.ViserServer(host="127.0.0.1", port=port, verbose=False)

    @server.on_client_connect
    def _(client):
        gui = client.gui
        ankle = gui.add_slider("\u03b81 (ankle)", -40, 0, 1, 0)
        knee = gui.add_slider("\u03b82 (knee)", 50, 110, 1, 90)
        tilt = gui.add_slider("Pelvic tilt", -30, 30, 1, 0)
        text = gui.add_markdown("")
        nodes = [client.scene.add_frame(f"/model/node{i}", show_axes=False) for i in range(max(1, scene))]

        def draw(_=None):
            with client.atomic():
                text.content = TEXT % (-int(ankle.value), -int(knee.value), int(tilt.value))
                for i in range(scene):
                    send(nodes[i], "position", (ankle.value * 0.01, i * 0.01, 0.0))

        for s in (ankle, knee, tilt):
            s.on_update(draw)
        draw()

    while True:
        time.sleep(3600)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=100)
    ap.add_argument("--scene", type=int, default=12, help="scene nodes updated per move (the explorer: 12)")
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=5.0)
    ap.add_argument("--serve", type=int, default=None, help=argparse.SUPPRESS)  # the bare server's port (internal)
    a = ap.parse_args(argv)
    if a.serve is not None:
        return serve(a.serve, a.scene)
    if a.clients < 1 or a.scene < 0:
        ap.error("--clients must be positive and --scene not negative")
    import bench_server

    port = bench_server.free_port()
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([sys.executable, __file__, "--serve", str(port), "--scene", str(a.scene)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        import socket

        deadline = time.time() + 30
        while time.time() < deadline:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                time.sleep(0.2)
        print(f"bare viser, {a.scene} scene node(s) and one text per move", flush=True)
        bench_server.main(["--clients", str(a.clients), "--port", str(port), "--pid", str(proc.pid), "--duration",
                           str(a.duration), "--rate", str(a.rate), "--settle", "1", "--idle", "1"])
    finally:
        proc.terminate()
        proc.wait(10)


if __name__ == "__main__":
    main()
