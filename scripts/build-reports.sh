#!/usr/bin/env bash
# The main job: set up, then build every design report and the validation report.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/terra reports "$@"
