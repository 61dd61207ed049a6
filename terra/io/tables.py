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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from .. import table_files
from .csvbytes import (after_header, arrow_records, blocks, header_line, line_ends,
                       record_ends)
from .errors import InputError, TableError, quoted
from .schema import FIELDS, TABLES
from .values import blank, same_dimension
from .xlsx import check_ole, read_xlsx
from .yamlfile import load_yaml

READ_SUFFIXES = (".csv", ".xlsx", ".yaml", ".yml", ".parquet")
WRITE_SUFFIXES = table_files.SUFFIXES
DELIMITERS = (",", ";", "\t")
XLSX_MAX_ROWS = 1_048_575          # Excel's sheet limit, less the header row
_ZIP_MAGIC = b"PK\x03\x04"
_PARQUET_MAGIC = b"PAR1"
#: Longest header that can be a column name; a longer one is a line of something else.
HEADER_LIMIT = 1000
NUL_ALLOWED = "text without NUL characters (a NUL byte is a sign of a damaged file)"

# pandas reads a value of any length; the csv module, on the slow path, must read what
# pandas read (its default limit, 128 KB, stopped the read with an error naming nothing)
csv.field_size_limit(max(csv.field_size_limit(), 2**31 - 1))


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
                         column=column, problem=f"unit {quoted(unit)} is not understood") from None
    if not dimension_ok:
        want = f"a unit of {si}" if si else "no unit ([-]) or a dimensionless one (%)"
        raise TableError(want, column=column,
                         problem=f"unit {quoted(unit)} is not a unit of this quantity")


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
        if len(text) > HEADER_LIMIT:
            raise TableError("a header line naming the columns, e.g. 'tire,soil,load [kgf]'",
                             column=f"column {position}",
                             problem=f"a header of {len(text):,} characters is not a column "
                                     f"name: {quoted(text, 60)}")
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
            raise TableError(allowed, column=text, problem=f"unknown column {quoted(name)}")
        if name in seen:
            raise TableError("each input in one column only", column=text,
                             problem=f"{quoted(name)} appears twice (also as {quoted(seen[name])})")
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

    CSV: the delimiter (``,``, ``;`` or tab) is taken from the header line; the records
    are read by Arrow where it reads them as pandas' reader does
    (:func:`~terra.io.csvbytes.arrow_records`), else by pandas' reader. XLSX: the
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
        check_file(path, suffix)
    try:
        if suffix == ".csv":
            frame, headers, rows, errors, delimiter = _read_csv(path, kind, part)
        elif suffix == ".xlsx":
            frame, headers, rows, errors, delimiter = (*read_xlsx(path, kind), "")
        elif suffix == ".parquet":
            from .parquet import read_parquet  # lazy: pyarrow only for a Parquet file

            frame, headers, rows, errors, delimiter = (*read_parquet(path, kind), "")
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
    errors = dict(errors)
    _clean_text(frame, columns, np.asarray(rows), errors)
    keep = ~_blank_rows(frame) | np.isin(np.asarray(rows), list(errors))
    frame, rows = frame[keep], np.asarray(rows, dtype=np.int64)[keep]
    if not len(frame) and not errors and part is None:
        raise no_data(where)
    return RawTable(frame.reset_index(drop=True), columns, rows, where, kind, delimiter,
                    {r: e.at(path=where) for r, e in errors.items()})


def _clean_text(frame, columns, rows, errors):
    """Text columns (ids, law, labels) as terra uses them, in place.

    The apostrophe terra's CSV output puts before a formula-like text is removed
    (:func:`terra.table_files.unguard`), so an output read back gives its labels. A NUL
    character refuses its row (it is a sign of a damaged file, and invisible in the
    label a user would look for) and is removed from the text kept for the output.
    """
    for i, column in enumerate(columns):
        if FIELDS[column.name].kind == "quantity":
            continue
        cells = frame.iloc[:, i]
        for j in np.flatnonzero(_marked(cells)):
            text = cells.iat[j]
            if "\x00" in text:
                errors.setdefault(int(rows[j]), InputError(
                    NUL_ALLOWED, row=int(rows[j]), column=column.header, value=text))
                text = text.replace("\x00", "")
            frame.iat[j, i] = table_files.unguard(text)


def _marked(cells):
    """Which cells are text beginning with an apostrophe or holding a NUL."""
    try:
        found = cells.str.startswith("'") | cells.str.contains("\x00", regex=False)
        return found.fillna(False).to_numpy(dtype=bool)
    except AttributeError:        # not a column of text (numbers from XLSX or YAML)
        return np.fromiter((isinstance(v, str) and (v[:1] == "'" or "\x00" in v)
                            for v in cells), dtype=bool, count=len(cells))


def no_data(where):
    return TableError("at least one row of data below the header", path=where,
                      problem="no data rows")


def check_file(path, suffix):
    """Refuse a path that is not a readable table of a known type, before reading it."""
    where = str(path)
    if suffix not in READ_SUFFIXES:
        raise TableError(", ".join(READ_SUFFIXES), path=where,
                         problem=f"unknown file type {suffix or '(none)'!r}")
    if not path.is_file():
        raise TableError("an existing file", path=where,
                         problem="no such file" if not path.exists() else "not a file")
    with path.open("rb") as f:
        head = f.read(8)
    if suffix in (".csv", ".xlsx"):
        check_ole(path, head, where)
    if suffix == ".csv" and head[:4] == _ZIP_MAGIC:
        raise TableError("rename it to .xlsx, or save it from the spreadsheet as CSV",
                         path=where, problem="this is an XLSX (Excel) file, not CSV")
    if suffix == ".parquet" and head[:4] != _PARQUET_MAGIC:
        raise TableError("a Parquet file (it begins with PAR1), or the suffix of its type",
                         path=where, problem="this is not a Parquet file")
    if suffix == ".xlsx" and head[:4] != _ZIP_MAGIC:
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
    check_file(path, path.suffix.lower())
    rows = max(1, int(rows))
    with path.open("rb") as f:
        header = header_line(f, PARTITION_BLOCK)
        pieces, count, first, inside = [], 0, 1, 0
        for block in blocks(f, PARTITION_BLOCK):
            ends, inside = record_ends(block, inside)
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
            yield CsvPart(header, tail, first, count + (not tail.endswith((b"\n", b"\r"))))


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
    if "\x00" in text_head:
        raise TableError("a text file (CSV) whose first line names the columns",
                         problem="the first line holds NUL bytes: this is not a text file")
    delimiter = max(DELIMITERS, key=lambda d: (text_head.count(d), d == ","))
    at = _open_quote(text_head, delimiter)
    if at >= 0:
        raise TableError("a closing quote for each opening one", row=None,
                         problem="the header line (line 1) opens a quote that is never "
                                 f"closed: {quoted(text_head[at:].rstrip())}")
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
    data = after_header(path) if part is None else part.data
    frame = arrow_records(data, delimiter, len(header))
    if frame is not None:
        return frame, header, list(range(first, first + len(frame))), {}, delimiter
    try:
        # a row of the wrong width: read line by line (pandas drops an extra value in the
        # first row with only a warning, which a thread of another part could swallow)
        odd = _odd_record(data, delimiter, _named_width(header), len(header))
        if not odd:
            frame, errors = pd.read_csv(path if part is None else part.text(), **options), {}
            odd = frame.shape[1] != len(header)
        if odd:
            frame, errors = _read_csv_by_line(text, delimiter, header, first, part is None)
    except pd.errors.ParserError:
        frame, errors = _read_csv_by_line(text, delimiter, header, first, part is None)
    except UnicodeDecodeError:
        raise TableError("a text file in UTF-8 (in Excel: Save As, CSV UTF-8)",
                         problem="not UTF-8 text") from None
    return frame, header, list(range(first, first + len(frame))), errors, delimiter


def split_header_safe(header):
    try:
        return split_header(header)[0]
    except ValueError:
        return header


def _named_width(header):
    """Columns up to the last one with a header: a row must reach that far."""
    return max((i + 1 for i, h in enumerate(header) if h), default=0)


def _odd_record(data, delimiter, named, width):
    """True when a record of *data* (CSV bytes after the header line) holds more than
    *width* fields, or is not blank and holds fewer than *named*. Fields are counted by
    their delimiters outside quotes, vectorised: a file of whole rows keeps pandas' fast
    path."""
    b = np.frombuffer(data, dtype=np.uint8)
    ends = np.flatnonzero(line_ends(data, b))             # as csv_partitions cuts them
    delimiters = np.flatnonzero(b == ord(delimiter))
    if data.find(b'"') >= 0:   # outside quotes: an even number of them before (as record_ends)
        quotes = np.flatnonzero(b == 34)                  # ord('"')
        ends = ends[(np.searchsorted(quotes, ends) & 1) == 0]
        delimiters = delimiters[(np.searchsorted(quotes, delimiters) & 1) == 0]
    if not data.endswith((b"\n", b"\r")):
        ends = np.append(ends, len(b))
    starts = np.concatenate(([0], ends[:-1] + 1))
    fields = 1 + np.searchsorted(delimiters, ends) - np.searchsorted(delimiters, starts)
    return bool((fields > width).any()) or any(
        data[starts[i]:ends[i]].strip(b' \t\r"' + delimiter.encode())
        for i in np.flatnonzero(fields < named))


def _read_csv_by_line(text, delimiter, header, first=1, whole=True):
    """The slow path for rows whose field count is not the header's.

    ``text()`` opens the header and records; the first record is row *first*; *whole*
    when that is the whole file (then lines are numbered as in it). Empty fields beyond
    the last column (trailing delimiters) are dropped; a row with more values than
    columns, or with fewer than reach the last named column, is refused (in a
    comma-separated file, often a decimal comma; a value left out, where an empty cell
    belongs), the others are kept. A quote that is never closed makes the rest of the
    file one value: the file is refused, naming the row and line where the quote opened.
    """
    width, rows, errors = len(header), [], {}
    named = _named_width(header)
    hint = " (a decimal comma? write 1.5, not 1,5)" if delimiter == "," else ""
    with text() as f:
        reader = csv.reader(f, delimiter=delimiter, skipinitialspace=True)
        next(reader, None)
        start = last = reader.line_num + 1       # the line the next record starts on
        number, spread = first - 1, False
        for number, fields in enumerate(reader, start=first):
            last, start = start, reader.line_num + 1
            spread = start - last > 1 or any(delimiter in x for x in fields)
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
    if spread:                    # the last record holds quoted text: was it ever closed?
        _refuse_open_quote(text, delimiter, last, number, whole)
    return pd.DataFrame(rows, columns=range(width), dtype=object), errors


def _refuse_open_quote(text, delimiter, line, row, whole):
    """Raise a TableError when record *row*, from line *line* of ``text()``, opens a quote
    that the file never closes."""
    with text() as f:
        for _ in range(line - 1):
            f.readline()
        rest = f.read()
    at = _open_quote(rest, delimiter)
    if at < 0:
        return
    where = f" at line {line + rest.count(chr(10), 0, at)}" if whole else ""
    raise TableError('a closing quote for each opening one (a quote inside a quoted value '
                     'is written twice: "")', row=row,
                     problem=f"the quote{where} opens a value that is never closed, so the "
                             "rest of the file would be read as one value: "
                             f"{quoted(rest[at:].partition(chr(10))[0])}")


def _open_quote(text, delimiter):
    """Offset of the quote in *text* (whole records) that opens a value never closed, or -1.

    Read as the csv module reads (leading spaces skipped, a quote only at a value's start
    opens one, ``""`` inside is a quote); jumps from value to value with ``str.find``.
    """
    i, n = 0, len(text)
    while i < n:
        while i < n and text[i] == " ":
            i += 1
        if i < n and text[i] == '"':
            opened, i = i, i + 1
            while True:
                i = text.find('"', i)
                if i < 0:
                    return opened
                if not text.startswith('"', i + 1):
                    break
                i += 2
            i += 1
        ends = [e for e in (text.find(delimiter, i), text.find("\n", i), text.find("\r", i))
                if e >= 0]
        if not ends:
            return -1
        i = min(ends) + 1
    return -1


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
        if isinstance(col.dtype, pd.StringDtype):     # text held by Arrow: tested there
            blank &= (col.isna() | col.str.strip().eq("")).to_numpy(dtype=bool)
        elif col.dtype == object or pd.api.types.is_string_dtype(col.dtype):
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

def write_table(frame, path):
    """Write a table as CSV or XLSX by the file's suffix, atomically and formula-safe
    (:func:`terra.table_files.write_table`). Refuses XLSX beyond Excel's row limit.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in WRITE_SUFFIXES:
        raise TableError(", ".join(WRITE_SUFFIXES), path=str(path),
                         problem=f"unknown output type {suffix or '(none)'!r}")
    if suffix == ".xlsx" and len(frame) > XLSX_MAX_ROWS:
        raise TableError(".csv for more than 1,048,575 rows", path=str(path),
                         problem=f"{len(frame):,} rows do not fit in an XLSX sheet")
    return table_files.write_table(frame, path)
