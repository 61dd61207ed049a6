"""The model-against-model page: its figures, caption, alt texts and tables.

PREDICTION AGAINST PREDICTION, in the layout of Figs. 25–32 and the fonts of the
validation figures (:mod:`terra.reports.validation`); the numbers are those of
:mod:`terra.analysis.model_comparison`.
"""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.ticker import MaxNLocator

from ..analysis.model_comparison import FUJIMOTO, PAIRS, QUANTITIES, comparison_statistics
from ..analysis.validation import statistics
from ..crosscheck import SHORT
from ..units import paper_unit, pretty
from . import validation

#: The label every figure, table caption and heading of this comparison carries.
PREDICTION_LABEL = "prediction against prediction"
#: Said wherever a reader might take a point for a measurement.
NOT_MEASURED = ("Both axes are predictions (Fujimoto's model and a cone-index model); "
                "no point is a measurement.")

#: Fujimoto's quantities as a table names them, with the slip.
TABLE_LABELS = {"rolling_resistance": "R′, towed (s = 0)",
                "net_drawbar_pull": "P′ − f′W (s = 1)",
                "drawbar_pull": "P′, eq. 21 (s = 1)", "torque": "T′ (s = 1)"}
#: Marker of each state of Fujimoto's model in the figure.
MARKERS = {"rigid": dict(marker="o", color="k", mfc="k"),
           "elastic": dict(marker="^", color="C0", mfc="none"),
           "firm": dict(marker="s", color="C2", mfc="none")}
#: Headers for the statistics, saying which way round they are taken: F = Fujimoto's
#: value, m = the model's (Fujimoto in the place of "measured").
STAT_HEADERS = {"n": "n", "mean_bias": "mean bias F − m", "rmse": "RMSE",
                "mean_ratio": "mean F/m", "r2": "R²"}
#: Headers for the ratio summary.
RATIO_HEADERS = {"n": "n", "median": "median F/m", "min": "min F/m", "max": "max F/m",
                 "n_opposite_sign": "n of opposite sign (left out)"}


def for_display(frame):
    """The statistics or the ratio summary of a comparison, as a table for a report.

    ``frame`` is :func:`~terra.analysis.model_comparison.comparison_statistics` or
    :func:`~terra.analysis.model_comparison.ratio_summary`. Compact, to fit a page: one
    ``Fujimoto`` column naming his quantity and its slip (:data:`TABLE_LABELS`), the
    ``model`` column, ``state`` where there is more than one, then the numbers under
    headers that say which way round they are taken (F = Fujimoto, m = model).
    """
    keys = frame.index.to_frame(index=False)
    out = pd.DataFrame({"Fujimoto": keys["fujimoto"].map(TABLE_LABELS),
                        "model": frame["model"].to_numpy()})
    if "state" in keys and keys["state"].nunique() > 1:
        out["state"] = keys["state"]
    numbers = frame.drop(columns=["quantity label", "Fujimoto", "model"]).reset_index(drop=True)
    if "unit" in numbers:
        numbers["unit"] = numbers["unit"].map(pretty)
    return pd.concat([out, numbers.rename(columns={**STAT_HEADERS, **RATIO_HEADERS})], axis=1)


def excluded_sentence(comparison):
    """One paragraph: how many cases are left out at each slip, and why."""
    n = comparison.n_cases
    towed, driven = (comparison.excluded[s] for s in (0.0, 1.0))
    freed = set(towed) - set(driven)
    text = (f"Left out: {len(towed)} of the {n} combinations are immobilised in Fujimoto's "
            f"model when towed (s = 0) and {len(driven)} at 100 % slip (s = 1). His model "
            "gives no value there (no equilibrium), so they are left out of the towed "
            "rolling resistance and of the pull and torque panels respectively.")
    if freed:
        text += (f" {len(freed)} of the {len(towed)} immobilised when towed do carry the "
                 "load at 100 % slip in his model (the soil's shear adds to the support) "
                 "and so appear in the pull and torque panels.")
    if comparison.errors:
        text += (f" {len(comparison.errors)} further combinations could not be computed "
                 "at all and are left out everywhere.")
    return text


#: The two pages of the figure, in the layout of Figs. 25–32: a 2 × 2 grid per slip, the
#: plotted pairs in row-major order; the towed page's fourth cell holds the key (None).
GRIDS = {0.0: (*(p for p in PAIRS if p.plotted and p.slip == 0.0), None),
         1.0: tuple(p for p in PAIRS if p.plotted and p.slip == 1.0)}
#: What each page shows, for its title, caption and alt text.
PAGE_TITLES = {0.0: "towed rolling resistance (s = 0)",
               1.0: "net pull and torque at 100 % slip (s = 1)"}


def caption(comparison, slip=None):
    """The caption under the figure (Markdown): one page (``slip`` 0 or 1), or both."""
    n = comparison.n_cases
    pages = {0.0: ("towed rolling resistance R′ (s = 0) against Wismer–Luth TF (top "
                   "left), Brixius MR (top right) and VTI MR (2018, bottom left); the "
                   "bottom right cell is the key"),
             1.0: ("Fujimoto's net pull P′ − f′W at 100 % slip against the net pull or net "
                   "traction at s = 1 of Wismer–Luth (top left), Brixius (top right) and "
                   "VTI (bottom left), and his driving torque T′ at s = 1 against the "
                   "Wismer–Luth torque (bottom right)")}
    if slip is None:
        shown = (f"First figure: {pages[0.0]}. Second figure: {pages[1.0]}.")
    else:
        shown = pages[float(slip)][0].upper() + pages[float(slip)][1:] + "."
    return (f"**Figure: {PREDICTION_LABEL}, not measurement.** Fujimoto's prediction "
            "(vertical axis) against each cone-index model's prediction (horizontal "
            f"axis) for the {n} Table 1 tire × Table 2 soil combinations, each tire at its "
            f"Table 1 load and inflation pressure; grey line 1:1. {shown} Markers give "
            "Fujimoto's state of the wheel at that slip. Boxes: the validation report's "
            "statistics with Fujimoto (F) in the place of the measurement and the model "
            "(m) in the place of the prediction: n, mean bias F − m (kgf, kgf·m), mean "
            "ratio F/m and R²; the RMSE is in the table below. The models take CI of "
            f"Table 2 as RCI and Fujimoto's rigid-ground δ. {NOT_MEASURED}")


def figure_alt(comparison, slip):
    """One sentence describing the page of :func:`plot_model_comparison`, for alt text."""
    pairs = [p for p in GRIDS[float(slip)] if p is not None]
    shown = "; ".join(f"{FUJIMOTO[p.fujimoto]} against {p.label}" for p in pairs)
    return (f"{PREDICTION_LABEL.capitalize()}, not measurement, {PAGE_TITLES[float(slip)]}: "
            f"{len(pairs)} scatter plots of Fujimoto's prediction (vertical) against a "
            f"cone-index model's prediction (horizontal), in kgf or kgf·m, for the "
            f"{comparison.n_cases} Table 1 tire × Table 2 soil combinations ({shown}), "
            "with the 1:1 line, markers by Fujimoto's state and n, mean bias F − m, mean "
            "ratio F/m and R² in each panel.")


def _limits(quantity, values):
    """Square axis limits for a quantity: the paper's 0–3000, widened to fit the data."""
    top = validation.axis_limit(QUANTITIES[quantity][3], values)
    step = validation.PAPER_AXES[QUANTITIES[quantity][3]] / 3.0
    values = np.asarray(values, dtype=float)
    low = np.nanmin(values) if np.isfinite(values).any() else 0.0
    bottom = -step * np.ceil(-low * 1.05 / step) if low < 0 else 0.0
    return bottom, top


def _stats_text(s):
    if not s["n"]:
        return "n = 0"
    r2 = "–" if np.isnan(s["r2"]) else f"{s['r2']:.2f}"
    return (f"n = {int(s['n'])}\nF − m = {s['mean_bias']:.0f}\nF/m = {s['mean_ratio']:.2f}\n"
            f"R² = {r2}")


def _key_text(comparison, slip, lines=True):
    """The page's note: both axes predictions, F and m, the cases left out.

    ``lines``: short lines for a grid cell; otherwise two lines for a row below the grid.
    """
    unit = pretty(paper_unit("N"))
    n = comparison.n_cases
    left_out = (f"{len(comparison.excluded[0.0])} of {n} towed (s = 0)" if slip == 0.0 else
                f"{len(comparison.excluded[1.0])} of {n} at s = 1")
    torque = ", kgf·m for torque" if slip else ""
    if not lines:
        return (f"{PREDICTION_LABEL.upper()}: no point is a measurement. Boxes: "
                f"F = Fujimoto, m = model\n(F − m in {unit}{torque}). Left out "
                f"(immobilised in Fujimoto's model): {left_out}.")
    return (f"{PREDICTION_LABEL.upper()}:\nno point is a measurement.\n\nBoxes: F = Fujimoto,"
            f"\nm = model (F − m in {unit}{torque}).\n\n"
            f"Left out (immobilised in\nFujimoto's model): {left_out}.")


def plot_model_comparison(comparison, stats=None, *, slip):
    """Fujimoto against each cone-index model, in the layout of Figs. 25–32.

    One page of two, a 2 × 2 grid :data:`terra.reports.validation.TEXT_WIDTH` wide with
    the fonts of the validation figures (no text under 8 pt), the pairs of
    :data:`GRIDS` [``slip``]: ``slip=0`` towed rolling resistance against Wismer–Luth,
    Brixius and VTI, the fourth cell the key; ``slip=1`` net pull at 100 % slip against
    the same three and the torque against Wismer–Luth, the key below the grid. Each
    panel: Fujimoto vertical, the model horizontal, the 1:1 line, points marked by
    Fujimoto's state, the statistics of :func:`comparison_statistics` in a box in the
    corner where it hides the fewest points. Axes in kgf / kgf·m, 0–3000 as in the paper,
    widened (also below zero) to fit every point of that quantity. The title, every panel
    and every axis label say that both axes are predictions.

    Returns
    -------
    matplotlib.figure.Figure
    """
    slip = float(slip)
    stats = comparison_statistics(comparison) if stats is None else stats
    p = comparison.pairs
    cells = GRIDS[slip]
    with plt.rc_context(validation.FONT_SIZES):
        fig = plt.figure(figsize=(validation.TEXT_WIDTH, 7.6 if slip else 6.9),
                         layout="constrained")
        keyed = None in cells                  # a grid cell for the key, or a row below
        spec = fig.add_gridspec(2 if keyed else 3, 2,
                                height_ratios=(1, 1) if keyed else (1, 1, 0.3))
        grid = np.array([[fig.add_subplot(spec[r, c]) for c in range(2)] for r in range(2)])
        boxes, key_ax = [], None
        for i, pair in enumerate(cells):
            row, col = divmod(i, 2)
            ax = grid[row, col]
            if pair is None:
                key_ax = ax
                continue
            part = p[(p["quantity"] == pair.quantity) & (p["fujimoto"] == pair.fujimoto)
                     & (p["model"] == pair.model)]
            same = p[(p["quantity"] == pair.quantity) & p["fujimoto"].isin(
                [q.fujimoto for q in PAIRS if q.plotted and q.quantity == pair.quantity])]
            lo, hi = _limits(pair.quantity, np.concatenate(
                [same["fujimoto_value"], same["model_value"]]))
            ax.plot([lo, hi], [lo, hi], "-", color="0.55", lw=1, label="1:1")
            if lo < 0:
                ax.axhline(0, color="0.8", lw=0.6)
                ax.axvline(0, color="0.8", lw=0.6)
            for state, style in MARKERS.items():
                sub = part[part["state"] == state]
                ax.plot(sub["model_value"], sub["fujimoto_value"], ls="none", ms=3.5,
                        label=f"Fujimoto: {state}", **style)
            unit = pretty(part["unit"].iloc[0])
            ax.set(xlim=(lo, hi), ylim=(lo, hi), aspect="equal",
                   xlabel=f"{pair.label}\n(predicted) [{unit}]")
            for axis in (ax.xaxis, ax.yaxis):   # the same ticks on both axes
                axis.set_major_locator(MaxNLocator(4, steps=[1, 2, 5, 10]))
            left = cells[i - 1] if col else None
            if left is not None and left.quantity == pair.quantity:
                ax.tick_params(labelleft=False)  # the same axes as its left neighbour
            else:
                ax.set_ylabel(f"{FUJIMOTO[pair.fujimoto]}\n(predicted) [{unit}]")
            ax.set_title(f"{QUANTITIES[pair.quantity][4]}:\n"
                         f"Fujimoto against {SHORT[pair.model]}")
            key = (*pair.key, "all")
            s = stats.loc[key] if key in stats.index else statistics([], [])
            boxes.append((ax, _stats_text(s), part["model_value"], part["fujimoto_value"]))
            ax.grid(True, alpha=0.3)
        handles, labels = grid[0, 0].get_legend_handles_labels()
        title = f"Markers (Fujimoto's state at s = {slip:g})"
        if key_ax is not None:                 # the towed page: the key in its 4th cell
            key_ax.axis("off")
            key_ax.legend(handles, labels, loc="upper left", frameon=False, title=title,
                          alignment="left")
            key_ax.text(0.0, 0.52, _key_text(comparison, slip), transform=key_ax.transAxes,
                        va="top", fontsize=validation.STATS_FONTSIZE)
        else:                                  # the s = 1 page: the key in a row below
            key_ax = fig.add_subplot(spec[2, :])
            key_ax.axis("off")
            legend = key_ax.legend(handles, labels, loc="upper center", ncol=len(labels),
                                   frameon=False, title=title, borderaxespad=0)
            note = key_ax.text(0.5, 0.0, _key_text(comparison, slip, lines=False),
                               transform=key_ax.transAxes, ha="center", va="bottom",
                               fontsize=validation.STATS_FONTSIZE)
            for artist in (legend, note):      # the row is sized for them: not laid out
                artist.set_in_layout(False)
        fig.suptitle(f"{PREDICTION_LABEL.upper()}, not measurement: Fujimoto (1977) against "
                     f"the cone-index\nmodels, {PAGE_TITLES[slip]}, every Table 1 tire on "
                     "every Table 2 soil\nat the tire's Table 1 load and pressure",
                     color="C3")
        fig.canvas.draw()                      # place the axes (equal aspect) first
        for box in boxes:
            validation.stats_box(*box)
    return fig


def model_comparison_figures(comparison, stats=None):
    """Both pages of :func:`plot_model_comparison`: ``[towed (s = 0), s = 1]``."""
    stats = comparison_statistics(comparison) if stats is None else stats
    return [plot_model_comparison(comparison, stats, slip=slip) for slip in GRIDS]
