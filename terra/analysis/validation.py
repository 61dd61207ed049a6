"""Validation against measured tests: Figs. 20 and 25–32 of Fujimoto (1977).

The paper's own measured points (Figs. 25–32) were lost from the available scan. This
module never supplies measured values: they come only from a file the user gives, read
by :func:`read_measured`. Without one, :func:`predict_paper_combinations` gives the
predicted values for every Table 1 × Table 2 combination, to be shown as predictions
only.

Measured-data CSV schema
------------------------
One row per test; headers ``name [unit]`` as for ``terra predict``; blank cells mean
"not given". Columns:

``test_id`` (required)
    Unique, non-blank label of the test.
``source`` (required)
    Who measured it, or the figure it was digitised from (e.g. "Fujimoto (1977) Fig. 29,
    digitised by A. N. Other 2026-12-01"). Never blank.
``tire`` / tire values
    A bundled Table 1 ``tire`` id, and/or the tire's values: ``diameter``, ``width``,
    ``carcass_pressure``, ``deflection_offset``, ``deflection_coefficient``,
    ``deflection_exponent``, ``hysteresis``, ``deflection``,
    ``rigid_rolling_resistance_coefficient``. A value given overrides the id's value.
``soil`` / soil values
    A bundled Table 2 ``soil`` id and/or ``q`` or ``cone_index``, ``adhesion``,
    ``friction_angle``, ``shear_modulus``.
``load``, ``inflation_pressure``
    The test's wheel load W and inflation pressure pi (from the tire id if blank).
``k``, ``law`` (optional)
    The law g(x) of eqs. 17 and 29 and its exponent (default ``1-x^k``, k = 1.5).
Measured quantities (any may be blank; at least one per row)
    ``sinkage`` (rut depth of the towed wheel), ``rolling_resistance`` (towed wheel),
    ``max_drawbar_pull`` and ``max_torque`` (at 100 % slip).
``notes`` (optional)
    Free text, kept but not used.

Every column with a dimension must carry its unit (``sinkage [cm]``, ``load [kgf]``,
``max_torque [kgf*m]``); pint spells units (``kgf/cm**2``, ``kN*m``). ``slip`` is not a
column: terra predicts the towed wheel (s = 0) and 100 % slip (s = 1) itself.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pint

from ..io import cases, paper
from ..model import STATES
from ..io.paper import Value, split_header
from ..units import ureg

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
LABELS = {"sinkage": "sinkage", "rolling_resistance": "rolling resistance (towed)",
          "max_drawbar_pull": "max. drawbar pull (s = 1)",
          "max_torque": "max. driving torque (s = 1)"}
#: Figure numbers in the paper, by state and quantity.
FIGURES = {"rigid": dict(zip(QUANTITIES, (25, 26, 27, 28))),
           "elastic": dict(zip(QUANTITIES, (29, 30, 31, 32)))}
TEXT_COLUMNS = ("test_id", "source", "notes", "tire", "soil", "law")
INPUT_COLUMNS = tuple(n for n in cases.INPUTS if n != "slip")
NO_DATA_SENTENCE = ("No measured data were supplied, so the figures below show terra's "
                    "predictions only, for every Table 1 tire on every Table 2 soil; "
                    "they are not a validation.")


class MeasuredDataError(ValueError):
    """A measured-data file that cannot be used; the message names the row and column."""


def _where(row, column):
    return f"row {row} (line {row + 1}), column {column!r}"


def _check_unit(column, name, unit, target):
    """Raise unless ``unit`` is given (for dimensional quantities) and converts to ``target``."""
    if not target:
        if unit:
            try:
                if not ureg.Quantity(1.0, unit).dimensionless:
                    raise MeasuredDataError(f"column {column!r}: {name} is a plain number; "
                                            f"write the header as '{name} [-]' or '{name}'")
            except pint.errors.PintError:
                raise MeasuredDataError(f"column {column!r}: unit {unit!r} is not understood")\
                    from None
        return
    if not unit:
        raise MeasuredDataError(f"column {column!r}: no unit; write it as e.g. "
                                f"'{name} [{target}]'")
    try:
        ureg.Quantity(1.0, unit.replace("alpha", "1")).to(target.replace("alpha", "1"))
    except pint.DimensionalityError:
        raise MeasuredDataError(f"column {column!r}: unit {unit!r} is not a unit of "
                                f"{name}; allowed: a unit convertible to {target}") from None
    except (pint.errors.PintError, ValueError, TypeError, AttributeError):
        raise MeasuredDataError(f"column {column!r}: unit {unit!r} is not understood "
                                f"(write it as pint does, e.g. kgf/cm**2)") from None


def parse_headers(columns):
    """{column: (name, unit)} for a measured-data header; raises naming a bad column."""
    out, seen = {}, {}
    known = set(TEXT_COLUMNS) | set(INPUT_COLUMNS) | set(QUANTITIES)
    for column in columns:
        name, unit = split_header(str(column))
        if name not in known:
            hint = " (terra predicts s = 0 and s = 1 itself)" if name == "slip" else ""
            raise MeasuredDataError(f"column {column!r}: unknown column {name!r}{hint}; "
                                    "allowed: " + ", ".join(sorted(known)))
        if name in seen:
            raise MeasuredDataError(f"column {column!r}: {name!r} appears twice "
                                    f"(also as {seen[name]!r})")
        seen[name] = column
        if name in QUANTITIES:
            _check_unit(column, name, unit, QUANTITIES[name][0])
        elif name in INPUT_COLUMNS:
            _check_unit(column, name, unit, cases.INPUTS[name].si)
        out[column] = (name, unit)
    for required in ("test_id", "source"):
        if required not in seen:
            raise MeasuredDataError(f"no {required!r} column; every measured-data file needs "
                                    "'test_id' and 'source'")
    if not set(seen) & set(QUANTITIES):
        raise MeasuredDataError("no measured column; give at least one of "
                                + ", ".join(f"'{q} [unit]'" for q in QUANTITIES))
    return out


def _number(text, row, column):
    try:
        value = float(text)
    except ValueError:
        raise MeasuredDataError(f"{_where(row, column)}: {text!r} is not a number") from None
    if not np.isfinite(value):
        raise MeasuredDataError(f"{_where(row, column)}: {text!r} is not a finite number")
    return value


def read_measured(path):
    """Read a measured-data CSV (schema in this module's docstring).

    Returns
    -------
    pandas.DataFrame
        One row per test, in file order: ``test_id``, ``source``, ``notes``, ``tire``,
        ``soil``, the measured quantities in SI (``sinkage`` [m], ``rolling_resistance``
        [N], ``max_drawbar_pull`` [N], ``max_torque`` [N·m]; NaN where blank) and
        ``case``, the test's inputs as a case dict for :mod:`terra.cases`.
        ``attrs["path"]`` names the file.

    Raises
    ------
    MeasuredDataError
        Naming the row (numbered from 1, as data rows; the file line is one more) and
        the column at fault: unknown column, value that is not a number, bad or missing
        unit, blank ``test_id`` or ``source``, duplicate ``test_id``, a row with no
        measured value, inputs terra cannot run, or a file with no rows.
    """
    path = Path(path)
    if not path.exists():
        raise MeasuredDataError(f"{path}: no such file")
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True,
                            comment=None)
    except pd.errors.EmptyDataError:
        raise MeasuredDataError(f"{path}: empty file (no header, no rows)") from None
    except (pd.errors.ParserError, UnicodeDecodeError) as err:
        raise MeasuredDataError(f"{path}: cannot be read as CSV: {err}") from None
    try:
        headers = parse_headers(frame.columns)
    except MeasuredDataError as err:
        raise MeasuredDataError(f"{path}: {err}") from None
    if frame.empty:
        raise MeasuredDataError(f"{path}: no tests (the header has no data rows below it)")
    by_name = {name: column for column, (name, _) in headers.items()}
    records, first_row = [], {}
    for i, (_, line) in enumerate(frame.iterrows(), start=1):
        try:
            records.append(_read_row(i, line, headers, by_name, first_row))
        except MeasuredDataError as err:
            raise MeasuredDataError(f"{path}: {err}") from None
    resolved = [cases.resolve(r["case"]) for r in records]
    for j, problem in sorted(cases.row_problems(resolved).items()):
        name = {"radial_stress": "q"}.get(problem.field, problem.field)
        column = by_name.get(name, f"{name} (from the tire/soil id)")
        raise MeasuredDataError(f"{path}: {_where(j + 1, column)}: {problem.value:g} (SI) is "
                                f"outside the model's domain; allowed: {problem.allowed}")
    out = pd.DataFrame.from_records(records)
    out.attrs["path"] = str(path)
    return out


def _read_row(i, line, headers, by_name, first_row):
    text = {name: str(line[column]).strip() for column, (name, _) in headers.items()}
    for required in ("test_id", "source"):
        if not text[required]:
            raise MeasuredDataError(f"{_where(i, by_name[required])}: blank; every test needs "
                                    f"a {required}")
    test_id = text["test_id"]
    if test_id in first_row:
        raise MeasuredDataError(f"{_where(i, by_name['test_id'])}: duplicate test_id "
                                f"{test_id!r} (first in row {first_row[test_id]})")
    first_row[test_id] = i
    record = {"test_id": test_id, "source": text["source"], "notes": text.get("notes", ""),
              "tire": text.get("tire", ""), "soil": text.get("soil", "")}
    case = {}
    for column, (name, unit) in headers.items():
        if not text[name] or name in ("test_id", "source", "notes"):
            continue
        if name in ("tire", "soil", "law"):
            case[name] = text[name]
        elif name in QUANTITIES:
            value = _number(text[name], i, column)
            record[name] = ureg.Quantity(value, unit).to(QUANTITIES[name][0]).magnitude
        else:
            case[name] = (_number(text[name], i, column), unit)
    for name in QUANTITIES:
        record.setdefault(name, np.nan)
    if all(np.isnan(record[name]) for name in QUANTITIES):
        raise MeasuredDataError(f"row {i} (line {i + 1}): no measured value; give at least "
                                "one of " + ", ".join(by_name[q] for q in QUANTITIES
                                                     if q in by_name))
    try:
        cases.resolve(case)
    except cases.CaseError as err:
        column = by_name.get(err.field, err.field)
        what = "missing" if err.value is None else f"{err.value!r} is not allowed"
        raise MeasuredDataError(f"{_where(i, column)}: {what}; allowed: {err.allowed}") from None
    record["case"] = case
    return record


# --------------------------------------------------------------------------- predictions

def _load_overrides(overrides):
    if overrides is None:
        return None
    if isinstance(overrides, (str, Path)):
        from .calibration import load_overrides
        return load_overrides(overrides)
    return overrides


def test_cases(measured, overrides=None):
    """The case dict of each test, with ``overrides`` (a mapping or a YAML path) applied."""
    overrides = _load_overrides(overrides)
    out = []
    for case in measured["case"]:
        if overrides:
            from .calibration import apply_overrides
            case = apply_overrides(case, overrides)
        out.append(dict(case))
    return out


test_cases.__test__ = False  # not a pytest test


def resolve_tests(measured, overrides=None):
    """One resolved case (:func:`terra.cases.resolve`) per test, towed (s = 0)."""
    return [cases.resolve(case) for case in test_cases(measured, overrides)]


def _with_slip(resolved, slip):
    return [dict(r, slip=Value(slip, "validation", "towed" if slip == 0 else "100 % slip"))
            for r in resolved]


def _predict_many(resolved):
    """[(Result fields as dict per row) or error text], one vectorised call per law."""
    out = [None] * len(resolved)
    groups = {}
    for j, r in enumerate(resolved):
        groups.setdefault(r["law"].method, []).append(j)
    for members in groups.values():
        try:
            result = cases.predict_resolved([resolved[j] for j in members])
            arrays = result.as_dict()
            for n, j in enumerate(members):
                out[j] = {name: (value[n] if isinstance(value, np.ndarray) else value)
                          for name, value in arrays.items()}
        except ValueError:
            for j in members:
                try:
                    out[j] = cases.predict_resolved([resolved[j]]).as_dict()
                    out[j] = {k: (v[0] if isinstance(v, np.ndarray) else v)
                              for k, v in out[j].items()}
                except ValueError as err:
                    out[j] = str(err)
    return out


def predict_resolved_tests(resolved):
    """Predicted quantities (SI) and states for resolved towed cases.

    Returns
    -------
    dict
        ``state`` (towed), ``state_driven`` (s = 1), ``error`` (text, "" if none) and
        one SI array per key of :data:`QUANTITIES` (NaN where not predicted).
    """
    towed = _predict_many(_with_slip(resolved, 0.0))
    driven = _predict_many(_with_slip(resolved, 1.0))
    n = len(resolved)
    out = {"state": [], "state_driven": [], "error": []}
    out.update({q: np.full(n, np.nan) for q in QUANTITIES})
    for j, (a, b) in enumerate(zip(towed, driven)):
        errors = [x for x in (a, b) if isinstance(x, str)]
        out["error"].append(errors[0] if errors else "")
        out["state"].append(a["state"] if isinstance(a, dict) else "error")
        out["state_driven"].append(b["state"] if isinstance(b, dict) else "error")
        for q, (_, _, field, slip) in QUANTITIES.items():
            res = a if slip == 0.0 else b
            if isinstance(res, dict):
                out[q][j] = float(res[field])
    return out


def predict_for_tests(measured, overrides=None):
    """terra's prediction for every measured test, side by side with the measurement.

    Parameters
    ----------
    measured : pandas.DataFrame
        From :func:`read_measured`.
    overrides : mapping or path, optional
        Overrides (see :func:`terra.calibration.load_overrides`) applied to each test.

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
    resolved = resolve_tests(measured, overrides)
    predicted = predict_resolved_tests(resolved)
    return _comparison(measured, predicted)


def _comparison(measured, predicted):
    frame = pd.DataFrame({
        "test_id": list(measured["test_id"]), "source": list(measured["source"]),
        "tire": list(measured["tire"]), "soil": list(measured["soil"]),
        "state": predicted["state"], "state_driven": predicted["state_driven"],
        "error": predicted["error"]})
    for q, (si, unit, _, _) in QUANTITIES.items():
        meas = measured[q] if q in measured else np.full(len(frame), np.nan)
        frame[f"measured_{q}"] = ureg.Quantity(np.asarray(meas, float), si).to(unit).magnitude
        frame[f"predicted_{q}"] = ureg.Quantity(predicted[q], si).to(unit).magnitude
    frame.attrs["units"] = {q: spec[1] for q, spec in QUANTITIES.items()}
    frame.attrs["path"] = measured.attrs.get("path", "")
    return frame


def paper_combinations():
    """A measured-data-shaped frame with every Table 1 tire on every Table 2 soil.

    Its measured columns are all NaN and its ``source`` says so: it carries no
    measurement, only the test conditions, for :func:`predict_paper_combinations`.
    """
    rows = []
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            rows.append({"test_id": f"{tire} on {soil}", "notes": "",
                         "source": "prediction only: Table 1 tire on Table 2 soil, no measurement",
                         "tire": tire, "soil": soil, "case": {"tire": tire, "soil": soil},
                         **{q: np.nan for q in QUANTITIES}})
    return pd.DataFrame.from_records(rows)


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


# --------------------------------------------------------------------------- Fig. 20

@dataclass(frozen=True)
class LineFit:
    """An ordinary least-squares line y = slope·x + intercept, with its standard errors."""

    slope: float
    intercept: float            #: [kgf/cm²] for Fig. 20
    slope_stderr: float
    intercept_stderr: float
    r: float                    #: Pearson correlation
    n: int
    residuals: pd.DataFrame     #: per point: x, y, fitted, residual (y − fitted)

    def table(self):
        """Coefficients with standard errors, beside the paper's eq. (31)."""
        from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
        return pd.DataFrame(
            {"terra fit": [self.slope, self.intercept],
             "standard error": [self.slope_stderr, self.intercept_stderr],
             "paper, eq. (31)": [PAPER_SLOPE, PAPER_INTERCEPT_KGF_CM2]},
            index=pd.Index(["slope [-]", "intercept [kgf/cm**2]"], name="coefficient"))


def line_fit(x, y, labels=None):
    """OLS fit of y on x (:func:`scipy.stats.linregress`); NaN errors if n < 3."""
    from scipy import stats as sps

    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size < 2 or np.ptp(x) == 0:
        raise ValueError(f"a line needs at least 2 points with different x; got {x.size}")
    fit = sps.linregress(x, y)
    fitted = fit.slope * x + fit.intercept
    se = (fit.stderr, fit.intercept_stderr) if x.size > 2 else (np.nan, np.nan)
    residuals = pd.DataFrame({"x": x, "y": y, "fitted": fitted, "residual": y - fitted},
                             index=pd.Index(labels if labels is not None else range(x.size)))
    return LineFit(float(fit.slope), float(fit.intercept), float(se[0]), float(se[1]),
                   float(fit.rvalue), int(x.size), residuals)


def fig20_fit():
    """Fig. 20: q on CI for the eight soils of Table 2, by least squares [kgf/cm²].

    The residuals frame has columns ``cone_index``, ``q``, ``fitted``, ``residual``,
    ``paper_line`` (0.7 CI − 0.6) and ``paper_residual``, indexed by soil id.
    """
    from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE

    t = paper.table2()
    fit = line_fit(t["cone_index"], t["q"], labels=t.index)
    res = fit.residuals.rename(columns={"x": "cone_index", "y": "q"})
    res["paper_line"] = PAPER_SLOPE * res["cone_index"] + PAPER_INTERCEPT_KGF_CM2
    res["paper_residual"] = res["q"] - res["paper_line"]
    res.index.name = "soil"
    return LineFit(fit.slope, fit.intercept, fit.slope_stderr, fit.intercept_stderr,
                   fit.r, fit.n, res)


def plot_fig20(fit=None, ax=None):
    """Fig. 20: Table 2's (CI, q) points, the paper's line and terra's fit."""
    import matplotlib.pyplot as plt
    from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE

    fit = fit or fig20_fit()
    if ax is None:
        _, ax = plt.subplots(figsize=(5.5, 4.5))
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

def _axis_limit(q, *arrays):
    values = np.concatenate([np.asarray(a, float)[np.isfinite(np.asarray(a, float))]
                             for a in arrays] or [np.array([])])
    top = PAPER_AXES[q]
    if values.size and values.max() > top:
        step = top / 3.0
        top = step * np.ceil(values.max() * 1.05 / step)
    return top


def plot_measured_vs_predicted(comparison, state, stats=None):
    """Figs. 25–28 (``state="rigid"``) or 29–32 (``"elastic"``): measured vs predicted.

    One panel per quantity, measured on the vertical axis, predicted on the horizontal,
    the 1:1 line, axes 0–30 cm / 0–3000 kgf / 0–3000 kgf·m (wider if the data need it),
    and a box with n, mean bias, RMSE, mean ratio and R².
    """
    import matplotlib.pyplot as plt

    part = comparison[comparison["state"] == state]
    stats = stats if stats is not None else statistics_table(part)
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4))
    for ax, q in zip(axes, QUANTITIES):
        meas, pred = part[f"measured_{q}"], part[f"predicted_{q}"]
        top = _axis_limit(q, meas, pred)
        ax.plot([0, top], [0, top], "-", color="0.5", lw=1, label="1:1")
        ax.plot(pred, meas, "o", color="k", ms=4, label="measured tests")
        unit = QUANTITIES[q][1].replace("*", "·")
        ax.set(xlim=(0, top), ylim=(0, top), aspect="equal",
               xlabel=f"predicted [{unit}]", ylabel=f"measured [{unit}]",
               title=f"Fig. {FIGURES[state][q]}: {LABELS[q]}")
        key = (state, q)
        s = stats.loc[key] if key in stats.index else statistics([], [])
        ax.text(0.04, 0.96, _stats_text(s, unit), transform=ax.transAxes, va="top",
                fontsize=8, family="monospace",
                bbox=dict(boxstyle="round", fc="white", ec="0.7"))
        ax.grid(True, alpha=0.3)
    fig.suptitle(f"{state} state (by terra): measured against predicted", y=1.02)
    fig.tight_layout()
    return fig


def _stats_text(s, unit):
    if not s["n"]:
        return "n = 0"
    return (f"n = {int(s['n'])}\nbias = {s['mean_bias']:.3g} {unit}\n"
            f"RMSE = {s['rmse']:.3g} {unit}\nm/p = {s['mean_ratio']:.3g}\n"
            f"R² = {s['r2']:.3g}")


def plot_predictions_by_state(predictions, state):
    """The no-measured-data layout: predicted values only, for one state.

    Same four panels and axes as :func:`plot_measured_vs_predicted`; each point is one
    Table 1 × Table 2 combination placed at its predicted value (horizontal) against its
    soil (vertical). There is no measured axis and no 1:1 line, and the title says so.
    """
    import matplotlib.pyplot as plt

    part = predictions[predictions["state"] == state]
    soils = paper.soil_ids()
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.4), sharey=True)
    for ax, q in zip(axes, QUANTITIES):
        pred = part[f"predicted_{q}"]
        top = _axis_limit(q, pred)
        y = [soils.index(s) if s in soils else np.nan for s in part["soil"]]
        ax.plot(pred, y, "s", mfc="none", color="C0", ms=5)
        unit = QUANTITIES[q][1].replace("*", "·")
        ax.set(xlim=(0, top), ylim=(-0.7, len(soils) - 0.3), xlabel=f"predicted [{unit}]",
               title=f"(Fig. {FIGURES[state][q]} layout) {LABELS[q]}")
        ax.text(0.97, 0.03, f"n = {int(np.isfinite(pred).sum())} predictions",
                transform=ax.transAxes, ha="right", fontsize=8)
        ax.grid(True, alpha=0.3)
    axes[0].set_yticks(range(len(soils)), [paper.soil_label(s) for s in soils], fontsize=7)
    fig.suptitle(f"PREDICTIONS ONLY, no measured data: {state} state, every Table 1 tire "
                 "on every Table 2 soil", y=1.02, color="C3")
    fig.tight_layout()
    return fig


def state_counts(comparison):
    """Number of tests in each state (terra's, towed wheel)."""
    counts = comparison["state"].value_counts()
    order = [s for s in (*STATES, "error") if s in counts.index]
    return counts.reindex(order).rename("tests").rename_axis("state").to_frame()
