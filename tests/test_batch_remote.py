"""``build(..., scheduler=...)`` and ``terra reports --scheduler``, against real processes.

One ``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1 (tests/dask_cluster.py),
the session's (conftest's ``dask_cluster``, shared with test_partitioned_dask.py), serve the
whole module; their $TMPDIR is a folder of the test's own, where their staging folders
can be watched. The same design reports (two, and one that fails) are built
locally and through the cluster, and compared; one worker is killed while it runs a
report; a client is killed while its report runs; the CLI builds a small cases file.
Every wait is bounded; the cluster is always stopped.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import nbformat
import pytest

distributed = pytest.importorskip(
    "distributed", reason="Dask's distributed scheduler is not installed: "
                          "pip install 'dask[distributed]' (pinned in environment.txt)")

from support import file_identities, gated_notebook, wait_until  # noqa: E402

from terra.batch import Job, build, pdf_available  # noqa: E402
from terra.batch import remote  # noqa: E402
from terra.files import owner_gone  # noqa: E402
from terra.batch.worker import MANIFEST, Outcome, Task, read_manifest  # noqa: E402
from terra.reports.build import PRELOAD, case_jobs, default_jobs  # noqa: E402

ROOT = Path(__file__).parents[1]
EMPTY = ROOT / "notebooks" / "_empty.ipynb"
PDF = pdf_available()  # PDFs too where Chromium is installed (on the workers: this machine)
TIMEOUT = 300  # [s] for any one build
DESIGN = default_jobs()[:2]  # one report per worker: one can be killed mid-report
BAD = dataclasses.replace(DESIGN[0], key="bad-tire",
                          parameters={**DESIGN[0].parameters, "tire": "no-such-tire"})
JOBS = [*DESIGN, BAD]

pytestmark = [pytest.mark.cluster, pytest.mark.slow, pytest.mark.xdist_group("dask")]


@pytest.fixture(scope="module")
def cluster(dask_cluster):
    """The scheduler and two single-threaded workers, with their own $TMPDIR."""
    return dask_cluster


@pytest.fixture(scope="module")
def builds(cluster, tmp_path_factory):
    """JOBS built locally and through the cluster, side by side: the Dask build in a
    thread (its reports run on the cluster's workers), the local one here."""
    thread, holder = build_in_thread(JOBS, tmp_path_factory.mktemp("on-dask"), pdf=PDF,
                                     preload=PRELOAD, progress=False,
                                     scheduler=cluster.address)
    local = build(JOBS, tmp_path_factory.mktemp("local"), n_jobs=2, pdf=PDF, preload=PRELOAD,
                  progress=False)
    return local, joined(thread, holder, cluster=cluster)


@pytest.fixture(scope="module")
def local(builds):
    return builds[0]


@pytest.fixture(scope="module")
def on_dask(builds):
    return builds[1]


def by_key(result):
    return {j.key: j for j in result.jobs}


def pdf_comparable(path: Path) -> bytes:
    """A PDF's bytes without what depends on when and after what it was printed.

    Blanked: /CreationDate and /ModDate (the clock), and the names of the tagged
    structure's table cells (``node00004244``), which Chromium numbers on from the pages
    it printed before in the same tab: they depend on which reports a worker printed.
    """
    data = re.sub(rb"/(CreationDate|ModDate) \(D:[^)]*\)", rb"/\1 ()", path.read_bytes())
    return re.sub(rb"\(node\d+\)", b"(node)", data)


def outputs(path: Path) -> list:
    """The outputs of an executed notebook's code cells (papermill's timings left out)."""
    return [c.outputs for c in nbformat.read(path, as_version=4).cells if c.cell_type == "code"]


def assert_same_reports(result, reference, keys):
    """The reports *keys* of two builds are the same: statuses, files, summaries.

    The HTML must be the same bytes, and so must the PDF but for its dates and node
    names (``pdf_comparable``); the executed notebooks the same
    outputs (their metadata has papermill's timings); the manifests the same but for
    the timings.
    """
    mine, theirs = by_key(result), by_key(reference)
    for key in keys:
        a, b = mine[key], theirs[key]
        assert (a.status, a.reason) == (b.status, b.reason), key
        assert a.html.read_bytes() == b.html.read_bytes(), f"{key}: the HTML differs"
        assert (a.pdf is None) == (b.pdf is None) == (not PDF), key
        if PDF:
            assert pdf_comparable(a.pdf) == pdf_comparable(b.pdf), f"{key}: the PDF differs"
        assert outputs(a.ipynb) == outputs(b.ipynb), f"{key}: the notebook's outputs differ"
        ma, mb = read_manifest(a.html.parent), read_manifest(b.html.parent)
        assert ma["summary"] and ma["summary"] == mb["summary"], key
        assert {k: v for k, v in ma.items() if k != "timings"} == \
            {k: v for k, v in mb.items() if k != "timings"}, key
        assert ma["timings"]["execute"] > 0


def worker_pids(cluster) -> dict[str, int]:
    """{address: pid} of the cluster's workers now."""
    with distributed.Client(cluster.address, timeout=30) as client:
        return client.run(os.getpid)


def running_kernels(pid: int) -> list:
    """The report kernels under the Dask worker *pid*: forked by its report processes,
    which are its children (spawned) or its fork server's (see worker_context)."""
    import psutil

    def children(process):
        try:
            return process.children()
        except psutil.Error:
            return []

    try:
        worker = psutil.Process(pid)
    except psutil.NoSuchProcess:
        return []
    reports = []
    for child in children(worker):
        try:
            command = " ".join(child.cmdline())
        except psutil.Error:
            continue
        if "multiprocessing.forkserver" in command:
            reports += children(child)
        elif "spawn_main" in command:
            reports.append(child)
    return [kernel for report in reports for kernel in children(report)]


def live_staging(tmpdir: Path) -> list[Path]:
    """Staging folders in *tmpdir* whose report process is still alive."""
    found = []
    for path in tmpdir.glob("terra-stage-*"):
        pid = int(path.name.split("-")[2])
        if not owner_gone(pid, path.stat().st_mtime):
            found.append(path)
    return found


def build_in_thread(*args, **kwargs):
    """Run ``build`` in a daemon thread; return (thread, result holder)."""
    holder = {}

    def run():
        try:
            holder["result"] = build(*args, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - for the test to raise
            holder["error"] = exc

    thread = threading.Thread(target=run, daemon=True)  # never holds pytest's exit
    thread.start()
    return thread, holder


def task_states(cluster) -> dict[str, str]:
    """{key: state} of every task the scheduler knows, for a failure's message."""
    with distributed.Client(cluster.address, timeout=30) as client:
        return client.run_on_scheduler(lambda dask_scheduler: {
            str(k): f"{ts.state} on {[ws.name for ws in ts.who_has or ()]}"
            for k, ts in dask_scheduler.tasks.items()})


def joined(thread, holder, timeout=TIMEOUT, cluster=None):
    thread.join(timeout)
    if thread.is_alive():
        states = task_states(cluster) if cluster is not None else "?"
        pytest.fail(f"the build did not finish within {timeout} s; the scheduler's tasks: "
                    f"{states}")
    if "error" in holder:
        raise holder["error"]
    return holder["result"]


# --- the same reports as a local build ------------------------------------------------


def test_dask_build_gives_the_local_reports(on_dask, local):
    assert [j.status for j in on_dask.jobs] == [j.status for j in local.jobs] == \
        ["built"] * len(DESIGN) + ["failed"]
    assert on_dask.pdf is local.pdf is PDF
    assert_same_reports(on_dask, local, [j.key for j in DESIGN])
    assert (on_dask.out_dir / "summary.csv").read_text() == \
        (local.out_dir / "summary.csv").read_text()
    assert index_page(on_dask.out_dir) == index_page(local.out_dir)


def index_page(out_dir: Path) -> str:
    """index.html without the minute it was written ("updated 2026-12-15 02:29")."""
    page = (out_dir / "index.html").read_text(encoding="utf-8")
    return re.sub(r"updated \d{4}-\d\d-\d\d \d\d:\d\d", "updated", page)


def test_a_failing_notebook_fails_alone_with_the_local_reason(on_dask, local):
    mine, theirs = by_key(on_dask)["bad-tire"], by_key(local)["bad-tire"]
    assert mine.status == theirs.status == "failed"
    assert mine.reason == theirs.reason and "no-such-tire" in mine.reason, mine.reason
    assert "\n" not in mine.reason
    folder = on_dask.out_dir / "bad-tire"
    assert not (folder / MANIFEST).exists()
    assert mine.ipynb.exists() and outputs(mine.ipynb) == outputs(theirs.ipynb)
    assert not (folder / "bad-tire.pdf").exists()
    with open(on_dask.out_dir / "summary.csv", newline="", encoding="utf-8") as f:
        rows = {r["key"]: r for r in csv.DictReader(f)}
    assert rows["bad-tire"]["status"] == "failed" and rows["bad-tire"]["reason"] == mine.reason


def test_no_temporary_or_staging_file_is_left(on_dask, cluster):
    left = [p for p in on_dask.out_dir.rglob(".*") if ".tmp" in p.name]
    assert not left
    assert not live_staging(cluster.tmpdir)


def test_a_rebuild_through_dask_is_all_cached(on_dask, cluster, monkeypatch):
    reports = {key: file_identities(on_dask.out_dir / key) for key in
               (j.key for j in DESIGN)}
    submitted = []  # not one task sent to the cluster
    submit = distributed.Client.submit
    monkeypatch.setattr(distributed.Client, "submit",
                        lambda self, *a, **kw: submitted.append(a) or submit(self, *a, **kw))
    again = build(DESIGN, on_dask.out_dir, pdf=PDF, preload=PRELOAD, progress=False,
                  scheduler=cluster.address)
    assert [j.status for j in again.jobs] == ["cached"] * len(DESIGN)
    assert submitted == []
    for key, files in reports.items():  # nor one file rewritten
        assert len(files) >= 3 and file_identities(on_dask.out_dir / key) == files, key
    assert [j.summary for j in again.jobs] == [j.summary for j in on_dask.jobs[:len(DESIGN)]]


# --- fault tolerance ------------------------------------------------------------------


@pytest.mark.timeout(2 * TIMEOUT + 120)  # its own bounds fail first, saying more
def test_a_worker_killed_mid_report_has_its_report_rerun(cluster, local, tmp_path):
    """The worker running a report that waits on a gate is killed while it waits; that
    report is run again on the other worker (the gate then open), and the design reports
    are still the local ones."""
    pids = worker_pids(cluster)
    popens = {p.pid: p for p in cluster.workers if p.poll() is None}
    assert len(pids) == 2 and set(pids.values()) <= set(popens)
    marker, gate = tmp_path / "started", tmp_path / "gate"
    held = Job("held", gated_notebook(tmp_path), {"marker": str(marker), "gate": str(gate)},
               "Held")
    thread, holder = build_in_thread([held, *DESIGN], tmp_path / "killed", pdf=PDF,
                                     preload=PRELOAD, progress=False,
                                     scheduler=cluster.address)
    victim = None
    try:
        with distributed.Client(cluster.address, timeout=30) as client:
            def held_worker():
                """The address of the worker running the held report, its kernel up."""
                assert thread.is_alive(), f"the build ended before a worker was killed: {holder}"
                if not marker.exists():
                    return None
                for address, keys in client.processing().items():
                    if any(str(k).startswith("terra-report-held-") for k in keys) and \
                            running_kernels(pids[address]):
                        return address
                return None

            victim = wait_until(held_worker, TIMEOUT, "a worker to run the held report")
            cluster.kill(popens[pids[victim]])
        gate.write_text("open")
        result = joined(thread, holder, cluster=cluster)
    finally:
        gate.write_text("open")
        if victim is not None:  # later tests want two workers again
            cluster.start_worker(f"fresh-{len(cluster.workers)}")
            cluster.wait_for(2)
    assert [j.status for j in result.jobs] == ["built"] * (1 + len(DESIGN)), \
        [j.reason for j in result.jobs]
    assert_same_reports(result, local, [j.key for j in DESIGN])


# --- what a worker leaves and what a client commits ----------------------------------


def test_a_stale_pdf_is_removed_when_the_rebuild_has_none(cluster, tmp_path):
    job = Job("floor", EMPTY, {}, "Floor")
    first = build([job], tmp_path, pdf=False, progress=False, scheduler=cluster.address)
    stale = tmp_path / "floor" / "floor.pdf"
    stale.write_bytes(b"%PDF- an older run")
    (tmp_path / "floor" / MANIFEST).unlink()  # not complete: rebuilt
    again = build([job], tmp_path, pdf=False, progress=False, scheduler=cluster.address)
    assert [first.jobs[0].status, again.jobs[0].status] == ["built", "built"]
    assert not stale.exists() and again.jobs[0].pdf is None
    assert read_manifest(tmp_path / "floor")["outputs"] == {"ipynb": "floor.ipynb",
                                                            "html": "floor.html"}


def test_an_abandoned_build_commits_nothing_and_leaves_no_staging(cluster, tmp_path):
    nb, out = gated_notebook(tmp_path), tmp_path / "reports"
    marker, gate = tmp_path / "started", tmp_path / "gate"
    code = ("import sys; from pathlib import Path; from terra.batch import Job, build\n"
            "build([Job('w', Path(sys.argv[1]), {'marker': sys.argv[2], 'gate': sys.argv[3]},"
            " 'W')], Path(sys.argv[4]), pdf=False, progress=False, scheduler=sys.argv[5])\n")
    with open(tmp_path / "client.log", "w") as log:
        client = subprocess.Popen([sys.executable, "-c", code, str(nb), str(marker), str(gate),
                                   str(out), cluster.address], stdout=log, stderr=log,
                                  env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        wait_until(marker.exists, TIMEOUT, "the report to start on a worker", client)
        client.send_signal(signal.SIGKILL)
        client.wait(30)
        gate.write_text("open")  # the worker's report now completes, for nobody
        wait_until(lambda: not live_staging(cluster.tmpdir), 60,
                   "the worker to remove its staging folder")
        assert not (out / "w").exists()  # only a client writes there, and it is gone
    finally:
        gate.write_text("open")
        if client.poll() is None:
            client.kill()
            client.wait(30)
    # and the cluster still builds
    result = build([Job("w", nb, {}, "W")], out, pdf=False, progress=False,
                   scheduler=cluster.address, lock_timeout=10)
    assert [j.status for j in result.jobs] == ["built"]


# --- the command line -----------------------------------------------------------------


def test_terra_reports_on_a_scheduler_builds_a_cases_file(cluster, tmp_path):
    rows = (ROOT / "examples" / "cases.csv").read_text().splitlines()[:2]  # header, a case
    cases = tmp_path / "cases.csv"
    cases.write_text("\n".join(rows) + "\n")
    out = tmp_path / "reports"
    proc = subprocess.run([str(Path(sys.executable).with_name("terra")), "reports", "--cases",
                           str(cases), "--scheduler", cluster.address, "-o", str(out),
                           "--no-pdf"], capture_output=True, text=True, timeout=TIMEOUT,
                          cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert f"building the reports on {cluster.address}: 2 workers" in proc.stderr
    assert "2/2 [" in proc.stderr  # the progress bar, advanced by the futures
    keys = [j.key for j in case_jobs(cases)[0]] + ["validation"]
    assert len(keys) == 2
    for key in keys:
        manifest = read_manifest(out / key)
        assert manifest and manifest["key"] == key, key
        assert set(manifest["outputs"]) == {"ipynb", "html"}, key
    with open(out / "summary.csv", newline="", encoding="utf-8") as f:
        assert [(r["key"], r["status"]) for r in csv.DictReader(f)] == \
            [(k, "built") for k in keys]
    assert (out / "index.html").exists()


def test_an_unreachable_scheduler_is_one_line_and_builds_nothing(capsys, tmp_path,
                                                                monkeypatch):
    from terra import cluster as terra_cluster
    from terra.cli import main

    monkeypatch.setattr(terra_cluster, "CONNECT_TIMEOUT", 2.0)
    code = main(["reports", "--scheduler", "tcp://127.0.0.1:9", "-o", str(tmp_path / "r"),
                 "--no-pdf"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("terra reports: error: --scheduler tcp://127.0.0.1:9: no Dask "
                          "scheduler answered within 2 s"), err
    assert "Traceback" not in err and not list((tmp_path / "r").iterdir())


# --- without a scheduler, no Dask; with "local", a cluster of this machine -------------

RUN = """
import json, sys
from pathlib import Path
import pint  # imports dask.base when Dask is installed (pint's array support)
def dask_modules():  # not terra.cluster: it imports distributed only to make a client
    return {m for m in sys.modules if m.split(".")[0] in ("dask", "distributed")
            or m == "terra.batch.remote"}
before = dask_modules()
import terra.cli, terra.reports.build
from terra.batch import Job, build
scheduler = sys.argv[2] if len(sys.argv) > 2 else None
result = build([Job(f"e{i}", Path(sys.argv[1]) / "_empty.ipynb", {"index": i}, "E")
                for i in range(2)], Path(sys.argv[1]).parent / "out", pdf=False,
               progress=False, scheduler=scheduler)
print(json.dumps({"status": [j.status for j in result.jobs],
                  "dask": sorted(dask_modules() - before)}))
"""


def run_build(tmp_path, *args, timeout=TIMEOUT):
    folder = tmp_path / "nb"
    folder.mkdir()
    (folder / "_empty.ipynb").write_bytes(EMPTY.read_bytes())
    proc = subprocess.run([sys.executable, "-c", RUN, str(folder), *args], capture_output=True,
                          text=True, timeout=timeout, cwd=tmp_path,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout.splitlines()[-1])


# A local build imports no Dask: tests/test_batch_concurrency.py's builds check it.


def test_scheduler_local_starts_a_cluster_of_daemonic_workers(tmp_path):
    # LocalCluster's workers run under nannies, as daemonic processes: their report
    # processes are started all the same.
    done = run_build(tmp_path, "local")
    assert done["status"] == ["built", "built"]
    assert {"distributed", "terra.batch.remote"} <= set(done["dask"])


# --- pieces ---------------------------------------------------------------------------


class FakeClient:
    def __init__(self, answers):
        self.answers = answers

    def run(self, function, on_error="raise"):
        assert function.__name__ == "pdf_available" and on_error == "return"
        return self.answers


def test_pdfs_off_with_one_message_naming_the_workers_without_chromium(capsys):
    assert remote.pdf_unavailable_message(FakeClient({"tcp://a:1": True})) is None
    message = remote.pdf_unavailable_message(FakeClient(
        {"tcp://a:1": True, "tcp://d:4": False, "tcp://b:2": False,
         "tcp://c:3": ModuleNotFoundError("No module named 'terra'")}))
    assert message.startswith("PDF output disabled (Chromium not found on Dask workers "
                              "tcp://b:2, tcp://d:4): apt-get install")
    assert capsys.readouterr().err == ("terra: Dask worker tcp://c:3 cannot run terra's "
                                       "reports (ModuleNotFoundError: No module named "
                                       "'terra')\n")
    assert remote.pdf_unavailable_message(FakeClient({"tcp://c:3": OSError("x")})) is None


def test_a_task_that_raises_is_a_failed_report_with_one_line(tmp_path):
    class Lost:
        def result(self):
            raise distributed.client.FutureCancelledError("k", "scheduler-connection-lost")

    class Raised:
        def result(self):
            raise RuntimeError("no terra here\nTraceback (most recent call last): ...")

    task = Task("a", EMPTY, {}, tmp_path / "a", {}, "0" * 64, False, tmp_path, None,
                       None)
    raised = remote._collect(task, Raised())
    assert (raised.ok, raised.reason) == (False, "on Dask: RuntimeError: no terra here")
    lost = remote._collect(task, Lost())
    assert not lost.ok and lost.reason.startswith("on Dask: FutureCancelledError: ")
    assert not (tmp_path / "a").exists()  # nothing committed
    assert isinstance(raised, Outcome)
