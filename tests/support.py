"""What the tests share for real processes: waiting on a condition, starting and
finishing Python subprocesses, telling a live process from a dead one, a short $TMPDIR
for kernels, a gated notebook, a fake clock, files' identities (rewritten or not), and
the peak memory of a call.

Every wait here is bounded and fails the test with what it was waiting for; nothing
sleeps for a fixed time where a condition can be watched instead.

>>> wait_until(lambda: 42, 1, "the answer")
42
>>> process_alive(os.getpid()), process_alive(dead_pid())
(True, False)
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROCESS_TIMEOUT = 180.0  # [s] default for one subprocess to finish


def wait_until(condition, timeout: float, what: str, proc=None, interval: float = 0.05):
    """Poll *condition* every *interval* s until it returns a true value; return that value.

    Fails the test after *timeout* seconds, saying what it was waiting for, or as soon as
    *proc* (a ``Popen``) ends first, with its exit status and stderr when piped.
    """
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if proc is not None and proc.poll() is not None:
            err = proc.stderr.read() if proc.stderr and not proc.stderr.closed else ""
            pytest.fail(f"process {proc.pid} ended (status {proc.returncode}) before {what}"
                        + (f"; stderr:\n{err[-3000:]}" if err else ""))
        if time.monotonic() > deadline:
            pytest.fail(f"timed out after {timeout:g} s waiting for {what}")
        time.sleep(interval)


_SHORT_ROOT = Path(tempfile.gettempdir()) / f"terra-tests-{os.getuid()}"
_SHORT_MADE: set[Path] = set()


def short_tmpdir(tmp_path: Path) -> Path:
    """A ``$TMPDIR`` of the test whose folder is *tmp_path*, short enough for kernels.

    A report kernel's IPC sockets are ``$TMPDIR/terra-kernel-<pid>-<8>/kernel-<n>``, and
    a Unix socket's path has at most 107 bytes: under pytest-xdist's
    ``/tmp/pytest-of-<user>/pytest-<n>/popen-gw<i>/<test name>/``, nothing is left for
    more ("ZMQError: File name too long", and the report fails). The same folder for
    the same *tmp_path*; removed at the end of the session (``remove_short_tmpdirs``).
    """
    folder = _SHORT_ROOT / hashlib.sha1(str(tmp_path).encode()).hexdigest()[:10]
    folder.mkdir(parents=True, exist_ok=True)
    _SHORT_MADE.add(folder)
    return folder


def remove_short_tmpdirs() -> None:
    """Remove the folders ``short_tmpdir`` made in this process."""
    while _SHORT_MADE:
        shutil.rmtree(_SHORT_MADE.pop(), ignore_errors=True)


def python_env(tmp_path: Path | None = None, **extra) -> dict[str, str]:
    """The environment of a Python subprocess of the tests: this checkout first on its
    path and, given *tmp_path*, ``$TMPDIR`` the test's own (``short_tmpdir``)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT), **extra}
    if tmp_path is not None:
        env["TMPDIR"] = str(short_tmpdir(tmp_path))
    return env


def start(code: str, args=(), cwd: Path | None = None, env: dict | None = None,
          stdout=subprocess.PIPE, stderr=subprocess.PIPE, **popen) -> subprocess.Popen:
    """``python -c code *args`` (text mode, stdin a pipe), not waited for: see ``finish``."""
    return subprocess.Popen([sys.executable, "-c", code, *map(str, args)], cwd=cwd,
                            env=python_env(cwd) if env is None else env, stdout=stdout,
                            stderr=stderr, stdin=subprocess.PIPE, text=True, **popen)


def finish(proc: subprocess.Popen, timeout: float = PROCESS_TIMEOUT):
    """(stdout, stderr) of *proc* once it has exited; killed, and the test failed, when it
    outlives *timeout*."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        try:
            _, err = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:  # a grandchild still holds the pipes
            err = "(unreadable)"
        pytest.fail(f"subprocess still running after {timeout:g} s; stderr:\n{err}")


def process_alive(pid: int) -> bool:
    """True while *pid* runs: not when it has exited, nor when it is a zombie.

    An orphan that ended may stay a zombie for good under a PID 1 that does not reap, so
    "the pid exists" is not "the process runs".
    """
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state not in ("Z", "X", "x")


def dead_pid() -> int:
    """The pid of a process that has exited and been reaped."""
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait(timeout=60)
    return proc.pid


def kill_session(proc: subprocess.Popen, timeout: float = 30) -> None:
    """SIGKILL *proc* and every process of its session (it must have been started with
    ``start_new_session=True``), and reap it."""
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(proc.pid, signal.SIGKILL)
    with contextlib.suppress(ProcessLookupError):
        proc.kill()
    proc.wait(timeout)


def gated_notebook(folder: Path) -> Path:
    """A notebook that writes its *marker* when it starts, then waits for its *gate* file
    (at most 120 s); both parameters default to "" (no marker, no wait)."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    params = nbformat.v4.new_code_cell('marker = ""\ngate = ""')
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(
        "import pathlib, time\n"
        "if marker:\n"
        "    pathlib.Path(marker).write_text('started')\n"
        "deadline = time.monotonic() + 120\n"
        "while gate and not pathlib.Path(gate).exists() and time.monotonic() < deadline:\n"
        "    time.sleep(0.05)")]
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3",
                                 "language": "python"}
    path = Path(folder) / "gated.ipynb"
    nbformat.write(nb, path)
    return path


class FakeClock:
    """A stand-in for the ``time`` module of the code under test, for waits without
    waiting: ``sleep`` records its argument and moves ``monotonic`` on at once; anything
    else is the real ``time``'s. Install it with
    ``monkeypatch.setitem(function.__globals__, "time", FakeClock())``.

    >>> clock = FakeClock()
    >>> t0 = clock.monotonic(); clock.sleep(0.25); clock.monotonic() - t0, clock.sleeps
    (0.25, [0.25])
    """

    def __init__(self, start: float = 1000.0):
        self.now = start
        self.sleeps: list[float] = []

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.sleeps.append(seconds)
        self.now += seconds

    def __getattr__(self, name):
        return getattr(time, name)


def peak_memory(fn) -> int:
    """The peak of the memory Python and numpy allocate while ``fn()`` runs [bytes]
    (tracemalloc: it slows every allocation, so keep *fn* small)."""
    import tracemalloc

    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def file_identities(folder: Path, pattern: str = "*") -> dict[Path, tuple[int, int]]:
    """{path: (inode, mtime in ns)} of the files under *folder* matching *pattern*: equal
    before and after, a file was neither rewritten nor replaced (an atomic write is a
    new inode)."""
    return {p: (p.stat().st_ino, p.stat().st_mtime_ns)
            for p in sorted(Path(folder).rglob(pattern)) if p.is_file()}
