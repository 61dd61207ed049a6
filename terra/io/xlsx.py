"""XLSX tables read cell by cell: values as the spreadsheet saved them, and what is not one.

A cell is read as the spreadsheet program last saved it (its cached value). Two kinds of
cell hold no value, and a row holding one is refused, naming the row, the column and
what the cell holds, instead of being read as blank (a blank is filled from the ids):

* a formula with no saved value: a workbook written by a program (openpyxl, pandas) and
  never opened in a spreadsheet program, which is what computes and saves the value;
* an error value (``#DIV/0!``, ``#N/A``, ...): a formula that failed.

Text cells are read as written (``NA`` is text, as in CSV). A password-protected workbook
is not a zip archive but an encrypted OLE file, and is told so (:func:`check_ole`).
"""

import re
import zipfile

from .errors import InputError, TableError, quoted
from .schema import TABLES
from .values import blank

#: An OLE compound file: a legacy .xls workbook, or an encrypted (password-protected) one.
OLE_MAGIC = b"\xd0\xcf\x11\xe0\xa1\xb1\x1a\xe1"
#: The stream an encrypted Office document keeps its content in ([MS-OFFCRYPTO] 2.3.4.4),
#: as its name is written in the OLE directory (UTF-16-LE).
_ENCRYPTED_STREAM = "EncryptedPackage".encode("utf-16-le")
_FORMULA = re.compile(rb"<(?:\w+:)?f[\s>/]")       # a formula element in a sheet's XML
_CHUNK = 1 << 20

FIX_FORMULA = "a value: open and save the file in Excel, or write the value"
FIX_ERROR = "a value: correct the formula in the spreadsheet, or write the value"


def check_ole(path, head, where):
    """Refuse an OLE file (by its first bytes *head*): encrypted, or an old .xls."""
    if not head.startswith(OLE_MAGIC):
        return
    if _holds(path, _ENCRYPTED_STREAM):
        raise TableError("the workbook saved without a password (in Excel: File, Info, "
                         "Protect Workbook, Encrypt with Password, clear the password, save)",
                         path=where, problem="this workbook is encrypted (password-protected) "
                                             "and cannot be read")
    raise TableError("a workbook saved as XLSX (Excel Workbook, .xlsx)", path=where,
                     problem="this is an Excel 97–2003 (.xls) or other OLE file, not XLSX")


def _holds(path, needle):
    """True when the bytes of *path* contain *needle* (read in chunks)."""
    tail = b""
    with open(path, "rb") as f:
        while chunk := f.read(_CHUNK):
            if needle in tail + chunk:
                return True
            tail = chunk[-len(needle):]
    return False


def read_xlsx(path, kind):
    """(frame cells by row, headers, row numbers, row errors) of the *kind*'s sheet."""
    import pandas as pd
    from openpyxl import load_workbook

    sheet, only = TABLES[kind].sheet, TABLES[kind].only_sheet
    try:
        book = load_workbook(path, read_only=True, data_only=True, keep_links=False)
    except Exception as err:  # noqa: BLE001 - openpyxl raises many types for a bad zip
        raise TableError("a workbook saved by a spreadsheet program",
                         problem=f"cannot be read as XLSX ({type(err).__name__})") from None
    try:
        names = book.sheetnames
        chosen = sheet if sheet in names else names[0] if len(names) == 1 and only else None
        if chosen is None:
            raise TableError(f"a sheet named {sheet!r}" + (", or a workbook with one sheet"
                                                          if only else ""),
                             problem=("several sheets: " if len(names) > 1 else "one sheet: ")
                             + ", ".join(map(repr, names)))
        cells, failed = _values(book[chosen])
    finally:
        book.close()
    if not cells:
        raise TableError("a header row and rows of data", problem=f"sheet {chosen!r} is empty")
    blanks = any(v is None for row in cells for v in row)
    if blanks and _has_formulas(path):
        failed.update(_unsaved_formulas(path, chosen, cells))
    for (r, c), (kind_, text) in sorted(failed.items()):
        if r == 0:
            what = "a formula" if kind_ == "formula" else "an error value"
            raise TableError("a header such as 'load [kgf]', written as text",
                             column=f"column {_letter(c)}",
                             problem=f"a header is text, not {what} ({quoted(text)})")
    headers = list(cells[0])
    while headers and blank(headers[-1]):
        headers.pop()
    errors = {}
    for (r, c), (kind_, text) in sorted(failed.items()):
        if c >= len(headers):
            continue                       # beyond the last header: not read at all
        column = headers[c] if not blank(headers[c]) else f"column {_letter(c)}"
        errors.setdefault(r, InputError(FIX_FORMULA if kind_ == "formula" else FIX_ERROR,
                                        row=r, column=str(column), value=text,
                                        problem=_problem(kind_, text)))
    frame = pd.DataFrame([row[:len(headers)] for row in cells[1:]], dtype=object,
                         columns=range(len(headers)))
    frame = frame.where(frame.notna(), None)
    return frame, headers, list(range(1, len(frame) + 1)), errors


def _problem(kind, text):
    if kind == "formula":
        return (f"formula {quoted(text)} has no saved value (the workbook was written by a "
                "program and never opened and saved in a spreadsheet)")
    return f"error value {quoted(text)} (a formula that failed in the spreadsheet)"


def _letter(c):
    from openpyxl.utils import get_column_letter

    return get_column_letter(c + 1)


def _values(ws):
    """Rows of cell values as pandas reads them, trailing blanks cut; {(r, c): error}."""
    ws.reset_dimensions()           # the saved dimension may be wrong: read every cell
    rows, failed, last = [], {}, -1
    for r, row in enumerate(ws.iter_rows()):
        values, refused = [], False
        for c, cell in enumerate(row):
            value = cell.value
            if cell.data_type == "e":
                failed[(r, c)] = ("error", str(value))
                value, refused = None, True
            elif cell.data_type == "n" and value is not None and not isinstance(value, bool):
                value = int(value) if float(value).is_integer() else float(value)
            values.append(value)
        while values and values[-1] is None:
            values.pop()
        if values or refused:       # a row holding only an error value is a refused row
            last = r
        rows.append(values)
    rows = rows[:last + 1]
    width = max((len(r) for r in rows), default=0)
    return [r + [None] * (width - len(r)) for r in rows], failed


def _has_formulas(path):
    """True when a sheet of the workbook holds a formula (its XML read as a stream)."""
    with zipfile.ZipFile(path) as archive:
        for name in archive.namelist():
            if not (name.startswith("xl/worksheets/") and name.endswith(".xml")):
                continue
            with archive.open(name) as f:
                tail = b""
                while chunk := f.read(_CHUNK):
                    if _FORMULA.search(tail + chunk):
                        return True
                    tail = chunk[-16:]
    return False


def _unsaved_formulas(path, sheet, cells):
    """{(r, c): ("formula", text)} for the formula cells read as blank: no saved value."""
    from openpyxl import load_workbook

    book = load_workbook(path, read_only=True, data_only=False, keep_links=False)
    found = {}
    try:
        ws = book[sheet]
        ws.reset_dimensions()
        for r, row in enumerate(ws.iter_rows(max_row=len(cells))):
            for c, cell in enumerate(row):
                if cell.data_type == "f" and c < len(cells[r]) and cells[r][c] is None:
                    found[(r, c)] = ("formula", getattr(cell.value, "text", cell.value))
    finally:
        book.close()
    return found
