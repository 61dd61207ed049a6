"""``terra predict`` end to end: files in, files out, units, ids, errors.

Most tests call :func:`terra.cli.main` in-process; one runs the installed ``terra``
script in a subprocess. Expected numbers come from :func:`terra.predict` on SI inputs;
unit factors are exact definitions (1 in = 0.0254 m, 1 lbf = 0.45359237 kgf,
1 kgf = 9.80665 N).
"""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

import terra
from terra import Soil, Tire
from terra.io.cases import predict_case
from terra.cli import main

from conftest import CM, KGF, KGF_CM2

INCH = 0.0254
LBF = 0.45359237 * KGF
KPA = 1000.0
TIRE, SOIL = "13.5-20-10PR-FG", "volcanic-clay-w75.5"
RESULTS = ("sinkage", "rut_resistance", "tire_resistance", "rolling_resistance", "drawbar_pull",
           "torque", "theta1", "theta2", "load_capacity")
SI_UNITS = {"sinkage": "m", "rut_resistance": "N", "tire_resistance": "N",
            "rolling_resistance": "N", "drawbar_pull": "N", "torque": "N*m", "theta1": "rad",
            "theta2": "rad", "load_capacity": "N"}
PAPER_UNITS = {"sinkage": ("cm", CM), "rut_resistance": ("kgf", KGF),
               "tire_resistance": ("kgf", KGF), "rolling_resistance": ("kgf", KGF),
               "drawbar_pull": ("kgf", KGF), "torque": ("kgf*m", KGF),
               "theta1": ("deg", math.pi / 180), "theta2": ("deg", math.pi / 180),
               "load_capacity": ("kgf", KGF)}


def _write(frame, path):
    if path.suffix == ".xlsx":
        frame.to_excel(path, index=False)
    else:
        frame.to_csv(path, index=False)
    return path


def _read(path):
    return pd.read_excel(path) if path.suffix == ".xlsx" else pd.read_csv(path)


def _run(tmp_path, frame, suffix=".csv", out_suffix=".csv", extra=()):
    src = _write(frame, tmp_path / f"cases{suffix}")
    out = tmp_path / f"results{out_suffix}"
    code = main(["predict", str(src), "-o", str(out), *extra])
    return code, _read(out)


def _si_column(frame, name):
    return frame[f"{name} [{SI_UNITS[name]}]"].to_numpy(float)


# explicit SI inputs, no ids: two cases, one elastic and one rigid
EXPLICIT = dict(diameter=1.2, width=0.4, inflation_pressure=(0.8 * KGF_CM2, 3.0 * KGF_CM2),
                carcass_pressure=0.5 * KGF_CM2, load=(5000 * KGF, 4000 * KGF),
                slip=(1.0, 0.3), q=2.5 * KGF_CM2, adhesion=0.1 * KGF_CM2,
                friction_angle=math.radians(30), shear_modulus=0.015,
                deflection=(0.04, 0.02), rigid_rolling_resistance_coefficient=0.03)


def _explicit_expected():
    e = {k: np.broadcast_to(v, 2) for k, v in EXPLICIT.items()}
    tire = Tire(e["diameter"], e["width"], e["inflation_pressure"], e["carcass_pressure"],
                deflection=e["deflection"],
                rigid_rolling_resistance_coefficient=e["rigid_rolling_resistance_coefficient"])
    soil = Soil(e["q"], e["adhesion"], e["friction_angle"], e["shear_modulus"])
    return terra.predict(tire, soil, e["load"], e["slip"])


def _explicit_frame(units):
    """The EXPLICIT cases with headers in ``units`` {name: (unit, factor to SI)}."""
    data = {}
    for name, value in EXPLICIT.items():
        unit, factor = units.get(name, ({"slip": "-", "friction_angle": "rad",
                                         "rigid_rolling_resistance_coefficient": "-"}
                                        .get(name, {"diameter": "m", "width": "m",
                                                    "deflection": "m", "shear_modulus": "m",
                                                    "load": "N"}.get(name, "Pa")), 1.0))
        data[f"{name} [{unit}]"] = np.broadcast_to(value, 2) / factor
    return pd.DataFrame(data)


@pytest.mark.parametrize("suffix, out_suffix", [(".csv", ".csv"), (".xlsx", ".xlsx"),
                                                (".csv", ".xlsx"), (".xlsx", ".csv")])
def test_explicit_hard_ground_inputs_in_si(tmp_path, suffix, out_suffix):
    code, out = _run(tmp_path, _explicit_frame({}), suffix, out_suffix)
    assert code == 0
    expected = _explicit_expected()
    assert list(out["state [-]"]) == list(expected.state) == ["elastic", "rigid"]
    for name in RESULTS:
        assert_allclose(_si_column(out, name), getattr(expected, name), rtol=1e-12,
                        err_msg=name)
    assert out["error [-]"].isna().all()


def test_non_default_units_give_the_si_results(tmp_path):
    units = {"load": ("lbf", LBF), "diameter": ("in", INCH), "width": ("in", INCH),
             "inflation_pressure": ("kPa", KPA), "carcass_pressure": ("kPa", KPA),
             "q": ("kgf/cm**2", KGF_CM2), "adhesion": ("kPa", KPA),
             "friction_angle": ("deg", math.pi / 180), "shear_modulus": ("cm", CM),
             "deflection": ("mm", 1e-3), "slip": ("percent", 0.01)}
    code, out = _run(tmp_path, _explicit_frame(units))
    assert code == 0
    expected = _explicit_expected()
    for name in RESULTS:
        assert_allclose(_si_column(out, name), getattr(expected, name), rtol=1e-12,
                        err_msg=name)


def test_paper_units_output(tmp_path):
    frame = pd.DataFrame({"tire": [TIRE, TIRE], "soil": [SOIL, SOIL], "slip [-]": [0.0, 1.0]})
    code, si = _run(tmp_path, frame)
    code_paper, paper = _run(tmp_path, frame, extra=("--units", "paper"))
    assert code == code_paper == 0
    for name, (unit, factor) in PAPER_UNITS.items():
        header = f"{name} [{unit}]"
        assert header in paper.columns, (header, list(paper.columns))
        assert_allclose(paper[header].to_numpy(float), _si_column(si, name) / factor,
                        rtol=1e-12, err_msg=name)
    for header in ("load [kgf]", "diameter [cm]", "inflation_pressure [kgf/cm**2]",
                   "q [kgf/cm**2]", "critical_pressure [kgf/cm**2]"):
        assert header in paper.columns, header
    assert_allclose(paper["load [kgf]"], 2600.0, rtol=1e-12)             # Table 1
    assert_allclose(paper["diameter [cm]"], 107.4, rtol=1e-12)
    assert_allclose(paper["q [kgf/cm**2]"], 1.41, rtol=1e-12)             # Table 2


def test_ids_fill_missing_columns(tmp_path):
    frame = pd.DataFrame({"case": ["a", "b", "c"], "tire": [TIRE, TIRE, "66x43-25-6PR-SupTG"],
                          "soil": [SOIL, "sandy-loam-w6.9", SOIL], "slip [-]": [1.0, 0.0, 0.5],
                          "load [kgf]": [np.nan, 1800.0, np.nan]})
    code, out = _run(tmp_path, frame)
    assert code == 0
    assert list(out["case"]) == ["a", "b", "c"]
    for i, row in frame.iterrows():
        case = {"tire": row["tire"], "soil": row["soil"], "slip": row["slip [-]"]}
        if not np.isnan(row["load [kgf]"]):
            case["load"] = f"{row['load [kgf]']} kgf"
        expected = predict_case(case)
        assert out["state [-]"][i] == expected.state
        for name in RESULTS:
            assert_allclose(_si_column(out, name)[i], getattr(expected, name), rtol=1e-12,
                            err_msg=f"{name}, row {i + 1}")
    assert_allclose(out["load [N]"][1], 1800 * KGF, rtol=1e-12)
    assert_allclose(out["load [N]"][0], 2600 * KGF, rtol=1e-12)


def test_cone_index_gives_q_through_eq31(tmp_path):
    frame = pd.DataFrame({"tire": [TIRE, TIRE], "soil": [SOIL, SOIL],
                          "cone_index [kgf/cm**2]": [3.1, 4.0], "slip [-]": [1.0, 1.0]})
    code, out = _run(tmp_path, frame)
    assert code == 0
    assert_allclose(out["q [Pa]"], (0.7 * np.array([3.1, 4.0]) - 0.6) * KGF_CM2, rtol=1e-12)
    expected = predict_case({"tire": TIRE, "soil": SOIL, "slip": 1.0,
                             "q": f"{(0.7 * 4.0 - 0.6) * KGF_CM2!r} Pa"})
    assert_allclose(_si_column(out, "sinkage")[1], expected.sinkage, rtol=1e-12)


def test_cone_index_outside_the_fit_is_a_row_error(tmp_path, capsys):
    frame = pd.DataFrame({"tire": [TIRE, TIRE], "soil": [SOIL, SOIL],
                          "cone_index [kgf/cm**2]": [3.1, 0.8]})
    code, out = _run(tmp_path, frame)
    err = capsys.readouterr().err
    assert code != 0
    line = [x for x in err.splitlines() if x.startswith("row 2")]
    assert len(line) == 1 and "cone_index" in line[0] and "0.8" in line[0] \
        and "allowed" in line[0], err
    assert out["state [-]"][0] == "rigid" and pd.isna(out["state [-]"][1])


BAD_ROWS = [
    # column, bad value, what the allowed part must say
    ("load [lbf]", "-5", "> 0"),
    ("slip [-]", "1.5", "≤ 1"),
    ("slip [-]", "abc", "number"),
    ("width [in]", "0", "> 0"),
    ("friction_angle [deg]", "95", "< 90"),
    ("inflation_pressure [kPa]", "12 furlongs", "Pa"),
]


@pytest.mark.parametrize("column, value, allowed", BAD_ROWS)
def test_bad_row_is_one_clear_line_and_the_rest_is_computed(tmp_path, capsys, column, value,
                                                             allowed):
    good = {"load [lbf]": "5732", "slip [-]": "0.5", "width [in]": "14.17",
            "friction_angle [deg]": "37.5", "inflation_pressure [kPa]": "235"}
    rows = [dict(good), dict(good, **{column: value}), dict(good)]
    frame = pd.DataFrame([{"tire": TIRE, "soil": SOIL, **r} for r in rows])
    code, out = _run(tmp_path, frame)
    err = capsys.readouterr().err
    assert code != 0
    assert "Traceback" not in err
    lines = [x for x in err.splitlines() if x.startswith("row ")]
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("row 2:") and column in line and value in line, line
    assert "allowed" in line and allowed in line, line
    assert list(out["state [-]"].isna()) == [False, True, False]
    assert np.isfinite(_si_column(out, "sinkage")[[0, 2]]).all()
    assert out["error [-]"].notna().tolist() == [False, True, False]


def test_unknown_column_and_missing_file_fail_cleanly(tmp_path, capsys):
    frame = pd.DataFrame({"tire": [TIRE], "soil": [SOIL], "colour [-]": ["red"]})
    src = _write(frame, tmp_path / "cases.csv")
    assert main(["predict", str(src), "-o", str(tmp_path / "o.csv")]) != 0
    err = capsys.readouterr().err
    assert "colour" in err and "Traceback" not in err
    assert main(["predict", str(tmp_path / "nope.csv"), "-o", str(tmp_path / "o.csv")]) != 0
    err = capsys.readouterr().err
    assert "nope.csv" in err and "Traceback" not in err


def test_installed_script_end_to_end(tmp_path):
    terra_script = Path(sys.executable).with_name("terra")
    assert terra_script.exists(), terra_script
    frame = pd.DataFrame({"case": ["ok", "bad"], "tire": [TIRE, TIRE], "soil": [SOIL, SOIL],
                          "load [lbf]": ["5732", "-1"], "slip [-]": ["1", "1"]})
    src = _write(frame, tmp_path / "cases.csv")
    out = tmp_path / "results.xlsx"
    proc = subprocess.run([str(terra_script), "predict", str(src), "-o", str(out),
                           "--units", "paper"], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr
    assert "row 2: load [lbf]" in proc.stderr and "-1" in proc.stderr
    result = pd.read_excel(out)
    expected = predict_case({"tire": TIRE, "soil": SOIL, "slip": 1.0, "load": "5732 lbf"})
    assert result["state [-]"][0] == expected.state
    assert_allclose(result["sinkage [cm]"][0], expected.sinkage / CM, rtol=1e-12)
    assert_allclose(result["torque [kgf*m]"][0], expected.torque / KGF, rtol=1e-12)
