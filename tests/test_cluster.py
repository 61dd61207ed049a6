"""``--scheduler``: every value that names no usable scheduler is one line, and every wait
is bounded (terra.cluster).

Values that are not a scheduler at all (empty, a missing or malformed scheduler file, a
folder, an address without a port) are refused before Dask is imported; peers that are
not a Dask scheduler (an HTTP server, a socket that accepts and stays silent, one that
hangs up) and schedulers without workers are started here, on 127.0.0.1, with the
waits set short through ``TERRA_SCHEDULER_TIMEOUT``.
"""

import contextlib
import http.server
import json
import socket
import threading
from pathlib import Path

import pytest

from support import wait_until

from terra import cluster
from terra.cli import main

ROOT = Path(__file__).resolve().parents[1]
ALLOWED = "; allowed: a running scheduler's address such as tcp://host:8786, a scheduler " \
          "file, or 'local'"
BEFORE = b"case,state\nkept,as it was\n"


@pytest.fixture
def cases(tmp_path):
    path = tmp_path / "cases.csv"
    path.write_text("tire,soil\n14.00-24-10PR-FG,volcanic-clay-w98.2\n")
    return path


def _predict(capsys, cases, scheduler, *extra):
    """``terra predict --scheduler`` onto an output that exists: (status, stderr)."""
    out = cases.with_name("out.csv")
    out.write_bytes(BEFORE)
    code = main(["predict", str(cases), "-o", str(out), "--scheduler", scheduler, *extra])
    err = capsys.readouterr().err
    assert out.read_bytes() == BEFORE, "the output was touched"
    assert not [p.name for p in out.parent.iterdir() if ".tmp" in p.name]
    return code, err


def _one_line(err, command="predict"):
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"terra {command}: error: --scheduler "), err
    return err.rstrip("\n")


def _files(tmp_path):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    (tmp_path / "text.json").write_text("scheduler at tcp://127.0.0.1:8786\n")
    (tmp_path / "list.json").write_text('["tcp://127.0.0.1:8786"]')
    (tmp_path / "no-address.json").write_text('{"type": "Scheduler", "id": "x"}')
    (tmp_path / "binary.json").write_bytes(b"\x00\xff\xfe" * 10)
    (tmp_path / "empty.json").write_bytes(b"")


NOT_A_SCHEDULER_FILE = ("not a scheduler file (JSON with the scheduler's \"address\", as "
                        "`dask scheduler --scheduler-file` writes it)")


@pytest.mark.parametrize("value, shown, problem", [
    ("", "''", "empty"),
    ("  ", "'  '", "empty"),
    ("{tmp}/missing.json", None, "no such scheduler file"),
    ("{tmp}/no/such/folder/sched.json", None, "no such scheduler file"),
    ("sched", None, "no such scheduler file, nor an address (that has a port: host:8786)"),
    ("{tmp}/a-folder", None, "a folder, not a scheduler file"),
    ("{tmp}/text.json", None, NOT_A_SCHEDULER_FILE),
    ("{tmp}/list.json", None, NOT_A_SCHEDULER_FILE),
    ("{tmp}/no-address.json", None, NOT_A_SCHEDULER_FILE),
    ("{tmp}/binary.json", None, NOT_A_SCHEDULER_FILE),
    ("{tmp}/empty.json", None, NOT_A_SCHEDULER_FILE),
    ("tcp://127.0.0.1", None, "not a scheduler's address (scheme://host:port, the port "
                              "1-65535)"),
    ("127.0.0.1:99999", None, "not a scheduler's address (scheme://host:port, the port "
                              "1-65535)"),
    ("tcp://:8786", None, "not a scheduler's address (scheme://host:port, the port 1-65535)"),
])
def test_a_value_that_names_no_scheduler_is_one_line_before_any_work(
        capsys, tmp_path, cases, value, shown, problem):
    _files(tmp_path)
    value = value.format(tmp=tmp_path)
    code, err = _predict(capsys, cases, value)
    assert code == 2
    assert _one_line(err) == f"terra predict: error: --scheduler {shown or value}: " \
                             f"{problem}{ALLOWED}"


def test_terra_reports_refuses_the_same_values_and_builds_nothing(capsys, tmp_path):
    _files(tmp_path)
    out = tmp_path / "reports"
    out.mkdir()
    (out / "index.html").write_bytes(b"an earlier build")
    for value in ("", f"{tmp_path}/missing.json", f"{tmp_path}/text.json"):
        code = main(["reports", "--scheduler", value, "-o", str(out), "--no-pdf"])
        line = _one_line(capsys.readouterr().err, "reports")
        assert code == 2 and line.endswith(ALLOWED), line
        assert sorted(p.name for p in out.iterdir()) == ["index.html"]
        assert (out / "index.html").read_bytes() == b"an earlier build"
    assert main(["reports", "--scheduler", "", "-o", str(tmp_path / "new"), "--no-pdf"]) == 2
    assert _one_line(capsys.readouterr().err, "reports").endswith(ALLOWED)
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("value", ["x", "0", "-1", "nan", "inf"])
def test_a_bad_timeout_setting_is_one_line_naming_it(capsys, monkeypatch, cases, value):
    monkeypatch.setenv(cluster.TIMEOUT_VARIABLE, value)
    code, err = _predict(capsys, cases, "local")
    assert code == 2
    assert err == (f"terra predict: error: TERRA_SCHEDULER_TIMEOUT = {value!r} is not "
                   "allowed; allowed: a number of seconds > 0 (default 30)\n")


def test_the_timeout_setting():
    with pytest.MonkeyPatch.context() as mp:
        mp.delenv(cluster.TIMEOUT_VARIABLE, raising=False)
        assert cluster.timeout() == cluster.CONNECT_TIMEOUT == 30
        mp.setenv(cluster.TIMEOUT_VARIABLE, " 2.5 ")
        assert cluster.timeout() == 2.5


# --- peers that are not a Dask scheduler, and schedulers without workers -------------


class _Quiet(http.server.BaseHTTPRequestHandler):
    def log_message(self, *args):
        pass


@contextlib.contextmanager
def http_server():
    """An HTTP server (a dashboard's port, say) on 127.0.0.1; its address."""
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), _Quiet)
    server.daemon_threads = True
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(10)


@contextlib.contextmanager
def tcp_server(hang_up):
    """A socket on 127.0.0.1 that accepts, then says nothing (or hangs up at once)."""
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen()
    listener.settimeout(0.1)
    stop, held = threading.Event(), []

    def serve():
        while not stop.is_set():
            try:
                conn, _ = listener.accept()
            except OSError:
                continue
            if hang_up:
                conn.close()
            else:
                held.append(conn)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{listener.getsockname()[1]}"
    finally:
        stop.set()
        thread.join(10)
        for conn in held:
            conn.close()
        listener.close()


SILENT = ("something accepted the connection but did not answer as a Dask scheduler "
          "within 1 s (the dashboard's port? a scheduler listens on 8786 by default)")


@pytest.mark.cluster
@pytest.mark.slow
def test_a_peer_that_does_not_speak_dask_is_refused_within_the_timeout(
        capsys, monkeypatch, tmp_path, cases):
    pytest.importorskip("distributed")
    monkeypatch.setenv(cluster.TIMEOUT_VARIABLE, "1")
    with http_server() as http, tcp_server(hang_up=False) as silent, \
            tcp_server(hang_up=True) as rude:
        sched = tmp_path / "sched.json"
        sched.write_text(json.dumps({"address": http}))
        for value, problem in ((http, SILENT), (silent, SILENT), (str(sched), SILENT),
                               (rude, "something accepted the connection and closed it "
                                      "without answering as a Dask scheduler")):
            code, err = _predict(capsys, cases, value)
            assert code == 2
            assert _one_line(err) == f"terra predict: error: --scheduler {value}: " \
                                     f"{problem}{ALLOWED}"
        out = tmp_path / "reports"
        code = main(["reports", "--scheduler", http, "-o", str(out), "--no-pdf"])
        line = _one_line(capsys.readouterr().err, "reports")
        assert code == 2 and line == f"terra reports: error: --scheduler {http}: " \
                                     f"{SILENT}{ALLOWED}"
        assert not list(out.iterdir())


@contextlib.contextmanager
def in_process_cluster(n_workers):
    """A scheduler (and *n_workers* worker threads) in this process, on 127.0.0.1."""
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=n_workers, processes=False, threads_per_worker=1,
                                  protocol="tcp", host="127.0.0.1",
                                  dashboard_address=None) as local:
        yield local


def _workers_leave_after_connecting(monkeypatch, local):
    """The cluster's workers all leave once the command has found them (its note)."""
    import distributed

    note = cluster.note

    def and_leave(text):
        note(text)
        with distributed.Client(local.scheduler_address, timeout=30) as c:
            c.retire_workers(close_workers=True)
            wait_until(lambda: not c.nthreads(), 30, "the workers to leave")

    monkeypatch.setattr(cluster, "note", and_leave)


@pytest.mark.cluster
@pytest.mark.slow
def test_a_scheduler_without_workers_is_one_line_in_bounded_time(capsys, monkeypatch, cases,
                                                                tmp_path):
    monkeypatch.setenv(cluster.TIMEOUT_VARIABLE, "1")
    with in_process_cluster(0) as local:
        address = local.scheduler_address
        code, err = _predict(capsys, cases, address)
        assert code == 2
        assert _one_line(err) == (f"terra predict: error: --scheduler {address}: the "
                                  "scheduler has no workers after 1 s; start some with "
                                  f"'dask worker {address}'")
        code = main(["reports", "--scheduler", address, "-o", str(tmp_path / "r"), "--no-pdf"])
        err = capsys.readouterr().err
        assert code == 2 and _one_line(err, "reports").endswith("no workers after 1 s; "
                                                                 "start some with 'dask "
                                                                 f"worker {address}'")
        assert not list((tmp_path / "r").iterdir())


@pytest.mark.cluster
@pytest.mark.slow
def test_predict_stops_when_every_worker_is_gone(capsys, monkeypatch, cases):
    monkeypatch.setenv(cluster.TIMEOUT_VARIABLE, "1")
    with in_process_cluster(1) as local:
        _workers_leave_after_connecting(monkeypatch, local)
        address = local.scheduler_address
        code, err = _predict(capsys, cases, address, "--partition-rows", "1")
    lines = err.splitlines()
    assert code == 2
    assert lines[0].startswith(f"terra: predicting on {address}: 1 worker, 1 thread")
    assert lines[1:] == [f"terra predict: error: --scheduler {address}: the cluster has had "
                         "no worker for 1 s while tasks were waiting; start workers with "
                         f"'dask worker {address}', or wait longer with "
                         "TERRA_SCHEDULER_TIMEOUT; nothing was written"]


@pytest.mark.cluster
@pytest.mark.slow
def test_reports_fail_one_line_each_and_keep_the_folder_when_every_worker_is_gone(
        capsys, monkeypatch, tmp_path):
    monkeypatch.setenv(cluster.TIMEOUT_VARIABLE, "1")
    rows = (ROOT / "examples" / "cases.csv").read_text().splitlines()[:3]  # 2 cases
    cases = tmp_path / "cases.csv"
    cases.write_text("\n".join(rows) + "\n")
    out = tmp_path / "reports"
    with in_process_cluster(1) as local:
        _workers_leave_after_connecting(monkeypatch, local)
        address = local.scheduler_address
        code = main(["reports", "--cases", str(cases), "--scheduler", address, "-o", str(out),
                     "--no-pdf"])
    err = capsys.readouterr().err
    reason = (f"on Dask: --scheduler {address}: the cluster has had no worker for 1 s while "
              f"tasks were waiting; start workers with 'dask worker {address}', or wait "
              "longer with TERRA_SCHEDULER_TIMEOUT")
    failed = [ln for ln in err.splitlines() if ln.startswith("failed: ")]
    assert code == 1 and len(failed) == 3, err
    assert all(ln.endswith(f": {reason}") for ln in failed), failed
    assert "Traceback" not in err
    import csv

    with open(out / "summary.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    assert [(r["status"], r["reason"]) for r in rows] == [("failed", reason)] * 3
    assert (out / "index.html").exists()
