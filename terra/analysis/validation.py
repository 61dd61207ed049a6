"""Validation against measured tests: Figs. 20 and 25–32 of Fujimoto (1977).

The paper's own measured points (Figs. 25–32) were lost from the available scan. This
module never supplies measured values: they come only from a file the user gives, read
by :func:`terra.io.measured.read_measured`. Without one,
:func:`predict_paper_combinations` gives the predicted values for every Table 1 ×
Table 2 combination, to be shown as predictions only.

Predictions run column-wise: one resolved :class:`~terra.io.cases.CaseTable` of the
tests, predicted towed (s = 0) and at 100 % slip (s = 1) in two vectorised calls.

>>> s = statistics([2.0, 4.0, 6.0, 8.0], [1.0, 5.0, 6.0, 6.0])
>>> s["n"], s["mean_bias"], round(s["rmse"], 4), round(s["mean_ratio"], 4), s["r2"]
(4, 0.5, 1.2247, 1.2833, 0.7)
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..io import paper
from ..io.cases import predict_table, resolve
from ..io.measured import MeasuredData
from ..io.overrides import load_overrides
from ..io.tables import Column, RawTable
from ..fig20 import fig20_fit
from ..uncertainty import DEFAULT_SEED
from ..model import STATES
from ..units import convert

#: Measured quantities: name → (SI unit, the paper's unit in Figs. 25–32, Result field, slip).
QUANTITIES = {
    "sinkage": ("m", "cm", "sinkage", 0.0),
    "rolling_resistance": ("N", "kgf", "rolling_resistance", 0.0),
    "max_drawbar_pull": ("N", "kgf", "drawbar_pull", 1.0),
    "max_torque": ("N*m", "kgf*m", "torque", 1.0),
}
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
NO_DATA_SENTENCE = ("No measured data were supplied, so the figures below show terra's "
                    "predictions only, for every Table 1 tire on every Table 2 soil; "
                    "they are not a validation.")
PAPER_SOURCE = "prediction only: Table 1 tire on Table 2 soil, no measurement"


# --------------------------------------------------------------------------- predictions

def predict_tests(table):
    """``(towed, driven)``: :class:`~terra.model.Result` of every test at s = 0 and s = 1.

    Two vectorised calls; rows of ``table`` with an error have state ``""`` and NaN.
    """
    return predict_table(table, slip=0.0), predict_table(table, slip=1.0)


def predicted_matrix(towed, driven):
    """(tests × quantities) predicted values in SI, in the order of :data:`QUANTITIES`."""
    return np.column_stack([np.asarray(getattr(towed if slip == 0.0 else driven, field),
                                       dtype=float)
                            for _, _, field, slip in QUANTITIES.values()])


def predict_for_tests(measured, overrides=None):
    """terra's prediction for every measured test, side by side with the measurement.

    Parameters
    ----------
    measured : MeasuredData
        From :func:`terra.io.measured.read_measured` (or :func:`paper_combinations`).
    overrides : mapping or path, optional
        Overrides (:mod:`terra.io.overrides`), applied when the tests are resolved.

    Returns
    -------
    pandas.DataFrame
        Per test: ``test_id``, ``source``, ``tire``, ``soil``, ``state`` (terra's state of
        the towed wheel: rigid, elastic, firm, immobilised, or "error"), ``state_driven``
        (at s = 1), ``error``, and ``measured_<q>`` / ``predicted_<q>`` for each
        quantity in the paper's units (cm, kgf, kgf·m; see ``attrs["units"]``).
        Sinkage and rolling resistance are predicted for the towed wheel (s = 0), drawbar
        pull and torque at s = 1. The state decides the figure: rigid → Figs. 25–28,
        elastic → Figs. 29–32; firm and immobilised tests belong to neither.
    """
    table = resolved_tests(measured, overrides)
    return comparison(measured, table, *predict_tests(table))


def resolved_tests(measured, overrides=None):
    """The resolved :class:`~terra.io.cases.CaseTable` of the tests, with ``overrides``.

    The table :func:`predict_for_tests` and :func:`band_coverage` both predict from:
    ``measured.table`` itself when there are no overrides.
    """
    if isinstance(overrides, (str, Path)):
        overrides = load_overrides(overrides)
    return measured.resolved(overrides) if overrides else measured.table


def comparison(measured, table, towed, driven):
    """The frame :func:`predict_for_tests` returns, from its predictions (SI)."""
    state = np.where(towed.state == "", "error", towed.state)
    errors = np.full(table.n, "", dtype=object)
    for i, err in table.errors.items():
        errors[i] = str(err)
    frame = pd.DataFrame({
        "test_id": measured.test_id, "source": measured.source,
        "tire": measured.text("tire"), "soil": measured.text("soil"),
        "state": state.astype(object),
        "state_driven": np.where(driven.state == "", "error", driven.state).astype(object),
        "error": errors})
    predicted = predicted_matrix(towed, driven)
    for j, (q, (si, unit, _, _)) in enumerate(QUANTITIES.items()):
        frame[f"measured_{q}"] = convert(measured.columns[q], si, unit)
        frame[f"predicted_{q}"] = convert(predicted[:, j], si, unit)
    frame.attrs["units"] = {q: spec[1] for q, spec in QUANTITIES.items()}
    frame.attrs["path"] = measured.path
    return frame


def paper_combinations():
    """Every Table 1 tire on every Table 2 soil, as :class:`MeasuredData` with no data.

    Its measured columns are all NaN and its ``source`` says so: it carries no
    measurement, only the test conditions, for :func:`predict_paper_combinations`.
    """
    pairs = [(t, s) for t in paper.tire_ids() for s in paper.soil_ids()]
    frame = pd.DataFrame({"test_id": [f"{t} on {s}" for t, s in pairs],
                          "source": PAPER_SOURCE, "tire": [t for t, _ in pairs],
                          "soil": [s for _, s in pairs]}, dtype=object)
    raw = RawTable(frame, [Column(n, n, "") for n in frame.columns],
                   np.arange(1, len(frame) + 1), kind="measured")
    table = resolve(raw)
    return MeasuredData(raw, table, {q: np.full(table.n, np.nan) for q in QUANTITIES})


def predict_paper_combinations(overrides=None):
    """:func:`predict_for_tests` for every Table 1 × Table 2 combination (no measured data)."""
    return predict_for_tests(paper_combinations(), overrides)


# --------------------------------------------------------------------------- statistics

STAT_COLUMNS = ("n", "mean_bias", "rmse", "mean_ratio", "r2")


def statistics(measured, predicted):
    r"""Agreement statistics of measured against predicted values.

    Pairs where either value is NaN are dropped; with e_i = m_i − p_i over the n
    remaining pairs (m measured, p predicted):

    .. math::

        \text{mean bias} = \frac{1}{n}\sum e_i \qquad
        \text{RMSE} = \sqrt{\frac{1}{n}\sum e_i^2} \qquad
        \text{mean ratio} = \frac{1}{n}\sum \frac{m_i}{p_i}

        R^2 = 1 - \frac{SS_{res}}{SS_{tot}}, \quad SS_{res} = \sum e_i^2, \quad
        SS_{tot} = \sum (m_i - \bar m)^2

    R² takes the prediction itself as the model (no regression line is fitted), so it
    can be negative; it is NaN when n < 2 or every m_i is equal. The mean ratio skips
    pairs with p_i = 0 and is NaN if none remain. A positive bias means the measured
    values exceed the predicted ones.

    Parameters
    ----------
    measured, predicted : array_like
        Same length, same unit.

    Returns
    -------
    dict
        ``n``, ``mean_bias``, ``rmse`` (unit of the inputs), ``mean_ratio``, ``r2`` [-].
    """
    m = np.asarray(measured, dtype=float)
    p = np.asarray(predicted, dtype=float)
    keep = np.isfinite(m) & np.isfinite(p)
    m, p = m[keep], p[keep]
    n = int(m.size)
    if n == 0:
        return {"n": 0, "mean_bias": np.nan, "rmse": np.nan, "mean_ratio": np.nan, "r2": np.nan}
    e = m - p
    nonzero = p != 0
    ratio = float(np.mean(m[nonzero] / p[nonzero])) if nonzero.any() else np.nan
    ss_tot = float(np.sum((m - m.mean()) ** 2))
    r2 = 1.0 - float(np.sum(e ** 2)) / ss_tot if n >= 2 and ss_tot > 0 else np.nan
    return {"n": n, "mean_bias": float(e.mean()), "rmse": float(np.sqrt(np.mean(e ** 2))),
            "mean_ratio": ratio, "r2": r2}


def statistics_table(comparison, by="state", total=False):
    """:func:`statistics` per group (default: terra's state) and quantity.

    With ``total=True`` a group ``"all"`` over every test is added at the end.

    Returns
    -------
    pandas.DataFrame
        Index (group, quantity); columns ``n``, ``mean_bias``, ``rmse`` (paper units, see
        ``unit``), ``mean_ratio``, ``r2``, ``unit``. Groups with no measured pair of a
        quantity are listed with n = 0.
    """
    rows = []
    present = set(comparison[by])
    groups = ([g for g in (*STATES, "error") if g in present] if by == "state"
              else sorted(present))
    parts = [(g, comparison[comparison[by] == g]) for g in groups]
    if total:
        parts.append(("all", comparison))
    for group, part in parts:
        for q in QUANTITIES:
            s = statistics(part[f"measured_{q}"], part[f"predicted_{q}"])
            rows.append({by: group, "quantity": q, **s, "unit": QUANTITIES[q][1]})
    if not rows:
        return pd.DataFrame(columns=[by, "quantity", *STAT_COLUMNS, "unit"]).set_index(
            [by, "quantity"])
    return pd.DataFrame(rows).set_index([by, "quantity"])


# --------------------------------------------------------------------------- band coverage

#: Band statuses of one measurement, in the order the summary counts them.
BAND_STATUSES = ("inside", "outside", "immobilised", "not computed")
#: Samples and seed of the band by default (the design reports use the same seed).
BAND_SAMPLES, BAND_SEED = 1000, DEFAULT_SEED
#: A measurement on the band's edge within this relative rounding counts as inside.
BAND_TOLERANCE = 1e-9
BAND_SENTENCE = ("a band from assumed ranges covers the assumptions, not the model's "
                 "form error")


@dataclass(frozen=True)
class BandCoverage:
    """How many measurements fall inside terra's predicted 5–95 % band.

    ``tests`` has one row per test and measured quantity (file order, then the order of
    :data:`QUANTITIES`): ``test_id``, ``state`` (terra's nominal state at the quantity's
    slip: ``state`` of the comparison for s = 0, ``state_driven`` for s = 1), ``quantity``,
    ``slip`` (0 or 1), ``measured``, ``p05``, ``p50``,
    ``p95`` (paper units, ``unit``), ``inside`` (bool), ``status`` (one of
    :data:`BAND_STATUSES`) and ``probability_immobilised`` at that slip. ``summary`` has
    one row per quantity and ``all``: ``n_measured`` = ``n_inside`` + ``n_outside`` +
    ``n_immobilised`` + ``n_not_computed``, ``n_band`` = ``n_inside`` + ``n_outside``,
    ``share_inside`` = ``n_inside`` / ``n_band`` (NaN when no measurement has a band),
    and ``n_zero_width`` (bands of zero width: no uncertain input moves that result).
    ``n`` and ``seed`` are the propagation's; ``names`` the inputs sampled.
    """

    tests: pd.DataFrame
    summary: pd.DataFrame
    n: int
    seed: int
    names: tuple

    def bands(self, quantity):
        """p05, p95 (paper units), inside and status of ``quantity``, indexed by test_id."""
        part = self.tests[self.tests["quantity"] == quantity]
        return part.set_index("test_id")[["p05", "p95", "inside", "status"]]

    def sentence(self):
        """One sentence: k of n measurements inside, those without a band, the caveat."""
        total = self.summary.loc["all"]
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
        return (f"{text}; {BAND_SENTENCE}. Latin-hypercube sample of {self.n} points, "
                f"seed {self.seed}.")


def band_coverage(measured, overrides=None, n=BAND_SAMPLES, seed=BAND_SEED):
    """Propagate each test's uncertain inputs and count the measurements inside the band.

    The tests are resolved as for :func:`predict_for_tests` (:func:`resolved_tests`) and
    their declared ranges (:func:`terra.uncertainty.case_ranges`) propagated by
    :func:`terra.uncertainty.propagate`, once towed (s = 0: sinkage, rolling resistance)
    and once at s = 1 (drawbar pull, torque against the measured maxima), each over every
    test that has a measurement at that slip, with the same ``n`` samples and ``seed``.
    The band is the 5th to 95th percentile over the samples that are not immobilised; a
    measurement is inside when p05 ≤ measured ≤ p95 (within :data:`BAND_TOLERANCE`,
    relative). A test immobilised in every sample has no band and is counted as
    ``immobilised``, one whose band is NaN otherwise (an input error, or a result the
    model does not give) as ``not computed``; neither enters the share inside.

    Parameters
    ----------
    measured : MeasuredData
        From :func:`terra.io.measured.read_measured`.
    overrides : mapping or path, optional
        As for :func:`predict_for_tests`; ranges given there (``<name>_low`` and
        ``<name>_high``) replace the declared ones.
    n, seed : int
        Latin-hypercube samples per test and their seed (the same seed gives the same
        bands).

    Returns
    -------
    BandCoverage
    """
    from .. import uncertainty

    table = resolved_tests(measured, overrides)
    states = {slip: np.where(r.state == "", "error", r.state).astype(object)
              for slip, r in zip((0.0, 1.0), predict_tests(table))}
    spreads = {}
    for slip in sorted({spec[3] for spec in QUANTITIES.values()}):
        have = np.zeros(table.n, dtype=bool)
        for q, spec in QUANTITIES.items():
            if spec[3] == slip:
                have |= np.isfinite(measured.columns[q])
        spreads[slip] = uncertainty.propagate(table, n=n, seed=seed, mask=have, slip=slip)
    parts = []
    for q, (si, unit, field, slip) in QUANTITIES.items():
        m = measured.columns[q]
        rows = np.flatnonzero(np.isfinite(m))
        spread = spreads[slip]
        band = spread.percentiles[field][rows]
        lo, mid, hi = (convert(band[:, j], si, unit) for j in range(3))
        value = convert(m[rows], si, unit)
        stuck = spread.probabilities["immobilised"][rows]
        tol = BAND_TOLERANCE * np.fmax(np.abs(lo), np.abs(hi))
        with np.errstate(invalid="ignore"):
            inside = (value >= lo - tol) & (value <= hi + tol)
        has_band = np.isfinite(lo) & np.isfinite(hi)
        status = np.where(has_band, np.where(inside, "inside", "outside"),
                          np.where(stuck == 1.0, "immobilised", "not computed"))
        parts.append(pd.DataFrame({
            "test_id": measured.test_id[rows], "state": states[slip][rows],
            "quantity": q, "slip": slip, "measured": value, "p05": lo, "p50": mid,
            "p95": hi, "unit": unit, "inside": inside & has_band,
            "status": status.astype(object), "probability_immobilised": stuck,
            "_order": rows}))
    tests = (pd.concat(parts, ignore_index=True).sort_values("_order", kind="stable")
             .drop(columns="_order").reset_index(drop=True))
    names = tuple(dict.fromkeys(name for s in spreads.values() for name in s.names))
    return BandCoverage(tests, coverage_summary(tests), int(n), int(seed), names)


def coverage_summary(tests):
    """The ``summary`` of :class:`BandCoverage` from its ``tests`` frame."""
    rows = {}
    for q in (*QUANTITIES, "all"):
        part = tests if q == "all" else tests[tests["quantity"] == q]
        counts = {f"n_{s.replace(' ', '_')}": int((part["status"] == s).sum())
                  for s in BAND_STATUSES}
        n_band = counts["n_inside"] + counts["n_outside"]
        banded = part[part["status"].isin(("inside", "outside"))]
        rows[q] = {"n_measured": len(part), "n_band": n_band, **counts,
                   "share_inside": counts["n_inside"] / n_band if n_band else np.nan,
                   "n_zero_width": int((banded["p95"] - banded["p05"] <= BAND_TOLERANCE *
                                        banded["p95"].abs()).sum())}
    return pd.DataFrame.from_dict(rows, orient="index").rename_axis("quantity")


# --------------------------------------------------------------------------- Fig. 20

def plot_fig20(fit=None, ax=None):
    """Fig. 20: Table 2's (CI, q) points, the paper's line and terra's fit."""
    import matplotlib.pyplot as plt
    from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE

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
    :class:`BandCoverage` of the same tests) each point gets its predicted 5–95 % band as
    a horizontal bar at the measured value, and the box the number of measurements
    inside their band. No text is smaller than 8 pt (:data:`FONT_SIZES`).

    Returns
    -------
    matplotlib.figure.Figure
        Its four axes in the order of the paper's figures (25–28 or 29–32).
    """
    import matplotlib.pyplot as plt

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
    import matplotlib.pyplot as plt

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
    from ..units import pretty
    return [pretty(u) for u in values]


def statistics_for_display(stats):
    """:func:`statistics_table` as a table that fits the page: short, wrapping headers.

    The same numbers; the group and quantity as columns, the quantity and unit in words.
    """
    out = stats.reset_index()
    out["quantity"] = _quantity_labels(out["quantity"])
    out["unit"] = _pretty_units(out["unit"])
    return out.rename(columns=STAT_HEADERS)


def coverage_summary_for_display(summary):
    """:attr:`BandCoverage.summary` turned to fit the page: one column per quantity.

    Rows: the counts of :data:`COVERAGE_ROWS` (measurements in all, with a band, inside,
    ...); columns: the four quantities and ``all``. The same numbers.
    """
    out = summary[list(COVERAGE_ROWS)].T.astype(float)
    out.columns = [AXIS_NAMES.get(q, q) for q in out.columns]
    out.index = pd.Index([COVERAGE_ROWS[r] for r in out.index], name="measurements")
    return out.reset_index()


def band_tests_for_display(tests):
    """:attr:`BandCoverage.tests` for the report: p05, p95 and the status of each value.

    Drops ``slip``, ``p50`` and ``inside`` (said by ``status``); the same numbers.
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


def state_counts(comparison):
    """Number of tests in each state (terra's, towed wheel)."""
    counts = comparison["state"].value_counts()
    order = [s for s in (*STATES, "error") if s in counts.index]
    return counts.reindex(order).rename("tests").rename_axis("state").to_frame()
