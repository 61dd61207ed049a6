#!/usr/bin/env bash
# Sets up everything terra needs on a fresh machine (Python 3.11 + pip; apt as root for
# the PDF and browser tools). Safe to run again: it only does what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

# Debian packages: Chromium prints the PDF reports (DejaVu is the reports' font);
# poppler's pdftotext lets the tests read them.
packages=(chromium fonts-dejavu-core poppler-utils)
missing=()
for pkg in "${packages[@]}"; do
  dpkg -s "$pkg" >/dev/null 2>&1 || missing+=("$pkg")
done
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -ne 0 ] && command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null && sudo="sudo -n"
  if command -v apt-get >/dev/null 2>&1 && { [ "$(id -u)" -eq 0 ] || [ -n "$sudo" ]; }; then
    echo "setup: installing Debian packages: ${missing[*]}" >&2
    $sudo apt-get -o DPkg::Lock::Timeout=600 update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get -o DPkg::Lock::Timeout=600 install -y -qq --no-install-recommends \
      "${missing[@]}" >/dev/null
  else
    echo "setup: cannot install Debian packages (not root, no sudo): ${missing[*]}" >&2
    echo "setup: HTML reports will still build; PDFs need: ${missing[*]}" >&2
  fi
fi

# The Python environment, rebuilt only when the pins change.
stamp=.venv/.terra-installed
want=$(cat environment.txt pyproject.toml | sha256sum | cut -d' ' -f1)
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ]; then
  echo "setup: installing Python packages from environment.txt" >&2
  .venv/bin/python -m pip install -q --disable-pip-version-check -r environment.txt
  .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation -e .
  echo "$want" > "$stamp"
fi

# terra's own bytecode, written once here: where PYTHONDONTWRITEBYTECODE is set, every
# process (each command, kernel and worker) would otherwise compile terra's modules anew
# (about a second each, measured). Up-to-date files are skipped; a stale one is ignored.
.venv/bin/python -m compileall -q -j 0 terra >/dev/null
