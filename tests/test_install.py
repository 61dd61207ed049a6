"""A regular (non-editable) install builds a design report from any folder.

Builds the wheel, checks it carries the notebooks, the nbconvert HTML template (with its
stylesheet), the data tables and every module, installs it into a fresh virtual
environment and runs the installed ``terra reports`` on a one-row cases file from an
unrelated folder. Nothing here can fall back on the checkout: the report kernel sees only
the new venv.

The new venv gets its dependencies as hard links to the test venv's (built by pip from the
pinned ``environment.txt``), without terra's editable install: pip, with no index, must
then find every requirement of ``terra[reports]`` already satisfied, pinned versions
included, before it installs the wheel. Installing the same ~900 MB again from pip's cache
took about a minute of the suite's five; what it checked beyond this (that pip's index
serves the pins) is what ``scripts/setup.sh`` does on every fresh machine.

The wheel is built from a copy of the repository in ``tmp_path``, not in place: an
in-tree build writes ``build/`` and ``terra.egg-info/`` into the checkout, and a stale
``build/lib`` from an earlier build puts modules deleted since into the wheel.

Takes about 20 s, most of it the report's first run (numba compiling into the new venv).
"""

import csv
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# Top-level entries of the checkout that are not sources (see .gitignore) ...
_NOT_SOURCES_AT_ROOT = {".git", ".venv", "build", "dist", "reports"}
# ... and names skipped at any depth.
_NOT_SOURCES = ("__pycache__", "*.egg-info", ".ipynb_checkpoints", ".pytest_cache",
                ".hypothesis", "*.pyc")

# The files a report cannot be built without (also checked against the source tree).
REQUIRED = [
    "terra/notebooks/design_report.ipynb",
    "terra/notebooks/validation.ipynb",
    "terra/notebooks/selection_report.ipynb",
    "terra/templates/terra_html/conf.json",
    "terra/templates/terra_html/index.html.j2",
    "terra/templates/terra_html/static/report.css",
    "terra/data/fujimoto1977_table1_tires.csv",
    "terra/data/fujimoto1977_table2_soils.csv",
]


def _run(cmd, timeout, **kw):
    """Run *cmd*; on failure show its output (the assertion message is all CI keeps)."""
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                          timeout=timeout, **kw)
    assert proc.returncode == 0, (f"{' '.join(map(str, cmd))} exited {proc.returncode}\n"
                                  f"--- stdout\n{proc.stdout[-4000:]}\n"
                                  f"--- stderr\n{proc.stderr[-4000:]}")
    return proc


def _copy_sources(dest):
    plain = shutil.ignore_patterns(*_NOT_SOURCES)

    def ignore(folder, names):
        skipped = set(plain(folder, names))
        if Path(folder) == ROOT:
            skipped |= {n for n in names if n in _NOT_SOURCES_AT_ROOT or n.startswith(".")}
        return skipped

    shutil.copytree(ROOT, dest, ignore=ignore)


# Where each wheel folder comes from in the source tree (pyproject.toml's package-dir).
_SOURCE_OF = {"terra/notebooks/": "notebooks/", "terra/templates/": "templates/"}
_NOT_SHIPPED = (".pyc", ".pyo", "~", ".swp", ".bak", ".orig", ".rej")  # exclude-package-data


def _source(src, name):
    for prefix, folder in _SOURCE_OF.items():
        if name.startswith(prefix):
            return src / (folder + name[len(prefix):])
    return src / name


def _expected_files(src):
    """Wheel paths of everything the source tree ships (as pyproject.toml maps it)."""
    files = {p.relative_to(src).as_posix() for p in (src / "terra").rglob("*.py")}
    files |= {f"terra/data/{p.name}" for p in (src / "terra" / "data").glob("*.csv")}
    files |= {f"terra/notebooks/{p.name}" for p in (src / "notebooks").glob("*.ipynb")}
    files.add("terra/notebooks/__init__.py")
    files |= {f"terra/{p.relative_to(src).as_posix()}" for p in (src / "templates").rglob("*")
              if p.is_file() and not p.name.endswith(_NOT_SHIPPED)}
    return files


def _first_row(path):
    with open(path, newline="", encoding="utf-8") as fh:
        return next(csv.DictReader(fh))


# What the test venv holds of terra itself: its editable install.
_TERRA_ITSELF = ("__editable__", "__editable___terra", "terra-", "terra.")


def _link_or_copy(src, dst):
    try:
        os.link(src, dst)
    except OSError:           # another file system: copy
        shutil.copy2(src, dst)


@pytest.fixture
def venv(tmp_path):
    """A fresh virtual environment holding the test venv's packages but not terra, removed
    afterwards (pytest keeps the rest of ``tmp_path``, the wheel and the reports)."""
    path = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", path], timeout=180)
    site = Path(sysconfig.get_paths()["purelib"])
    (target,) = (path / "lib").glob("python*/site-packages")
    for entry in site.iterdir():
        if entry.name.startswith(_TERRA_ITSELF):
            continue
        if entry.is_dir():
            shutil.copytree(entry, target / entry.name, copy_function=_link_or_copy)
        else:
            _link_or_copy(entry, target / entry.name)
    for data in ("share", "etc"):     # the packages' data files: nbconvert's templates, ...
        if (Path(sys.prefix) / data).is_dir():
            shutil.copytree(Path(sys.prefix) / data, path / data, copy_function=_link_or_copy)
    yield path
    shutil.rmtree(path, ignore_errors=True)


@pytest.mark.install
@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("setuptools") is None,
                    reason="building with --no-build-isolation needs setuptools "
                           "(pinned in environment.txt)")
def test_installed_wheel_builds_a_report_from_another_folder(tmp_path, venv):
    src = tmp_path / "src"
    _copy_sources(src)
    # What a checkout accumulates next to the templates; none of it may be shipped.
    (src / "templates" / "__pycache__").mkdir()
    (src / "templates" / "__pycache__" / "__init__.cpython-311.pyc").write_bytes(b"")
    (src / "templates" / "terra_html" / "index.html.j2~").write_text("backup")

    # 1. The wheel, and what is in it.
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
          "--disable-pip-version-check", "-q", "-w", wheels, src], timeout=300)
    (wheel,) = wheels.glob("terra-*.whl")
    with zipfile.ZipFile(wheel) as zf:
        names = set(zf.namelist())
    for name in REQUIRED:
        assert _source(src, name).is_file(), f"{name}: {_source(src, name)} not in the sources"
    missing = sorted((set(REQUIRED) | _expected_files(src)) - names)
    assert not missing, f"missing from {wheel.name}: {missing}"
    assert not [n for n in names if n.endswith(_NOT_SHIPPED)], "bytecode or backups shipped"

    # 2. The fresh venv: every requirement of the wheel and its report extras already there
    #    at its pinned version (pip may not fetch anything), then the wheel itself.
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / "python"
    pip = [python, "-m", "pip", "--disable-pip-version-check", "install", "--no-index"]
    report = _run(pip + ["--dry-run", "-c", src / "environment.txt", f"{wheel}[reports]"],
                  timeout=300).stdout
    assert re.search(r"Would install terra-[\w.]+\s*$", report), report
    _run(pip + ["-q", "--no-deps", wheel], timeout=300)

    # 3. From an unrelated folder, with nothing pointing back at the checkout.
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = os.pathsep.join([str(bindir), env.get("PATH", "")])
    where = _run([python, "-c", "import terra, terra.resources as r; "
                  "print(terra.__file__); print(r.templates_dir())"],
                 timeout=60, cwd=elsewhere, env=env).stdout.splitlines()
    for path in where:
        assert Path(path).resolve().is_relative_to(venv.resolve()), where

    tire = _first_row(src / "terra" / "data" / "fujimoto1977_table1_tires.csv")
    soil = _first_row(src / "terra" / "data" / "fujimoto1977_table2_soils.csv")
    (elsewhere / "cases.csv").write_text(f"tire [-],soil [-]\n{tire['id']},{soil['id']}\n",
                                         encoding="utf-8")
    _run([bindir / "terra", "reports", "--cases", "cases.csv", "-o", "out", "--no-pdf",
          "--jobs", "1"], timeout=600, cwd=elsewhere, env=env)

    out = elsewhere / "out"
    reports = [p for p in out.glob("*/*.html") if p.parent.name != "validation"]
    assert len(reports) == 1, sorted(map(str, out.rglob("*")))
    html = reports[0].read_text(encoding="utf-8")
    assert tire["designation"] in html
    assert (out / "index.html").is_file()
    with open(out / "summary.csv", newline="", encoding="utf-8") as fh:
        rows = {row["key"]: row for row in csv.DictReader(fh)}
    assert rows[reports[0].parent.name]["status"] == "built"
