"""Choosing tires and pressures (terra.selection, ``terra select``).

Small subsets: the bundled dumper on 3 tires × 2 soils × 4 pressures, checked against
terra.machine.operate called directly on the same cases.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from terra import machine as mc_
from terra import selection
from terra.cli import main
from terra.io.machine import read_machine

from conftest import KGF_CM2

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TIRES = ("23.5-25-12PR-Y103", "66x43-25-6PR-SupTG", "14.00-24-10PR-FG")
SOILS = ("volcanic-clay-w98.2", "sandy-loam-w12.9")
PRESSURES = np.array([0.8, 1.2, 1.6, 2.0]) * KGF_CM2
ARGS = ["--soils", ",".join(SOILS), "--tires", ",".join(TIRES),
        "--pressures", "0.8:2.0:0.4 kgf/cm**2"]


@pytest.fixture(scope="module")
def dumper():
    return read_machine(EXAMPLES / "dumper.yaml")


@pytest.fixture(scope="module")
def chosen(dumper):
    return selection.select(dumper, SOILS, PRESSURES, TIRES)


def test_the_chosen_pressure_is_the_least_energy_moving_one_within_the_limit(dumper, chosen):
    r = mc_.operate(dumper, SOILS, PRESSURES, TIRES, with_limits=False)
    ok = (r.state == mc_.MOVES) & r.deflection_within
    for t in range(len(TIRES)):
        for s in range(len(SOILS)):
            if not ok[t, s].any():
                assert chosen.chosen[t, s] == -1
                continue
            p = chosen.chosen[t, s]
            assert ok[t, s, p]
            assert r.energy_per_metre[t, s, p] == np.nanmin(
                np.where(ok[t, s], r.energy_per_metre[t, s], np.nan))
            assert chosen.energy[t, s] == pytest.approx(r.energy_per_metre[t, s, p], rel=1e-12)
    assert (chosen.chosen >= 0).sum() >= 3          # the subset has something to choose


def test_the_softest_soil_is_the_machine_limit_at_the_chosen_pressure(dumper, chosen):
    t, s = np.argwhere(chosen.chosen >= 0)[0]
    p = PRESSURES[chosen.chosen[t, s]]
    r = mc_.operate(dumper, [SOILS[s]], [p], [TIRES[t]])
    assert chosen.minimum_q[t, s] == pytest.approx(float(r.minimum_q[0, 0, 0]), rel=1e-9)


def test_a_tighter_deflection_limit_removes_the_low_pressures(dumper, chosen):
    r = chosen.result
    ratio = np.nanmax(r.axles["deflection_ratio"], axis=0)
    limit = float(np.nanmedian(ratio))
    tight = selection.select(replace(dumper, maximum_deflection_ratio=limit), SOILS,
                             PRESSURES, TIRES)
    assert np.array_equal(tight.within, ratio <= limit)
    assert tight.within.sum() < chosen.within.sum()
    picked = tight.chosen >= 0
    t, s = np.nonzero(picked)
    assert (ratio[t, s, tight.chosen[picked]] <= limit).all()


def test_the_ranking_orders_by_softest_soil_then_energy(chosen):
    everywhere = [t for t in range(len(TIRES)) if (chosen.chosen[t] >= 0).all()]
    assert sorted(chosen.order) == everywhere
    keys = [(chosen.softest[t], chosen.mean_energy[t]) for t in chosen.order]
    assert keys == sorted(keys)
    for t in chosen.order:
        assert chosen.softest[t] == pytest.approx(np.max(chosen.minimum_cone_index[t]))


def test_terra_select_writes_the_table_and_the_recommendation(tmp_path, capsys, chosen):
    out = tmp_path / "sel.csv"
    assert main(["select", str(EXAMPLES / "dumper.yaml"), *ARGS, "-o", str(out),
                 "--units", "paper"]) == 0
    err = capsys.readouterr().err
    frame = pd.read_csv(out)
    assert len(frame) == len(TIRES) * len(SOILS)
    assert "inflation_pressure [kgf/cm**2]" in frame and "energy_per_metre [kgf*m/m]" in frame
    best = chosen.order[0]
    assert f"Use tire {TIRES[best]} at" in err
    rows = frame[frame["tire [-]"] == TIRES[best]]
    assert (rows["rank [-]"] == 1).all()
    np.testing.assert_allclose(rows["inflation_pressure [kgf/cm**2]"],
                               PRESSURES[chosen.chosen[best]] / KGF_CM2, rtol=1e-9)


@pytest.mark.parametrize("extra, words", [
    (["--pressures", "2:1:0.1 kgf/cm**2"], "--pressures = 2:1:0.1 kgf/cm**2 is not allowed"),
    (["--pressures", "0.8:2:0.4"], "--pressures = 0.8:2:0.4 is not allowed"),
    (["--soils", "sandy-loam"], "did you mean 'sandy-loam-w6.9'"),
    (["--tires", "no-such-tire"], "'no-such-tire' is neither a bundled tire id nor a file"),
    (["--uncertainty", "0"], "--uncertainty = 0 is not allowed"),
    (["--seed", "3"], "--seed = 3 is not allowed"),
    (["--per-axle", "--uncertainty", "10"], "--per-axle is not allowed with --uncertainty"),
])
def test_bad_arguments_get_one_line(tmp_path, capsys, extra, words):
    args = ["select", str(EXAMPLES / "dumper.yaml"), *ARGS, *extra, "-o",
            str(tmp_path / "x.csv")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert words in err and "Traceback" not in err and len(err.splitlines()) == 1
    assert not (tmp_path / "x.csv").exists()


CATALOGUE = ("id,designation,diameter [mm],width [mm],deflection_offset [cm],"
             "deflection_coefficient [cm*(kgf/cm**2)/kgf],deflection_exponent [-],"
             "carcass_pressure [kgf/cm**2],hysteresis [1/cm]\n"
             "23.5-25-12PR-Y103,23.5-25 12PR,1617,587,,,,,\n")    # Table 1's own values


def test_a_catalogue_tire_of_table_1_is_that_tire(tmp_path, capsys, dumper):
    path = tmp_path / "tires.csv"
    path.write_text(CATALOGUE)
    out = tmp_path / "sel.csv"
    assert main(["select", str(EXAMPLES / "dumper.yaml"), "--soils", SOILS[0], "--tires",
                 str(path), "--pressures", "0.8:2.0:0.4 kgf/cm**2", "-o", str(out)]) == 0
    frame = pd.read_csv(out)
    direct = selection.select(dumper, SOILS[:1], PRESSURES, ["23.5-25-12PR-Y103"])
    assert frame["tire [-]"].tolist() == ["23.5-25-12PR-Y103"]
    assert frame["energy_per_metre [J/m]"][0] == pytest.approx(direct.energy[0, 0], rel=1e-12)


def test_a_catalogue_tire_not_in_table_1_needs_its_constants(tmp_path, capsys, dumper):
    path = tmp_path / "tires.csv"
    path.write_text(CATALOGUE + "my-tire,23.5-25 12PR,1625,597,,,,,\n")
    assert main(["select", str(EXAMPLES / "dumper.yaml"), "--soils", SOILS[0], "--tires",
                 str(path), "-o", str(tmp_path / "x.csv")]) == 2
    err = capsys.readouterr().err
    assert "tires.csv: row 2: tire: carcass_pressure: missing" in err
    # with its constants it computes, named by its id, h from its designation
    path.write_text(CATALOGUE + "my-tire,23.5-25 12PR,1625,597,0,0.0033,1,0.5,0.0073\n")
    out = tmp_path / "sel.csv"
    assert main(["select", str(EXAMPLES / "dumper.yaml"), "--soils", SOILS[0], "--tires",
                 str(path), "-o", str(out)]) == 0
    frame = pd.read_csv(out)
    assert set(frame["tire [-]"]) == {"23.5-25-12PR-Y103", "my-tire"}
    from terra.io.catalogue import read_catalogue
    mine = read_catalogue(path)[1]
    assert dict(mine.values)["section_height"] == pytest.approx(0.5 * (1.625 - 25 * 0.0254))


def test_a_soft_catalogue_tire_is_judged_at_the_machines_loads_not_a_stand_in(tmp_path,
                                                                                capsys):
    # a1 large: δ ≥ D/2 at 1000 kgf (the load a tire alone is checked at) but not near zero
    path = tmp_path / "tires.csv"
    header = CATALOGUE.splitlines()[0]
    path.write_text(f"{header}\nsoft,6.00-9 8PR,500,150,0,0.5,1,0.5,0.01\n")
    out = tmp_path / "sel.csv"
    assert main(["select", str(EXAMPLES / "dumper.yaml"), "--soils", SOILS[0], "--tires",
                 str(path), "-o", str(out)]) == 0
    err = capsys.readouterr().err
    assert "1000 kgf" not in err and "Warning" not in err, err
    frame = pd.read_csv(out)
    assert frame["pressures_within_deflection [-]"].tolist() == [0]
    assert "δ/h within 0.35" in frame["notes [-]"][0]
    # δ0 alone past the radius: wrong at any load, and the message names δ0
    path.write_text(f"{header}\nsoft,6.00-9 8PR,500,150,30,0.5,1,0.5,0.01\n")
    assert main(["select", str(EXAMPLES / "dumper.yaml"), "--soils", SOILS[0], "--tires",
                 str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "1000 kgf" not in err, err
    assert "row 1: tire: deflection_offset [cm]: near zero load δ = 30" in err, err


def test_per_axle_pressures_try_every_combination(dumper):
    sel = selection.select(dumper, SOILS[:1], PRESSURES[:3], TIRES[:1], per_axle=True)
    assert sel.pressures.shape == (9, 2)
    r = mc_.operate(dumper, SOILS[:1], sel.pressures, TIRES[:1], with_limits=False)
    ok = (r.state == mc_.MOVES) & r.deflection_within
    if ok.any():
        assert r.energy_per_metre[0, 0, sel.chosen[0, 0]] == np.nanmin(
            np.where(ok, r.energy_per_metre, np.nan))
        shared = selection.select(dumper, SOILS[:1], PRESSURES[:3], TIRES[:1])
        assert sel.energy[0, 0] <= shared.energy[0, 0] * (1 + 1e-12)


def test_with_uncertainty_a_chosen_pressure_moves_with_probability_95(dumper):
    sel = selection.select(dumper, SOILS[:1], PRESSURES, TIRES[:2], samples=32, seed=5)
    picked = sel.chosen >= 0
    t, s = np.nonzero(picked)
    assert (sel.probability[t, s, sel.chosen[picked]] >= selection.CONFIDENCE).all()
    assert np.isfinite(sel.percentiles["minimum_cone_index"][picked]).all()
    assert np.isnan(sel.percentiles["minimum_cone_index"][~picked]).all()


def test_no_soil_or_no_tire_is_a_sentence(dumper):
    with pytest.raises(ValueError, match="soils: none given; allowed: at least one"):
        selection.select(dumper, [], PRESSURES, TIRES)
    with pytest.raises(ValueError, match="tires: none given; allowed: at least one"):
        selection.select(dumper, SOILS, PRESSURES, [])
