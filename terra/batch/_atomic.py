r"""Atomic file writes: nothing half-written ever sits at a final path.

Every output is written to a temporary sibling (same directory, so ``os.replace`` is an
atomic rename on POSIX) and then renamed over the final name.

>>> import os, tempfile
>>> with tempfile.TemporaryDirectory() as tmp:
...     path = Path(tmp) / "summary.csv"
...     atomic_write(path, "key,title\n")
...     os.listdir(tmp), path.read_text()
(['summary.csv'], 'key,title\n')
"""

from __future__ import annotations

import os
import secrets
from pathlib import Path

TEMP_SUFFIX = ".tmp"


def temp_sibling(path: Path) -> Path:
    """Return a fresh hidden temporary path next to *path*: ``.<name>.<random>.tmp<suffix>``.

    The suffix is kept because some writers (papermill, openpyxl) check it.
    """
    return path.with_name(f".{path.name}.{secrets.token_hex(4)}{TEMP_SUFFIX}{path.suffix}")


def atomic_write(path: Path, data: bytes | str) -> None:
    """Write *data* to *path* atomically (temp sibling, fsync-free, then ``os.replace``)."""
    tmp = temp_sibling(path)
    try:
        if isinstance(data, str):
            tmp.write_text(data, encoding="utf-8")
        else:
            tmp.write_bytes(data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def remove_stale_temps(directory: Path) -> None:
    """Delete temporary files left in *directory* by a killed build."""
    for stale in directory.glob(f".*{TEMP_SUFFIX}*"):
        stale.unlink(missing_ok=True)
