"""Model against model: Fujimoto (1977) against the cone-index models, Tables 1 × 2.

PREDICTION AGAINST PREDICTION. Nothing here is a measurement: Fujimoto's prediction is
set against the predictions of the empirical cone-index models
(:mod:`terra.equations.cone_index_models`, wired by :mod:`terra.crosscheck`) for every
Table 1 tire on every Table 2 soil, at the tire's Table 1 load and inflation pressure
(the matrix of :func:`terra.analysis.validation.paper_combinations`, 13 × 8 = 104
cases). The models take the cone index of Table 2 as their rating cone index (RCI = CI,
an assumption) and Fujimoto's rigid-ground deflection δ (eq. 14) at that load and
pressure; each was fitted on its own tires, soils and slips, and 100 % slip lies beyond
all of them.

Pairs compared (:data:`PAIRS`), in the paper's units (kgf, kgf·m):

* towed rolling resistance (s = 0): Fujimoto R′ against Wismer–Luth TF, Brixius MR and
  VTI MR (2018 recalibration);
* pull at 100 % slip (s = 1): Fujimoto's net pull P′ − f′W against Wismer–Luth net pull,
  Brixius net traction and VTI net pull; Fujimoto's P′ (eq. 21, without f′W) against the
  same, for the statistics only;
* torque at 100 % slip (s = 1): Fujimoto T′ against the Wismer–Luth torque.

Cases Fujimoto's model finds immobilised (no equilibrium) have no Fujimoto value and are
left out of the pairs at that slip; :attr:`ModelComparison.excluded` lists them. The
statistics are those of the validation report (:func:`terra.analysis.validation.statistics`)
with Fujimoto in the place of "measured" and the model in the place of "predicted": bias
= Fujimoto − model, mean ratio = mean of Fujimoto/model.

One resolve of the 104 cases and one vectorised :func:`~terra.io.cases.predict_table` per
slip; no loop over cases.

>>> c = compare_models()
>>> c.n_cases, {s: len(ids) for s, ids in c.excluded.items()}
(104, {0.0: 12, 1.0: 2})
>>> r = ratio_summary(c)
>>> row = r.loc[("rolling_resistance", "rolling_resistance", "wismer-luth")]
>>> int(row["n"]), bool(row["min"] < row["median"] < row["max"])
(92, True)
"""

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..crosscheck import COLUMNS, COMPARABLE, SHORT, cross_check_table
from ..io.overrides import load_overrides
from ..model import STATES, Result
from ..units import convert, paper_unit, pretty
from . import validation

#: The label every figure, table caption and heading of this comparison carries.
PREDICTION_LABEL = "prediction against prediction"
#: Said wherever a reader might take a point for a measurement.
NOT_MEASURED = ("Both axes are predictions (Fujimoto's model and a cone-index model); "
                "no point is a measurement.")

#: Quantities: key → (SI unit, slip, label, the validation quantity whose axes it uses,
#: short label for a panel title).
QUANTITIES = {
    "rolling_resistance": ("N", 0.0, "towed rolling resistance (s = 0)",
                           "rolling_resistance", "towed rolling resistance"),
    "pull": ("N", 1.0, "pull at 100 % slip (s = 1)", "max_drawbar_pull",
             "pull at 100 % slip"),
    "torque": ("N*m", 1.0, "torque at 100 % slip (s = 1)", "max_torque",
               "torque at 100 % slip"),
}
#: Fujimoto's Result fields used, with their labels.
FUJIMOTO = {
    "rolling_resistance": "Fujimoto R′",
    "net_drawbar_pull": "Fujimoto P′ − f′W",
    "drawbar_pull": "Fujimoto P′ (eq. 21)",
    "torque": "Fujimoto T′",
}
#: Fujimoto's quantities as a table names them, with the slip.
TABLE_LABELS = {"rolling_resistance": "R′, towed (s = 0)",
                "net_drawbar_pull": "P′ − f′W (s = 1)",
                "drawbar_pull": "P′, eq. 21 (s = 1)", "torque": "T′ (s = 1)"}
#: The models compared, in :data:`terra.crosscheck.MODEL_KEYS` order.
MODELS = ("wismer-luth", "brixius", "vti")


@dataclass(frozen=True)
class Pair:
    """One comparison: a Fujimoto Result field against one model's column."""

    quantity: str        #: key of :data:`QUANTITIES`
    fujimoto: str        #: field of :class:`terra.model.Result`
    model: str           #: key of :data:`terra.crosscheck.MODEL_KEYS`
    column: str          #: column of :data:`terra.crosscheck.COLUMNS`
    label: str           #: the model's quantity, short
    plotted: bool = True

    @property
    def key(self):
        return (self.quantity, self.fujimoto, self.model)

    @property
    def slip(self):
        return QUANTITIES[self.quantity][1]


# the columns come from terra.crosscheck.COMPARABLE; these are this page's short axis names
_PULL_LABEL = {"wismer-luth": "Wismer–Luth net pull", "brixius": "Brixius net traction NT",
               "vti": "VTI net pull"}
_RESISTANCE_LABEL = {"wismer-luth": "Wismer–Luth TF", "brixius": "Brixius MR",
                     "vti": "VTI MR (2018)"}
_MODEL_PULLS = tuple((m, p, _PULL_LABEL[m]) for m, _, _, p in COMPARABLE if p)
#: Every pair, in the order of the figure and the tables.
PAIRS = (
    *(Pair("rolling_resistance", "rolling_resistance", m, r, _RESISTANCE_LABEL[m])
      for m, _, r, p in COMPARABLE if p),
    *(Pair("pull", "net_drawbar_pull", m, c, label) for m, c, label in _MODEL_PULLS),
    *(Pair("pull", "drawbar_pull", m, c, label, plotted=False) for m, c, label in _MODEL_PULLS),
    Pair("torque", "torque", "wismer-luth", "wismer_luth_torque", "Wismer–Luth torque"),
)
_UNITS = {name: unit for cols in COLUMNS.values() for name, unit, _ in cols}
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


@dataclass
class ModelComparison:
    """Fujimoto against the cone-index models over a set of cases, in the paper's units.

    ``cases`` has one row per case (all of them): ``test_id``, ``tire``, ``soil``,
    ``cone_index`` [kgf/cm²] the models used, ``load`` [kgf], ``state_towed`` and
    ``state_driven`` (Fujimoto's state at s = 0 and s = 1, "error" where the inputs
    cannot be computed), ``fujimoto_<field>`` for each of :data:`FUJIMOTO` and each
    model column of :data:`PAIRS` (kgf or kgf·m). ``pairs`` has one row per
    (pair, case with a Fujimoto value at the pair's slip): ``quantity``, ``fujimoto``,
    ``model``, ``column``, ``test_id``, ``tire``, ``soil``, ``state``,
    ``fujimoto_value``, ``model_value``, ``unit``. ``excluded`` maps each slip to the
    ids of the immobilised cases left out there; ``errors`` lists the ids of cases that
    could not be computed at all.
    """

    cases: pd.DataFrame
    pairs: pd.DataFrame
    excluded: dict
    errors: list

    @property
    def n_cases(self):
        return len(self.cases)


def _at_slip(table, slip):
    """``table`` with every row at ``slip`` (a shallow copy; ``table`` is unchanged)."""
    return replace(table, values={**table.values, "slip": np.full(table.n, float(slip))})


def compare_models(overrides=None, table=None):
    """Fujimoto's prediction and the cone-index models' for every case of a table.

    Parameters
    ----------
    overrides : mapping or path, optional
        Overrides (:mod:`terra.io.overrides`) applied when the paper's matrix is
        resolved; ignored when ``table`` is given.
    table : CaseTable, optional
        Resolved cases; by default every Table 1 tire on every Table 2 soil
        (:func:`terra.analysis.validation.paper_combinations`).

    Returns
    -------
    ModelComparison
        In the paper's units; immobilised cases are left out of ``pairs`` at the slip
        where they are immobilised and listed in ``excluded``.
    """
    if table is None:
        if isinstance(overrides, (str, Path)):
            overrides = load_overrides(overrides)
        combinations = validation.paper_combinations()
        table = combinations.resolved(overrides) if overrides else combinations.table
    towed, driven = validation.predict_tests(table)
    by_slip = {0.0: towed, 1.0: driven}
    (towed_check, ci), (driven_check, _) = (cross_check_table(_at_slip(table, s), r, MODELS)
                                             for s, r in by_slip.items())
    checks = {0.0: towed_check, 1.0: driven_check}
    text = table.text
    ids = text.get("test_id")
    if ids is None or not (ids != "").all():
        ids = np.array([f"{t} on {s}" for t, s in zip(text["tire"], text["soil"])], dtype=object)
    state = {s: np.where(r.state == "", "error", r.state).astype(object)
             for s, r in by_slip.items()}
    cases = pd.DataFrame({"test_id": ids, "tire": text["tire"], "soil": text["soil"],
                          "cone_index": convert(ci, "Pa", "kgf/cm**2"),
                          "load": convert(table.values["load"], "N", "kgf"),
                          "state_towed": state[0.0], "state_driven": state[1.0]})
    units = Result.units()
    columns = {}
    for pair in PAIRS:
        result = by_slip[pair.slip]
        name = f"fujimoto_{pair.fujimoto}"
        columns.setdefault(name, convert(getattr(result, pair.fujimoto), units[pair.fujimoto],
                                         paper_unit(units[pair.fujimoto])))
        unit = _UNITS[pair.column]
        columns.setdefault(pair.column, convert(checks[pair.slip].values[pair.column], unit,
                                                paper_unit(unit)))
    cases = pd.concat([cases, pd.DataFrame(columns)], axis=1)
    cases.attrs["units"] = {n: paper_unit(_UNITS.get(n) or units[n.removeprefix("fujimoto_")])
                            for n in columns}
    parts = []
    for pair in PAIRS:                         # ten pairs, each a whole column at once
        keep = ~np.isin(state[pair.slip], ("immobilised", "error"))
        part = cases.loc[keep, ["test_id", "tire", "soil"]].copy()
        part.insert(0, "quantity", pair.quantity)
        part.insert(1, "fujimoto", pair.fujimoto)
        part.insert(2, "model", pair.model)
        part.insert(3, "column", pair.column)
        part["state"] = state[pair.slip][keep]
        part["fujimoto_value"] = cases[f"fujimoto_{pair.fujimoto}"].to_numpy()[keep]
        part["model_value"] = cases[pair.column].to_numpy()[keep]
        part["unit"] = paper_unit(QUANTITIES[pair.quantity][0])
        parts.append(part)
    pairs = pd.concat(parts, ignore_index=True)
    excluded = {s: list(ids[state[s] == "immobilised"]) for s in by_slip}
    errors = list(ids[state[0.0] == "error"])
    return ModelComparison(cases, pairs, excluded, errors)


def _pair(key):
    return next(p for p in PAIRS if p.key == tuple(key))


def _labelled(frame, keys):
    """``frame`` indexed by pair keys, with the quantity, Fujimoto and model labels first."""
    pairs = [_pair(k) for k in keys]
    labels = pd.DataFrame({"quantity label": [QUANTITIES[p.quantity][2] for p in pairs],
                           "Fujimoto": [FUJIMOTO[p.fujimoto] for p in pairs],
                           "model": [p.label for p in pairs]}, index=frame.index)
    return pd.concat([labels, frame], axis=1)


def comparison_statistics(comparison, by_state=False):
    """The validation report's statistics of Fujimoto against each model, per pair.

    :func:`terra.analysis.validation.statistics` with Fujimoto's value in the place of
    "measured" and the model's in the place of "predicted": ``mean_bias`` = mean of
    Fujimoto − model, ``rmse``, ``mean_ratio`` = mean of Fujimoto/model, ``r2`` taking the
    model's value as the prediction of Fujimoto's. Pairs with a NaN are dropped.

    Parameters
    ----------
    comparison : ModelComparison
    by_state : bool
        Also one row per Fujimoto state (rigid, elastic, firm) before the row ``"all"``.

    Returns
    -------
    pandas.DataFrame
        Index (quantity, fujimoto, model, state); columns ``quantity label``,
        ``Fujimoto``, ``model`` (labels), ``n``, ``mean_bias``, ``rmse`` (paper units,
        see ``unit``), ``mean_ratio``, ``r2``, ``unit``; every pair of :data:`PAIRS`, in
        that order.
    """
    rows, keys = [], []
    groups = comparison.pairs.groupby(["quantity", "fujimoto", "model"], sort=False)
    for pair in PAIRS:
        part = groups.get_group(pair.key)
        present = set(part["state"])
        subsets = [(s, part[part["state"] == s]) for s in STATES if s in present] \
            if by_state else []
        for state, sub in (*subsets, ("all", part)):
            rows.append({**validation.statistics(sub["fujimoto_value"], sub["model_value"]),
                         "unit": part["unit"].iloc[0]})
            keys.append((*pair.key, state))
    index = pd.MultiIndex.from_tuples(keys, names=["quantity", "fujimoto", "model", "state"])
    frame = pd.DataFrame(rows, index=index)
    return _labelled(frame, [k[:3] for k in keys])


def ratio_summary(comparison):
    """Median, min and max over the cases of the ratio Fujimoto / model, per pair.

    Over the cases where both values are finite and of the same sign (immobilised cases
    are already out): a ratio across a change of sign (a model or Fujimoto predicting the
    wheel cannot pull at 100 % slip) has no meaning as a factor, so those cases are left
    out of n, the median and the range and counted in ``n_opposite_sign``.

    Returns
    -------
    pandas.DataFrame
        Index (quantity, fujimoto, model) in :data:`PAIRS` order; columns
        ``quantity label``, ``Fujimoto``, ``model`` (labels), ``n``, ``median``, ``min``,
        ``max``, ``n_opposite_sign``.
    """
    p = comparison.pairs
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = p["fujimoto_value"] / p["model_value"]
    ok = np.isfinite(p["fujimoto_value"]) & np.isfinite(p["model_value"]) & (p["model_value"] != 0)
    frame = pd.DataFrame({"quantity": p["quantity"], "fujimoto": p["fujimoto"],
                          "model": p["model"], "ratio": ratio})[ok]
    keys_ = ["quantity", "fujimoto", "model"]
    same = frame[frame["ratio"] > 0].groupby(keys_, sort=False)["ratio"]
    opposite = frame.groupby(keys_, sort=False)["ratio"].apply(lambda r: int((r <= 0).sum()))
    out = pd.DataFrame({"n": same.size(), "median": same.median(), "min": same.min(),
                        "max": same.max()}).reindex(opposite.index)
    out["n_opposite_sign"] = opposite
    keys = [p.key for p in PAIRS]
    out = out.reindex(pd.MultiIndex.from_tuples(keys, names=["quantity", "fujimoto", "model"]))
    out["n"] = out["n"].fillna(0).astype(int)
    out["n_opposite_sign"] = out["n_opposite_sign"].fillna(0).astype(int)
    return _labelled(out, keys)


def for_display(frame):
    """A table of :func:`comparison_statistics` or :func:`ratio_summary` for a report.

    Compact, to fit a page: one ``Fujimoto`` column naming his quantity and its slip
    (:data:`TABLE_LABELS`), the ``model`` column, ``state`` where there is more than one,
    then the numbers under headers that say which way round they are taken (F =
    Fujimoto, m = model).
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

    One page of two, a 2 × 2 grid :data:`terra.analysis.validation.TEXT_WIDTH` wide with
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
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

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
            s = stats.loc[key] if key in stats.index else validation.statistics([], [])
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
