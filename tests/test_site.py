"""A site's go/no-go map (terra.io.site, terra.site, terra.reports.site_map, --site).

Sites here are small synthetic ones written by the tests (labelled so), and the bundled
synthetic example; each point's go/no-go is checked against terra.machine.operate called
directly on that point's soil.
"""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from terra import machine as mc_, site as on_site
from terra.cli import main
from terra.io.errors import InputError
from terra.io.machine import read_machine
from terra.io.paper import bundled, table2
from terra.io.site import read_site, soil_types
from terra.reports import site_map

from conftest import KGF_CM2

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DUMPER = EXAMPLES / "dumper.yaml"
EXAMPLE_SITE = EXAMPLES / "site-synthetic.csv"
TIRE = "66x43-25-6PR-SupTG"
HEADER = "x [m],y [m],soil_type,water_content,cone_index [kgf/cm**2]\n"


def write(tmp_path, text, name="site.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def dumper():
    return read_machine(DUMPER)


# --- reading --------------------------------------------------------------------------

def test_a_type_and_water_content_interpolate_adhesion_and_friction(tmp_path):
    types = soil_types()
    ws, c, phi, ids = types["volcanic clay"]
    mid = float(0.5 * (ws[0] + ws[1]))
    text = ("x [m],y [m],soil,soil_type,water_content,cone_index [kgf/cm**2]\n"
            f"0,0,,volcanic clay,{ws[0]:g},3\n1,0,,Volcanic  Clay,{mid!r},3\n"
            f"0,1,,volcanic_clay,{ws[-1]:g},3\n1,1,volcanic-clay-w98.2,,,3\n")
    site = read_site(write(tmp_path, text))
    values = [dict(s.values) for s in site.soils]
    # at a Table 2 soil's own w: that soil's c′ and φ′, exactly, and it supplies the rest
    assert values[0]["adhesion"] == c[0] and values[0]["friction_angle"] == phi[0]
    assert site.soils[0].ident == ids[0] and site.soils[2].ident == ids[-1]
    # halfway between two: their mean; the base soil is one of the two
    assert values[1]["adhesion"] == pytest.approx(0.5 * (c[0] + c[1]), rel=1e-12)
    assert values[1]["friction_angle"] == pytest.approx(0.5 * (phi[0] + phi[1]), rel=1e-12)
    assert site.soils[1].ident in ids[:2]
    # a soil id: that soil, only its strength given
    assert site.soils[3].ident == "volcanic-clay-w98.2" and set(values[3]) == {"cone_index"}
    assert site.interpolated.tolist() == [True, True, True, False]
    np.testing.assert_allclose(site.cone_index, 3 * KGF_CM2, rtol=1e-12)
    assert "interpolated" in site.basis[1] and site.basis[3] == "volcanic clay, w = 98.2 %"


def test_the_types_are_table_2s():
    t2 = table2()
    types = soil_types()
    assert set(types) == set(t2["soil"])
    for kind, (ws, c, phi, ids) in types.items():
        assert list(ws) == sorted(t2.loc[t2["soil"] == kind, "water_content"])
        np.testing.assert_array_equal(c, bundled("soil")[0].loc[ids, "adhesion"])


def test_lat_lon_bare_numbers_are_degrees_and_a_unit_converts(tmp_path):
    site = read_site(write(tmp_path, "lat,lon [rad],soil,q [kPa]\n"
                                     f"35.5,{float(np.radians(139.25))!r},sandy-loam-w6.9,150\n"))
    assert site.geographic and site.y[0] == pytest.approx(35.5)
    assert site.x[0] == pytest.approx(139.25, rel=1e-12)
    assert site.q[0] == pytest.approx(150e3)


BAD = [
    ("x [m],soil,q [kPa]\n0,sandy-loam-w6.9,100\n", "no coordinates"),
    ("x [m],lat,y [m],soil,q [kPa]\n0,1,2,sandy-loam-w6.9,100\n", "no coordinates"),
    ("x,y [m],soil,q [kPa]\n0,0,sandy-loam-w6.9,100\n", "row 1: x: '0'"),
    ("lat,lon,soil,q [kPa]\n95,0,sandy-loam-w6.9,100\n", "row 1: lat: '95'"),
    ("x [m],y [m],soil\n0,0,sandy-loam-w6.9\n", "no soil strength"),
    ("x [m],y [m],q [kPa]\n0,0,100\n", "no soil"),
    (HEADER + "0,0,volcanic clay,90,3\n5,0,peat,90,3\n", "row 2: soil_type: 'peat'"),
    (HEADER + "0,0,volcanic clay,70,3\n", "row 1: water_content: '70'"),
    (HEADER + "0,0,,,3\n", "row 1: soil_type: missing"),
    (HEADER + "0,0,volcanic clay,90,-3\n", "row 1: cone_index [kgf/cm**2]: '-3'"),
    ("x [m],y [m],soil,soil_type,water_content,q [kPa]\n0,0,sandy-loam-w6.9,sandy loam,8,90\n",
     "row 1: soil_type: given with soil 'sandy-loam-w6.9'"),
    ("x [m],y [m],soil,q [kPa]\n0,0,sandy-loam-w6,100\n", "row 1: soil: 'sandy-loam-w6'"),
    ("x [m],y [m],soil,q [kPa],colour\n0,0,sandy-loam-w6.9,100,red\n", "colour"),
    ("x [m],y [m],soil_type,cone_index [kPa]\n0,0,sandy loam,300\n", "water_content"),
]


@pytest.mark.parametrize("text, words", BAD)
def test_a_bad_site_file_is_one_line_naming_the_row_and_field(tmp_path, capsys, text, words):
    site = write(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_site(site)
    assert words in str(err.value) and str(site) in str(err.value), str(err.value)
    code = main(["select", str(DUMPER), "--soils", "sandy-loam-w6.9", "--tires", TIRE,
                 "--site", str(site), "-o", str(tmp_path / "out.csv")])
    out = capsys.readouterr().err.strip()
    assert code == 2 and len(out.splitlines()) == 1 and words in out, out
    assert "Traceback" not in out and not (tmp_path / "out.csv").exists()


# --- the grid and the share -----------------------------------------------------------

def test_a_grid_is_every_node_of_regular_steps_once():
    x, y = np.meshgrid([0.0, 10.0, 20.0], [5.0, 7.5])
    xs, ys, cell = on_site.grid_of(x.ravel()[::-1], y.ravel()[::-1])
    assert xs.tolist() == [0, 10, 20] and ys.tolist() == [5, 7.5]
    assert cell.tolist() == list(range(6))[::-1]
    assert on_site.grid_of(x.ravel()[1:], y.ravel()[1:]) is None           # one missing
    assert on_site.grid_of([0, 1, 3, 0, 1, 3], [0, 0, 0, 1, 1, 1]) is None  # uneven steps
    assert on_site.grid_of([0, 1, 0, 1], [0, 0, 0, 0]) is None             # one row


def _soft_and_firm(tmp_path, coordinates, header="x [m],y [m]"):
    """A synthetic site: alternate points very soft and firm, on one Table 2 soil."""
    rows = [f"{a},{b},volcanic-clay-w98.2,{1.2 if i % 2 else 4.5}"
            for i, (a, b) in enumerate(coordinates)]
    return read_site(write(tmp_path, f"{header},soil,cone_index [kgf/cm**2]\n"
                                     + "\n".join(rows) + "\n"))


def test_each_points_go_is_the_machine_on_its_own_soil(tmp_path, dumper):
    site = _soft_and_firm(tmp_path, [(0, 0), (25, 0), (0, 40), (30, 80)])  # not a grid
    pressures = np.array([1.0, 1.6]) * KGF_CM2
    r = on_site.on_site(dumper, site, TIRE, pressures)
    assert r.grid is None and r.share_of == "points"
    direct = mc_.operate(dumper, site.soils, pressures, [TIRE], with_limits=False)
    ok = (direct.state[0] == mc_.MOVES) & direct.deflection_within[0]
    assert r.go.tolist() == ok.any(axis=1).tolist() == [True, False, True, False]
    for i in np.flatnonzero(r.go):   # the least-energy pressure of those it moves at
        cost = np.where(ok[i], direct.energy_per_metre[0, i], np.inf)
        assert r.pressure[i] == pressures[np.argmin(cost)]
    assert r.share_no_go == 0.5
    assert all(r.why[~r.go]) and not any(r.why[r.go])
    table = on_site.frame(r, "paper")
    assert table["go [-]"].tolist() == ["go", "no-go", "go", "no-go"]
    np.testing.assert_allclose(table["cone_index [kgf/cm**2]"], [4.5, 1.2, 4.5, 1.2])


def test_on_a_lat_lon_grid_the_share_is_of_area_weighted_by_cos_lat(tmp_path, dumper):
    lats, lons = (0.0, 60.0), (10.0, 10.5)
    coordinates = [(lat, lon) for lat in lats for lon in lons]  # soft at lon 10.5
    site = _soft_and_firm(tmp_path, coordinates, "lat,lon")
    r = on_site.on_site(dumper, site, TIRE, np.array([1.2]) * KGF_CM2)
    assert r.grid is not None and r.share_of == "area" and r.go.tolist() == [True, False] * 2
    # cells at 60° are half as large as at the equator: (1 + 0.5) / (2 × (1 + 0.5)) of area
    assert r.share_no_go == pytest.approx(0.5, rel=1e-12)
    firm_north = _soft_and_firm(tmp_path, [(0.0, 10.0), (0.0, 10.5), (60.0, 10.5),
                                           (60.0, 10.0)], "lat,lon")   # soft: 2nd and 4th
    r = on_site.on_site(dumper, firm_north, TIRE, np.array([1.2]) * KGF_CM2)
    assert r.go.tolist() == [True, False, True, False]
    assert r.share_no_go == pytest.approx((1 + np.cos(np.radians(60))) / (
        2 + 2 * np.cos(np.radians(60))), rel=1e-12)


def test_with_uncertainty_a_go_point_moves_with_probability_95(tmp_path, dumper):
    site = read_site(EXAMPLE_SITE)
    from terra.selection import select
    sel = select(dumper, ["volcanic-clay-w98.2", "volcanic-clay-w115.5"], tires=[TIRE])
    sure = on_site.for_selection(sel, site, samples=40, seed=3)
    plain = on_site.for_selection(sel, site)
    assert sure.probability is not None and plain.probability is None
    assert (sure.probability[sure.go] >= 0.95).all()
    assert (sure.probability[~sure.go] < 0.95).all()
    # asking for 95 % can only turn go points into no-go ones (none the other way here)
    assert sure.share_no_go >= plain.share_no_go and 0 < plain.share_no_go < 1


# --- the bundled example, the command and the figure ---------------------------------

def test_terra_select_site_writes_every_point(tmp_path, capsys, dumper):
    out = tmp_path / "sel.csv"
    code = main(["select", str(DUMPER), "--soils", "volcanic-clay-w98.2,sandy-loam-w12.9",
                 "--tires", f"{TIRE},23.5-25-12PR-Y103", "--site", str(EXAMPLE_SITE),
                 "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    table = pd.read_csv(tmp_path / "sel-site.csv")
    site = read_site(EXAMPLE_SITE)
    assert len(table) == len(site) == 425 and table["row [-]"].tolist() == list(range(1, 426))
    share = (table["go [-]"] == "no-go").mean()
    assert f"no-go on {share:.1%} of its area" in err and "written to" in err
    assert 0.05 < share < 0.5     # the example has a soft valley, and firm ground beside it
    go = table["go [-]"] == "go"
    # no-go where the soil is soft: every no-go point is softer than the firmest go point
    assert table.loc[~go, "cone_index [Pa]"].max() < table.loc[go, "cone_index [Pa]"].max()
    assert main(["select", str(DUMPER), "--soils", "all", "--site-output", "x.csv",
                 "-o", str(out)]) == 2
    assert "--site-output is not allowed without --site" in capsys.readouterr().err


def test_the_map_and_its_words(dumper):
    from terra.selection import select
    sel = select(dumper, ["volcanic-clay-w98.2"], tires=[TIRE])
    r = on_site.for_selection(sel, read_site(EXAMPLE_SITE))
    lines = site_map.site_lines(r)
    assert "synthetic example: not measured" in lines[0] and "25 × 17 grid" in lines[0]
    assert f"{(~r.go).sum()} of 425 points" in lines[2]
    no, go = site_map.boundary(r)
    assert no == r.site.cone_index[~r.go].max() and go == r.site.cone_index[r.go].min()
    alt = site_map.site_alt(r)
    assert f"up to {no / KGF_CM2:.3g} kgf/cm²" in alt
    import matplotlib
    matplotlib.use("Agg")
    fig = site_map.plot_site(r)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x [m]" and "no-go on" in ax.get_title()
    import matplotlib.pyplot as plt
    plt.close(fig)


def test_the_example_site_is_what_its_script_writes(tmp_path):
    import runpy
    script = runpy.run_path(str(EXAMPLES / "make_site_synthetic.py"))
    script["main"](tmp_path / "again.csv")
    assert (tmp_path / "again.csv").read_bytes() == EXAMPLE_SITE.read_bytes()
    assert read_site(EXAMPLE_SITE).source == "synthetic example: not measured"
