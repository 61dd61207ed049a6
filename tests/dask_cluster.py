"""A real Dask cluster for the tests: ``dask scheduler`` and ``dask worker`` processes.

Everything listens on 127.0.0.1 on ports the system picks. Each process runs in its own
session so that stopping it stops what it started (a worker's report processes and
kernels); the scheduler exits by itself after ``IDLE`` seconds without clients and the
workers when their scheduler is gone, so nothing outlives a test run that is killed.
With *tmpdir*, the cluster's processes (not the tests') have their $TMPDIR there.

The tests share one cluster (conftest's session fixture ``dask_cluster``): their
modules are in one xdist group, so that a single xdist worker starts it.
"""

import contextlib
import os
import signal
import subprocess
import sys
from pathlib import Path

from support import wait_until

DASK = str(Path(sys.executable).with_name("dask"))
START_TIMEOUT = 60.0       # [s] for the scheduler and workers to come up
IDLE = "300s"              # the scheduler's --idle-timeout


class Cluster:
    def __init__(self, folder, tmpdir=None):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.scheduler_file = self.folder / "scheduler.json"
        self.scheduler = None
        self.workers = []
        self.tmpdir = None if tmpdir is None else Path(tmpdir)
        self.env = dict(os.environ)
        if self.tmpdir is not None:
            self.tmpdir.mkdir(parents=True, exist_ok=True)
            self.env["TMPDIR"] = str(self.tmpdir)

    @property
    def address(self):
        import json

        return json.loads(self.scheduler_file.read_text())["address"]

    def _start(self, args, name):
        log = open(self.folder / f"{name}.log", "wb")
        return subprocess.Popen([DASK, *args], stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True, cwd=self.folder, env=self.env)

    def start_worker(self, name, nthreads=1):
        folder = self.folder / name
        folder.mkdir(exist_ok=True)
        # No nanny: a killed worker stays dead, as a lost machine would.
        worker = self._start(["worker", "--scheduler-file", str(self.scheduler_file),
                              "--nthreads", str(nthreads), "--no-nanny", "--no-dashboard",
                              "--host", "127.0.0.1", "--name", name,
                              "--local-directory", str(folder), "--death-timeout", "30"], name)
        self.workers.append(worker)
        return worker

    def wait_for(self, n_workers):
        from distributed import Client

        with Client(scheduler_file=str(self.scheduler_file), timeout=START_TIMEOUT) as c:
            c.wait_for_workers(n_workers, timeout=START_TIMEOUT)

    def kill(self, process):
        """SIGKILL a process and everything in its session."""
        with contextlib.suppress(ProcessLookupError):
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(10)

    def stop(self):
        """Stop the workers one at a time, then the scheduler.

        SIGTERM to all at once races in Dask's shutdown about one time in six and then
        waits out the 15 s before the SIGKILL.
        """
        for process in [*self.workers, self.scheduler]:
            if process is None or process.poll() is not None:
                continue
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGTERM)
            try:
                process.wait(15)
            except subprocess.TimeoutExpired:
                self.kill(process)


@contextlib.contextmanager
def dask_cluster(folder, n_workers=2, nthreads=1, tmpdir=None):
    """Start a scheduler and *n_workers* workers; yield the :class:`Cluster`; stop them."""
    cluster = Cluster(folder, tmpdir)
    try:
        cluster.scheduler = cluster._start(
            ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(cluster.scheduler_file), "--idle-timeout", IDLE],
            "scheduler")
        wait_until(cluster.scheduler_file.exists, START_TIMEOUT,
                   "the Dask scheduler to write its address (see scheduler.log in "
                   f"{cluster.folder})", cluster.scheduler)
        for i in range(n_workers):
            cluster.start_worker(f"worker{i}", nthreads)
        cluster.wait_for(n_workers)
        yield cluster
    finally:
        cluster.stop()
