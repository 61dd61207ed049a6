"""The progress bar of a build on stderr, for local and Dask builds alike."""

from __future__ import annotations

import contextlib
import sys

from .worker import Outcome


@contextlib.contextmanager
def progress_bar(total: int, done: int, progress: bool):
    """A report progress bar on stderr for the block; yields ``advance(outcome)``."""
    from tqdm import tqdm  # tqdm only when reports are made (not for a fully cached build)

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
