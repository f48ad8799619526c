"""A lightweight client speaking viser's own websocket protocol (no browser), for load tests and benchmarks.

Wire format, as in viser.infra: the client sends one msgpack map per websocket message (the message's
fields plus "type": the message class name); the server sends windows of messages as
[8 bytes inflated size][8 bytes compressed size][zstd msgpack {"messages": [...], ...}][raw binary buffers].
A client counts as connected (its session is built) after its first ViewerCameraMessage.
"""

from __future__ import annotations

import asyncio
import contextlib
import re
import threading
import time

import msgspec.msgpack
import websockets
import zstandard

ANGLE_ROW = re.compile(r"^\|\s*(ankle|knee|hip|lumbar|pelvic tilt)\s*\|\s*(-?\d+)\s*\u00b0", re.M)


def posture_rows(markdown: str) -> dict[str, int] | None:
    """The OpenSim angle rows of the posture text ({'ankle': deg, ...}), None if `markdown` is not it."""
    rows = {k: int(v) for k, v in ANGLE_ROW.findall(markdown)}
    return rows if "ankle" in rows and "pelvic tilt" in rows else None


def decode_window(raw: bytes, dctx) -> list[dict]:
    inner = int.from_bytes(raw[:8], "little")
    size = int.from_bytes(raw[8:16], "little")
    return msgspec.msgpack.decode(dctx.decompress(raw[16:16 + size], max_output_size=inner))["messages"]


class ViserClient:
    """One tab. `on_text(client, rows, t)` is called for every posture text received (rows as posture_rows)."""

    def __init__(self, url: str, version: str, on_text=None, width=480, height=360):
        self.url, self.version, self.on_text = url, version, on_text
        self.size = (width, height)
        self.sliders: dict[str, str] = {}  # label -> uuid
        self.uploads: dict[str, str] = {}  # label -> uuid
        self.widgets: dict[str, dict] = {}  # label -> the widget's creation message (every GUI input kind)
        self.gui_values: dict[str, object] = {}  # uuid -> last value the server set
        self.text_uuid: str | None = None
        self.rows: dict | None = None
        self.notifications: list[dict] = []  # {"title", "body", "color"} as shown
        self.errors: list[str] = []
        self.t_open = self.t_gui = self.t_scene_node = self.t_text = None
        self.bytes_in = 0
        self.closed = asyncio.Event()
        self._ws = None
        self._task = None
        self._dctx = zstandard.ZstdDecompressor()

    # ------------------------------------------------------------ connection
    async def connect(self, timeout=30.0):
        self.t_open = time.perf_counter()
        self._ws = await asyncio.wait_for(websockets.connect(
            self.url, subprotocols=[f"viser-v{self.version}"], max_size=None, compression=None,
            open_timeout=timeout, ping_interval=None), timeout)
        w, h = self.size
        await self.send({"type": "ViewerCameraMessage", "wxyz": (1.0, 0.0, 0.0, 0.0), "position": (0.0, 0.7, 3.0),
                         "fov": 0.7, "near": 0.01, "far": 100.0, "image_height": h, "image_width": w,
                         "look_at": (0.0, 0.7, 0.0), "up_direction": (0.0, 1.0, 0.0)})
        self._task = asyncio.get_running_loop().create_task(self._reader())

    async def close(self):
        if self._ws is not None:
            await self._ws.close()
        if self._task is not None:
            try:
                await asyncio.wait_for(self._task, 5.0)
            except (TimeoutError, Exception):  # noqa: BLE001
                self._task.cancel()

    async def send(self, msg: dict):
        await self._ws.send(msgspec.msgpack.encode(msg))

    async def set_value(self, uuid: str, value):
        await self.send({"type": "GuiUpdateMessage", "uuid": uuid, "updates": {"value": value}})

    async def upload(self, label: str, name: str, content: bytes, part=1_000_000):
        """Upload a file through the upload button labelled `label` (as the browser does, in parts)."""
        import uuid as _uuid

        tid = str(_uuid.uuid4())
        parts = [content[i:i + part] for i in range(0, len(content), part)]
        src = self.uploads[label]
        await self.send({"type": "FileTransferStartUpload", "source_component_uuid": src, "transfer_uuid": tid,
                         "filename": name, "mime_type": "application/octet-stream", "part_count": len(parts),
                         "size_bytes": len(content)})
        for i, p in enumerate(parts):
            await self.send({"type": "FileTransferPart", "source_component_uuid": src, "transfer_uuid": tid,
                             "part_index": i, "content": p})

    # ------------------------------------------------------------ incoming
    async def _reader(self):
        try:
            async for raw in self._ws:
                t = time.perf_counter()
                self.bytes_in += len(raw)
                for m in decode_window(raw, self._dctx):
                    self._handle(m, t)
        except websockets.ConnectionClosed:
            pass
        except Exception as e:  # noqa: BLE001 - reported by the caller
            self.errors.append(f"reader: {type(e).__name__}: {e}")
        finally:
            self.closed.set()

    def _handle(self, m: dict, t: float):
        kind = m.get("type", "")
        label = m.get("props", {}).get("label") if isinstance(m.get("props"), dict) else None
        if label is not None and kind.startswith("Gui") and "uuid" in m:
            self.widgets[label] = m
        if kind == "GuiSliderMessage":
            self.sliders[m["props"]["label"]] = m["uuid"]
            self.gui_values[m["uuid"]] = m.get("value")
            self.t_gui = self.t_gui or t
        elif kind == "GuiUploadButtonMessage":
            self.uploads[m["props"]["label"]] = m["uuid"]
        elif kind == "GuiMarkdownMessage":
            self._markdown(m["uuid"], m["props"].get("_markdown", ""), t)
        elif kind == "GuiUpdateMessage":
            up = m.get("updates", {})
            if "_markdown" in up:
                self._markdown(m["uuid"], up["_markdown"], t)
            if "value" in up:
                self.gui_values[m["uuid"]] = up["value"]
        elif kind.endswith("Message") and "name" in m and str(m.get("name", "")).startswith("/model"):
            self.t_scene_node = self.t_scene_node or t
        elif kind == "NotificationShowMessage":
            p = m.get("props", {})
            self.notifications.append({"title": p.get("title", ""), "body": p.get("body", ""),
                                       "color": p.get("color")})

    def _markdown(self, uuid: str, text: str, t: float):
        if uuid != self.text_uuid and (self.text_uuid is not None or "OpenSim angle" not in text):
            return
        rows = posture_rows(text)
        if rows is None:
            return
        self.text_uuid = uuid
        self.rows = rows
        self.t_text = self.t_text or t
        if self.on_text is not None:
            self.on_text(self, rows, t)

    @property
    def red_notifications(self) -> list[dict]:
        return [n for n in self.notifications if n["color"] == "red" or " failed" in n["title"]]

    def widget(self, prefix: str) -> str:
        """The uuid of the GUI input whose label starts with `prefix`."""
        for label, m in self.widgets.items():
            if label.startswith(prefix):
                return m["uuid"]
        raise KeyError(f"no widget {prefix!r} (have {list(self.widgets)})")

    def slider(self, prefix: str) -> str:
        """The uuid of the slider whose label starts with `prefix` (e.g. '\u03b81', 'Pelvic tilt')."""
        for label, uuid in self.sliders.items():
            if label.startswith(prefix):
                return uuid
        raise KeyError(f"no slider {prefix!r} (have {list(self.sliders)})")

    async def wait(self, predicate, timeout: float, poll=0.02) -> bool:
        end = time.perf_counter() + timeout
        while time.perf_counter() < end:
            if predicate():
                return True
            if self.closed.is_set():
                return bool(predicate())
            await asyncio.sleep(poll)
        return bool(predicate())


def run_isolated(coro):
    """`asyncio.run(coro)` in a thread of its own: the browser tests' Playwright (sync API) keeps an
    event loop running in the main thread, where asyncio.run would refuse to start another."""
    out: dict = {}

    def target():
        try:
            out["value"] = asyncio.run(coro)
        except BaseException as e:  # re-raised in the caller's thread
            out["error"] = e

    t = threading.Thread(target=target, name="websocket-test")
    t.start()
    t.join()
    if "error" in out:
        raise out["error"]
    return out.get("value")


@contextlib.contextmanager
def running_app(exports_dir, **options):
    """The explorer's App in this process on a free port of 127.0.0.1 (the default model, its grid computed),
    for tests that read its tabs, threads or memory while clients talk to it; stopped afterwards."""
    import explorer
    from explorer.app.server import App
    from tests.support import free_port

    app = App(explorer.load_model(), host="127.0.0.1", port=free_port(), exports_dir=str(exports_dir), **options)
    app.cache.grid(explorer.Options())
    try:
        yield app
    finally:
        app.server.stop()


def client_for(app, **k) -> ViserClient:
    """A websocket client (not yet connected) of the in-process `app`."""
    import viser

    return ViserClient(f"ws://127.0.0.1:{app.server.get_port()}", viser.__version__, **k)
