"""What a user sees is unchanged by a move of code: outputs compared, parsed, with files made
before the layout of issue 17 (``tests/data``).

``examples_predict_models_uncertainty_seed1.csv`` is ``terra predict examples/cases.csv
--models all --uncertainty 500 --seed 1``; ``reports_summary_before.csv`` the
``summary.csv`` of ``terra reports --no-pdf`` (all 105 reports). Values are compared
parsed, not as bytes, so that a faster writer may spell a float differently.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from terra.batch import build
from terra.cli import main
from terra.reports import build as reports

DATA = Path(__file__).parent / "data"
EXAMPLES = Path(__file__).parents[1] / "examples" / "cases.csv"
#: One Table 1 × Table 2 report in each state, from the recorded build.
REPORT_KEYS = ("10.00-20-10PR-FG__sandy-loam-w6.9", "18-20-10PR-FG__sandy-loam-w6.9",
               "14.00-24-12PR-Y67A__volcanic-clay-w101.7",
               "10.00-20-10PR-FG__volcanic-clay-w75.5")


def assert_same_values(got, expected, where):
    """Same columns in the same order; numbers equal to 1e-12 relative, NaN where NaN;
    text equal."""
    assert list(got.columns) == list(expected.columns), where
    assert len(got) == len(expected), where
    for name in expected.columns:
        a, b = got[name], expected[name]
        if pd.api.types.is_numeric_dtype(b) and pd.api.types.is_numeric_dtype(a):
            np.testing.assert_allclose(a.to_numpy(float), b.to_numpy(float), rtol=1e-12,
                                       atol=0, equal_nan=True, err_msg=f"{where}: {name}")
        else:
            assert a.fillna("").astype(str).tolist() == b.fillna("").astype(str).tolist(), \
                f"{where}: {name}"


def test_predict_with_models_and_uncertainty_is_unchanged(tmp_path, capsys):
    out = tmp_path / "out.csv"
    code = main(["predict", str(EXAMPLES), "-o", str(out), "--models", "all",
                 "--uncertainty", "500", "--seed", "1"])
    assert code == 0, capsys.readouterr().err
    expected = pd.read_csv(DATA / "examples_predict_models_uncertainty_seed1.csv")
    got = pd.read_csv(out)
    assert got["probability_elastic [-]"].notna().all()          # the bands were computed
    assert_same_values(got, expected, "terra predict")


def test_the_comparison_sees_a_changed_value():
    expected = pd.read_csv(DATA / "examples_predict_models_uncertainty_seed1.csv")
    changed = expected.copy()
    changed.loc[1, "sinkage p95 [m]"] *= 1 + 1e-9
    with pytest.raises(AssertionError, match="sinkage p95"):
        assert_same_values(changed, expected, "synthetic change")


@pytest.mark.slow
def test_a_report_in_each_state_has_the_recorded_numbers(tmp_path):
    jobs = [j for j in reports.default_jobs() if j.key in REPORT_KEYS]
    result = build(jobs, tmp_path / "reports", n_jobs=2, pdf=False, progress=False)
    assert [j.status for j in result.jobs] == ["built"] * len(REPORT_KEYS)
    recorded = pd.read_csv(DATA / "reports_summary_before.csv").set_index("key")
    got = pd.read_csv(tmp_path / "reports" / "summary.csv").set_index("key")
    expected = recorded.loc[list(got.index), [c for c in recorded.columns if c in got.columns]]
    assert set(expected["state"]) == {"rigid", "elastic", "firm", "immobilised"}
    expected = expected.dropna(axis=1, how="all").reset_index()
    got = got[[c for c in expected.columns if c != "key"]].reset_index()
    assert_same_values(got, expected, "summary.csv")
