"""Tests of terra.calibration.

Every measurement in this file is SYNTHETIC: generated here by terra itself (or by eq. 14)
from known constants, with seeded noise, to check that the fit gives those constants
back. None of it is, or stands for, a real measurement.
"""

import argparse

import numpy as np
import pandas as pd
import pytest
import yaml
from numpy.testing import assert_allclose

from terra.analysis import calibration, validation
from terra.io import cases, paper
from terra.analysis.calibration import CalibrationError, apply_overrides, calibrate, load_overrides

KGF, CM, KGF_CM2 = 9.80665, 0.01, 98066.5
TIRES = ["10.00-20-10PR-FG", "13.5-20-10PR-FG", "18-20-10PR-FG", "14.00-24-12PR-Y67A",
         "17.5-25-12PR-Y67A", "64x31-25-12PR-G29"]
SOILS = paper.soil_ids()


def synthetic_tests(tmp_path, true, quantities=tuple(validation.QUANTITIES), noise=0.01,
                    seed=0, tires=TIRES, soils=SOILS, name="synthetic.csv"):
    """A measured-data CSV of SYNTHETIC tests: terra's predictions with ``true`` constants."""
    rng = np.random.default_rng(seed)
    rows = []
    for tire in tires:
        for soil in soils:
            case = {"tire": tire, "soil": soil, **true}
            towed = cases.predict_case(case)
            driven = cases.predict_case(dict(case, slip=1.0))
            if towed.state == "immobilised" or driven.state == "immobilised":
                continue
            values = {"sinkage [cm]": towed.sinkage / CM,
                      "rolling_resistance [kgf]": towed.rolling_resistance / KGF,
                      "max_drawbar_pull [kgf]": driven.drawbar_pull / KGF,
                      "max_torque [kgf*m]": driven.torque / KGF}
            row = {"test_id": f"syn-{tire}-{soil}", "tire": tire, "soil": soil,
                   "source": "SYNTHETIC, generated in tests from known constants"}
            for column, value in values.items():
                if column.split(" [")[0] in quantities:
                    row[column] = value * (1 + noise * rng.standard_normal())
            rows.append(row)
    path = tmp_path / name
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def by_constant(result):
    return {(p.constant, p.input, p.key): p for p in result.parameters}


def test_recovers_shared_shear_modulus_and_k_within_three_sigma(tmp_path):
    true = {"shear_modulus": 2.2, "k": 1.2}
    path = synthetic_tests(tmp_path, {"shear_modulus": f"{true['shear_modulus']} cm",
                                      "k": true["k"]})
    result = calibrate(path, "shear_modulus_shared,k")
    got = by_constant(result)
    for (constant, name, key), value in [(("shear_modulus_shared", "shear_modulus", "all"),
                                          true["shear_modulus"]), (("k", "k", "all"), true["k"])]:
        p = got[(constant, name, key)]
        assert p.determined, p.reason
        assert 0 < p.stderr < 0.1 * abs(p.value)
        assert abs(p.value - value) < 3 * p.stderr, (p.value, p.stderr)
    after = result.after.loc[("all", "max_drawbar_pull")]
    before = result.before.loc[("all", "max_drawbar_pull")]
    assert after["rmse"] < before["rmse"]
    assert result.n_data > 2


def test_shear_modulus_not_determined_from_towed_data_only(tmp_path):
    # K enters only through slip: sinkage and rolling resistance at s = 0 carry no K
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm"},
                           quantities=("sinkage", "rolling_resistance"), soils=SOILS[:3])
    result = calibrate(path, ["shear_modulus"])
    assert result.parameters
    for p in result.parameters:
        assert not p.determined and p.status == "not determined"
        assert "flat direction" in p.reason
        assert np.isnan(result.table().set_index("key").loc[p.key, "value"])
    assert result.flat_directions
    assert result.overrides() == {}


def test_too_few_points_not_determined(tmp_path):
    path = synthetic_tests(tmp_path, {}, quantities=("max_drawbar_pull",), tires=TIRES[:1],
                           soils=SOILS[:1])
    result = calibrate(path, "shear_modulus_shared,k")
    assert result.n_data == 1
    for p in result.parameters:
        assert not p.determined and "too few data" in p.reason


def test_parameter_at_bound_not_determined(tmp_path):
    # SYNTHETIC tests made with p0 = 0, the lower bound of carcass_pressure; no noise
    path = synthetic_tests(tmp_path, {"carcass_pressure": "0 kgf/cm**2"}, noise=0.0,
                           tires=TIRES[:3], soils=SOILS[:4])
    result = calibrate(path, "carcass_pressure_shared")
    (p,) = result.parameters
    assert_allclose(p.value, 0.0, atol=1e-6)
    assert not p.determined and "bound" in p.reason


def test_eq31_from_table2_soils_matches_fig20(tmp_path):
    path = synthetic_tests(tmp_path, {}, quantities=("sinkage",))
    assert set(validation.read_measured(path)["soil"]) == set(SOILS)
    result = calibrate(path, "eq31")
    got = {p.input: p for p in result.parameters}
    fig20 = validation.fig20_fit()
    assert_allclose(got["slope"].value, fig20.slope)
    assert_allclose(got["intercept"].stderr, fig20.intercept_stderr)
    assert got["slope"].determined and got["intercept"].determined
    two = synthetic_tests(tmp_path, {}, quantities=("sinkage",), tires=TIRES[:1],
                          soils=SOILS[:2], name="two.csv")
    for p in calibrate(two, "eq31").parameters:
        assert not p.determined and "too few data" in p.reason


# ---------------------------------------------------------------- hard-ground law

def synthetic_deflection(tmp_path, true, pressures=(1.0, 2.0, 3.0), noise=0.005, seed=1):
    """SYNTHETIC load–deflection points from eq. 14 with known δ0 [cm], a1, α; p0 given."""
    rng = np.random.default_rng(seed)
    rows = []
    for pi in pressures:
        for w in (1000.0, 2000.0, 3000.0, 4000.0, 5000.0):
            delta = true["d0"] + true["a1"] * w / (true["p0"] + pi) ** true["alpha"]
            rows.append({"tire": TIRES[0], "load [kgf]": w, "inflation_pressure [kgf/cm**2]": pi,
                         "carcass_pressure [kgf/cm**2]": true["p0"],
                         "deflection [cm]": delta * (1 + noise * rng.standard_normal()),
                         "source": "SYNTHETIC, generated in tests from eq. 14"})
    path = tmp_path / "deflection.csv"
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


HARD = "deflection_offset,deflection_coefficient,deflection_exponent"


def test_hard_ground_law_recovered_within_three_sigma(tmp_path):
    true = {"d0": 0.3, "a1": 0.006, "alpha": 0.9, "p0": 0.5}
    result = calibrate(None, HARD, deflection=synthetic_deflection(tmp_path, true))
    got = {p.constant: p for p in result.parameters}
    for name, value in [("deflection_offset", true["d0"]), ("deflection_coefficient", true["a1"]),
                        ("deflection_exponent", true["alpha"])]:
        p = got[name]
        assert p.determined, p.reason
        assert abs(p.value - value) < 3 * p.stderr, (name, p.value, p.stderr)
    assert "**0.9" in got["deflection_coefficient"].unit


def test_hard_ground_single_pressure_is_flat(tmp_path):
    # one pressure: a1 and α appear only as a1/(p0 + pi)^α, one number
    true = {"d0": 0.3, "a1": 0.006, "alpha": 0.9, "p0": 0.5}
    path = synthetic_deflection(tmp_path, true, pressures=(2.0,))
    got = {p.constant: p for p in calibrate(None, HARD, deflection=path).parameters}
    assert not got["deflection_coefficient"].determined
    assert not got["deflection_exponent"].determined
    assert "flat direction" in got["deflection_exponent"].reason


def test_bad_deflection_file_names_row_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("tire,load [kgf],inflation_pressure [kgf/cm**2],deflection [cm],source\n"
                    f"{TIRES[0]},2000,2.0,abc,SYNTHETIC\n")
    with pytest.raises(CalibrationError, match=r"row 1 \(line 2\), column 'deflection \[cm\]'"):
        calibrate(None, "deflection_exponent", deflection=path)


# ---------------------------------------------------------------- overrides

def test_overrides_round_trip_reproduce_fitted_predictions(tmp_path):
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm", "k": 1.2}, tires=TIRES[:3])
    result = calibrate(path, "shear_modulus_shared,k")
    out = calibration.write_overrides(result, tmp_path / "overrides.yaml")
    text = out.read_text()
    assert text.startswith("# terra calibration overrides")
    assert "synthetic.csv" in text and "written:" in text
    data = load_overrides(out)
    assert set(data["all"]) == {"shear_modulus", "k"}
    comp = validation.predict_for_tests(validation.read_measured(path), out)
    assert_allclose(comp["predicted_max_torque"],
                    result.comparison_after["predicted_max_torque"], rtol=1e-6)


def test_hard_ground_overrides_resolve(tmp_path):
    true = {"d0": 0.3, "a1": 0.006, "alpha": 0.9, "p0": 0.5}
    result = calibrate(None, HARD, deflection=synthetic_deflection(tmp_path, true))
    out = calibration.write_overrides(result, tmp_path / "o.yaml")
    case = apply_overrides({"tire": TIRES[0], "soil": SOILS[0]}, load_overrides(out))
    resolved = cases.resolve(case)
    got = {p.constant: p.value for p in result.parameters}
    assert_allclose(resolved["deflection_exponent"].value, got["deflection_exponent"], rtol=1e-5)
    assert_allclose(resolved["deflection_offset"].value, got["deflection_offset"] * CM, rtol=1e-5)
    # δ at 2000 kgf, pi = 2, p0 = 0.5 from the resolved SI values equals eq. 14 in cm
    a1 = resolved["deflection_coefficient"].value
    alpha = resolved["deflection_exponent"].value
    delta_si = resolved["deflection_offset"].value + a1 * 2000 * KGF / (2.5 * KGF_CM2) ** alpha
    delta_cm = got["deflection_offset"] + got["deflection_coefficient"] * 2000 / 2.5 ** alpha
    assert_allclose(delta_si / CM, delta_cm, rtol=1e-5)


def test_apply_overrides_precedence_and_eq31():
    overrides = {"all": {"k": 1.3, "shear_modulus": "1.0 cm"},
                 "soil": {SOILS[0]: {"shear_modulus": "2.0 cm"}},
                 "eq31": {"slope": 0.8, "intercept": "-0.5 kgf/cm**2"}}
    case = apply_overrides({"tire": TIRES[0], "soil": SOILS[0]}, overrides)
    assert case["shear_modulus"] == "2.0 cm" and case["k"] == 1.3
    kept = apply_overrides({"tire": TIRES[0], "soil": SOILS[1], "k": 2.0}, overrides)
    assert kept["k"] == 2.0 and kept["shear_modulus"] == "1.0 cm"
    won = apply_overrides({"soil": SOILS[1], "k": 2.0}, overrides, keep_case_values=False)
    assert won["k"] == 1.3
    ci = apply_overrides({"tire": TIRES[0], "cone_index": "3 kgf/cm**2"}, overrides)
    assert "cone_index" not in ci
    assert_allclose(ci["q"], (0.8 * 3 - 0.5) * KGF_CM2)


@pytest.mark.parametrize("data, words", [
    ({"tyre": {}}, "section 'tyre'"),
    ({"soil": {"no-such-soil": {"shear_modulus": "1 cm"}}}, "not a bundled soil id"),
    ({"all": {"shear_modulus": "1 kgf"}}, "all.shear_modulus"),
    ({"all": {"slip": 0.5}}, "not an input an override may set"),
])
def test_bad_overrides_file(tmp_path, data, words):
    path = tmp_path / "o.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(CalibrationError, match=words):
        load_overrides(path)


# ---------------------------------------------------------------- CLI

def args(measured, fit, output, **kw):
    return argparse.Namespace(measured=str(measured) if measured else None, fit=fit,
                              output=str(output), deflection=kw.get("deflection"),
                              overrides=kw.get("overrides"))


def test_main_prints_table_and_writes(tmp_path, capsys):
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm"}, tires=TIRES[:2],
                           soils=SOILS[:3])
    code = calibration.main(args(path, "shear_modulus_shared", tmp_path / "o.yaml"))
    out = capsys.readouterr()
    assert code == 0
    assert "stderr" in out.out and "before" in out.out and "after" in out.out
    assert (tmp_path / "o.yaml").exists()


def test_main_bad_input_exit_2_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("test_id,source,sinkage [cm]\nt1,SYNTHETIC,xyz\n")
    code = calibration.main(args(bad, "k", tmp_path / "o.yaml"))
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "row 1" in err and "Traceback" not in err
    assert calibration.main(args(bad, "nonsense", tmp_path / "o.yaml")) == 2
    assert not (tmp_path / "o.yaml").exists()
