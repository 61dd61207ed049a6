"""Fit the constants the paper does not give to the user's own measured tests.

Constants that can be fitted (``fit=`` names):

=========================  =======  ==========================================  ===========
name                       scope    data used                                   unit shown
=========================  =======  ==========================================  ===========
``shear_modulus``          soil     measured tests (pull and torque at s = 1)   cm
``shear_modulus_shared``   all      as above, one K for every soil              cm
``k``                      all      measured tests (elastic state only)         -
``carcass_pressure``       tire     measured tests                              kgf/cm²
``carcass_pressure_shared`` all     measured tests, one p0 for every tire       kgf/cm²
``eq31``                   all      (CI, q) pairs of the tests' soils           -, kgf/cm²
``deflection_offset``      tire     load–deflection file (δ0 of eq. 12)         cm
``deflection_coefficient`` tire     load–deflection file (a1 of eq. 13)         cm·(kgf/cm²)^α/kgf
``deflection_exponent``    tire     load–deflection file (α of eq. 13)          -
=========================  =======  ==========================================  ===========

The measured-test constants are fitted together by :func:`scipy.optimize.least_squares`
on relative residuals (predicted − measured)/measured over every measured value; eq. 31
by ordinary least squares on (CI, q); the hard-ground law per tire on relative residuals
of δ = δ0 + a1 W/(p0 + pi)^α. Standard errors are sqrt(diag(σ² (JᵀJ)⁻¹)) with
σ² = Σr²/(n − p). A constant is reported "not determined" (and not written to the
overrides file) when n ≤ p, when it lies along a flat direction of JᵀJ (eigenvalue below
1e-10 of the largest, in parameters scaled by their values), when it ends on a bound, or
when its standard error is as large as its value.

Overrides file (YAML)::

    # terra calibration overrides
    # measured data: tests.csv (sha256 ...)
    # written: 2026-12-13T23:40:00+00:00 by terra 0.1.0
    all:
      k: 1.42
      shear_modulus: 1.8 cm          # a shared value: every soil
    soil:
      volcanic-clay-w75.5:
        shear_modulus: 1.8 cm
    tire:
      10.00-20-10PR-FG:
        carcass_pressure: 0.62 kgf/cm**2
        deflection_exponent: 0.93
        deflection_coefficient: 0.0061 cm*(kgf/cm**2)**0.93/kgf
    eq31:
      slope: 0.708
      intercept: -0.635 kgf/cm**2

:func:`apply_overrides` puts ``all``, then the case's ``tire`` and ``soil`` entries, into
a case; a value the case itself gives wins. ``eq31`` replaces a case's ``cone_index`` by
the ``q`` the new coefficients give.
"""

import datetime as _dt
import hashlib
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from .. import __version__
from ..io import cases, paper
from . import validation
from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from ..io.paper import Value, split_header
from ..units import ureg

SOURCE_CALIBRATION = "calibration"
OVERRIDE_SECTIONS = ("all", "soil", "tire", "eq31")
#: Cases inputs an overrides file may set.
OVERRIDABLE = tuple(n for n in cases.INPUTS if n not in ("slip", "load", "inflation_pressure"))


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


class CalibrationError(ValueError):
    """Input the calibration cannot use; the message says what to change."""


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
        """The determined constants as an overrides mapping (see the module docstring)."""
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


# --------------------------------------------------------------------------- overrides

def load_overrides(path):
    """Read and check an overrides YAML file; returns the mapping.

    Raises
    ------
    CalibrationError
        Naming the file and the entry at fault (unknown section, id or input, or a value
        whose unit does not fit).
    """
    path = Path(path)
    if not path.exists():
        raise CalibrationError(f"{path}: no such overrides file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except yaml.YAMLError as err:
        raise CalibrationError(f"{path}: not valid YAML: {err}") from None
    try:
        check_overrides(data)
    except CalibrationError as err:
        raise CalibrationError(f"{path}: {err}") from None
    return data


def check_overrides(data):
    """Raise :class:`CalibrationError` naming the first bad entry of an overrides mapping."""
    if not isinstance(data, dict):
        raise CalibrationError("expected a mapping with sections " + ", ".join(OVERRIDE_SECTIONS))
    for section in data:
        if section not in OVERRIDE_SECTIONS:
            raise CalibrationError(f"section {section!r} is not known; allowed: "
                                   + ", ".join(OVERRIDE_SECTIONS))
    known = {"soil": paper.soil_ids(), "tire": paper.tire_ids()}
    for section in ("soil", "tire"):
        for ident, entry in (data.get(section) or {}).items():
            if str(ident) not in known[section]:
                raise CalibrationError(f"{section}: {ident!r} is not a bundled {section} id; "
                                       "allowed: " + ", ".join(known[section]))
            _check_entry(f"{section}.{ident}", entry)
    _check_entry("all", data.get("all") or {})
    eq31 = data.get("eq31")
    if eq31 is not None:
        if not isinstance(eq31, dict) or set(eq31) - {"slope", "intercept"}:
            raise CalibrationError("eq31: expected a mapping with 'slope' and 'intercept'")
        try:
            _eq31_coefficients(eq31)
        except (ValueError, TypeError) as err:
            raise CalibrationError(f"eq31: {err}") from None


def _check_entry(where, entry):
    if not isinstance(entry, dict):
        raise CalibrationError(f"{where}: expected a mapping of input name to value")
    alpha = entry.get("deflection_exponent", 1.0)
    for name, value in entry.items():
        if name not in OVERRIDABLE and name != "law":
            raise CalibrationError(f"{where}.{name}: not an input an override may set; "
                                   "allowed: " + ", ".join(OVERRIDABLE))
        if name == "law":
            continue
        try:
            if name == "deflection_coefficient":
                _a1_to_si(value, cases.to_si("deflection_exponent", alpha))
            else:
                cases.to_si(name, value)
        except cases.CaseError as err:
            raise CalibrationError(f"{where}.{name}: {value!r} is not allowed; allowed: "
                                   f"{err.allowed}") from None


def _a1_to_si(value, alpha):
    """a1 [m·Pa^α/N] from an override (a number in SI or a string with its unit)."""
    return cases.to_si("deflection_coefficient", value, alpha=alpha)


def _eq31_coefficients(eq31):
    """(slope [-], intercept [Pa]) of eq. 31 from an ``eq31`` overrides entry."""
    slope = float(eq31.get("slope", PAPER_SLOPE))
    intercept = eq31.get("intercept", f"{PAPER_INTERCEPT_KGF_CM2} kgf/cm**2")
    intercept = cases.to_si("q", intercept, unit="kgf/cm**2") \
        if not isinstance(intercept, str) else cases.to_si("q", intercept)
    return slope, intercept


def apply_overrides(case, overrides, keep_case_values=True):
    """A case with the overrides put in, as user values.

    Parameters
    ----------
    case : mapping
        A case (:mod:`terra.cases`), usually naming a ``tire`` and ``soil`` id.
    overrides : mapping or path
        As :func:`load_overrides` returns (a path is read).
    keep_case_values : bool
        If True (default) a value the case itself gives is kept; if False the override
        wins.

    Returns
    -------
    dict
        A new case: the ``all`` entries, then the tire's and the soil's. With an
        ``eq31`` entry, a case that gives ``cone_index`` (and no ``q``) gets
        ``q = slope·CI + intercept`` instead of the paper's eq. 31.
    """
    if isinstance(overrides, (str, Path)):
        overrides = load_overrides(overrides)
    overrides = overrides or {}
    given = {k: v for k, v in case.items() if not cases._blank(v)}
    added = {}
    added.update(overrides.get("all") or {})
    tire, soil = given.get("tire"), given.get("soil")
    if tire is not None:
        added.update((overrides.get("tire") or {}).get(str(tire)) or {})
    if soil is not None:
        added.update((overrides.get("soil") or {}).get(str(soil)) or {})
    out = dict(given)
    for name, value in added.items():
        if keep_case_values and name in given:
            continue
        out[name] = value
    if "deflection_coefficient" in added and "deflection_exponent" not in out:
        raise CalibrationError("an override sets deflection_coefficient without "
                               "deflection_exponent; give both (its unit carries α)")
    if "deflection_coefficient" in added and out["deflection_coefficient"] is added[
            "deflection_coefficient"]:
        # to SI here: see _a1_to_si (a plain number is read by terra.cases as SI)
        alpha = cases.to_si("deflection_exponent", out["deflection_exponent"])
        out["deflection_coefficient"] = _a1_to_si(out["deflection_coefficient"], alpha)
    if overrides.get("eq31") and "cone_index" in out and "q" not in out:
        slope, intercept = _eq31_coefficients(overrides["eq31"])
        ci = cases.to_si("cone_index", out.pop("cone_index"))
        from ..equations.cone_index import radial_stress_from_cone_index
        try:
            out["q"] = float(radial_stress_from_cone_index(ci, slope, intercept))
        except ValueError as err:
            raise CalibrationError(f"cone_index with the overridden eq. 31: {err}") from None
    return out


def describe_overrides(path):
    """One line naming an overrides file and its header comments, for reports."""
    path = Path(path)
    header = [line[1:].strip() for line in path.read_text(encoding="utf-8").splitlines()
              if line.startswith("#")]
    return f"{path.name}: " + "; ".join(header[1:]) if header else path.name


def write_overrides(result, path):
    """Write the determined constants of ``result`` as an overrides YAML file.

    The header comments name the measured data (path and sha256), the date and the terra
    version; constants that were not determined are listed as comments, not written.
    """
    path = Path(path)
    lines = ["# terra calibration overrides"]
    for label, data_path in (("measured data", result.measured_path),
                             ("load-deflection data", result.deflection_path)):
        if data_path:
            lines.append(f"# {label}: {data_path} (sha256 {_sha256(data_path)[:16]})")
    for source in result.sources:
        lines.append(f"# source: {source}")
    lines.append(f"# written: {result.date} by terra {__version__}")
    for p in result.parameters:
        if not p.determined:
            lines.append(f"# not determined, not written: {p.constant} ({p.key}): {p.reason}")
        elif not p.by_id:
            lines.append(f"# not written (given by values, no id): {p.constant} ({p.key}) = "
                         f"{p.value:.6g} {p.unit}")
    body = yaml.safe_dump(result.overrides(), sort_keys=False, allow_unicode=True)
    text = "\n".join(lines) + "\n" + (body if body.strip() != "{}" else "{}\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return path


def _sha256(path):
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return "unavailable"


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

def _soil_key(case, resolved):
    if "soil" in case and not any(n in case for n in ("q", "cone_index", "adhesion",
                                                      "friction_angle")):
        return str(case["soil"]), True
    return ("soil values q={:.4g} kgf/cm², c′={:.4g} kgf/cm², φ′={:.4g}°".format(
        resolved["q"].value / 98066.5, resolved["adhesion"].value / 98066.5,
        np.degrees(resolved["friction_angle"].value))), False


def _tire_key(case, resolved):
    if "tire" in case and not any(n in case for n in ("diameter", "width")):
        return str(case["tire"]), True
    return f"tire values D={resolved['diameter'].value * 1e3:.0f} mm, " \
           f"b={resolved['width'].value * 1e3:.0f} mm", False


def _to_display(name, si_value, unit):
    if not unit:
        return float(si_value)
    return float(ureg.Quantity(si_value, cases.unit_for(name)).to(unit).magnitude)


def _from_display(name, value, unit):
    if not unit:
        return float(value)
    return float(ureg.Quantity(value, unit).to(cases.unit_for(name)).magnitude)


def _measured_matrix(measured):
    """(n_tests × 4) measured values in SI and the residual scale per quantity."""
    m = np.column_stack([np.asarray(measured[q], float) for q in validation.QUANTITIES])
    scale = np.abs(m)
    for j in range(m.shape[1]):
        col = scale[:, j]
        mean = np.nanmean(col[col > 0]) if np.any(col > 0) else 1.0
        scale[:, j] = np.where(col > 0, col, mean)   # a measured 0 is scaled by the mean
    return m, scale


def _fit_tests(measured, names, overrides, result):
    test_cases = validation.test_cases(measured, overrides)
    resolved = [cases.resolve(c) for c in test_cases]
    params, slots = [], []      # slots[i] = list of (test index, input name)
    for name in names:
        const = CONSTANTS[name]
        if const.scope == "all":
            keys = {"all": (True, list(range(len(resolved))))}
        else:
            keys = {}
            for j, (c, r) in enumerate(zip(test_cases, resolved)):
                key, by_id = (_soil_key if const.scope == "soil" else _tire_key)(c, r)
                keys.setdefault(key, (by_id, []))[1].append(j)
        for key, (by_id, members) in keys.items():
            start = np.mean([resolved[j][const.input].value for j in members])
            initial = _to_display(const.input, start, const.unit)
            params.append(Fitted(name, const.input, const.scope, key, const.unit, initial,
                                 initial, by_id=by_id))
            slots.append(members)
    bounds = [CONSTANTS[p.constant].bounds for p in params]
    meas, scale = _measured_matrix(measured)
    have = np.isfinite(meas)
    n = int(have.sum())

    def predict(x):
        rows = [dict(r) for r in resolved]
        for par, members, value in zip(params, slots, x):
            si = _from_display(par.input, value, par.unit)
            for j in members:
                rows[j][par.input] = Value(si, SOURCE_CALIBRATION)
        return validation.predict_resolved_tests(rows)

    def residuals(x):
        pred = predict(x)
        p = np.column_stack([pred[q] for q in validation.QUANTITIES])
        r = (p - meas) / scale
        r = np.where(np.isnan(r), 10.0, r)   # a test the model cannot predict: penalty
        return r[have]

    x0 = np.array([p.initial for p in params], float)
    lo = np.array([b[0] for b in bounds], float)
    hi = np.array([b[1] for b in bounds], float)
    x0 = np.clip(x0, lo + 1e-9 * np.maximum(1, abs(lo)), hi)
    result.n_data = n
    before = validation._comparison(measured, predict(x0))
    result.comparison_before = before
    if n <= len(params):
        jac = np.zeros((max(n, 1), len(params)))
        _judge(params, np.full(len(params), np.nan), [], n, bounds)
        x = x0
    else:
        from scipy.optimize import least_squares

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
    after = validation._comparison(measured, predict(x))
    result.comparison_after = after
    # both grouped by the state with the fitted constants, so rows compare the same tests
    regrouped = before.assign(state=after["state"])
    result.before = validation.statistics_table(regrouped, total=True)
    result.after = validation.statistics_table(after, total=True)
    unpredicted = int((~np.isfinite(np.column_stack(
        [after[f"predicted_{q}"] for q in validation.QUANTITIES])) & have).sum())
    if unpredicted:
        result.notes.append(f"{unpredicted} measured values have no prediction (immobilised "
                            "or out of the model's range) and entered the fit as a penalty")
    return params


# --------------------------------------------------------------------------- eq. 31

def _fit_eq31(measured, overrides):
    """Eq. 31 refitted to the distinct (CI, q) pairs of the tests' soils [kgf/cm²]."""
    pairs = {}
    for case in validation.test_cases(measured, overrides):
        r = cases.resolve(case)
        if "cone_index" in r and r["q"].source != cases.SOURCE_EQ31:
            pairs[(r["cone_index"].value, r["q"].value)] = True
    kgf_cm2 = 98066.5
    ci = np.array([p[0] for p in pairs]) / kgf_cm2
    q = np.array([p[1] for p in pairs]) / kgf_cm2
    params = [Fitted("eq31", "slope", "all", "all", "", PAPER_SLOPE, PAPER_SLOPE),
              Fitted("eq31", "intercept", "all", "all", "kgf/cm**2", PAPER_INTERCEPT_KGF_CM2,
                     PAPER_INTERCEPT_KGF_CM2)]
    if len(ci) <= 2 or np.ptp(ci) == 0:
        for p in params:
            p.determined = False
            p.reason = (f"too few data: {len(ci)} distinct (CI, q) pairs with different CI "
                        "for 2 coefficients (need at least 3)")
        return params
    line = validation.line_fit(ci, q)
    params[0].value, params[0].stderr = line.slope, line.slope_stderr
    params[1].value, params[1].stderr = line.intercept, line.intercept_stderr
    for p in params:
        if p.stderr >= abs(p.value):
            p.determined, p.reason = False, "standard error as large as the value"
    return params


# --------------------------------------------------------------------------- hard ground

DEFLECTION_COLUMNS = ("test_id", "tire", "load", "inflation_pressure", "deflection",
                      "carcass_pressure", "source", "notes")


def read_deflection(path):
    """Read a load–deflection CSV (tire on rigid ground) into SI columns.

    Columns: ``tire`` (a bundled id, or any label if ``carcass_pressure`` is given),
    ``load [unit]``, ``inflation_pressure [unit]``, ``deflection [unit]``, ``source``;
    optional ``carcass_pressure [unit]`` (else the tire id's value), ``test_id``,
    ``notes``. Raises :class:`CalibrationError` naming the row and column at fault.
    """
    path = Path(path)
    if not path.exists():
        raise CalibrationError(f"{path}: no such file")
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as err:
        raise CalibrationError(f"{path}: cannot be read as CSV: {err}") from None
    headers = {}
    for column in frame.columns:
        name, unit = split_header(column)
        if name not in DEFLECTION_COLUMNS:
            raise CalibrationError(f"{path}: column {column!r}: unknown; allowed: "
                                   + ", ".join(DEFLECTION_COLUMNS))
        if name in ("load", "inflation_pressure", "deflection", "carcass_pressure"):
            try:
                validation._check_unit(column, name, unit, cases.INPUTS[name].si)
            except validation.MeasuredDataError as err:
                raise CalibrationError(f"{path}: {err}") from None
        headers[name] = (column, unit)
    for required in ("tire", "load", "inflation_pressure", "deflection", "source"):
        if required not in headers:
            raise CalibrationError(f"{path}: no {required!r} column; a load–deflection file "
                                   "needs tire, load, inflation_pressure, deflection, source")
    if frame.empty:
        raise CalibrationError(f"{path}: no rows")
    rows = []
    for i, (_, line) in enumerate(frame.iterrows(), start=1):
        rec = {}
        for name, (column, unit) in headers.items():
            text = str(line[column]).strip()
            where = f"{path}: row {i} (line {i + 1}), column {column!r}"
            if name in ("tire", "source", "test_id", "notes"):
                if not text and name in ("tire", "source"):
                    raise CalibrationError(f"{where}: blank; every row needs a {name}")
                rec[name] = text
                continue
            if not text:
                if name == "carcass_pressure":
                    continue
                raise CalibrationError(f"{where}: blank; a number is needed")
            try:
                rec[name] = cases.to_si(name, float(text), unit)
            except ValueError:
                raise CalibrationError(f"{where}: {text!r} is not a number") from None
        if "carcass_pressure" not in rec:
            if rec["tire"] not in paper.tire_ids():
                raise CalibrationError(f"{path}: row {i} (line {i + 1}), column "
                                       f"{headers['tire'][0]!r}: {rec['tire']!r} is not a "
                                       "bundled tire id; give carcass_pressure for it")
        rows.append(rec)
    out = pd.DataFrame(rows)
    out.attrs["path"] = str(path)
    return out


def _tire_start(tire, overrides):
    """The tire's current δ0 [cm], a1 [paper unit], α, p0 [kgf/cm²] (ids only)."""
    if tire not in paper.tire_ids():
        return {}
    case = apply_overrides({"tire": tire}, overrides) if overrides else {"tire": tire}
    values = dict(paper.tire_values(tire))
    alpha = cases._given_alpha(case, values)
    for name in ("deflection_offset", "deflection_coefficient", "deflection_exponent",
                 "carcass_pressure"):
        if name in case:
            convert = (_a1_to_si(case[name], alpha) if name == "deflection_coefficient"
                       else cases.to_si(name, case[name]))
            values[name] = Value(convert, "override")
    return {"deflection_offset": values["deflection_offset"].value * 100.0,
            "deflection_coefficient": _a1_display(values["deflection_coefficient"].value, alpha),
            "deflection_exponent": alpha,
            "carcass_pressure": values["carcass_pressure"].value / 98066.5}


def _a1_display(si, alpha):
    unit = CONSTANTS["deflection_coefficient"].unit.replace("alpha", f"{alpha:g}")
    return float(ureg.Quantity(si, cases.unit_for("deflection_coefficient", alpha)).to(unit).m)


def _fit_deflection(data, names, overrides):
    from scipy.optimize import least_squares

    order = ("deflection_offset", "deflection_coefficient", "deflection_exponent")
    names = [n for n in order if n in names]
    params = []
    for tire, part in data.groupby("tire", sort=False):
        start = _tire_start(tire, overrides)
        missing = [n for n in order if n not in names and n not in start]
        if missing:
            raise CalibrationError(f"tire {tire!r} is not a bundled id, so every constant of "
                                   f"its law must be fitted; add {', '.join(missing)} to --fit")
        w = part["load"].to_numpy() / 9.80665
        pi = part["inflation_pressure"].to_numpy() / 98066.5
        p0 = (part["carcass_pressure"].to_numpy() / 98066.5
              if "carcass_pressure" in part and part["carcass_pressure"].notna().all()
              else np.full(len(part), start["carcass_pressure"]))
        delta = part["deflection"].to_numpy() * 100.0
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
            par.a1 = a1
            par.a1_unit = CONSTANTS["deflection_coefficient"].unit.replace("alpha", f"{alpha:.6g}")
            if par.constant == "deflection_coefficient":
                par.unit = par.a1_unit
        params.extend(mine)
    return params


# --------------------------------------------------------------------------- calibrate

def calibrate(measured=None, fit=(), overrides=None, deflection=None):
    """Fit chosen constants to measured data by least squares, reporting what is determined.

    Parameters
    ----------
    measured : DataFrame or path, optional
        Measured tests (:func:`terra.validation.read_measured`); needed for every constant
        but the hard-ground law.
    fit : sequence of str or comma-separated str
        Constants to fit, names of :data:`CONSTANTS` (see the module docstring).
    overrides : mapping or path, optional
        Starting values (a previous calibration); the fit starts from these.
    deflection : DataFrame or path, optional
        Load–deflection data (:func:`read_deflection`) for δ0, a1, α.

    Returns
    -------
    CalibrationResult

    Raises
    ------
    CalibrationError
        For an unknown constant name or data missing for a constant asked for.
    """
    names = [n.strip() for n in (fit.split(",") if isinstance(fit, str) else fit) if n.strip()]
    if not names:
        raise CalibrationError("nothing to fit; name constants with fit=, e.g. "
                               "shear_modulus,k; allowed: " + ", ".join(CONSTANTS))
    unknown = [n for n in names if n not in CONSTANTS]
    if unknown:
        raise CalibrationError(f"fit: {unknown[0]!r} is not a constant terra can fit; "
                               "allowed: " + ", ".join(CONSTANTS))
    for a, b in (("shear_modulus", "shear_modulus_shared"),
                 ("carcass_pressure", "carcass_pressure_shared")):
        if a in names and b in names:
            raise CalibrationError(f"fit: give {a} (one per {CONSTANTS[a].scope}) or {b} "
                                   "(one shared value), not both")
    if isinstance(overrides, (str, Path)):
        overrides = load_overrides(overrides)
    if isinstance(measured, (str, Path)):
        measured = validation.read_measured(measured)
    if isinstance(deflection, (str, Path)):
        deflection = read_deflection(deflection)
    result = CalibrationResult(parameters=[],
                               date=_dt.datetime.now(_dt.timezone.utc).isoformat(
                                   timespec="seconds"))
    by_data = {kind: [n for n in names if CONSTANTS[n].data == kind]
               for kind in ("tests", "pairs", "deflection")}
    if (by_data["tests"] or by_data["pairs"]) and measured is None:
        raise CalibrationError("fitting " + ", ".join(by_data["tests"] + by_data["pairs"])
                               + " needs a measured-data file")
    if by_data["deflection"] and deflection is None:
        raise CalibrationError("fitting " + ", ".join(by_data["deflection"]) + " needs a "
                               "load–deflection file (--deflection)")
    if measured is not None:
        result.measured_path = measured.attrs.get("path", "")
        result.sources = sorted(set(measured["source"]))
    if by_data["tests"]:
        result.parameters += _fit_tests(measured, by_data["tests"], overrides, result)
    if by_data["pairs"]:
        result.parameters += _fit_eq31(measured, overrides)
    if by_data["deflection"]:
        result.deflection_path = deflection.attrs.get("path", "")
        result.sources = sorted(set(result.sources) | set(deflection["source"]))
        result.parameters += _fit_deflection(deflection, by_data["deflection"], overrides)
    return result


# --------------------------------------------------------------------------- CLI

def main(args):
    """``terra calibrate MEASURED --fit a,b -o overrides.yaml``; returns the exit code."""
    try:
        result = calibrate(getattr(args, "measured", None), args.fit,
                           overrides=getattr(args, "overrides", None),
                           deflection=getattr(args, "deflection", None))
        write_overrides(result, args.output)
    except (ValueError, OSError) as err:
        print(f"terra calibrate: error: {err}", file=sys.stderr)
        return 2
    pd.set_option("display.width", 160)
    table = result.table()[["constant", "key", "unit", "initial", "value", "stderr",
                            "status", "reason"]]
    print("Fitted constants (value blank where not determined):")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if np.isfinite(result.condition_number):
        print(f"condition number of scaled JᵀJ: {result.condition_number:.3g}")
    for d in result.flat_directions:
        print("flat direction: " + ", ".join(f"{k} {v:+.2f}" for k, v in d.items()))
    comparison = result.before_after()
    if comparison is not None:
        print(f"\nStatistics before and after ({result.n_data} measured values; "
              "paper units):")
        print(comparison.to_string(float_format=lambda v: f"{v:.4g}"))
    for note in result.notes:
        print(f"note: {note}")
    undetermined = [p for p in result.parameters if not p.determined]
    if undetermined:
        print(f"{len(undetermined)} constant(s) not determined by these data; not written.",
              file=sys.stderr)
    print(f"overrides written to {args.output}", file=sys.stderr)
    return 0
