"""A real headless browser for the report tests: the system's Chromium, driven through the
DevTools protocol over a pipe (``--remote-debugging-pipe``: JSON messages separated by NUL on
file descriptors 3 and 4), with the standard library only.

:func:`render` opens a page, waits until it has loaded, and returns what a person would see:
whether every image decoded, whether the verdict is visible, the console errors and exceptions,
and a screenshot (PNG).
"""

from __future__ import annotations

import base64
import contextlib
import json
import os
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--remote-debugging-pipe",
)
"""How the tests start Chromium: headless, offline, a fresh profile (added by :func:`render`)."""

CHECK_PAGE = """(() => {
  const images = Array.from(document.images);
  const broken = images.filter(i => !i.complete || i.naturalWidth === 0).map(i => i.alt);
  const v = document.getElementById("verdict");
  let visible = false, text = "";
  if (v) {
    const r = v.getBoundingClientRect(), s = getComputedStyle(v);
    visible = r.width > 0 && r.height > 0 && s.visibility !== "hidden" && s.display !== "none"
      && r.top < window.innerHeight;
    text = v.innerText;
  }
  const external = Array.from(document.querySelectorAll("[src],[href]"))
    .map(e => e.getAttribute("src") || e.getAttribute("href"))
    .filter(u => !u.startsWith("data:") && !u.startsWith("#"));
  return JSON.stringify({images: images.length, broken, visible, text, external,
                         title: document.title, height: document.body.scrollHeight});
})()"""


def chromium() -> str | None:
    """The system Chromium (Debian's ``chromium`` package), or None."""
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if os.access("/usr/bin/chromium", os.X_OK) else None


@dataclass
class Rendering:
    """What the browser made of a page."""

    images: int
    broken: list[str]
    verdict_visible: bool
    verdict_text: str
    external: list[str]
    title: str
    errors: list[str] = field(default_factory=list)
    screenshot: bytes = b""


class _Pipe:
    """The DevTools protocol over Chromium's pipe: commands out on fd 3, replies on fd 4."""

    def __init__(self, executable: str, profile: Path) -> None:
        to_browser, self._out = os.pipe()
        self._in, from_browser = os.pipe()

        def child_fds() -> None:  # in the child: our pipe ends as its fds 3 and 4
            a, b = os.dup(to_browser), os.dup(from_browser)  # either may be 3 or 4 already
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [executable, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            close_fds=False,  # only inheritable fds survive exec: 0-2 and the two above
            preexec_fn=child_fds,
        )
        os.close(to_browser)
        os.close(from_browser)
        self._buffer = b""
        self._next = 0
        self.events: list[dict[str, Any]] = []

    def send(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        self._next += 1
        message: dict[str, Any] = {"id": self._next, "method": method, "params": params or {}}
        if session:
            message["sessionId"] = session
        os.write(self._out, json.dumps(message).encode() + b"\0")
        while True:
            reply = self._read()
            if reply.get("id") == self._next:
                if "error" in reply:
                    raise RuntimeError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def _read(self, timeout: float = 30.0) -> dict[str, Any]:
        import select

        deadline = time.monotonic() + timeout
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._in], [], [], left)[0]:
                raise TimeoutError("Chromium did not answer within 30 s")
            chunk = os.read(self._in, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed its DevTools pipe")
            self._buffer += chunk
        raw, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(raw)

    def wait_for(self, method: str, session: str, timeout: float = 30.0) -> None:
        deadline = time.monotonic() + timeout
        while not any(e.get("method") == method for e in self.events):
            self.events.append(self._read(max(0.1, deadline - time.monotonic())))

    def close(self) -> None:
        with contextlib.suppress(OSError, RuntimeError, TimeoutError):
            self.send("Browser.close")
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait(timeout=10)
        for fd in (self._in, self._out):
            with contextlib.suppress(OSError):
                os.close(fd)


def render(page: Path, width: int = 1200, height: int = 1600) -> Rendering:
    """Open ``page`` (a local file) in headless Chromium with a fresh profile and no network,
    and return what rendered (:class:`Rendering`), console errors and exceptions included."""
    executable = chromium()
    if executable is None:
        raise RuntimeError("no Chromium: apt-get install chromium (.ci/run does)")
    with tempfile.TemporaryDirectory(prefix="hydrocosim-chromium-") as profile:
        pipe = _Pipe(executable, Path(profile))
        try:
            target = pipe.send("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = pipe.send("Target.attachToTarget", {"targetId": target, "flatten": True})[
                "sessionId"
            ]
            for domain in ("Page", "Runtime", "Log"):
                pipe.send(f"{domain}.enable", session=session)
            pipe.send(
                "Emulation.setDeviceMetricsOverride",
                {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False},
                session=session,
            )
            pipe.events.clear()
            pipe.send("Page.navigate", {"url": page.resolve().as_uri()}, session=session)
            pipe.wait_for("Page.loadEventFired", session)
            result = pipe.send(
                "Runtime.evaluate", {"expression": CHECK_PAGE, "returnByValue": True}, session
            )
            state = json.loads(result["result"]["value"])
            shot = pipe.send("Page.captureScreenshot", {"format": "png"}, session=session)
            errors = []
            for e in pipe.events:
                method, params = e.get("method"), e.get("params", {})
                if method == "Runtime.exceptionThrown":
                    errors.append(str(params.get("exceptionDetails", {}).get("text")))
                elif method == "Runtime.consoleAPICalled" and params.get("type") == "error":
                    errors.append(str(params.get("args")))
                elif method == "Log.entryAdded" and params.get("entry", {}).get("level") == "error":
                    errors.append(str(params["entry"].get("text")))
        finally:
            pipe.close()
    return Rendering(
        images=state["images"],
        broken=state["broken"],
        verdict_visible=state["visible"],
        verdict_text=state["text"],
        external=state["external"],
        title=state["title"],
        errors=errors,
        screenshot=base64.b64decode(shot["data"]),
    )
