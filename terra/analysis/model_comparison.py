"""Model against model: Fujimoto (1977) against the cone-index models, Tables 1 × 2.

PREDICTION AGAINST PREDICTION, never a measurement: the pairs, the statistics and the
ratios. Their figures and tables are in :mod:`terra.reports.model_comparison`; what is
compared, and under which assumptions, in docs/cross-check.md.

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

from ..crosscheck import COLUMNS, COMPARABLE, cross_check_cases
from ..io.overrides import load_overrides
from ..model import STATES, Result
from ..units import convert, paper_unit
from . import validation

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
    (towed_check, ci), (driven_check, _) = (cross_check_cases(_at_slip(table, s), r, MODELS)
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
