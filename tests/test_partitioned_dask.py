"""``terra predict --scheduler``: real ``dask scheduler`` and ``dask worker`` processes.

The cluster (a scheduler and two single-threaded workers on 127.0.0.1) is the session's
(conftest's ``dask_cluster``), shared with test_batch_remote.py, and always stopped. Each result is compared with the local one-pass run
of the same synthetic cases file, byte for byte.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed", reason="terra predict --scheduler needs dask[distributed]")

from conftest import random_cases_file  # noqa: E402
from terra.cli import main  # noqa: E402

TERRA = [sys.executable, "-m", "terra.cli"]

pytestmark = [pytest.mark.cluster, pytest.mark.slow, pytest.mark.xdist_group("dask")]


@pytest.fixture(scope="module")
def cluster(dask_cluster):
    return dask_cluster


def _cases(path, n, seed=7, bad_every=0):
    return random_cases_file(path, n, seed, bad_every)


def _run(args, timeout=600):
    done = subprocess.run([*TERRA, "predict", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout)
    return done.returncode, [ln for ln in done.stderr.splitlines() if ln.startswith("row ")], \
        done.stderr


def test_100000_rows_through_the_cluster_are_the_local_bytes(cluster, tmp_path):
    cases = _cases(tmp_path / "cases.csv", 100_000, bad_every=9_973)
    local = _run([cases, "-o", tmp_path / "local.csv"])
    remote = _run([cases, "-o", tmp_path / "dask.csv", "--scheduler", cluster.address,
                   "--partition-rows", "20000"])
    assert remote[0] == local[0] == 1, remote[2]
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()
    assert remote[1] == local[1] and len(local[1]) == 11        # rows 1, 9974, ... in order
    assert "2 workers, 2 threads, 20,000 rows a part" in remote[2]
    assert "Traceback" not in remote[2]


def test_uncertainty_and_mobility_through_the_cluster_are_the_local_result(cluster, tmp_path):
    # a required pull in the last part only: every part shows the column (0 by default)
    import pandas as pd

    cases = _cases(tmp_path / "cases.csv", 120, seed=5, bad_every=50)
    frame = pd.read_csv(cases)
    frame["required_pull [kgf]"] = [""] * 90 + [str(100 * i) for i in range(30)]
    frame.to_csv(cases, index=False)
    common = ["--uncertainty", "40", "--seed", "1977", "--mobility", "--units", "paper"]
    local = _run([cases, "-o", tmp_path / "local.csv", *common])
    remote = _run([cases, "-o", tmp_path / "dask.csv", "--scheduler", cluster.address,
                   "--partition-rows", "30", *common])
    assert remote[0] == local[0] == 1, remote[2]
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()
    assert remote[1] == local[1] and len(local[1]) == 3
    header = (tmp_path / "dask.csv").read_text().splitlines()[0]
    assert "minimum_cone_index_self_propelled p95 [kgf/cm**2]" in header
    assert "sinkage p95 [cm]" in header
    # Parquet from the workers' parts: one schema, the local CSV's numbers
    parquet = _run([cases, "-o", tmp_path / "dask.parquet", "--scheduler", cluster.address,
                    "--partition-rows", "30", *common])
    assert parquet[0] == 1 and parquet[1] == local[1], parquet[2]
    import pyarrow.parquet as pq
    assert pq.ParquetFile(tmp_path / "dask.parquet").metadata.num_row_groups == 4
    table, csv = pd.read_parquet(tmp_path / "dask.parquet"), pd.read_csv(tmp_path / "local.csv")
    for name in table.columns:
        if pd.api.types.is_numeric_dtype(table[name].dtype):
            np.testing.assert_array_equal(table[name].to_numpy(float),
                                          csv[name].to_numpy(float), err_msg=name)
        else:
            assert table[name].astype(str).tolist() == csv[name].astype(object).where(
                csv[name].notna(), "").astype(str).tolist(), name


def test_a_scheduler_that_does_not_answer_is_one_line(capsys, tmp_path, monkeypatch):
    from terra import cluster as terra_cluster

    monkeypatch.setattr(terra_cluster, "CONNECT_TIMEOUT", 2.0)
    cases = _cases(tmp_path / "cases.csv", 5)
    code = main(["predict", str(cases), "-o", str(tmp_path / "o.csv"),
                 "--scheduler", "tcp://127.0.0.1:9"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("terra predict: error: --scheduler tcp://127.0.0.1:9: no Dask "
                          "scheduler answered within 2 s"), err
    assert "Traceback" not in err and not (tmp_path / "o.csv").exists()


def test_predict_without_a_scheduler_starts_no_dask(tmp_path):
    # pint imports dask.base when Dask is installed (its array support); terra itself
    # imports neither dask's schedulers nor distributed without --scheduler (terra.cluster
    # may be loaded: it imports distributed only when a client is made)
    cases = _cases(tmp_path / "cases.csv", 5)
    code = ("import sys; from terra.cli import main; "
            f"main(['predict', {str(cases)!r}, '-o', {str(tmp_path / 'o.csv')!r}, "
            "'--partition-rows', '2']); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'distributed' or "
            "m in ('dask.dataframe', 'dask.distributed')))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.stdout.strip() == "[]", done.stderr


def test_a_local_cluster_gives_the_local_bytes(tmp_path):
    cases = _cases(tmp_path / "cases.csv", 3_000, seed=11, bad_every=1_000)
    local = _run([cases, "-o", tmp_path / "local.csv"])
    remote = _run([cases, "-o", tmp_path / "dask.csv", "--scheduler", "local",
                   "--partition-rows", "700"])
    assert remote[0] == local[0] == 1, remote[2]
    assert (tmp_path / "dask.csv").read_bytes() == (tmp_path / "local.csv").read_bytes()
    assert remote[1] == local[1] and len(local[1]) == 3
    assert "terra: predicting on a local cluster" in remote[2]
    assert "Warning" not in remote[2] and "Traceback" not in remote[2], remote[2]


def test_a_sweep_dataset_through_the_cluster_is_the_local_one(cluster, tmp_path):
    import pandas as pd

    spec = Path(__file__).resolve().parents[1] / "examples" / "sweep.yaml"
    common = ["--dataset", "--partition-rows", "150", "--mobility"]
    local = subprocess.run([*TERRA, "sweep", str(spec), "-o", str(tmp_path / "local"),
                            *common], capture_output=True, text=True, timeout=600)
    remote = subprocess.run([*TERRA, "sweep", str(spec), "-o", str(tmp_path / "dask"),
                             "--scheduler", cluster.address, *common], capture_output=True,
                            text=True, timeout=600)
    assert local.returncode == remote.returncode == 0, remote.stderr
    names = sorted(p.name for p in (tmp_path / "dask").glob("part-*.parquet"))
    assert names == sorted(p.name for p in (tmp_path / "local").glob("part-*.parquet"))
    assert len(names) == 6 and "800 cases: 800 computed" in remote.stderr
    a, b = (pd.read_parquet(tmp_path / n) for n in ("local", "dask"))
    a, b = (f.apply(lambda c: c.astype(str) if isinstance(c.dtype, pd.CategoricalDtype)
                    else c) for f in (a, b))
    pd.testing.assert_frame_equal(a, b)
