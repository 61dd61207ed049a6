"""A Jupyter kernel manager that is safe to run many times in parallel.

Two traps of the default ``AsyncKernelManager`` in a parallel batch:

* Kernels on the TCP transport pick random free ports and occasionally race for the same
  one ("Address already in use", then "Kernel died before replying to kernel_info").
  IPC (Unix-socket) transport with each kernel's sockets and connection file in its own
  fresh temporary directory cannot collide.
* ``MPLBACKEND=Agg`` in the parent's environment is inherited by the kernel and silently
  yields notebooks without figures. The kernel gets the inline backend instead.

>>> kernel_env({"MPLBACKEND": "Agg"})["MPLBACKEND"]
'module://matplotlib_inline.backend_inline'
"""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from jupyter_client.asynchronous.client import AsyncKernelClient
from jupyter_client.manager import AsyncKernelManager

from . import forked
from ..files import UNVERIFIABLE_AGE, owner_gone

INLINE_BACKEND = "module://matplotlib_inline.backend_inline"
BATCH_ENV = "TERRA_BATCH"

# The directory holding the ``terra`` package, put first on the kernel's PYTHONPATH so a
# notebook imports the same terra as the batch that runs it (also from a source checkout).
_PACKAGE_ROOT = str(Path(__file__).resolve().parents[2])


def kernel_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """Return the environment for a report kernel, derived from *base* (os.environ)."""
    env = dict(os.environ if base is None else base)
    env["MPLBACKEND"] = INLINE_BACKEND
    paths = [_PACKAGE_ROOT] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
    env.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # silence debugpy's warning
    env[BATCH_ENV] = "1"  # notebooks skip what only a person at the keyboard can use
    return env


class ReadyKernelClient(AsyncKernelClient):
    """A kernel client that is ready as soon as the kernel answers on shell and IOPub.

    jupyter_client's ``wait_for_ready`` then waits a further 0.2 s for IOPub to fall
    silent; nbclient ignores any message not answering its own requests, so that wait
    only idles a worker (0.2 s a report, 20 s of a 13 × 8 build).
    """

    async def _async_wait_for_ready(self, timeout: float | None = None) -> None:
        import asyncio
        import time
        from queue import Empty

        deadline = time.monotonic() + (float("inf") if timeout is None else timeout)
        while True:
            self.kernel_info()
            try:
                msg = await self.shell_channel.get_msg(timeout=1)
            except Empty:
                msg = None
            if msg and msg["msg_type"] == "kernel_info_reply":
                try:  # IOPub is subscribed once a message of this request reaches it
                    await self.iopub_channel.get_msg(timeout=0.2)
                except Empty:
                    pass
                else:
                    self._handle_kernel_info_reply(msg)
                    return
            if not await self._async_is_alive():
                raise RuntimeError("Kernel died before replying to kernel_info")
            if time.monotonic() > deadline:
                raise RuntimeError(f"Kernel didn't respond in {timeout:g} seconds")
            await asyncio.sleep(0)

    wait_for_ready = _async_wait_for_ready


class IsolatedKernelManager(AsyncKernelManager):
    """Kernel manager using IPC sockets in a private temporary directory.

    Pass it to papermill/nbclient as ``kernel_manager_class``. The directory is removed
    when the kernel's resources are cleaned up.
    """

    def __init__(self, **kwargs):
        self._private_dir = tempfile.mkdtemp(prefix=f"terra-kernel-{os.getpid()}-")
        kwargs.setdefault("transport", "ipc")
        kwargs.setdefault("client_class", "terra.batch.kernel.ReadyKernelClient")
        kwargs.setdefault("connection_file", os.path.join(self._private_dir, "kernel.json"))
        # For IPC, ``ip`` is the socket path prefix: sockets become <dir>/kernel-<n>.
        kwargs.setdefault("ip", os.path.join(self._private_dir, "kernel"))
        super().__init__(**kwargs)

    @property
    def private_dir(self) -> str:
        """Directory holding this kernel's connection file and sockets."""
        return self._private_dir

    async def _async_pre_start_kernel(self, **kw):
        kw["env"] = kernel_env(kw.get("env"))
        return await super()._async_pre_start_kernel(**kw)

    #: Fork the kernel from this (preloaded) process when the kernelspec is the stock
    #: ipykernel of this interpreter; set by the batch worker (``terra.batch.forked``).
    fork_kernels = False

    async def _async_launch_kernel(self, kernel_cmd, **kw):
        if not (self.fork_kernels and forked.can_fork(kernel_cmd)):
            return await super()._async_launch_kernel(kernel_cmd, **kw)
        provisioner = self.provisioner
        connection_file = kernel_cmd[kernel_cmd.index("-f") + 1]
        provisioner.process = forked.fork_kernel(connection_file, kw.get("env") or kernel_env(),
                                                 kw.get("cwd"))
        provisioner.pid = provisioner.pgid = provisioner.process.pid
        provisioner.cwd = kw.get("cwd")
        self._reconcile_connection_info(provisioner.connection_info)

    async def _async_wait(self, pollinterval: float = 0.005) -> None:
        # A killed kernel is gone within milliseconds: polling every 0.1 s (the default)
        # idles the worker for most of that.
        await super()._async_wait(pollinterval)

    async def _async_cleanup_resources(self, restart: bool = False) -> None:
        await super()._async_cleanup_resources(restart=restart)
        if not restart:
            shutil.rmtree(self._private_dir, ignore_errors=True)

    # AsyncKernelManager binds cleanup_resources to the base function, not via self.
    cleanup_resources = _async_cleanup_resources


#: The private folders in $TMPDIR named ``terra-<kind>-<pid>-*`` by the process using them.
STALE_KINDS = ("kernel", "chromium", "stage")


def remove_stale_kernel_dirs(tmp_dir: str | Path | None = None) -> list[Path]:
    """Remove the ``terra-kernel-<pid>-*`` folders whose creating process is gone.

    A batch killed while a kernel ran leaves its private folder (connection file, IPC
    sockets) in *tmp_dir* (default ``tempfile.gettempdir()``, i.e. $TMPDIR); so does a
    Chromium (``terra-chromium-``) and a report run for a Dask build (``terra-stage-``,
    see ``terra.batch.remote``). Only this
    user's folders are considered; a folder is removed when the process named in it is
    provably gone (``terra.files.owner_gone``), or, named without a pid (before
    pids were recorded), when untouched for ``UNVERIFIABLE_AGE``. Returns those removed.
    """
    import re
    import stat
    import time

    root = Path(tempfile.gettempdir() if tmp_dir is None else tmp_dir)
    try:
        candidates = [p for kind in STALE_KINDS for p in root.glob(f"terra-{kind}-*")]
    except OSError:
        return []
    removed = []
    for path in candidates:
        try:
            st = path.lstat()
        except OSError:
            continue
        if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
            continue
        match = re.match(rf"terra-(?:{'|'.join(STALE_KINDS)})-(\d+)-", path.name)
        if match:
            stale = owner_gone(int(match[1]), st.st_mtime)
        else:
            stale = time.time() - st.st_mtime > UNVERIFIABLE_AGE
        if stale:
            shutil.rmtree(path, ignore_errors=True)
            removed.append(path)
    return removed
