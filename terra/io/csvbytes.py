"""Where the lines and records of a CSV file end, found in its bytes (for reading it in parts).

A line ends at ``\\n``, ``\\r\\n`` or a lone ``\\r`` (old Mac files), as pandas, the csv
module and a text file opened with ``newline=""`` end it; a record ends at a line end
outside quotes (a quoted field may hold line breaks):

>>> ends, inside = record_ends(b'a\\r"b\\rc"\\r\\nd\\n', 0)
>>> ends.tolist(), inside
([1, 8, 10], 0)
"""

import numpy as np


def blocks(f, size):
    """The bytes of the binary file *f*, *size* at a time, never cut between ``\\r`` and
    ``\\n`` (a ``\\r\\n`` is one line end: cut there, it would count as two)."""
    while block := f.read(size):
        while block.endswith(b"\r") and (more := f.read(1)):
            block += more
        yield block


def header_line(f, size):
    """The first line of the binary file *f*, with its line end, *f* left just after it;
    read *size* bytes at a time (``readline`` would read a ``\\r``-only file whole)."""
    line = b""
    for block in blocks(f, size):
        ends = [i for i in (block.find(b"\r"), block.find(b"\n")) if i >= 0]
        if ends:
            end = min(ends) + 1 + (block[min(ends):min(ends) + 2] == b"\r\n")
            f.seek(end - len(block), 1)
            return line + block[:end]
        line += block
    return line


def after_header(path, size=1 << 20):
    """The bytes of the CSV file *path* after its header line: its records."""
    with open(path, "rb") as f:
        header_line(f, size)
        return f.read()


def line_ends(block, b):
    """Where the bytes *block* (*b*, as uint8) end a line, as booleans: at each ``\\n``
    and each ``\\r`` that no ``\\n`` follows."""
    breaks = b == 10                               # ord('\n')
    if block.find(b"\r") >= 0:
        lone = b == 13                             # ord('\r'), unless a "\n" follows
        lone[:-1] &= ~breaks[1:]
        breaks |= lone
    return breaks


def record_ends(block, inside):
    """Offsets of the line ends that end a record in *block*, and the quote state after.

    Of a ``\\r\\n``, its ``\\n`` ends the record (*block* must not end between them:
    :func:`blocks`). *inside* is 1 when the block starts inside a quoted field. In CSV a
    quote inside a quoted field is doubled, so a line end is outside quotes when the
    quotes before it are even in number.
    """
    b = np.frombuffer(block, dtype=np.uint8)
    breaks = line_ends(block, b)
    if not inside and block.find(b'"') < 0:
        return np.flatnonzero(breaks), 0           # no quotes: every line end
    # a line end is outside quotes where the quotes before it, and *inside*, are even:
    # counted by bisection of the quotes' offsets, not a running sum over every byte
    quotes = np.flatnonzero(b == 34)               # ord('"')
    ends = np.flatnonzero(breaks)
    ends = ends[((np.searchsorted(quotes, ends) + inside) & 1) == 0]
    return ends, int((quotes.size + inside) & 1)


def arrow_records(data, delimiter, width):
    """The records *data* (CSV bytes after the header line) as a frame of *width* text
    columns (NaN for an empty cell), read by Arrow on every core; or None where Arrow might
    read the bytes otherwise than pandas' reader does (``skipinitialspace``, quotes, NUL)
    or refuses them (a row of another width, a blank line among several columns, bytes
    that are not UTF-8): that reader decides there, with its row-numbered messages."""
    if not data or width < 1 or data.find(b'"') >= 0 or data.find(b"\x00") >= 0 or \
            data.startswith(b" ") or data.find(delimiter.encode() + b" ") >= 0 or \
            data.find(b"\n ") >= 0 or data.find(b"\r ") >= 0:
        return None
    import pandas as pd
    import pyarrow as pa
    from pyarrow import csv

    names = [str(i) for i in range(width)]
    try:
        table = csv.read_csv(
            pa.py_buffer(data), csv.ReadOptions(column_names=names),
            csv.ParseOptions(delimiter=delimiter, quote_char=False, ignore_empty_lines=False),
            csv.ConvertOptions(column_types=dict.fromkeys(names, pa.string()),
                               null_values=[""], strings_can_be_null=True))
    except (pa.ArrowInvalid, UnicodeDecodeError):
        return None
    return pd.DataFrame({i: table.column(i).to_pandas() for i in range(width)})
