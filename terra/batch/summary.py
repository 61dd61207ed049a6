"""Read report summaries back from executed notebooks; write summary.csv and .xlsx.

One row per job: the base columns, then every summary field any job reported:

>>> from terra.batch import JobResult
>>> header, rows = summary_rows([
...     JobResult("a", "Tire A", "soil 1", "built", summary={"pull_kN": 10.3}),
...     JobResult("b", "Tire B", "soil 1", "failed", "ValueError: bad load")])
>>> header
['key', 'title', 'subtitle', 'status', 'reason', 'pull_kN']
>>> rows[1]
['b', 'Tire B', 'soil 1', 'failed', 'ValueError: bad load', None]
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from ..table_files import write_table
from .notebook import SUMMARY_MIME

BASE_COLUMNS = ("key", "title", "subtitle", "status", "reason")


def read_summary(nb) -> dict:
    """Return the summary dict displayed in the executed notebook *nb*.

    Looks for ``SUMMARY_MIME`` display outputs (by convention in a cell tagged
    ``summary``); several are merged in cell order. Empty when there is none.
    """
    summary: dict = {}
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if isinstance(data.get(SUMMARY_MIME), dict):
                summary.update(data[SUMMARY_MIME])
    return summary


def summary_fields(results: Sequence) -> list[str]:
    """Union of the summary fields of *results*, in first-seen order."""
    fields: dict[str, None] = {}
    for r in results:
        fields.update(dict.fromkeys(r.summary))
    return [f for f in fields if f not in BASE_COLUMNS]


def summary_rows(results: Sequence) -> tuple[list[str], list[list]]:
    """Header and rows: one row per job, base columns then summary fields."""
    fields = summary_fields(results)
    header = [*BASE_COLUMNS, *fields]
    rows = [[r.key, r.title, r.subtitle, r.status, r.reason, *(r.summary.get(f) for f in fields)]
            for r in results]
    return header, rows


def write_summary_tables(results: Sequence, out_dir: Path) -> tuple[Path, Path]:
    """Write ``summary.csv`` and ``summary.xlsx`` in *out_dir* atomically; return the paths.

    Through terra's one table writer: a title or reason beginning with ``=`` is text in
    both files, never a formula.
    """
    import pandas as pd

    header, rows = summary_rows(results)
    frame = pd.DataFrame(rows, columns=header, dtype=object)
    paths = out_dir / "summary.csv", out_dir / "summary.xlsx"
    for path in paths:
        write_table(frame, path, sheet="summary", styled=True)
    return paths
