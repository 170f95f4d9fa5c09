"""Screenshots of a page in headless Chromium, waiting until it has drawn something: the
DevTools protocol over --remote-debugging-pipe (JSON messages separated by NUL bytes on file
descriptors 3 and 4), so that nothing beyond the standard library is needed."""
from __future__ import annotations

import base64
import io
import json
import os
import shutil
import subprocess
import tempfile
import time
from typing import Optional


def find_chromium() -> Optional[str]:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


class Chromium:
    """A headless Chromium driven through the DevTools pipe."""

    def __init__(self, executable: str, width: int = 1280, height: int = 800):
        self.profile = tempfile.mkdtemp(prefix="hierslam-chromium-")
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()
        # Chromium reads commands on fd 3 and writes answers on fd 4.
        self.proc = subprocess.Popen(
            [executable, "--headless=new", "--no-sandbox", "--remote-debugging-pipe",
             "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--metrics-recording-only", "--disable-default-apps", "--no-default-browser-check",
             f"--user-data-dir={self.profile}", f"--window-size={width},{height}", "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(3, 4), preexec_fn=lambda: (os.dup2(to_chrome_r, 3), os.dup2(from_chrome_w, 4)))
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._next_id = 0
        self._buffer = b""
        self.width, self.height = width, height

    def _send(self, method: str, params: Optional[dict] = None, session: Optional[str] = None,
              timeout: float = 30.0) -> dict:
        self._next_id += 1
        msg = {"id": self._next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.time() + timeout
        while time.time() < deadline:
            while b"\0" in self._buffer:
                raw, self._buffer = self._buffer.split(b"\0", 1)
                answer = json.loads(raw)
                if answer.get("id") == self._next_id:
                    if "error" in answer:
                        raise RuntimeError(f"{method}: {answer['error']}")
                    return answer.get("result", {})
            chunk = os.read(self._from_chrome, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the DevTools pipe")
            self._buffer += chunk
        raise TimeoutError(f"{method}: no answer in {timeout} s")

    def open(self, url: str) -> str:
        target = self._send("Target.createTarget", {"url": url})["targetId"]
        session = self._send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        self._send("Emulation.setDeviceMetricsOverride",
                   {"width": self.width, "height": self.height, "deviceScaleFactor": 1, "mobile": False},
                   session=session)
        return session

    def screenshot(self, session: str) -> bytes:
        data = self._send("Page.captureScreenshot", {"format": "png"}, session=session)["data"]
        return base64.b64decode(data)

    def close(self) -> None:
        try:
            self._send("Browser.close", timeout=5)
        except Exception:  # noqa: BLE001 - closing anyway
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._to_chrome)
        os.close(self._from_chrome)
        shutil.rmtree(self.profile, ignore_errors=True)


def distinct_colours(png: bytes) -> int:
    """How many different colours a screenshot holds (a blank page has one or two)."""
    from PIL import Image
    with Image.open(io.BytesIO(png)) as im:
        return len(im.convert("RGB").getcolors(maxcolors=1 << 24) or [])


def screenshot_when_drawn(url: str, executable: str, *, min_colours: int = 64, timeout: float = 90.0,
                          settle: float = 3.0, width: int = 1280, height: int = 800) -> bytes:
    """A screenshot of `url` once it shows at least `min_colours` colours and has had `settle`
    more seconds to finish drawing (or the last one taken when `timeout` runs out)."""
    browser = Chromium(executable, width, height)
    try:
        session = browser.open(url)
        deadline = time.time() + timeout
        png = browser.screenshot(session)
        while time.time() < deadline and distinct_colours(png) < min_colours:
            time.sleep(1.0)
            png = browser.screenshot(session)
        if distinct_colours(png) >= min_colours:
            time.sleep(settle)
            png = browser.screenshot(session)
        return png
    finally:
        browser.close()


if __name__ == "__main__":  # the README's screenshot: python3 headless_chromium.py URL OUT.png [W H]
    import sys
    url, out = sys.argv[1], sys.argv[2]
    w, h = (int(sys.argv[3]), int(sys.argv[4])) if len(sys.argv) > 4 else (1600, 900)
    chromium = find_chromium()
    if not chromium:
        sys.exit("chromium not found (apt-get install chromium)")
    with open(out, "wb") as f:
        f.write(screenshot_when_drawn(url, chromium, settle=8.0, width=w, height=h))
