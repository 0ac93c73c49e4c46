"""A headless Chromium driven over the DevTools protocol, for the browser tests.

Debian's ``chromium`` (``make browser`` installs it as root when missing); WebGL through ANGLE on
SwiftShader. The network is cut: every host name fails to resolve except 127.0.0.1, and any
other address goes to a proxy that does not exist, so a page only loads what 127.0.0.1 serves
(and what it carries inline). The page's requests are recorded, so a test can also assert that
nothing else was even asked for.
"""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import subprocess
import tempfile
import threading
import time
import urllib.request

import numpy as np

CHROMIUM_NAMES = ("chromium", "chromium-browser")


def chromium_path() -> str | None:
    """The Chromium binary, or ``None``."""
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    return None


def skip_reason() -> str | None:
    """Why the browser tests cannot run here, or ``None``."""
    if chromium_path() is None:
        return "no chromium on PATH (as root, `make browser` installs Debian's package)"
    try:
        import websocket  # noqa: F401
    except ImportError:
        return "websocket-client missing (pip install -e '.[test]')"
    return None


class Page:
    """One tab: commands in order, events collected."""

    def __init__(self, ws_url: str) -> None:
        import websocket

        self._ws = websocket.create_connection(ws_url, timeout=30, suppress_origin=True)
        self._next = 0
        self.events: list[dict] = []
        for domain in ("Page", "Runtime", "Log", "Network"):
            self.send(f"{domain}.enable")

    def send(self, method: str, params: dict | None = None, timeout: float = 30.0) -> dict:
        self._next += 1
        ident = self._next
        self._ws.send(json.dumps({"id": ident, "method": method, "params": params or {}}))
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            message = json.loads(self._ws.recv())
            if message.get("id") == ident:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            if "method" in message:
                self.events.append(message)
        raise TimeoutError(method)

    def pump(self, seconds: float) -> None:
        """Collect events for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.evaluate("1")
            time.sleep(0.05)

    def navigate(self, url: str, timeout: float = 30.0) -> None:
        self.send("Page.navigate", {"url": url})
        self.wait_for("document.readyState === 'complete'", timeout)

    def evaluate(self, expression: str):
        result = self.send(
            "Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": True}
        )
        if "exceptionDetails" in result:
            raise RuntimeError(f"{expression}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 20.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.1)
        raise TimeoutError(f"waited {timeout} s for {expression}")

    def screenshot(self) -> np.ndarray:
        """``(H, W, 3)`` uint8 pixels of the viewport."""
        from PIL import Image

        data = base64.b64decode(self.send("Page.captureScreenshot", {"format": "png"})["data"])
        self.last_png = data
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def console_errors(self) -> list[str]:
        """JavaScript exceptions, console.error calls and error log entries seen so far."""
        out = []
        for e in self.events:
            method, p = e["method"], e.get("params", {})
            if method == "Runtime.exceptionThrown":
                out.append(json.dumps(p["exceptionDetails"])[:500])
            elif method == "Runtime.consoleAPICalled" and p.get("type") in ("error", "assert"):
                out.append(" ".join(str(a.get("value", a.get("description", ""))) for a in p.get("args", [])))
            elif method == "Log.entryAdded" and p["entry"].get("level") == "error":
                out.append(f"{p['entry'].get('text')} {p['entry'].get('url', '')}")
        return out

    def requested_urls(self) -> list[str]:
        return [
            e["params"]["request"]["url"] for e in self.events if e["method"] == "Network.requestWillBeSent"
        ]

    def close(self) -> None:
        self._ws.close()


class Browser:
    """A headless Chromium with the network cut (see the module's docstring)."""

    def __init__(self, width: int = 1280, height: int = 800) -> None:
        binary = chromium_path()
        assert binary is not None
        self._profile = tempfile.mkdtemp(prefix="vhwalkgen-chromium-")
        args = [
            binary,
            "--headless",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--no-first-run",
            "--no-default-browser-check",
            "--disable-extensions",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--remote-debugging-port=0",
            "--remote-allow-origins=*",
            f"--user-data-dir={self._profile}",
            f"--window-size={width},{height}",
            "--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1",
            "--proxy-server=http://127.0.0.1:9",
            "--proxy-bypass-list=127.0.0.1",
            "about:blank",
        ]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            args.insert(1, "--no-sandbox")  # Chromium refuses to run as root with its sandbox
        self._process = subprocess.Popen(args, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
        self.port = self._read_port()

    def _read_port(self) -> int:
        found: list[int] = []
        lines: list[str] = []

        def read() -> None:
            assert self._process.stderr is not None
            for line in self._process.stderr:
                lines.append(line)
                if "DevTools listening on ws://" in line and not found:
                    found.append(int(line.split("ws://", 1)[1].split("/", 1)[0].rsplit(":", 1)[1]))

        threading.Thread(target=read, daemon=True).start()
        deadline = time.monotonic() + 30
        while not found and time.monotonic() < deadline:
            if self._process.poll() is not None:
                break
            time.sleep(0.05)
        if not found:
            self.close()
            raise RuntimeError("chromium did not start: " + "".join(lines[-20:]))
        return found[0]

    def new_page(self) -> Page:
        with urllib.request.urlopen(
            urllib.request.Request(f"http://127.0.0.1:{self.port}/json/new?about:blank", method="PUT"),
            timeout=10,
        ) as response:
            target = json.load(response)
        return Page(target["webSocketDebuggerUrl"])

    def close(self) -> None:
        if self._process.poll() is None:
            self._process.terminate()
            try:
                self._process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._process.kill()
                self._process.wait()
        shutil.rmtree(self._profile, ignore_errors=True)


def pixel_spread(pixels: np.ndarray) -> float:
    """Standard deviation of the pixels' grey level (0 for a blank image)."""
    return float(pixels.astype(float).mean(axis=2).std())
