"""Parquet in and out of ``terra predict`` (terra.parquet_files, terra.io.tables).

The bundled example cases, and small synthetic cases files (labelled so) written here as
CSV and as Parquet; the Parquet output is read back with pandas and with DuckDB and
compared with the CSV output of the same run, cell by parsed cell.
"""

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

from terra.cli import main  # noqa: E402
from terra.parquet_files import options, unit_of  # noqa: E402
from terra import partitioned  # noqa: E402

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
CASES = EXAMPLES / "cases.csv"
RUN = ["--models", "all", "--uncertainty", "16", "--seed", "7", "--mobility"]


def predict(*args):
    assert main(["predict", *map(str, args)]) in (0, 1)


def same_cells(csv, other):
    """Every column of ``other`` equals the CSV's: numbers exactly, text as text."""
    for name in other.columns:
        a, b = csv[name], other[name]
        if pd.api.types.is_numeric_dtype(b.dtype):
            np.testing.assert_array_equal(a.to_numpy(float), b.to_numpy(float), err_msg=name)
        else:   # CSV reads an empty cell as NaN, Parquet keeps ""
            assert a.astype(object).where(a.notna(), "").astype(str).tolist() == \
                b.astype(object).where(b.notna(), "").astype(str).tolist(), name


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("parquet")
    predict(CASES, "-o", folder / "out.csv", "--units", "paper", *RUN)
    predict(CASES, "-o", folder / "out.parquet", "--units", "paper", *RUN)
    return folder


def test_the_parquet_output_has_the_csvs_numbers_read_by_pandas_and_duckdb(outputs):
    duckdb = pytest.importorskip("duckdb")
    csv = pd.read_csv(outputs / "out.csv")
    frame = pd.read_parquet(outputs / "out.parquet")
    assert len(frame) == len(csv) == 3
    # the inputs the cases file names, then every result column, in the CSV's order (k,
    # the law's exponent as used, is an input column of the CSV and a result here)
    named = ["case", "tire", "soil", "inflation_pressure [kgf/cm**2]", "load [kgf]",
             "slip [-]", "cone_index [kgf/cm**2]", "section_height [cm]",
             "required_pull [kgf]", "maximum_slip [-]", "law [-]"]
    assert list(frame.columns[:len(named)]) == named
    results = list(csv.columns[list(csv.columns).index("estimated_inputs [-]"):])
    assert [c for c in frame.columns[len(named):] if c != "k [-]"] == results
    assert "k [-]" in frame.columns and "k [-]" in csv.columns
    same_cells(csv, frame)
    with duckdb.connect() as db:
        ducked = db.execute(f"SELECT * FROM read_parquet('{outputs / 'out.parquet'}')").df()
    same_cells(csv, ducked)
    assert frame["sinkage [cm]"].notna().all() and (frame["sinkage [cm]"] > 0).all()


def test_each_field_keeps_its_unit_text_is_dictionary_encoded_and_the_run_is_recorded(
        outputs):
    schema = pq.read_schema(outputs / "out.parquet")
    for field in schema:
        assert field.metadata[b"unit"].decode() == unit_of(field.name), field.name
    assert schema.field("torque [kgf*m]").metadata == {b"unit": b"kgf*m"}
    assert pa.types.is_dictionary(schema.field("tire").type)
    assert pa.types.is_dictionary(schema.field("warnings [-]").type)
    run = options(schema)
    assert run["units"] == "paper" and run["seed"] == 7 and run["mobility"] is True
    assert run["uncertainty_samples"] == 16 and "wismer-luth" in run["models"]
    assert run["terra"] and run["cases"] == "cases.csv"
    assert json.loads(schema.metadata[b"terra"]) == run


def test_a_parquet_output_reads_back_as_a_cases_file(outputs, tmp_path):
    predict(outputs / "out.parquet", "-o", tmp_path / "again.parquet", "--units", "paper",
            *RUN)
    first = pd.read_parquet(outputs / "out.parquet")
    again = pd.read_parquet(tmp_path / "again.parquet")
    # the same results; only what counts as estimated differs (the output names the
    # demand it used, so the second run reads it as given)
    first, again = (plain(f.drop(columns=["estimated_inputs [-]"])) for f in (first, again))
    pd.testing.assert_frame_equal(first, again)


def plain(frame):
    """``frame`` with its categorical (dictionary-encoded) columns as text: a dictionary
    holds the labels of its file or row group, so its categories differ between files."""
    return frame.apply(lambda c: c.astype(str) if isinstance(c.dtype, pd.CategoricalDtype)
                       else c)


def synthetic_cases(n):
    """Synthetic cases: Table 1 tires and Table 2 soils at varied loads and pressures."""
    rng = np.random.default_rng(21)
    from terra.io.paper import soil_ids, tire_ids
    return pd.DataFrame({
        "case": [f"synthetic {i}" for i in range(n)],
        "tire": rng.choice(tire_ids(), n), "soil": rng.choice(soil_ids(), n),
        "load [kgf]": rng.uniform(500, 3000, n).round(1),
        "inflation_pressure [kgf/cm**2]": rng.uniform(0.8, 3.0, n).round(2),
        "slip [-]": rng.uniform(0, 1, n).round(3)})


def test_a_parquet_cases_file_is_the_csv_one(tmp_path):
    cases = synthetic_cases(40)
    cases.to_csv(tmp_path / "cases.csv", index=False)
    pq.write_table(pa.Table.from_pandas(cases, preserve_index=False), tmp_path / "cases.parquet")
    predict(tmp_path / "cases.csv", "-o", tmp_path / "from-csv.csv")
    predict(tmp_path / "cases.parquet", "-o", tmp_path / "from-parquet.csv")
    a, b = (pd.read_csv(tmp_path / n) for n in ("from-csv.csv", "from-parquet.csv"))
    pd.testing.assert_frame_equal(a, b)


def test_a_bad_parquet_row_is_named_by_its_position_and_a_unit_may_be_metadata(tmp_path,
                                                                               capsys):
    table = pa.table({"tire": ["14.00-24-10PR-FG"] * 3, "soil": ["volcanic-clay-w98.2"] * 3,
                      "load": pa.array([1000.0, -5.0, 1200.0])})
    # "load" named bare, its unit in the field's metadata
    schema = table.schema.set(2, table.schema.field("load").with_metadata({b"unit": b"kgf"}))
    pq.write_table(table.cast(schema), tmp_path / "cases.parquet")
    assert main(["predict", str(tmp_path / "cases.parquet"), "-o",
                 str(tmp_path / "out.csv")]) == 1
    err = capsys.readouterr().err
    assert "row 2: load [kgf]: '-5' is not allowed; allowed: > 0 kgf" in err, err
    out = pd.read_csv(tmp_path / "out.csv")
    assert out["load [N]"][0] == pytest.approx(1000 * 9.80665)


@pytest.mark.parametrize("content, words", [
    (b"tire,soil\n", "this is not a Parquet file"),
    (b"PAR1" + b"\0" * 20, "not readable as Parquet"),
])
def test_a_file_that_is_not_parquet_is_one_line(tmp_path, capsys, content, words):
    path = tmp_path / "cases.parquet"
    path.write_bytes(content)
    assert main(["predict", str(path), "-o", str(tmp_path / "out.parquet")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "Traceback" not in err, err
    assert not (tmp_path / "out.parquet").exists()


def test_parts_write_one_schema_and_the_one_pass_table(tmp_path):
    cases = synthetic_cases(23)
    cases.loc[5, "load [kgf]"] = -1.0          # a refused row in one part
    cases.to_csv(tmp_path / "cases.csv", index=False)
    predict(tmp_path / "cases.csv", "-o", tmp_path / "whole.parquet", "--mobility")
    summary = partitioned.predict_file(
        tmp_path / "cases.csv", tmp_path / "parts.parquet",
        partitioned.Options(str(tmp_path / "cases.csv"), mobility=True, parquet=True,
                            csv=False), rows=5,
        metadata=options(pq.read_schema(tmp_path / "whole.parquet")))
    assert summary.parts == 5 and summary.errors == 1
    whole, parts = (pq.read_table(tmp_path / n) for n in ("whole.parquet", "parts.parquet"))
    assert parts.schema.equals(whole.schema, check_metadata=True)
    assert pq.ParquetFile(tmp_path / "parts.parquet").metadata.num_row_groups == 5
    pd.testing.assert_frame_equal(plain(parts.to_pandas()), plain(whole.to_pandas()))


def test_compression_is_the_one_asked_for_and_only_for_parquet(tmp_path, capsys):
    predict(CASES, "-o", tmp_path / "z.parquet", "--compression", "zstd")
    meta = pq.ParquetFile(tmp_path / "z.parquet").metadata
    assert meta.row_group(0).column(0).compression == "ZSTD"
    assert main(["predict", str(CASES), "-o", str(tmp_path / "z.csv"), "--compression",
                 "zstd"]) == 2
    assert "--compression is not allowed with a .csv output" in capsys.readouterr().err
