"""Tests of terra.analysis.validation, terra.io.measured and terra.reports.validation.

Every measured value in this file is SYNTHETIC: written by hand or generated here from
terra itself with known constants. None of it is, or stands for, a real measurement.
"""

import matplotlib

matplotlib.use("Agg")

import re

import numpy as np
import pandas as pd
import pytest
from numpy.testing import assert_allclose

from terra.analysis import validation
from terra import fig20
from terra.equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from terra.io import cases, paper
from terra.io.errors import InputError, TableError
from terra.io.measured import MeasuredDataError, read_measured
from terra.io.schema import MEASURED
from terra.reports import validation as report
from terra.units import KGF

TIRE, SOIL = "10.00-20-10PR-FG", "volcanic-clay-w75.5"
HEADER = ("test_id,source,tire,soil,load [kgf],sinkage [cm],rolling_resistance [kgf],"
          "max_drawbar_pull [kgf],max_torque [kgf*m]")


def write(tmp_path, text, name="measured.csv"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def good_rows():
    return [HEADER,
            f"s1,SYNTHETIC test data,{TIRE},{SOIL},2600,10.0,800,,",
            f"s2,SYNTHETIC test data,{TIRE},sandy-loam-w6.9,,,,1500,900"]


# ---------------------------------------------------------------- reading

def test_read_good_file_converts_to_si(tmp_path):
    m = read_measured(write(tmp_path, "\n".join(good_rows())))
    assert list(m.test_id) == ["s1", "s2"] and len(m) == 2
    assert_allclose(m.columns["sinkage"][0], 0.10)
    assert_allclose(m.columns["rolling_resistance"][0], 800 * KGF)
    assert np.isnan(m.columns["max_drawbar_pull"][0])
    assert_allclose(m.columns["max_torque"][1], 900 * KGF)
    # the test's inputs, resolved: its own load, the rest from the tire and soil ids
    assert list(m.text("tire")) == [TIRE, TIRE] and m.text("soil")[0] == SOIL
    assert_allclose(m.table.values["load"][0], 2600 * KGF)
    assert cases.case_values(m.table, 0)["load"].source == cases.SOURCE_USER
    assert cases.case_values(m.table, 1)["load"].source != cases.SOURCE_USER
    assert m.path.endswith("measured.csv")
    assert list(m.frame()["test_id"]) == ["s1", "s2"]


def test_quantities_follow_the_schema():
    assert tuple(validation.QUANTITIES) == MEASURED


def test_template_has_header_only_and_is_rejected_as_empty():
    from importlib import resources
    text = resources.files("terra.data").joinpath("measured_template.csv").read_text()
    assert len(text.strip().splitlines()) == 1
    path = resources.files("terra.data").joinpath("measured_template.csv")
    with pytest.raises(TableError, match="no data rows"):
        read_measured(path)


@pytest.mark.parametrize("change, row, column, value, words", [
    (lambda r: r[:1] + [r[1].replace(",10.0,", ",ten,")] + r[2:], 1, "sinkage [cm]", "ten",
     "a number"),
    (lambda r: r[:1] + [r[1].replace(",10.0,", ",-1.5,")] + r[2:], 1, "sinkage [cm]", "-1.5",
     "≥ 0 cm"),
    (lambda r: r[:1] + [r[1].replace(",800,", ",-800,")] + r[2:], 1,
     "rolling_resistance [kgf]", "-800", "≥ 0 kgf"),
    (lambda r: r[:2] + [r[2].replace(",900", ",-900")], 2, "max_torque [kgf*m]", "-900",
     "≥ 0 kgf*m"),
    (lambda r: r[:1] + [r[1].replace(",10.0,", ",inf,")] + r[2:], 1, "sinkage [cm]", "inf",
     "a finite number"),
    (lambda r: r[:2] + [r[2].replace("s2,", "s1,", 1)], 2, "test_id", "s1", "in row 1"),
    (lambda r: r[:2] + [r[2].replace("SYNTHETIC test data", "")], 2, "source", None,
     "missing"),
    (lambda r: r[:1] + [r[1].replace("s1,", ",", 1)] + r[2:], 1, "test_id", None, "missing"),
    (lambda r: r[:1] + [r[1].replace(f",{SOIL},", ",no-such-soil,")] + r[2:], 1, "soil",
     "no-such-soil", "a bundled id"),
    (lambda r: r + [f"s3,SYNTHETIC,{TIRE},{SOIL},,,,,"], 3, None, None, "no measured value"),
    (lambda r: r[:1] + [r[1].replace(",2600,", ",-5,")] + r[2:], 1, "load [kgf]", "-5",
     "allowed: > 0 kgf"),
])
def test_bad_cell_names_row_column_and_value(tmp_path, change, row, column, value, words):
    path = write(tmp_path, "\n".join(change(good_rows())))
    with pytest.raises(MeasuredDataError) as err:
        read_measured(path)
    e = err.value
    assert isinstance(e, InputError) and len(e.errors) == 1
    assert e.row == row and e.column == column and words in str(e)
    assert str(e).startswith(f"{path}: row {row}: ")
    if value is not None:
        assert e.value == value and repr(value) in str(e)


def test_negative_measured_sinkage_refused(tmp_path):
    rows = good_rows()
    rows[1] = rows[1].replace(",10.0,", ",-2,")
    with pytest.raises(MeasuredDataError) as err:
        read_measured(write(tmp_path, "\n".join(rows)))
    e = err.value
    assert (e.row, e.column, e.value) == (1, "sinkage [cm]", "-2")
    assert "row 1: sinkage [cm]: '-2' is not allowed; allowed: ≥ 0 cm" in str(e)


def test_every_bad_row_listed_once(tmp_path):
    rows = good_rows() + [f"s3,SYNTHETIC,{TIRE},{SOIL},,abc,,,",
                          f"s4,SYNTHETIC,{TIRE},{SOIL},,1.0,,,",
                          f",SYNTHETIC,{TIRE},{SOIL},-1,-1,,,"]
    with pytest.raises(MeasuredDataError) as err:
        read_measured(write(tmp_path, "\n".join(rows)))
    lines = str(err.value).splitlines()
    assert [e.row for e in err.value.errors] == [3, 5]      # one line per bad row
    assert len(lines) == 2 and "row 3: sinkage [cm]: 'abc'" in lines[0]
    assert "row 5: test_id: missing" in lines[1]


def test_yaml_measured_file(tmp_path):
    path = write(tmp_path, f"""measured:
  - test_id: y1
    source: SYNTHETIC
    tire: {TIRE}
    soil: {SOIL}
    sinkage [cm]: 4
""", "measured.yaml")
    m = read_measured(path)
    assert_allclose(m.columns["sinkage"], [0.04])


@pytest.mark.parametrize("header, error, words", [
    (HEADER.replace("sinkage [cm]", "sinkge [cm]"), TableError, "unknown column 'sinkge'"),
    (HEADER.replace("sinkage [cm]", "sinkage [kgf]"), TableError, "not a unit of this quantity"),
    (HEADER.replace("sinkage [cm]", "sinkage [furlongz]"), TableError, "not understood"),
    (HEADER.replace("sinkage [cm]", "sinkage"), MeasuredDataError, "'sinkage [cm]'"),
    (HEADER.replace("source,", ""), TableError, "no 'source' column"),
    (HEADER + ",slip [-]", TableError, "terra predicts the towed wheel (s = 0)"),
    ("test_id,source,tire,soil", TableError, "no measured column"),
])
def test_bad_header_names_column(tmp_path, header, error, words):
    rows = good_rows()
    body = rows[1:]
    if header.count(",") < HEADER.count(","):
        body = [",".join(r.split(",")[:header.count(",") + 1]) if "sinkage" not in header
                else r.replace("SYNTHETIC test data,", "") for r in body]
    elif header.count(",") > HEADER.count(","):
        body = [r + "," for r in body]
    path = write(tmp_path, "\n".join([header] + body))
    with pytest.raises(error, match=re.escape(words)):
        read_measured(path)


def test_no_rows_and_empty_file(tmp_path):
    with pytest.raises(TableError, match="no data rows"):
        read_measured(write(tmp_path, HEADER + "\n"))
    with pytest.raises(TableError, match="the file is empty"):
        read_measured(write(tmp_path, ""))
    with pytest.raises(TableError, match="no such file"):
        read_measured(tmp_path / "missing.csv")


def test_validation_does_not_import_calibration():
    import subprocess
    import sys
    code = ("import sys, terra.analysis.validation; "
            "assert 'terra.analysis.calibration' not in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# ---------------------------------------------------------------- predictions

def test_predictions_match_terra_predict_and_state(tmp_path):
    m = read_measured(write(tmp_path, "\n".join(good_rows())))
    comp = validation.predict_for_tests(m)
    towed = cases.predict_case({"tire": TIRE, "soil": SOIL, "load": "2600 kgf"})
    driven = cases.predict_case({"tire": TIRE, "soil": SOIL, "load": "2600 kgf", "slip": 1})
    assert comp.loc[0, "state"] == towed.state
    assert_allclose(comp.loc[0, "predicted_sinkage"], towed.sinkage * 100)
    assert_allclose(comp.loc[0, "predicted_rolling_resistance"],
                    towed.rolling_resistance / KGF)
    assert_allclose(comp.loc[0, "predicted_max_drawbar_pull"], driven.drawbar_pull / KGF)
    assert_allclose(comp.loc[0, "predicted_max_torque"], driven.torque / KGF)
    assert_allclose(comp.loc[0, "measured_sinkage"], 10.0)
    assert (comp["error"] == "").all() and comp.attrs["units"]["max_torque"] == "kgf*m"


def test_predict_tests_is_two_vectorised_calls(tmp_path):
    m = read_measured(write(tmp_path, "\n".join(good_rows())))
    towed, driven = validation.predict_tests(m.table)
    assert towed.sinkage.shape == driven.torque.shape == (2,)
    p = validation.predicted_matrix(towed, driven)
    assert p.shape == (2, 4)
    assert_allclose(p[:, 3], driven.torque)


def test_overrides_change_predictions(tmp_path):
    m = read_measured(write(tmp_path, "\n".join(good_rows())))
    base = validation.predict_for_tests(m)
    stiff = validation.predict_for_tests(m, {"all": {"shear_modulus": "0.5 cm"}})
    assert stiff.loc[1, "predicted_max_drawbar_pull"] > base.loc[1, "predicted_max_drawbar_pull"]
    assert_allclose(stiff["predicted_sinkage"], base["predicted_sinkage"])  # s = 0: K-free


def test_paper_combinations_carry_no_measurements():
    comp = validation.predict_paper_combinations()
    assert len(comp) == len(paper.tire_ids()) * len(paper.soil_ids())
    for q in validation.QUANTITIES:
        assert comp[f"measured_{q}"].isna().all()
    assert set(comp["state"]) <= {"rigid", "elastic", "firm", "immobilised"}


# ---------------------------------------------------------------- statistics

def test_statistics_by_hand():
    # SYNTHETIC: m = 2, 4, 6, 8 (one pair with a NaN, dropped); p = 1, 5, 6, 6
    m = [2.0, 4.0, 6.0, 8.0, np.nan]
    p = [1.0, 5.0, 6.0, 6.0, 3.0]
    # e = 1, -1, 0, 2 → bias 2/4 = 0.5; RMSE sqrt(6/4); ratios 2, 0.8, 1, 4/3
    # SS_res = 6, mean m = 5, SS_tot = 9 + 1 + 1 + 9 = 20 → R² = 1 − 6/20 = 0.7
    s = validation.statistics(m, p)
    assert s["n"] == 4
    assert_allclose(s["mean_bias"], 0.5)
    assert_allclose(s["rmse"], np.sqrt(1.5))
    assert_allclose(s["mean_ratio"], (2 + 0.8 + 1 + 4 / 3) / 4)
    assert_allclose(s["r2"], 0.7)


def test_statistics_degenerate():
    s = validation.statistics([1.0], [2.0])
    assert s["n"] == 1 and np.isnan(s["r2"])
    assert validation.statistics([], [])["n"] == 0


def test_statistics_table_groups_by_state():
    comp = pd.DataFrame({"state": ["rigid", "rigid", "elastic"],
                         **{f"measured_{q}": [1.0, 2.0, 3.0] for q in validation.QUANTITIES},
                         **{f"predicted_{q}": [1.0, 1.0, 1.0] for q in validation.QUANTITIES}})
    table = validation.statistics_table(comp, total=True)
    assert list(dict.fromkeys(table.index.get_level_values(0))) == ["rigid", "elastic", "all"]
    assert table.loc[("rigid", "sinkage"), "n"] == 2
    assert_allclose(table.loc[("rigid", "sinkage"), "mean_bias"], 0.5)
    assert table.loc[("all", "max_torque"), "n"] == 3


# ---------------------------------------------------------------- Fig. 20

def test_fig20_fit_reproduces_eq31():
    """Table 2 gives back eq. (31) as printed.

    The paper prints 0.7 and −0.6, one decimal each, so its fit lies within half a unit
    of that decimal, 0.05, of the printed values; our OLS fit must round to the same
    numbers. This is tighter than the fit's own standard errors (≈0.10 and ≈0.37 from
    eight points), which the test also checks the printed values lie inside (1σ).
    """
    fit = fig20.fig20_fit()
    assert fit.n == 8
    assert abs(fit.slope - PAPER_SLOPE) <= 0.05
    assert abs(fit.intercept - PAPER_INTERCEPT_KGF_CM2) <= 0.05
    assert abs(fit.slope - PAPER_SLOPE) < fit.slope_stderr
    assert abs(fit.intercept - PAPER_INTERCEPT_KGF_CM2) < fit.intercept_stderr
    assert_allclose(fit.residuals["residual"].sum(), 0.0, atol=1e-12)  # OLS with intercept
    assert list(fit.residuals.index) == paper.soil_ids()
    table = fit.table()
    assert table.loc["slope [-]", "paper, eq. (31)"] == PAPER_SLOPE


def test_figures_draw(tmp_path):
    import matplotlib.pyplot as plt
    m = read_measured(write(tmp_path, "\n".join(good_rows())))
    comp = validation.predict_for_tests(m)
    for state in ("rigid", "elastic"):
        plt.close(report.plot_measured_vs_predicted(comp, state))
    preds = validation.predict_paper_combinations()
    fig = report.plot_predictions_by_state(preds, "rigid")
    assert "PREDICTIONS ONLY" in fig._suptitle.get_text()
    plt.close(fig)
    plt.close(report.plot_fig20())


def test_axis_widens_only_when_data_need():
    assert report.axis_limit("sinkage", [5.0, 12.0]) == 30.0
    assert report.axis_limit("max_torque", [3500.0]) > 3500.0


# ---------------------------------------------------------------- layout of Figs. 25–32

#: A report's text width [in] (17 cm); the HTML page's body [px] (58rem) and the
#: characters' width [px] and cell padding [px] used to estimate a table's width.
MAX_WIDTH_IN, PAGE_PX, CHAR_PX, CELL_PAD_PX = 7.0, 930, 7.7, 17
MIN_FONT_PT = 8.0


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("validation")


@pytest.fixture(scope="module")
def paper_comparison():
    """Every Table 1 × Table 2 combination with SYNTHETIC 'measured' values: 1.1 × predicted."""
    comp = validation.predict_paper_combinations()
    for q in validation.QUANTITIES:
        comp[f"measured_{q}"] = 1.1 * comp[f"predicted_{q}"]
    return comp


def texts_of(fig):
    """Every visible, non-empty text of a drawn figure."""
    from matplotlib.text import Text
    fig.canvas.draw()
    return [t for t in fig.findobj(Text) if t.get_visible() and t.get_text().strip()]


def check_text_width_figure(fig):
    """≤ 7 in wide, also as saved with a tight bounding box; no text under 8 pt."""
    assert fig.get_size_inches()[0] <= MAX_WIDTH_IN
    small = [(t.get_text(), t.get_fontsize()) for t in texts_of(fig)
             if t.get_fontsize() < MIN_FONT_PT]
    assert not small, small
    tight = fig.get_tightbbox(fig.canvas.get_renderer())
    assert tight.width <= MAX_WIDTH_IN, tight.width


def check_titles_apart(fig, axes):
    """No panel title overlaps another panel or another panel's title."""
    renderer = fig.canvas.get_renderer()
    titles = [ax.title.get_window_extent(renderer) for ax in axes]
    for i, title in enumerate(titles):
        for j, ax in enumerate(axes):
            if i != j:
                assert not title.overlaps(titles[j]), (axes[i].get_title(), ax.get_title())
                assert not title.overlaps(ax.get_window_extent(renderer)), axes[i].get_title()


@pytest.mark.parametrize("state", ["rigid", "elastic"])
def test_measured_grid_is_two_by_two_in_the_papers_order(paper_comparison, state):
    import matplotlib.pyplot as plt

    fig = report.plot_measured_vs_predicted(paper_comparison, state)
    try:
        numbers = list(report.FIGURES[state].values())
        assert numbers == ([25, 26, 27, 28] if state == "rigid" else [29, 30, 31, 32])
        axes = fig.axes
        assert len(axes) == 4
        assert [ax.get_title().split(":")[0] for ax in axes] == [f"Fig. {n}" for n in numbers]
        # Fig. 25 (29) top left, 26 top right, 27 bottom left, 28 bottom right
        assert [(ax.get_subplotspec().rowspan.start, ax.get_subplotspec().colspan.start)
                for ax in axes] == [(0, 0), (0, 1), (1, 0), (1, 1)]
        units = ["[cm]", "[kgf]", "[kgf]", "[kgf·m]"]
        for ax, q, unit in zip(axes, validation.QUANTITIES, units):
            assert ax.get_xlabel().startswith("predicted ") and ax.get_xlabel().endswith(unit)
            assert ax.get_ylabel().startswith("measured ") and ax.get_ylabel().endswith(unit)
            assert report.LABELS[q] in ax.get_title()
        title = fig._suptitle.get_text()
        assert report.figure_numbers(state) in title and "measured against predicted" in title
        check_text_width_figure(fig)
        check_titles_apart(fig, axes)
    finally:
        plt.close(fig)


def test_stats_box_is_legible_inside_its_panel_and_numbers_unchanged(paper_comparison):
    import matplotlib.pyplot as plt

    fig = report.plot_measured_vs_predicted(paper_comparison, "rigid")
    try:
        stats = validation.statistics_table(paper_comparison)
        renderer = fig.canvas.get_renderer()
        for ax, q in zip(fig.axes, validation.QUANTITIES):
            (box,) = [t for t in ax.texts if t.get_text().startswith("n = ")]
            assert box.get_fontsize() >= MIN_FONT_PT
            assert box.get_fontsize() == report.STATS_FONTSIZE
            inner = box.get_window_extent(renderer)
            outer = ax.get_window_extent(renderer)
            assert outer.x0 <= inner.x0 and inner.x1 <= outer.x1
            assert outer.y0 <= inner.y0 and inner.y1 <= outer.y1
            s = stats.loc[("rigid", q)]
            assert box.get_text() == report._stats_text(s, report._unit(q))
            assert f"R² = {s['r2']:.3g}" in box.get_text()
            assert f"n = {int(s['n'])}" in box.get_text()
            assert ax.get_xlim()[1] == report.axis_limit(
                q, paper_comparison.loc[paper_comparison["state"] == "rigid",
                                        [f"measured_{q}", f"predicted_{q}"]].to_numpy().ravel())
    finally:
        plt.close(fig)


def test_measured_grid_with_bands_fits_the_text_width(coverage_case):
    import matplotlib.pyplot as plt

    m, cov = coverage_case
    fig = report.plot_measured_vs_predicted(validation.predict_for_tests(m), "elastic",
                                                coverage=cov)
    try:
        check_text_width_figure(fig)
        check_titles_apart(fig, fig.axes)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("state", ["rigid", "elastic"])
def test_predictions_grid_is_two_by_two_in_the_papers_order(state):
    import matplotlib.pyplot as plt

    preds = validation.predict_paper_combinations()
    fig = report.plot_predictions_by_state(preds, state)
    try:
        axes = fig.axes
        numbers = list(report.FIGURES[state].values())
        assert len(axes) == 4
        assert [ax.get_title().splitlines()[0] for ax in axes] == [
            f"(Fig. {n} layout)" for n in numbers]
        for ax, unit in zip(axes, ["[cm]", "[kgf]", "[kgf]", "[kgf·m]"]):
            assert ax.get_xlabel().startswith("predicted ") and ax.get_xlabel().endswith(unit)
        assert "PREDICTIONS ONLY" in fig._suptitle.get_text()
        check_text_width_figure(fig)
        check_titles_apart(fig, axes)
    finally:
        plt.close(fig)


def test_fig20_fits_the_text_width():
    import matplotlib.pyplot as plt

    fig = report.plot_fig20()
    try:
        check_text_width_figure(fig)
    finally:
        plt.close(fig)


def test_alt_texts_are_one_sentence_naming_the_figures(paper_comparison, coverage_case):
    _, cov = coverage_case
    preds = validation.predict_paper_combinations()
    texts = {"fig20": report.fig20_alt(),
             "rigid": report.measured_vs_predicted_alt(paper_comparison, "rigid"),
             "elastic": report.measured_vs_predicted_alt(paper_comparison, "elastic", cov),
             "pred": report.predictions_by_state_alt(preds, "rigid")}
    for text in texts.values():
        assert text.endswith(".") and "\n" not in text
        assert len(re.findall(r"[a-z)\]]\. [A-Z]", text)) == 0      # one sentence
        assert "against" in text
    assert texts["fig20"].startswith("Fig. 20")
    assert texts["rigid"].startswith("Figs. 25–28") and "measured" in texts["rigid"]
    n_rigid = int((paper_comparison["state"] == "rigid").sum())
    assert f"{n_rigid} tests in the rigid state" in texts["rigid"]
    assert texts["elastic"].startswith("Figs. 29–32") and "5–95 % band" in texts["elastic"]
    assert "5–95 % band" not in texts["rigid"]
    assert "Predictions only" in texts["pred"] and "Figs. 25–28" in texts["pred"]


# ---------------------------------------------------------------- tables fit the page

def html_tables(html):
    """Each table of an HTML text: its caption and rows of (colspan, text) cells."""
    from html.parser import HTMLParser

    class Parser(HTMLParser):
        def __init__(self):
            super().__init__()
            self.tables, self.cell, self.caption = [], None, None

        def handle_starttag(self, tag, attrs):
            if tag == "table":
                self.tables.append({"caption": "", "rows": []})
            elif tag == "tr":
                self.tables[-1]["rows"].append([])
            elif tag in ("th", "td"):
                self.cell = [int(dict(attrs).get("colspan", 1)), ""]
            elif tag == "caption":
                self.caption = ""

        def handle_endtag(self, tag):
            if tag in ("th", "td") and self.cell is not None:
                self.tables[-1]["rows"][-1].append(tuple(self.cell))
                self.cell = None
            elif tag == "caption":
                self.tables[-1]["caption"], self.caption = self.caption, None

        def handle_data(self, data):
            if self.cell is not None:
                self.cell[1] += data
            elif self.caption is not None:
                self.caption += data

    parser = Parser()
    parser.feed(html)
    return parser.tables


def natural_width(table):
    """Estimated width [px] of a table with no cell wrapped: its widest cell per column."""
    widths = {}
    for row in table["rows"]:
        col = 0
        for span, text in row:
            for c in range(col, col + span):
                widths[c] = max(widths.get(c, 0.0), len(text.strip()) * CHAR_PX / span)
            col += span
    return sum(w + CELL_PAD_PX for w in widths.values())


def assert_fits_page(df, caption="caption", index=False):
    from terra.batch.notebook import table_bundle
    (table,) = html_tables(table_bundle(df, caption, index=index)["text/html"])
    assert natural_width(table) <= PAGE_PX, (caption, natural_width(table))
    return table


def test_tests_in_neither_figure_are_two_tables_that_fit_the_page(coverage_case):
    m, _ = coverage_case
    comp = validation.predict_for_tests(m)
    wide = comp[~comp["state"].isin(["rigid", "elastic"])].drop(columns=["source"])
    from terra.batch.notebook import table_bundle
    (old,) = html_tables(table_bundle(wide, "old", index=False)["text/html"])
    assert natural_width(old) > PAGE_PX               # the one table as it was: too wide
    conditions, values = report.neither_figure_tables(comp)
    assert list(conditions["test"]) == ["stuck"]
    assert list(conditions.columns) == ["test", "tire", "soil", "state, towed (s = 0)",
                                        "state at s = 1"]
    assert conditions.loc[0, "state, towed (s = 0)"] == "immobilised"
    assert values.columns.nlevels == 2 and len(values.columns) == 9
    row = comp[comp["test_id"] == "stuck"].iloc[0]
    for q in validation.QUANTITIES:
        top = f"{report.AXIS_NAMES[q]} [{report._unit(q)}]"
        for kind in ("measured", "predicted"):
            assert values.loc[0, (top, kind)] == pytest.approx(row[f"{kind}_{q}"], nan_ok=True)
    assert_fits_page(conditions)
    table = assert_fits_page(values)
    assert [cell[1] for cell in table["rows"][1][1:3]] == ["measured", "predicted"]


def test_report_tables_fit_the_page_with_the_same_numbers(coverage_case):
    m, cov = coverage_case
    comp = validation.predict_for_tests(m)
    stats = validation.statistics_table(comp, total=True)
    shown = report.statistics_for_display(stats)
    assert_allclose(shown["mean bias m − p"], stats["mean_bias"])
    assert_allclose(shown["R²"], stats["r2"])
    assert list(shown["n"]) == list(stats["n"])
    assert_fits_page(shown)

    summary = report.coverage_summary_for_display(cov.summary)
    assert list(summary.columns) == ["measurements", "sinkage", "rolling resistance",
                                     "max. drawbar pull", "max. torque", "all"]
    rows = summary.set_index("measurements")
    for key, label in report.COVERAGE_ROWS.items():
        assert_allclose(rows.loc[label].to_numpy(float), cov.summary[key].to_numpy(float))
    assert_fits_page(summary)

    tests = report.band_tests_for_display(cov.tests)
    assert_allclose(tests["p05"], cov.tests["p05"])
    assert_allclose(tests["P(immobilised)"], cov.tests["probability_immobilised"])
    assert list(tests["status"]) == list(cov.tests["status"])
    assert_fits_page(tests)


# ---------------------------------------------------------------- notebook

@pytest.mark.slow
def test_validation_notebook_runs_with_synthetic_measured_data(tmp_path):
    """Execute notebooks/validation.ipynb on a SYNTHETIC measured file (made here)."""
    papermill = pytest.importorskip("papermill")
    from pathlib import Path
    import json

    rows = [HEADER]
    for i, soil in enumerate(paper.soil_ids()):
        towed = cases.predict_case({"tire": TIRE, "soil": soil})
        driven = cases.predict_case({"tire": TIRE, "soil": soil, "slip": 1.0})
        if towed.state == "immobilised":
            continue
        rows.append(f"syn{i},SYNTHETIC (generated in this test),{TIRE},{soil},,"
                    f"{1.1 * towed.sinkage * 100},{0.9 * towed.rolling_resistance / KGF},"
                    f"{1.2 * driven.drawbar_pull / KGF},{driven.torque / KGF}")
    measured = write(tmp_path, "\n".join(rows))
    notebook = Path(__file__).parents[1] / "notebooks" / "validation.ipynb"
    source = json.loads(notebook.read_text())
    assert all(c.get("execution_count") is None and not c.get("outputs")
               for c in source["cells"] if c["cell_type"] == "code"), "commit with outputs cleared"
    assert "summary" in source["cells"][-1]["metadata"]["tags"]
    out = tmp_path / "out.ipynb"
    papermill.execute_notebook(str(notebook), str(out), kernel_name="python3",
                               parameters={"measured_path": str(measured)}, progress_bar=False,
                               cwd=str(tmp_path))
    executed = json.loads(out.read_text())
    summary = [o["data"]["application/vnd.terra.summary+json"]
               for c in executed["cells"] for o in c.get("outputs", [])
               if "application/vnd.terra.summary+json" in o.get("data", {})]
    assert len(summary) == 1
    s = summary[0]
    assert s["measured_data"] == "measured.csv" and s["n_tests"] == len(rows) - 1
    assert s["all_sinkage_ratio"] == pytest.approx(1.1, rel=1e-6)
    assert s["all_max_torque_bias_kgfm"] == pytest.approx(0.0, abs=1e-6)
    # the 5–95 % band section: every one of the four values of each test is counted
    assert (s["band_samples"], s["band_seed"]) == (1000, 1977)
    assert s["band_all_n_measured"] == 4 * (len(rows) - 1)
    assert s["band_all_n_measured"] == sum(s[f"band_{q}_n_measured"]
                                           for q in validation.QUANTITIES)
    assert 0 <= s["band_all_n_inside"] <= s["band_all_n_measured"]
    text = markdown_outputs(executed)
    assert re.search(r"\d+ of \d+ measurements fall inside the predicted 5–95 % band", text)
    assert "seed 1977" in text
    check_figures_and_tables(executed, n_figures=5)


def check_figures_and_tables(executed, n_figures):
    """Every figure with its alt text; every table within the page, its caption short."""
    outputs = [o for c in executed["cells"] for o in c.get("outputs", [])]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == n_figures
    for o in images:
        alt = o.get("metadata", {}).get("image/png", {}).get("alt") or \
            o.get("metadata", {}).get("alt")
        assert alt and alt.endswith(".") and "\n" not in alt
    tables = [t for o in outputs if "text/html" in o.get("data", {})
              for t in html_tables("".join(o["data"]["text/html"]))]
    assert tables
    for table in tables:
        assert len(table["caption"]) <= 120, table["caption"]   # a line or two
        assert natural_width(table) <= PAGE_PX, (table["caption"], natural_width(table))


def markdown_outputs(notebook):
    return "\n".join("".join(o["data"]["text/markdown"]) for c in notebook["cells"]
                     for o in c.get("outputs", []) if "text/markdown" in o.get("data", {}))


@pytest.mark.slow
def test_validation_notebook_without_measured_data_has_no_band(tmp_path):
    """The default build: no measured data, so nothing to compare with a band."""
    papermill = pytest.importorskip("papermill")
    from pathlib import Path
    import json

    notebook = Path(__file__).parents[1] / "notebooks" / "validation.ipynb"
    out = tmp_path / "out.ipynb"
    papermill.execute_notebook(str(notebook), str(out), kernel_name="python3",
                               progress_bar=False, cwd=str(tmp_path))
    executed = json.loads(out.read_text())
    text = markdown_outputs(executed)
    assert "No band coverage: there are no measured data to compare with." in text
    assert "fall inside the predicted" not in text
    summary = [o["data"]["application/vnd.terra.summary+json"]
               for c in executed["cells"] for o in c.get("outputs", [])
               if "application/vnd.terra.summary+json" in o.get("data", {})][0]
    assert not any(k.startswith("band_") for k in summary)
    check_figures_and_tables(executed, n_figures=5)


# ---------------------------------------------------------------- 5–95 % band coverage

ELASTIC = ("14.00-24-10PR-FG", "sandy-loam-w6.9")       # elastic, wide bands (towed)
STUCK = ("10.00-20-10PR-FG", "volcanic-clay-w115.5")    # immobilised in every sample, s = 0
BAND_N, BAND_SEED = 200, 11


def band_file(tmp_path, rows, name="band.csv"):
    """A SYNTHETIC measured file: every value below is made up in these tests."""
    return read_measured(write(tmp_path, "\n".join([HEADER] + rows), name))


def fmt(x):
    return repr(float(x))


@pytest.fixture(scope="module")
def elastic_band(tmp_path_factory):
    """The band (p05, p50, p95, paper units) of the ELASTIC test, per quantity."""
    tmp = tmp_path_factory.mktemp("band")
    m = band_file(tmp, [f"probe,SYNTHETIC,{ELASTIC[0]},{ELASTIC[1]},,1,1,1,1"])
    tests = validation.band_coverage(m, n=BAND_N, seed=BAND_SEED).tests
    return {q: tuple(tests.loc[tests["quantity"] == q, ["p05", "p50", "p95"]].iloc[0])
            for q in validation.QUANTITIES}


@pytest.fixture
def coverage_case(tmp_path, elastic_band):
    """SYNTHETIC tests of the ELASTIC case: at the band's median, halfway between p05 and
    the median, on p95, far above; a sinkage below p05; one test stuck throughout."""
    band = elastic_band.values()
    values = {"med": [mid for _, mid, _ in band], "low": [(lo + mid) / 2 for lo, mid, _ in band],
              "edge": [hi for _, _, hi in band],
              "far": [hi + 10 * (hi - lo) + 100 for lo, _, hi in band]}
    rows = [f"{name},SYNTHETIC {name},{ELASTIC[0]},{ELASTIC[1]},," + ",".join(map(fmt, v))
            for name, v in values.items()]
    rows += [f"below,SYNTHETIC below,{ELASTIC[0]},{ELASTIC[1]},,"
             f"{fmt(elastic_band['sinkage'][0] / 2)},,,",
             f"stuck,SYNTHETIC immobilised,{STUCK[0]},{STUCK[1]},,10,,,"]
    m = band_file(tmp_path, rows)
    return m, validation.band_coverage(m, n=BAND_N, seed=BAND_SEED)


def test_band_is_wide_enough_to_test(elastic_band):
    for lo, mid, hi in elastic_band.values():
        assert lo < mid < hi
    assert elastic_band["sinkage"][0] > 0                # room for a sinkage below p05


def test_median_inside_far_outside(coverage_case):
    _, cov = coverage_case
    t = cov.tests.set_index(["test_id", "quantity"])
    for q in validation.QUANTITIES:
        med, far = t.loc[("med", q)], t.loc[("far", q)]
        assert med["status"] == "inside" and bool(med["inside"])
        assert_allclose(med["measured"], med["p50"], rtol=1e-12)
        assert med["p05"] <= med["measured"] <= med["p95"]
        assert far["status"] == "outside" and not bool(far["inside"])
        assert far["measured"] > far["p95"]
        assert med["probability_immobilised"] == 0.0
        assert t.loc[("low", q), "status"] == "inside"       # between p05 and the median
        assert t.loc[("edge", q), "status"] == "inside"      # on p95: the band is closed
    below = t.loc[("below", "sinkage")]
    assert below["measured"] < below["p05"] and below["status"] == "outside"
    # the same inputs give the same band, whatever is measured
    assert_allclose(t.xs("med")[["p05", "p95"]], t.xs("far")[["p05", "p95"]])
    assert list(t.xs("med")["unit"]) == ["cm", "kgf", "kgf", "kgf*m"]


def test_immobilised_throughout_has_no_band_and_is_counted_apart(coverage_case):
    _, cov = coverage_case
    stuck = cov.tests[cov.tests["test_id"] == "stuck"]
    assert list(stuck["quantity"]) == ["sinkage"]          # only what was measured
    row = stuck.iloc[0]
    assert row["status"] == "immobilised" and row["probability_immobilised"] == 1.0
    assert np.isnan(row["p05"]) and np.isnan(row["p95"]) and not bool(row["inside"])
    s = cov.summary.loc["sinkage"]
    assert (s["n_measured"], s["n_band"], s["n_inside"], s["n_outside"],
            s["n_immobilised"]) == (6, 5, 3, 2, 1)
    assert s["share_inside"] == 0.6                        # the stuck test is not in it


def test_coverage_counts_add_up(coverage_case):
    _, cov = coverage_case
    s = cov.summary
    assert list(s.index) == [*validation.QUANTITIES, "all"]
    parts = s[["n_inside", "n_outside", "n_immobilised", "n_not_computed"]].sum(axis=1)
    assert (parts == s["n_measured"]).all()
    assert (s["n_inside"] + s["n_outside"] == s["n_band"]).all()
    assert_allclose(s["share_inside"], s["n_inside"] / s["n_band"])
    assert (s.loc[list(validation.QUANTITIES)].sum().drop("share_inside")
            == s.loc["all"].drop("share_inside")).all()
    assert (s.loc["all", "n_measured"], s.loc["all", "n_inside"],
            s.loc["all", "n_immobilised"]) == (18, 12, 1)
    assert len(cov.tests) == 18 and cov.n == BAND_N and cov.seed == BAND_SEED
    sentence = report.coverage_sentence(cov)
    assert sentence.startswith("12 of 17 measurements fall inside the predicted 5–95 % band")
    assert "1 without a band: immobilised in every sample" in sentence
    assert f"{BAND_N} points, seed {BAND_SEED}" in sentence
    assert "not the model's form error" in sentence


def test_band_pairs_slips_like_the_comparison(coverage_case):
    """Sinkage and resistance bands are towed (s = 0), pull and torque at s = 1."""
    from terra import uncertainty

    m, cov = coverage_case
    t = cov.tests.set_index(["test_id", "quantity"])
    towed = uncertainty.propagate(m.table, n=BAND_N, seed=BAND_SEED, slip=0.0)
    driven = uncertainty.propagate(m.table, n=BAND_N, seed=BAND_SEED, slip=1.0)
    i = list(m.test_id).index("med")
    assert_allclose(t.loc[("med", "sinkage"), ["p05", "p50", "p95"]],
                    towed.percentiles["sinkage"][i] * 100)
    assert_allclose(t.loc[("med", "rolling_resistance"), ["p05", "p50", "p95"]],
                    towed.percentiles["rolling_resistance"][i] / KGF)
    assert_allclose(t.loc[("med", "max_drawbar_pull"), ["p05", "p50", "p95"]],
                    driven.percentiles["drawbar_pull"][i] / KGF)
    assert_allclose(t.loc[("med", "max_torque"), ["p05", "p50", "p95"]],
                    driven.percentiles["torque"][i] / KGF)
    assert t.loc[("med", "max_torque"), "slip"] == 1.0
    comp = validation.predict_for_tests(m)
    assert t.loc[("stuck", "sinkage"), "state"] == comp["state"][5] == "immobilised"
    assert t.loc[("med", "max_torque"), "state"] == comp["state_driven"][0]


def test_band_is_one_propagation_per_slip(coverage_case, monkeypatch):
    from terra import uncertainty

    m, _ = coverage_case
    calls = []
    real = uncertainty.propagate

    def spy(table, *args, **kwargs):
        calls.append((kwargs["slip"], int(kwargs["mask"].sum())))
        return real(table, *args, **kwargs)

    monkeypatch.setattr(uncertainty, "propagate", spy)
    validation.band_coverage(m, n=50, seed=1)
    assert calls == [(0.0, 6), (1.0, 4)]        # every measured test in one call per slip


def test_same_seed_same_band(coverage_case):
    m, cov = coverage_case
    again = validation.band_coverage(m, n=BAND_N, seed=BAND_SEED)
    pd.testing.assert_frame_equal(cov.tests, again.tests)
    pd.testing.assert_frame_equal(cov.summary, again.summary)
    other = validation.band_coverage(m, n=BAND_N, seed=BAND_SEED + 1).tests
    banded = cov.tests["status"] != "immobilised"
    assert not np.allclose(other.loc[banded, "p05"], cov.tests.loc[banded, "p05"])


def test_band_coverage_uses_overrides(coverage_case):
    m, cov = coverage_case
    wide = validation.band_coverage(m, {"all": {"k_low": 0.5, "k_high": 3.0}},
                                    n=BAND_N, seed=BAND_SEED)
    def width(c):
        row = c.tests.set_index(["test_id", "quantity"]).loc[("med", "sinkage")]
        return row["p95"] - row["p05"]

    assert width(wide) != pytest.approx(width(cov))


def test_figure_draws_bands(coverage_case):
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection

    m, cov = coverage_case
    comp = validation.predict_for_tests(m)
    fig = report.plot_measured_vs_predicted(comp, "elastic", coverage=cov)
    ax = fig.axes[0]
    bars = [c for c in ax.collections if isinstance(c, LineCollection)]
    assert len(bars) == 1 and len(bars[0].get_segments()) == 5
    lo, hi = (cov.tests.set_index(["test_id", "quantity"]).loc[("med", "sinkage"), c]
              for c in ("p05", "p95"))
    assert_allclose(sorted(bars[0].get_segments()[0][:, 0]), [lo, hi])
    assert "in band 3/5" in ax.texts[0].get_text()
    assert "5–95 % band" in fig._suptitle.get_text()
    plt.close(fig)
    plt.close(report.plot_measured_vs_predicted(comp, "elastic"))   # without bands
