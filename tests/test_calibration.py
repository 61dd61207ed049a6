"""Tests of terra.analysis.calibration, its readers and writer in terra.io and terra calibrate.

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
from terra import cli, fig20
from terra.analysis.calibration import CalibrationError, calibrate
from terra.io import cases, paper
from terra.io.errors import InputError
from terra.io.measured import MeasuredDataError, read_deflection, read_measured
from terra.io.overrides import OverridesError, load_overrides, write_overrides
from terra.units import KGF, KGF_CM2

CM = 0.01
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
    assert set(read_measured(path).text("soil")) == set(SOILS)
    result = calibrate(path, "eq31")
    got = {p.input: p for p in result.parameters}
    fit = fig20.fig20_fit()
    assert_allclose(got["slope"].value, fit.slope)
    assert_allclose(got["intercept"].stderr, fit.intercept_stderr)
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


DEFLECTION_HEADER = "tire,load [kgf],inflation_pressure [kgf/cm**2],deflection [cm],source\n"


def test_bad_deflection_file_names_row_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(DEFLECTION_HEADER + f"{TIRES[0]},2000,2.0,abc,SYNTHETIC\n")
    with pytest.raises(MeasuredDataError, match=r"row 1: deflection \[cm\]: 'abc'") as err:
        calibrate(None, "deflection_exponent", deflection=path)
    assert (err.value.row, err.value.column, err.value.value) == (1, "deflection [cm]", "abc")


@pytest.mark.parametrize("line, column, value, words", [
    (f"{TIRES[0]},2000,2.0,-1.2,SYNTHETIC", "deflection [cm]", "-1.2", "> 0 cm"),
    (f"{TIRES[0]},2000,2.0,inf,SYNTHETIC", "deflection [cm]", "inf", "a finite number"),
    (f"{TIRES[0]},-2000,2.0,3.0,SYNTHETIC", "load [kgf]", "-2000", "> 0 kgf"),
    (f"{TIRES[0]},2000,-2.0,3.0,SYNTHETIC", "inflation_pressure [kgf/cm**2]", "-2.0", "≥ 0"),
    (f"{TIRES[0]},2000,2.0,,SYNTHETIC", "deflection [cm]", None, "missing"),
    ("my-tire,2000,2.0,3.0,SYNTHETIC", "tire", "my-tire", "carcass_pressure"),
])
def test_deflection_file_refuses_bad_values(tmp_path, line, column, value, words):
    path = tmp_path / "bad.csv"
    path.write_text(DEFLECTION_HEADER + f"{TIRES[0]},1000,2.0,2.5,SYNTHETIC\n" + line + "\n")
    with pytest.raises(MeasuredDataError) as err:
        read_deflection(path)
    e = err.value
    assert (e.row, e.column) == (2, column) and words in str(e)
    if value is not None:
        assert e.value == value


def test_read_deflection_in_si(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text(DEFLECTION_HEADER + f"{TIRES[0]},2000,2.0,3.0,SYNTHETIC\n")
    data = read_deflection(path)
    assert_allclose(data[["load", "inflation_pressure", "deflection"]].iloc[0],
                    [2000 * KGF, 2 * KGF_CM2, 0.03])
    assert np.isnan(data["carcass_pressure"].iloc[0]) and data.attrs["path"] == str(path)


# ---------------------------------------------------------------- overrides

def test_overrides_round_trip_reproduce_fitted_predictions(tmp_path):
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm", "k": 1.2}, tires=TIRES[:3])
    result = calibrate(path, "shear_modulus_shared,k")
    out = write_overrides(result, tmp_path / "overrides.yaml")
    text = out.read_text()
    assert text.startswith("# terra calibration overrides")
    assert "synthetic.csv" in text and "written:" in text
    data = load_overrides(out)
    assert set(data["all"]) == {"shear_modulus", "k"}
    comp = validation.predict_for_tests(read_measured(path), out)
    assert_allclose(comp["predicted_max_torque"],
                    result.comparison_after["predicted_max_torque"], rtol=1e-6)


def test_hard_ground_overrides_resolve(tmp_path):
    true = {"d0": 0.3, "a1": 0.006, "alpha": 0.9, "p0": 0.5}
    result = calibrate(None, HARD, deflection=synthetic_deflection(tmp_path, true))
    out = write_overrides(result, tmp_path / "o.yaml")
    table = cases.resolve_case({"tire": TIRES[0], "soil": SOILS[0]}, load_overrides(out))
    resolved = cases.case_values(table)
    assert resolved["deflection_exponent"].source == cases.SOURCE_OVERRIDE
    got = {p.constant: p.value for p in result.parameters}
    assert_allclose(resolved["deflection_exponent"].value, got["deflection_exponent"], rtol=1e-5)
    assert_allclose(resolved["deflection_offset"].value, got["deflection_offset"] * CM, rtol=1e-5)
    # δ at 2000 kgf, pi = 2, p0 = 0.5 from the resolved SI values equals eq. 14 in cm
    a1 = resolved["deflection_coefficient"].value
    alpha = resolved["deflection_exponent"].value
    delta_si = resolved["deflection_offset"].value + a1 * 2000 * KGF / (2.5 * KGF_CM2) ** alpha
    delta_cm = got["deflection_offset"] + got["deflection_coefficient"] * 2000 / 2.5 ** alpha
    assert_allclose(delta_si / CM, delta_cm, rtol=1e-5)


def test_overrides_precedence_and_eq31():
    # overrides as calibrate writes them, applied by terra.io when a case is resolved
    overrides = {"all": {"k": 1.3, "shear_modulus": "1.0 cm"},
                 "soil": {SOILS[0]: {"shear_modulus": "2.0 cm"}},
                 "eq31": {"slope": 0.8, "intercept": "-0.5 kgf/cm**2"}}
    case = cases.case_values(cases.resolve_case({"tire": TIRES[0], "soil": SOILS[0]},
                                                overrides))
    assert_allclose(case["shear_modulus"].value, 2.0 * CM)       # soil over all
    assert_allclose(case["k"].value, 1.3)
    kept = cases.case_values(cases.resolve_case({"tire": TIRES[0], "soil": SOILS[1],
                                                 "k": 2.0}, overrides))
    assert_allclose(kept["k"].value, 2.0)                         # the case's own wins
    assert_allclose(kept["shear_modulus"].value, 1.0 * CM)
    ci = cases.case_values(cases.resolve_case(
        {"tire": TIRES[0], "cone_index": "3 kgf/cm**2", "adhesion": "0.1 kgf/cm**2",
         "friction_angle": "20 deg"}, overrides))
    assert ci["q"].source == cases.SOURCE_EQ31
    assert_allclose(ci["q"].value, (0.8 * 3 - 0.5) * KGF_CM2)


@pytest.mark.parametrize("data, words", [
    ({"tyre": {}}, "section: 'tyre'"),
    ({"soil": {"no-such-soil": {"shear_modulus": "1 cm"}}}, "'no-such-soil' is not allowed"),
    ({"all": {"shear_modulus": "1 kgf"}}, "all.shear_modulus"),
    ({"all": {"slip": 0.5}}, "not an input an override may set"),
])
def test_bad_overrides_file(tmp_path, data, words):
    path = tmp_path / "o.yaml"
    path.write_text(yaml.safe_dump(data))
    with pytest.raises(InputError, match=words):
        load_overrides(path)
    with pytest.raises(InputError, match=words):
        calibrate(None, "deflection_exponent", overrides=path)


def test_overrides_yaml_ends_with_a_newline(tmp_path):
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm"}, tires=TIRES[:2],
                           soils=SOILS[:3])
    result = calibrate(path, "shear_modulus_shared")
    text = write_overrides(result, tmp_path / "o.yaml").read_text()
    assert text.endswith("\n") and not text.endswith("\n\n")
    empty = calibration.CalibrationResult(parameters=[], date="2026-01-01T00:00:00+00:00")
    text = write_overrides(empty, tmp_path / "empty.yml").read_text()
    assert text.endswith("{}\n")
    assert load_overrides(tmp_path / "empty.yml") == {}


# ---------------------------------------------------------------- fit names, left-out tests

@pytest.mark.parametrize("fit, words", [
    ("k,k", "'k' is named more than once"),
    ("shear_modulus, k ,shear_modulus", "'shear_modulus' is named more than once"),
    ("nonsense", "'nonsense' is not a constant"),
    ("", "nothing to fit"),
    ("shear_modulus,shear_modulus_shared", "not both"),
])
def test_bad_fit_names_refused(fit, words):
    with pytest.raises(CalibrationError, match=words) as err:
        calibration.parse_fit(fit)
    assert err.value.column == "fit"


def test_repeated_constant_refused_by_calibrate(tmp_path):
    path = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])
    with pytest.raises(CalibrationError, match="'k' is named more than once"):
        calibrate(path, "k,k")
    with pytest.raises(CalibrationError, match="'k' is named more than once"):
        calibrate(path, ["k", "k"])


def test_immobilised_test_left_out_of_the_fit_and_listed(tmp_path):
    true = {"shear_modulus": "2.2 cm", "k": 1.2}
    path = synthetic_tests(tmp_path, true, tires=TIRES[:3])
    kept = pd.read_csv(path)
    # a SYNTHETIC test that terra calls immobilised (towed) at the starting constants
    stuck = {"tire": "10.00-20-10PR-FG", "soil": "volcanic-clay-w75.5"}
    assert cases.predict_case(dict(stuck, **true)).state == "immobilised"
    extra = dict(test_id="syn-stuck", source="SYNTHETIC, immobilised on purpose", **stuck)
    extra.update({c: 1.0 for c in kept.columns if "[" in c})
    pd.concat([kept, pd.DataFrame([extra])]).to_csv(path, index=False)
    result = calibrate(path, "shear_modulus_shared,k")
    (note,) = [n for n in result.notes if "left out of the fit" in n]
    assert "syn-stuck" in note and note.startswith("1 test(s)")
    assert result.n_data == kept.filter(like="[").notna().to_numpy().sum()
    got = by_constant(result)
    for key, value in [(("shear_modulus_shared", "shear_modulus", "all"), 2.2),
                       (("k", "k", "all"), 1.2)]:
        p = got[key]
        assert p.determined, p.reason
        assert abs(p.value - value) < 3 * p.stderr
    # the left-out test is still shown, with no prediction
    row = result.comparison_after.set_index("test_id").loc["syn-stuck"]
    assert row["state"] == "immobilised" and np.isnan(row["predicted_sinkage"])


def test_trial_that_loses_a_kept_test_gets_a_guard_and_a_note(tmp_path, monkeypatch):
    path = synthetic_tests(tmp_path, {"k": 1.2}, tires=TIRES[:3])
    real = validation.predict_tests

    def lost_below(table):      # as if the first test were immobilised for k < 1.3
        towed, driven = real(table)
        if table.values["k"][0] < 1.3:
            towed.sinkage[0] = np.nan
        return towed, driven

    monkeypatch.setattr(validation, "predict_tests", lost_below)
    result = calibrate(path, "k")
    assert any(f"set to {calibration.GUARD_RESIDUAL:g} as a guard" in n for n in result.notes)
    assert not any("left out of the fit" in n for n in result.notes)   # k = 1.5 at the start
    assert result.parameters[0].value >= 1.3 - 1e-6


def test_trial_deflection_beyond_the_radius_is_not_run(tmp_path):
    path = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:3])
    table = read_measured(path).resolved()
    assert cases.runnable(table).all()
    table.values["load"][0] *= 1e3
    assert list(cases.runnable(table)) == [False] + [True] * (table.n - 1)


# ---------------------------------------------------------------- CLI

def args(measured, fit, output, **kw):
    return argparse.Namespace(measured=str(measured) if measured else None, fit=fit,
                              output=str(output), deflection=kw.get("deflection"),
                              overrides=kw.get("overrides"))


def test_main_prints_table_and_writes(tmp_path, capsys):
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm"}, tires=TIRES[:2],
                           soils=SOILS[:3])
    code = cli.calibrate(args(path, "shear_modulus_shared", tmp_path / "o.yaml"))
    out = capsys.readouterr()
    assert code == 0
    assert "stderr" in out.out and "before" in out.out and "after" in out.out
    assert (tmp_path / "o.yaml").exists()


def test_main_bad_input_exit_2_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.csv"
    bad.write_text("test_id,source,sinkage [cm]\nt1,SYNTHETIC,xyz\n")
    code = cli.calibrate(args(bad, "k", tmp_path / "o.yaml"))
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1 and "row 1" in err and "Traceback" not in err
    assert cli.calibrate(args(bad, "nonsense", tmp_path / "o.yaml")) == 2
    assert not (tmp_path / "o.yaml").exists()


def test_main_refuses_output_that_is_not_yaml_before_fitting(tmp_path, capsys, monkeypatch):
    path = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])

    def no_fit(*_, **__):
        raise AssertionError("the output path is checked before fitting")

    monkeypatch.setattr(calibration, "calibrate", no_fit)
    code = cli.calibrate(args(path, "k", tmp_path / "out.json"))
    err = capsys.readouterr().err
    assert code == 2 and "out.json" in err and ".yaml or .yml" in err
    assert not (tmp_path / "out.json").exists()
    assert cli.calibrate(args(path, "k,k", tmp_path / "o.yaml")) == 2
    assert "named more than once" in capsys.readouterr().err
    with pytest.raises(OverridesError, match=".yaml or .yml"):
        write_overrides(calibration.CalibrationResult(parameters=[]),
                                    tmp_path / "o.txt")


def test_cli_calibrate_wired(tmp_path, capsys):
    path = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])
    assert cli.main(["calibrate", str(path), "--fit", "k", "-o", str(tmp_path / "o.json")]) == 2
    assert ".yaml or .yml" in capsys.readouterr().err


# ---------------------------------------------------------------- an output that is an input

def _no_fit(monkeypatch):
    def no_fit(*_, **__):
        raise AssertionError("the output is checked before fitting")

    monkeypatch.setattr(calibration, "calibrate", no_fit)


def _measured_yaml(tmp_path):
    path = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])
    rows = pd.read_csv(path).to_dict("records")
    out = tmp_path / "measured.yaml"
    out.write_text(yaml.safe_dump({"measured": rows}, sort_keys=False), encoding="utf-8")
    return out


@pytest.mark.parametrize("how", ["same name", "symlink", "hard link"])
def test_output_onto_the_measured_data_is_refused_and_the_data_kept(tmp_path, capsys,
                                                                     monkeypatch, how):
    import os

    measured = _measured_yaml(tmp_path)
    before = measured.read_bytes()
    output = {"same name": measured, "symlink": tmp_path / "link.yaml",
              "hard link": tmp_path / "hard.yaml"}[how]
    if how == "symlink":
        os.symlink(measured, output)
    elif how == "hard link":
        os.link(measured, output)
    _no_fit(monkeypatch)
    code = cli.main(["calibrate", str(measured), "--fit", "k", "-o", str(output)])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.splitlines() == [f"terra calibrate: error: {output}: would overwrite the "
                                f"measured-data file{'' if how == 'same name' else ' ' + str(measured)}; "
                                "allowed: an output file other than the measured-data file"]
    assert measured.read_bytes() == before


def test_output_onto_the_other_inputs_is_refused(tmp_path, capsys, monkeypatch):
    """The load–deflection file and the overrides file started from, as the output."""
    measured = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])
    deflection = tmp_path / "deflection.yaml"
    deflection.write_text("deflection: []\n")
    start = tmp_path / "start.yaml"
    start.write_text("all: {k: 1.2}\n")
    _no_fit(monkeypatch)
    for argv, what in ((["--deflection", str(deflection), "-o", str(deflection)],
                        "load–deflection file"),
                       (["--overrides", str(start), "-o", str(start)], "overrides file")):
        code = cli.main(["calibrate", str(measured), "--fit", "k", *argv])
        err = capsys.readouterr().err
        assert code == 2 and f"would overwrite the {what}" in err, err
    assert deflection.read_text() == "deflection: []\n"
    assert start.read_text() == "all: {k: 1.2}\n"


def test_output_that_cannot_be_written_is_refused_before_fitting(tmp_path, capsys,
                                                                monkeypatch):
    measured = synthetic_tests(tmp_path, {}, tires=TIRES[:1], soils=SOILS[:2])
    _no_fit(monkeypatch)
    code = cli.main(["calibrate", str(measured), "--fit", "k", "-o",
                     str(measured / "o.yaml")])
    err = capsys.readouterr().err
    assert code == 2 and f"'{measured}' is a file, not a folder" in err, err
    assert "Errno" not in err and len(err.splitlines()) == 1
# ---------------------------------------------------------------- the statistics after

def test_after_is_what_the_written_overrides_give(tmp_path, monkeypatch, capsys):
    """A constant judged not determined is not written, so the statistics after use its
    starting value, as a run with the written overrides does; a note says so."""
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm", "k": 1.2}, tires=TIRES[:3])
    real = calibration._judge

    def k_not_determined(params, *args, **kwargs):    # as if the data could not tell k
        real(params, *args, **kwargs)
        for p in params:
            if p.constant == "k":
                p.determined, p.reason = False, "standard error as large as the value"

    monkeypatch.setattr(calibration, "_judge", k_not_determined)
    code = cli.calibrate(args(path, "shear_modulus_shared,k", tmp_path / "o.yaml"))
    out = capsys.readouterr().out
    assert code == 0
    assert ("note: the statistics after use the determined constants only; not determined, "
            "at their starting values: k = 1.5") in out
    result = calibrate(path, "shear_modulus_shared,k")
    got = by_constant(result)
    k, shear = got[("k", "k", "all")], got[("shear_modulus_shared", "shear_modulus", "all")]
    assert shear.determined and not k.determined and abs(k.value - 1.2) < 0.05
    written = write_overrides(result, tmp_path / "overrides.yaml")
    assert set(load_overrides(written)["all"]) == {"shear_modulus"}
    comp = validation.predict_for_tests(read_measured(path), written)
    for column in ("predicted_sinkage", "predicted_max_torque", "predicted_max_drawbar_pull"):
        assert_allclose(comp[column], result.comparison_after[column], rtol=1e-6)  # 6 digits
    with_fitted_k = validation.predict_for_tests(
        read_measured(path), {"all": {"shear_modulus": f"{shear.value} cm", "k": k.value}})
    assert not np.allclose(with_fitted_k["predicted_max_torque"],
                           result.comparison_after["predicted_max_torque"], rtol=1e-6)


def test_after_equals_before_when_nothing_is_determined(tmp_path):
    # towed data only: neither K nor k is determined (flat directions), so nothing is
    # written and nothing changes, whatever values the least-squares run ended at
    path = synthetic_tests(tmp_path, {"shear_modulus": "2.2 cm", "k": 1.2},
                           quantities=("sinkage", "rolling_resistance"), tires=TIRES[:3])
    result = calibrate(path, "shear_modulus_shared,k")
    assert not any(p.determined for p in result.parameters)
    assert any(p.value != p.initial for p in result.parameters)     # the raw fit moved
    assert result.overrides() == {}
    pd.testing.assert_frame_equal(result.after, result.before)
    assert any(n.startswith("the statistics after use the determined constants only")
               for n in result.notes)
