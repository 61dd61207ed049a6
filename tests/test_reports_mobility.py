"""The design report's mobility: the go/no-go maps' cells, page one's line on the softest
soil crossed, the summary record, the efficiency curve (terra.reports.mobility_map and
mobility_text). Cheap: no report is built here (test_reports_build.py builds them)."""

import re

import numpy as np
import pytest

from terra import mobility as mb, mobility_spread
from terra.equations.cone_index import cone_index_from_radial_stress, radial_stress_from_cone_index
from terra.io import cases
from terra.model import predict, rigid_ground
from terra.reports import design, mobility_map as M, mobility_text as T, page_one, text
from terra.uncertainty import case_ranges

from conftest import KGF_CM2

#: A case of each kind the maps must get right: mobile, immobilised towed, immobilised at
#: every slip, a required pull with a maximum sinkage and slip, δ and R0/W given directly,
#: and a soft carcass whose lightest pressures and heaviest loads put δ beyond the radius.
CASES = {
    "elastic": dict(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
                    inflation_pressure="1.2 kgf/cm**2"),
    "towed-stuck": dict(tire="10.00-20-10PR-FG", soil="volcanic-clay-w75.5"),
    "stuck": dict(tire="10.00-20-10PR-FG", soil="volcanic-clay-w115.5"),
    "demand": dict(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2", required_pull="300 kgf",
                   maximum_slip=0.3, maximum_sinkage="8 cm"),
    "direct": dict(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
                   inputs={"deflection": "7 cm", "rigid_rolling_resistance_coefficient": 0.03}),
    "outside": dict(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9", load="1500 kgf",
                    inflation_pressure="0.2 kgf/cm**2",
                    overrides={"carcass_pressure": "0.05 kgf/cm**2"}),
}
SEED = design.BAND_SEED

pytestmark = pytest.mark.xdist_group("report-mobility")


@pytest.fixture(scope="module")
def designs():
    return {k: design.design(design.build_case(**c)) for k, c in CASES.items()}


@pytest.fixture(scope="module")
def maps(designs):
    """Every case's two maps, without the probability (cheap); the probability separately."""
    return {k: M.mobility_maps(d, samples=0) for k, d in designs.items()}


def _demand(d):
    return mb.table_demand(d.table)


def _at(d, m, row, q, slip):
    """terra.predict itself at one cell: the row's load or pressure, q, a slip."""
    tire, soil, load, _, law, k = cases.replaced(d.arguments, **{m.axis: m.values[row]}, q=q,
                                                 slip=slip)
    return predict(tire, soil, load, slip, law, k)


@pytest.mark.parametrize("name", list(CASES))
def test_every_cell_is_what_the_model_gives_at_its_coordinates(designs, maps, name):
    """Each cell's outcome is terra.predict's at its load (or pressure) and q = eq. 31 of
    its CI: towed, not immobilised and within maximum_sinkage; at s = maximum_slip, not
    immobilised, within it and pulling required_pull; outside the model where δ ≥ r."""
    d = designs[name]
    demand = _demand(d)
    pull, smax, depth = (float(np.asarray(getattr(demand, f))[0])
                         for f in ("required_pull", "maximum_slip", "maximum_sinkage"))
    within = (lambda z: True) if np.isnan(depth) else (lambda z: z <= depth)  # noqa: E731
    rng = np.random.default_rng(len(name))
    seen = set()
    for m in maps[name]:
        assert m.outcome.shape == (M.MAP_CELLS, M.MAP_CELLS)
        for row, col in zip(rng.integers(0, M.MAP_CELLS, 40), rng.integers(0, M.MAP_CELLS, 40)):
            q = float(radial_stress_from_cone_index(m.cone_index[col]))
            tire, _, load, *_ = cases.replaced(d.arguments, **{m.axis: m.values[row]})
            deflection, _ = rigid_ground(tire, load)
            if deflection >= 0.5 * d.value("diameter"):
                assert m.outcome[row, col] == M.OUTSIDE
                seen.add(M.OUTSIDE)
                continue
            towed, driven = _at(d, m, row, q, 0.0), _at(d, m, row, q, smax)
            moves = towed.state != "immobilised" and within(towed.sinkage)
            drives = (driven.state != "immobilised" and within(driven.sinkage)
                      and driven.net_drawbar_pull >= pull)
            assert m.outcome[row, col] == (M.TOWED_ONLY if moves else M.NEITHER) + 2 * drives
            seen.add(int(m.outcome[row, col]))
    assert len(seen) >= 2                    # the maps show a boundary, not one colour


def test_the_maps_agree_with_terra_mobility_on_whole_rows(designs, maps):
    """All cells of a row against terra.mobility.moves_at; each row's limits against
    terra.mobility.limits of that row alone; the case's row is the case."""
    d = designs["demand"]
    demand = _demand(d)
    for m in maps["demand"]:
        row = 7
        args = mb.flat_arguments(cases.replaced(d.arguments, **{m.axis: m.values[row]}))
        q = radial_stress_from_cone_index(m.cone_index)[None, :]
        towed, driven = mb.moves_at(args, demand, q)
        assert np.array_equal(m.outcome[row], np.where(towed[0], 1, 0) + 2 * driven[0])
        q_towed, q_self, _ = mb.limits(args, demand)
        assert (m.towed_q[row], m.self_q[row]) == (q_towed[0], q_self[0])
        assert m.values[m.case_row] == d.value(m.axis)
        own = mb.mobility(d.arguments, demand)
        assert m.self_q[m.case_row] == own.minimum_q_self_propelled[0]
        assert m.own_soil[m.case_row] == mb.moves_at(mb.flat_arguments(d.arguments), demand,
                                                     np.array([d.value("q")]))[1][0]


def test_the_ci_range_shows_both_limits_and_the_case(designs, maps):
    for name, (load, pressure) in maps.items():
        d = designs[name]
        lo, hi = load.cone_index[[0, -1]]
        assert np.array_equal(load.cone_index, pressure.cone_index)
        own = M.own_cone_index(d)
        limits = [v for v in (load.towed_limit[load.case_row], load.self_limit[load.case_row])
                  if np.isfinite(v)]
        assert all(lo < v < hi for v in limits + [own]), name


def test_direct_deflection_is_held_along_both_axes_and_said(designs, maps):
    d = designs["direct"]
    load, pressure = maps["direct"]
    assert load.held == pressure.held == ("deflection", "rigid_rolling_resistance_coefficient")
    for m in (load, pressure):
        tire, _, w, *_ = cases.replaced(d.arguments, **{m.axis: m.values})
        assert np.allclose(rigid_ground(tire, w)[0], 0.07)
    assert "δ and R0/W, given directly, are held at their values" in T.maps_caption(d, maps["direct"])
    assert maps["elastic"][0].held == ()
    assert "held" not in T.maps_caption(designs["elastic"], maps["elastic"])


def test_the_probability_contours_match_the_95_percent_figure(designs):
    """Along the case's row, the probability of self-propelling (the maps' cells, eq. 31's
    scatter drawn per cell) reaches 0.95 where the summary's p95 of
    minimum_cone_index_self_propelled says (the limits of the same samples)."""
    d = designs["elastic"]
    load, _ = M.mobility_maps(d, samples=M.MAP_SAMPLES, seed=SEED)
    p95 = M.case_limits(d, M.LIMIT_SAMPLES, SEED).percentile("minimum_cone_index_self_propelled", 2)
    row = load.probability[load.case_row]
    ci = load.cone_index[np.isfinite(row)]
    p = row[np.isfinite(row)]
    assert p[0] < 0.05 and p[-1] > 0.95 and (np.diff(p) >= -0.02).all()
    crossing = np.interp(0.95, p, ci)                 # p rises along the row
    step = ci[1] / ci[0]
    assert crossing / step < p95 < crossing * step, (crossing / KGF_CM2, p95 / KGF_CM2)
    # and the cells are terra.mobility_spread's own, for one cell
    col = int(np.flatnonzero(np.isfinite(row))[len(p) // 2])
    args = mb.flat_arguments(cases.replaced(d.arguments, load=load.values[load.case_row]))
    alone = mobility_spread.probability_self_propelled(
        args, case_ranges(d.table), _demand(d), M.MAP_SAMPLES, SEED,
        cone_index=load.cone_index[[col]])
    assert alone[0] == row[col]


def _number(text_, before):
    """The number written right after ``before`` in ``text_``."""
    return float(re.search(re.escape(before) + r"\s*([\d.]+)", text_).group(1))


@pytest.mark.parametrize("name", ["elastic", "towed-stuck", "stuck", "demand"])
def test_the_summary_line_gives_the_mobility_values(designs, maps, name):
    d = designs[name]
    demand = _demand(d)
    own = mb.mobility(d.arguments, demand)
    spread = mobility_spread.spread_arguments(d.arguments, case_ranges(d.table), demand,
                                              M.LIMIT_SAMPLES, SEED)
    c = M.case_limits(d, M.LIMIT_SAMPLES, SEED, maps[name])
    _, line, note = T.softest_soil(d, c, maps[name][1])
    ci_self = own.minimum_cone_index_self_propelled[0] / KGF_CM2
    ci_towed = own.minimum_cone_index_towed[0] / KGF_CM2
    p95 = spread.percentiles["minimum_cone_index_self_propelled"][0][2] / KGF_CM2
    if c.self_here and c.towed_here:
        assert _number(line, "down to CI ≈") == pytest.approx(ci_self, abs=0.005)
        assert _number(line, "towed down to") == pytest.approx(ci_towed, abs=0.005)
    else:
        needs = [float(v) for v in re.findall(r"CI ≥ ([\d.]+)", line)]
        wanted = ([] if c.towed_here else [ci_towed]) + ([] if c.self_here else [ci_self])
        assert needs == pytest.approx(wanted, abs=0.005)
        q = d.value("q")
        for limit, share in zip([own.minimum_q_towed[0], own.minimum_q_self_propelled[0]],
                                re.findall(r"q ([\d.]+) % higher", line)):
            assert float(share) == pytest.approx(100 * (limit / q - 1), rel=0.05)
        if not c.towed_here:
            assert ("driving is enough" in line) == c.self_here
            assert ("driving is not enough" in line) == (not c.self_here)
    assert f"{p95:.2f} with 95 % confidence" in line
    assert "at most 30 % slip, pulling 300 kgf" in line if name == "demand" else \
        "at most 20 % slip (assumed)" in line
    assert f"CI {M.own_cone_index(d) / KGF_CM2:.2f} by eq. 31" in note
    # the summary record carries the same values, in SI exactly
    fields = T.summary_fields(c)
    assert fields["minimum_cone_index_self_propelled_Pa"] == own.minimum_cone_index_self_propelled[0]
    assert fields["minimum_cone_index_towed_Pa"] == own.minimum_cone_index_towed[0]
    assert fields["minimum_cone_index_self_propelled_p95_kgf_cm2"] == p95
    assert fields["probability_self_propelled"] == spread.probability_self_propelled[0]
    for key in ("operating_slip", "tractive_efficiency", "maximum_tractive_efficiency"):
        value = getattr(own, key)[0]
        assert fields[key] == (None if np.isnan(value) else value)


def test_a_tire_that_does_not_self_propel_says_which_pressures_would():
    d = design.design(design.build_case(**dict(CASES["elastic"], inflation_pressure=None,
                                              required_pull="500 kgf")))
    maps = M.mobility_maps(d, samples=0)
    c = M.case_limits(d, None, maps=maps)
    intervals, span = M.pressures_self_propelling(maps[1])
    _, line, _ = T.softest_soil(d, c, maps[1])
    assert not c.self_here and c.towed_here and "does not self-propel here" in line
    assert intervals and span == (maps[1].values[0], maps[1].values[-1])
    for low, high in intervals:
        assert f"{low / KGF_CM2:.3g}–{high / KGF_CM2:.3g}" in line
        # at those pressures, on this very soil, it does
        args = mb.flat_arguments(cases.replaced(d.arguments,
                                                inflation_pressure=np.array([low, high])))
        assert mb.moves_at(args, _demand(d), args[1].radial_stress)[1].all()


def test_page_one_has_the_line_and_the_record_its_fields(designs):
    d = designs["elastic"]
    case = design.build_case(**CASES["elastic"])
    spread = design.result_spread(d, 200, SEED)
    facts = text.summary_facts(d, spread)
    box = page_one.summary_box(d, case, spread, facts)
    assert 'class="terra-summary-row terra-summary-softest"' in box
    assert "Softest soil crossed" in box and "with 95 % confidence" in box
    record = text.summary(d, case, spread, facts)
    assert record["minimum_cone_index_self_propelled_kgf_cm2"] == pytest.approx(
        float(mb.mobility(d.arguments).minimum_cone_index_self_propelled[0]) / KGF_CM2, rel=1e-12)
    assert record["maximum_slip"] == mb.MAXIMUM_SLIP and record["required_pull_kgf"] == 0
    # without uncertainty: no contours and no 95 % figure, said nowhere
    bare = text.summary_facts(d, None)
    assert bare["limits"].spread is None and not np.isfinite(bare["maps"][0].probability).any()
    assert "confidence" not in T.softest_soil(d, bare["limits"])[1]


def test_the_efficiency_curve_and_its_operating_point(designs):
    """The curve beside the pull is terra.mobility's tractive efficiency at each slip; the
    operating point sits on it at the required pull."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from terra.reports import plots

    d = designs["demand"]
    sweep = design.slip_sweep(d)
    r = predict(*cases.replaced(d.arguments, slip=sweep.index.values))
    np.testing.assert_array_equal(sweep["tractive_efficiency"],
                                  mb.tractive_efficiency(r, sweep.index.values, d.value("diameter")))
    c = M.case_limits(d, None)
    with matplotlib.rc_context(plots.REPORT_STYLE):
        fig = plots.slip_curves(d, (0.0, 1.0), 200, SEED, c)
    pull_ax, te_ax = fig.axes[0], fig.axes[1]
    slip, te = c.value("operating_slip"), c.value("tractive_efficiency")
    marks = {ln.get_label(): ln.get_xydata()[0] for ax in (pull_ax, te_ax) for ln in ax.lines
             if ln.get_marker() == "o"}
    assert any(np.allclose(xy, [100 * slip, 300.0]) for xy in marks.values()), marks
    assert any(np.allclose(xy, [100 * slip, 100 * te]) for xy in marks.values()), marks
    assert 0 < te <= c.value("maximum_tractive_efficiency") <= 1
    plt.close(fig)


def test_the_maps_figure_draws_every_case(designs, maps):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from terra.reports import plots

    for name, d in designs.items():
        with matplotlib.rc_context(plots.REPORT_STYLE):
            fig = M.maps_figure(d, maps[name])
            fig.canvas.draw()
            box, renderer = fig.bbox, fig.canvas.get_renderer()
            for artist in fig.axes + fig.legends:
                extent = artist.get_tightbbox(renderer)
                assert box.x0 - 1 <= extent.x0 and extent.x1 <= box.x1 + 1, (name, artist)
                assert box.y0 - 1 <= extent.y0 and extent.y1 <= box.y1 + 1, (name, artist)
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert "this case" in labels and any("(empirical)" in t for t in labels)
        assert ("outside the model (δ ≥ r)" in labels) == (name == "outside")
        plt.close(fig)
        alt = T.maps_alt(d, maps[name], M.case_limits(d, None, maps=maps[name]))
        assert len(alt) > 100 and alt.endswith(".")


def test_the_limits_on_a_cone_index_axis_are_eq_31_of_the_q_limits(maps):
    m = maps["elastic"][0]
    np.testing.assert_array_equal(m.self_limit, cone_index_from_radial_stress(m.self_q))
    finite = np.isfinite(m.self_q)
    assert finite.sum() > M.MAP_CELLS // 2
    # a heavier load needs a firmer soil, towed
    towed = m.towed_q[np.isfinite(m.towed_q)]
    assert (np.diff(towed) > 0).all()


@pytest.mark.parametrize("given, message", [
    ({"required_pull": "-5 kgf"}, "required_pull: '-5 kgf' is not allowed; allowed: ≥ 0 N"),
    ({"required_pull": "500"}, "required_pull: '500' is not allowed; allowed: a value with a unit"),
    ({"maximum_slip": 1.5}, "maximum_slip: '1.5' is not allowed; allowed: > 0 and ≤ 1"),
    ({"maximum_sinkage": "0 cm"}, "maximum_sinkage: '0 cm' is not allowed; allowed: > 0 m")])
def test_the_notebook_demand_goes_through_the_input_layer(given, message):
    """The notebook's required_pull, maximum_slip and maximum_sinkage are checked as a
    cases file's columns are: one line naming the input, its value and what is allowed."""
    from terra.io.errors import InputError

    with pytest.raises(InputError) as err:
        design.design(design.build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
                                        **given))
    assert str(err.value).startswith(message)
