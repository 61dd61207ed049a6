"""Print HTML pages to PDF with one long-lived headless Chromium per process.

Chromium is driven over the DevTools protocol on a pipe (``--remote-debugging-pipe``:
commands on fd 3, replies on fd 4, each a JSON text ended by NUL), so no port, no
websocket library and no browser download are needed. Starting Chromium costs about a
second; printing a report in an already running one costs a fraction of that, so a batch
worker keeps its browser for all its reports. The browser exits with the process that
started it (the pipe closes) and is also stopped at interpreter exit.

>>> find_chromium() is None or Path(find_chromium()).name.startswith(("chromium", "chrome"))
True
"""

from __future__ import annotations

import atexit
import base64
import fcntl
import itertools
import json
import os
import select
import shutil
import signal
import subprocess
import tempfile
import threading
import time
from pathlib import Path

_CANDIDATES = ("chromium", "chromium-browser", "google-chrome", "chrome")
LOAD_TIMEOUT = 60.0  # [s] one page's load and print

#: Page geometry of every report PDF: A4, margins in inches (the footer sits in the bottom one).
PAGE = {"paperWidth": 8.27, "paperHeight": 11.69, "marginTop": 0.45, "marginBottom": 0.45,
        "marginLeft": 0.6, "marginRight": 0.6}


class ChromiumError(RuntimeError):
    """Chromium is missing, died, or reported an error for a page."""


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable (``TERRA_CHROMIUM`` first), or None."""
    explicit = os.environ.get("TERRA_CHROMIUM")
    if explicit:
        return explicit if shutil.which(explicit) else None
    return next((p for p in map(shutil.which, _CANDIDATES) if p), None)


def _above_nine(fd: int) -> int:
    high = fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10)
    os.close(fd)
    return high


class Browser:
    """One headless Chromium process and its DevTools pipe."""

    def __init__(self, executable: str | None = None):
        executable = executable or find_chromium()
        if not executable:
            raise ChromiumError("Chromium not found: apt-get install chromium "
                                "(or set TERRA_CHROMIUM to a Chrome/Chromium executable)")
        self._profile = tempfile.mkdtemp(prefix=f"terra-chromium-{os.getpid()}-")
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # The child's ends above fd 9, so that moving them onto 3 and 4 cannot collide.
        to_browser_r, from_browser_w = (_above_nine(fd) for fd in (to_browser_r, from_browser_w))

        # bash (dash cannot name fds above 9) moves the pipe ends onto fds 3 and 4, where Chromium expects them
        # (no preexec_fn: that is unsafe in a process with threads).
        wiring = f'exec "$0" "$@" 3<&{to_browser_r} 4>&{from_browser_w} {to_browser_r}<&- {from_browser_w}>&-'
        self._proc = subprocess.Popen(
            # --no-sandbox: it only ever loads terra's own self-contained pages, and the
            # sandbox needs user namespaces that containers often do not grant.
            [shutil.which("bash") or "/bin/bash", "-c", wiring, executable, "--headless",
             "--disable-gpu", "--no-sandbox",
             "--remote-debugging-pipe", "--no-first-run", "--no-default-browser-check",
             "--disable-extensions", "--disable-background-networking", "--mute-audio",
             f"--user-data-dir={self._profile}",
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            pass_fds=(to_browser_r, from_browser_w), start_new_session=True)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self._ids = itertools.count(1)
        self._buffer = b""
        self._lock = threading.Lock()
        self._dead = False  # set on a closed pipe or a timeout: never reused after that
        self._closed = False
        self._session: str | None = None

    # -- protocol -----------------------------------------------------------------------

    def _send(self, method: str, params: dict | None = None, session: str | None = None) -> int:
        msg_id = next(self._ids)
        msg = {"id": msg_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        data = json.dumps(msg).encode() + b"\0"
        try:
            while data:
                data = data[os.write(self._to_browser, data):]
        except OSError as exc:
            self._dead = True
            raise ChromiumError(f"Chromium is not running ({exc})") from None
        return msg_id

    def _read(self, deadline: float) -> dict:
        while b"\0" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._from_browser], [], [], left)[0]:
                self._dead = True
                raise ChromiumError(f"Chromium did not answer within {LOAD_TIMEOUT:g} s")
            chunk = os.read(self._from_browser, 1 << 20)
            if not chunk:
                self._dead = True
                raise ChromiumError(f"Chromium exited (status {self._proc.poll()})")
            self._buffer += chunk
        raw, _, self._buffer = self._buffer.partition(b"\0")
        return json.loads(raw)

    def _wait(self, msg_id: int | None = None, event: str | None = None,
              session: str | None = None) -> dict:
        """Read messages until the reply to *msg_id* or the *event* of *session* arrives."""
        deadline = time.monotonic() + LOAD_TIMEOUT
        while True:
            msg = self._read(deadline)
            if msg_id is not None and msg.get("id") == msg_id:
                if "error" in msg:
                    raise ChromiumError(f"Chromium: {msg['error'].get('message', msg['error'])}")
                return msg.get("result", {})
            if event and msg.get("method") == event and msg.get("sessionId") == session:
                return msg.get("params", {})

    def call(self, method: str, params: dict | None = None, session: str | None = None) -> dict:
        return self._wait(self._send(method, params, session))

    # -- printing -----------------------------------------------------------------------

    def pdf(self, html_path: Path, header: str = "", footer: str = "") -> bytes:
        """Return the PDF of the page at *html_path*, with optional header/footer HTML.

        The footer/header templates may use Chromium's ``pageNumber`` and ``totalPages``
        classes; the page's own ``@page``/print CSS decides breaks.
        """
        with self._lock:
            session = self._tab()
            self._send("Page.navigate", {"url": Path(html_path).resolve().as_uri()}, session)
            self._wait(event="Page.loadEventFired", session=session)
            options = dict(PAGE, printBackground=True, preferCSSPageSize=False,
                           displayHeaderFooter=bool(header or footer),
                           headerTemplate=header or "<span></span>",
                           footerTemplate=footer or "<span></span>")
            data = self.call("Page.printToPDF", options, session)["data"]
        return base64.b64decode(data)

    def _tab(self) -> str:
        """The session of the one tab every page is printed in (a new tab would cost a new
        renderer process, about half of a print's CPU)."""
        if self._session is None:
            target = self.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            self._session = self.call("Target.attachToTarget",
                                      {"targetId": target, "flatten": True})["sessionId"]
            self.call("Page.enable", session=self._session)
        return self._session

    def close(self) -> None:
        """Stop Chromium (politely when it still answers) and remove its profile."""
        if self._closed:
            return
        self._closed = True
        if self._proc.poll() is None:
            try:
                if self._dead:
                    raise ChromiumError("not answering")
                self._send("Browser.close")
                self._proc.wait(timeout=5)
            except (ChromiumError, subprocess.TimeoutExpired):
                try:
                    os.killpg(self._proc.pid, signal.SIGKILL)  # its renderers too
                except OSError:
                    self._proc.kill()
                self._proc.wait()
        for fd in (self._to_browser, self._from_browser):
            os.close(fd)
        shutil.rmtree(self._profile, ignore_errors=True)

    @property
    def alive(self) -> bool:
        return not self._dead and self._proc.poll() is None


_BROWSER: Browser | None = None


def browser() -> Browser:
    """This process's Chromium, started on first use (and again if it died)."""
    global _BROWSER
    if _BROWSER is None or not _BROWSER.alive:
        if _BROWSER is not None:
            _BROWSER.close()
        _BROWSER = Browser()
        atexit.register(_BROWSER.close)
    return _BROWSER


def _forget_after_fork() -> None:
    """In a forked child (a report's kernel): let go of the parent's Chromium pipe.

    A child holding the pipe's ends would keep that Chromium running after its owner
    died (it exits when its pipe closes); the child never prints with it.
    """
    global _BROWSER
    if _BROWSER is not None:
        for fd in (_BROWSER._to_browser, _BROWSER._from_browser):
            try:
                os.close(fd)
            except OSError:
                pass
        _BROWSER._closed = True  # the child's copy: its close at exit must not stop it
        _BROWSER = None


os.register_at_fork(after_in_child=_forget_after_fork)


def print_pdf(html: str, header: str = "", footer: str = "") -> bytes:
    """PDF bytes of the HTML page *html* (a complete, self-contained document)."""
    with tempfile.TemporaryDirectory(prefix="terra-print-") as tmp:
        page = Path(tmp) / "page.html"
        page.write_text(html, encoding="utf-8")
        try:
            return browser().pdf(page, header, footer)
        except ChromiumError:
            if browser_alive():
                raise  # Chromium is fine: the page itself failed
            return browser().pdf(page, header, footer)  # it died under us: once more, anew


def browser_alive() -> bool:
    return _BROWSER is not None and _BROWSER.alive
