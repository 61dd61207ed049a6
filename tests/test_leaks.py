"""The check that a test run leaves no process running (leaks.py), on a run of its own.

A small test session in a subprocess, with the check registered as this suite's conftest
does: a test that orphans a sleeping process fails the run, named, with the process
killed; with xdist (a worker reports to the controller) too. (That a run which stops its
processes passes, this suite shows by passing.)
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from support import process_alive, wait_until

TESTS = Path(__file__).resolve().parent

CONFTEST = f"""
import sys
sys.path.insert(0, {str(TESTS)!r})
import leaks

def pytest_configure(config):
    config.pluginmanager.register(leaks.LeakPlugin(config), "terra-leaked-processes")
"""

LEAKING = """
import subprocess, sys
from pathlib import Path

def test_orphans_a_sleeper():
    # the middle process starts the sleeper and exits: the sleeper is an orphan
    pid_file = Path({pid_file!r})
    subprocess.run([sys.executable, "-c", "import subprocess, sys; p = subprocess.Popen("
                    "[sys.executable, '-c', 'import time; time.sleep(120)']); "
                    f"open({{str(pid_file)!r}}, 'w').write(str(p.pid))"], check=True)

def test_clean():
    subprocess.run([sys.executable, "-c", "pass"], check=True)
"""


def _session(tmp_path, body, *args):
    folder = tmp_path / "session"
    folder.mkdir()
    (folder / "pytest.ini").write_text("[pytest]\n")
    (folder / "conftest.py").write_text(CONFTEST)
    (folder / "test_inner.py").write_text(body)
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           *args, str(folder)], cwd=folder,
                          capture_output=True, text=True, timeout=180,
                          env={**os.environ, "PYTHONPATH": str(TESTS.parent),
                               "TERRA_TESTS_LEAK_GRACE": "0.5"})


@pytest.mark.slow
@pytest.mark.parametrize("workers", ["0", "2"])
def test_a_process_left_running_fails_the_run_and_is_killed(tmp_path, workers):
    pid_file = tmp_path / "sleeper.pid"
    done = _session(tmp_path, LEAKING.format(pid_file=str(pid_file)), "-n", workers)
    assert done.returncode == 1, done.stdout + done.stderr
    assert "2 passed" in done.stdout
    pid = int(pid_file.read_text())
    lines = [ln for ln in done.stdout.splitlines() if f"pid {pid}:" in ln]
    assert len(lines) == 1 and "time.sleep(120)" in lines[0], done.stdout
    assert lines[0].endswith("(first seen after test_inner.py::test_orphans_a_sleeper)")
    assert ("[gw" in lines[0]) == (workers == "2")
    assert "processes left running (killed now)" in done.stdout
    wait_until(lambda: not process_alive(pid), 30, "the sleeper to be killed")
