"""explorer/app/viser_door.py: the version check, the door being the only one; a scene change sent the fast
way is the very message viser's own setter sends, and the handle reads back what the browser was sent."""


import numpy as np
import pytest
import viser

from explorer.app.viser_door import send, send_arrays
from tests.support import free_port


@pytest.fixture(scope="module")
def server():
    srv = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    yield srv
    srv.stop()


def _capture(api):
    sent = []
    orig = api._websock_interface.queue_message
    api._websock_interface.queue_message = lambda m: (sent.append(m), orig(m))
    return sent, lambda: setattr(api._websock_interface, "queue_message", orig)


def _fields(m):
    d = {k: v for k, v in vars(m).items() if k not in ("name", "_cached_redundancy_key")}
    return type(m).__name__, {k: (v.tolist() if isinstance(v, np.ndarray) else
                                  {kk: np.asarray(vv).tolist() for kk, vv in v.items()} if isinstance(v, dict) else v)
                              for k, v in d.items()}


CASES = [
    ("icosphere", "position", np.array([0.1, 0.2, 0.3])),
    ("icosphere", "wxyz", np.array([np.cos(0.2), 0.0, np.sin(0.2), 0.0])),
    ("lines", "points", np.arange(18, dtype=np.float64).reshape(3, 2, 3) / 10),
    ("lines", "colors", np.arange(18, dtype=np.uint8).reshape(3, 2, 3) * 10),
    ("mesh", "vertices", np.arange(12, dtype=np.float32).reshape(4, 3) / 7),
    ("label", "position", (0.5, 0.25, 0.0)),
    ("batched", "batched_positions", np.arange(9, dtype=np.float64).reshape(3, 3) / 10),
]


def _make(scene, kind, name):
    if kind == "icosphere":
        return scene.add_icosphere(name, radius=0.02)
    if kind == "lines":
        return scene.add_line_segments(name, np.zeros((3, 2, 3)), np.zeros((3, 2, 3), np.uint8))
    if kind == "mesh":
        return scene.add_mesh_simple(name, np.zeros((4, 3), np.float32), np.array([[0, 1, 2], [0, 2, 3]], np.uint32))
    if kind == "batched":
        return scene.add_batched_meshes_simple(name, np.zeros((4, 3), np.float32), np.array([[0, 1, 2], [0, 2, 3]],
                                               np.uint32), batched_wxyzs=np.tile([1.0, 0, 0, 0], (3, 1)),
                                               batched_positions=np.zeros((3, 3)))
    return scene.add_label(name, "x", position=(0, 0, 0))


@pytest.mark.parametrize("kind, prop, value", CASES)
def test_send_queues_what_the_viser_setter_queues(server, kind, prop, value):
    a, b = _make(server.scene, kind, f"/a_{kind}_{prop}"), _make(server.scene, kind, f"/b_{kind}_{prop}")
    sent, undo = _capture(server.scene)
    try:
        setattr(a, prop, value)
        send(b, prop, value)
    finally:
        undo()
    assert len(sent) == 2
    assert _fields(sent[0]) == _fields(sent[1])
    assert sent[1].name == b.name
    assert np.array_equal(getattr(a, prop), getattr(b, prop))
    assert np.asarray(getattr(b, prop)).dtype == np.asarray(getattr(a, prop)).dtype


def test_the_wire_copy_is_not_the_handles_own(server):
    """A later change of the handle's value (viser updates same-shape arrays in place) cannot alter a
    message still waiting to be serialised, nor can the caller's array."""
    h = _make(server.scene, "lines", "/c_lines")
    sent, undo = _capture(server.scene)
    value = np.ones((3, 2, 3))
    try:
        send(h, "points", value)
    finally:
        undo()
    wire = sent[0].updates["points"]
    h.points[:] = 5.0
    value[:] = 7.0
    assert np.all(wire == 1.0)


def test_several_array_properties_go_in_one_message_with_what_each_setter_would_send(server):
    a, b = _make(server.scene, "lines", "/e_lines"), _make(server.scene, "lines", "/f_lines")
    points, colors = np.arange(18, dtype=np.float64).reshape(3, 2, 3) / 10, np.arange(18, dtype=np.uint8).reshape(3, 2, 3)
    sent, undo = _capture(server.scene)
    try:
        a.points, a.colors = points, colors
        assert send_arrays(b, {"points": points, "colors": colors})
    finally:
        undo()
    assert len(sent) == 3 and type(sent[2]).__name__ == "SceneNodeUpdateMessage" and sent[2].name == b.name
    assert {**sent[0].updates, **sent[1].updates}.keys() == sent[2].updates.keys()
    for prop in ("points", "colors"):
        assert np.array_equal(getattr(a, prop), getattr(b, prop)) and getattr(a, prop).dtype == getattr(b, prop).dtype
        assert np.array_equal(sent[2].updates[prop], getattr(a, prop))
    label = _make(server.scene, "label", "/g_label")
    assert not send_arrays(label, {"position": (1.0, 2.0, 3.0)})  # not an array property: nothing sent, the caller sets it


def test_a_removed_node_is_refused_as_viser_refuses_it(server):
    h = _make(server.scene, "icosphere", "/d_ico")
    h.remove()
    with pytest.raises(RuntimeError):
        send(h, "position", (1.0, 2.0, 3.0))



def test_the_installed_viser_is_in_the_tested_range_and_pyproject_pins_it():
    import tomllib

    from explorer.app import viser_door
    from tests.support import ROOT

    viser_door.check_version()  # the installed one passes
    lo, hi = viser_door.TESTED
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    assert f"viser>={lo},<{hi}" in deps


@pytest.mark.parametrize("found", ["1.1.0", "1.2.0", "2.0.0", "0.9"])
def test_a_viser_outside_the_tested_range_is_refused_by_name(found):
    from explorer.app import viser_door

    with pytest.raises(viser_door.ViserVersionError, match=f"viser {found} is installed; the explorer is tested with"):
        viser_door.check_version(found)


def test_only_the_door_touches_viser_internals():
    """viser's private names (_messages, _impl, _websock..., _queue...) appear in viser_door.py alone."""
    import re

    from tests.support import ROOT

    private = re.compile(r"viser import _messages|\._(websock|impl\b|queue_|gui_input|live_connections|image\b|incoming)")
    offenders = [str(p.relative_to(ROOT)) for p in (ROOT / "explorer").rglob("*.py")
                 if p.name != "viser_door.py" and private.search(p.read_text())]
    assert offenders == []


def test_upload_files_gives_each_file_once_in_order(server):
    """viser sets the button's value per finished upload, then runs the callbacks later: each file is kept."""
    from viser import UploadedFile

    from explorer.app.viser_door import upload_files

    b = server.gui.add_upload_button("Upload")
    take = upload_files(b)
    impl = vars(b)["_impl"]  # as viser's _finish_file_upload does, twice before any callback ran
    impl.value = UploadedFile("a.osim", b"1")
    impl.value = UploadedFile("b.osim", b"2")
    assert b.value.name == "b.osim"
    assert [take().name, take().name] == ["a.osim", "b.osim"]
    assert take().name == "b.osim"  # none left: the button's value


def test_handles_share_their_props_type_hints_and_setting_a_property_still_checks_it(server):
    import typing

    from explorer.app.viser_door import share_prop_hints

    share_prop_hints()
    a, b = server.gui.add_markdown("a"), server.gui.add_markdown("b")
    assert a._prop_hints is b._prop_hints  # one table per props class, not one per handle
    assert a._prop_hints == typing.get_type_hints(type(a._impl.props))
    a.content = "changed"
    assert a.content == "changed" and b.content == "b"
    s = server.gui.add_slider("s", min=0.0, max=10.0, step=1.0, initial_value=1.0)
    s.max = 20  # cast by the hint, as viser does
    assert s.max == 20.0
    a.remove(), b.remove(), s.remove()


def test_a_tabs_own_widgets_queue_no_echo_for_other_clients():
    from types import SimpleNamespace

    from viser import _messages

    from explorer.app.viser_door import guard_gui_messages

    impl = SimpleNamespace(sync_cb=lambda *a: pytest.fail("echo queued"))
    handle = SimpleNamespace(_impl=impl)
    client = SimpleNamespace(gui=SimpleNamespace(_gui_input_handle_from_uuid={"u": handle}),
                             _websock_connection=SimpleNamespace(_incoming_handlers={}))
    seen = []
    guard_gui_messages(client, lambda h, updates: seen.append((h, dict(updates))), lambda *a: True)
    check = client._websock_connection._incoming_handlers[_messages.GuiUpdateMessage][0]
    check(0, _messages.GuiUpdateMessage("u", {"value": 3.0}))
    assert seen == [(handle, {"value": 3.0})] and impl.sync_cb is None


def test_share_port_lets_two_servers_listen_on_one_port():
    """A room's workers: two viser servers on one port (SO_REUSEPORT), each answering (in a process of its own:
    the patch stays in the process that made it)."""
    import subprocess
    import sys
    import textwrap

    from tests.support import ROOT

    code = textwrap.dedent(f"""
        import socket, viser
        from explorer.app.viser_door import share_port
        share_port()
        a = viser.ViserServer(host="127.0.0.1", port={free_port()}, verbose=False)
        b = viser.ViserServer(host="127.0.0.1", port=a.get_port(), verbose=False)
        assert a.get_port() == b.get_port(), (a.get_port(), b.get_port())
        for _ in range(8):
            with socket.create_connection(("127.0.0.1", a.get_port()), timeout=5):
                pass
        a.stop(); b.stop()
        print("shared", a.get_port())
    """)
    p = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and "shared" in p.stdout, p.stderr[-1500:]
