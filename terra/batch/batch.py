"""Build many parameterised notebook reports in parallel, incrementally and atomically.

Layout of ``out_dir``::

    <key>/<key>.ipynb  executed notebook (kept for failed jobs too, error visible)
    <key>/<key>.html   self-contained HTML report
    <key>/<key>.pdf    PDF report (when PDF is on and the job succeeded)
    <key>/fingerprint.json   written last, only for a complete successful report
    summary.csv, summary.xlsx, index.html
    .terra-build.lock, .terra-build.lock.json   the folder's lock and its holder

A build holds an exclusive lock on ``out_dir`` from start to end (``folder_lock``); a
second build into the same folder waits for it, saying so on stderr, or gives up after
``lock_timeout`` seconds. The summary tables and the index list every complete report in
the folder: this build's jobs first, in their order, then the reports of earlier builds
of other jobs (status "kept"), by key.

A job is *cached* (not run) when its manifest's fingerprint matches and all its outputs
exist. The fingerprint covers the notebook's bytes, the parameters, title and subtitle,
the caller's ``extra_fingerprint`` (data files, versions), the templates and this
package's code, and whether a PDF is built.

A job names a notebook and its parameters; a build's one-line summary counts the states:

>>> import tempfile
>>> job = Job("tire-a_soil-1", Path("design_report.ipynb"), {"load_kgf": 2600},
...           "Tire A on soil 1")
>>> job.key, job.parameters["load_kgf"], job.subtitle
('tire-a_soil-1', 2600, '')
>>> with tempfile.TemporaryDirectory() as tmp:
...     result = BuildResult(Path(tmp), [JobResult("a", "A", "", "built"),
...                                      JobResult("b", "B", "", "failed", "ValueError: x")],
...                          pdf=False)
...     print(result.summary_line(), result.ok)
2 reports: 1 built, 0 cached, 1 failed False
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
import multiprocessing
import os
import re
import socket
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from datetime import date, datetime
from pathlib import Path

from . import render
from ..files import atomic_write, remove_stale_temps
from .worker import MANIFEST, Outcome, Task, output_paths, read_manifest

FORMAT = 1  # bump to invalidate every cached report when the layout changes
_KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


@dataclass(frozen=True)
class Job:
    """One report to build: a notebook run with *parameters*.

    Parameters
    ----------
    key : str
        Unique name; also the report's folder and file names (letters, digits, ``._-``).
    notebook : Path
        The parameterised notebook (a cell tagged ``parameters``).
    parameters : dict
        Injected by papermill; must be JSON-serialisable (they are fingerprinted).
    title, subtitle : str
        Shown in the report's title block and in the index.
    cost : float
        Relative running time, for scheduling only: the costliest jobs start first, so
        that a long one does not run alone at the end of a build.
    """

    key: str
    notebook: Path
    parameters: dict
    title: str
    subtitle: str = ""
    cost: float = 1.0


@dataclass
class JobResult:
    """The state of one report after a build."""

    key: str
    title: str
    subtitle: str
    status: str  # "built", "cached" or "failed"; "kept": another build's report (see build)
    reason: str = ""  # one line, for failed jobs
    ipynb: Path | None = None
    html: Path | None = None
    pdf: Path | None = None
    summary: dict = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)  # stage -> seconds (built jobs)


@dataclass
class BuildResult:
    """Outcome of ``build``: one ``JobResult`` per job, in the order given.

    ``others`` are the complete reports already in the folder that are not jobs of this
    build (status "kept"); they are listed in the index and summary tables but do not
    count towards ``ok``.
    """

    out_dir: Path
    jobs: list[JobResult]
    pdf: bool  # whether PDFs were built (False when requested but unavailable)
    seconds: float = 0.0
    others: list[JobResult] = field(default_factory=list)

    @property
    def all_reports(self) -> list[JobResult]:
        """This build's jobs, then the other reports in the folder: the index's rows."""
        return [*self.jobs, *self.others]

    def by_status(self, status: str) -> list[JobResult]:
        return [j for j in self.jobs if j.status == status]

    @property
    def failed(self) -> list[JobResult]:
        return self.by_status("failed")

    @property
    def ok(self) -> bool:
        """True when no job failed (the CLI exits non-zero otherwise)."""
        return not self.failed

    def summary_line(self) -> str:
        counts = ", ".join(f"{len(self.by_status(s))} {s}" for s in ("built", "cached", "failed"))
        index = self.out_dir / "index.html"
        where = f" (see {index})" if index.exists() else ""
        n = len(self.others)
        kept = f"; {n} other report{'s' * (n != 1)} kept in the folder" if n else ""
        return f"{len(self.jobs)} reports: {counts}{kept}{where}"


@dataclass(frozen=True)
class IndexSpec:
    """How ``build`` writes ``index.html`` (see ``terra.reporting.index.write_index``).

    ``columns`` of None shows every summary field under its own name.
    """

    title: str = "Reports"
    columns: Sequence[tuple] | None = None
    extra_links: Sequence[tuple[str, str]] = ()


def build(jobs: Sequence[Job], out_dir: Path, n_jobs: int | None = None, pdf: bool = True,
          progress: bool = True, extra_fingerprint: str = "", *,
          index: IndexSpec | None = IndexSpec(), version: str | None = None,
          kernel_name: str | None = "python3", cell_timeout: float | None = None,
          template_dir: Path = render.TEMPLATES_DIR,
          lock_timeout: float | None = None, preload: Sequence[str] = (),
          scheduler: str | None = None) -> BuildResult:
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
    version : str, optional
        Version printed in the title blocks; default ``terra.__version__``.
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

    Returns
    -------
    BuildResult
        Never raises for a failing notebook: check ``result.ok``.

    Raises
    ------
    FolderBusy
        When another build still holds ``out_dir`` after *lock_timeout*.
    ValueError
        When no Dask scheduler answers at *scheduler*, or it has no workers.
    """
    out_dir = Path(out_dir)
    _check_jobs(jobs)
    out_dir.mkdir(parents=True, exist_ok=True)
    kw = dict(n_jobs=n_jobs, pdf=pdf, progress=progress, extra_fingerprint=extra_fingerprint,
              index=index, version=version, kernel_name=kernel_name,
              cell_timeout=cell_timeout, template_dir=template_dir, preload=preload)
    if scheduler is None:
        with folder_lock(out_dir, lock_timeout):  # execute, render, tables and index
            return _build_locked(jobs, out_dir, **kw)
    from . import remote

    with remote.connect(scheduler, progress) as client:  # a bad address fails before the lock
        with folder_lock(out_dir, lock_timeout):
            return _build_locked(jobs, out_dir, **kw, dask_client=client)


def _build_locked(jobs, out_dir, *, n_jobs, pdf, progress, extra_fingerprint, index, version,
                  kernel_name, cell_timeout, template_dir, preload=(),
                  dask_client=None) -> BuildResult:
    """``build``, once it holds the folder's lock (``seconds`` counts from here).

    With *dask_client*, the reports are made on its cluster (``remote.run_on_dask``) and
    the PDFs need Chromium on its workers; everything else happens here all the same.
    """
    from .kernel import remove_stale_kernel_dirs

    start = time.perf_counter()
    remove_stale_kernel_dirs()  # left by killed builds, in $TMPDIR
    remove_stale_temps(out_dir)  # summary and index temporaries of killed builds
    run_all = _run_all
    if dask_client is not None:
        from . import remote

        run_all = functools.partial(remote.run_on_dask, dask_client)
    if pdf:
        if dask_client is None:
            no_pdf = None if render.pdf_available() else render.pdf_unavailable_message()
        else:
            no_pdf = remote.pdf_unavailable_message(dask_client)
        if no_pdf:
            print(no_pdf, file=sys.stderr)
            pdf = False
    version = version or _default_version()
    static = _static_fingerprint(template_dir)

    results: dict[str, JobResult] = {}
    tasks: list[Task] = []
    for job in jobs:
        fp = fingerprint(job, extra_fingerprint, static, pdf, version)
        job_dir = out_dir / job.key
        cached = _cached(job, job_dir, fp)
        if cached:
            results[job.key] = cached
            continue
        (job_dir / MANIFEST).unlink(missing_ok=True)  # a rebuild in progress is not complete
        meta = {"title": job.title, "subtitle": job.subtitle, "version": version,
                "date": date.today().isoformat()}
        tasks.append(Task(job.key, Path(job.notebook).resolve(), dict(job.parameters), job_dir,
                          meta, fp, pdf, Path(template_dir), kernel_name, cell_timeout))

    if tasks:
        jobs_by_key = {j.key: j for j in jobs}
        tasks.sort(key=lambda t: -jobs_by_key[t.key].cost)  # stable: given order otherwise
        for outcome in run_all(tasks, n_jobs, progress, len(jobs), len(results),
                               tuple(preload)):
            results[outcome.key] = _from_outcome(jobs_by_key[outcome.key], out_dir, outcome)

    result = BuildResult(out_dir, [results[j.key] for j in jobs], pdf,
                         others=_other_reports(out_dir, {j.key for j in jobs}))
    from .summary import write_summary_tables

    write_summary_tables(result.all_reports, out_dir)
    if index is not None:
        from .index import write_index

        listed = dataclasses.replace(result, jobs=result.all_reports, others=[])
        write_index(listed, out_dir, index.columns, index.title, index.extra_links)
    result.seconds = time.perf_counter() - start
    if progress:
        print(result.summary_line(), file=sys.stderr)
    return result


# --- fingerprints and cache ----------------------------------------------------------


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _static_fingerprint(template_dir: Path) -> str:
    """Hash of the templates and of this package's code (both shape every report)."""
    h = hashlib.sha256()
    roots = [Path(template_dir) / render.HTML_TEMPLATE, Path(__file__).parent]
    if not (roots[0] / "conf.json").is_file():
        raise FileNotFoundError(f"report template {roots[0]} not found; pass template_dir= "
                                "the folder holding terra_html/")
    for root in roots:
        for path in sorted(p for p in root.rglob("*") if p.is_file() and p.suffix != ".pyc"):
            h.update(str(path.relative_to(root.parent)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


_NOTEBOOK_HASHES: dict[tuple[str, int, int], str] = {}


def _notebook_hash(path: Path) -> str:
    """sha256 of a notebook's bytes, memoised by (path, size, mtime) for big batches."""
    st = path.stat()
    memo = (str(path.resolve()), st.st_size, st.st_mtime_ns)
    if memo not in _NOTEBOOK_HASHES:
        _NOTEBOOK_HASHES[memo] = _sha256(path.read_bytes())
    return _NOTEBOOK_HASHES[memo]


def fingerprint(job: Job, extra: str, static: str, pdf: bool, version: str) -> str:
    """sha256 identifying everything a report's content depends on."""
    try:
        params = json.dumps(job.parameters, sort_keys=True, separators=(",", ":"))
    except TypeError as exc:
        raise ValueError(f"job {job.key!r}: parameters must be JSON-serialisable "
                         f"(str, numbers, bool, None, lists, dicts): {exc}") from None
    doc = {"format": FORMAT, "notebook": _notebook_hash(Path(job.notebook)), "parameters": params,
           "title": job.title, "subtitle": job.subtitle, "extra": extra, "static": static,
           "pdf": pdf, "version": version}
    return _sha256(json.dumps(doc, sort_keys=True).encode())


def _manifest_paths(job_dir: Path, manifest: dict) -> dict[str, Path] | None:
    """The report's files by kind, from its manifest; None unless all of them exist."""
    outputs = manifest.get("outputs")
    if not isinstance(outputs, dict):
        return None
    paths = {kind: job_dir / name for kind, name in outputs.items() if isinstance(name, str)
             and name}
    if not paths or not all(p.is_file() for p in paths.values()):
        return None
    return paths


def _summary(manifest: dict) -> dict:
    summary = manifest.get("summary")
    return summary if isinstance(summary, dict) else {}


def _cached(job: Job, job_dir: Path, fp: str) -> JobResult | None:
    """The job's JobResult if its report is complete and current, else None."""
    manifest = read_manifest(job_dir)
    if not manifest or manifest.get("fingerprint") != fp:
        return None
    paths = _manifest_paths(job_dir, manifest)
    if paths is None:
        return None
    if "title" not in manifest:  # written before titles were recorded: add them
        manifest.update(title=job.title, subtitle=job.subtitle)
        atomic_write(job_dir / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))
    return JobResult(job.key, job.title, job.subtitle, "cached", "", paths.get("ipynb"),
                     paths.get("html"), paths.get("pdf"), _summary(manifest))


def _other_reports(out_dir: Path, keys) -> list[JobResult]:
    """The complete reports in *out_dir* whose key is not in *keys*, sorted by key.

    A report is complete when its folder has a manifest naming it whose outputs all
    exist (see worker.write_manifest). Title and subtitle come from the manifest; one
    written before they were recorded shows the key.
    """
    others = []
    for job_dir in sorted(out_dir.iterdir(), key=lambda p: p.name):
        key = job_dir.name
        if key in keys or not _KEY.match(key) or not job_dir.is_dir():
            continue
        manifest = read_manifest(job_dir)
        if not manifest or manifest.get("key") != key:
            continue
        paths = _manifest_paths(job_dir, manifest)
        if paths is None:
            continue
        others.append(JobResult(key, str(manifest.get("title") or key),
                                str(manifest.get("subtitle") or ""), "kept", "",
                                paths.get("ipynb"), paths.get("html"), paths.get("pdf"),
                                _summary(manifest)))
    return others


def _from_outcome(job: Job, out_dir: Path, outcome: Outcome) -> JobResult:
    final = output_paths(out_dir / job.key, job.key)
    paths = {kind: final[kind] for kind in outcome.outputs}
    return JobResult(job.key, job.title, job.subtitle, "built" if outcome.ok else "failed",
                     outcome.reason, paths.get("ipynb"), paths.get("html"), paths.get("pdf"),
                     outcome.summary, outcome.timings)


# --- the folder lock ------------------------------------------------------------------

LOCK_FILE = ".terra-build.lock"
HOLDER_FILE = ".terra-build.lock.json"  # sidecar: who holds the lock, for the waiting message


class FolderBusy(TimeoutError):
    """Another build holds the reports folder (``build(..., lock_timeout=...)`` ran out)."""


@contextlib.contextmanager
def folder_lock(out_dir: Path, timeout: float | None = None, poll: float = 0.2):
    """Hold an exclusive ``flock`` on *out_dir* for the ``with`` block.

    While another process holds it, print on stderr which folder and which holder (pid,
    host, start time, from the sidecar ``HOLDER_FILE``) and wait: forever when *timeout*
    is None, else raise ``FolderBusy`` after *timeout* seconds (at once for 0). The
    operating system releases the lock when its holder dies, so a killed build never
    leaves a stale lock; the lock file itself stays (removing it would let two builds
    lock two different files). On a filesystem without locks, warn and go on unlocked.
    """
    import fcntl

    out_dir = Path(out_dir)
    # Read-only suffices for flock, and lets users of a shared folder lock a file
    # another user created.
    fd = os.open(out_dir / LOCK_FILE, os.O_RDONLY | os.O_CREAT, 0o666)
    try:
        if not _try_flock(fd, out_dir):
            folder, holder = out_dir.resolve(), _holder(out_dir)
            if timeout is not None and timeout <= 0:
                raise FolderBusy(f"reports folder {folder} is in use by another build "
                                 f"({holder}); not waiting")
            limit = "" if timeout is None else f" (at most {timeout:g} s)"
            print(f"Reports folder {folder} is in use by another build ({holder}); waiting "
                  f"for it to finish{limit}...", file=sys.stderr, flush=True)
            waited = time.monotonic()
            if timeout is None:
                fcntl.flock(fd, fcntl.LOCK_EX)
            else:
                while not _try_flock(fd, out_dir):
                    left = waited + timeout - time.monotonic()
                    if left <= 0:
                        raise FolderBusy(f"reports folder {folder} is still in use by "
                                         f"another build ({_holder(out_dir)}) after waiting "
                                         f"{timeout:g} s")
                    time.sleep(min(poll, left))
            print(f"Reports folder {folder} is free after {time.monotonic() - waited:.0f} s; "
                  "building.", file=sys.stderr, flush=True)
        holder_file = out_dir / HOLDER_FILE
        atomic_write(holder_file, json.dumps({
            "pid": os.getpid(), "host": socket.gethostname(),
            "started": datetime.now().isoformat(timespec="seconds"),
            "command": " ".join(sys.argv)}))
        try:
            yield
        finally:
            holder_file.unlink(missing_ok=True)  # while still locked: never someone else's
    finally:
        os.close(fd)  # releases the lock


def _try_flock(fd: int, out_dir: Path) -> bool:
    """Take the lock without waiting: True if taken (or locks unsupported), False if held."""
    import fcntl

    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    except OSError as exc:  # e.g. ENOLCK: a network filesystem without lock support
        print(f"warning: cannot lock reports folder {out_dir} ({exc}); building without "
              "protection against a concurrent build", file=sys.stderr)
    return True


def _holder(out_dir: Path) -> str:
    """'pid 123 on host, started 2024-05-01 10:02:03' from the sidecar, if readable."""
    for _ in range(3):  # the holder writes it just after taking the lock
        try:
            info = json.loads((out_dir / HOLDER_FILE).read_text(encoding="utf-8"))
            return (f"pid {info['pid']} on {info['host']}, started "
                    f"{str(info['started']).replace('T', ' ')}")
        except (OSError, ValueError, KeyError, TypeError):
            time.sleep(0.1)
    return "holder unknown"


# --- running --------------------------------------------------------------------------


def _run_all(tasks: list[Task], n_jobs: int | None, progress: bool, total: int, done: int,
             preload: tuple[str, ...] = ()):
    """Yield an Outcome per task, running them in a pool of worker processes."""
    from .worker import init_worker, run_task

    workers = max(1, min(n_jobs or os.cpu_count() or 1, len(tasks)))
    # spawn: workers must not inherit the parent's threads, locks or event loops.
    ctx = multiprocessing.get_context("spawn")
    with progress_bar(total, done, progress) as advance:
        pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=init_worker,
                                   initargs=(preload, any(t.pdf for t in tasks)))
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


@contextlib.contextmanager
def progress_bar(total: int, done: int, progress: bool):
    """A report progress bar on stderr for the block; yields ``advance(outcome)``."""
    from tqdm import tqdm

    bar = tqdm(total=total, initial=done, unit="report", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    failed = 0

    def advance(outcome: Outcome) -> None:
        nonlocal failed
        failed += not outcome.ok
        bar.set_postfix_str(f"{failed} failed" if failed else outcome.key, refresh=False)
        bar.update()

    try:
        yield advance
    finally:
        bar.close()


def _check_jobs(jobs: Sequence[Job]) -> None:
    seen: set[str] = set()
    for job in jobs:
        if not _KEY.match(job.key):
            raise ValueError(f"job key {job.key!r} must be letters, digits, '.', '_' or '-' "
                             "(it names the report's folder and files)")
        if job.key in seen:
            raise ValueError(f"job key {job.key!r} appears twice; keys must be unique")
        seen.add(job.key)
        if not Path(job.notebook).is_file():
            raise FileNotFoundError(f"job {job.key!r}: notebook {job.notebook} does not exist")


def _default_version() -> str:
    try:
        from terra import __version__
    except ImportError:
        return "unknown"
    return __version__
