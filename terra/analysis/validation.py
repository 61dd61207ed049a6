"""Measured tests against terra's predictions: statistics and the 5–95 % band coverage.

Figs. 20 and 25–32 of Fujimoto (1977); the figures and tables of the report are in
:mod:`terra.reports.validation`, the measured-data file in :mod:`terra.io.measured`.

>>> s = statistics([2.0, 4.0, 6.0, 8.0], [1.0, 5.0, 6.0, 6.0])
>>> s["n"], s["mean_bias"], round(s["rmse"], 4), round(s["mean_ratio"], 4), s["r2"]
(4, 0.5, 1.2247, 1.2833, 0.7)
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import uncertainty
from ..io import paper
from ..io.cases import predict_table, resolve
from ..io.measured import MeasuredData
from ..io.overrides import load_overrides
from ..io.tables import Column, RawTable
from ..model import STATES
from ..units import convert

#: Measured quantities: name → (SI unit, the paper's unit in Figs. 25–32, Result field, slip).
QUANTITIES = {
    "sinkage": ("m", "cm", "sinkage", 0.0),
    "rolling_resistance": ("N", "kgf", "rolling_resistance", 0.0),
    "max_drawbar_pull": ("N", "kgf", "drawbar_pull", 1.0),
    "max_torque": ("N*m", "kgf*m", "torque", 1.0),
}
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
BAND_SAMPLES, BAND_SEED = 1000, uncertainty.DEFAULT_SEED
#: A measurement on the band's edge within this relative rounding counts as inside.
BAND_TOLERANCE = 1e-9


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


def state_counts(comparison):
    """Number of tests in each state (terra's, towed wheel)."""
    counts = comparison["state"].value_counts()
    order = [s for s in (*STATES, "error") if s in counts.index]
    return counts.reindex(order).rename("tests").rename_axis("state").to_frame()
