"""Uncertainty propagation: declared ranges, percentiles, state probabilities, seeds, and
the sample count's limit with memory bounded up to it."""

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose
from scipy import stats

from support import peak_memory
from terra import uncertainty as U
from terra.cli import main
from terra.io import paper, parameters
from terra.io.parameters import MAX_SAMPLES
from terra.io.cases import (model_arguments, predict_case, predict_table, read_cases,
                            replaced, resolve_case)
from terra.units import KGF, KGF_CM2

CASE = {"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
        "inflation_pressure": "1.2 kgf/cm**2"}


def test_every_estimate_and_assumption_has_a_declared_range():
    declared = U.declared_ranges()
    covered = {"deflection_offset": "deflection", "deflection_coefficient": "deflection",
               "deflection_exponent": "deflection",
               "hysteresis": "rigid_rolling_resistance_coefficient"}
    for quantity in paper.estimates()["quantity"].unique():
        assert covered.get(quantity, quantity) in declared, quantity
    for name in ("k", "law", "q"):
        assert name in declared
    for spec in declared.values():
        assert spec.source in ("assumption", "literature", "regression")
        assert len(spec.reasoning) > 40, spec.quantity
        if spec.distribution in ("uniform", "triangular"):
            assert spec.low < spec.high, spec.quantity
    k_cm = declared["shear_modulus"]
    assert_allclose((k_cm.low, k_cm.high), (0.005, 0.03))           # 0.5–3 cm in SI


def test_user_values_are_certain_unless_the_case_gives_a_range():
    given = resolve_case(dict(CASE, shear_modulus="2 cm", law="1-x^k", k=1.5))
    active = {n for n, on in U.case_ranges(given).active.items() if on[0]}
    assert {"shear_modulus", "law", "k"}.isdisjoint(active)
    ranged = resolve_case(dict(CASE, shear_modulus="2 cm", shear_modulus_low="1 cm",
                               shear_modulus_high="2.5 cm"))
    r = U.case_ranges(ranged)
    assert r.active["shear_modulus"][0] and r.origin["shear_modulus"][0] == "user"
    assert r.distribution["shear_modulus"][0] == "uniform"
    assert_allclose((r.low["shear_modulus"][0], r.high["shear_modulus"][0]), (0.01, 0.025))


def test_q_from_the_cone_index_carries_the_fit_scatter():
    from terra.fig20 import fig20_fit

    table = resolve_case({"tire": "14.00-24-10PR-FG", "cone_index": "3.5 kgf/cm**2",
                          "adhesion": "0.04 kgf/cm**2", "friction_angle": "29 deg",
                          "shear_modulus": "1.5 cm"})
    r = U.case_ranges(table)
    assert r.active["q"][0] and r.distribution["q"][0] == "student-t"
    # standard deviation: the OLS prediction error of Table 2's 8 soils at CI = 3.5
    t = paper.table2()
    fit = stats.linregress(t["cone_index"], t["q"])
    e = t["q"] - (fit.slope * t["cone_index"] + fit.intercept)
    s = np.sqrt((e ** 2).sum() / 6)
    sxx = ((t["cone_index"] - t["cone_index"].mean()) ** 2).sum()
    sd = s * np.sqrt(1 + 1 / 8 + (3.5 - t["cone_index"].mean()) ** 2 / sxx)
    assert_allclose(r.low["q"][0] / KGF_CM2, sd, rtol=1e-12)
    assert r.high["q"][0] == 6                               # n − 2 degrees of freedom
    assert_allclose(fig20_fit().prediction_stderr(3.5), sd, rtol=1e-12)
    p = U.propagate(table, n=4000, seed=5)
    assert "q" in p.names
    # the band of q itself: Student's t quantiles, wider than a normal's
    q0 = table.values["q"][0] / KGF_CM2
    u = np.array([[0.05], [0.95]])
    got = U._quantile("q", u.T, np.array(["student-t"]), r.low["q"], r.mode["q"], r.high["q"])
    assert_allclose(got[0] / KGF_CM2, q0 + sd * stats.t.ppf([0.05, 0.95], 6), rtol=1e-12)


def test_a_sample_outside_the_model_is_left_out_not_fatal():
    """A given a1 that puts δ near the radius: some p0 samples take δ past it. Those
    samples are left out and counted; the run goes on."""
    case = dict(CASE, deflection_coefficient="0.039 cm*(kgf/cm**2)/kgf",
                deflection_offset="0 cm", deflection_exponent=1.0)
    table = resolve_case(case)
    r = predict_case(case)
    assert 0.5 * 1.326 * 0.75 < r.deflection < 0.5 * 1.326          # valid at the nominal p0
    p = U.propagate(table, n=1000, seed=1)
    assert 0 < p.excluded[0] < 1
    assert_allclose(sum(p.probabilities[s][0] for s in p.probabilities), 1.0, rtol=1e-12)


def test_same_seed_same_numbers_other_seed_other_numbers():
    table = resolve_case(CASE)
    a, b, c = (U.propagate(table, n=500, seed=s) for s in (11, 11, 12))
    for name in U.OUTPUTS:
        np.testing.assert_array_equal(a.percentiles[name], b.percentiles[name])
    assert not np.array_equal(a.percentiles["sinkage"], c.percentiles["sinkage"])
    assert a.seed == 11


def test_percentiles_are_the_quantiles_of_the_one_uncertain_input():
    """Only K uncertain (everything else given): towed sinkage does not depend on K, and
    the pull at 100 % slip falls with K, so its 5th percentile is the pull at K's 95th
    percentile of the triangular 0.5–1.5–3 cm (sampling error of 4,000 LHS draws ≪ 0.5 %)."""
    case = dict(CASE, carcass_pressure="0.5 kgf/cm**2", law="1-x^k", k=1.5, deflection="7 cm",
                rigid_rolling_resistance_coefficient=0.03, slip=1.0)
    table = resolve_case(case)
    r = U.case_ranges(table)
    assert [n for n in r.names if r.active[n][0]] == ["shear_modulus"]
    p = U.propagate(table, n=4000, seed=3)
    dist = stats.triang((1.5 - 0.5) / (3.0 - 0.5), loc=0.5, scale=2.5)      # cm
    pulls = {q: predict_case(dict(case, shear_modulus=f"{dist.ppf(q):.12g} cm")).drawbar_pull
             for q in (0.05, 0.5, 0.95)}
    assert pulls[0.95] < pulls[0.5] < pulls[0.05]
    assert_allclose(p.percentiles["drawbar_pull"][0], [pulls[0.95], pulls[0.5], pulls[0.05]],
                    rtol=5e-3)
    assert p.probabilities["elastic"][0] == 1.0


def test_near_the_immobilised_limit_the_probabilities_are_between_0_and_1():
    nominal = predict_case(CASE)
    table = resolve_case(dict(CASE, load=f"{nominal.load_capacity / KGF:.6g} kgf"))
    p = U.propagate(table, n=2000, seed=2)
    stuck = p.probabilities["immobilised"][0]
    assert 0.05 < stuck < 0.95
    assert_allclose(sum(p.probabilities[s][0] for s in p.probabilities), 1.0, rtol=1e-12)
    # the percentiles are over the samples that carry the load
    assert np.isfinite(p.percentiles["sinkage"][0]).all()


@pytest.mark.filterwarnings("error")
def test_a_case_immobilised_in_every_sample_has_empty_percentiles_and_no_warning():
    # the only case of its chunk: no case with a value to take percentiles of
    nominal = predict_case(CASE)
    table = resolve_case(dict(CASE, load=f"{3 * nominal.load_capacity / KGF:.6g} kgf"))
    p = U.propagate(table, n=200, seed=3)
    assert p.probabilities["immobilised"][0] == 1.0
    assert p.percentiles["sinkage"].shape == (1, 3)
    assert np.isnan(p.percentiles["sinkage"]).all()


def test_percentiles_bracket_the_point_prediction_where_the_state_is_certain():
    cases = pd.DataFrame([dict(CASE), dict(CASE, slip=0.5), dict(CASE, slip=1.0)])
    from terra.io.cases import resolve
    from terra.io.tables import RawTable, parse_headers

    columns = parse_headers(list(cases.columns), "cases")
    table = resolve(RawTable(cases.astype(object), columns, np.arange(1, 4)))
    point = predict_table(table)
    p = U.propagate(table, n=2000, seed=9)
    for i in range(3):
        certain = max(p.probabilities[s][i] for s in p.probabilities) == 1.0
        assert certain, i
        for name in U.OUTPUTS:
            lo, _, hi = p.percentiles[name][i]
            value = getattr(point, name)[i]
            assert lo - 1e-9 * abs(value) <= value <= hi + 1e-9 * abs(value), (i, name)


def _write(tmp_path, rows):
    path = tmp_path / "cases.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_predict_uncertainty_columns(tmp_path, capsys):
    src = _write(tmp_path, [{"tire": CASE["tire"], "soil": CASE["soil"],
                             "inflation_pressure [kgf/cm**2]": 1.2},
                            {"tire": CASE["tire"], "soil": CASE["soil"], "load [kgf]": -1}])
    out = tmp_path / "out.csv"
    code = main(["predict", str(src), "-o", str(out), "--uncertainty", "300", "--seed", "4",
                 "--units", "paper"])
    assert code == 1                                   # row 2 refused, row 1 computed
    assert "seed 4" in capsys.readouterr().err
    frame = pd.read_csv(out)
    for name, unit in (("sinkage", "cm"), ("rolling_resistance", "kgf"),
                       ("drawbar_pull", "kgf"), ("torque", "kgf*m")):
        for p in ("p05", "p50", "p95"):
            assert f"{name} {p} [{unit}]" in frame.columns
    probabilities = [f"probability_{s} [-]" for s in ("rigid", "elastic", "firm", "immobilised")]
    assert_allclose(frame.loc[0, probabilities].sum(), 1.0, rtol=1e-12)
    assert frame[probabilities].iloc[1].isna().all()
    assert frame.loc[0, "uncertainty_seed [-]"] == 4
    assert frame.loc[0, "uncertainty_samples [-]"] == 300
    again = tmp_path / "again.csv"
    main(["predict", str(src), "-o", str(again), "--uncertainty", "300", "--seed", "4",
          "--units", "paper"])
    pd.testing.assert_frame_equal(frame, pd.read_csv(again))


@pytest.mark.parametrize("n", ["0", "-5"])
def test_predict_uncertainty_needs_a_positive_sample_count(tmp_path, capsys, n):
    src = _write(tmp_path, [{"tire": CASE["tire"], "soil": CASE["soil"]}])
    out = tmp_path / "out.csv"
    assert main(["predict", str(src), "-o", str(out), "--uncertainty", n]) == 2
    err = capsys.readouterr().err
    assert f"--uncertainty = {n}" in err and "allowed" in err and "Traceback" not in err
    assert not out.exists()


def test_a_range_needs_both_ends_and_low_below_high(tmp_path, capsys):
    src = _write(tmp_path, [{"tire": CASE["tire"], "soil": CASE["soil"],
                             "shear_modulus_low [cm]": 2, "shear_modulus_high [cm]": 1},
                            {"tire": CASE["tire"], "soil": CASE["soil"],
                             "shear_modulus_low [cm]": 1},
                            {"tire": CASE["tire"], "soil": CASE["soil"]}])
    out = tmp_path / "out.csv"
    assert main(["predict", str(src), "-o", str(out), "--uncertainty", "50"]) == 1
    err = capsys.readouterr().err
    assert "row 1: shear_modulus_high [cm]: '1.0' is not allowed; allowed: > shear_modulus_low" in err
    assert "row 2: shear_modulus_high [cm]: missing; allowed: both shear_modulus_low and" in err
    frame = pd.read_csv(out)
    assert frame["state [-]"].isna().tolist() == [True, True, False]


@pytest.mark.parametrize("argv", [["--uncertainty", "10", "--seed", "-1"], ["--seed", "3"]])
def test_a_seed_needs_uncertainty_and_a_non_negative_value(tmp_path, capsys, argv):
    src = _write(tmp_path, [{"tire": CASE["tire"], "soil": CASE["soil"]}])
    out = tmp_path / "out.csv"
    assert main(["predict", str(src), "-o", str(out), *argv]) == 2
    err = capsys.readouterr().err
    assert "--seed = " in err and "allowed: an integer 0 to 4294967295" in err
    assert not out.exists()


# --- the sample count: one rule, and memory bounded up to its limit -------------------


@pytest.mark.parametrize("n", [MAX_SAMPLES + 1, 10**8, 10**9])
@pytest.mark.parametrize("parts", [(), ("--partition-rows", "1")])
def test_more_samples_than_the_limit_are_refused_before_anything_is_computed(
        tmp_path, capsys, n, parts):
    src = _write(tmp_path, [{"tire": CASE["tire"], "soil": CASE["soil"]}])
    out = tmp_path / "out.csv"
    out.write_bytes(b"an earlier output\n")
    assert main(["predict", str(src), "-o", str(out), "--uncertainty", str(n), *parts]) == 2
    assert capsys.readouterr().err == (
        f"terra predict: error: --uncertainty = {n} is not allowed; allowed: a number of "
        "samples from 1 to 1,000,000 (e.g. 1000): a case's samples are computed together, "
        "for exact percentiles\n")
    assert out.read_bytes() == b"an earlier output\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cases.csv", "out.csv"]


@pytest.mark.parametrize("n", [0, -1, U.MAX_SAMPLES + 1, 2.5, True, "100", None])
def test_the_library_refuses_the_same_counts(n):
    table = resolve_case(CASE)
    with pytest.raises(ValueError, match=r"^samples = .* is not allowed; allowed: a number of "
                                         r"samples from 1 to 1,000,000"):
        U.propagate(table, n=n, seed=1)
    arguments = model_arguments(table)
    with pytest.raises(ValueError, match=r"^samples = "):
        U.propagate_arguments(arguments, U.case_ranges(table), n, 1)
    assert U.check_samples(MAX_SAMPLES) == MAX_SAMPLES == U.CHUNK


def _cases(tmp_path, loads):
    path = tmp_path / f"cases{len(loads)}.csv"
    path.write_text("tire,soil,load [kgf]\n" + "".join(
        f"{CASE['tire']},{CASE['soil']},{load}\n" for load in loads))
    return read_cases(path)


@pytest.mark.slow
def test_memory_is_bounded_by_the_chunk_not_the_cases_or_the_samples(monkeypatch, tmp_path):
    # At small scale: chunks of 2,000 pairs, and N up to that limit. 20 cases of 2,000
    # samples run a case at a time and take about what one case takes; computed at once
    # (a chunk of 40,000 pairs) they take far more. The numbers are the same either way.
    table = _cases(tmp_path, [2000 + 50 * i for i in range(20)])
    one = _cases(tmp_path, [2000])
    U.propagate(one, n=50, seed=3)                     # warm: one-off allocations
    monkeypatch.setattr(U, "CHUNK", 2_000)
    monkeypatch.setattr(parameters, "MAX_SAMPLES", 2_000)
    single = peak_memory(lambda: U.propagate(one, n=2_000, seed=3))
    held = {}
    chunked = peak_memory(lambda: held.setdefault("p", U.propagate(table, n=2_000, seed=3)))
    with pytest.raises(ValueError, match="from 1 to 2,000"):
        U.propagate(one, n=2_001, seed=3)
    monkeypatch.setattr(U, "CHUNK", 40_000)
    whole = peak_memory(lambda: held.setdefault("w", U.propagate(table, n=2_000, seed=3)))
    assert chunked < 1.5 * single, (chunked, single)
    assert chunked < whole / 5, (chunked, whole)
    for name in U.OUTPUTS:
        assert_allclose(held["p"].percentiles[name], held["w"].percentiles[name], rtol=1e-12)
    assert np.ptp(held["p"].percentiles["sinkage"][:, 1]) > 0   # 40 different cases


def test_a_sweep_of_many_points_runs_in_chunks_with_the_same_numbers(monkeypatch):
    table = resolve_case(CASE)
    load = float(model_arguments(table)[2][0])         # a load sweep of 30 points
    arguments = replaced(model_arguments(table), load=np.linspace(0.5, 1.5, 30) * load)
    ranges = U.case_ranges(table).repeat(30)
    whole = U.propagate_arguments(arguments, ranges, 500, 9)
    monkeypatch.setattr(U, "CHUNK", 2_000)              # 4 points a chunk
    chunked = U.propagate_arguments(arguments, ranges, 500, 9)
    for name in U.OUTPUTS:
        assert_allclose(chunked.percentiles[name], whole.percentiles[name], rtol=1e-12)
    for state in chunked.probabilities:
        assert_allclose(chunked.probabilities[state], whole.probabilities[state], rtol=1e-12)
    assert_allclose(chunked.excluded, whole.excluded)
    assert chunked.names == whole.names and chunked.percentiles["sinkage"].shape == (30, 3)
