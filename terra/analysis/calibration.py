"""Fit the constants the paper does not give to the user's own measured tests.

The constants (:data:`CONSTANTS`), the method and when a constant counts as determined
are in docs/measured-data.md; the overrides file is written by
:func:`terra.io.overrides.write_overrides`.
"""

import dataclasses
import datetime as _dt
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from ..fig20 import line_fit
from ..io import cases, paper
from ..io.errors import InputError
from ..io.measured import read_deflection, read_measured
from ..io.overrides import check_overrides, load_overrides, override_values
from ..io.schema import unit_for
from ..io.values import factor
from ..units import KGF, KGF_CM2, convert
from . import validation

#: Relative residual given to a kept test that a trial makes unpredictable (a guard).
GUARD_RESIDUAL = 1e3
#: Columns that make a test's soil or tire "given by values" rather than by its id.
SOIL_VALUES = ("q", "cone_index", "adhesion", "friction_angle")
TIRE_VALUES = ("diameter", "width")


@dataclass(frozen=True)
class Constant:
    """One fittable constant: the input it sets, its scope, display unit and bounds."""

    input: str           #: case input name set (or "eq31")
    scope: str           #: "soil", "tire" or "all"
    unit: str            #: unit the fit works and reports in
    bounds: tuple        #: (lower, upper) in ``unit``
    data: str            #: "tests", "pairs" or "deflection"


CONSTANTS = {
    "shear_modulus": Constant("shear_modulus", "soil", "cm", (1e-3, 100.0), "tests"),
    "shear_modulus_shared": Constant("shear_modulus", "all", "cm", (1e-3, 100.0), "tests"),
    "k": Constant("k", "all", "", (0.05, 20.0), "tests"),
    "carcass_pressure": Constant("carcass_pressure", "tire", "kgf/cm**2", (0.0, 20.0), "tests"),
    "carcass_pressure_shared": Constant("carcass_pressure", "all", "kgf/cm**2", (0.0, 20.0),
                                        "tests"),
    "eq31": Constant("eq31", "all", "", (-np.inf, np.inf), "pairs"),
    "deflection_offset": Constant("deflection_offset", "tire", "cm", (0.0, 100.0), "deflection"),
    "deflection_coefficient": Constant("deflection_coefficient", "tire",
                                       "cm*(kgf/cm**2)**alpha/kgf", (1e-9, 1e3), "deflection"),
    "deflection_exponent": Constant("deflection_exponent", "tire", "", (0.05, 5.0),
                                    "deflection"),
}
FLAT_EIGENVALUE = 1e-10    #: relative eigenvalue of scaled JᵀJ below which a direction is flat
FLAT_COMPONENT = 0.1       #: component of a parameter in a flat direction that implicates it


class CalibrationError(InputError):
    """Input the calibration cannot use (``fit``, missing data)."""


@dataclass
class Fitted:
    """One fitted constant, in its display unit."""

    constant: str        #: fit name, e.g. "shear_modulus"
    input: str           #: case input it sets (for eq31: "slope" or "intercept")
    scope: str           #: soil, tire or all
    key: str             #: soil/tire id, a label for one given by values, or "all"
    unit: str
    initial: float
    value: float
    stderr: float = np.nan
    determined: bool = True
    reason: str = ""
    by_id: bool = True   #: False when the soil/tire was given by values (cannot be written)
    alpha: float = np.nan            #: hard-ground law only: the α that a1's unit carries
    alpha_determined: bool = True
    a1: float = np.nan               #: hard-ground law only: a1 in ``a1_unit``
    a1_unit: str = ""

    @property
    def status(self):
        return "determined" if self.determined else "not determined"


@dataclass
class CalibrationResult:
    """What :func:`calibrate` found; every table is in the paper's units."""

    parameters: list
    before: pd.DataFrame = None      #: statistics_table, initial constants, grouped by state after
    after: pd.DataFrame = None       #: with the fitted constants
    comparison_before: pd.DataFrame = None
    comparison_after: pd.DataFrame = None
    n_data: int = 0                  #: measured values in the tests fit
    condition_number: float = np.nan  #: of scaled JᵀJ of the tests fit
    flat_directions: list = field(default_factory=list)  #: [{parameter label: component}]
    measured_path: str = ""
    deflection_path: str = ""
    sources: list = field(default_factory=list)          #: distinct ``source`` texts
    notes: list = field(default_factory=list)
    date: str = ""

    def table(self):
        """The fitted constants with standard errors and status."""
        rows = [{"constant": p.constant, "input": p.input, "scope": p.scope, "key": p.key,
                 "unit": p.unit, "initial": p.initial,
                 "value": p.value if p.determined else np.nan,
                 "fit (raw)": p.value, "stderr": p.stderr, "status": p.status,
                 "reason": p.reason} for p in self.parameters]
        return pd.DataFrame(rows)

    def before_after(self):
        """Statistics before and after the fit, side by side (None without tests)."""
        if self.before is None:
            return None
        b = self.before.drop(columns="unit").add_suffix(" before")
        a = self.after.drop(columns="unit").add_suffix(" after")
        out = b.join(a, how="outer")
        out = out.reindex(list(dict.fromkeys([*self.after.index, *self.before.index])))
        order = [f"{c} {w}" for c in validation.STAT_COLUMNS for w in ("before", "after")]
        out = out[order]
        out.insert(0, "unit", self.before["unit"])
        return out

    def overrides(self):
        """The determined constants as an overrides mapping (:mod:`terra.io.overrides`)."""
        out = {}
        for p in self.parameters:
            if not p.determined or not p.by_id:
                continue
            if p.constant == "eq31":
                entry = out.setdefault("eq31", {})
                entry[p.input] = (float(p.value) if p.input == "slope"
                                  else f"{p.value:.6g} kgf/cm**2")
                continue
            section = out.setdefault(p.scope, {})
            target = section if p.scope == "all" else section.setdefault(p.key, {})
            target[p.input] = _quantity_text(p.value, p.unit)
        # a1's unit carries α: write α beside a1, and no a1 whose α is not determined
        for p in self.parameters:
            if p.constant == "deflection_coefficient" and p.determined and p.by_id:
                entry = out["tire"][p.key]
                if not p.alpha_determined:
                    del entry["deflection_coefficient"]
                else:
                    entry.setdefault("deflection_exponent", float(f"{p.alpha:.6g}"))
            if p.constant == "deflection_exponent" and p.determined and p.by_id:
                entry = out["tire"][p.key]
                entry.setdefault("deflection_coefficient", _quantity_text(p.a1, p.a1_unit))
        return out


def _quantity_text(value, unit):
    if not unit:
        return float(f"{value:.6g}")
    return f"{value:.6g} {unit}"



# --------------------------------------------------------------------------- least squares

def _uncertainty(jac, residuals, values, labels):
    """Standard errors, condition number and flat directions of a least-squares fit.

    Returns (stderr array, condition number, list of flat directions as {label: comp}).
    """
    n, p = jac.shape
    scale = np.where(values != 0, np.abs(values), 1.0)
    js = jac * scale
    jtj = js.T @ js
    eig, vec = np.linalg.eigh(jtj)
    top = eig.max() if eig.size else 0.0
    flat = eig <= FLAT_EIGENVALUE * top if top > 0 else np.ones_like(eig, dtype=bool)
    cond = float(top / eig.min()) if eig.min() > 0 else np.inf
    directions = [{labels[i]: float(vec[i, j]) for i in range(p)
                   if abs(vec[i, j]) >= FLAT_COMPONENT} for j in np.nonzero(flat)[0]]
    stderr = np.full(p, np.nan)
    if n > p and not flat.any():
        sigma2 = float(residuals @ residuals) / (n - p)
        cov_scaled = sigma2 * np.linalg.inv(jtj)
        stderr = np.sqrt(np.diag(cov_scaled)) * scale
    return stderr, cond, directions


def _judge(params, stderr, directions, n, bounds, hit_bound=None):
    """Mark each Fitted as determined or not, with the reason."""
    p = len(params)
    implicated = {label for d in directions for label in d}
    for i, par in enumerate(params):
        label = _label(par)
        lo, hi = bounds[i]
        reasons = []
        if n <= p:
            reasons.append(f"too few data: n = {n} measured values for p = {p} constants "
                           "(need n > p)")
        if label in implicated:
            reasons.append("flat direction of JᵀJ (the data do not change with it"
                           + (", or only in combination with others" if len(
                               next(d for d in directions if label in d)) > 1 else "") + ")")
        if hit_bound is not None and hit_bound[i] or (np.isfinite(lo) and np.isclose(
                par.value, lo, rtol=0, atol=1e-6 * max(1.0, abs(lo)))) or (
                np.isfinite(hi) and np.isclose(par.value, hi, rtol=1e-6)):
            reasons.append(f"at its bound ({lo:g} to {hi:g} {par.unit})")
        if not reasons and np.isfinite(stderr[i]) and stderr[i] >= abs(par.value):
            reasons.append("standard error as large as the value")
        if not reasons and not np.isfinite(stderr[i]):
            reasons.append("no standard error")
        par.stderr = float(stderr[i])
        par.determined = not reasons
        par.reason = "; ".join(reasons)


def _label(par):
    return f"{par.constant}[{par.key}]" if par.scope != "all" else par.constant


# --------------------------------------------------------------------------- tests fit

def _user_given(table, names):
    """Mask of the tests that give any of ``names`` in their own row."""
    user = table.source_list.index((cases.SOURCE_USER, ""))
    mask = np.zeros(table.n, dtype=bool)
    for name in names:
        mask |= table.sources[name] == user
    return mask


def _group_keys(table, scope):
    """Per test, the key of its soil or tire, and whether the key is a bundled id."""
    ident = table.text[scope].astype(object)
    by_id = (ident != "") & ~_user_given(table, SOIL_VALUES if scope == "soil"
                                         else TIRE_VALUES)
    v = table.values
    keys = ident.copy()
    for i in np.flatnonzero(~by_id):          # labels only; the fit itself is vectorised
        keys[i] = (f"soil values q={v['q'][i] / KGF_CM2:.4g} kgf/cm², "
                   f"c′={v['adhesion'][i] / KGF_CM2:.4g} kgf/cm², "
                   f"φ′={np.degrees(v['friction_angle'][i]):.4g}°" if scope == "soil" else
                   f"tire values D={convert(v['diameter'][i], 'm', 'mm'):.0f} mm, "
                   f"b={convert(v['width'][i], 'm', 'mm'):.0f} mm")
    return keys, by_id


def _si_factor(name, unit):
    """The SI value of one ``unit`` of input ``name`` (1 for a plain number)."""
    return factor(unit, unit_for(name)) if unit else 1.0


def _residual_scale(meas):
    """Per value, |measured|; a measured 0 is scaled by its quantity's mean |value|."""
    scale = np.abs(meas)
    for j in range(meas.shape[1]):
        col = scale[:, j]
        positive = col[col > 0]
        scale[:, j] = np.where(col > 0, col, positive.mean() if positive.size else 1.0)
    return scale


def _fit_tests(measured, names, overrides, result):
    table = measured.resolved(overrides)       # a fresh table: the fit writes into it
    ids = measured.test_id
    params, slots = [], []                     # slots[i]: (input, members, SI per unit)
    for name in names:
        const = CONSTANTS[name]
        if const.scope == "all":
            groups = [("all", True, np.arange(table.n))]
        else:
            keys, by_id = _group_keys(table, const.scope)
            groups = [(key, bool(by_id[keys == key][0]), np.flatnonzero(keys == key))
                      for key in dict.fromkeys(keys)]
        per_unit = _si_factor(const.input, const.unit)
        for key, by_id, members in groups:
            initial = float(np.mean(table.values[const.input][members])) / per_unit
            params.append(Fitted(name, const.input, const.scope, key, const.unit, initial,
                                 initial, by_id=by_id))
            slots.append((const.input, members, per_unit))
    bounds = [CONSTANTS[p.constant].bounds for p in params]
    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    x0 = np.clip([p.initial for p in params], lo + 1e-9 * np.maximum(1, abs(lo)), hi)
    guarded = {"trials": 0}

    def predict(x):
        for (name, members, per_unit), value in zip(slots, x):
            table.values[name][members] = value * per_unit
        runnable = cases.runnable(table)
        trial = table
        if not runnable[table.ok].all():       # predict refuses the batch: leave them out
            refused = InputError("a deflection below D/2", column="trial constants")
            trial = dataclasses.replace(table, errors={
                **table.errors, **{int(i): refused for i in np.flatnonzero(~runnable)}})
        return validation.predict_tests(trial)

    meas = measured.matrix()
    have = np.isfinite(meas)
    before = predict(x0)
    lost = (have & ~np.isfinite(validation.predicted_matrix(*before))).any(axis=1)
    if lost.any():
        result.notes.append(
            f"{int(lost.sum())} test(s) cannot be predicted with the starting constants "
            "(immobilised, or outside the model's range) and were left out of the fit: "
            + ", ".join(ids[lost]))
    use = have & ~lost[:, None]
    scale = _residual_scale(np.where(use, meas, np.nan))
    n = int(use.sum())

    def residuals(x):
        r = (validation.predicted_matrix(*predict(x)) - meas) / scale
        bad = use & ~np.isfinite(r)
        if bad.any():
            guarded["trials"] += 1
            r = np.where(bad, GUARD_RESIDUAL, r)
        return r[use]

    result.n_data = n
    result.comparison_before = validation.comparison(measured, table, *before)
    if n <= len(params):
        _judge(params, np.full(len(params), np.nan), [], n, bounds)
        x = x0
    else:
        from scipy.optimize import least_squares  # scipy.optimize only when a fit runs

        fit = least_squares(residuals, x0, bounds=(lo, hi), x_scale=np.maximum(abs(x0), 1e-3),
                            diff_step=1e-4, method="trf")
        x = fit.x
        for par, value in zip(params, x):
            par.value = float(value)
        stderr, cond, directions = _uncertainty(fit.jac, fit.fun, x,
                                                [_label(p) for p in params])
        result.condition_number = cond
        result.flat_directions = directions
        _judge(params, stderr, directions, n, bounds, hit_bound=fit.active_mask != 0)
    # "after" is what the overrides written give: a constant not determined is not written,
    # so it stays at its starting value here too
    kept = [p for p in params if not p.determined]
    after_results = predict([p.value if p.determined else p.initial for p in params])
    if kept:
        result.notes.append("the statistics after use the determined constants only; not "
                            "determined, at their starting values: "
                            + ", ".join(f"{_label(p)} = {p.initial:.4g} {p.unit}".rstrip()
                                        for p in kept))
    after = validation.comparison(measured, table, *after_results)
    result.comparison_after = after
    # both grouped by the state with the fitted constants, so rows compare the same tests
    result.before = validation.statistics_table(
        result.comparison_before.assign(state=after["state"]), total=True)
    result.after = validation.statistics_table(after, total=True)
    if guarded["trials"]:
        result.notes.append(
            f"{guarded['trials']} trial(s) during the fit made a kept test unpredictable; "
            f"its residuals were set to {GUARD_RESIDUAL:g} as a guard only (not data)")
    unpredicted = (use & ~np.isfinite(validation.predicted_matrix(*after_results))).any(axis=1)
    if unpredicted.any():
        result.notes.append("with the fitted constants these kept tests cannot be predicted: "
                            + ", ".join(ids[unpredicted]))
    return params


# --------------------------------------------------------------------------- eq. 31

def _fit_eq31(measured, overrides):
    """Eq. 31 refitted to the distinct (CI, q) pairs of the tests' soils [kgf/cm²]."""
    table = measured.resolved(overrides) if overrides else measured.table
    ci, q = table.values["cone_index"], table.values["q"]
    from_eq31 = [j for j, pair in enumerate(table.source_list)
                 if pair and pair[0] == cases.SOURCE_EQ31]
    use = np.isfinite(ci) & np.isfinite(q) & ~np.isin(table.sources["q"], from_eq31)
    pairs = np.unique(np.column_stack([ci[use], q[use]]), axis=0) / KGF_CM2
    ci, q = pairs[:, 0], pairs[:, 1]
    params = [Fitted("eq31", "slope", "all", "all", "", PAPER_SLOPE, PAPER_SLOPE),
              Fitted("eq31", "intercept", "all", "all", "kgf/cm**2", PAPER_INTERCEPT_KGF_CM2,
                     PAPER_INTERCEPT_KGF_CM2)]
    if len(np.unique(ci)) <= 2:
        for p in params:
            p.determined = False
            p.reason = (f"too few data: {len(np.unique(ci))} distinct (CI, q) pairs with "
                        "different CI for 2 coefficients (need at least 3)")
        return params
    line = line_fit(ci, q)
    params[0].value, params[0].stderr = line.slope, line.slope_stderr
    params[1].value, params[1].stderr = line.intercept, line.intercept_stderr
    for p in params:
        if p.stderr >= abs(p.value):
            p.determined, p.reason = False, "standard error as large as the value"
    return params


# --------------------------------------------------------------------------- hard ground

def _a1_unit(alpha):
    return CONSTANTS["deflection_coefficient"].unit.replace("alpha", f"{alpha:.6g}")


def _a1_per_unit(alpha):
    """SI value [m·Pa^α/N] of one cm·(kgf/cm²)^α/kgf (computed, as pint compares α exactly)."""
    return factor("cm", "m") * KGF_CM2 ** alpha / KGF


def _tire_start(tire, overrides):
    """The tire's current δ0 [cm], a1 [cm·(kgf/cm²)^α/kgf], α, p0 [kgf/cm²] (ids only)."""
    if tire not in paper.tire_ids():
        return {}
    si = paper.bundled("tire")[0].loc[tire].to_dict()
    for scope, ident, values in override_values(overrides or {}):
        if scope == "all" or (scope == "tire" and ident == tire):
            si.update(values)
    alpha = si["deflection_exponent"]
    return {"deflection_offset": convert(si["deflection_offset"], "m", "cm").item(),
            "deflection_coefficient": si["deflection_coefficient"] / _a1_per_unit(alpha),
            "deflection_exponent": alpha,
            "carcass_pressure": si["carcass_pressure"] / KGF_CM2}


def _fit_deflection(data, names, overrides):
    from scipy.optimize import least_squares  # scipy.optimize only when a fit runs

    order = ("deflection_offset", "deflection_coefficient", "deflection_exponent")
    names = [n for n in order if n in names]
    params = []
    for tire, part in data.groupby("tire", sort=False):
        start = _tire_start(tire, overrides)
        missing = [n for n in order if n not in names and n not in start]
        if missing:
            raise CalibrationError(
                "fit: " + ", ".join(names + missing), column="fit", value=",".join(names),
                problem=f"tire {tire!r} is not a bundled id, so every constant of its law "
                        f"must be fitted (add {', '.join(missing)})")
        w = part["load"].to_numpy() / KGF
        pi = part["inflation_pressure"].to_numpy() / KGF_CM2
        p0 = part["carcass_pressure"].to_numpy() / KGF_CM2
        p0 = np.where(np.isnan(p0), start.get("carcass_pressure", np.nan), p0)
        delta = convert(part["deflection"].to_numpy(), "m", "cm")
        guess = {"deflection_offset": 0.0, "deflection_coefficient": 0.005,
                 "deflection_exponent": 1.0}
        fixed = {n: start.get(n, guess[n]) for n in order}

        def model(x):
            v = dict(fixed, **dict(zip(names, x)))
            return v["deflection_offset"] + v["deflection_coefficient"] * w / \
                (p0 + pi) ** v["deflection_exponent"]

        x0 = np.array([fixed[n] if n in start else guess[n] for n in names], float)
        bounds = [CONSTANTS[n].bounds for n in names]
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        x0 = np.clip(x0, lo, hi)
        mine = [Fitted(n, n, "tire", tire, CONSTANTS[n].unit, x0[i], x0[i],
                       by_id=tire in paper.tire_ids()) for i, n in enumerate(names)]
        n = len(part)
        if n > len(names):
            fit = least_squares(lambda x: (model(x) - delta) / delta, x0, bounds=(lo, hi),
                                x_scale=np.maximum(abs(x0), 1e-3), method="trf")
            for par, value in zip(mine, fit.x):
                par.value = float(value)
            stderr, _, directions = _uncertainty(fit.jac, fit.fun, fit.x,
                                                 [_label(p) for p in mine])
            _judge(mine, stderr, directions, n, bounds, hit_bound=fit.active_mask != 0)
        else:
            _judge(mine, np.full(len(mine), np.nan), [], n, bounds)
        alpha_par = next((p for p in mine if p.constant == "deflection_exponent"), None)
        alpha = alpha_par.value if alpha_par else fixed["deflection_exponent"]
        a1_par = next((p for p in mine if p.constant == "deflection_coefficient"), None)
        a1 = a1_par.value if a1_par else fixed["deflection_coefficient"]
        for par in mine:
            par.alpha, par.alpha_determined = alpha, alpha_par is None or alpha_par.determined
            par.a1, par.a1_unit = a1, _a1_unit(alpha)
            if par.constant == "deflection_coefficient":
                par.unit = par.a1_unit
        params.extend(mine)
    return params


# --------------------------------------------------------------------------- calibrate

def parse_fit(fit):
    """The constant names of ``fit`` (a comma-separated text or a sequence), checked.

    >>> parse_fit("shear_modulus_shared, k")
    ['shear_modulus_shared', 'k']
    """
    text = fit if isinstance(fit, str) else ",".join(fit)
    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise CalibrationError("names of constants, e.g. shear_modulus,k; allowed: "
                               + ", ".join(CONSTANTS), column="fit", value=text,
                               problem="nothing to fit")
    unknown = [n for n in names if n not in CONSTANTS]
    if unknown:
        raise CalibrationError(", ".join(CONSTANTS), column="fit", value=unknown[0],
                               problem=f"{unknown[0]!r} is not a constant terra can fit")
    repeated = [n for n in dict.fromkeys(names) if names.count(n) > 1]
    if repeated:
        raise CalibrationError("each constant once", column="fit", value=text,
                               problem=f"{repeated[0]!r} is named more than once")
    for a, b in (("shear_modulus", "shear_modulus_shared"),
                 ("carcass_pressure", "carcass_pressure_shared")):
        if a in names and b in names:
            raise CalibrationError(f"{a} (one per {CONSTANTS[a].scope}) or {b} (one shared "
                                   "value), not both", column="fit", value=text,
                                   problem=f"both {a} and {b}")
    return names


def calibrate(measured=None, fit=(), overrides=None, deflection=None):
    """Fit chosen constants to measured data by least squares, reporting what is determined.

    Parameters
    ----------
    measured : MeasuredData or path, optional
        Measured tests (:func:`terra.io.measured.read_measured`); needed for every
        constant but the hard-ground law.
    fit : sequence of str or comma-separated str
        Constants to fit, names of :data:`CONSTANTS` (see docs/measured-data.md).
    overrides : mapping or path, optional
        Starting values (a previous calibration); the fit starts from these.
    deflection : DataFrame or path, optional
        Load–deflection data (:func:`terra.io.measured.read_deflection`) for δ0, a1, α.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        For an unknown or repeated constant name, or data missing for a constant asked for.
    InputError
        For a measured-data, load–deflection or overrides file that cannot be used.

    Examples
    --------
    The hard-ground law, on SYNTHETIC load–deflection points made from eq. 14 with
    δ0 = 0.3 cm, a1 = 0.006 cm·(kgf/cm²)^0.9/kgf, α = 0.9 and p0 = 0.5 kgf/cm² (no noise):

    >>> from terra.units import KGF, KGF_CM2, convert
    >>> w, pi = (a.ravel() for a in np.meshgrid([1000.0, 3000.0, 5000.0], [1.0, 2.0, 3.0]))
    >>> delta = convert(0.3 + 0.006 * w / (0.5 + pi) ** 0.9, "cm", "m")
    >>> data = pd.DataFrame({"tire": "10.00-20-10PR-FG", "load": w * KGF,
    ...                      "inflation_pressure": pi * KGF_CM2, "deflection": delta,
    ...                      "carcass_pressure": 0.5 * KGF_CM2, "source": "SYNTHETIC"})
    >>> result = calibrate(fit="deflection_offset,deflection_coefficient,deflection_exponent",
    ...                    deflection=data)
    >>> for p in result.parameters:
    ...     print(p.constant, round(p.value, 4), p.status)
    deflection_offset 0.3 determined
    deflection_coefficient 0.006 determined
    deflection_exponent 0.9 determined
    >>> result.overrides()["tire"]["10.00-20-10PR-FG"]["deflection_coefficient"]
    '0.006 cm*(kgf/cm**2)**0.9/kgf'
    """
    names = parse_fit(fit)
    if isinstance(overrides, (str, Path)):
        overrides = load_overrides(overrides)
    elif overrides:
        check_overrides(overrides)
    if isinstance(measured, (str, Path)):
        measured = read_measured(measured)
    if isinstance(deflection, (str, Path)):
        deflection = read_deflection(deflection)
    result = CalibrationResult(parameters=[],
                               date=_dt.datetime.now(_dt.timezone.utc).isoformat(
                                   timespec="seconds"))
    by_data = {kind: [n for n in names if CONSTANTS[n].data == kind]
               for kind in ("tests", "pairs", "deflection")}
    if (by_data["tests"] or by_data["pairs"]) and measured is None:
        raise CalibrationError("a measured-data file", column="measured",
                               problem="fitting " + ", ".join(by_data["tests"] + by_data["pairs"])
                               + " needs measured tests")
    if by_data["deflection"] and deflection is None:
        raise CalibrationError("a load–deflection file (--deflection)", column="deflection",
                               problem="fitting " + ", ".join(by_data["deflection"])
                               + " needs load–deflection data")
    if measured is not None:
        result.measured_path = measured.path
        result.sources = sorted(set(measured.source))
    if by_data["tests"]:
        result.parameters += _fit_tests(measured, by_data["tests"], overrides, result)
    if by_data["pairs"]:
        result.parameters += _fit_eq31(measured, overrides)
    if by_data["deflection"]:
        result.deflection_path = deflection.attrs.get("path", "")
        result.sources = sorted(set(result.sources) | set(deflection["source"]))
        result.parameters += _fit_deflection(deflection, by_data["deflection"], overrides)
    return result
