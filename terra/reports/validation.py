"""The validation report's figures, alt texts, tables and summary (Figs. 20, 25–32).

What they show is computed by :mod:`terra.analysis.validation`; no text here is smaller
than 8 pt and no table wider than the page.
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ..analysis.validation import QUANTITIES, statistics, statistics_table
from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from ..fig20 import fig20_fit
from ..io import paper
from ..model import STATES
from ..units import pretty

#: Axis upper limits of Figs. 25–32, in the paper's units.
PAPER_AXES = {"sinkage": 30.0, "rolling_resistance": 3000.0, "max_drawbar_pull": 3000.0,
              "max_torque": 3000.0}
LABELS = {"sinkage": "sinkage (towed)",
          "rolling_resistance": "rolling resistance (towed)",
          "max_drawbar_pull": "max. drawbar pull (s = 1)",
          "max_torque": "max. driving torque (s = 1)"}
#: Figure numbers in the paper, by state and quantity.
FIGURES = {"rigid": dict(zip(QUANTITIES, (25, 26, 27, 28))),
           "elastic": dict(zip(QUANTITIES, (29, 30, 31, 32)))}


# --------------------------------------------------------------------------- figures

#: Width of every figure of the validation page [in]: a report's text width, 17 cm. At
#: the notebook's 110 dpi that is 737 px, about the HTML page's text width (58rem), so a
#: figure is shown, and printed, at about its own size and its 8 pt stay 8 pt.
TEXT_WIDTH = 6.7
#: Font sizes [pt] of the Figs. 25–32 grids and the model-against-model page, at
#: :data:`TEXT_WIDTH`: no text is smaller than 8 pt.
FONT_SIZES = {"font.size": 9.0, "axes.titlesize": 9.0, "axes.labelsize": 9.0,
              "xtick.labelsize": 8.0, "ytick.labelsize": 8.0, "legend.fontsize": 8.0,
              "legend.title_fontsize": 8.0, "figure.titlesize": 9.5}
#: Font size [pt] of the statistics box in every panel.
STATS_FONTSIZE = 8.0
#: The quantity on an axis label, as in "measured sinkage [cm]".
AXIS_NAMES = {"sinkage": "sinkage", "rolling_resistance": "rolling resistance",
              "max_drawbar_pull": "max. drawbar pull", "max_torque": "max. torque"}
#: Grid positions (row, column) of the four quantities: Fig. 25 (29) top left, 26 (30)
#: top right, 27 (31) bottom left, 28 (32) bottom right.
GRID = dict(zip(QUANTITIES, ((0, 0), (0, 1), (1, 0), (1, 1))))


def axis_limit(q, *arrays):
    """Upper axis limit for quantity ``q``: the paper's (PAPER_AXES), widened to fit the data."""
    values = np.concatenate([np.asarray(a, float)[np.isfinite(np.asarray(a, float))]
                             for a in arrays] or [np.array([])])
    top = PAPER_AXES[q]
    if values.size and values.max() > top:
        step = top / 3.0
        top = step * np.ceil(values.max() * 1.05 / step)
    return top


def _unit(q):
    return QUANTITIES[q][1].replace("*", "·")


def figure_numbers(state):
    """The paper's figures of a state: "Figs. 25–28" (rigid) or "Figs. 29–32" (elastic)."""
    numbers = list(FIGURES[state].values())
    return f"Figs. {numbers[0]}–{numbers[-1]}"


#: Corners of a panel for its statistics box, in the order tried: the two away from the
#: 1:1 line first, then the two on it.
CORNERS = ((0.03, 0.97, "left", "top"), (0.97, 0.03, "right", "bottom"),
           (0.97, 0.97, "right", "top"), (0.03, 0.03, "left", "bottom"))


def stats_box(ax, text, x, y, fontsize=None, corners=CORNERS):
    """Put ``text`` in a framed box in the corner of ``ax`` that hides the fewest points.

    ``x``, ``y`` are the points drawn (data coordinates). Call it once the figure's
    layout is final (after ``fig.canvas.draw()``), since it measures the box on the
    canvas. ``fontsize`` defaults to :data:`STATS_FONTSIZE`. Returns the box (a
    :class:`matplotlib.text.Text`).
    """
    fontsize = STATS_FONTSIZE if fontsize is None else fontsize
    points = ax.transData.transform(np.column_stack([np.asarray(x, float),
                                                     np.asarray(y, float)]))
    points = points[np.isfinite(points).all(axis=1)]
    best = None
    for cx, cy, ha, va in corners:
        box = ax.text(cx, cy, text, transform=ax.transAxes, ha=ha, va=va,
                      multialignment="left", fontsize=fontsize, family="monospace",
                      bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))
        e = box.get_window_extent().padded(6)   # the text, its frame and a margin
        hidden = int(np.sum((points[:, 0] >= e.x0) & (points[:, 0] <= e.x1)
                            & (points[:, 1] >= e.y0) & (points[:, 1] <= e.y1)))
        if best is None or hidden < best[0]:
            if best is not None:
                best[1].remove()
            best = (hidden, box)
        else:
            box.remove()
        if hidden == 0:
            break
    return best[1]


def plot_measured_vs_predicted(comparison, state, stats=None, coverage=None):
    """Figs. 25–28 (``state="rigid"``) or 29–32 (``"elastic"``): measured vs predicted.

    One 2 × 2 grid, :data:`TEXT_WIDTH` wide, in the order of the paper: sinkage (Fig. 25
    or 29) and rolling resistance of the towed wheel on top, maximum drawbar pull and
    maximum driving torque at s = 1 below (:data:`GRID`). Each panel has measured on the
    vertical axis, predicted on the horizontal, the 1:1 line, axes 0–30 cm / 0–3000 kgf /
    0–3000 kgf·m (wider if the data need it), and a box with n, mean bias, RMSE, mean
    ratio and R², in the corner where it hides the fewest points. With ``coverage`` (a
    :class:`~terra.analysis.validation.BandCoverage` of the same tests) each point gets
    its predicted 5–95 % band as a horizontal bar at the measured value, and the box the
    number of measurements inside their band. No text is smaller than 8 pt
    (:data:`FONT_SIZES`).

    Returns
    -------
    matplotlib.figure.Figure
        Its four axes in the order of the paper's figures (25–28 or 29–32).
    """
    part = comparison[comparison["state"] == state]
    stats = stats if stats is not None else statistics_table(part)
    boxes = []
    with plt.rc_context(FONT_SIZES):
        fig = plt.figure(figsize=(TEXT_WIDTH, 7.0), layout="constrained")
        grid = fig.subplots(2, 2)
        for q in QUANTITIES:
            ax = grid[GRID[q]]
            meas, pred = part[f"measured_{q}"], part[f"predicted_{q}"]
            band = (coverage.bands(q).reindex(part["test_id"]) if coverage is not None
                    else None)
            top = axis_limit(q, meas, pred, *(() if band is None else (band["p95"],)))
            ax.plot([0, top], [0, top], "-", color="0.5", lw=1, label="1:1")
            if band is not None:
                ax.hlines(meas.to_numpy(), band["p05"].to_numpy(), band["p95"].to_numpy(),
                          color="C0", lw=1.6, alpha=0.55, label="predicted 5–95 % band")
            ax.plot(pred, meas, "o", color="k", ms=3.5, label="measured tests")
            unit, name = _unit(q), AXIS_NAMES[q]
            ax.set(xlim=(0, top), ylim=(0, top), aspect="equal",
                   xlabel=f"predicted {name} [{unit}]", ylabel=f"measured {name} [{unit}]",
                   title=f"Fig. {FIGURES[state][q]}: {LABELS[q]}")
            key = (state, q)
            s = stats.loc[key] if key in stats.index else statistics([], [])
            text = _stats_text(s, unit)
            if band is not None and band["status"].notna().any():
                banded = band["status"].isin(("inside", "outside"))
                text += (f"\nin band {int((band['status'] == 'inside').sum())}/"
                         f"{int(banded.sum())}")
            boxes.append((ax, text, pred, meas))
            ax.grid(True, alpha=0.3)
        title = (f"{figure_numbers(state)}, {state} state (by terra): measured against "
                 "predicted\ngrey line 1:1")
        if coverage is not None:
            title += (f"; blue bars: each test's predicted 5–95 % band ({coverage.n} "
                      f"samples, seed {coverage.seed})")
        fig.suptitle(title)
        fig.canvas.draw()                      # place the axes (equal aspect) first
        for box in boxes:
            stats_box(*box)
    return fig


def _stats_text(s, unit):
    if not s["n"]:
        return "n = 0"
    return (f"n = {int(s['n'])}\nbias = {s['mean_bias']:.3g} {unit}\n"
            f"RMSE = {s['rmse']:.3g} {unit}\nm/p = {s['mean_ratio']:.3g}\n"
            f"R² = {s['r2']:.3g}")


def plot_predictions_by_state(predictions, state):
    """The no-measured-data layout: predicted values only, for one state.

    The same 2 × 2 grid, size and fonts as :func:`plot_measured_vs_predicted`; each point
    is one Table 1 × Table 2 combination placed at its predicted value (horizontal)
    against its soil (vertical). There is no measured axis and no 1:1 line, and the
    title says so.

    Returns
    -------
    matplotlib.figure.Figure
        Its four axes in the order of the paper's figures (25–28 or 29–32).
    """
    part = predictions[predictions["state"] == state]
    soils = paper.soil_ids()
    with plt.rc_context(FONT_SIZES):
        fig = plt.figure(figsize=(TEXT_WIDTH, 6.6), layout="constrained")
        grid = fig.subplots(2, 2, sharey=True)
        for q in QUANTITIES:
            ax = grid[GRID[q]]
            pred = part[f"predicted_{q}"]
            top = axis_limit(q, pred)
            y = [soils.index(s) if s in soils else np.nan for s in part["soil"]]
            ax.plot(pred, y, "s", mfc="none", color="C0", ms=4.5)
            # a free row below the soils for the count, so that it hides no point
            ax.set(xlim=(0, top), ylim=(-1.5, len(soils) - 0.4),
                   xlabel=f"predicted {AXIS_NAMES[q]} [{_unit(q)}]",
                   title=f"(Fig. {FIGURES[state][q]} layout)\n{LABELS[q]}")
            ax.text(0.97, 0.025, f"n = {int(np.isfinite(pred).sum())} predictions",
                    transform=ax.transAxes, ha="right", fontsize=STATS_FONTSIZE,
                    bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))
            ax.grid(True, alpha=0.3)
        grid[0, 0].set_yticks(range(len(soils)), [paper.soil_label(s) for s in soils])
        for row in grid:
            row[0].set_ylabel("Table 2 soil")
        fig.suptitle(f"PREDICTIONS ONLY, no measured data: {state} state "
                     f"({figure_numbers(state)} layout),\nevery Table 1 tire on every "
                     "Table 2 soil", color="C3")
        fig.canvas.draw()                      # ticks made now take these font sizes
    return fig


def plot_fig20(fit=None, ax=None):
    """Fig. 20: Table 2's (CI, q) points, the paper's line and terra's fit."""
    fit = fit or fig20_fit()
    if ax is None:
        _, ax = plt.subplots(figsize=(TEXT_WIDTH, 4.6))
    res = fit.residuals
    ax.plot(res["cone_index"], res["q"], "o", color="k", label="Table 2 (8 soils)")
    ci = np.linspace(0.0, 6.0, 2)
    ax.plot(ci, PAPER_SLOPE * ci + PAPER_INTERCEPT_KGF_CM2, "-", color="C0",
            label=f"paper, eq. (31): q = {PAPER_SLOPE:g} CI − {abs(PAPER_INTERCEPT_KGF_CM2):g}")
    ax.plot(ci, fit.slope * ci + fit.intercept, "--", color="C3",
            label=(f"terra OLS: q = ({fit.slope:.3f} ± {fit.slope_stderr:.3f}) CI "
                   f"{'+' if fit.intercept >= 0 else '−'} ({abs(fit.intercept):.3f} ± "
                   f"{fit.intercept_stderr:.3f})"))
    ax.set(xlim=(0, 6), ylim=(0, 4), xlabel="cone index CI [kgf/cm²]",
           ylabel="radial stress q [kgf/cm²]", title="Fig. 20: q against cone index")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=8)
    return ax.figure


# --------------------------------------------------------------------------- alt text

def fig20_alt():
    """One sentence describing :func:`plot_fig20`, for the figure's alt text."""
    return ("Fig. 20: radial stress q against cone index CI, both in kgf/cm², for the "
            "eight soils of Table 2, with the paper's line q = 0.7 CI − 0.6 (eq. 31) and "
            "terra's least-squares line through the same points.")


def measured_vs_predicted_alt(comparison, state, coverage=None):
    """One sentence describing :func:`plot_measured_vs_predicted`, for its alt text."""
    n = int((comparison["state"] == state).sum())
    first, *_, last = FIGURES[state].values()
    band = (", each test's predicted 5–95 % band as a horizontal bar"
            if coverage is not None else "")
    return (f"Figs. {first}–{last}, {n} test{'s' if n != 1 else ''} in the {state} state: "
            "four scatter plots of measured (vertical) against predicted (horizontal) "
            "sinkage [cm] and rolling resistance [kgf] of the towed wheel and maximum "
            "drawbar pull [kgf] and driving torque [kgf·m] at 100 % slip, with the 1:1 "
            f"line{band} and the number of tests, mean bias, RMSE, mean ratio and R² "
            "in each panel.")


def predictions_by_state_alt(predictions, state):
    """One sentence describing :func:`plot_predictions_by_state`, for its alt text."""
    n = int((predictions["state"] == state).sum())
    return (f"Predictions only, no measured data, in the layout of "
            f"{figure_numbers(state)}: for the {n} Table 1 tire × Table 2 soil "
            f"combinations terra puts in the {state} state, four panels of the predicted "
            "sinkage [cm], rolling resistance [kgf], maximum drawbar pull [kgf] and "
            "maximum driving torque [kgf·m] (horizontal) against the soil (vertical).")


# --------------------------------------------------------------------------- tables

#: Headers of the report's tables: short, with spaces where a header may wrap (the HTML
#: page is ≈ 930 px wide and a table caption does not wrap).
STAT_HEADERS = {"n": "n", "mean_bias": "mean bias m − p", "rmse": "RMSE",
                "mean_ratio": "mean m/p", "r2": "R²", "unit": "unit"}
#: Rows of :func:`coverage_summary_for_display`: what each count of the summary counts.
COVERAGE_ROWS = {"n_measured": "all", "n_band": "with a band", "n_inside": "inside the band",
                 "n_outside": "outside the band", "n_immobilised": "immobilised (no band)",
                 "n_not_computed": "not computed (no band)", "share_inside": "share inside",
                 "n_zero_width": "zero-width bands"}
BAND_HEADERS = {"test_id": "test", "probability_immobilised": "P(immobilised)"}


def _quantity_labels(values):
    return pd.Series(values).map(lambda q: AXIS_NAMES.get(q, q)).to_numpy()


def _pretty_units(values):
    return [pretty(u) for u in values]


def statistics_for_display(stats):
    """The statistics table as a table that fits the page: short, wrapping headers.

    ``stats`` is :func:`~terra.analysis.validation.statistics_table`. The same numbers;
    the group and quantity as columns, the quantity and unit in words.
    """
    out = stats.reset_index()
    out["quantity"] = _quantity_labels(out["quantity"])
    out["unit"] = _pretty_units(out["unit"])
    return out.rename(columns=STAT_HEADERS)


def coverage_summary_for_display(summary):
    """The band coverage summary turned to fit the page: one column per quantity.

    ``summary`` is :attr:`~terra.analysis.validation.BandCoverage.summary`. Rows: the
    counts of :data:`COVERAGE_ROWS` (measurements in all, with a band, inside, ...);
    columns: the four quantities and ``all``. The same numbers.
    """
    out = summary[list(COVERAGE_ROWS)].T.astype(float)
    out.columns = [AXIS_NAMES.get(q, q) for q in out.columns]
    out.index = pd.Index([COVERAGE_ROWS[r] for r in out.index], name="measurements")
    return out.reset_index()


def band_tests_for_display(tests):
    """Each measurement and its band for the report: p05, p95 and the status of each value.

    ``tests`` is :attr:`~terra.analysis.validation.BandCoverage.tests`. Drops ``slip``,
    ``p50`` and ``inside`` (said by ``status``); the same numbers.
    """
    out = tests.drop(columns=["slip", "p50", "inside"])
    out["quantity"] = _quantity_labels(out["quantity"])
    out["unit"] = _pretty_units(out["unit"])
    return out.rename(columns=BAND_HEADERS)


def neither_figure_tables(comparison):
    """The tests in neither figure (firm, immobilised, error), as two tables for a page.

    Returns
    -------
    (pandas.DataFrame, pandas.DataFrame)
        ``conditions``: test, tire, soil, terra's state towed (s = 0) and at s = 1, and
        the error where the inputs cannot be computed (that column only when there is
        one); ``values``: test and each quantity measured and predicted (paper units),
        under two header rows (quantity and unit, then measured / predicted).
        Both in file order; the numbers are those of the comparison.
    """
    others = comparison[~comparison["state"].isin(["rigid", "elastic"])]
    conditions = pd.DataFrame({
        "test": others["test_id"], "tire": others["tire"], "soil": others["soil"],
        "state, towed (s = 0)": others["state"], "state at s = 1": others["state_driven"]})
    if (others["error"] != "").any():
        conditions["error"] = others["error"]
    columns = {("test", ""): others["test_id"].to_numpy()}
    for q in QUANTITIES:                       # two header rows: quantity, then m and p
        for kind in ("measured", "predicted"):
            columns[(f"{AXIS_NAMES[q]} [{_unit(q)}]", kind)] = others[f"{kind}_{q}"].to_numpy()
    values = pd.DataFrame(columns)
    values.columns = pd.MultiIndex.from_tuples(columns)
    return conditions.reset_index(drop=True), values.reset_index(drop=True)


# --------------------------------------------------------------------------- text

NO_DATA_SENTENCE = ("No measured data were supplied, so the figures below show terra's "
                    "predictions only, for every Table 1 tire on every Table 2 soil; "
                    "they are not a validation.")
BAND_SENTENCE = ("a band from assumed ranges covers the assumptions, not the model's "
                 "form error")


def coverage_sentence(coverage):
    """One sentence on a band coverage: k of n inside, those without a band, the caveat.

    ``coverage`` is a :class:`~terra.analysis.validation.BandCoverage`.
    """
    total = coverage.summary.loc["all"]
    n_band, k = int(total["n_band"]), int(total["n_inside"])
    if not int(total["n_measured"]):
        return "No measured values, so no band to compare with."
    text = (f"{k} of {n_band} measurement{'s' if n_band != 1 else ''} "
            f"{'fall' if n_band != 1 else 'falls'} inside the predicted 5–95 % band")
    missing = [f"{int(total[key])} {label}" for key, label in
               (("n_immobilised", "without a band: immobilised in every sample"),
                ("n_not_computed", "without a band: not computed"))
               if int(total[key])]
    if missing:
        text += " (" + "; ".join(missing) + ")"
    flat = int(total["n_zero_width"])
    if flat:
        text += (f"; {flat} of the bands have zero width (no uncertain input moves "
                 "that result for that test)")
    return (f"{text}; {BAND_SENTENCE}. Latin-hypercube sample of {coverage.n} points, "
            f"seed {coverage.seed}.")


def summary(fit, tests, stats=None, coverage=None, *, measured_path=None,
            overrides_path=None):
    """The flat record the batch reads back from the validation report.

    ``fit`` is the Fig. 20 line fit; ``tests`` the comparison of the measured tests
    (:func:`~terra.analysis.validation.predict_for_tests`) or, without measured data,
    the predictions of every Table 1 × Table 2 combination; ``stats`` its
    :func:`~terra.analysis.validation.statistics_table` (``total=True``) and
    ``coverage`` its band coverage, with measured data only. Numpy scalars become
    Python ones and NaN None.
    """
    out = {
        "report": "validation",
        "measured_data": Path(measured_path).name if measured_path else "none",
        "overrides": Path(overrides_path).name if overrides_path else "none",
        "n_tests": len(tests) if measured_path else 0,
        "fig20_slope": fit.slope, "fig20_slope_se": fit.slope_stderr,
        "fig20_intercept_kgf_cm2": fit.intercept,
        "fig20_intercept_se_kgf_cm2": fit.intercept_stderr,
    }
    for state in STATES:
        out[f"n_{state}"] = int((tests["state"] == state).sum())
    if stats is not None:
        for (group, quantity), row in stats.iterrows():
            if group in ("rigid", "elastic", "all"):
                unit = row["unit"].replace("*", "")
                out[f"{group}_{quantity}_n"] = int(row["n"])
                out[f"{group}_{quantity}_bias_{unit}"] = row["mean_bias"]
                out[f"{group}_{quantity}_rmse_{unit}"] = row["rmse"]
                out[f"{group}_{quantity}_ratio"] = row["mean_ratio"]
                out[f"{group}_{quantity}_r2"] = row["r2"]
    if coverage is not None:
        out["band_samples"], out["band_seed"] = coverage.n, coverage.seed
        for quantity, row in coverage.summary.to_dict("index").items():
            for column in ("n_measured", "n_inside", "n_immobilised", "share_inside"):
                out[f"band_{quantity}_{column}"] = row[column]
    out = {k: (v.item() if hasattr(v, "item") else v) for k, v in out.items()}
    return {k: (None if isinstance(v, float) and v != v else v) for k, v in out.items()}
