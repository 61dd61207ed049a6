"""Reading and writing tables: CSV, XLSX and YAML in, CSV and XLSX out.

:func:`read_table` gives a :class:`RawTable`: the cells as written (strings, or numbers
where the file holds numbers), one parsed header per column, and each row's number as a
spreadsheet user counts it (data rows from 1, below the header). It refuses a file it
cannot read with one :class:`~terra.io.errors.TableError` naming what to change. A row
with more values than columns is refused on its own (``RawTable.errors``); the others
are read.

>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> _ = (folder / "cases.csv").write_text("tire;load [kgf]\\n10.00-20-10PR-FG;2600\\n")
>>> raw = read_table(folder / "cases.csv")
>>> [(c.name, c.unit) for c in raw.columns], raw.delimiter, raw.rows.tolist()
([('tire', ''), ('load', 'kgf')], ';', [1])
"""

import csv
import difflib
import os
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from ..files import atomic_file
from .errors import InputError, TableError, echo
from .schema import FIELDS, TABLES
from .values import blank, same_dimension
from .yamlfile import load_yaml

READ_SUFFIXES = (".csv", ".xlsx", ".yaml", ".yml")
WRITE_SUFFIXES = (".csv", ".xlsx")
DELIMITERS = (",", ";", "\t")
XLSX_MAX_ROWS = 1_048_575          # Excel's sheet limit, less the header row
_ZIP_MAGIC = b"PK\x03\x04"


@dataclass(frozen=True)
class Column:
    """One column: its header as written, the field it gives, and its unit."""

    header: str
    name: str
    unit: str          #: as written in brackets; "" for none or "[-]"


@dataclass
class RawTable:
    """A table as written: cells, parsed headers, row numbers, and rows already refused."""

    frame: pd.DataFrame            #: one column per header, cells as read
    columns: list                  #: [Column], in file order, same order as frame
    rows: np.ndarray               #: row number of each frame row (1 = first data row)
    path: str = ""
    kind: str = "cases"
    delimiter: str = ""
    errors: dict = field(default_factory=dict)   #: row number → InputError (unreadable)

    def column(self, name):
        """The Column giving ``name``, or None."""
        return next((c for c in self.columns if c.name == name), None)


# --------------------------------------------------------------------------- headers

def split_header(header):
    """``"diameter [mm]"`` → ``("diameter", "mm")``; ``[-]`` or no brackets → ``""``.

    >>> split_header("load [kgf]"), split_header("slip [-]"), split_header("case")
    (('load', 'kgf'), ('slip', ''), ('case', ''))
    """
    text = str(header).strip()
    name, bracket, rest = text.partition("[")
    if not bracket:
        if "]" in text:
            raise ValueError("a ']' without '['")
        return name.strip(), ""
    if not rest.rstrip().endswith("]") or "[" in rest:
        raise ValueError("the unit must be in one pair of brackets at the end, e.g. 'load [kgf]'")
    unit = rest.rstrip()[:-1].strip()
    return name.strip(), "" if unit in ("-", "") else unit


def check_unit(unit, si, column):
    """Raise a TableError unless ``unit`` is understood and has the dimension of ``si``."""
    try:
        dimension_ok = same_dimension(unit.replace("alpha", "1"), si.replace("alpha", "1"))
    except ValueError:
        raise TableError("write the unit as pint does, e.g. kgf/cm**2, kN*m, deg",
                         column=column, problem=f"unit {echo(unit)!r} is not understood") from None
    if not dimension_ok:
        want = f"a unit of {si}" if si else "no unit ([-]) or a dimensionless one (%)"
        raise TableError(want, column=column,
                         problem=f"unit {echo(unit)!r} is not a unit of this quantity")


def parse_headers(headers, kind="cases"):
    """[Column] for the headers of a ``kind`` of table (see terra.io.schema.TABLES).

    Raises TableError naming the first column that is unknown, duplicated, or has a unit
    that is not understood or of the wrong dimension, and any required column missing.
    """
    spec = TABLES[kind]
    out, seen = [], {}
    for position, header in enumerate(headers, start=1):
        text = "" if blank(header) else str(header).strip()
        if not text:
            raise TableError("a header such as 'load [kgf]' over every column",
                             column=f"column {position}", problem="no header")
        try:
            name, unit = split_header(text)
        except ValueError as err:
            raise TableError(str(err), column=text,
                             problem="header not of the form 'name [unit]'") from None
        if name not in spec.allowed:
            hint = (spec.hint or {}).get(name)
            close = difflib.get_close_matches(name, spec.allowed, n=1)
            allowed = (f"{hint}" if hint else
                       (f"did you mean {close[0]!r}? " if close else "")
                       + "known columns: " + ", ".join(spec.allowed))
            raise TableError(allowed, column=text, problem=f"unknown column {echo(name)!r}")
        if name in seen:
            raise TableError("each input in one column only", column=text,
                             problem=f"{name!r} appears twice (also as {seen[name]!r})")
        seen[name] = text
        f = FIELDS[name]
        if unit and f.kind != "quantity":
            raise TableError(f"'{name}' without a unit", column=text,
                             problem=f"{name} is text and takes no unit")
        if unit:
            check_unit(unit, f.si, text)
        out.append(Column(text, name, unit))
    missing = [n for n in spec.required if n not in seen]
    if missing:
        raise TableError(f"columns {', '.join(spec.required)}",
                         problem=f"no {missing[0]!r} column")
    return out


# --------------------------------------------------------------------------- reading

def read_table(path, kind="cases", part=None):
    """Read a CSV, XLSX or YAML table of ``kind`` (cases, measured or deflection).

    CSV: the delimiter (``,``, ``;`` or tab) is taken from the header line. XLSX: the
    sheet named for the kind (``cases``, ``measured``, ``deflection``), else the only
    sheet. YAML: a list of mappings, or a mapping with the kind's key holding one.
    Blank rows and blank unnamed columns (trailing delimiters) are left out.

    ``part`` (a :class:`CsvPart` of the CSV file *path*, from :func:`csv_partitions`)
    reads those records only, numbered as in the whole file; a part may hold no data.
    """
    path = Path(path)
    where = str(path)
    suffix = path.suffix.lower()
    if part is None:
        _check_file(path, suffix)
    try:
        if suffix == ".csv":
            frame, headers, rows, errors, delimiter = _read_csv(path, kind, part)
        elif suffix == ".xlsx":
            frame, headers, rows, errors, delimiter = (*_read_xlsx(path, kind),
                                                       {}, "")
        else:
            frame, headers, rows, errors, delimiter = (*_read_yaml(path, kind), "")
    except InputError as err:
        raise err.at(path=where) if not err.path else err
    frame, headers = _drop_blank_columns(frame, headers)
    try:
        columns = parse_headers(headers, kind)
    except InputError as err:
        raise err.at(path=where) from None
    frame.columns = range(len(columns))
    keep = ~_blank_rows(frame) | np.isin(np.asarray(rows), list(errors))
    frame, rows = frame[keep], np.asarray(rows, dtype=np.int64)[keep]
    if not len(frame) and not errors and part is None:
        raise no_data(where)
    return RawTable(frame.reset_index(drop=True), columns, rows, where, kind, delimiter,
                    {r: e.at(path=where) for r, e in errors.items()})


def no_data(where):
    return TableError("at least one row of data below the header", path=where,
                      problem="no data rows")


def _check_file(path, suffix):
    """Refuse a path that is not a readable table of a known type, before reading it."""
    where = str(path)
    if suffix not in READ_SUFFIXES:
        raise TableError(", ".join(READ_SUFFIXES), path=where,
                         problem=f"unknown file type {suffix or '(none)'!r}")
    if not path.is_file():
        raise TableError("an existing file", path=where,
                         problem="no such file" if not path.exists() else "not a file")
    with path.open("rb") as f:
        head = f.read(4)
    if suffix == ".csv" and head == _ZIP_MAGIC:
        raise TableError("rename it to .xlsx, or save it from the spreadsheet as CSV",
                         path=where, problem="this is an XLSX (Excel) file, not CSV")
    if suffix == ".xlsx" and head != _ZIP_MAGIC:
        raise TableError("rename it to .csv if it is text, or save it as XLSX", path=where,
                         problem="this is not an XLSX file (XLSX files are zip archives)")


@dataclass(frozen=True)
class CsvPart:
    """Whole records of a CSV file, with its header line: what one partition reads."""

    header: bytes      #: the header line as in the file
    data: bytes        #: the records, each ending in a line break (the last may not)
    first_row: int     #: row number of the first record
    records: int       #: records in ``data``, blank lines included

    def text(self):
        """A text stream of header and records, decoded as the whole file is."""
        import io

        return io.TextIOWrapper(io.BytesIO(self.header + self.data), encoding="utf-8-sig",
                                newline="")


#: Bytes read at a time by :func:`csv_partitions`.
PARTITION_BLOCK = 1 << 20


def csv_partitions(path, rows):
    """Cut a CSV file into :class:`CsvPart` of *rows* records each, reading it once.

    Memory is bounded by one part: a record ends at a line break outside quotes (a
    quoted field may hold line breaks), so a part is whole records, numbered as
    :func:`read_table` numbers them. The file is checked as :func:`read_table` checks it.
    """
    path = Path(path)
    _check_file(path, path.suffix.lower())
    rows = max(1, int(rows))
    with path.open("rb") as f:
        header = f.readline()
        pieces, count, first, inside = [], 0, 1, 0
        while block := f.read(PARTITION_BLOCK):
            ends, inside = _record_ends(block, inside)
            start = taken = 0
            while len(ends) - taken >= rows - count:
                taken += rows - count
                cut = int(ends[taken - 1]) + 1
                pieces.append(block[start:cut])
                yield CsvPart(header, b"".join(pieces), first, rows)
                first, count, pieces, start = first + rows, 0, [], cut
            pieces.append(block[start:])
            count += len(ends) - taken
        tail = b"".join(pieces)
        if tail:
            yield CsvPart(header, tail, first, count + (not tail.endswith(b"\n")))


def _record_ends(block, inside):
    """Offsets of the line breaks that end a record in *block*, and the quote state after.

    *inside* is 1 when the block starts inside a quoted field. In CSV a quote inside a
    quoted field is doubled, so a line break is outside quotes when the quotes before it
    are even in number.
    """
    b = np.frombuffer(block, dtype=np.uint8)
    if not inside and block.find(b'"') < 0:
        return np.flatnonzero(b == 10), 0          # ord('\n'); no quotes: every line break
    # parity of the quotes so far; uint8 wraps at 256, which keeps the parity
    odd = np.cumsum(b == 34, dtype=np.uint8)       # ord('"')
    odd += inside
    odd &= 1
    ends = np.flatnonzero((b == 10) & (odd == 0))
    return ends, int(odd[-1])


def _read_csv(path, kind, part=None):
    try:
        if part is None:
            with path.open(encoding="utf-8-sig", newline="") as f:
                text_head = f.readline()
        else:
            text_head = part.header.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise TableError("a text file in UTF-8 (in Excel: Save As, CSV UTF-8)",
                         problem="not UTF-8 text") from None
    if not text_head.strip():
        raise TableError("a header line naming the columns", problem="the file is empty")
    delimiter = max(DELIMITERS, key=lambda d: (text_head.count(d), d == ","))
    header = [h.strip() for h in next(csv.reader([text_head], delimiter=delimiter))]
    named = [split_header_safe(h) for h in header if h]
    if len(set(named)) < len(named):      # pandas would rename duplicates ("x.1"): refuse
        parse_headers(header, kind)
    options = dict(sep=delimiter, header=0, dtype=str, keep_default_na=False,
                   na_values=[""], skipinitialspace=True, index_col=False,
                   skip_blank_lines=False, encoding="utf-8-sig")

    def text():
        return path.open(encoding="utf-8-sig", newline="") if part is None else part.text()

    first = 1 if part is None else part.first_row
    try:
        with warnings.catch_warnings(record=True) as said:
            # an extra value in the first row only warns, and pandas drops it: refuse it
            warnings.simplefilter("always", pd.errors.ParserWarning)
            frame = pd.read_csv(path if part is None else part.text(), **options)
    except pd.errors.ParserError:         # rows of the wrong width: read line by line
        frame, errors = _read_csv_by_line(text, delimiter, header, first)
    except UnicodeDecodeError:
        raise TableError("a text file in UTF-8 (in Excel: Save As, CSV UTF-8)",
                         problem="not UTF-8 text") from None
    else:
        errors = {}
        if frame.shape[1] != len(header) or any(
                issubclass(w.category, pd.errors.ParserWarning) for w in said) or \
                _short_record(path.read_bytes().partition(b"\n")[2] if part is None
                              else part.data, delimiter, _named_width(header)):
            frame, errors = _read_csv_by_line(text, delimiter, header, first)
    return frame, header, list(range(first, first + len(frame))), errors, delimiter


def split_header_safe(header):
    try:
        return split_header(header)[0]
    except ValueError:
        return header


def _named_width(header):
    """Columns up to the last one with a header: a row must reach that far."""
    return max((i + 1 for i, h in enumerate(header) if h), default=0)


def _short_record(data, delimiter, width):
    """True when a record of *data* (CSV bytes after the header line) that is not blank
    holds fewer than *width* fields. Fields are counted by their delimiters outside quotes,
    vectorised: a file without short rows keeps pandas' fast path."""
    b = np.frombuffer(data, dtype=np.uint8)
    outside = True
    if data.find(b'"') >= 0:
        outside = (np.cumsum(b == 34, dtype=np.uint8) & 1) == 0     # ord('"'); as above
    ends = np.flatnonzero((b == 10) & outside)
    if not data.endswith(b"\n"):
        ends = np.append(ends, len(b))
    starts = np.concatenate(([0], ends[:-1] + 1))
    delimiters = np.flatnonzero((b == ord(delimiter)) & outside)
    fields = 1 + np.searchsorted(delimiters, ends) - np.searchsorted(delimiters, starts)
    return any(data[starts[i]:ends[i]].strip(b' \t\r"' + delimiter.encode())
               for i in np.flatnonzero(fields < width))


def _read_csv_by_line(text, delimiter, header, first=1):
    """The slow path for rows whose field count is not the header's.

    ``text()`` opens the header and records; the first record is row *first*. Empty
    fields beyond the last column (trailing delimiters) are dropped; a row with more
    values than columns, or with fewer than reach the last named column, is refused (in
    a comma-separated file, often a decimal comma; a value left out, where an empty cell
    belongs), the others are kept.
    """
    width, rows, errors = len(header), [], {}
    named = _named_width(header)
    hint = " (a decimal comma? write 1.5, not 1,5)" if delimiter == "," else ""
    with text() as f:
        reader = csv.reader(f, delimiter=delimiter, skipinitialspace=True)
        next(reader, None)
        for number, fields in enumerate(reader, start=first):
            while len(fields) > width and not fields[-1].strip():
                fields = fields[:-1]
            if len(fields) > width:
                errors[number] = InputError(
                    f"{width} values, one per column{hint}", row=number,
                    problem=f"{len(fields)} values in a row of {width} columns")
                fields = fields[:width]           # kept for its labels; not computed
            elif len(fields) < named and any(x.strip() for x in fields):
                errors[number] = InputError(
                    f"{named} values, one per column (an empty cell for a value left out, "
                    "e.g. 'a,,c')", row=number,
                    problem=f"{len(fields)} values in a row of {named} columns")
            rows.append([x if x.strip() else None for x in fields]
                        + [None] * (width - len(fields)))
    return pd.DataFrame(rows, columns=range(width), dtype=object), errors


def _read_xlsx(path, kind):
    sheet = TABLES[kind].sheet
    try:
        book = pd.ExcelFile(path, engine="openpyxl")
    except Exception as err:  # noqa: BLE001 - openpyxl raises many types for a bad zip
        raise TableError("a workbook saved by a spreadsheet program",
                         problem=f"cannot be read as XLSX ({type(err).__name__})") from None
    names = book.sheet_names
    chosen = sheet if sheet in names else names[0] if len(names) == 1 else None
    if chosen is None:
        raise TableError(f"a sheet named {sheet!r}, or a workbook with one sheet",
                         problem="several sheets: " + ", ".join(map(repr, names)))
    frame = pd.read_excel(book, chosen, header=None, dtype=object)
    if frame.empty:
        raise TableError("a header row and rows of data", problem=f"sheet {chosen!r} is empty")
    headers = list(frame.iloc[0])
    while headers and blank(headers[-1]):
        headers.pop()
    frame = frame.iloc[1:, :len(headers)]
    frame = frame.where(frame.notna(), None)
    names = [split_header_safe(h) for h in headers if not blank(h)]
    if len(set(names)) < len(names):
        parse_headers(headers, kind)
    return frame, headers, list(range(1, len(frame) + 1))


def _read_yaml(path, kind):
    try:
        data = load_yaml(path.read_text(encoding="utf-8"), kind)
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark else ""
        raise TableError("valid YAML: a list of mappings of 'name [unit]' to value",
                         problem=f"not valid YAML{at}") from None
    if isinstance(data, dict) and kind in data:
        data = data[kind]
    if not isinstance(data, list) or not data:
        raise TableError(f"a list of {kind} (mappings of 'name [unit]' to value), or a "
                         f"mapping with key {kind!r} holding one", problem="no list of rows")
    headers, errors = [], {}
    for i, row in enumerate(data, start=1):
        if not isinstance(row, dict):
            errors[i] = InputError("a mapping of 'name [unit]' to value", row=i,
                                   problem=f"{type(row).__name__} where a mapping belongs")
            continue
        headers += [str(k) for k in row if str(k) not in headers]
    records = []
    for i, row in enumerate(data, start=1):
        record = {h: None for h in headers}
        if isinstance(row, dict):
            for key, value in row.items():
                if isinstance(value, (list, dict)):
                    errors.setdefault(i, InputError(
                        "a single value (a number, or text such as '2600 kgf')", row=i,
                        column=str(key), value=value))
                    value = None
                record[str(key)] = value
        records.append(record)
    frame = pd.DataFrame.from_records(records, columns=headers) if headers else \
        pd.DataFrame(index=range(len(records)))
    return frame, headers, list(range(1, len(data) + 1)), errors


def _drop_blank_columns(frame, headers):
    """Leave out columns with no header and no data (a trailing delimiter or cell)."""
    keep = [i for i, h in enumerate(headers)
            if not blank(h) or not frame.iloc[:, i].map(blank).all()]
    return frame.iloc[:, keep], [headers[i] for i in keep]


def _blank_rows(frame):
    if frame.shape[1] == 0:
        return np.ones(len(frame), dtype=bool)
    blank = np.ones(len(frame), dtype=bool)
    for i in range(frame.shape[1]):
        col = frame.iloc[:, i]
        if col.dtype == object or pd.api.types.is_string_dtype(col.dtype):
            cells = col.astype("object")
            is_text = cells.map(type).eq(str).to_numpy()
            empty = cells.isna().to_numpy() | (is_text & (
                cells.where(is_text, "x").astype(str).str.strip() == "").to_numpy())
            blank &= empty
        else:
            blank &= col.isna().to_numpy()
        if not blank.any():
            break
    return blank


# --------------------------------------------------------------------------- writing

def same_file(a, b):
    """True when two paths name the same file (also through links or case)."""
    a, b = Path(a), Path(b)
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


def write_table(frame, path):
    """Write a table as CSV or XLSX by the file's suffix, atomically.

    Text cells are written as text: a value such as ``=1+1`` in an XLSX file is never a
    formula. Refuses XLSX beyond Excel's row limit.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in WRITE_SUFFIXES:
        raise TableError(", ".join(WRITE_SUFFIXES), path=str(path),
                         problem=f"unknown output type {suffix or '(none)'!r}")
    if suffix == ".xlsx" and len(frame) > XLSX_MAX_ROWS:
        raise TableError(".csv for more than 1,048,575 rows", path=str(path),
                         problem=f"{len(frame):,} rows do not fit in an XLSX sheet")
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_file(path) as tmp:
        if suffix == ".csv":
            frame.to_csv(tmp, index=False)
        else:
            write_xlsx(frame, tmp)
    return path


def write_xlsx(frame, path):
    from openpyxl import Workbook
    from openpyxl.cell import WriteOnlyCell

    book = Workbook(write_only=True)
    sheet = book.create_sheet("results")
    sheet.append([_text_cell(sheet, WriteOnlyCell, str(c)) for c in frame.columns])
    text = [not pd.api.types.is_numeric_dtype(frame[c]) for c in frame.columns]
    for values in frame.itertuples(index=False, name=None):
        row = []
        for is_text, value in zip(text, values):
            if is_text:
                row.append(None if blank(value) else _text_cell(sheet, WriteOnlyCell,
                                                                str(value)))
            else:
                row.append(None if value is None or not np.isfinite(value) else float(value))
        sheet.append(row)
    book.save(path)


def _text_cell(sheet, cell_type, value):
    cell = cell_type(sheet, value=value)
    cell.data_type = "s"          # never a formula, whatever the text begins with
    return cell
