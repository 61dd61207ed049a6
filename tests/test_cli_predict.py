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


@pytest.mark.slow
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


# ------------------------------------------------------------------ --models (cross-check)
#
# The cone-index models' columns (docs/cross-check.md). Expected values are recomputed
# here with plain ``math`` from the published formulas, in the paper's units (every
# numeric is dimensionless, so kgf/cm², cm and kgf give the same numbers as SI), from
# the printed values of Table 1 (14.00-24 10PR: D 132.6 cm, b 36.7 cm, 1.6 kgf/cm²,
# 2600 kgf, rim 24 in) and Table 2 (volcanic clay w = 98.2 %: CI 4.0 kgf/cm²).

MODEL_TIRE, MODEL_SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"
#: (column, SI unit, paper unit) of every model, in the order of ``--models all``.
MODEL_COLUMNS = {
    "wismer-luth": (("wismer_luth_numeric", "-", "-"), ("wismer_luth_motion_resistance", "N", "kgf"),
                    ("wismer_luth_net_pull", "N", "kgf"), ("wismer_luth_torque", "N*m", "kgf*m")),
    "brixius": (("brixius_numeric", "-", "-"), ("brixius_gross_traction", "N", "kgf"),
                ("brixius_motion_resistance", "N", "kgf"), ("brixius_net_traction", "N", "kgf")),
    "vti": (("vti_numeric", "-", "-"), ("vti_motion_resistance", "N", "kgf"),
            ("vti_original_motion_resistance", "N", "kgf"), ("vti_net_pull", "N", "kgf")),
    "turnage": (("turnage_numeric", "-", "-"),),
}
NEEDS_H = ("brixius", "vti", "turnage")


def _headers(models, system):
    """The models' columns, then the column that states what they assume."""
    i = 1 if system == "si" else 2
    return [f"{c[0]} [{c[i]}]" for m in models for c in MODEL_COLUMNS[m]] \
        + ["cross_check_assumptions [-]"]


def _model_cells(frame, i, model, system="si"):
    return frame.loc[i, _headers([model], system)[:-1]].to_numpy(float)


def _warning(frame, i):
    text = frame["warnings [-]"][i]
    return "" if pd.isna(text) else text


def _by_hand(slip, load=2600.0, section_height=None):
    """Every model's values for 14.00-24-10PR-FG on volcanic-clay-w98.2, paper units.

    δ is eq. 14 with the bundled torus estimate (δ0 = 0, α = 1, a1 = 1/(π √(D b)), stored
    in terra/data/estimates.csv as 0.00456295 cm·(kgf/cm²)/kgf) and the bundled
    p0 = 0.5 kgf/cm²; h = (D − rim)/2 unless given.
    """
    ci, b, d, pi, p0, a1 = 4.0, 36.7, 132.6, 1.6, 0.5, 0.00456295
    assert_allclose(a1, 1 / (math.pi * math.sqrt(d * b)), rtol=1e-6)
    w = load
    h = (d - 24 * 2.54) / 2 if section_height is None else section_height
    delta = a1 * w / (p0 + pi)                                       # eq. 14 [cm]
    out = {"deflection": delta, "section_height": h}
    cn = ci * b * d / w                                              # Wismer & Luth (1973)
    tf = w * (1.2 / cn + 0.04)
    torque_ratio = 0.75 * (1 - math.exp(-0.3 * cn * slip))
    out.update(wismer_luth_numeric=cn, wismer_luth_motion_resistance=tf,
               wismer_luth_net_pull=w * torque_ratio - tf,
               wismer_luth_torque=torque_ratio * w * (d / 2 - delta) / 100)   # kgf·m
    bn = cn * (1 + 5 * delta / h) / (1 + 3 * b / d)                   # Brixius (1987)
    gt = w * (0.88 * (1 - math.exp(-0.1 * bn)) * (1 - math.exp(-7.5 * slip)) + 0.04)
    mr = w * (1 / bn + 0.04 + 0.5 * slip / math.sqrt(bn))
    out.update(brixius_numeric=bn, brixius_gross_traction=gt, brixius_motion_resistance=mr,
               brixius_net_traction=gt - mr)
    nc = (cn / (1 - delta / h) ** 1.5 / (1 + b / d) ** 0.75          # VTI (Dettwiller 2018)
          if delta < h else math.nan)
    vti_mr = w * (5.07 / nc ** 1.71 + 0.011)
    ssp = 21 / nc ** 2.5 + 0.005
    pull = (w * min(0.5 * math.log10(slip / ssp) * (1 + b / d) ** 0.25, 1 - vti_mr / w)
            if slip > 0 and delta < h else math.nan)
    out.update(vti_numeric=nc, vti_motion_resistance=vti_mr,
               vti_original_motion_resistance=w * (12 / nc ** 2 + 0.007), vti_net_pull=pull)
    out["turnage_numeric"] = cn * math.sqrt(delta / h) / (1 + b / (2 * d))   # Turnage (1972)
    return out


def _bundled(**cells):
    return {"tire": MODEL_TIRE, "soil": MODEL_SOIL, **cells}


@pytest.mark.parametrize("system", ["si", "paper"])
def test_models_all_adds_exactly_the_documented_columns(tmp_path, system):
    frame = pd.DataFrame([_bundled(**{"slip [-]": 0.2})])
    units = ("--units", system)
    code, plain = _run(tmp_path, frame, extra=units)
    code_models, models = _run(tmp_path, frame, extra=(*units, "--models", "all"))
    assert code == code_models == 0
    added = [c for c in models.columns if c not in plain.columns]
    assert added == _headers(MODEL_COLUMNS, system)
    assert [c for c in models.columns if c in plain.columns] == list(plain.columns)
    # the models' columns sit after Fujimoto's results, before warnings and error
    assert list(models.columns[-2:]) == ["warnings [-]", "error [-]"]
    assumed = models["cross_check_assumptions [-]"][0]
    assert "RCI = CI" in assumed and "r = D/2 − δ" in assumed and "rim diameter" in assumed
    if system == "paper":
        assert "wismer_luth_net_pull [kgf]" in models.columns
        assert "wismer_luth_torque [kgf*m]" in models.columns


@pytest.mark.parametrize("option, models", [("vti,wismer-luth", ("wismer-luth", "vti")),
                                            ("Turnage", ("turnage",)),
                                            (" brixius , vti ", ("brixius", "vti"))])
def test_models_list_adds_the_named_models_only(tmp_path, option, models):
    frame = pd.DataFrame([_bundled(**{"slip [-]": 0.2})])
    _, plain = _run(tmp_path, frame)
    code, out = _run(tmp_path, frame, extra=("--models", option))
    assert code == 0
    assert [c for c in out.columns if c not in plain.columns] == _headers(models, "si")


@pytest.mark.parametrize("slip", [0.2, 1.0])
def test_models_agree_with_the_published_formulas(tmp_path, slip):
    frame = pd.DataFrame([_bundled(**{"slip [-]": slip})])
    code, paper = _run(tmp_path, frame, extra=("--units", "paper", "--models", "all"))
    code_si, si = _run(tmp_path, frame, extra=("--models", "all"))
    assert code == code_si == 0
    expected = _by_hand(slip)
    assert_allclose(paper["deflection [cm]"][0], expected["deflection"], rtol=1e-12)
    assert_allclose(paper["section_height [cm]"][0], expected["section_height"], rtol=1e-12)
    assert_allclose(paper["cone_index [kgf/cm**2]"][0], 4.0, rtol=1e-12)
    assert_allclose(expected["wismer_luth_numeric"], 7.4868, rtol=1e-12)   # 4.0·36.7·132.6/2600
    to_si = {"-": 1.0, "kgf": KGF, "kgf*m": KGF}
    for model, columns in MODEL_COLUMNS.items():
        for name, si_unit, paper_unit in columns:
            value = expected[name]
            assert_allclose(paper[f"{name} [{paper_unit}]"][0], value, rtol=1e-12,
                            err_msg=name)
            assert_allclose(si[f"{name} [{si_unit}]"][0], value * to_si[paper_unit],
                            rtol=1e-12, err_msg=name)
    assert _warning(paper, 0) == ""


def test_vti_net_pull_is_capped_at_unit_gross_traction(tmp_path):
    # a light load on this soil: Nc is large, the log law would give GT/W = DP/W + MR/W > 1
    frame = pd.DataFrame([_bundled(**{"slip [-]": 1.0, "load [kgf]": 500.0})])
    code, out = _run(tmp_path, frame, extra=("--units", "paper", "--models", "vti"))
    assert code == 0
    expected = _by_hand(1.0, load=500.0)
    nc = expected["vti_numeric"]
    uncapped = 0.5 * math.log10(1.0 / (21 / nc ** 2.5 + 0.005)) * (1 + 36.7 / 132.6) ** 0.25
    assert uncapped > 1 - expected["vti_motion_resistance"] / 500.0    # the cap binds
    assert_allclose(out["vti_net_pull [kgf]"][0], 500.0 - expected["vti_motion_resistance"],
                    rtol=1e-12)


def test_models_without_section_height_leave_those_cells_empty(tmp_path):
    # explicit inputs, no tire id: no rim diameter, so no section height
    e = {k: np.broadcast_to(v, 2)[0] for k, v in EXPLICIT.items() if k != "q"}
    row = {f"{k} [{u}]": e[k] for k, u in (("diameter", "m"), ("width", "m"),
                                           ("inflation_pressure", "Pa"),
                                           ("carcass_pressure", "Pa"), ("load", "N"),
                                           ("slip", "-"), ("adhesion", "Pa"),
                                           ("friction_angle", "rad"), ("shear_modulus", "m"),
                                           ("deflection", "m"),
                                           ("rigid_rolling_resistance_coefficient", "-"))}
    row["cone_index [kgf/cm**2]"] = 4.0
    frame = pd.DataFrame([row, _bundled(**{"slip [-]": 0.2})])
    code, out = _run(tmp_path, frame, extra=("--models", "all"))
    assert code == 0
    assert np.isnan(out["section_height [m]"][0])
    for model in NEEDS_H:
        assert np.isnan(_model_cells(out, 0, model)).all(), model
        assert np.isfinite(_model_cells(out, 1, model)).all(), model
    wl = _model_cells(out, 0, "wismer-luth")
    assert np.isfinite(wl).all()
    assert_allclose(wl[0], 4.0 * KGF_CM2 * e["width"] * e["diameter"] / e["load"], rtol=1e-12)
    warned = _warning(out, 0)
    for name in ("Brixius", "VTI", "Turnage"):
        assert f"{name}: needs section_height" in warned, warned
    assert "Wismer" not in warned and _warning(out, 1) == ""


def test_vti_is_empty_where_the_deflection_reaches_the_section_height(tmp_path):
    # δ = 5.65 cm at the Table 1 load and pressure; h = 5 cm is given smaller
    frame = pd.DataFrame([_bundled(**{"slip [-]": 0.2, "section_height [cm]": 5.0}),
                          _bundled(**{"slip [-]": 0.2})])
    code, out = _run(tmp_path, frame, extra=("--units", "paper", "--models", "all"))
    assert code == 0
    assert out["deflection [cm]"][0] > out["section_height [cm]"][0] == 5.0
    assert np.isnan(_model_cells(out, 0, "vti", "paper")).all()
    expected = _by_hand(0.2, section_height=5.0)
    for model in ("wismer-luth", "brixius", "turnage"):
        got = _model_cells(out, 0, model, "paper")
        want = [expected[c[0]] for c in MODEL_COLUMNS[model]]
        assert_allclose(got, want, rtol=1e-12, err_msg=model)
    assert np.isfinite(_model_cells(out, 1, "vti", "paper")).all()
    warned = _warning(out, 0)
    assert "VTI: δ ≥ h" in warned and "Brixius" not in warned and "Turnage" not in warned, warned


def test_vti_has_no_net_pull_at_zero_slip(tmp_path):
    frame = pd.DataFrame([_bundled(**{"slip [-]": 0.0}), _bundled(**{"slip [-]": 0.2})])
    code, out = _run(tmp_path, frame, extra=("--models", "vti"))
    assert code == 0
    assert np.isnan(out["vti_net_pull [N]"][0]) and np.isfinite(out["vti_net_pull [N]"][1])
    # the towed motion resistance is there, and does not depend on the slip
    assert np.isfinite(out["vti_motion_resistance [N]"][0])
    assert_allclose(out["vti_motion_resistance [N]"][0], out["vti_motion_resistance [N]"][1],
                    rtol=1e-12)
    assert_allclose(out["vti_motion_resistance [N]"][0],
                    _by_hand(0.0)["vti_motion_resistance"] * KGF, rtol=1e-12)
    assert "VTI: no net pull at s = 0" in _warning(out, 0)
    assert _warning(out, 1) == ""


def test_q_only_row_gets_the_cone_index_from_eq31_inverted(tmp_path):
    from terra.crosscheck import CI_FROM_Q

    code, out = _run(tmp_path, _explicit_frame({}), extra=("--models", "wismer-luth"))
    assert code == 0
    q = np.broadcast_to(EXPLICIT["q"], 2)
    ci = (q / KGF_CM2 + 0.6) / 0.7 * KGF_CM2                          # eq. 31 inverted
    assert_allclose(out["cone_index [Pa]"], ci, rtol=1e-12)
    e = {k: np.broadcast_to(v, 2) for k, v in EXPLICIT.items()}
    assert_allclose(out["wismer_luth_numeric [-]"], ci * e["width"] * e["diameter"] / e["load"],
                    rtol=1e-12)
    for i in range(2):
        assert CI_FROM_Q in _warning(out, i), _warning(out, i)
    # a row that gives CI (here through its soil id) is used as given, with no such warning
    code, out = _run(tmp_path, pd.DataFrame([_bundled()]), extra=("--models", "wismer-luth"))
    assert code == 0 and CI_FROM_Q not in _warning(out, 0)


def _mixed_cases():
    """A bundled row, an explicit q-only row, a row without h, and a refused row."""
    explicit = _explicit_frame({})
    return pd.concat([pd.DataFrame([_bundled(**{"slip [-]": 1.0}), _bundled(**{"slip [-]": 0.0}),
                                    _bundled(**{"slip [-]": 0.5, "section_height [cm]": 5.0})]),
                      explicit, pd.DataFrame([_bundled(**{"load [N]": -1.0})])],
                     ignore_index=True)


def test_fujimoto_columns_are_the_same_with_and_without_models(tmp_path):
    frame = _mixed_cases()
    for system in ("si", "paper"):
        code, plain = _run(tmp_path, frame, extra=("--units", system))
        code_models, models = _run(tmp_path, frame, extra=("--units", system, "--models", "all"))
        assert code == code_models == 1                              # the refused last row
        ok = plain["error [-]"].isna().to_numpy()
        for column in plain.columns:
            if column in ("warnings [-]",) or column.startswith("cone_index"):
                continue
            pd.testing.assert_series_equal(plain[column], models[column], check_exact=True,
                                           obj=column)
        ci = [c for c in plain.columns if c.startswith("cone_index")][0]
        given = ok & plain[ci].notna().to_numpy()                   # rows that gave CI
        assert_allclose(models[ci][given], plain[ci][given], rtol=0)
        # the models' notes are added to the warnings, never replace them
        for i in range(len(frame)):
            assert _warning(models, i).startswith(_warning(plain, i)), i


def test_refused_rows_keep_their_cone_index_with_models(tmp_path):
    frame = pd.DataFrame([_bundled(), _bundled(**{"load [kgf]": -1.0})])
    _, plain = _run(tmp_path, frame)
    _, models = _run(tmp_path, frame, extra=("--models", "all"))
    assert_allclose(plain["cone_index [Pa]"][1], 4.0 * KGF_CM2, rtol=1e-12)
    assert_allclose(models["cone_index [Pa]"][1], plain["cone_index [Pa]"][1], rtol=0)


@pytest.mark.parametrize("option", ["wismer-luth,foo", "bogus", "all,foo", ",", ""])
def test_unknown_model_exits_2_and_writes_nothing(tmp_path, capsys, option):
    src = _write(pd.DataFrame([_bundled()]), tmp_path / "cases.csv")
    out = tmp_path / "results.csv"
    code = main(["predict", str(src), "-o", str(out), "--models", option])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err
    line = [x for x in err.splitlines() if x.startswith("terra predict: error: ")]
    assert len(line) == 1, err
    assert repr(option) in line[0] and "allowed" in line[0], line[0]
    assert "all" in line[0] and "wismer-luth, brixius, vti, turnage" in line[0], line[0]
    assert not out.exists()


def test_derived_section_height_follows_the_rows_own_diameter(tmp_path):
    """h = (D − rim)/2 with the row's D: 14.00-24 has a 24 in rim; D = 150 cm gives h = 44.52 cm."""
    frame = pd.DataFrame([_bundled(), _bundled(**{"diameter [cm]": 150.0})])
    code, out = _run(tmp_path, frame, extra=("--units", "paper", "--models", "all"))
    assert code == 0
    assert_allclose(out["section_height [cm]"], [(132.6 - 24 * 2.54) / 2, (150 - 24 * 2.54) / 2],
                    rtol=1e-12)


# ---------------------------------------------------------------- an output that cannot be written
# Refused before any reading or computing, with one line naming the -o path. Tests may run
# as root, whom permissions do not stop: "may not write" is simulated by os.access (what
# terra asks) for that folder only; a full disk by the writer's open (terra.table_files).

def _never_computed(monkeypatch):
    import terra.output
    import terra.partitioned

    def computed(*_, **__):
        raise AssertionError("computed although the output cannot be written")

    monkeypatch.setattr(terra.output, "predict_output", computed)
    monkeypatch.setattr(terra.partitioned, "predict_output", computed)


def _refused(capsys, *argv):
    code = main(["predict", *map(str, argv)])
    err = capsys.readouterr().err
    assert code == 2 and "Traceback" not in err, err
    assert len(err.splitlines()) == 1 and err.startswith("terra predict: error: "), err
    return err


@pytest.mark.parametrize("parts", [(), ("--partition-rows", "1")])
def test_folder_that_may_not_be_written_refused_before_computing(tmp_path, capsys, monkeypatch,
                                                                 parts):
    import os

    from terra import files

    src = _write(pd.DataFrame([_bundled()]), tmp_path / "cases.csv")
    locked = tmp_path / "locked"
    locked.mkdir()
    real = os.access
    monkeypatch.setattr(files.os, "access",
                        lambda p, m, **k: False if Path(p) == locked else real(p, m, **k))
    _never_computed(monkeypatch)
    err = _refused(capsys, src, "-o", locked / "results.csv", *parts)
    assert f"{locked}/results.csv: permission denied: cannot write in the folder" in err, err
    assert os.listdir(locked) == []


@pytest.mark.parametrize("output, message", [
    ("cases.csv/results.csv", "is a file, not a folder"),
    ("folder.csv", "folder.csv: is a folder, not a file"),
])
def test_output_under_a_file_or_onto_a_folder_refused_before_computing(tmp_path, capsys,
                                                                      monkeypatch, output,
                                                                      message):
    src = _write(pd.DataFrame([_bundled()]), tmp_path / "cases.csv")
    (tmp_path / "folder.csv").mkdir()
    before = src.read_bytes()
    _never_computed(monkeypatch)
    err = _refused(capsys, src, "-o", tmp_path / output)
    assert message in err and "Errno" not in err, err
    assert src.read_bytes() == before and list((tmp_path / "folder.csv").iterdir()) == []


@pytest.mark.parametrize("suffix", [".csv", ".xlsx"])
def test_full_disk_names_the_output_and_keeps_the_previous_one(tmp_path, capsys, monkeypatch,
                                                               suffix):
    import errno
    import os

    from terra import table_files

    src = _write(pd.DataFrame([_bundled()]), tmp_path / "cases.csv")
    out = tmp_path / f"results{suffix}"
    out.write_bytes(b"previous")

    def full(*_, **__):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(table_files, "open", full, raising=False)
    err = _refused(capsys, src, "-o", out)
    assert err == (f"terra predict: error: {out}: no space left on the device; nothing was "
                   "written; allowed: free space on that disk, or an output on another one\n")
    assert out.read_bytes() == b"previous"
    assert sorted(os.listdir(tmp_path)) == ["cases.csv", out.name]


def test_permission_denied_at_write_time_names_the_output(tmp_path, capsys, monkeypatch):
    """The folder was writable when checked, and is not when written (e.g. changed meanwhile)."""
    import errno

    from terra import table_files

    src = _write(pd.DataFrame([_bundled()]), tmp_path / "cases.csv")
    out = tmp_path / "results.csv"

    def denied(path, *_, **__):
        raise PermissionError(errno.EACCES, "Permission denied", str(path))

    monkeypatch.setattr(table_files, "open", denied, raising=False)
    err = _refused(capsys, src, "-o", out)
    assert f"{out}: permission denied" in err and ".tmp" not in err, err
    assert not out.exists()
