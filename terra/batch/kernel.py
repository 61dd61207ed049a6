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

from jupyter_client.manager import AsyncKernelManager

INLINE_BACKEND = "module://matplotlib_inline.backend_inline"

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
    return env


class IsolatedKernelManager(AsyncKernelManager):
    """Kernel manager using IPC sockets in a private temporary directory.

    Pass it to papermill/nbclient as ``kernel_manager_class``. The directory is removed
    when the kernel's resources are cleaned up.
    """

    def __init__(self, **kwargs):
        self._private_dir = tempfile.mkdtemp(prefix="terra-kernel-")
        kwargs.setdefault("transport", "ipc")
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

    async def _async_cleanup_resources(self, restart: bool = False) -> None:
        await super()._async_cleanup_resources(restart=restart)
        if not restart:
            shutil.rmtree(self._private_dir, ignore_errors=True)

    # AsyncKernelManager binds cleanup_resources to the base function, not via self.
    cleanup_resources = _async_cleanup_resources

