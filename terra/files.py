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

An output is checked before any computing (:func:`check_output`): it must not be one of
the command's inputs, by any path, and its folder must be writable. A write that fails
later names the output as the user gave it, never the temporary file
(:class:`OutputError`).
"""

from __future__ import annotations

import contextlib
import errno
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


class OutputError(OSError):
    """An output that must not, or cannot, be written; names it as the user gave it.

    ``str()`` is one line, ``path: problem; allowed: what would do``, as for bad input.
    """

    def __init__(self, path, problem: str, allowed: str, code: int = 0):
        super().__init__(code, problem, str(path))
        self.path, self.problem, self.allowed = str(path), problem, allowed

    def __str__(self):
        return f"{self.path}: {self.problem}; allowed: {self.allowed}"


def same_file(a, b) -> bool:
    """True when two paths name the same file (also through links or case)."""
    a, b = Path(a), Path(b)
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


def refuse_inputs(outputs, inputs, allowed: str | None = None) -> None:
    """Raise :class:`OutputError` when one of *outputs* is one of *inputs*, by any path.

    *inputs* are (what, path) pairs, e.g. ``("cases file", "cases.csv")``; a path of None
    is skipped. Links (symbolic or hard) and case-insensitive names count as the same file.
    *allowed* may name the input as ``{what}``.
    """
    for output in outputs:
        for what, given in inputs:
            if given is not None and same_file(given, output):
                also = "" if str(given) == str(output) else f" {given}"
                raise OutputError(output, f"would overwrite the {what}{also}",
                                  (allowed or "an output file other than the {what}")
                                  .format(what=what))


def check_output(path, inputs=(), folder: bool = False) -> Path:
    """Refuse, before any computing, an output that would overwrite an input or cannot be
    written: one of *inputs* (see :func:`refuse_inputs`), a folder where a file is meant
    (or a file where *folder*), under a file, or in a folder this process may not write.

    The folder is judged by ``os.access``, which answers for the real user (root too) and
    for a read-only file system; the output's missing folders will be made, so the nearest
    existing one is checked. Returns *path* as a Path.
    """
    path = Path(path)
    refuse_inputs([path], inputs)
    if path.is_dir() and not folder:
        raise OutputError(path, "is a folder, not a file", "a file name, e.g. "
                          f"{path / ('results' + (path.suffix or '.csv'))}", errno.EISDIR)
    if path.exists() and not path.is_dir() and folder:
        raise OutputError(path, "is a file, not a folder", "a folder to write into (it is "
                          "made if missing)", errno.ENOTDIR)
    existing = path if folder else path.parent
    while not existing.exists() and existing != existing.parent:
        existing = existing.parent
    if not existing.is_dir():
        raise OutputError(path, f"{str(existing)!r} is a file, not a folder",
                          "an output in a folder (rename or move that file)", errno.ENOTDIR)
    if not os.access(existing, os.W_OK | os.X_OK):
        raise _write_problem(path, existing, errno.EROFS if _read_only(existing)
                             else errno.EACCES)
    return path


def _read_only(folder: Path) -> bool:
    try:
        return bool(os.statvfs(folder).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


#: Errors of writing a file, told as a problem of the output (see :func:`atomic_file`).
_WRITE_ERRNOS = {errno.EACCES, errno.EPERM, errno.EROFS, errno.EISDIR, errno.ENOSPC,
                 errno.EDQUOT, errno.ENOTDIR, errno.EEXIST, errno.ENAMETOOLONG, errno.EFBIG}


def _write_problem(path: Path, folder: Path, code: int) -> OutputError:
    """The :class:`OutputError` of a write to *path* (in *folder*) failing with *code*."""
    where = repr(str(folder))
    problem, allowed = {
        errno.EACCES: (f"permission denied: cannot write in the folder {where}",
                       "an output in a folder you may write to"),
        errno.EROFS: (f"the folder {where} is on a read-only file system",
                      "an output on a writable disk"),
        errno.ENOSPC: ("no space left on the device; nothing was written",
                       "free space on that disk, or an output on another one"),
        errno.EISDIR: ("is a folder, not a file", "a file name, e.g. "
                       f"{path / ('results' + (path.suffix or '.csv'))}"),
        errno.ENOTDIR: (f"a part of {str(path)!r} is a file, not a folder",
                        "an output in a folder (rename or move that file)"),
        errno.ENAMETOOLONG: ("the file name is too long for the file system",
                             "a shorter name"),
        errno.EFBIG: ("too large a file for this file system", "an output on another disk"),
    }.get(code, (None, None))
    if code == errno.EPERM:
        return _write_problem(path, folder, errno.EACCES)
    if code == errno.EDQUOT:
        return _write_problem(path, folder, errno.ENOSPC)
    if code == errno.EEXIST:
        return _write_problem(path, folder, errno.ENOTDIR)
    if problem is None:
        problem, allowed = f"cannot be written ({os.strerror(code)})", "a writable output"
    return OutputError(path, problem, allowed, code)


def write_error(path, err: OSError) -> OSError:
    """*err*, raised while writing *path* (through a temporary sibling), as the user's
    problem: an :class:`OutputError` naming *path*, for the errors of writing a file.

    Other errors (a connection, an input that cannot be read) are returned as they are.
    """
    path = Path(path)
    if isinstance(err, OutputError) or err.errno not in _WRITE_ERRNOS:
        return err
    named = None if err.filename is None else str(err.filename)
    if named not in (None, str(path)) and not named.startswith(str(temp_sibling(path).parent
                                                                  / f".{path.name}.")):
        return err                # about another file: an input, not this output
    return _write_problem(path, path.parent, err.errno)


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

    If the block raises, the temporary file is removed and *path* is left as it was. An
    error of writing (no space, permission, ...) names *path* (:func:`write_error`).
    """
    tmp = temp_sibling(Path(path))
    try:
        try:
            yield tmp
            os.replace(tmp, path)
        except OSError as err:
            raise write_error(path, err) from None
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
