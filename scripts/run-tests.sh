#!/usr/bin/env bash
# Set up, then run the whole test suite: every test, on two xdist workers, each test
# bounded by pytest-timeout (pyproject.toml's [tool.pytest.ini_options]).
# Arguments go to pytest: -m "not slow" for the quick part (under a minute), -m "not
# browser", -m "not cluster", -m "not install" to leave out what needs Chromium, Dask's
# processes or the package index; -n 0 to run in one process.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/python -m pytest "$@"
