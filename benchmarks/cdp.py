"""A minimal Chrome DevTools protocol client for the distribution's headless Chromium.

One browser process with a fresh profile folder, one page session on it (flat sessions over
the browser's websocket, ``websocket-client``). Used by ``benchmarks/viewer.py`` and by the
browser test of ``eace view`` (``tests/plotting/test_viewer.py``).
"""

from __future__ import annotations

import base64
import io
import json
import subprocess
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
from numpy.typing import NDArray

CHROMIUM = "/usr/bin/chromium"
"""The Debian package's browser."""

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-port=0",
)
"""Headless, software WebGL (SwiftShader), nothing fetched behind the page's back."""


class DevTools:
    """One headless Chromium with its own profile folder, and one page session on it."""

    def __init__(self, profile: Path, *, chromium: str = CHROMIUM, timeout: float = 20.0) -> None:
        import websocket

        self.proc = subprocess.Popen(
            [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        self.ws: Any = None
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + timeout
        while not (port_file.exists() and len(port_file.read_text().split()) == 2):
            if time.monotonic() > deadline or self.proc.poll() is not None:
                self.close()
                raise RuntimeError(f"{chromium} did not open its DevTools port")
            time.sleep(0.05)
        port, path = port_file.read_text().split()
        self.ws = websocket.create_connection(f"ws://127.0.0.1:{port}{path}", timeout=timeout)
        self.events: list[dict[str, Any]] = []
        self._id = 0
        target = self.send("Target.createTarget", url="about:blank", session=None)["targetId"]
        self.session = self.send(
            "Target.attachToTarget", targetId=target, flatten=True, session=None
        )["sessionId"]

    def __enter__(self) -> DevTools:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def send(self, method: str, session: str | None = "page", **params: Any) -> dict[str, Any]:
        """Send one command and return its result (events met meanwhile are kept)."""
        self._id += 1
        msg: dict[str, Any] = {"id": self._id, "method": method, "params": params}
        if session is not None:
            msg["sessionId"] = self.session
        self.ws.send(json.dumps(msg))
        while True:
            reply = json.loads(self.ws.recv())
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return dict(reply.get("result", {}))
            self.events.append(reply)

    def wait_event(self, method: str, timeout: float = 20.0) -> None:
        """Read events until one named ``method`` has arrived."""
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == method for e in self.events):
            if time.monotonic() > deadline:
                raise TimeoutError(method)
            self.events.append(json.loads(self.ws.recv()))

    def js(self, expression: str) -> Any:
        """Evaluate ``expression`` in the page (promises awaited) and return its value."""
        r = self.send(
            "Runtime.evaluate", expression=expression, awaitPromise=True, returnByValue=True
        )
        if "exceptionDetails" in r:
            raise RuntimeError(r["exceptionDetails"])
        return r["result"].get("value")

    def version(self) -> str:
        """The browser's product string (``Browser.getVersion``), e.g. ``Chrome/156.0.8078.149``."""
        return str(self.send("Browser.getVersion", session=None)["product"])

    def screenshot_png(self, clip: dict[str, float] | None = None) -> bytes:
        """A PNG of the viewport, or of ``clip`` (x, y, width, height in CSS pixels)."""
        params: dict[str, Any] = {"format": "png"}
        if clip is not None:
            params["clip"] = {**clip, "scale": 1}
        return base64.b64decode(self.send("Page.captureScreenshot", **params)["data"])

    def screenshot(self, clip: dict[str, float]) -> NDArray[np.uint8]:
        """The pixels of ``clip`` as an RGB array ``(height, width, 3)``."""
        from PIL import Image

        img = Image.open(io.BytesIO(self.screenshot_png(clip))).convert("RGB")
        return np.asarray(img)

    def click(self, x: float, y: float) -> None:
        """A left click at viewport coordinates ``(x, y)``."""
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.send("Input.dispatchMouseEvent", type=kind, x=x, y=y, button="left", clickCount=1)

    def close(self) -> None:
        """Close the connection and end the browser process."""
        if self.ws is not None:
            self.ws.close()
            self.ws = None
        self.proc.terminate()
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def console_errors(events: list[dict[str, Any]]) -> list[str]:
    """Uncaught exceptions, ``console.error``/``console.assert`` calls and error log entries."""
    out = []
    for e in events:
        p = e.get("params", {})
        if e.get("method") == "Runtime.exceptionThrown":
            out.append(str(p["exceptionDetails"]))
        elif e.get("method") == "Runtime.consoleAPICalled" and p["type"] in ("error", "assert"):
            out.append(" ".join(str(a.get("value", a.get("description"))) for a in p["args"]))
        elif e.get("method") == "Log.entryAdded" and p["entry"]["level"] == "error":
            out.append(p["entry"]["text"])
    return out


def network_requests(events: list[dict[str, Any]]) -> list[str]:
    """URLs the page requested beyond ``file:``, ``data:``, ``blob:`` and ``about:``."""
    urls = [
        e["params"]["request"]["url"]
        for e in events
        if e.get("method") == "Network.requestWillBeSent"
    ]
    return [u for u in urls if not u.startswith(("file:", "data:", "blob:", "about:"))]
