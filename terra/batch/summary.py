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

import csv
import io
from collections.abc import Sequence
from pathlib import Path

from ..files import atomic_write, temp_sibling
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
    """Write ``summary.csv`` and ``summary.xlsx`` in *out_dir* atomically; return the paths."""
    from openpyxl import Workbook
    from openpyxl.styles import Font

    header, rows = summary_rows(results)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([["" if v is None else v for v in row] for row in rows])
    csv_path = out_dir / "summary.csv"
    atomic_write(csv_path, buf.getvalue())

    wb = Workbook()
    ws = wb.active
    ws.title = "summary"
    ws.append(header)
    for row in rows:
        ws.append(row)
    for cell in ws[1]:
        cell.font = Font(bold=True)
    ws.freeze_panes = "A2"
    ws.auto_filter.ref = ws.dimensions
    for col, name in zip(ws.columns, header):
        width = max([len(str(name))] + [len(str(c.value)) for c in col if c.value is not None])
        ws.column_dimensions[col[0].column_letter].width = min(60, width + 2)
    xlsx_path = out_dir / "summary.xlsx"
    tmp = temp_sibling(xlsx_path)
    try:
        wb.save(tmp)
        tmp.replace(xlsx_path)
    finally:
        tmp.unlink(missing_ok=True)
    return csv_path, xlsx_path
