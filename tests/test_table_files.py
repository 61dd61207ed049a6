"""Tests of terra.table_files, the one writer of terra's tables (CSV and XLSX).

A full disk is simulated by replacing the writer's ``open`` with one whose file refuses
writes past a number of bytes with ENOSPC, as a full disk does; this works as root too.
"""

import errno
import gc
import sys

import numpy as np
import pandas as pd
import pytest
from openpyxl import load_workbook

from terra import table_files
from terra.batch import JobResult
from terra.batch.summary import write_summary_tables
from terra.files import OutputError
from terra.table_files import formula_safe, unguard, write_table

RISKY = ["=1+1", "+A1", "-x", "@SUM(A1)", "\tx", "\rx", "=HYPERLINK(\"http://x\")", "-"]
SAFE = ["good", "-5", "+1.5", "-1e-3", " =x", "a=b", "", "'=1+1"]


@pytest.mark.parametrize("text", RISKY)
def test_formula_like_text_gets_an_apostrophe_and_back(text):
    assert formula_safe(text) == "'" + text
    assert unguard(formula_safe(text)) == text


@pytest.mark.parametrize("text", SAFE)
def test_other_text_is_written_as_is(text):
    assert formula_safe(text) == text
    assert unguard(formula_safe(text)) == text or text.startswith("'")


def _frame():
    return pd.DataFrame({"case": ["good", "=1+1", "-5", None], "pull [N]": [-1.5, 2.0, -3.25,
                                                                          np.nan],
                         "n [-]": np.array([1, 2, 3, 4]), "note": ["a", "-x", "b", "c"]})


def test_csv_ordinary_labels_byte_identical_to_pandas(tmp_path):
    frame = _frame().iloc[[0]]
    path = write_table(frame, tmp_path / "out.csv")
    assert path.read_bytes() == frame.to_csv(index=False).encode()


def test_csv_text_cells_guarded_numeric_columns_never(tmp_path):
    path = write_table(_frame(), tmp_path / "out.csv")
    assert path.read_text(encoding="utf-8").splitlines() == [
        "case,pull [N],n [-],note", "good,-1.5,1,a", "'=1+1,2.0,2,'-x", "-5,-3.25,3,b", ",,4,c"]
    assert table_files.csv_text(_frame()) == path.read_text(encoding="utf-8")


def test_xlsx_text_is_text_numbers_are_numbers(tmp_path):
    path = write_table(_frame(), tmp_path / "out.xlsx")
    sheet = load_workbook(path).active
    rows = [[(c.value, c.data_type) for c in row] for row in sheet.iter_rows()]
    assert rows[2] == [("=1+1", "s"), (2, "n"), (2, "n"), ("-x", "s")]
    assert rows[3][:2] == [("-5", "s"), (-3.25, "n")]
    assert rows[4][:2] == [(None, "n"), (None, "n")]
    assert not [c for row in sheet.iter_rows() for c in row if c.data_type == "f"]


def test_summary_tables_never_hold_a_formula(tmp_path):
    """A case label as a report title: text in summary.csv and summary.xlsx."""
    results = [JobResult("001-x", "=HYPERLINK(\"http://x\",\"y\")", "@soil", "built",
                         summary={"pull": -2.5, "label": "+cmd"}),
               JobResult("002-y", "Tire", "soil", "failed", "-bad", summary={"pull": 1.0})]
    csv_path, xlsx_path = write_summary_tables(results, tmp_path)
    lines = csv_path.read_text(encoding="utf-8").splitlines()
    assert lines[1] == "001-x,\"'=HYPERLINK(\"\"http://x\"\",\"\"y\"\")\",'@soil,built,,-2.5,'+cmd"
    assert lines[2] == "002-y,Tire,soil,failed,'-bad,1.0,"
    sheet = load_workbook(xlsx_path)["summary"]
    cells = {c.coordinate: c for row in sheet.iter_rows() for c in row}
    assert cells["B2"].value.startswith("=HYPERLINK") and cells["B2"].data_type == "s"
    assert cells["F2"].value == -2.5 and cells["F2"].data_type == "n"
    assert not [c for c in cells.values() if c.data_type == "f"]
    assert sheet.freeze_panes == "A2" and cells["A1"].font.b


class _FullDisk:
    """A file that takes *room* bytes and then fails as a full disk does."""

    def __init__(self, real, room):
        self.real, self.room = real, room

    def write(self, data):
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, "No space left on device")
        self.room -= len(data)
        return self.real.write(data)

    def __getattr__(self, name):
        return getattr(self.real, name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.real.close()


def _full_disk(monkeypatch, room):
    """The writer's files take *room* bytes; None: not even created."""
    real_open = open

    def opened(*args, **kwargs):
        if room is None:
            raise OSError(errno.ENOSPC, "No space left on device", str(args[0]))
        return _FullDisk(real_open(*args, **kwargs), room)

    monkeypatch.setattr(table_files, "open", opened, raising=False)


@pytest.mark.parametrize("suffix, room", [(".csv", 0), (".xlsx", None), (".xlsx", 0),
                                          (".xlsx", 3000)])
def test_full_disk_names_the_output_and_leaves_it_as_it_was(tmp_path, monkeypatch, suffix,
                                                           room):
    out = tmp_path / f"results{suffix}"
    out.write_bytes(b"the previous results")
    unraisable = []
    monkeypatch.setattr(sys, "unraisablehook", unraisable.append)
    _full_disk(monkeypatch, room)
    with pytest.raises(OutputError) as caught:
        write_table(_frame(), out)
    message, code = str(caught.value), caught.value.errno
    del caught               # its traceback holds the workbook
    gc.collect()             # a zip archive or sheet left open would complain here
    assert message == (f"{out}: no space left on the device; nothing was written; "
                       "allowed: free space on that disk, or an output on another one")
    assert code == errno.ENOSPC
    assert unraisable == [], "Exception ignored in: ZipFile.__del__ (or a sheet's writer)"
    assert out.read_bytes() == b"the previous results"
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name]
