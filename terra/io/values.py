"""Values with units into SI floats: one value, or a whole column with one factor.

A value is a pint Quantity, a text such as ``"2600 kgf"``, or a number in a given unit.
A bare number for a quantity with a dimension is refused: 3000 could be N or kgf.
Text is read strictly (a number, then a unit): ``"1,5"``, ``"(2600"`` or ``"2 600"`` are
refused with a hint, never guessed.

>>> round(to_si("load", "2600 kgf"), 6)
25497.29
>>> to_si("friction_angle", 29, "deg") == to_si("friction_angle", "29 deg")
True
>>> to_si("load", 3000)
Traceback (most recent call last):
...
terra.io.errors.InputError: load: '3000' is not allowed; allowed: a value with a unit, e.g. '3000 kgf' (bare numbers are ambiguous)
"""

import functools
import re

import tokenize

import numpy as np
import pandas as pd
import pint

from ..units import ureg
from .errors import InputError
from .schema import FIELDS, unit_for

#: What pint's unit parser raises on text it cannot read.
UNIT_ERRORS = (pint.errors.PintError, tokenize.TokenError, AssertionError, ValueError,
               TypeError, AttributeError, SyntaxError)

# a number, then optionally a unit that starts as units do (never with a digit or comma)
_NUMBER = re.compile(r"^\s*([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
                     r"\s*((?:[A-Za-zµ°%(][^,;]*?)?)\s*$")
_DECIMAL_COMMA = re.compile(r"^\s*[+-]?\d+,\d+\s*\S*\s*$")


def blank(value):
    """True for None, NaN and empty or white-space text."""
    if value is None:
        return True
    if isinstance(value, str):
        return not value.strip()
    return isinstance(value, float) and np.isnan(value)


def parse_unit(unit):
    """A pint unit from text; ValueError naming it when pint cannot read it."""
    try:
        return ureg.parse_units(unit)
    except UNIT_ERRORS:
        raise ValueError(f"unit {unit!r} is not understood") from None


def _dimension(unit):
    return dict(ureg.Quantity(1.0, parse_unit(unit) if unit else ureg.dimensionless)
                .to_base_units().dimensionality)


def same_dimension(unit, si):
    """True when ``unit`` has the dimension of ``si`` (float exponents compared to 1e-9)."""
    got, want = _dimension(unit), _dimension(si)
    return set(got) == set(want) and all(abs(got[k] - want[k]) <= 1e-9 for k in want)


@functools.lru_cache(maxsize=512)
def factor(unit, si):
    """The SI value of one ``unit``, checked to have the dimension of ``si``.

    pint compares float exponents exactly, so a1 in ``cm*(kgf/cm**2)**0.93/kgf`` will
    not ``.to()`` ``m*Pa**0.93/N``; base units (kg, m, s, rad) are coherent with every SI
    unit used here, so the base magnitude is the SI value. Raises ValueError.
    """
    if not same_dimension(unit, si):
        raise ValueError(f"unit {unit!r} is not a unit of {si or 'a plain number'}")
    return float(ureg.Quantity(1.0, parse_unit(unit)).to_base_units().magnitude)


def _alpha_unit(unit, alpha):
    return unit.replace("alpha", f"{float(alpha):.12g}")


def _example(name, number):
    """A value of ``name`` written with its paper unit, e.g. '3000 kgf'."""
    unit = unit_for(name, system="paper") or FIELDS[name].si
    return f"'{number:g} {unit}'" if unit else f"'{number:g}'"


def to_si(name, value, unit="", alpha=1.0, column=None):
    """One value of input ``name`` as a float in SI base units (angles in radians).

    Parameters
    ----------
    name : str
        A field of :data:`terra.io.schema.FIELDS`.
    value : Quantity, str or number
        A number is in ``unit``; a text may carry its own unit, which wins.
    unit : str
        The unit of a bare number (a column's unit); "" for none.
    alpha : float
        α for units written with ``alpha`` (a1's).
    column : str
        How to name the input in an error (default: ``name``).

    Raises
    ------
    InputError
        Naming the input, the value as written and what is allowed.
    """
    f = FIELDS[name]
    si = unit_for(name, alpha)
    where = column or name

    def refuse(allowed, problem=None):
        return InputError(allowed, column=where, value=value, problem=problem)

    if blank(value):
        raise InputError("a value", column=where)
    if isinstance(value, bool) or isinstance(value, (list, tuple, dict, set)):
        raise refuse("a single number, with a unit where the quantity has one")
    if isinstance(value, ureg.Quantity):
        number, given = value.magnitude, f"{value.units:~}"
        if np.ndim(number):
            raise refuse("a single value, not an array")
    elif isinstance(value, (int, float, np.integer, np.floating)):
        number, given = float(value), unit
    elif isinstance(value, str):
        match = _NUMBER.match(value)
        if not match:
            if _DECIMAL_COMMA.match(value):
                raise refuse("a number with a decimal point, e.g. "
                             + value.strip().replace(",", ".", 1))
            if value.strip().startswith("="):
                raise refuse("a number: the value of a formula, not the formula")
            raise refuse("a number, optionally followed by a unit, e.g. "
                         + _example(name, 1.0))
        number, given = float(match[1]), (match[2] or unit)
    else:
        raise refuse("a number, optionally followed by a unit")
    if not np.isfinite(number):
        raise refuse("a finite number")
    if not given:
        if f.dimensional:
            raise refuse(f"a value with a unit, e.g. {_example(name, number)} (bare numbers "
                         "are ambiguous)")
        return float(number)
    try:
        return float(number) * factor(_alpha_unit(given, alpha), si)
    except ValueError as err:
        raise refuse(f"a unit convertible to {si or '[-] (a plain number)'} ({err})") from None


def column_to_si(series, name, unit, alpha=None, column=None):
    """A column of input ``name`` in SI: (values, given mask, {position: InputError}).

    Numbers are converted with one factor for the column (per distinct α for a unit
    written with ``alpha``); only cells that are not plain numbers (a value with its own
    unit, or something unreadable) are read one by one.
    """
    n = len(series)
    fast = _arrow_numbers(series)
    if fast is not None:            # text in Arrow, every cell a number or empty
        raw = series.array          # the cells as written, read one by one for messages
        numbers, given = fast
        odd = np.zeros(n, dtype=bool)
    elif pd.api.types.is_numeric_dtype(series.dtype) and series.dtype != bool:
        raw = series.to_numpy()
        numbers = np.asarray(raw, dtype=float)
        given = ~np.isnan(numbers)
        odd = np.zeros(n, dtype=bool)
    else:
        raw = series.to_numpy(dtype=object)
        text = series.astype("object")
        isnull = text.isna().to_numpy().copy()
        numbers = pd.to_numeric(text, errors="coerce").to_numpy(dtype=float, copy=True)
        # bools, lists and Quantities go the slow way
        kinds = text.map(type).to_numpy()
        simple = np.isin(kinds, (str, float, int))
        odd = ~isnull & (np.isnan(numbers) | ~simple)
        if odd.any():
            blanks = text[odd].map(blank).to_numpy(bool)
            odd_idx = np.flatnonzero(odd)
            isnull[odd_idx[blanks]] = True
            odd[odd_idx[blanks]] = False
        given = ~isnull
    errors = {}
    values = np.full(n, np.nan)
    plain = given & ~odd
    f = FIELDS[name]
    where = column or name
    if plain.any():
        bad = plain & ~np.isfinite(numbers)
        for i in np.flatnonzero(bad):
            errors[i] = InputError("a finite number", column=where, value=raw[i])
        plain &= ~bad
    if plain.any():
        if not unit and f.dimensional:
            for i in np.flatnonzero(plain):
                errors[i] = InputError(
                    f"a value with a unit, e.g. {_example(name, numbers[i])}, or the unit in the "
                    f"header: '{name} [{unit_for(name, system='paper') or f.si}]'",
                    column=where, value=raw[i])
        elif unit:
            alphas = np.ones(n) if alpha is None else np.asarray(alpha, dtype=float)
            for a in np.unique(alphas[plain]) if "alpha" in unit else [1.0]:
                rows = plain & (alphas == a) if "alpha" in unit else plain
                try:
                    values[rows] = numbers[rows] * factor(_alpha_unit(unit, a),
                                                          unit_for(name, a))
                except ValueError as err:
                    for i in np.flatnonzero(rows):
                        errors[i] = InputError(f"a unit convertible to {unit_for(name, a)} "
                                               f"({err})", column=where, value=raw[i])
        else:
            values[plain] = numbers[plain]
    for i in np.flatnonzero(odd):
        a = 1.0 if alpha is None else float(np.asarray(alpha)[i])
        try:
            values[i] = to_si(name, raw[i], unit, a, where)
        except InputError as err:
            errors[i] = err
    return values, given, errors


def _arrow_numbers(series):
    """``(numbers, given)`` of a column of text held in Arrow (pandas' ``str``) whose every
    cell is a plain number or empty, parsed by Arrow; None otherwise (a unit in a cell, a
    word, "nan" written out), for the cell-by-cell path and its messages."""
    if not (isinstance(series.dtype, pd.StringDtype) and series.dtype.storage == "pyarrow"):
        return None
    import pyarrow as pa      # lazy: with pandas' Arrow-backed text, pyarrow is there

    cells = pa.array(series.array)
    cells = cells if isinstance(cells, pa.ChunkedArray) else pa.chunked_array([cells])
    try:
        numbers = cells.cast(pa.float64()).to_numpy()
    except (pa.ArrowInvalid, pa.ArrowNotImplementedError):
        return None
    given = ~cells.is_null().to_numpy(zero_copy_only=False)
    if np.isnan(numbers[given]).any():     # "nan" written: refused cell by cell, as before
        return None
    return numbers, given


def cell_unit(cell, unit=""):
    """The unit a cell's value is in: its own (``"29 deg"``), else the column's ``unit``."""
    if isinstance(cell, ureg.Quantity):
        return f"{cell.units}"
    if isinstance(cell, str):
        match = _NUMBER.match(cell)
        if match and match[2]:
            return match[2]
    return unit


def shown(si_value, name, unit, alpha=1.0):
    """An SI value in ``unit`` (a column's), as text with the unit: for messages."""
    if not unit:
        return f"{si_value:.6g}"
    try:
        number = si_value / factor(_alpha_unit(unit, alpha), unit_for(name, alpha))
    except ValueError:
        return f"{si_value:.6g} {unit_for(name, alpha)}"
    return f"{number:.6g} {unit}"


def describe_domain(name, unit="", alpha=1.0):
    """The model's domain of input ``name`` in ``unit`` (SI when empty), e.g. '> 0 kgf'."""
    lo, lo_in, hi, hi_in = FIELDS[name].domain
    unit = unit or unit_for(name, alpha)
    text = f"{'≥' if lo_in else '>'} {shown(lo, name, unit, alpha)}"
    if np.isfinite(hi):
        text += f" and {'≤' if hi_in else '<'} {shown(hi, name, unit, alpha)}"
    return text.replace("  ", " ").strip()
