"""explorer/app/server.py: the bind check before viser starts (restarts, bad hosts, taken ports)."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest

from explorer.app.server import BadHost, PortInUse, _check_port
from tests.support import ROOT, run_launch
from tests.support.viser_ws import run_isolated


def _time_wait_port() -> int:
    """A loopback port whose last server (listening with SO_REUSEADDR, as viser's asyncio server does) closed
    its connection first: that connection is left in TIME_WAIT."""
    lst = socket.socket()
    lst.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    lst.bind(("127.0.0.1", 0))
    lst.listen()
    port = lst.getsockname()[1]
    cli = socket.create_connection(("127.0.0.1", port))
    srv, _ = lst.accept()
    srv.close()  # the server side closes first ...
    cli.recv(1)  # ... the client sees the end and closes too
    cli.close()
    lst.close()
    time.sleep(0.05)
    return port


def test_port_in_time_wait_is_free_for_a_restart():
    port = _time_wait_port()
    with socket.socket() as plain:  # the old check (no SO_REUSEADDR) tripped here
        with pytest.raises(OSError):
            plain.bind(("127.0.0.1", port))
    _check_port("127.0.0.1", port)  # no exception: viser can serve here


def test_port_with_a_live_server_is_in_use():
    with socket.socket() as live:
        live.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        live.bind(("127.0.0.1", 0))
        live.listen()
        port = live.getsockname()[1]
        with pytest.raises(PortInUse, match=f"port {port} .*in use"):
            _check_port("127.0.0.1", port)


@pytest.mark.parametrize("host", ["999.1.1.1", "no-such-host.invalid", "10.255.255.1"])
def test_bad_host_is_reported_as_a_bad_host(host):
    with pytest.raises(BadHost, match=f"--host '{host}'") as e:
        _check_port(host, 0)
    assert "in use" not in str(e.value)


def _launch(port, *extra, tmp):
    return subprocess.Popen([sys.executable, str(ROOT / "launch.py"), "--port", str(port), "--exports",
                             str(tmp / "exports"), "--log-level", "WARNING", *extra], cwd=tmp,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _wait_serving(p, timeout=60.0) -> str:
    end = time.time() + timeout
    out = []
    while time.time() < end:
        line = p.stdout.readline()
        if not line:
            break
        out.append(line)
        if "serving at" in line:
            return "".join(out)
    p.kill()
    raise AssertionError(f"launch.py did not serve: {''.join(out)[-1500:]}")


def test_launch_restarts_at_once_on_the_same_port(tmp_path):
    """A browser-like client connected, the server stopped: the next launch.py on that port serves at once."""

    import viser

    from tests.support.viser_ws import ViserClient

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    first = _launch(port, tmp=tmp_path)
    try:
        _wait_serving(first)

        async def visit():
            c = ViserClient(f"ws://127.0.0.1:{port}", viser.__version__)
            await c.connect()
            assert await c.wait(lambda: c.rows is not None, 60), "no posture text from the first server"
            first.terminate()  # the server goes away with the tab still open
            await c.wait(lambda: False, 0.5)
            await c.close()

        run_isolated(visit())
        first.wait(10)
    finally:
        if first.poll() is None:
            first.kill()
    second = _launch(port, tmp=tmp_path)
    try:
        out = _wait_serving(second, timeout=30)
        assert f":{port}/" in out, out
    finally:
        second.terminate()
        second.wait(10)


def test_launch_bad_host_exits_2_naming_it(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    for host in ("999.1.1.1", "10.255.255.1"):
        p = subprocess.run([sys.executable, str(ROOT / "launch.py"), "--host", host, "--port", str(port)],
                           cwd=tmp_path, capture_output=True, text=True, timeout=120)
        assert p.returncode == 2, p.stderr
        err = p.stderr.strip().splitlines()
        assert len(err) == 1 and "--host" in err[0] and host in err[0] and "in use" not in err[0], p.stderr


@pytest.mark.parametrize("model", ["LaiUhlrich2022", "gait2392"])
def test_launch_with_another_bundled_model_sets_up_the_whole_tab(model, tmp_path):
    """`launch.py --model M`: a tab gets every panel (the trial's frame slider is built last of the
    posture-related ones) and no failure, though the default trial is written in gait2354's names
    and signs and Figure 4 names gait2354's muscles."""
    import viser

    from tests.support.viser_ws import ViserClient

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    p = _launch(port, "--model", model, tmp=tmp_path)
    try:
        _wait_serving(p)

        async def visit():
            c = ViserClient(f"ws://127.0.0.1:{port}", viser.__version__)
            await c.connect()
            built = await c.wait(lambda: "Frame" in c.sliders or c.red_notifications, 90)
            await c.wait(lambda: False, 1.0)  # anything that fails right after
            await c.close()
            return built, c.red_notifications, c.rows

        built, failures, rows = run_isolated(visit())
        assert built and not failures, failures
        assert rows is not None and abs(rows["knee"]) == 90  # gait2392 flexes the knee negative, LaiUhlrich2022 positive
    finally:
        p.terminate()
        p.wait(10)


def test_launch_with_a_bad_session_exits_2_in_one_line(tmp_path):
    """--session: a folder that is no session, or a session with --model, is one line and status 2."""
    from explorer.trials.session import EXAMPLE_SESSION

    (tmp_path / "empty").mkdir()
    for args, says in ((["--session", str(tmp_path / "empty")], "no model (no OpenSimData/Model/*.osim)"),
                       (["--session", str(EXAMPLE_SESSION), "--model", "gait2354"], "no --model or --trial with it")):
        p = run_launch("--port", "1", *args, cwd=tmp_path)  # launch.py's main() in this process: refused before serving
        err = p.stderr.strip().splitlines()
        assert p.returncode == 2 and len(err) == 1 and err[0].startswith("error: --session") and says in err[0], p.stderr


def test_the_exports_folder_full_path_is_printed_at_start(tmp_path):
    """A relative --exports is printed as the full path the server writes into."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    p = subprocess.Popen([sys.executable, str(ROOT / "launch.py"), "--port", str(port), "--exports", "slides",
                          "--log-level", "WARNING"], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         text=True)
    try:
        _wait_serving(p)
        assert p.stdout.readline() == f"Exports are kept in {tmp_path.resolve() / 'slides'}\n"
    finally:
        p.kill()
        p.wait(10)
