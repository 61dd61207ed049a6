"""``terra sweep``: a spec's product, its parts, its dataset (terra.sweep).

Small specs written here; every sweep is checked against ``terra predict`` on the cases
file of the same product, written by the test.
"""

import itertools
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

pq = pytest.importorskip("pyarrow.parquet")

from terra import sweep as sw  # noqa: E402
from terra.cli import main  # noqa: E402
from terra.io.errors import InputError  # noqa: E402

from conftest import KGF, KGF_CM2  # noqa: E402

SPEC = """axes:
  tire: [14.00-24-10PR-FG, {tire: 23.5-25-12PR-Y103, carcass_pressure: 0.6 kgf/cm**2}]
  soil: [volcanic-clay-w98.2, sandy-loam-w12.9]
  inflation_pressure: 0.8:2.0:0.6 kgf/cm**2
  load: [1000 kgf, 2000 kgf]
  slip: 0:1:0.5
fixed:
  law: (1-x)^k
"""


def write(tmp_path, text, name="spec.yaml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def plain(frame):
    return frame.apply(lambda c: c.astype(str) if isinstance(c.dtype, pd.CategoricalDtype)
                       else c)


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    return write(tmp_path_factory.mktemp("sweep"), SPEC)


def test_the_product_is_in_order_first_axis_slowest(spec):
    s = sw.read_spec(spec)
    assert s.shape == (2, 2, 3, 2, 3) and s.cases == 72
    raw = s.part(0, s.cases).raw()
    got = list(zip(raw.frame[0], raw.frame[2], raw.frame[3], raw.frame[4], raw.frame[5]))
    pressures = [0.8 * KGF_CM2, 1.4 * KGF_CM2, 2.0 * KGF_CM2]
    want = list(itertools.product(["14.00-24-10PR-FG", "23.5-25-12PR-Y103"],
                                  ["volcanic-clay-w98.2", "sandy-loam-w12.9"], pressures,
                                  [1000 * KGF, 2000 * KGF], [0.0, 0.5, 1.0]))
    assert len(got) == len(want)
    for a, b in zip(got, want):
        assert a[:2] == b[:2] and np.allclose(a[2:], b[2:], rtol=1e-12)
    headers = [c.header for c in raw.columns]
    assert headers == ["tire", "carcass_pressure [Pa]", "soil", "inflation_pressure [Pa]",
                       "load [N]", "slip [-]", "law"]
    # the tire given as a mapping carries its carcass pressure; the id alone, none
    assert np.isnan(raw.frame[1][0]) and raw.frame[1][36] == pytest.approx(0.6 * KGF_CM2)
    assert raw.rows[0] == 1 and list(s.part(10, 12).raw().rows) == [11, 12]


def test_the_sweep_is_terra_predict_on_its_product(spec, tmp_path):
    s = sw.read_spec(spec)
    raw = s.part(0, s.cases).raw()
    cases = pd.DataFrame({c.header: raw.frame[i] for i, c in enumerate(raw.columns)})
    cases.to_csv(tmp_path / "cases.csv", index=False)
    assert main(["predict", str(tmp_path / "cases.csv"), "-o",
                 str(tmp_path / "predicted.parquet"), "--mobility"]) == 0
    assert main(["sweep", str(spec), "-o", str(tmp_path / "swept.parquet"), "--mobility",
                 "--partition-rows", "25"]) == 0
    a = plain(pd.read_parquet(tmp_path / "predicted.parquet"))
    b = plain(pd.read_parquet(tmp_path / "swept.parquet"))
    pd.testing.assert_frame_equal(a, b)
    assert pq.ParquetFile(tmp_path / "swept.parquet").metadata.num_row_groups == 3
    assert (b["state [-]"] != "").all() and b["sinkage [m]"].notna().any()
    # and as CSV: the same parsed numbers
    assert main(["sweep", str(spec), "-o", str(tmp_path / "swept.csv"),
                 "--partition-rows", "25"]) == 0
    csv = pd.read_csv(tmp_path / "swept.csv")
    np.testing.assert_array_equal(csv["torque [N*m]"], b["torque [N*m]"])


def test_a_dataset_rerun_computes_only_the_missing_parts(spec, tmp_path, capsys):
    folder = tmp_path / "data"
    args = ["sweep", str(spec), "-o", str(folder), "--dataset", "--partition-rows", "20"]
    assert main(args) == 0
    parts = sorted(folder.glob("part-*.parquet"))
    assert [p.name for p in parts] == [f"part-{i:05d}.parquet" for i in range(4)]
    whole = plain(pd.read_parquet(folder))
    assert len(whole) == 72
    capsys.readouterr()
    parts[2].unlink()
    before = {p: p.stat().st_mtime_ns for p in parts if p.exists()}
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "72 cases: 20 computed" in err and "52 in the 3 parts already there" in err, err
    assert all(p.stat().st_mtime_ns == t for p, t in before.items())   # left as they were
    pd.testing.assert_frame_equal(plain(pd.read_parquet(folder)), whole)
    meta = sw.json.loads(pq.read_schema(parts[2]).metadata[b"terra"])
    assert meta["part"] == "part-00002.parquet" and meta["first_case"] == 41
    # another sweep into the same folder: refused, nothing touched
    other = write(tmp_path, SPEC.replace("0:1:0.5", "0:1:0.25"), "other.yaml")
    assert main(["sweep", str(other), "-o", str(folder), "--dataset",
                 "--partition-rows", "20"]) == 2
    assert "holds the parts of another sweep" in capsys.readouterr().err


def test_a_sweep_over_the_limit_is_refused_with_its_size(spec, tmp_path, capsys):
    out = tmp_path / "x.parquet"
    assert main(["sweep", str(spec), "-o", str(out), "--max-cases", "71"]) == 2
    err = capsys.readouterr().err.strip()
    assert "the sweep's size = 72 cases is not allowed; allowed: at most 71 (set " \
           "--max-cases N to allow more)" in err and len(err.splitlines()) == 1, err
    assert main(["sweep", str(spec), "-o", str(out), "--uncertainty", "10",
                 "--max-cases", "700"]) == 2
    assert "72 cases × 10 samples = 720" in capsys.readouterr().err
    assert not out.exists()
    assert sw.MAX_CASES == 20_000_000


@pytest.mark.parametrize("text, words", [
    ("axes:\n  tyre: [14.00-24-10PR-FG]\n", "did you mean 'tire'"),
    ("axes:\n  load: 1000:500:100 kgf\n", "axes: load: '1000:500:100 kgf' is not allowed"),
    ("axes:\n  load: []\n", "axes: load: '[]' is not allowed; allowed: at least one value"),
    ("axes:\n  load: [1000 kgf]\nfixed:\n  load: 2000 kgf\n", "load: given twice"),
    ("axes:\n  tire: all\nfixed:\n  slip: [0, 1]\n", "fixed: slip: '[0, 1]' is not allowed"),
    ("axes: {}\n", "no axes"),
    ("axes:\n  load: [1000 kg]\n", "axes: load: '1000 kg' is not allowed"),
    ("axes:\n  load: [1 kgf]\nsweeps: 2\n", "sweeps: unknown key"),
    ("axes:\n  soil: [volcanic-clay-w98]\n", "did you mean 'volcanic-clay-w98.2'"),
    ("axes:\n  tire: [{tire: 14.00-24-10PR-FG, law: 1-x}]\n", "axes: tire: law: '1-x'"),
    ("[a, b\n", "not valid YAML"),
])
def test_a_bad_spec_is_one_line(tmp_path, capsys, text, words):
    path = write(tmp_path, text)
    assert main(["sweep", str(path), "-o", str(tmp_path / "x.parquet")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and words in err and "Traceback" not in err, err
    with pytest.raises(InputError):
        sw.read_spec(path)


def test_a_range_is_text_in_yaml_not_base_60(tmp_path):
    # YAML 1.1 reads 0:1:0.25 as 60.25 (base 60): terra's YAML does not
    s = sw.read_spec(write(tmp_path, "axes:\n  slip: 0:1:0.25\n  tire: [14.00-24-10PR-FG]\n"
                                     "  soil: [volcanic-clay-w98.2]\n"))
    np.testing.assert_allclose(s.axes[0].values[0], [0, 0.25, 0.5, 0.75, 1.0])


def test_the_example_spec_runs(tmp_path):
    example = Path(__file__).resolve().parents[1] / "examples" / "sweep.yaml"
    assert sw.read_spec(example).cases == 800
