"""Model against model (terra.analysis and terra.reports model_comparison): Fujimoto vs cone-index.

Everything compared here is a PREDICTION: no measured value is used or stood for. The
expected values are obtained independently of the module: Fujimoto's with
:func:`terra.io.cases.predict_case` one case at a time, the models' with the published
formulas written out by hand in the paper's units (kgf/cm², cm, kgf), from the bundled
Tables 1 and 2 as printed.
"""

import math
import re

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from terra.analysis import model_comparison as mc
from terra.analysis import validation
from terra.crosscheck import SHORT
from terra.io import paper
from terra.io.cases import predict_case
from terra.reports import model_comparison as report

from conftest import KGF

INCH_CM = 2.54
#: (tire, soil, Fujimoto's state towed): one case per state that has values.
CASES = [("10.00-20-10PR-FG", "sandy-loam-w6.9", "rigid"),
         ("14.00-24-10PR-FG", "sandy-loam-w6.9", "elastic"),
         ("64x31-25-12PR-G29", "volcanic-clay-w98.2", "firm")]
#: Immobilised at both slips, and immobilised towed only.
STUCK = ("10.00-20-10PR-FG", "volcanic-clay-w115.5")
STUCK_TOWED = ("10.00-20-10PR-FG", "volcanic-clay-w75.5")


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("model-comparison")


@pytest.fixture(scope="module")
def comparison():
    return mc.compare_models()


def case_id(tire, soil):
    return f"{tire} on {soil}"


def by_hand(tire, soil, deflection_cm):
    """The models' values by hand from Tables 1 and 2 [kgf, kgf·m], at s = 0 and s = 1."""
    t, s = paper.table1().loc[tire], paper.table2().loc[soil]
    d, b = t["diameter"] / 10.0, t["width"] / 10.0            # mm → cm
    load, ci = t["load"], s["cone_index"]                      # kgf, kgf/cm²
    rim = float(re.match(r"[^-]+-(\d+)", t["designation"]).group(1))
    h = (d - rim * INCH_CM) / 2.0
    cn = ci * b * d / load                                     # Wismer–Luth Cn
    bn = cn * (1 + 5 * deflection_cm / h) / (1 + 3 * b / d)    # Brixius Bn
    nc = cn / (1 - deflection_cm / h) ** 1.5 / (1 + b / d) ** 0.75   # VTI Nc
    torque_ratio = 0.75 * (1 - math.exp(-0.3 * cn * 1.0))
    return {
        "wismer_luth_motion_resistance": (1.2 / cn + 0.04) * load,
        "brixius_motion_resistance": (1 / bn + 0.04) * load,
        "vti_motion_resistance": (5.07 / nc ** 1.71 + 0.011) * load,
        "wismer_luth_net_pull": (torque_ratio - 1.2 / cn - 0.04) * load,
        "wismer_luth_torque": torque_ratio * load * (d / 2 - deflection_cm) / 100.0,
    }


def pair_rows(comparison, quantity, fujimoto, model):
    p = comparison.pairs
    return p[(p["quantity"] == quantity) & (p["fujimoto"] == fujimoto) & (p["model"] == model)]


def test_the_matrix_is_every_table1_tire_on_every_table2_soil(comparison):
    tires, soils = paper.tire_ids(), paper.soil_ids()
    assert len(tires) == 13 and len(soils) == 8
    assert comparison.n_cases == 104
    expected = {(t, s) for t in tires for s in soils}
    assert set(zip(comparison.cases["tire"], comparison.cases["soil"])) == expected
    assert comparison.errors == []
    loads = paper.table1()["load"]
    assert_allclose(comparison.cases["load"], loads.loc[comparison.cases["tire"]].to_numpy())
    assert_allclose(comparison.cases["cone_index"],
                    paper.table2()["cone_index"].loc[comparison.cases["soil"]].to_numpy())


@pytest.mark.parametrize("tire, soil, state", CASES)
def test_ratios_are_fujimoto_over_model_recomputed_independently(comparison, tire, soil, state):
    towed = predict_case({"tire": tire, "soil": soil})
    driven = predict_case({"tire": tire, "soil": soil, "slip": 1.0})
    assert towed.state == state
    hand = by_hand(tire, soil, towed.deflection * 100.0)
    fujimoto = {"rolling_resistance": towed.rolling_resistance / KGF,
                "net_drawbar_pull": driven.net_drawbar_pull / KGF,
                "drawbar_pull": driven.drawbar_pull / KGF,
                "torque": driven.torque / KGF}                 # N·m → kgf·m
    checks = [("rolling_resistance", "rolling_resistance", "wismer-luth",
               "wismer_luth_motion_resistance"),
              ("rolling_resistance", "rolling_resistance", "brixius", "brixius_motion_resistance"),
              ("rolling_resistance", "rolling_resistance", "vti", "vti_motion_resistance"),
              ("pull", "net_drawbar_pull", "wismer-luth", "wismer_luth_net_pull"),
              ("pull", "drawbar_pull", "wismer-luth", "wismer_luth_net_pull"),
              ("torque", "torque", "wismer-luth", "wismer_luth_torque")]
    for quantity, field, model, column in checks:
        row = pair_rows(comparison, quantity, field, model)
        row = row[row["test_id"] == case_id(tire, soil)]
        assert len(row) == 1
        assert row["state"].item() == state
        assert_allclose(row["fujimoto_value"].item(), fujimoto[field], rtol=1e-9)
        assert_allclose(row["model_value"].item(), hand[column], rtol=1e-9)
        ratio = row["fujimoto_value"].item() / row["model_value"].item()
        assert_allclose(ratio, fujimoto[field] / hand[column], rtol=1e-9)


def test_ratio_summary_is_median_min_max_of_fujimoto_over_model(comparison):
    """Wismer–Luth TF by hand for all 104 cases; Fujimoto R′ from the cases table."""
    cases = comparison.cases
    t1, t2 = paper.table1().loc[cases["tire"]], paper.table2().loc[cases["soil"]]
    cn = (t2["cone_index"].to_numpy() * t1["width"].to_numpy() / 10
          * t1["diameter"].to_numpy() / 10 / t1["load"].to_numpy())
    tf = (1.2 / cn + 0.04) * t1["load"].to_numpy()
    ratio = cases["fujimoto_rolling_resistance"].to_numpy() / tf
    keep = cases["state_towed"].to_numpy() != "immobilised"
    assert np.isfinite(ratio[keep]).all() and np.isnan(ratio[~keep]).all()
    summary = mc.ratio_summary(comparison)
    row = summary.loc[("rolling_resistance", "rolling_resistance", "wismer-luth")]
    assert row["n"] == keep.sum() == 92
    assert_allclose([row["median"], row["min"], row["max"]],
                    [np.median(ratio[keep]), ratio[keep].min(), ratio[keep].max()], rtol=1e-12)
    # every pair: the summary against the division done here from the cases table
    for pair in mc.PAIRS:
        state = cases["state_towed" if pair.slip == 0 else "state_driven"].to_numpy()
        f = cases[f"fujimoto_{pair.fujimoto}"].to_numpy()[state != "immobilised"]
        m = cases[pair.column].to_numpy()[state != "immobilised"]
        r = f / m
        same = r[r > 0]                 # a ratio across a change of sign is left out
        got = summary.loc[pair.key]
        assert got["n"] == len(same)
        assert_allclose([got["median"], got["min"], got["max"]],
                        [np.median(same), same.min(), same.max()], rtol=1e-12)
        assert got["n_opposite_sign"] == int((r < 0).sum())
    assert list(summary.index) == [p.key for p in mc.PAIRS]


def test_immobilised_cases_are_left_out_and_counted(comparison):
    for tire, soil in (STUCK, STUCK_TOWED):
        assert predict_case({"tire": tire, "soil": soil}).state == "immobilised"
    assert predict_case({"tire": STUCK[0], "soil": STUCK[1], "slip": 1.0}).state == "immobilised"
    assert predict_case({"tire": STUCK_TOWED[0], "soil": STUCK_TOWED[1],
                         "slip": 1.0}).state == "rigid"
    stuck, stuck_towed = case_id(*STUCK), case_id(*STUCK_TOWED)
    assert stuck in comparison.excluded[0.0] and stuck in comparison.excluded[1.0]
    assert stuck_towed in comparison.excluded[0.0]
    assert stuck_towed not in comparison.excluded[1.0]
    p = comparison.pairs
    towed = p[p["quantity"] == "rolling_resistance"]
    driven = p[p["quantity"] != "rolling_resistance"]
    assert stuck not in set(p["test_id"])
    assert stuck_towed not in set(towed["test_id"]) and stuck_towed in set(driven["test_id"])
    assert "immobilised" not in set(p["state"])
    assert np.isfinite(p["fujimoto_value"]).all()
    cases = comparison.cases
    n_towed = int((cases["state_towed"] == "immobilised").sum())
    n_driven = int((cases["state_driven"] == "immobilised").sum())
    assert (len(comparison.excluded[0.0]), len(comparison.excluded[1.0])) == (n_towed, n_driven)
    assert (n_towed, n_driven) == (12, 2)
    for pair in mc.PAIRS:
        n = len(pair_rows(comparison, *pair.key))
        assert n == 104 - (n_towed if pair.slip == 0 else n_driven)
    text = report.excluded_sentence(comparison)
    assert "12 of the 104" in text and "2 at 100 % slip" in text


def test_statistics_are_validations_with_fujimoto_in_place_of_measured(comparison):
    stats = mc.comparison_statistics(comparison)
    for pair in mc.PAIRS:
        rows = pair_rows(comparison, *pair.key)
        f, m = rows["fujimoto_value"].to_numpy(), rows["model_value"].to_numpy()
        got = stats.loc[(*pair.key, "all")]
        assert_allclose(got["mean_bias"], np.mean(f - m), rtol=1e-12)      # F − m, not m − F
        assert_allclose(got["rmse"], np.sqrt(np.mean((f - m) ** 2)), rtol=1e-12)
        assert_allclose(got["mean_ratio"], np.mean(f / m), rtol=1e-12)
        expected = validation.statistics(f, m)
        assert all(got[k] == pytest.approx(v, nan_ok=True) for k, v in expected.items())
    by_state = mc.comparison_statistics(comparison, by_state=True)
    for pair in mc.PAIRS:
        part = by_state.sort_index().loc[pair.key]
        assert part.loc[["rigid", "elastic", "firm"], "n"].sum() == part.loc["all", "n"]
    # Fujimoto's P′ is in the table beside P′ − f′W
    assert {("pull", "drawbar_pull"), ("pull", "net_drawbar_pull")} <= {
        k[:2] for k in stats.index}
    shown = report.for_display(stats)
    assert "mean bias F − m" in shown.columns and "P′, eq. 21 (s = 1)" in set(shown["Fujimoto"])


def test_the_figure_says_prediction_against_prediction(comparison):
    import matplotlib.pyplot as plt

    figs = report.model_comparison_figures(comparison)
    try:
        assert len(figs) == 2
        panels = {}
        for fig, slip in zip(figs, (0.0, 1.0)):
            assert "PREDICTION AGAINST PREDICTION" in fig._suptitle.get_text()
            assert "not measurement" in fig._suptitle.get_text()
            panels[slip] = [ax for ax in fig.axes if ax.get_visible() and ax.axison]
            for ax in panels[slip]:
                assert "(predicted)" in ax.get_xlabel()
                assert "Fujimoto against" in ax.get_title()
                assert "measured" not in (ax.get_xlabel() + ax.get_ylabel()).lower()
                # the 1:1 line and the points of every state, Fujimoto on the vertical axis
                lines = {line.get_label(): line for line in ax.get_lines()}
                assert "1:1" in lines
            texts = " ".join(t.get_text() for ax in fig.axes for t in ax.texts)
            assert "PREDICTION AGAINST PREDICTION" in texts
        assert sum(len(p) for p in panels.values()) == sum(p.plotted for p in mc.PAIRS) == 7
        assert len(panels[0.0]) == 3 and len(panels[1.0]) == 4
        # a row of the same quantity labels its vertical axis once
        ylabels = [ax.get_ylabel() for p in panels.values() for ax in p if ax.get_ylabel()]
        assert len(ylabels) == 5
        assert all("Fujimoto" in y and "(predicted)" in y for y in ylabels)
        towed = " ".join(t.get_text() for ax in figs[0].axes for t in ax.texts)
        driven = " ".join(t.get_text() for ax in figs[1].axes for t in ax.texts)
        assert "12 of 104 towed" in towed and "2 of 104 at s = 1" in driven
        first = panels[0.0][0]
        rr = pair_rows(comparison, "rolling_resistance", "rolling_resistance", "wismer-luth")
        plotted = np.concatenate([line.get_ydata() for line in first.get_lines()
                                  if line.get_label().startswith("Fujimoto: ")])
        assert_allclose(np.sort(plotted), np.sort(rr["fujimoto_value"].to_numpy()))
    finally:
        for fig in figs:
            plt.close(fig)
    text = report.caption(comparison)
    assert "prediction against prediction, not measurement" in text
    assert "no point is a measurement" in text
    for slip in (0.0, 1.0):
        assert "no point is a measurement" in report.caption(comparison, slip)


def test_the_pages_are_two_by_two_grids_in_the_layout_of_figs_25_32(comparison):
    """Two 2 × 2 grids ≤ 7 in wide, no text under 8 pt, pairs in the order of GRIDS."""
    import matplotlib.pyplot as plt
    from matplotlib.text import Text

    stats = mc.comparison_statistics(comparison)
    for slip, cells in report.GRIDS.items():
        fig = report.plot_model_comparison(comparison, stats, slip=slip)
        try:
            fig.canvas.draw()
            renderer = fig.canvas.get_renderer()
            assert fig.get_size_inches()[0] <= 7.0
            assert fig.get_tightbbox(renderer).width <= 7.0
            small = [(t.get_text(), t.get_fontsize()) for t in fig.findobj(Text)
                     if t.get_visible() and t.get_text().strip() and t.get_fontsize() < 8]
            assert not small, small
            grid = [ax for ax in fig.axes if ax.get_subplotspec().rowspan.start < 2]
            assert len(grid) == 4 and len(cells) == 4
            for ax, pair in zip(grid, cells):
                spec = ax.get_subplotspec()
                assert (spec.rowspan.stop - spec.rowspan.start,
                        spec.colspan.stop - spec.colspan.start) == (1, 1)
                if pair is None:                  # the key's cell
                    assert not ax.axison
                    continue
                assert SHORT[pair.model] in ax.get_title()
                assert pair.label in ax.get_xlabel()
                (box,) = [t for t in ax.texts if t.get_text().startswith("n = ")]
                assert box.get_fontsize() >= 8
                s = stats.loc[(*pair.key, "all")]
                assert box.get_text() == report._stats_text(s)
            alt = report.figure_alt(comparison, slip)
            assert alt.endswith(".") and "\n" not in alt
            assert "Prediction against prediction, not measurement" in alt
            assert all(p.label in alt for p in cells if p is not None)
        finally:
            plt.close(fig)
    assert [p.quantity for p in report.GRIDS[0.0] if p] == ["rolling_resistance"] * 3
    assert [p.quantity for p in report.GRIDS[1.0]] == ["pull", "pull", "pull", "torque"]


def test_a_table_of_cases_can_be_given(comparison):
    """Two cases through ``table=``: the same numbers as in the whole matrix."""
    from terra.io.cases import resolve_case

    table = resolve_case({"tire": CASES[0][0], "soil": CASES[0][1]})
    one = mc.compare_models(table=table)
    assert one.n_cases == 1
    whole = comparison.cases.set_index("test_id").loc[case_id(*CASES[0][:2])]
    got = one.cases.iloc[0]
    for pair in mc.PAIRS:
        assert_allclose(got[pair.column], whole[pair.column], rtol=1e-12)
        assert_allclose(got[f"fujimoto_{pair.fujimoto}"], whole[f"fujimoto_{pair.fujimoto}"],
                        rtol=1e-12)
    assert isinstance(one.pairs, pd.DataFrame) and len(one.pairs) == len(mc.PAIRS)
