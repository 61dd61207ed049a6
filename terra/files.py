r"""Atomic file writes: nothing half-written ever sits at a final path.

Every output is written to a temporary sibling (same directory, so ``os.replace`` is an
atomic rename on POSIX) and then renamed over the final name.

>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = Path(tmp) / "summary.csv"
...     atomic_write(path, "key,title\n")
...     os.listdir(tmp), path.read_text()
(['summary.csv'], 'key,title\n')

A temporary name carries its owner, the process id and a tag of the host, so that a run
removes only its own temporary files and those of a process that is provably gone:

>>> tmp = temp_sibling(Path("reports/a/a.html"))
>>> temp_owner(tmp) == (os.getpid(), host_tag()), tmp.name.endswith(".tmp.html")
(True, True)
>>> temp_owner(Path(".a.html.deadbeef.tmp.html"))  # before owners were recorded
(0, '')
>>> temp_owner(Path("a.html")) is None
True
"""

from __future__ import annotations

import contextlib
import functools
import glob
import hashlib
import os
import re
import secrets
import socket
import stat
import time
from pathlib import Path

TEMP_SUFFIX = ".tmp"

#: A temporary file whose owner cannot be checked (written on another host sharing the
#: folder) is removed only when untouched for this long [s]. A report's temporary files
#: live from the start of its execution to the end of its rendering: minutes, not a day.
UNVERIFIABLE_AGE = 24 * 3600.0

# .<name>.<pid>.<host tag>.<random>.tmp<suffix>, and the older .<name>.<random>.tmp<suffix>
_OWNED = re.compile(r"^\..+\.(?P<pid>\d+)\.(?P<host>[0-9a-f]{8})\.[0-9a-f]{8}\.tmp(\..*)?$")
_LEGACY = re.compile(r"^\..+\.[0-9a-f]{8}\.tmp(\..*)?$")

# A process created this long after a file was last written cannot have written it [s]
# (generous: process start times are derived from the boot time, files from the clock).
_CLOCK_SLACK = 60.0


@functools.lru_cache(maxsize=1)
def host_tag() -> str:
    """Eight hex digits naming this host in temporary names (a pid means nothing elsewhere)."""
    return hashlib.sha256(socket.gethostname().encode()).hexdigest()[:8]


def temp_sibling(path: Path) -> Path:
    """Return a fresh hidden temporary path next to *path*.

    The name is ``.<name>.<pid>.<host>.<random>.tmp<suffix>``: the creating process and
    host are recorded (see ``remove_stale_temps``), and the suffix is kept because some
    writers (papermill, openpyxl) check it.
    """
    return path.with_name(f".{path.name}.{os.getpid()}.{host_tag()}.{secrets.token_hex(4)}"
                          f"{TEMP_SUFFIX}{path.suffix}")


def temp_owner(path: Path) -> tuple[int, str] | None:
    """(pid, host tag) of a temporary file of ours; (0, "") for one from before owners
    were recorded; None when *path* is not one of our temporary names."""
    match = _OWNED.match(Path(path).name)
    if match:
        return int(match["pid"]), match["host"]
    return (0, "") if _LEGACY.match(Path(path).name) else None


def owner_gone(pid: int, made: float) -> bool:
    """True when process *pid* of this host, which made something at time *made*, is gone.

    Gone means: no such process, a zombie, or a process created after *made* (the pid
    was reused). False whenever that cannot be shown (no permission is still alive).
    """
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:  # PermissionError: a process of another user holds that pid
        pass
    try:
        import psutil
    except ImportError:  # without psutil, a live pid is taken at its word
        return False
    try:
        proc = psutil.Process(pid)
        return (proc.status() == psutil.STATUS_ZOMBIE
                or proc.create_time() > made + _CLOCK_SLACK)
    except psutil.NoSuchProcess:
        return True
    except psutil.Error:
        return False


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write *data* to *path* atomically (temp sibling, fsync-free, then ``os.replace``)."""
    with atomic_file(path) as tmp:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)


@contextlib.contextmanager
def atomic_file(path: Path):
    """A temporary sibling of *path* to write in the block, renamed onto *path* after it.

    If the block raises, the temporary file is removed and *path* is left as it was.
    """
    tmp = temp_sibling(Path(path))
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def is_stale_temp(path: Path, now: float | None = None) -> bool:
    """True when *path* is a temporary file of ours that nobody can still be writing.

    * made by this process: never (the writer removes its own temporary files);
    * made by another process of this host: when that process is gone (``owner_gone``);
    * made on another host: when untouched for ``UNVERIFIABLE_AGE``;
    * named as before owners were recorded: always. Only a terra older than this naming
      writes such names, and that version deletes every temporary file in the folder,
      so no concurrent run with it is safe whatever is done here.
    """
    owner = temp_owner(path)
    if owner is None:
        return False
    try:
        st = path.lstat()
    except OSError:
        return False
    if not stat.S_ISREG(st.st_mode):
        return False
    pid, host = owner
    if not host:
        return True
    if host != host_tag():
        return (time.time() if now is None else now) - st.st_mtime > UNVERIFIABLE_AGE
    return pid != os.getpid() and owner_gone(pid, st.st_mtime)


def remove_stale_temps(directory: Path, name: str | None = None) -> list[Path]:
    """Delete the temporary files in *directory* left by killed runs; return them.

    Temporary files of live runs are left alone (``is_stale_temp``). With *name*, only
    those of the file *name* (``temp_sibling``'s of ``directory / name``): in a folder
    that is not terra's own, another program's files are not looked at.
    """
    removed = []
    now = time.time()
    pattern = f".{glob.escape(name)}.*{TEMP_SUFFIX}*" if name else f".*{TEMP_SUFFIX}*"
    for tmp in Path(directory).glob(pattern):
        if is_stale_temp(tmp, now):
            tmp.unlink(missing_ok=True)
            removed.append(tmp)
    return removed
