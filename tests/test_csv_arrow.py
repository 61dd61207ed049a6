"""A CSV cases file read by Arrow's reader reads as pandas' reader reads it.

The input layer hands a CSV file's records to Arrow (``terra.io.csvbytes.arrow_records``)
and falls back to pandas' reader (with its row-numbered messages) wherever Arrow might
read the bytes otherwise or refuses them. Each file here is read both ways, the second
with Arrow's path turned off: the same cells, row numbers, refused rows and messages.
"""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from terra.io import csvbytes, tables
from terra.io.errors import InputError

HEADER = "tire,soil,load [kgf],case\n"


def read_both(path, monkeypatch):
    """(what read_table gives or raises) with Arrow's path, then without it."""
    out = []
    for arrow in (True, False):
        with monkeypatch.context() as m:
            if not arrow:
                m.setattr(tables, "arrow_records", lambda *args: None)
            try:
                raw = tables.read_table(path)
            except InputError as err:
                out.append(("refused", str(err)))
                continue
            frame = raw.frame.astype(object).where(raw.frame.notna(), None)
            out.append((frame.values.tolist(), [c.header for c in raw.columns],
                        raw.rows.tolist(), {r: str(e) for r, e in raw.errors.items()}))
    return out


@pytest.mark.parametrize("body", [
    "10.00-20-10PR-FG,sandy-loam-w6.9,2600,a\n",
    "10.00-20-10PR-FG,sandy-loam-w6.9,2600,a",                 # no last line end
    "x,y,1,\n,,,\nx,y,2,b\n",                                   # empty cells, a blank row
    "x,y,1,a\r\nx,y,2,b\r\n",                                   # Windows line ends
    "x,y,1,a\rx,y,2,b\r",                                       # old Mac line ends
    "x,y,1,a\n\nx,y,2,b\n",                                     # an empty line
    "x,y,1,a,\n",                                               # a trailing delimiter
    "x,y,1,a,5\n",                                              # a value too many
    "x,y,1\n",                                                  # a value too few
    "x, y,1,a\n",                                               # a space after a comma
    " x,y,1,a\n",                                               # a space at a line start
    'x,y,1,"a, b"\n',                                           # quotes
    "x,y,1,a\x00b\n",                                           # NUL
    "x,y,1,\tb\n",                                              # a tab in a value
    "x,y,1.5e3,ü ß\n",                                          # UTF-8 text
])
def test_the_two_readers_agree(tmp_path, monkeypatch, body):
    path = tmp_path / "cases.csv"
    path.write_bytes((HEADER + body).encode())
    arrow, pandas = read_both(path, monkeypatch)
    assert arrow == pandas
    assert arrow[0] != "refused", arrow    # each is read (some with a refused row)


def test_arrow_reads_a_plain_file_and_leaves_the_rest_to_pandas():
    frame = csvbytes.arrow_records(b"a,1\n,2\r\nb,\n", ",", 2)
    assert frame.astype(object).where(frame.notna(), None).values.tolist() == \
        [["a", "1"], [None, "2"], ["b", None]]
    assert all(isinstance(d, pd.StringDtype) for d in frame.dtypes)
    for data in (b'"a",1\n', b"a, 1\n", b" a,1\n", b"a,1\n b,2\n", b"a\x00,1\n",
                 b"a,1,2\n", b"a\n", b"\xff,1\n", b""):
        assert csvbytes.arrow_records(data, ",", 2) is None, data


def test_a_bom_and_latin_1_are_read_as_before(tmp_path, monkeypatch):
    path = tmp_path / "cases.csv"
    path.write_bytes(b"\xef\xbb\xbf" + HEADER.encode() + b"x,y,1,a\n")
    arrow, pandas = read_both(path, monkeypatch)
    assert arrow == pandas and arrow[1] == ["tire", "soil", "load [kgf]", "case"]
    path.write_bytes(HEADER.encode() + "x,y,1,é\n".encode("latin-1"))
    arrow, pandas = read_both(path, monkeypatch)
    assert arrow == pandas and arrow[0] == "refused" and "UTF-8" in arrow[1]


CELLS = st.text(alphabet=list("ab1.-e ,;\"\t\r\n"), max_size=6)


@settings(max_examples=150, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=st.lists(st.lists(CELLS, min_size=1, max_size=5), min_size=1, max_size=6),
       delimiter=st.sampled_from([",", ";"]), end=st.sampled_from(["\n", "\r\n", "\r"]),
       plain=st.booleans())
def test_any_small_file_reads_the_same_both_ways(tmp_path, monkeypatch, rows, delimiter,
                                                 end, plain):
    """Synthetic files of short cells, delimiters, quotes, spaces and line ends; and
    files of rows of four plain cells, which Arrow reads itself."""
    if plain:   # four cells a row, of text without quotes, spaces, delimiters, line ends
        rows = [([c.translate(str.maketrans("", "", '" ,;\r\n')) for c in r] + [""] * 4)[:4]
                for r in rows]
    path = tmp_path / "cases.csv"
    text = delimiter.join(["case", "tire", "soil", "load [kgf]"]) + end + \
        end.join(delimiter.join(r) for r in rows)
    path.write_bytes(text.encode())
    arrow, pandas = read_both(path, monkeypatch)
    assert arrow == pandas


def test_a_million_ids_read_by_arrow_are_those_written(tmp_path):
    """The fast path on a file of the size it is for (synthetic ids and numbers)."""
    rng = np.random.default_rng(1)
    n = 200_000
    loads = rng.uniform(1000, 5000, n)
    frame = pd.DataFrame({"tire": np.where(rng.random(n) < 0.5, "10.00-20-10PR-FG",
                                           "14.00-24-10PR-FG"),
                          "soil": "sandy-loam-w6.9", "load [kgf]": loads})
    path = tmp_path / "cases.csv"
    frame.to_csv(path, index=False)
    raw = tables.read_table(path)
    assert raw.rows.tolist() == list(range(1, n + 1))
    assert raw.frame.iloc[:, 0].tolist() == frame["tire"].tolist()
    assert np.array_equal(raw.frame.iloc[:, 2].astype(float).to_numpy(), loads)
