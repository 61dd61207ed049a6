"""Build the reports on a Dask cluster: one task per report (``build(..., scheduler=...)``).

Only ``build`` with a scheduler imports this module, and only it (with ``terra.cluster``)
imports Dask. The client keeps the lock, the cache, the tables and the index, and writes
every file (``run_on_dask``); a worker makes each report in its own report processes, in
a staging folder, and sends the files back (``run_report``). How, and what happens when
a worker dies: docs/reports.md, "Building on a Dask cluster".

>>> stage_key(Task("a", Path("n.ipynb"), {}, Path("r/a"), {}, "f00d" * 16, False,
...                Path("t"), None, None), "b1d")
'terra-report-a-f00df00df00df00d-b1d'
"""

from __future__ import annotations

import concurrent.futures
import contextlib
import dataclasses
import multiprocessing
import os
import queue
import shutil
import sys
import tempfile
import threading
import traceback
import uuid
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from . import render
from .. import cluster
from ..files import remove_stale_temps
from .kernel import remove_stale_kernel_dirs
from .progress import progress_bar
from .worker import (Outcome, Task, commit, init_worker, internal_error, make_report,
                     one_line, worker_context)

#: Retries of a task that raised (its report process died, say), on top of the reruns of
#: the tasks of a lost worker, which the scheduler makes (``allowed-failures``).
RETRIES = 2


# --- the client -------------------------------------------------------------------------


@contextlib.contextmanager
def connect(address: str, progress: bool = True):
    """A ``distributed.Client`` of the cluster at *address*, once it has a worker."""
    with cluster.client(address) as client:
        n = cluster.wait_for_workers(client, address)
        if progress:
            threads = cluster.worker_threads(client)
            cluster.note(f"building the reports on {cluster.describe(address)}: {n} "
                         f"worker{'s' * (n != 1)}, {threads} thread{'s' * (threads != 1)}")
        yield client


def pdf_unavailable_message(client) -> str | None:
    """Why the PDFs are off when a worker has no Chromium (naming them), else None.

    A worker that cannot even answer (no terra there) is named on stderr; its reports
    will fail with the reason.
    """
    answers = client.run(render.pdf_available, on_error="return")
    for worker, answer in sorted(answers.items()):
        if isinstance(answer, BaseException):
            print(f"terra: Dask worker {worker} cannot run terra's reports "
                  f"({type(answer).__name__}: {one_line(str(answer))})", file=sys.stderr)
    lacking = sorted(w for w, answer in answers.items() if answer is False)
    if not lacking:
        return None
    return (f"PDF output disabled (Chromium not found on Dask worker{'s' * (len(lacking) > 1)} "
            f"{', '.join(lacking)}): apt-get install --no-install-recommends chromium on every "
            "worker, or set TERRA_CHROMIUM there to a Chrome/Chromium executable")


def stage_key(task: Task, build: str) -> str:
    """The Dask key of *task* in the build *build*: its job, fingerprint and build."""
    return f"terra-report-{task.key}-{task.fingerprint[:16]}-{build}"


def run_on_dask(client, tasks: list[Task], n_jobs: int | None, progress: bool, total: int,
                done: int, preload: tuple[str, ...] = (), address: str | None = None):
    """Yield an Outcome per task, each made by a task on *client*'s cluster and committed
    here, in the order they complete: the contract of ``run._run_all``, but for
    *n_jobs*, unused (the cluster's worker threads set how many run at once).

    When the cluster has had no worker for ``cluster.timeout()`` seconds, the tasks not
    done fail, each with that reason (naming *address*, the ``--scheduler`` given), and
    the build goes on to its tables and index with the reports already made.
    """
    address = address or client.scheduler.address
    browser = any(t.pdf for t in tasks)
    sources: dict[Path, bytes] = {}
    build = uuid.uuid4().hex[:8]  # two builds of one report never share a task
    futures = {}
    for i, task in enumerate(tasks):  # the costliest first: tasks come sorted
        if task.notebook not in sources:
            sources[task.notebook] = Path(task.notebook).read_bytes()
        future = client.submit(run_report, task, sources[task.notebook], tuple(preload),
                               browser, key=stage_key(task, build), pure=False,
                               retries=RETRIES, priority=len(tasks) - i)
        futures[future] = task
    try:
        with progress_bar(total, done, progress) as advance:
            try:
                for future in cluster.Watch(client, address).completed(list(futures)):
                    task = futures.pop(future)
                    outcome = _collect(task, future)
                    future.release()  # the files are written: free the worker's copy
                    advance(outcome)
                    yield outcome
            except cluster.Unavailable as gone:  # no worker: the rest fail, the built stay
                for task in list(futures.values()):
                    outcome = Outcome(task.key, ok=False, reason=f"on Dask: {gone}")
                    advance(outcome)
                    yield outcome
    finally:
        if futures:  # left early (an interrupt): nothing more is wanted
            client.cancel(list(futures))


def _collect(task: Task, future) -> Outcome:
    """The committed Outcome of *task*'s finished *future*."""
    from distributed.utils import CancelledError  # Dask: as above

    try:
        outcome, files = future.result()
    except (Exception, CancelledError) as exc:  # noqa: BLE001 - lost, or no terra there
        return Outcome(task.key, ok=False,
                       reason=f"on Dask: {type(exc).__name__}: {one_line(str(exc))}")
    if files is not None:  # None: an internal error, and nothing to place
        task.job_dir.mkdir(parents=True, exist_ok=True)
        remove_stale_temps(task.job_dir)  # only those of dead processes (see terra.files)
        commit(task, outcome, files)
    return outcome


# --- the worker -------------------------------------------------------------------------


def run_report(task: Task, source: bytes, preload: tuple[str, ...], browser: bool):
    """The Dask task: make *task*'s report in this worker's report processes.

    Returns ``(Outcome, {kind: bytes or None})``; raises only when the report process
    died (Dask then retries the task).
    """
    try:
        from distributed import get_worker  # Dask: as above

        nthreads = get_worker().state.nthreads
    except (ImportError, ValueError):  # not in a Dask worker
        nthreads = 1
    return _pools().run((tuple(preload), bool(browser), nthreads), build_staged, task, source)


class _Pools:
    """The report processes of a Dask worker process, kept for all its tasks.

    One ``ProcessPoolExecutor`` of *nthreads* processes (``init_worker`` with the
    build's preload and Chromium flag), created when first needed and again when broken
    (a report process died) or when a build wants another preload or Chromium flag (the
    previous pool then ends once its reports are done).

    Every pool is created, and every report submitted to it, by one thread that lives as
    long as the worker process: a pool starts its processes in the thread that submits,
    and a report process, whose parent-death signal (``PR_SET_PDEATHSIG``, set by
    ``init_worker``) fires when the *thread* that started it ends, would otherwise be
    killed with a Dask thread that ended (they are replaced, e.g. after ``secede``).
    Where the processes come from a fork server (``worker_context``, as in a local build),
    it is their parent, and it ends with this worker process: a pool for another preload
    then starts without paying the imports again.
    """

    def __init__(self):
        self._requests: queue.SimpleQueue = queue.SimpleQueue()
        self._pool = None
        self._pool_key = None
        threading.Thread(target=self._serve, name="terra-report-pools", daemon=True).start()

    def run(self, key, fn, *args):
        """``fn(*args)`` in a report process of the pool for *key*; wait for its result."""
        submitted: concurrent.futures.Future = concurrent.futures.Future()
        self._requests.put((key, fn, args, submitted))
        return submitted.result().result()

    def _serve(self) -> None:
        while True:
            key, fn, args, submitted = self._requests.get()
            try:
                submitted.set_result(self._submit(key, fn, args))
            except BaseException as exc:  # noqa: BLE001 - for the waiting task to raise
                submitted.set_exception(exc)

    def _submit(self, key, fn, args):
        for _ in range(2):
            if self._pool is None or self._pool_key != key:
                self._replace(key)
            try:
                with _children_allowed():  # submit starts the pool's processes
                    return self._pool.submit(fn, *args)
            except BrokenProcessPool:  # a report process died: start afresh
                self._pool_key = None
        raise BrokenProcessPool("the report processes of this Dask worker keep dying")

    def _replace(self, key) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=False)  # its queued reports still run
        remove_stale_kernel_dirs()  # e.g. staging folders of report processes killed
        preload, browser, nthreads = key
        self._pool = ProcessPoolExecutor(
            max(1, nthreads), mp_context=worker_context(),
            initializer=init_worker, initargs=(preload, browser, dict(os.environ)))
        self._pool_key = key
        with _children_allowed(), _without_nanny_trimming():
            for _ in range(max(1, nthreads)):  # each starts a process: all of them, now
                self._pool.submit(int)


_POOLS: _Pools | None = None
_POOLS_LOCK = threading.Lock()


def _pools() -> _Pools:
    global _POOLS
    with _POOLS_LOCK:
        if _POOLS is None:
            _POOLS = _Pools()
        return _POOLS


@contextlib.contextmanager
def _children_allowed():
    """Let this process start processes even when it is a daemonic one.

    A Dask worker under a nanny (``dask worker``'s default, ``LocalCluster``) is a
    daemonic multiprocessing process, and multiprocessing refuses children to those:
    a daemon is terminated without joining its children, which would be orphaned. Ours
    cannot be: each report process asks for SIGTERM when its parent thread dies
    (``init_worker``; the thread lives as long as the worker, see ``_Pools``), its
    kernels exit with it (``parent_handle``) and its Chromium with its pipe.
    """
    config = multiprocessing.current_process()._config
    daemon = config.get("daemon")
    config["daemon"] = False
    try:
        yield
    finally:
        if daemon is None:
            config.pop("daemon", None)
        else:
            config["daemon"] = daemon


@contextlib.contextmanager
def _without_nanny_trimming():
    """Start processes without the malloc trimming a nanny sets for its worker.

    A nanny starts its worker with ``MALLOC_TRIM_THRESHOLD_=65536`` (Dask's
    ``distributed.nanny.pre-spawn-environ``), so that a long-lived worker hands freed
    memory back. A report process gains nothing by it (a report's kernel is a process of
    its own, whose memory goes back when it ends), and its computations take about 10 %
    longer with it. The variable is dropped, for the processes started in the block,
    only when it has the nanny's value; glibc reads it when a process starts.
    """
    name = "MALLOC_TRIM_THRESHOLD_"
    value = os.environ.get(name)
    try:
        import dask  # Dask: as above

        nanny = dask.config.get("distributed.nanny.pre-spawn-environ", default={}).get(name)
    except ImportError:
        nanny = None
    if value is None or nanny is None or str(nanny) != value:
        yield
        return
    del os.environ[name]
    try:
        yield
    finally:
        os.environ[name] = value


def build_staged(task: Task, source: bytes):
    """In a report process: make the report of *task* in a staging folder, removed after.

    The notebook is *source* (its bytes); it runs in its own folder when that exists
    here, else in the staging folder. Returns ``(Outcome, files)``, *files* as bytes by
    kind (None: not produced), or ``(Outcome, None)`` for an internal error.
    """
    staging = Path(tempfile.mkdtemp(prefix=f"terra-stage-{os.getpid()}-"))
    try:
        notebook = staging / "in" / Path(task.notebook).name
        notebook.parent.mkdir()
        notebook.write_bytes(source)
        folder = Path(task.notebook).parent
        template_dir = Path(task.template_dir)
        if not (template_dir / render.HTML_TEMPLATE / "conf.json").is_file():
            template_dir = render.TEMPLATES_DIR  # installed elsewhere here
        staged = dataclasses.replace(task, notebook=notebook, job_dir=staging,
                                     cwd=folder if folder.is_dir() else staging,
                                     template_dir=template_dir)
        outcome, files = make_report(staged, staging / f"{task.key}.ipynb")
        return outcome, {kind: _as_bytes(data) for kind, data in files.items()}
    except Exception as exc:  # noqa: BLE001 - a job's failure must not stop the batch
        traceback.print_exc()  # the full story on the worker's stderr
        return internal_error(task.key, exc), None
    finally:
        shutil.rmtree(staging, ignore_errors=True)


def _as_bytes(data) -> bytes | None:
    if data is None or isinstance(data, bytes):
        return data
    if isinstance(data, Path):
        return data.read_bytes()
    return data.encode("utf-8")  # as atomic_write writes a str
