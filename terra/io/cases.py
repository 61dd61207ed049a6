"""Cases as an engineer writes them: named inputs with units, filled in from the paper.

A case is a mapping of input names to values. A value may be a pint Quantity, a string
such as ``"2600 kgf"``, or a bare number in the input's SI unit. ``resolve`` fills in,
from a bundled ``tire`` and ``soil`` id, whatever the case leaves out, and records the
source of every value. ``predict_cases`` runs many resolved cases in one vectorised call.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pint

from . import paper
from ..equations import cone_index
from ..equations.elastic_tire import DEFAULT_EXPONENT, DEFAULT_LAW, LAWS
from ..model import DOMAIN, Result, Soil, Tire, check_inputs, describe_domain, predict
from .paper import Value
from ..units import ureg


@dataclass(frozen=True)
class Input:
    """One model input: its SI unit, the paper's unit, symbol and meaning."""

    si: str
    paper: str
    symbol: str
    description: str


#: Every input a case may give. Units with ``alpha`` take the case's α as the exponent.
INPUTS = {
    "diameter": Input("m", "cm", "D", "undeformed tire diameter"),
    "width": Input("m", "cm", "b", "tire section width"),
    "inflation_pressure": Input("Pa", "kgf/cm**2", "pi", "inflation pressure"),
    "carcass_pressure": Input("Pa", "kgf/cm**2", "p0", "carcass stiffness as an equivalent inflation pressure"),
    "load": Input("N", "kgf", "W", "vertical wheel load"),
    "slip": Input("", "", "s", "slip, 0 towed to 1 spinning in place"),
    "q": Input("Pa", "kgf/cm**2", "q", "radial stress on the contact"),
    "cone_index": Input("Pa", "kgf/cm**2", "CI", "cone index (gives q through eq. 31)"),
    "adhesion": Input("Pa", "kgf/cm**2", "c′", "soil–rubber adhesion"),
    "friction_angle": Input("rad", "deg", "φ′", "soil–rubber friction angle"),
    "shear_modulus": Input("m", "cm", "K", "shear deformation modulus"),
    "deflection": Input("m", "cm", "δ", "deflection on rigid ground at this load and pressure"),
    "rigid_rolling_resistance_coefficient": Input("", "", "R0/W", "rolling-resistance coefficient on rigid ground"),
    "deflection_offset": Input("m", "cm", "δ0", "deflection at zero load, eq. 12"),
    "deflection_coefficient": Input("m*Pa**alpha/N", "cm*(kgf/cm**2)**alpha/kgf", "a1", "deflection coefficient, eq. 13"),
    "deflection_exponent": Input("", "", "α", "pressure exponent of the deflection, eq. 13"),
    "hysteresis": Input("1/m", "1/cm", "a2", "hysteresis constant, eq. 15"),
    "k": Input("", "", "k", "exponent of the law g(x), eqs. 17 and 29"),
}
TEXT_INPUTS = ("tire", "soil", "law")
SOURCE_USER = "user"
SOURCE_DEFAULT = "default"
SOURCE_EQ31 = "eq. (31) from the cone index"
#: Sources that mark a value as not measured (see terra/data/estimates.csv).
ESTIMATED = ("estimate", "assumption")


class InputError(ValueError):
    """Bad input from a user. In a notebook it shows as one line, not a traceback."""

    def _render_traceback_(self):
        return [f"{type(self).__name__}: {self}"]


class CaseError(InputError):
    """A case that cannot be run; ``field`` names the input at fault."""

    def __init__(self, field, value, allowed):
        self.field, self.value, self.allowed = field, value, allowed
        what = "missing" if value is None else f"{value!r} is not allowed"
        super().__init__(f"{field}: {what}; allowed: {allowed}")


def unit_for(name, alpha=1.0, system="si"):
    """The unit string of an input in the SI or the paper's system, α substituted."""
    spec = INPUTS[name]
    unit = spec.si if system == "si" else spec.paper
    if float(alpha) == 1.0:
        return unit.replace("**alpha", "")
    return unit.replace("alpha", f"{float(alpha):g}")


def to_si(name, value, unit=None, alpha=1.0):
    """An input's value as a float in SI, from a Quantity, a string or a number in ``unit``.

    Raises :class:`CaseError` naming the input when the value or its unit will not do.
    """
    target = unit_for(name, alpha)
    if isinstance(value, tuple):
        value, unit = value
    try:
        if isinstance(value, str):
            quantity = ureg.Quantity(value.strip())
            if not isinstance(quantity, ureg.Quantity):
                quantity = ureg.Quantity(float(quantity), unit.replace("alpha", f"{alpha:g}")
                                         if unit else target)
        elif isinstance(value, ureg.Quantity):
            quantity = value
        else:
            if value is None or (isinstance(value, float) and np.isnan(value)):
                raise CaseError(name, value, "a number")
            quantity = ureg.Quantity(float(value), unit.replace("alpha", f"{alpha:g}")
                                     if unit else target)
        if quantity.dimensionless and not target:
            return float(quantity.to("").magnitude)
        return _base_magnitude(quantity, target)
    except CaseError:
        raise
    except pint.DimensionalityError:
        raise CaseError(name, str(value) if unit is None else f"{value} {unit}",
                        f"a quantity convertible to {target or 'a plain number'}") from None
    except (pint.errors.PintError, ValueError, TypeError, AttributeError):
        raise CaseError(name, value, f"a number, with a unit convertible to {target or '[-]'}") \
            from None


def _base_magnitude(quantity, target):
    """The quantity's value in SI base units, once its dimension is checked to be target's.

    pint compares float exponents exactly, so a1 in ``cm*(kgf/cm**2)**0.93/kgf`` will not
    ``.to()`` ``m*Pa**0.93/N``; base units (kg, m, s, rad) are coherent with every SI
    target used here, so the base magnitude is the SI value.
    """
    have = dict(quantity.to_base_units().dimensionality)
    want = dict(ureg.Quantity(1.0, target).to_base_units().dimensionality)
    if set(have) != set(want) or any(abs(have[k] - want[k]) > 1e-9 for k in want):
        raise pint.DimensionalityError(quantity.units, target)
    return float(quantity.to_base_units().magnitude)


def resolve(case):
    """Fill a case in from its ``tire``/``soil`` ids and defaults; convert to SI.

    Returns
    -------
    dict
        ``{name: Value}`` for every input the model uses, plus ``law`` as text.

    Raises
    ------
    CaseError
        Naming the first input that is missing, unknown or has a bad value or unit.
    """
    case = {k: v for k, v in case.items() if not _blank(v)}
    unknown = sorted(set(case) - set(INPUTS) - set(TEXT_INPUTS))
    if unknown:
        raise CaseError(unknown[0], case[unknown[0]],
                        "one of the inputs " + ", ".join(list(INPUTS) + list(TEXT_INPUTS)))
    values = {}
    try:
        if "tire" in case:
            values.update(paper.tire_values(str(case["tire"])))
        if "soil" in case:
            values.update(paper.soil_values(str(case["soil"])))
    except ValueError as err:
        field = "tire" if "tire" in str(err).split(" = ")[0] else "soil"
        raise CaseError(field, case[field], str(err).split("allowed: ")[-1]) from None
    law = str(case.get("law", DEFAULT_LAW))
    if law not in LAWS:
        raise CaseError("law", law, ", ".join(LAWS))
    alpha = _given_alpha(case, values)
    for name in INPUTS:
        if name in case:
            values[name] = Value(to_si(name, case[name], alpha=alpha), SOURCE_USER)
            _check_domain(name, values[name].value, case[name])
    if "q" in case and "cone_index" in case:
        raise CaseError("cone_index", case["cone_index"], "blank when q is given (give one)")
    if "cone_index" in case or ("q" not in values and "cone_index" in values):
        ci = values["cone_index"]
        try:
            q = cone_index.radial_stress_from_cone_index(ci.value)
        except ValueError as err:
            raise CaseError("cone_index", case.get("cone_index", ci.value),
                            str(err).split("allowed: ")[-1]) from None
        values["q"] = Value(float(q), SOURCE_EQ31, f"q = 0.7 CI − 0.6 kgf/cm² from CI ({ci.source})")
    values.setdefault("slip", Value(0.0, SOURCE_DEFAULT, "towed wheel"))
    values.setdefault("k", Value(DEFAULT_EXPONENT, SOURCE_DEFAULT, "the paper's k = 1.5"))
    required = ["diameter", "width", "inflation_pressure", "carcass_pressure", "load", "q",
                "adhesion", "friction_angle", "shear_modulus"]
    for name in required:
        if name not in values:
            raise CaseError(name, None, "a value (or a tire/soil id that supplies it)")
    values["law"] = Value(np.nan, SOURCE_USER if "law" in case else SOURCE_DEFAULT, law)
    return values


def _check_domain(name, si_value, given):
    """A user's value outside the model's domain, reported as the user wrote it."""
    field = {"q": "radial_stress"}.get(name, name)
    if field not in DOMAIN:
        return
    lo, lo_in, hi, hi_in, _ = DOMAIN[field]
    inside = (si_value >= lo if lo_in else si_value > lo) and \
        (si_value <= hi if hi_in else si_value < hi)
    if not inside:
        number, unit = given if isinstance(given, tuple) else (given, None)
        if isinstance(number, str):
            try:
                parsed = ureg.Quantity(number.strip())
                unit = f"{parsed.units:~}" if isinstance(parsed, ureg.Quantity) else unit
            except Exception:
                pass
        shown = " ".join(str(v) for v in (number, unit) if v) if isinstance(given, tuple) \
            else given
        raise CaseError(name, shown, _domain_in(field, unit))


def _domain_in(field, unit):
    """The domain of an input, in the user's unit where it has one."""
    lo, lo_in, hi, hi_in, si = DOMAIN[field]
    if not unit or not si or "alpha" in si:
        return describe_domain(field)
    try:
        show = lambda v: f"{ureg.Quantity(v, si).to(unit).magnitude:.6g} {unit}"  # noqa: E731
        text = f"{'≥' if lo_in else '>'} {show(lo)}"
        return text + (f" and {'≤' if hi_in else '<'} {show(hi)}" if np.isfinite(hi) else "")
    except pint.errors.PintError:
        return describe_domain(field)


def _given_alpha(case, values):
    if "deflection_exponent" in case:
        return to_si("deflection_exponent", case["deflection_exponent"])
    est = values.get("deflection_exponent")
    return est.value if est else 1.0


def _blank(value):
    if value is None:
        return True
    if isinstance(value, str):
        return not value.strip()
    try:
        return bool(np.isnan(value))
    except TypeError:
        return False


def model_arguments(resolved):
    """(Tire, Soil, load, slip, law, k) from one resolved case or a list of them."""
    many = isinstance(resolved, (list, tuple))
    rows = list(resolved) if many else [resolved]

    def column(name):
        arr = np.array([r[name].value if name in r else np.nan for r in rows], dtype=float)
        return arr if many else arr[0]

    laws = {r["law"].method for r in rows}
    if len(laws) > 1:
        raise ValueError("law differs between cases; run each law separately")
    tire = Tire(column("diameter"), column("width"), column("inflation_pressure"),
                column("carcass_pressure"), column("deflection_offset"),
                column("deflection_coefficient"), column("deflection_exponent"),
                column("hysteresis"), column("deflection"),
                column("rigid_rolling_resistance_coefficient"))
    soil = Soil(column("q"), column("adhesion"), column("friction_angle"),
                column("shear_modulus"))
    return tire, soil, column("load"), column("slip"), laws.pop(), column("k")


def predict_case(case):
    """:func:`terra.predict` for one case (a mapping as described in this module)."""
    return predict(*model_arguments(resolve(case)))


def row_problems(resolved_rows):
    """{row index: first model-domain problem} for a list of resolved cases."""
    tire, soil, load, slip, law, k = model_arguments(list(resolved_rows))
    out = {}
    for problem in check_inputs(tire, soil, load, slip, k, law):
        if problem.index:
            out.setdefault(problem.index[0], problem)
    return out


def predict_resolved(resolved_rows):
    """A Result over a list of resolved cases that share one law (one vectorised call)."""
    return predict(*model_arguments(list(resolved_rows)))


def result_frame(result, resolved_rows=None, system="si"):
    """A DataFrame with ``name [unit]`` headers: inputs used (if given), then the result."""
    data = {}
    if resolved_rows is not None:
        for name in INPUTS:
            if any(name in r for r in resolved_rows):
                alpha = [r.get("deflection_exponent", Value(1.0, "")).value for r in resolved_rows]
                vals = [r[name].value if name in r else np.nan for r in resolved_rows]
                data.update(_column(name, vals, alpha, system))
        data["law [-]"] = [r["law"].method for r in resolved_rows]
        # which inputs are not measured: an engineer must see it beside every result
        data["estimated_inputs [-]"] = [
            " ".join(n for n, v in r.items() if v.source in ESTIMATED) for r in resolved_rows]
    units = Result.units()
    for name, unit in units.items():
        value = getattr(result, name)
        if name in ("state", "law"):
            data[f"{name} [-]"] = np.atleast_1d(value) if name == "state" else value
            continue
        data[f"{name} [{_out_unit(unit, system) or '-'}]"] = _convert(
            np.atleast_1d(value), unit, _out_unit(unit, system))
    return pd.DataFrame(data)


#: Result units in the paper's system.
PAPER_UNITS = {"m": "cm", "N": "kgf", "N*m": "kgf*m", "Pa": "kgf/cm**2", "rad": "deg"}


def _out_unit(unit, system):
    return PAPER_UNITS.get(unit, unit) if system == "paper" else unit


def _convert(values, unit, target):
    if not unit or unit == target:
        return np.asarray(values, dtype=float)
    return ureg.Quantity(np.asarray(values, dtype=float), unit).to(target).magnitude


def _column(name, values, alphas, system):
    """An input column in the chosen system; a1's unit depends on α, so split by α."""
    values = np.asarray(values, dtype=float)
    if "alpha" not in INPUTS[name].si:
        unit = unit_for(name, system=system)
        si = unit_for(name)
        return {f"{name} [{unit or '-'}]": _convert(values, si, unit)}
    out = {}
    for alpha in sorted(set(a for a, v in zip(alphas, values) if not np.isnan(v))) or [1.0]:
        unit = unit_for(name, alpha, system)
        mask = np.array([a == alpha for a in alphas])
        col = np.where(mask, values, np.nan)
        out[f"{name} [{unit}]"] = _convert(col, unit_for(name, alpha), unit)
    return out
