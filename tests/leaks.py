"""The processes a test run leaves behind: recorded as they appear, checked at its end.

Every pytest process (the one process of ``-n 0``, each xdist worker, and the xdist
controller) makes itself a child subreaper (Linux, ``PR_SET_CHILD_SUBREAPER``): a
process whose parent ends is re-parented to it instead of to PID 1, so nothing a test
started escapes the check by being orphaned. After each test that took long enough to
start one, the process's descendants are recorded with the test's id; at the end of
the session, after every fixture has been torn down, a descendant still running fails
the run, named with the test after which it was first seen, and is killed. Not counted:
the xdist workers (the controller's), this process's multiprocessing resource tracker
(it ends with this process), and terra's process-wide Chromium and the fork server of
its report builds, which are stopped first as they would be at exit. A worker passes what it found to the controller in its
``workeroutput``, and the controller fails the run.
"""

from __future__ import annotations

import os
import sys
import time

import pytest

#: A test shorter than this [s] is taken to have started no process that outlives it,
#: and is not followed by a scan (a scan costs about 2 ms); the end-of-session check
#: sees every process anyway, only without the test's name.
SCAN_AFTER = 0.02
#: How long a process that is ending may take to be gone at the final check [s]
#: (``TERRA_TESTS_LEAK_GRACE`` sets it: test_leaks.py's own sessions wait less).
GRACE = float(os.environ.get("TERRA_TESTS_LEAK_GRACE", 10.0))
_PR_SET_CHILD_SUBREAPER = 36


def become_subreaper() -> bool:
    """Make this process the reaper of its orphaned descendants; False where it cannot."""
    if not sys.platform.startswith("linux"):
        return False
    import ctypes

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return libc.prctl(_PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False


def _key(proc):
    """(pid, start time): a pid alone may be reused."""
    return proc.pid, proc.create_time()


def _describe(proc) -> str:
    try:
        command = " ".join(proc.cmdline())[:200] or proc.name()
    except Exception:  # noqa: BLE001 - it ended meanwhile
        command = "?"
    return f"pid {proc.pid}: {command}"


class Recorder:
    """What one pytest process started, and what of it is still running at the end."""

    def __init__(self, exclude=()):
        import psutil

        self.psutil = psutil
        self.me = psutil.Process()
        self.reaper = become_subreaper()
        self.exclude: set[int] = set(exclude)   # pids never counted (the xdist workers)
        self.seen: dict[tuple, str] = {}        # (pid, start time) -> the test after which
        self.before = {k for k in self._running()}  # alive before the session: not ours

    def _running(self):
        """{(pid, start time): process} of the live (not zombie) descendants, but those
        excluded and theirs: from one pass over the process table (``children()`` would
        read it all once per descendant)."""
        tree: dict[int, list] = {}
        for proc in self.psutil.process_iter(["ppid", "status", "create_time"]):
            tree.setdefault(proc.info["ppid"], []).append(proc)
        out, todo = {}, [self.me.pid]
        while todo:
            for proc in tree.get(todo.pop(), ()):
                if proc.pid in self.exclude:
                    continue
                todo.append(proc.pid)
                if proc.info["status"] not in (None, self.psutil.STATUS_ZOMBIE):
                    out[proc.pid, proc.info["create_time"]] = proc
        return out

    def record(self, nodeid: str) -> None:
        for key in self._running():
            if key not in self.before:
                self.seen.setdefault(key, nodeid)

    def leftovers(self) -> list[str]:
        """Descendants still running now (after a grace for those ending), killed, one
        line each naming the test after which they were first seen."""
        _stop_shared()
        own = _own_helpers()
        alive = {k: p for k, p in self._running().items()
                 if k not in self.before and p.pid not in own}
        if not alive:
            return []
        _, still = self.psutil.wait_procs(list(alive.values()), timeout=GRACE)
        lines = []
        for proc in still:
            try:
                key = _key(proc)
            except self.psutil.Error:
                continue
            where = self.seen.get(key, "the end of the session (after a short test)")
            lines.append(f"{_describe(proc)} (first seen after {where})")
            try:
                proc.kill()
            except self.psutil.Error:
                pass
        return lines


def _stop_shared() -> None:
    """Stop what this process keeps for its lifetime and stops at exit: terra's Chromium,
    and the fork server its report builds fork their workers from."""
    chromium = sys.modules.get("terra.batch.chromium")
    if chromium is not None and chromium._BROWSER is not None:
        chromium._BROWSER.close()
    forkserver = sys.modules.get("multiprocessing.forkserver")
    if forkserver is not None and forkserver._forkserver._forkserver_pid is not None:
        forkserver._forkserver._stop()    # what would end it at exit: its pipe closed


def _own_helpers() -> set[int]:
    """Helper processes of this process's own that end with it: multiprocessing's
    resource tracker."""
    pids = set()
    tracker = sys.modules.get("multiprocessing.resource_tracker")
    pid = getattr(getattr(tracker, "_resource_tracker", None), "_pid", None)
    if pid:
        pids.add(pid)
    return pids


# --- the pytest hooks (conftest registers them) ----------------------------------------


class LeakPlugin:
    def __init__(self, config):
        self.config = config
        self.worker = hasattr(config, "workerinput")
        self.recorder = Recorder()
        self.found: list[str] = []

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(self, item, nextitem):
        """After the test and its teardown: record what runs now, with its id."""
        start = time.monotonic()
        yield
        if time.monotonic() - start >= SCAN_AFTER:
            self.recorder.record(item.nodeid)

    @pytest.hookimpl(optionalhook=True)
    def pytest_testnodeready(self, node):
        """The xdist controller: a worker and what it starts are the worker's to check."""
        # the worker's remote info, as xdist itself reads it (cached by execnet)
        self.recorder.exclude.add(int(node.gateway._rinfo().pid))

    @pytest.hookimpl(optionalhook=True)
    def pytest_testnodedown(self, node, error):
        self.found += getattr(node, "workeroutput", {}).get("leaked_processes", [])

    @pytest.hookimpl(trylast=True)  # after the runner's teardown of the session's fixtures
    def pytest_sessionfinish(self, session):
        mine = self.recorder.leftovers()
        if self.worker:
            self.config.workeroutput["leaked_processes"] = [
                f"[{self.config.workerinput['workerid']}] {line}" for line in mine]
            return
        self.found += mine
        if self.found and session.exitstatus == 0:
            session.exitstatus = 1

    def pytest_terminal_summary(self, terminalreporter):
        if self.found:
            terminalreporter.section("processes left running (killed now)", sep="=",
                                     red=True, bold=True)
            for line in self.found:
                terminalreporter.write_line(line)
