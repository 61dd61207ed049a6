"""Build many parameterised notebook reports in parallel, incrementally and atomically.

Layout of ``out_dir``: ``<key>/<key>.ipynb`` (kept for failed jobs too), ``.html`` and
``.pdf``, and ``<key>/fingerprint.json``, written last for a complete report; then
``summary.csv``, ``summary.xlsx``, ``index.html`` and the folder's lock (``lock``). The
tables and the index list this build's jobs, in their order, then the complete reports
of earlier builds of other jobs (status "kept"), by key. What is cached: ``cache``.
"""

from __future__ import annotations

import dataclasses
import functools
import numbers
import os
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from datetime import date
from pathlib import Path

from . import render
from .. import cluster
from ..files import check_output, refuse_inputs, remove_stale_temps
from .cache import cached_result, fingerprint, other_reports, static_fingerprint
from .index import IndexSpec, write_index
from .jobs import BuildResult, Job, JobResult, check_jobs
from .lock import HOLDER_FILE, LOCK_FILE, folder_lock
from .progress import progress_bar
from .summary import write_summary_tables
from .worker import (MANIFEST, Outcome, Task, init_worker, output_paths, run_task,
                     worker_context)


def build(jobs: Sequence[Job], out_dir: Path, n_jobs: int | None = None, pdf: bool = True,
          progress: bool = True, extra_fingerprint: str = "", *,
          index: IndexSpec | None = IndexSpec(), version: str = "",
          kernel_name: str | None = "python3", cell_timeout: float | None = None,
          template_dir: Path = render.TEMPLATES_DIR,
          lock_timeout: float | None = None, preload: Sequence[str] = (),
          scheduler: str | None = None,
          inputs: Sequence[tuple[str, str | Path | None]] = ()) -> BuildResult:
    """Execute and render every job that is not up to date, in parallel.

    Parameters
    ----------
    jobs : sequence of Job
    out_dir : Path
        Reports folder (created).
    n_jobs : int, optional
        Worker processes; default ``os.cpu_count()``.
    pdf : bool
        Build PDFs too. Turned off, with one message, when Chromium is missing.
    progress : bool
        Progress bar and final one-line summary on stderr.
    extra_fingerprint : str
        Anything else the reports depend on (data-file hashes, library version).
    index : IndexSpec or None
        Write ``index.html`` as specified; None skips it.
    version : str
        Version printed in the title blocks (the caller's, e.g. ``terra.__version__``);
        "" prints none.
    kernel_name : str or None
        Jupyter kernel; default "python3", the interpreter running the batch.
        None uses each notebook's own kernelspec.
    cell_timeout : float, optional
        Per-cell execution limit [s]; default none.
    template_dir : Path
        Folder with the ``terra_html`` template.
    preload : sequence of str
        Modules the notebooks import, imported once per worker before its kernels are
        forked (``terra.batch.forked``), so no report pays for them.
    lock_timeout : float, optional
        How long to wait [s] while another build holds ``out_dir``; default forever,
        0 gives up at once.
    scheduler : str, optional
        Run each report as a task on this Dask cluster instead of in local processes: a
        scheduler's address, a scheduler file, or "local" (``terra.cluster.client``; see
        ``terra.batch.remote``). Only then is Dask imported. *n_jobs* is then unused.
    inputs : sequence of (what, path)
        The files the jobs read (e.g. ``("cases file", "cases.csv")``): refused when one
        of them is a file the build writes (:func:`check_out_dir`).

    Returns
    -------
    BuildResult
        Never raises for a failing notebook: check ``result.ok``.

    Raises
    ------
    FolderBusy
        When another build still holds ``out_dir`` after *lock_timeout*.
    ValueError
        When no Dask scheduler answers at *scheduler*, or it has no workers; for an
        *n_jobs* that is not a whole number ≥ 1, before anything is made.
    terra.files.OutputError
        Before any work, when *out_dir* cannot be written or would overwrite an input.
    """
    out_dir = Path(out_dir)
    if n_jobs is not None and (isinstance(n_jobs, bool) or not isinstance(n_jobs, numbers.Integral)
                               or n_jobs < 1):
        raise ValueError(f"n_jobs = {n_jobs!r} is not allowed; allowed: a whole number of "
                         "workers ≥ 1, or None for all cores")
    check_jobs(jobs)
    if scheduler is not None:  # one that names no scheduler: refused before anything is made
        cluster.check_address(scheduler)
        cluster.timeout()
    check_out_dir(out_dir, jobs, inputs)
    out_dir.mkdir(parents=True, exist_ok=True)
    kw = dict(n_jobs=n_jobs, pdf=pdf, progress=progress, extra_fingerprint=extra_fingerprint,
              index=index, version=version, kernel_name=kernel_name,
              cell_timeout=cell_timeout, template_dir=template_dir, preload=preload)
    if scheduler is None:
        with folder_lock(out_dir, lock_timeout):  # execute, render, tables and index
            return _build_locked(jobs, out_dir, **kw)
    from . import remote  # lazy: Dask only with a scheduler

    with remote.connect(scheduler, progress) as client:  # a bad address fails before the lock
        with folder_lock(out_dir, lock_timeout):
            return _build_locked(jobs, out_dir, **kw, dask_client=client, scheduler=scheduler)


TABLES_AND_INDEX = ("summary.csv", "summary.xlsx", "index.html")


def written_paths(jobs: Sequence[Job], out_dir: Path) -> list[Path]:
    """Every file a build of *jobs* may write in *out_dir* (see the module docstring)."""
    out_dir = Path(out_dir)
    paths = [out_dir / name for name in (*TABLES_AND_INDEX, LOCK_FILE, HOLDER_FILE)]
    for job in jobs:
        paths += [*output_paths(out_dir / job.key, job.key).values(),
                  out_dir / job.key / MANIFEST]
    return paths


def check_out_dir(out_dir: Path, jobs: Sequence[Job] = (),
                  inputs: Sequence[tuple[str, str | Path | None]] = ()) -> None:
    """Refuse, before any work, an *out_dir* that cannot be written, or a build that would
    overwrite one of its *inputs* (the tables, the index, a report of *jobs*)."""
    check_output(out_dir, folder=True)
    refuse_inputs(written_paths(jobs, out_dir), inputs,
                  allowed=f"a {{what}} that is none of the files written in {out_dir} "
                          f"({', '.join(TABLES_AND_INDEX)} and each report's files)")


def _build_locked(jobs, out_dir, *, n_jobs, pdf, progress, extra_fingerprint, index, version,
                  kernel_name, cell_timeout, template_dir, preload=(),
                  dask_client=None, scheduler=None) -> BuildResult:
    """``build``, once it holds the folder's lock (``seconds`` counts from here).

    With *dask_client*, the reports are made on its cluster (``remote.run_on_dask``) and
    the PDFs need Chromium on its workers; everything else happens here all the same.
    """
    from .kernel import remove_stale_kernel_dirs  # lazy: jupyter_client off "import terra.batch"

    start = time.perf_counter()
    remove_stale_kernel_dirs()  # left by killed builds, in $TMPDIR
    remove_stale_temps(out_dir)  # summary and index temporaries of killed builds
    run_all = _run_all
    if dask_client is not None:
        from . import remote  # lazy: Dask only with a scheduler

        run_all = functools.partial(remote.run_on_dask, dask_client, address=scheduler)
    if pdf:
        if dask_client is None:
            no_pdf = None if render.pdf_available() else render.pdf_unavailable_message()
        else:
            no_pdf = remote.pdf_unavailable_message(dask_client)
        if no_pdf:
            print(no_pdf, file=sys.stderr)
            pdf = False
    static = static_fingerprint(template_dir)

    results: dict[str, JobResult] = {}
    tasks: list[Task] = []
    for job in jobs:
        fp = fingerprint(job, extra_fingerprint, static, pdf, version)
        job_dir = out_dir / job.key
        cached = cached_result(job, job_dir, fp)
        if cached:
            results[job.key] = cached
            continue
        (job_dir / MANIFEST).unlink(missing_ok=True)  # a rebuild in progress is not complete
        meta = {"title": job.title, "subtitle": job.subtitle, "version": version,
                "date": date.today().isoformat()}
        tasks.append(Task(job.key, Path(job.notebook).resolve(), dict(job.parameters), job_dir,
                          meta, fp, pdf, Path(template_dir), kernel_name, cell_timeout,
                          page_budget=job.page_budget))

    if tasks:
        jobs_by_key = {j.key: j for j in jobs}
        tasks.sort(key=lambda t: -jobs_by_key[t.key].cost)  # stable: given order otherwise
        for outcome in run_all(tasks, n_jobs, progress, len(jobs), len(results),
                               tuple(preload)):
            results[outcome.key] = _from_outcome(jobs_by_key[outcome.key], out_dir, outcome)

    result = BuildResult(out_dir, [results[j.key] for j in jobs], pdf,
                         others=other_reports(out_dir, {j.key for j in jobs}))
    write_summary_tables(result.all_reports, out_dir)
    if index is not None:
        listed = dataclasses.replace(result, jobs=result.all_reports, others=[])
        write_index(listed, out_dir, index.columns, index.title, index.extra_links,
                    index.matrix)
    result.seconds = time.perf_counter() - start
    if progress:
        print(result.summary_line(), file=sys.stderr)
    return result


def _from_outcome(job: Job, out_dir: Path, outcome: Outcome) -> JobResult:
    final = output_paths(out_dir / job.key, job.key)
    paths = {kind: final[kind] for kind in outcome.outputs}
    return JobResult(job.key, job.title, job.subtitle, "built" if outcome.ok else "failed",
                     outcome.reason, paths.get("ipynb"), paths.get("html"), paths.get("pdf"),
                     outcome.summary, outcome.timings, outcome.pages, job.page_budget)


def _run_all(tasks: list[Task], n_jobs: int | None, progress: bool, total: int, done: int,
             preload: tuple[str, ...] = ()):
    """Yield an Outcome per task, running them in a pool of worker processes."""
    workers = max(1, min(n_jobs or os.cpu_count() or 1, len(tasks)))
    ctx = worker_context()
    with progress_bar(total, done, progress) as advance:
        pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=init_worker,
                                   initargs=(preload, any(t.pdf for t in tasks),
                                             dict(os.environ)))
        try:
            futures = {pool.submit(run_task, t): t for t in tasks}
            for future in as_completed(futures):
                task = futures[future]
                try:
                    outcome = future.result()
                except Exception as exc:  # noqa: BLE001 - worker process died (e.g. OOM)
                    outcome = Outcome(task.key, ok=False,
                                      reason=f"worker process failed: {type(exc).__name__}: {exc}")
                advance(outcome)
                yield outcome
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
