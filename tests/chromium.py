"""Headless Chromium over the DevTools protocol: open a page, wait, take a screenshot.

`chromium --screenshot` shoots as soon as the page's load event fires, before Rerun's
web viewer (WASM, WebGL) has started; this waits as long as asked. Used by the serve
test and, by hand, for the screenshot in docs/your-repository.md:

    python tests/chromium.py URL out.png [SECONDS]
"""

from __future__ import annotations

import asyncio
import base64
import json
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request

BROWSERS = ("chromium", "chromium-browser", "google-chrome")


def browser() -> str | None:
    return next((b for b in BROWSERS if shutil.which(b)), None)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _shoot(ws_url: str, url: str, wait: float, out: str, size) -> None:
    import websockets

    async with websockets.connect(ws_url, max_size=None) as ws:
        n = 0

        async def call(method, **params):
            nonlocal n
            n += 1
            await ws.send(json.dumps({"id": n, "method": method, "params": params}))
            while True:
                msg = json.loads(await ws.recv())
                if msg.get("id") == n:
                    return msg.get("result", {})

        await call("Emulation.setDeviceMetricsOverride", width=size[0], height=size[1],
                   deviceScaleFactor=1, mobile=False)
        await call("Page.navigate", url=url)
        await asyncio.sleep(wait)
        shot = await call("Page.captureScreenshot", format="png")
        with open(out, "wb") as f:
            f.write(base64.b64decode(shot["data"]))


def screenshot(url: str, out: str, wait: float = 20.0, size=(1600, 900)) -> None:
    exe = browser()
    if exe is None:
        raise RuntimeError("no Chromium installed")
    port = _free_port()
    with tempfile.TemporaryDirectory() as profile:
        proc = subprocess.Popen([exe, "--headless", "--no-sandbox", f"--remote-debugging-port={port}",
                                 f"--user-data-dir={profile}", "--enable-unsafe-swiftshader",
                                 "--use-angle=swiftshader", f"--window-size={size[0]},{size[1]}",
                                 "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 30
            while True:
                try:
                    pages = json.load(urllib.request.urlopen(f"http://127.0.0.1:{port}/json", timeout=2))
                    ws = next(p["webSocketDebuggerUrl"] for p in pages if p.get("type") == "page")
                    break
                except (OSError, StopIteration, ValueError):
                    if time.monotonic() > deadline:
                        raise RuntimeError("Chromium's DevTools did not answer") from None
                    time.sleep(0.3)
            asyncio.run(_shoot(ws, url, wait, out, size))
        finally:
            proc.terminate()
            proc.wait(timeout=20)


if __name__ == "__main__":
    screenshot(sys.argv[1], sys.argv[2], float(sys.argv[3]) if len(sys.argv) > 3 else 20.0)
