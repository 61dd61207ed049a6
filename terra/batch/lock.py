"""The folder lock: one build at a time writes into a reports folder.

A build holds an exclusive ``flock`` on ``out_dir`` from start to end; a second build
into the same folder waits for it, saying so on stderr, or gives up after
``lock_timeout`` seconds (``FolderBusy``).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import sys
import time
from datetime import datetime
from pathlib import Path

from ..files import atomic_write

LOCK_FILE = ".terra-build.lock"
HOLDER_FILE = ".terra-build.lock.json"  # sidecar: who holds the lock, for the waiting message


class FolderBusy(TimeoutError):
    """Another build holds the reports folder (``build(..., lock_timeout=...)`` ran out)."""


@contextlib.contextmanager
def folder_lock(out_dir: Path, timeout: float | None = None, poll: float = 0.2):
    """Hold an exclusive ``flock`` on *out_dir* for the ``with`` block.

    While another process holds it, print on stderr which folder and which holder (pid,
    host, start time, from the sidecar ``HOLDER_FILE``) and wait: forever when *timeout*
    is None, else raise ``FolderBusy`` after *timeout* seconds (at once for 0). The
    operating system releases the lock when its holder dies, so a killed build never
    leaves a stale lock; the lock file itself stays (removing it would let two builds
    lock two different files). On a filesystem without locks, warn and go on unlocked.
    """
    out_dir = Path(out_dir)
    # Read-only suffices for flock, and lets users of a shared folder lock a file
    # another user created.
    fd = os.open(out_dir / LOCK_FILE, os.O_RDONLY | os.O_CREAT, 0o666)
    try:
        if not _try_flock(fd, out_dir):
            folder, holder = out_dir.resolve(), _holder(out_dir)
            if timeout is not None and timeout <= 0:
                raise FolderBusy(f"reports folder {folder} is in use by another build "
                                 f"({holder}); not waiting")
            limit = "" if timeout is None else f" (at most {timeout:g} s)"
            print(f"Reports folder {folder} is in use by another build ({holder}); waiting "
                  f"for it to finish{limit}...", file=sys.stderr, flush=True)
            waited = time.monotonic()
            if timeout is None:
                fcntl.flock(fd, fcntl.LOCK_EX)
            else:
                while not _try_flock(fd, out_dir):
                    left = waited + timeout - time.monotonic()
                    if left <= 0:
                        raise FolderBusy(f"reports folder {folder} is still in use by "
                                         f"another build ({_holder(out_dir)}) after waiting "
                                         f"{timeout:g} s")
                    time.sleep(min(poll, left))
            print(f"Reports folder {folder} is free after {time.monotonic() - waited:.0f} s; "
                  "building.", file=sys.stderr, flush=True)
        holder_file = out_dir / HOLDER_FILE
        atomic_write(holder_file, json.dumps({
            "pid": os.getpid(), "host": socket.gethostname(),
            "started": datetime.now().isoformat(timespec="seconds"),
            "command": " ".join(sys.argv)}))
        try:
            yield
        finally:
            holder_file.unlink(missing_ok=True)  # while still locked: never someone else's
    finally:
        os.close(fd)  # releases the lock


def _try_flock(fd: int, out_dir: Path) -> bool:
    """Take the lock without waiting: True if taken (or locks unsupported), False if held."""
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError as exc:  # e.g. ENOLCK: a network filesystem without lock support
        print(f"warning: cannot lock reports folder {out_dir} ({exc}); building without "
              "protection against a concurrent build", file=sys.stderr)
    return True


def _holder(out_dir: Path) -> str:
    """'pid 123 on host, started 2024-05-01 10:02:03' from the sidecar, if readable."""
    for _ in range(3):  # the holder writes it just after taking the lock
        try:
            info = json.loads((out_dir / HOLDER_FILE).read_text(encoding="utf-8"))
            return (f"pid {info['pid']} on {info['host']}, started "
                    f"{str(info['started']).replace('T', ' ')}")
        except (OSError, ValueError, KeyError, TypeError):
            time.sleep(0.1)
    return "holder unknown"
