r"""The one writer of the tables terra writes (CSV and XLSX): atomic and formula-safe.

``terra predict``'s results and the reports' ``summary.csv`` and ``summary.xlsx`` are
written here. A spreadsheet program runs a cell that begins with ``=``, ``+``, ``-`` or
``@`` (and, from CSV, a tab or a carriage return) as a formula, so a case label such as
``=HYPERLINK(...)`` would become a live formula in the file a user opens:

* XLSX: every text cell is written as text (type ``s``), never as a formula;
* CSV has no cell types: a text cell beginning with one of those characters that is not
  a number is written with a leading apostrophe (as OWASP recommends), which spreadsheet
  programs show as text. Numbers, and text such as ``-5`` or ``+1.5``, are written as
  they are; so is every ordinary label.

CSV is written by Arrow (``pyarrow.csv``; on ``terra predict``'s output about nine times
as fast as pandas' ``to_csv``, ``benchmarks/bench_predict.py``): floats in their shortest
form that reads back exactly, empty cells for NaN and None, every text cell in quotes.

Reading a terra output back as a cases file removes that apostrophe (:func:`unguard`,
called by the input layer for its text columns).

>>> formula_safe("=1+1"), formula_safe("-5"), formula_safe("-x"), formula_safe("good")
("'=1+1", '-5', "'-x", 'good')
>>> unguard("'=1+1"), unguard("'-5"), unguard("'good")
('=1+1', "'-5", "'good")
"""

from __future__ import annotations

import contextlib
import csv
import datetime
import io
import numbers
import os
from collections import deque
from pathlib import Path

import numpy as np

from .files import atomic_file

#: What a spreadsheet program reads as the start of a formula (OWASP's list).
FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
SUFFIXES = (".csv", ".xlsx")
_WIDTH_LIMIT = 60           # characters: the widest column of a styled sheet
_BLOCK_ROWS = 8192          # rows formatted at a time: larger blocks were slower (measured)
_THREADS = 4                # at most, formatting blocks: up to 1.6 times as fast on 2
#                             idle cores (measured); the bytes do not depend on it


def formula_safe(text: str) -> str:
    """*text* as a CSV cell: with a leading apostrophe where a spreadsheet would run it."""
    if text[:1] in FORMULA_START and not _is_number(text):
        return "'" + text
    return text


def unguard(text: str) -> str:
    """The text :func:`formula_safe` was given, for a cell it wrote; other text as is."""
    if text[:1] == "'" and formula_safe(text[1:]) == text:
        return text[1:]
    return text


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def columns_of(frame):
    """``(names, column by name, rows)`` of a DataFrame or a mapping of equal-length
    arrays (``terra predict``'s columns before any frame is built: a million-row frame
    costs a copy of every number)."""
    if hasattr(frame, "columns"):
        return list(frame.columns), frame.__getitem__, len(frame)
    names = list(frame)
    return names, frame.__getitem__, len(frame[names[0]]) if names else 0


def csv_bytes(frame) -> bytes:
    """The CSV of *frame* as :func:`write_table` writes it (UTF-8; no index, text guarded).

    Each cell's bytes depend on that cell and its column's type only, so that the rows of
    a file written in parts (:mod:`terra.partitioned`) are those of one pass.
    """
    sink = io.BytesIO()
    _write_csv(frame, sink)
    return sink.getvalue()


def csv_text(frame) -> str:
    """:func:`csv_bytes` as text."""
    return csv_bytes(frame).decode("utf-8")


def _write_csv(frame, handle):
    """Write *frame* as CSV to the binary *handle*: its header, then Arrow's rows.

    Arrow writes floats in their shortest form that reads back exactly (``0`` for 0.0,
    ``1e-7``), NaN and None as empty cells, and quotes every text cell. The header is
    written as pandas wrote it (quoted only where a name needs it).
    """
    names, _, rows = columns_of(frame)
    text = io.StringIO()
    csv.writer(text, lineterminator="\n").writerow([str(c) for c in names])
    handle.write(text.getvalue().encode("utf-8"))
    if rows and names:
        _write_rows(csv_table(frame), handle)


def _write_rows(table, handle):
    """The rows of the Arrow *table* as CSV, formatted a block at a time on a few threads
    (Arrow formats without the GIL) and written in order: a few blocks held, not the file."""
    from concurrent.futures import ThreadPoolExecutor

    blocks = (table.slice(start, _BLOCK_ROWS) for start in range(0, table.num_rows,
                                                                 _BLOCK_ROWS))
    threads = min(_THREADS, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                  else os.cpu_count() or 1)
    if threads < 2 or table.num_rows <= _BLOCK_ROWS:
        for block in blocks:
            handle.write(_csv_rows(block))
        return
    with ThreadPoolExecutor(threads) as pool:
        pending = deque()
        for block in blocks:
            pending.append(pool.submit(_csv_rows, block))
            if len(pending) > 2 * threads:
                handle.write(pending.popleft().result())
        while pending:
            handle.write(pending.popleft().result())


def _csv_rows(block):
    import pyarrow as pa
    from pyarrow import csv as arrow_csv

    sink = pa.BufferOutputStream()
    arrow_csv.write_csv(block, sink, arrow_csv.WriteOptions(include_header=False))
    return sink.getvalue()


def csv_table(frame):
    """*frame* (a DataFrame or a mapping of arrays) as the Arrow table its CSV is written
    from: numbers and truth values as they are (NaN as null), every other cell as
    formula-safe text, empty text as null. (Parquet's table,
    :func:`terra.parquet_files.arrow_table`, keeps text unguarded.)"""
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc

    if hasattr(frame, "columns"):
        arrays = [_arrow_column(frame.iloc[:, i]) for i in range(frame.shape[1])]
    else:           # a mapping of arrays: each seen as a Series without a copy
        arrays = [_arrow_column(pd.Series(v, copy=False)) for v in frame.values()]
    if len(arrays) == 1 and arrays[0].null_count:   # an empty cell alone: a blank line
        arrays = [pc.fill_null(pc.cast(arrays[0], pa.large_string()), "")]   # is written ""
    return pa.Table.from_arrays(arrays, names=[str(i) for i in range(len(arrays))])


def _arrow_column(column):
    import pandas as pd
    import pyarrow as pa
    import pyarrow.compute as pc

    dtype = column.dtype
    if pd.api.types.is_bool_dtype(dtype) or pd.api.types.is_integer_dtype(dtype) or (
            pd.api.types.is_float_dtype(dtype) and dtype.itemsize >= 4):
        values = pa.array(column, from_pandas=True)       # numpy's NaN: null here
        if isinstance(dtype, pd.api.extensions.ExtensionDtype) and pa.types.is_floating(
                values.type) and values.null_count < len(values):   # Float64 keeps NaN apart
            values = pc.if_else(pc.is_nan(values), pa.scalar(None, values.type), values)
        return values
    if isinstance(dtype, pd.StringDtype):
        values = pa.array(column, type=pa.large_string(), from_pandas=True)
    else:
        cells = column.to_numpy(dtype=object)
        if pd.api.types.infer_dtype(cells, skipna=True) not in ("string", "empty"):
            # numbers among text, truth values, dates...: each cell as pandas wrote it
            cells = [None if _blank(v) else str(v) for v in cells]
        values = pa.array(cells, type=pa.large_string(), from_pandas=True)
    if isinstance(values, pa.ChunkedArray):       # a column of joined frames
        values = values.combine_chunks()
    values = pc.if_else(pc.equal(values, ""), pa.scalar(None, values.type), values)
    return _guarded(values)


def _blank(value):
    import pandas as pd

    return value is None or (pd.api.types.is_scalar(value) and bool(pd.isna(value)))


def _guarded(values):
    """The Arrow text array *values* with :func:`formula_safe` applied to each cell that
    begins as a formula does (only those cells are looked at one by one)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    risky = pc.fill_null(pc.is_in(pc.utf8_slice_codeunits(values, 0, 1),
                                  value_set=pa.array(FORMULA_START)), False)
    if not pc.any(risky).as_py():
        return values
    cells = values.filter(risky).to_pylist()
    return pc.replace_with_mask(values, risky,
                                pa.array([formula_safe(v) for v in cells], values.type))


def write_table(frame, path, *, sheet: str = "results", styled: bool = False) -> Path:
    """Write *frame* as CSV or XLSX by the suffix of *path*, atomically; return the path.

    XLSX: one sheet named *sheet*; cells by their Python type (text as text, numbers as
    numbers, NaN and None blank). *styled*: a bold, frozen header with a filter and
    columns as wide as their text (up to 60 characters), for tables a person reads.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise ValueError(f"{path}: a table is written as {' or '.join(SUFFIXES)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(path) as tmp:
        if suffix == ".csv":
            with open(tmp, "wb") as handle:
                _write_csv(frame, handle)
        else:
            write_xlsx(frame, tmp, sheet=sheet, styled=styled)
    return path


def write_xlsx(frame, path, *, sheet: str = "results", styled: bool = False) -> None:
    """Write *frame* to the XLSX file *path* (not atomically: see :func:`write_table`)."""
    from openpyxl import Workbook
    from openpyxl.cell import WriteOnlyCell
    from openpyxl.styles import Font
    from openpyxl.utils import get_column_letter

    book = Workbook(write_only=True)
    ws = book.create_sheet(sheet)
    header = [str(c) for c in frame.columns]
    bold = Font(bold=True) if styled else None
    if styled:
        for i, name in enumerate(header, start=1):
            cells = [_shown(v) for v in frame.iloc[:, i - 1]]
            width = max([len(name)] + [len(c) for c in cells if c is not None])
            ws.column_dimensions[get_column_letter(i)].width = min(_WIDTH_LIMIT, width + 2)
        ws.freeze_panes = "A2"
        if header:
            ws.auto_filter.ref = f"A1:{get_column_letter(len(header))}{len(frame) + 1}"

    def text_cell(value):
        cell = WriteOnlyCell(ws, value=value)
        cell.data_type = "s"          # never a formula, whatever the text begins with
        if bold is not None:
            cell.font = bold
        return cell

    ws.append([text_cell(name) for name in header])
    for values in frame.itertuples(index=False, name=None):
        ws.append([_cell(value, text_cell) for value in values])
    _save(book, path)


def _cell(value, text_cell):
    """What one cell holds: text as a text cell, a finite number, a truth value, or None."""
    if value is None:
        return None
    if isinstance(value, str):
        return text_cell(value) if value.strip() else None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, numbers.Real):
        value = float(value)
        return value if value == value and abs(value) != float("inf") else None
    if isinstance(value, (datetime.date, datetime.time)):
        return value
    return text_cell(str(value))


def _shown(value):
    """The text of a cell as :func:`_cell` writes it, for a column's width; None if blank."""
    if value is None or (isinstance(value, float) and value != value):
        return None
    return str(value)


def _save(book, path):
    """``book.save(path)`` with the archive closed when a write fails (a full disk).

    openpyxl leaves its zip archive open when writing fails; the archive's finaliser
    then fails again and prints "Exception ignored in: ZipFile.__del__". Here the
    archive is closed in the ``with``, and the error is raised once.
    """
    from zipfile import ZIP_DEFLATED, ZipFile

    from openpyxl.writer.excel import ExcelWriter

    book.properties.modified = datetime.datetime.now(tz=datetime.timezone.utc).replace(
        tzinfo=None)
    try:
        with open(path, "wb") as handle, ZipFile(handle, "w", ZIP_DEFLATED,
                                                 allowZip64=True) as archive:
            ExcelWriter(book, archive).save()
    except BaseException:
        _discard(book)
        raise


def _discard(book):
    """Close the sheets of a write-only *book* whose save failed, and remove their
    temporary files: a sheet left open fails again when collected, and prints so."""
    for ws in book.worksheets:
        writer = getattr(ws, "_writer", None)
        with contextlib.suppress(Exception):
            if not ws.closed:
                ws.close()
        with contextlib.suppress(Exception):
            if writer is not None and os.path.exists(writer.out):
                writer.cleanup()
