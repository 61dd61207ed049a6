"""Tests of terra.table_files, the one writer of terra's tables (CSV and XLSX).

A full disk is simulated by replacing the writer's ``open`` with one whose file refuses
writes past a number of bytes with ENOSPC, as a full disk does; this works as root too.
"""

import csv
import errno
import gc
import io
import sys

import numpy as np
import pandas as pd
import pyarrow as pa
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


def _cells(data):
    """The cells of CSV bytes or text as a reader sees them (text, nothing parsed)."""
    text = data.decode("utf-8") if isinstance(data, bytes) else data
    return list(csv.reader(io.StringIO(text, newline="")))


def test_csv_parsed_values_are_the_frame(tmp_path):
    frame = _frame()
    path = write_table(frame, tmp_path / "out.csv")
    back = pd.read_csv(path, keep_default_na=False, na_values=[""])
    assert list(back.columns) == list(frame.columns)
    np.testing.assert_array_equal(back["pull [N]"], frame["pull [N]"])   # NaN where NaN
    assert back["n [-]"].tolist() == [1, 2, 3, 4]
    assert back["case"].fillna("").tolist() == ["good", "'=1+1", "-5", ""]
    assert back["note"].tolist() == ["a", "'-x", "b", "c"]


def test_csv_text_cells_guarded_numeric_columns_never(tmp_path):
    path = write_table(_frame(), tmp_path / "out.csv")
    assert _cells(path.read_bytes()) == [
        ["case", "pull [N]", "n [-]", "note"], ["good", "-1.5", "1", "a"],
        ["'=1+1", "2", "2", "'-x"], ["-5", "-3.25", "3", "b"], ["", "", "4", "c"]]
    assert table_files.csv_bytes(_frame()) == path.read_bytes()
    assert table_files.csv_text(_frame()) == path.read_text(encoding="utf-8")


@pytest.mark.parametrize("text", RISKY + SAFE + ["\t5", "\r-1", "-inf", "+nan", "=", "é"])
def test_csv_guards_a_cell_as_formula_safe_does(text):
    frame = pd.DataFrame({"label": [text, "x"], "n": [1, 2]})
    assert _cells(table_files.csv_bytes(frame))[1][0] == formula_safe(text)


def test_csv_floats_read_back_exactly():
    rng = np.random.default_rng(7)
    bits = rng.integers(0, 2**64, 20_000, dtype=np.uint64).view(np.float64)
    special = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 1e16,
               1e-7, 0.1 + 0.2, 123456789.12345679, np.inf, -np.inf, np.nan]
    values = np.concatenate([bits[np.isfinite(bits)], rng.uniform(-5e3, 5e3, 5000), special])
    single = np.where(np.abs(values) < 3e38, values, 1.0).astype(np.float32)
    frame = pd.DataFrame({"x [m]": values, "f32 [-]": single})
    back = pd.read_csv(io.BytesIO(table_files.csv_bytes(frame)))
    np.testing.assert_array_equal(back["x [m]"].to_numpy(), values)
    np.testing.assert_array_equal(back["f32 [-]"].to_numpy(np.float32), frame["f32 [-]"])
    assert back["x [m]"].isna().sum() == 1                      # NaN alone is an empty cell


def test_csv_labels_with_commas_quotes_and_line_breaks_stay_whole():
    labels = ['a,b', 'say "hi"', "two\nlines", "cr\r\nlf", "  spaced  ", "Wismer–Luth ≈ é",
              "'quoted", '"', ","]
    frame = pd.DataFrame({"case, with comma": labels, "load [N]": np.arange(len(labels)) / 3})
    back = pd.read_csv(io.BytesIO(table_files.csv_bytes(frame)), keep_default_na=False)
    assert list(back.columns) == ["case, with comma", "load [N]"]
    assert back["case, with comma"].tolist() == labels
    assert back["load [N]"].tolist() == (np.arange(len(labels)) / 3).tolist()


def test_csv_mixed_bool_and_nullable_columns_read_back_as_pandas_read_its_own():
    """Object columns (numbers among text, None), truth values, nullable integers: the
    values pandas reads back are those it read back from its own writer's file."""
    frame = pd.DataFrame({
        "mixed": np.array([1, "=a", None, 2.5, True, np.nan], dtype=object),
        "numbers": np.array([-2.5, 1.0, None, 3, 1e20, 0.1], dtype=object),
        "flag": [True, False, True, True, False, True],
        "count": pd.array([1, None, 3, 4, 5, 6], dtype="Int64"),
        "share": pd.array([0.5, None, 0.25, 1.0, 0.0, 0.125], dtype="Float64"),
        "blank": np.array([None, "", None, "", None, ""], dtype=object),
        "arrow": pd.arrays.ArrowExtensionArray(pa.array([1.5, np.nan, None, 2.0, 0.0, -1.0]))})
    ours = pd.read_csv(io.BytesIO(table_files.csv_bytes(frame)))
    assert _cells(table_files.csv_bytes(frame))[2][-1] == ""           # NaN: an empty cell
    theirs = pd.read_csv(io.StringIO(frame.assign(
        mixed=[1, "'=a", None, 2.5, True, np.nan]).to_csv(index=False)))
    assert list(ours.columns) == list(theirs.columns)
    for name in frame.columns:
        assert ours[name].dtype == theirs[name].dtype, name
        assert ours[name].astype(str).tolist() == theirs[name].astype(str).tolist(), name


def test_csv_parts_concatenated_are_the_whole():
    """Each cell's bytes depend on the cell alone: terra.partitioned joins parts' rows."""
    frame = pd.DataFrame({"case": ["a", None, "=x", "b,c", "", "d"],
                          "x [m]": [0.1, np.nan, 2.0, -0.0, 1e-7, 3.5],
                          "n [-]": [1, 2, 3, 4, 5, 6],
                          "note": np.array(["", "", "", "", "-y", None], dtype=object)})
    whole = table_files.csv_bytes(frame)
    parts = [table_files.csv_bytes(frame.iloc[a:b].reset_index(drop=True))
             for a, b in ((0, 2), (2, 4), (4, 6))]
    header = whole[:whole.index(b"\n") + 1]
    assert all(p.startswith(header) for p in parts)
    assert header + b"".join(p[len(header):] for p in parts) == whole


def test_csv_of_many_blocks_has_every_row_in_order(monkeypatch):
    """Blocks of rows are formatted on threads and written in order, as by one thread."""
    n = 3 * table_files._BLOCK_ROWS + 5
    frame = pd.DataFrame({"row": np.arange(n), "x [m]": np.arange(n) / 7,
                          "case": np.where(np.arange(n) % 3 == 0, "-a", "b")})
    threaded = table_files.csv_bytes(frame)
    back = pd.read_csv(io.BytesIO(threaded))
    assert back["row"].tolist() == list(range(n))
    np.testing.assert_array_equal(back["x [m]"], frame["x [m]"])
    assert back["case"].tolist()[:3] == ["'-a", "b", "b"]
    monkeypatch.setattr(table_files, "_THREADS", 1)
    assert table_files.csv_bytes(frame) == threaded


def test_csv_of_one_column_keeps_its_empty_cells():
    """An empty cell alone on its line is written "" (a blank line is no row to a reader)."""
    for column in (["x", None, "y"], [1.5, np.nan, 2.0]):
        back = pd.read_csv(io.BytesIO(table_files.csv_bytes(pd.DataFrame({"a": column}))))
        assert len(back) == 3 and back["a"].isna().tolist() == [False, True, False]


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
    rows = _cells(csv_path.read_bytes())
    assert rows[1] == ["001-x", "'=HYPERLINK(\"http://x\",\"y\")", "'@soil", "built", "",
                       "-2.5", "'+cmd"]
    assert rows[2][:5] == ["002-y", "Tire", "soil", "failed", "'-bad"]
    assert float(rows[2][5]) == 1.0 and rows[2][6] == ""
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
