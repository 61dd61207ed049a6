r"""What runs inside a batch worker process: execute one notebook, render it, record it.

Each worker imports papermill and nbconvert once (``init_worker``) and then runs many
tasks. Every output goes to a temporary sibling first and is renamed into place; the
manifest (``fingerprint.json``) is written last and only for a successful report, so a
report directory with a manifest is always complete.

A failed job's reason is one line:

>>> one_line("\n  Traceback (most recent call last):\n  File ...")
'Traceback (most recent call last):'
>>> one_line("x" * 10, limit=5)
'xxxx…'
>>> output_paths(Path("reports/a"), "a")["html"].as_posix()
'reports/a/a.html'
"""

from __future__ import annotations

import json
import multiprocessing
import os
import sys
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from . import forked, render
from ..files import atomic_write, remove_stale_temps, temp_sibling
from .chromium import browser as start_browser
from .summary import read_summary

MANIFEST = "fingerprint.json"


@dataclass(frozen=True)
class Task:
    """Everything a worker needs to build one report (picklable)."""

    key: str
    notebook: Path
    parameters: dict
    job_dir: Path
    metadata: dict  # nb.metadata["terra"]: title, subtitle, version, date
    fingerprint: str
    pdf: bool
    template_dir: Path
    kernel_name: str | None
    cell_timeout: float | None
    cwd: Path | None = None  # where the notebook runs; default its own folder, as in Jupyter
    page_budget: int | None = None  # the job's (see Job): a PDF over it is printed tighter


@dataclass
class Outcome:
    """What a worker reports back for one task."""

    key: str
    ok: bool
    reason: str = ""
    outputs: dict[str, str | None] = field(default_factory=dict)  # kind -> file name
    summary: dict = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)  # stage -> seconds
    pages: int | None = None  # of the PDF made (render.pdf_pages)


def worker_context():
    """The multiprocessing context of the pool workers: a fork server where there is one.

    Workers must not inherit the build's threads, locks or event loops, so they are not
    forked from it. A fork server is a fresh single-threaded process that imports the
    kernel's modules, nbconvert and papermill once and forks every worker of every build
    in this process from that state: a pool starts in milliseconds instead of paying
    those imports in each worker. Elsewhere, or where $TMPDIR is too long a path for the
    server's socket (108 bytes at most, on Linux): spawn.
    """
    import tempfile

    socket = Path(tempfile.gettempdir(), "pymp-01234567", "listener-01234567")
    if "forkserver" not in multiprocessing.get_all_start_methods() or \
            len(os.fsencode(socket)) > 100:
        return multiprocessing.get_context("spawn")
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload([__name__, *forked.KERNEL_MODULES, "nbconvert", "papermill"])
    return ctx


def init_worker(preload: tuple[str, ...] = (), browser: bool = False,
                environ: dict[str, str] | None = None) -> None:
    """Pool initializer: pay the import costs once per worker, not once per report.

    The kernel's modules and *preload* (the notebooks' own) are imported first, before
    anything starts threads or event loops, and kernels are then forked from this process
    (``terra.batch.forked``); then papermill's and nbconvert's. With *browser*, the
    worker's Chromium for the PDFs is started too. *environ*: the build's environment now
    (a worker forked from a fork server started earlier would have that time's).
    """
    import tempfile

    from .kernel import IsolatedKernelManager  # lazy: jupyter_client in a worker process only

    _die_with_the_build()
    if environ is not None:
        os.environ.clear()
        os.environ.update(environ)
        tempfile.tempdir = None  # $TMPDIR read anew
    try:
        forked.preload(preload)
        IsolatedKernelManager.fork_kernels = True
    except Exception as exc:  # noqa: BLE001 - only speed is lost: kernels start afresh
        print(f"terra: preloading the report modules failed ({type(exc).__name__}: "
              f"{one_line(str(exc))}); kernels start without it", file=sys.stderr)
    if browser:  # Chromium boots while the first report runs, not when its PDF is due
        start_browser()
    import nbconvert  # noqa: F401 - here, once per worker; never in the build process
    import papermill  # noqa: F401


def _die_with_the_build() -> None:
    """Linux: have the kernel send this worker SIGTERM when the build process dies.

    An idle pool worker of a killed build would otherwise wait on its task queue for
    ever (it holds both ends of that pipe), with its preloaded state and its Chromium.
    SIGTERM exits through ``sys.exit``, so the Chromium is closed by its atexit hook.
    """
    import ctypes
    import signal

    try:
        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signal.SIGTERM) != 0:  # PR_SET_PDEATHSIG
            return
    except (OSError, AttributeError):  # not Linux
        return
    signal.signal(signal.SIGTERM, _end_with_the_build)
    # A fork server's children hold its "alive" pipe, which keeps the server (this
    # worker's parent) running until they end: let go, so that it ends with the build.
    from multiprocessing import forkserver

    alive = getattr(forkserver._forkserver, "_forkserver_alive_fd", None)
    if alive is not None:
        os.close(alive)
        forkserver._forkserver._forkserver_alive_fd = None
    # The signal comes when the process that forked this one dies: the build itself, or
    # its fork server, which exits when the build does (its only client).
    parent = multiprocessing.parent_process()      # the build, whichever forked this one
    if parent is not None and not parent.is_alive():  # it died before prctl
        sys.exit(128 + signal.SIGTERM)


def _end_with_the_build(signum, frame) -> None:
    """SIGTERM: unwind (papermill's cleanup kills the report's kernel); ignore any after.

    A build dies thread by thread, and Linux sends the parent-death signal anew each time
    this worker passes to another of its threads: a second SystemExit, ms later, would
    cut short the kill of the report's kernel that the first set off.
    """
    import signal

    signal.signal(signum, signal.SIG_IGN)
    sys.exit(128 + signum)


def output_paths(job_dir: Path, key: str) -> dict[str, Path]:
    """Final paths of a report's files, by kind."""
    return {kind: job_dir / f"{key}.{kind}" for kind in ("ipynb", "html", "pdf")}


def one_line(text: str, limit: int = 300) -> str:
    """First non-empty line of *text*, shortened to *limit* characters."""
    line = next((ln.strip() for ln in str(text).splitlines() if ln.strip()), "")
    return line if len(line) <= limit else line[: limit - 1] + "…"


def run_task(task: Task) -> Outcome:
    """Build one report; never raises (an unexpected error becomes a failed Outcome)."""
    try:
        return _run_task(task)
    except SystemExit as exc:  # the build died (_end_with_the_build): its cleanups ran
        import atexit  # concurrent.futures would catch it and keep us idle for ever

        atexit._run_exitfuncs()  # the Chromium's close, as at any exit
        sys.stderr.flush()
        os._exit(exc.code if isinstance(exc.code, int) else 1)
    except Exception as exc:  # noqa: BLE001 - a job's failure must not stop the batch
        traceback.print_exc()  # the full story on the worker's stderr
        return internal_error(task.key, exc)


def internal_error(key: str, exc: Exception) -> Outcome:
    """The failed Outcome of a job whose building raised *exc* (not its notebook)."""
    return Outcome(key, ok=False,
                   reason=f"internal error: {type(exc).__name__}: {one_line(str(exc))}")


def _execute(task: Task, executed_path: Path):
    """Run the notebook with papermill into *executed_path*.

    Returns (failure reason, timings, the executed notebook or None when it must be read
    back from *executed_path*: papermill returns it only when every cell ran).
    """
    import nbformat  # papermill and the kernels: only in a worker process
    import papermill
    from papermill.exceptions import PapermillExecutionError

    from .kernel import IsolatedKernelManager  # lazy: jupyter_client, as papermill

    nb = nbformat.read(task.notebook, as_version=4)
    nb.metadata["title"] = task.metadata.get("title", task.key)
    nb.metadata["terra"] = dict(task.metadata)
    reason, executed = "", None
    start = time.perf_counter()
    try:
        executed = papermill.execute_notebook(
            nb, str(executed_path),
            parameters=task.parameters,
            kernel_name=task.kernel_name,
            cwd=str(task.cwd or task.notebook.parent),
            progress_bar=False,
            request_save_on_cell_execute=False,  # one write at the end, not one per cell
            execution_timeout=task.cell_timeout,
            kernel_manager_class=IsolatedKernelManager,
            shutdown_kernel="immediate",  # graceful shutdown can wait ~2.6 s for nothing
        )
    except PapermillExecutionError as exc:
        reason = f"{exc.ename}: {one_line(exc.evalue)} (cell [{exc.exec_count}])"
    except Exception as exc:  # noqa: BLE001 - kernel died, timeout, bad parameters...
        reason = f"{type(exc).__name__}: {one_line(str(exc))}"
    timings = {"execute": time.perf_counter() - start}
    if not executed_path.exists():
        # papermill only writes the output itself for cell errors; keep the failure visible.
        nb.cells.insert(0, nbformat.v4.new_markdown_cell(
            f"**This report failed before it could run:** `{reason}`"))
        nbformat.write(nb, str(executed_path))
    return reason, timings, executed


def _run_task(task: Task) -> Outcome:
    if _build_gone():  # a task still queued when the build was killed
        return Outcome(task.key, ok=False, reason=ABANDONED)
    task.job_dir.mkdir(parents=True, exist_ok=True)
    remove_stale_temps(task.job_dir)  # only those of dead processes (see terra.files)
    executed_tmp = temp_sibling(output_paths(task.job_dir, task.key)["ipynb"])
    try:
        outcome, files = make_report(task, executed_tmp)
        if _build_gone():
            return Outcome(task.key, ok=False, reason=ABANDONED)
        commit(task, outcome, files)
    finally:
        executed_tmp.unlink(missing_ok=True)
    return outcome


def make_report(task: Task, executed_path: Path) -> tuple[Outcome, dict]:
    """Execute and render one report, placing nothing in ``task.job_dir``.

    The executed notebook goes to *executed_path*; returns the Outcome (without
    ``outputs``) and the report's files by kind for ``commit``: the notebook's path, the
    HTML text and the PDF bytes, None for a kind not produced (no HTML when rendering
    failed, no PDF when off or when the report failed).
    """
    import nbformat  # only in a worker process

    reason, timings, executed = _execute(task, executed_path)
    if executed is None:
        executed = nbformat.read(str(executed_path), as_version=4)
    cells = [c.metadata.get("papermill", {}).get("duration") or 0.0 for c in executed.cells]
    timings["cells"] = float(sum(cells))

    start = time.perf_counter()
    try:
        page = render.render_html(executed, task.key, task.template_dir)
    except Exception as exc:  # noqa: BLE001 - e.g. math that cannot become MathML
        page, reason = None, reason or f"HTML: {one_line(str(exc))}"
    timings["html"] = time.perf_counter() - start

    pdf = None
    if task.pdf and not reason:
        start = time.perf_counter()
        try:
            pdf = render.render_pdf(executed, task.key, task.template_dir, html=page,
                                    page_budget=task.page_budget)
        except Exception as exc:  # noqa: BLE001 - keep the HTML, report the PDF failure
            reason = f"PDF: {one_line(str(exc))}"
        timings["pdf"] = time.perf_counter() - start
    outcome = Outcome(task.key, ok=not reason, reason=reason, summary=read_summary(executed),
                      timings=timings, pages=render.pdf_pages(pdf))
    return outcome, {"ipynb": executed_path, "html": page, "pdf": pdf}


def commit(task: Task, outcome: Outcome, files: dict) -> None:
    """Move a report's *files* into ``task.job_dir``; the manifest last, for a success only.

    *files* maps each kind of ``output_paths`` to a temporary file in that folder (renamed
    into place), the contents (str or bytes, written atomically), or None: an output of
    an older run of that kind is removed, so that none outlives its report. Sets
    ``outcome.outputs`` to the names placed.
    """
    final = output_paths(task.job_dir, task.key)
    for kind, path in final.items():
        data = files.get(kind)
        if data is None:
            path.unlink(missing_ok=True)
        elif isinstance(data, Path):
            os.replace(data, path)
        else:
            atomic_write(path, data)
    outcome.outputs = {kind: path.name for kind, path in final.items()
                       if files.get(kind) is not None}
    if outcome.ok:
        write_manifest(task, outcome)  # last: its presence certifies the outputs above


ABANDONED = "abandoned: the build process is gone (its folder lock with it)"


def _build_gone() -> bool:
    """True in a pool worker whose build process has died.

    Its lock on the reports folder died with it and another build may now be writing
    there, so the worker must not move anything more into place; the report, left
    without a manifest, is rebuilt by the next run. (A worker finishes its task even
    when the parent is killed; only then does it notice the closed queue and exit.)
    """
    import multiprocessing

    parent = multiprocessing.parent_process()
    return parent is not None and not parent.is_alive()


def write_manifest(task: Task, outcome: Outcome) -> None:
    """Record a complete report: fingerprint, output names, summary, timings, title."""
    manifest = {
        "fingerprint": task.fingerprint,
        "key": task.key,
        "outputs": outcome.outputs,
        "summary": outcome.summary,
        "timings": outcome.timings,
        "pages": outcome.pages,              # of the PDF, and what it was allowed
        "page_budget": task.page_budget,
        "built": task.metadata.get("date", ""),
        # so that a later build of other jobs into the same folder can list this report
        "title": task.metadata.get("title", task.key),
        "subtitle": task.metadata.get("subtitle", ""),
    }
    atomic_write(task.job_dir / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))


def read_manifest(job_dir: Path) -> dict | None:
    """Return a report's manifest, or None when absent, unreadable or not a JSON object.

    Manifests written before titles were recorded have no ``title``/``subtitle``.
    """
    try:
        manifest = json.loads((job_dir / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return manifest if isinstance(manifest, dict) else None
