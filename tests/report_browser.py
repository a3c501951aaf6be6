"""Open the Snakemake report in real headless Chromium and show one of its figures.

A minimal Chrome DevTools Protocol client over ``--remote-debugging-pipe`` (standard
library only: no browser download, no driver, works offline with Debian's ``chromium``),
and the clicks a person makes in the report (Snakemake 9's React page): the result
category in the menu, the subcategory, then the row's eye button, which displays the
embedded figure. Used by ``tests/test_workflow.py``; also a command for a ``make demo``
report::

    .venv/bin/python tests/report_browser.py results/report.html shot.png \\
        [CATEGORY SUBCATEGORY LABEL]   # default: Mechanics vf displacement; SUBCATEGORY
                                       # '-' for a category with only one; LABEL
                                       # comma-separated values of the row's labels
"""

from __future__ import annotations

import base64
import fcntl
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHROMIUM = shutil.which("chromium") or (
    "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None
)
VIEWPORT = (1600, 900)


class CDPError(RuntimeError):
    pass


class Chromium:
    """Headless Chromium driven through the DevTools pipe (fds 3 and 4 of the browser)."""

    def __init__(self, profile: Path, executable: str | None = None, timeout: float = 60.0):
        executable = executable or CHROMIUM
        if executable is None:
            raise FileNotFoundError("chromium not found (Debian: apt-get install chromium)")
        self.timeout = timeout
        cmd_r, self._cmd_w = os.pipe()  # we write commands, the browser reads its fd 3
        self._resp_r, resp_w = os.pipe()  # the browser writes its fd 4, we read

        def pipes_to_3_and_4():  # in the child; dup2 makes them inheritable
            a = fcntl.fcntl(cmd_r, fcntl.F_DUPFD, 10)  # out of the way of 3 and 4 first
            b = fcntl.fcntl(resp_w, fcntl.F_DUPFD, 10)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._log = tempfile.TemporaryFile()
        self.proc = subprocess.Popen(
            [
                executable,
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--remote-debugging-pipe",
                "--no-first-run",
                "--disable-background-networking",
                "--disable-component-update",
                "--disable-sync",
                "--hide-scrollbars",
                f"--user-data-dir={profile}",
                f"--window-size={VIEWPORT[0]},{VIEWPORT[1]}",
                "about:blank",
            ],
            stdin=subprocess.DEVNULL,
            stdout=self._log,
            stderr=self._log,
            preexec_fn=pipes_to_3_and_4,
            close_fds=False,  # our other descriptors are non-inheritable anyway (PEP 446)
        )
        os.close(cmd_r)
        os.close(resp_w)
        self._buf = b""
        self._id = 0
        self.events: list[dict] = []
        self.session: str | None = None

    # ---------------------------------------------------------------------- transport
    def _browser_log(self) -> str:
        self._log.seek(0)
        return self._log.read().decode(errors="replace")[-3000:]

    def _read_message(self, deadline: float) -> dict:
        while b"\0" not in self._buf:
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError("no answer from Chromium")
            if select.select([self._resp_r], [], [], left)[0]:
                chunk = os.read(self._resp_r, 1 << 20)
                if not chunk:
                    raise CDPError("Chromium closed the pipe:\n" + self._browser_log())
                self._buf += chunk
        raw, self._buf = self._buf.split(b"\0", 1)
        return json.loads(raw)

    def send(self, method: str, params: dict | None = None, *, browser: bool = False) -> dict:
        """One command (to the page's session unless ``browser``); events are kept."""
        self._id += 1
        msg = {"id": self._id, "method": method, "params": params or {}}
        if self.session and not browser:
            msg["sessionId"] = self.session
        try:
            os.write(self._cmd_w, json.dumps(msg).encode() + b"\0")
        except BrokenPipeError:
            raise CDPError("Chromium exited:\n" + self._browser_log()) from None
        deadline = time.monotonic() + self.timeout
        while True:
            reply = self._read_message(deadline)
            if reply.get("id") == self._id:
                if "error" in reply:
                    raise CDPError(f"{method}: {reply['error']}")
                return reply.get("result", {})
            self.events.append(reply)

    def wait_event(self, method: str) -> dict:
        deadline = time.monotonic() + self.timeout
        while True:
            for i, event in enumerate(self.events):
                if event.get("method") == method:
                    return self.events.pop(i)
            self.events.append(self._read_message(deadline))

    # ---------------------------------------------------------------------- page
    def open(self, url: str, size: tuple[int, int] = VIEWPORT) -> None:
        target = self.send("Target.createTarget", {"url": "about:blank"}, browser=True)
        attached = self.send(
            "Target.attachToTarget", {"targetId": target["targetId"], "flatten": True}, browser=True
        )
        self.session = attached["sessionId"]
        self.send("Page.enable")
        self.send("Runtime.enable")  # page exceptions arrive as Runtime.exceptionThrown
        self.send(
            "Emulation.setDeviceMetricsOverride",
            {"width": size[0], "height": size[1], "deviceScaleFactor": 1, "mobile": False},
        )
        self.send("Page.navigate", {"url": url})
        self.wait_event("Page.loadEventFired")

    def evaluate(self, expression: str, await_promise: bool = False):
        res = self.send(
            "Runtime.evaluate",
            {"expression": expression, "returnByValue": True, "awaitPromise": await_promise},
        )
        if "exceptionDetails" in res:
            raise CDPError(f"{expression[:200]}\n{res['exceptionDetails']}")
        return res["result"].get("value")

    def wait_for(self, expression: str, timeout: float = 20.0):
        """Poll a JavaScript expression until it is truthy; return its value."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            time.sleep(0.05)
        raise TimeoutError(f"never true in the page: {expression}")

    def wait_painted(self, image: str = "null") -> None:
        """Return once the page has painted a frame after what it laid out so far.

        ``image``: a JavaScript expression for an ``<img>`` (or null) decoded first. The
        first of two animation frames runs before the next paint, the second after it;
        the wait is bounded by the client's timeout (:meth:`send`).
        """
        self.evaluate(_PAINTED % image, await_promise=True)

    def click(self, x: float, y: float) -> None:
        """A real left click (mouse down and up) at viewport coordinates."""
        for kind in ("mousePressed", "mouseReleased"):
            self.send(
                "Input.dispatchMouseEvent",
                {"type": kind, "x": x, "y": y, "button": "left", "clickCount": 1},
            )

    def screenshot(self, path: Path) -> Path:
        data = self.send("Page.captureScreenshot", {"format": "png"})["data"]
        path.write_bytes(base64.b64decode(data))
        return path

    def page_errors(self) -> list[str]:
        return [
            json.dumps(e["params"]["exceptionDetails"])[:500]
            for e in self.events
            if e.get("method") == "Runtime.exceptionThrown"
        ]

    def close(self) -> None:
        try:
            self.send("Browser.close", browser=True)
        except (CDPError, OSError, TimeoutError):
            pass
        try:
            self.proc.wait(timeout=15)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        os.close(self._cmd_w)
        os.close(self._resp_r)
        self._log.close()

    def __enter__(self) -> Chromium:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


# -------------------------------------------------------------------------- the report
_CENTRE = """(() => {
  const el = %s;
  if (!el) return null;
  el.scrollIntoView({block: "center"});
  const r = el.getBoundingClientRect();
  return r.width > 0 && r.height > 0 ? [r.x + r.width / 2, r.y + r.height / 2] : null;
})()"""

# the figure the content pane displays: an <img> with an embedded PNG (the logo is SVG)
_FIGURE_IMG = (
    "Array.from(document.querySelectorAll('#app img'))"
    ".find(i => i.src.startsWith('data:image/png'))"
)
_FIGURE = (
    "(() => {\n  const img = "
    + _FIGURE_IMG
    + """;
  if (!img || !img.complete || img.naturalWidth === 0) return null;
  const r = img.getBoundingClientRect();
  return {natural: [img.naturalWidth, img.naturalHeight],
          rect: [r.x, r.y, r.width, r.height],
          filename: (img.src.match(/filename=([^;,]*)/) || [null, null])[1]};
})()"""
)

# resolves once an <img> (or null) is decoded and a frame has been painted after that
_PAINTED = """(async () => {
  const img = %s;
  if (img) await img.decode();
  await new Promise(painted => requestAnimationFrame(() => requestAnimationFrame(painted)));
  return true;
})()"""

# every PNG result of the report, decoded by the browser from its data: URI
DECODE_ALL_PNGS = """Promise.all(Object.entries(results)
  .filter(([path, r]) => r.data_uri.startsWith('data:image/png'))
  .map(async ([path, r]) => {
    const img = new Image();
    img.src = r.data_uri;
    await img.decode();
    return [path, img.naturalWidth, img.naturalHeight];
  }))"""


def _menu_item(text: str) -> str:
    return _CENTRE % (
        "Array.from(document.querySelectorAll('#app a'))"
        f".find(a => a.textContent.trim() === {json.dumps(text)})"
    )


def _eye_button(labels: list[str]) -> str:
    """The first action button (the eye: display) of the row that has all the labels."""
    return _CENTRE % (
        "Array.from(document.querySelectorAll('#app tbody tr'))"
        ".filter(tr => { const cells = Array.from(tr.querySelectorAll('td'))"
        ".map(td => td.textContent.trim());"
        f" return {json.dumps(labels)}.every(l => cells.includes(l)); }})"
        ".map(tr => tr.querySelector('td:last-child a'))[0]"
    )


def show_figure(
    browser: Chromium, category: str, subcategory: str | None, label: str | list[str]
) -> dict:
    """Click through the report's menu to the figure; return the displayed <img>'s facts.

    ``subcategory`` None: the category has only one (the report skips it); ``label``: the
    row's label value(s), e.g. ``"displacement"`` or ``["angular map", "sna"]``.
    """
    steps = [_menu_item(category)]
    if subcategory is not None:
        steps.append(_menu_item(subcategory))
    steps.append(_eye_button([label] if isinstance(label, str) else label))
    steps.append(_FIGURE)
    # click each menu entry; if the next one does not appear (a click that landed while
    # the page was still laying out, seen on a loaded machine), click the entry again
    for current, following in zip(steps[:-1], steps[1:], strict=True):
        for attempt in range(4):
            browser.click(*browser.wait_for(current, timeout=60.0))
            try:
                browser.wait_for(following, timeout=15.0 if attempt < 3 else 60.0)
                break
            except TimeoutError:
                if attempt == 3:
                    raise
    browser.wait_painted(_FIGURE_IMG)  # the frame with the image, not a guessed delay
    return browser.evaluate(_FIGURE)


def screenshot_report(
    report: Path,
    png: Path,
    category: str = "Mechanics",
    subcategory: str | None = "vf",
    label: str | list[str] = "displacement",
    profile: Path | None = None,
) -> dict:
    """The report opened, the figure shown, the page screenshot to ``png``."""
    with tempfile.TemporaryDirectory() as tmp:
        with Chromium(profile or Path(tmp) / "profile") as browser:
            browser.open(Path(report).resolve().as_uri())
            figure = show_figure(browser, category, subcategory, label)
            browser.screenshot(png)
            figure["decoded"] = browser.evaluate(DECODE_ALL_PNGS, await_promise=True)
            figure["page_errors"] = browser.page_errors()
    return figure


def main(argv: list[str]) -> int:
    if len(argv) not in (2, 5):
        print(__doc__, file=sys.stderr)
        return 2
    report, png = Path(argv[0]), Path(argv[1])
    category, subcategory, label = argv[2:] or ["Mechanics", "vf", "displacement"]
    subcategory = None if subcategory in ("", "-") else subcategory  # a single one is skipped
    figure = screenshot_report(report, png, category, subcategory, label.split(","))
    print(
        f"{png}: {figure['filename']} shown at {figure['rect'][2]:.0f}x{figure['rect'][3]:.0f}"
        f" px (natural {figure['natural'][0]}x{figure['natural'][1]}); "
        f"{len(figure['decoded'])} embedded PNGs decoded; page errors: {figure['page_errors']}"
    )
    return 0 if not figure["page_errors"] else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
