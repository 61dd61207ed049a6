"""Start report kernels by forking a warm batch worker instead of starting Python afresh.

A new kernel process spends about 1.5 s of CPU importing ipykernel, numpy, pandas,
matplotlib and the report's own modules before the first cell runs. A batch worker
imports them once (``preload``) and forks a child per report; the child becomes the
kernel. Each report still runs in its own new process with a new interpreter state for
everything it executes: only modules that were imported, and not run, are shared.

The child dies with the worker (``PR_SET_PDEATHSIG``) and resets what a fork would
otherwise share with the worker: its session and
process group (so the kernel manager's kill reaches it alone), stdin, the asyncio event
loop and the signal wake-up fd, the environment and working directory the kernel was
asked for, and matplotlib's backend choice. IPython's history database is off: kernels
running side by side must not write one SQLite file.

>>> import sys
>>> can_fork([sys.executable, "-m", "ipykernel_launcher", "-f", "k.json"])
True
>>> can_fork(["/opt/other/python", "-m", "ipykernel_launcher", "-f", "k.json"])
False
"""

from __future__ import annotations

import gc
import importlib
import os
import signal
import sys
import time
from pathlib import Path

#: Modules every report kernel needs, imported once per worker before any fork.
#: Not matplotlib_inline's backend: it hooks itself into IPython when first imported, which
#: must happen in the kernel, once its shell exists.
KERNEL_MODULES = ("ipykernel.kernelapp", "ipykernel.ipkernel", "IPython", "numpy", "pandas",
                  "matplotlib", "matplotlib.pyplot")


def preload(modules=()) -> float:
    """Import the kernel's modules and *modules* in this process; return the seconds taken.

    An entry ``"module:function"`` also calls ``function()`` once: a warm-up that loads
    what is otherwise loaded on first use (compiled code, fonts), for every kernel forked
    afterwards. It must leave no state a notebook could see (restore what it changes).
    """
    start = time.perf_counter()
    for entry in (*KERNEL_MODULES, *modules):
        name, _, function = entry.partition(":")
        module = importlib.import_module(name)
        if function:
            getattr(module, function)()
    # What was loaded lives as long as the worker: out of the cyclic collector's sight, so
    # that a forked kernel's collections do not walk (and copy) it each time; a tenth of a
    # design report's CPU.
    gc.collect()
    gc.freeze()
    return time.perf_counter() - start


def can_fork(kernel_cmd) -> bool:
    """True for the stock ipykernel command run by this very interpreter."""
    if os.name != "posix" or len(kernel_cmd) < 3 or list(kernel_cmd[1:3]) != ["-m", "ipykernel_launcher"]:
        return False
    try:
        return Path(kernel_cmd[0]).resolve() == Path(sys.executable).resolve()
    except OSError:
        return False


class ForkedProcess:
    """A ``subprocess.Popen``-like handle on a forked child (what the provisioner uses)."""

    stdin = stdout = stderr = None

    def __init__(self, pid: int):
        self.pid = pid
        self.returncode: int | None = None

    def _reap(self, flags: int) -> int | None:
        if self.returncode is None:
            try:
                pid, status = os.waitpid(self.pid, flags)
            except ChildProcessError:  # reaped elsewhere: it is gone all the same
                self.returncode = -signal.SIGKILL
            else:
                if pid:
                    self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def poll(self) -> int | None:
        return self._reap(os.WNOHANG)

    def wait(self, timeout: float | None = None) -> int | None:
        if timeout is None:
            return self._reap(0)
        deadline = time.monotonic() + timeout
        while self.poll() is None and time.monotonic() < deadline:
            time.sleep(0.01)
        return self.returncode

    def send_signal(self, signum: int) -> None:
        if self.poll() is None:
            os.kill(self.pid, signum)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)


def fork_kernel(connection_file: str, env: dict[str, str], cwd: str | None) -> ForkedProcess:
    """Fork a child that serves an IPython kernel on *connection_file*; return its handle."""
    sys.stdout.flush()
    sys.stderr.flush()
    parent = os.getpid()
    pid = os.fork()
    if pid:
        return ForkedProcess(pid)
    status = 1
    try:
        _die_with(parent)
        _become_kernel(connection_file, env, cwd)
        status = 0
    except SystemExit as exc:
        status = exc.code if isinstance(exc.code, int) else 0
    except BaseException:  # noqa: BLE001 - the child must never return into the worker
        import traceback

        traceback.print_exc()
    finally:
        os._exit(status)  # no atexit handlers of the worker, no return into its code


def _die_with(parent: int) -> None:
    """Linux: have the kernel killed when the worker that forked it dies, from now on.

    ipykernel's own watch (``parent_handle``) misses a parent that dies before the
    kernel's poller starts whenever the orphan's new parent is not PID 1 (a subreaper:
    a container's init, systemd, a test run); the kernel would then serve nobody for
    ever, holding what it inherited (the worker's Chromium pipe, say). The signal comes
    when the forking thread ends: the thread that runs the report, which shuts the
    kernel down before it is done anyway.
    """
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: the poller alone
        return
    if os.getppid() != parent:  # it died before prctl
        os._exit(1)


def _become_kernel(connection_file: str, env: dict[str, str], cwd: str | None) -> None:
    import asyncio

    os.setsid()
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    os.close(devnull)
    signal.set_wakeup_fd(-1)
    for signum in (signal.SIGINT, signal.SIGTERM, signal.SIGCHLD, signal.SIGPIPE):
        signal.signal(signum, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    asyncio.set_event_loop(asyncio.new_event_loop())
    os.environ.clear()
    os.environ.update(env)
    if cwd:
        os.chdir(cwd)
    if "matplotlib" in sys.modules:
        import matplotlib

        matplotlib.rcParams["backend"] = env.get("MPLBACKEND",
                                                 "module://matplotlib_inline.backend_inline")
        pyplot = sys.modules.get("matplotlib.pyplot")
        if pyplot is not None:  # a warm-up drew with Agg: pyplot picks the backend anew
            pyplot.close("all")
            pyplot._backend_mod = None
    sys.argv = [sys.executable, "-f", connection_file]
    from ipykernel.kernelapp import IPKernelApp

    app = IPKernelApp.instance()
    # parent_handle: the kernel exits when the worker that forked it dies (and prints no
    # console banner, which it does for kernels it believes were started by hand).
    app.initialize(["-f", connection_file, "--HistoryManager.enabled=False",
                    f"--IPKernelApp.parent_handle={os.getppid()}"])
    app.start()
