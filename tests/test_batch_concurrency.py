"""Builds into one reports folder cannot trip over each other (real processes).

* a folder lock for the whole build: a second build waits (saying so), or refuses with
  ``lock_timeout=0`` / ``terra reports --no-wait``; a dead holder's lock is free;
* temporary files carry their owner's pid and are removed only when it is gone;
* the index and summary tables list every complete report in the folder;
* stale ``terra-kernel-<pid>-*`` folders are removed at the start of a build;
* the workers of a killed build move nothing into place.

Every subprocess runs with a timeout; $TMPDIR points into the test's own folder.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import nbformat
import pytest
from support import (FakeClock, dead_pid, finish, gated_notebook, process_alive, python_env,
                     start, wait_until)

from terra.batch import Job, build
from terra.files import UNVERIFIABLE_AGE, host_tag, remove_stale_temps, temp_sibling
from terra.batch.lock import HOLDER_FILE, LOCK_FILE, FolderBusy, folder_lock
from terra.batch.kernel import IsolatedKernelManager, remove_stale_kernel_dirs

ROOT = Path(__file__).parents[1]
EMPTY = ROOT / "notebooks" / "_empty.ipynb"
TIMEOUT = 180  # s, for any one build subprocess

BUILD = """
import json, sys
from pathlib import Path
import pint  # imports dask.base when Dask is installed (pint's array support)
def dask_modules():  # not terra.cluster: it imports distributed only to make a client
    return {m for m in sys.modules if m.split(".")[0] in ("dask", "distributed")
            or m == "terra.batch.remote"}
before = dask_modules()
import terra.cli, terra.reports.build
from terra.batch import Job, build
spec = json.loads(sys.argv[1])
jobs = [Job(key, Path(spec["notebook"]), params, title, subtitle)
        for key, params, title, subtitle in spec["jobs"]]
result = build(jobs, Path(spec["out"]), n_jobs=2, pdf=False, progress=False, version="t",
               lock_timeout=spec.get("lock_timeout"))
print(json.dumps({"dask": sorted(dask_modules() - before)}))
print(json.dumps({"status": {j.key: j.status for j in result.jobs},
                  "others": [j.key for j in result.others]}))
sys.exit(0 if result.ok else 1)
"""

HOLD = """
import sys
from pathlib import Path
from terra.batch.lock import folder_lock
with folder_lock(Path(sys.argv[1])):
    print("locked", flush=True)
    sys.stdin.readline()
"""


def spec(out, notebook, jobs, **kw):
    return json.dumps({"out": str(out), "notebook": str(notebook), "jobs": jobs, **kw})


@pytest.fixture
def live_pid():
    """The pid of a live process that is neither this one nor a build."""
    proc = subprocess.Popen(["sleep", "300"])
    yield proc.pid
    proc.kill()
    proc.wait(timeout=30)


def temp_name(final: str, pid: int, host: str | None = None) -> str:
    return f".{final}.{pid}.{host or host_tag()}.0123abcd.tmp{Path(final).suffix}"


def summary_table(out: Path) -> list[dict]:
    with open(out / "summary.csv", newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# One xdist worker runs these builds that kill, hold and race one another, in turn.
pytestmark = pytest.mark.xdist_group("processes")


# --- (a) two concurrent builds ----------------------------------------------------------


@pytest.mark.slow
def test_concurrent_builds_wait_and_the_index_lists_both(tmp_path):
    nb, out = gated_notebook(tmp_path), tmp_path / "reports"
    marker, gate = tmp_path / "a1.started", tmp_path / "gate"
    first = start(BUILD, [spec(out, nb, [
        ["a1", {"marker": str(marker), "gate": str(gate)}, "Alpha one", "first run"],
        ["a2", {}, "Alpha two", ""]])], tmp_path)
    err_path = tmp_path / "second.err"
    try:
        # The first build holds the folder (its notebook is running) until the gate opens.
        wait_until(marker.exists, TIMEOUT, "the first build's notebook to start", first)
        holder = json.loads((out / HOLDER_FILE).read_text())
        assert holder["pid"] == first.pid and holder["started"]
        with open(err_path, "w") as err_file:
            second = start(BUILD, [spec(out, nb, [["b1", {}, "Beta one", "second run"]])],
                           tmp_path, stderr=err_file)
            try:
                wait_until(lambda: "waiting" in err_path.read_text(), 60,
                           "the second build's waiting message", second)
                assert not (out / "b1").exists()  # it waits before touching the folder
            finally:
                gate.write_text("open")
                out2, _ = finish(second)
    finally:
        gate.write_text("open")
        out1, err1 = finish(first)
    err2 = err_path.read_text()

    assert first.returncode == 0, err1
    assert second.returncode == 0, err2
    assert "Traceback" not in err1 + err2 and "FileNotFoundError" not in err1 + err2
    assert (f"Reports folder {out.resolve()} is in use by another build (pid {first.pid} on "
            in err2)
    assert "waiting for it to finish" in err2
    assert json.loads(out1.splitlines()[-1]) == {"status": {"a1": "built", "a2": "built"},
                                                 "others": []}
    # a local build imports no Dask of its own (pint, which terra imports, imports
    # dask.base already)
    assert json.loads(out1.splitlines()[-2]) == json.loads(out2.splitlines()[-2]) == \
        {"dask": []}
    assert json.loads(out2.splitlines()[-1]) == {"status": {"b1": "built"},
                                                 "others": ["a1", "a2"]}

    # The last build's tables and index list the reports of both, its own first.
    rows = summary_table(out)
    assert [(r["key"], r["title"], r["subtitle"], r["status"]) for r in rows] == [
        ("b1", "Beta one", "second run", "built"), ("a1", "Alpha one", "first run", "kept"),
        ("a2", "Alpha two", "", "kept")]
    index = (out / "index.html").read_text(encoding="utf-8")
    for key, title in (("a1", "Alpha one"), ("a2", "Alpha two"), ("b1", "Beta one")):
        assert f"{key}/{key}.html" in index and title in index
    assert not list(out.rglob(".*.tmp*")), "temporary files left behind"
    assert (out / LOCK_FILE).exists() and not (out / HOLDER_FILE).exists()


@pytest.mark.slow
def test_other_reports_with_old_manifests_and_broken_folders(tmp_path):
    out = tmp_path / "reports"
    build([Job("old", EMPTY, {}, "Old title")], out, pdf=False, progress=False, version="t")
    manifest_path = out / "old" / "fingerprint.json"
    manifest = json.loads(manifest_path.read_text())
    assert (manifest["title"], manifest["subtitle"]) == ("Old title", "")
    del manifest["title"], manifest["subtitle"]  # as written before titles were recorded
    manifest_path.write_text(json.dumps(manifest))
    (out / "incomplete").mkdir()  # a report folder without a manifest is not listed
    (out / "incomplete" / "incomplete.html").write_text("half")
    (out / "missing").mkdir()  # nor one whose outputs are gone
    (out / "missing" / "fingerprint.json").write_text(json.dumps(
        {"key": "missing", "outputs": {"html": "missing.html"}}))

    result = build([Job("new", EMPTY, {"index": 1}, "New")], out, pdf=False, progress=False,
                   version="t")
    assert [(j.key, j.title, j.status) for j in result.others] == [("old", "old", "kept")]
    assert result.ok and [j.status for j in result.jobs] == ["built"]
    assert [r["key"] for r in summary_table(out)] == ["new", "old"]
    assert "1 other report kept in the folder" in result.summary_line()

    # Building the old job again (cached) writes its title into the old manifest.
    result = build([Job("old", EMPTY, {}, "Old title")], out, pdf=False, progress=False,
                   version="t")
    assert [j.status for j in result.jobs] == ["cached"]
    assert json.loads(manifest_path.read_text())["title"] == "Old title"
    assert [(j.key, j.title) for j in result.others] == [("new", "New")]


@pytest.mark.slow
def test_a_failed_other_report_does_not_fail_this_build(tmp_path):
    out = tmp_path / "reports"
    broken = tmp_path / "broken.ipynb"
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell("raise ValueError('no')")]
    nbformat.write(nb, broken)
    assert not build([Job("bad", broken, {}, "Bad")], out, pdf=False, progress=False).ok
    result = build([Job("good", EMPTY, {}, "Good")], out, pdf=False, progress=False)
    assert result.ok and result.others == []  # a failed report has no manifest


# --- (b) refusing, timing out, and a dead holder ----------------------------------------


@pytest.mark.slow
def test_no_wait_refuses_while_another_process_holds_the_folder(tmp_path, capsys,
                                                              monkeypatch):
    out = tmp_path / "reports"
    out.mkdir()
    holder = start(HOLD, [out], tmp_path)
    try:
        wait_until((out / HOLDER_FILE).exists, 60, "the holder to lock the folder", holder)
        # The lock's waits on a fake clock: how long it waited is what it slept, exactly.
        clock = FakeClock()
        monkeypatch.setitem(folder_lock.__wrapped__.__globals__, "time", clock)

        with pytest.raises(FolderBusy) as err:
            build([Job("e", EMPTY, {}, "E")], out, pdf=False, progress=False, lock_timeout=0)
        assert clock.sleeps == []  # refused at once
        assert "waiting" not in capsys.readouterr().err
        message = str(err.value)
        assert str(out.resolve()) in message and f"pid {holder.pid} on " in message
        assert "started" in message and message.endswith("not waiting")
        assert not (out / "e").exists()

        with pytest.raises(FolderBusy, match="after waiting 0.5 s"):
            build([Job("e", EMPTY, {}, "E")], out, pdf=False, progress=False, lock_timeout=0.5)
        # polled every 0.2 s (the default), for 0.5 s in all
        assert clock.sleeps == pytest.approx([0.2, 0.2, 0.1])
        err = capsys.readouterr().err
        assert f"in use by another build (pid {holder.pid}" in err
        assert "waiting for it to finish (at most 0.5 s)" in err
        monkeypatch.undo()

        cli = start("import sys; from terra.cli import main; sys.exit(main())",
                    ["reports", "--no-wait", "--no-pdf", "-o", out], tmp_path)
        cli_out, cli_err = finish(cli, timeout=120)
        assert cli.returncode == 1, cli_err
        assert "Traceback" not in cli_err
        lines = cli_err.strip().splitlines()
        assert len(lines) == 1, cli_err
        assert lines[0].startswith(f"terra reports: reports folder {out.resolve()} is in use "
                                   f"by another build (pid {holder.pid} on ")
        assert lines[0].endswith("not waiting (--no-wait)")
        assert not (out / "validation").exists()
    finally:
        holder.kill()  # SIGKILL: the operating system releases its lock
        finish(holder, timeout=30)

    result = build([Job("e", EMPTY, {}, "E")], out, pdf=False, progress=False, lock_timeout=0)
    assert result.ok and [j.status for j in result.jobs] == ["built"]


def test_folder_lock_excludes_within_one_process_too(tmp_path):
    with folder_lock(tmp_path):
        with pytest.raises(FolderBusy):
            with folder_lock(tmp_path, timeout=0):
                pass
    with folder_lock(tmp_path, timeout=0):  # released on leaving the block
        assert json.loads((tmp_path / HOLDER_FILE).read_text())["pid"] == os.getpid()
    assert not (tmp_path / HOLDER_FILE).exists()


# --- (c) temporary files ---------------------------------------------------------------


def test_temp_names_carry_the_owner():
    name = temp_sibling(Path("out/a/a.ipynb")).name
    assert name.startswith(f".a.ipynb.{os.getpid()}.{host_tag()}.") and name.endswith(".tmp.ipynb")


def test_remove_stale_temps_keeps_live_owners(tmp_path, live_pid):
    dead = dead_pid()
    files = {
        "live": temp_name("a.html", live_pid),
        "mine": temp_name("a.pdf", os.getpid()),
        "dead": temp_name("a.ipynb", dead),
        "legacy": ".a.html.deadbeef.tmp.html",  # before owners were recorded
        "foreign_new": temp_name("b.html", dead, host="ffffffff"),
        "foreign_old": temp_name("c.html", dead, host="ffffffff"),
        "unrelated": ".notes.tmp",
    }
    for name in files.values():
        (tmp_path / name).write_text("x")
    old = time.time() - UNVERIFIABLE_AGE - 60
    os.utime(tmp_path / files["foreign_old"], (old, old))

    removed = remove_stale_temps(tmp_path)
    assert sorted(p.name for p in removed) == sorted(
        files[k] for k in ("dead", "legacy", "foreign_old"))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        files[k] for k in ("live", "mine", "foreign_new", "unrelated"))


@pytest.mark.slow
def test_a_build_removes_only_temps_of_dead_processes(tmp_path, live_pid):
    out = tmp_path / "reports"
    (out / "c").mkdir(parents=True)
    dead = dead_pid()
    keep = [out / "c" / temp_name("c.html", live_pid), out / temp_name("summary.csv", live_pid)]
    drop = [out / "c" / temp_name("c.ipynb", dead), out / temp_name("index.html", dead)]
    for path in keep + drop:
        path.write_text("another run's half-written file")

    proc = start(BUILD, [spec(out, EMPTY, [["c", {"index": 3}, "C", ""]])], tmp_path)
    stdout, stderr = finish(proc)
    assert proc.returncode == 0, stderr
    assert json.loads(stdout.splitlines()[-1])["status"] == {"c": "built"}
    assert all(p.exists() for p in keep), "a live process's temporary file was removed"
    assert not any(p.exists() for p in drop), "a dead process's temporary file was kept"


# --- (d) kernel folders ------------------------------------------------------------------


def test_kernel_dir_names_carry_the_pid(tmp_path, monkeypatch):
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    km = IsolatedKernelManager(kernel_name="python3")
    assert Path(km.private_dir).parent == tmp_path
    assert Path(km.private_dir).name.startswith(f"terra-kernel-{os.getpid()}-")


def test_remove_stale_kernel_dirs(tmp_path, live_pid):
    dead = dead_pid()
    for name in (f"terra-kernel-{dead}-x", f"terra-kernel-{live_pid}-y",
                 f"terra-kernel-{os.getpid()}-z", "terra-kernel-legacy", "terra-kernel-old"):
        (tmp_path / name).mkdir()
        (tmp_path / name / "kernel.json").write_text("{}")
    (tmp_path / f"terra-kernel-{dead}-file").write_text("not a folder")
    old = time.time() - UNVERIFIABLE_AGE - 60
    os.utime(tmp_path / "terra-kernel-old", (old, old))

    removed = remove_stale_kernel_dirs(tmp_path)
    assert sorted(p.name for p in removed) == sorted([f"terra-kernel-{dead}-x",
                                                      "terra-kernel-old"])
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([
        f"terra-kernel-{live_pid}-y", f"terra-kernel-{os.getpid()}-z", "terra-kernel-legacy",
        f"terra-kernel-{dead}-file"])


@pytest.mark.slow
def test_a_build_removes_kernel_dirs_of_dead_processes(tmp_path, live_pid):
    tmpdir = Path(python_env(tmp_path)["TMPDIR"])
    dead = tmpdir / f"terra-kernel-{dead_pid()}-x"
    live = tmpdir / f"terra-kernel-{live_pid}-y"
    for folder in (dead, live):
        folder.mkdir()
        (folder / "kernel.json").write_text("{}")

    proc = start(BUILD, [spec(tmp_path / "reports", EMPTY, [["k", {}, "K", ""]])], tmp_path)
    stdout, stderr = finish(proc)
    assert proc.returncode == 0, stderr
    assert not dead.exists(), "a dead process's kernel folder was kept"
    assert live.exists(), "a live process's kernel folder was removed"
    # and the build's own kernel folders are gone with their kernels
    assert sorted(p.name for p in tmpdir.glob("terra-kernel-*")) == [live.name]


# --- the workers of a killed build -------------------------------------------------------


@pytest.mark.slow
def test_workers_of_a_killed_build_move_nothing_into_place(tmp_path):
    """SIGKILL a build while its worker runs a report: the worker, its kernel and all
    the build's processes end, and nothing is moved into the reports folder.

    The worker hears of it by SIGTERM (PR_SET_PDEATHSIG), sent again each time it passes
    to another of the dying build's threads, milliseconds apart: the first unwinds it
    and kills its kernel, and no later one may cut that short (it did, now and then,
    under load: the kernel and the worker then lived on).
    """
    psutil = pytest.importorskip("psutil")
    nb, out = gated_notebook(tmp_path), tmp_path / "reports"
    marker, gate = tmp_path / "started", tmp_path / "gate"
    log = open(tmp_path / "killed.log", "w")  # not a pipe: the orphans would hold it open
    proc = start(BUILD, [spec(out, nb, [["w", {"marker": str(marker), "gate": str(gate)},
                                         "W", ""]])], tmp_path, stdout=log, stderr=log)
    workers = []
    try:
        wait_until(marker.exists, TIMEOUT, "the notebook to start", proc)
        workers = psutil.Process(proc.pid).children(recursive=True)
        kernels = [p for p in workers if p.ppid() != proc.pid]  # the workers' children
        assert kernels, "no kernel process found"
        names = [f"{p.pid} {' '.join(p.cmdline())[-50:]}" for p in workers]
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        gate.write_text("open")  # a notebook still running would now complete

        wait_until(lambda: not any(process_alive(k.pid) for k in kernels), 60,
                   "the orphaned worker's kernel to end")
        wait_until(lambda: not any(process_alive(p.pid) for p in workers), 60,
                   f"the killed build's processes to end (its worker and resource "
                   f"tracker: {names})")
        # Gone, the worker can place nothing more, and it placed nothing, not even a
        # temporary file.
        assert sorted(p.name for p in out.rglob("*") if p.parent != out) == [], \
            "the killed build's worker left files in the report's folder"

        result = build([Job("w", nb, {}, "W")], out, pdf=False, progress=False,
                       lock_timeout=10)  # the killed build's lock is gone with it
        assert [j.status for j in result.jobs] == ["built"]
    finally:
        gate.write_text("open")
        for p in workers:  # a worker that failed to end would idle on its queue for ever
            try:
                p.kill()
            except psutil.Error:
                pass
        psutil.wait_procs(workers, timeout=30)
        log.close()
