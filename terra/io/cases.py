"""Cases in: the one input layer between files or parameters and the model.

A table of cases (a file read by :func:`terra.io.tables.read_table`, or one case given
as a mapping) is resolved column by column into a :class:`CaseTable`: SI arrays for every
input, where each value came from, and the rows that cannot be computed with the reason
for each. Tire and soil ids are joined against the bundled tables; each column's unit is
converted once. :func:`predict_table` then runs every good row in one vectorised call,
whatever law each row names.

>>> table = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
...                       "inflation_pressure": "1.2 kgf/cm**2"})
>>> r = predict_table(table)
>>> str(r.state[0]), round(float(r.sinkage[0]) * 100, 2)
('elastic', 4.54)
>>> case_values(table)["carcass_pressure"].source
'assumption'
"""

from dataclasses import dataclass, field, fields, replace

import numpy as np
import pandas as pd

from ..equations import cone_index as eq31
from ..equations.elastic_tire import DEFAULT_EXPONENT, DEFAULT_LAW, LAWS
from ..model import Result, Soil, Tire, predict, rigid_ground
from ..units import KGF_CM2, paper_unit
from . import paper
from .errors import InputError, echo
from .overrides import eq31_coefficients, override_values
from .paper import Value
from .schema import FIELDS, INPUTS, RANGE_BOUNDS, TEXT_INPUTS, unit_for
from .tables import RawTable, parse_headers, read_table
from .values import blank, cell_unit, column_to_si, describe_domain, factor, shown

SOURCE_USER = "user"
SOURCE_DEFAULT = "default"
SOURCE_OVERRIDE = "override"
SOURCE_EQ31 = "eq. (31) from the cone index"
#: Sources that mark a value as not measured (see terra/data/estimates.csv).
ESTIMATED = ("estimate", "assumption")
#: Inputs every case needs (from the row, an id, or an override).
REQUIRED = ("diameter", "width", "inflation_pressure", "carcass_pressure", "load", "q",
            "adhesion", "friction_angle", "shear_modulus")
DEFAULTS = {"slip": (0.0, "towed wheel"), "k": (DEFAULT_EXPONENT, "the paper's k = 1.5")}
#: φ′ given in degrees below this [deg] is flagged: radians were probably meant.
SMALL_FRICTION_ANGLE_DEG = 5.0
#: Order of conversion: α first, since a1's unit carries it.
_ORDER = ("deflection_exponent",) + tuple(n for n in INPUTS if n != "deflection_exponent")


@dataclass
class CaseTable:
    """Resolved cases, column by column, in SI base units.

    ``values[name]`` is a float array (NaN where no value); ``sources[name]`` an int
    array indexing ``source_list`` (``(source, method)`` pairs, 0 = none). ``errors``
    maps a row position to its first :class:`InputError`; those rows are not computed.
    """

    n: int
    rows: np.ndarray                       #: row number of each case, as the user counts
    values: dict
    sources: dict
    source_list: list
    text: dict                             #: tire, soil, law and label columns (object)
    columns: dict                          #: name → Column as read (user-given only)
    errors: dict = field(default_factory=dict)
    warnings: dict = field(default_factory=dict)
    path: str = ""
    extra: dict = field(default_factory=dict)   #: the cells as written, and law_given

    @property
    def ok(self):
        """Mask of the rows that can be computed."""
        mask = np.ones(self.n, dtype=bool)
        mask[list(self.errors)] = False
        return mask

    @property
    def law(self):
        return self.text["law"]

    def fail(self, positions, error):
        """Record ``error(position)`` for each position that has no error yet."""
        for i in np.atleast_1d(positions):
            i = int(i)
            if i not in self.errors:
                self.errors[i] = error(i).at(row=int(self.rows[i]), path=self.path or None)

    def warn(self, positions, text):
        for i in np.atleast_1d(positions):
            self.warnings.setdefault(int(i), []).append(text(int(i)) if callable(text)
                                                         else text)

    def source(self, name, i):
        """``(source, method)`` of input ``name`` in row position ``i``."""
        return self.source_list[int(self.sources[name][i])] if name in self.sources else None

    def written(self, name, i):
        """The value of ``name`` in row ``i`` as the user wrote it, or as bundled."""
        column = self.columns.get(name)
        if column is not None and self.sources[name][i] == 1:
            return self.extra["_raw"][name][i]
        value = self.values[name][i]
        return shown(value, name, column.unit if column else paper_unit(unit_for(name)))

    def column_name(self, name):
        """The header of ``name``'s column as written, or the input's name."""
        column = self.columns.get(name)
        return column.header if column else name

    def alpha(self):
        alpha = self.values["deflection_exponent"]
        return np.where(np.isnan(alpha), 1.0, alpha)


# --------------------------------------------------------------------------- resolving

def read_cases(path, overrides=None, kind="cases"):
    """Read and resolve a cases file (CSV, XLSX or YAML); see :func:`resolve`."""
    return resolve(read_table(path, kind), overrides)


def resolve_case(case, overrides=None):
    """One case from a mapping of input names (``"load"`` or ``"load [kgf]"``) to values.

    Values are Quantities, texts with units (``"2600 kgf"``) or, for dimensionless
    inputs, numbers. Returns a one-row :class:`CaseTable`; raises :class:`InputError`
    (naming the input, without a row) when the case cannot be computed.
    """
    if not isinstance(case, dict):
        raise InputError("a mapping of input names to values", column="case", value=case)
    items = {str(k): _as_text(v) for k, v in case.items() if not blank(v)}
    columns = parse_headers(list(items), "cases") if items else []
    frame = pd.DataFrame([[items[c.header] for c in columns]], dtype=object)
    table = resolve(RawTable(frame, columns, np.array([1])), overrides)
    if table.errors:
        err = table.errors[0]
        raise InputError(err.allowed, column=err.column, value=err.value, problem=err.problem)
    return table


def _as_text(value):
    """A pint Quantity as the text a cell would hold (its value exactly, with its unit)."""
    if hasattr(value, "magnitude") and hasattr(value, "units"):
        return f"{float(value.magnitude)!r} {value.units}"
    return value


def resolve(raw, overrides=None):
    """A :class:`CaseTable` from a :class:`~terra.io.tables.RawTable`.

    Each input is, in order of precedence: the row's own value, an override for the
    row's tire or soil id, an override for all cases, the bundled tables (Tables 1 and 2
    and the estimates), then a default (slip 0, k 1.5, law ``1-x^k``). With ``q`` missing
    and a cone index given, q follows from eq. 31. Rows that cannot be computed get an
    error (the first problem found) and no result; the others are unaffected.
    """
    n = len(raw.frame)
    by_name = {c.name: (i, c) for i, c in enumerate(raw.columns)}
    source_list = [None, (SOURCE_USER, "")]
    table = CaseTable(n, np.asarray(raw.rows), {}, {}, source_list, {},
                      {c.name: c for c in raw.columns}, {}, {}, raw.path,
                      {"_raw": {}})
    if raw.errors:                               # rows the reader could not use
        position = {int(r): i for i, r in enumerate(table.rows)}
        for row, err in raw.errors.items():
            table.fail(position[row], lambda _, e=err: e)
    text = {}
    for name in TEXT_INPUTS + ("case", "test_id", "source", "notes"):
        if name in by_name:
            text[name] = _text_column(raw.frame.iloc[:, by_name[name][0]])
    table.text = text
    for name in ("tire", "soil"):
        text.setdefault(name, np.full(n, "", dtype=object))
    ids = {kind: _lookup(table, kind) for kind in ("tire", "soil")}
    layers = _override_layers(table, overrides, ids)

    def source_code(pair):
        if pair not in source_list:
            source_list.append(pair)
        return source_list.index(pair)

    # each row's position in its kind's bundled table, or one past its end (a NaN put
    # there) where it names none: each input is then one gather per kind, not a scatter
    at = {kind: np.where(ids[kind] >= 0, ids[kind], len(paper.bundled(kind)[0]))
          for kind in ("tire", "soil")}
    for name in _ORDER:
        values = codes = None
        for kind in ("tire", "soil"):             # bundled: the lowest layer
            bundled, sources = paper.bundled(kind)
            if name in bundled.columns:
                column = np.append(bundled[name].to_numpy(dtype=float), np.nan)
                by_id = np.array([source_code(tuple(pair)) if pair else 0
                                  for pair in sources[name]] + [0], dtype=np.int16)
                by_id[np.isnan(column)] = 0
                found, code = column[at[kind]], by_id[at[kind]]
                if values is None:
                    values, codes = found, code
                else:
                    given = ~np.isnan(found)
                    values, codes = np.where(given, found, values), np.where(given, code, codes)
        if values is None:
            values, codes = np.full(n, np.nan), np.zeros(n, dtype=np.int16)
        for mask, value, pair in layers.get(name, ()):
            values[mask] = value
            codes[mask] = source_code(pair)
        if name in by_name:
            i, column = by_name[name]
            alpha = table.alpha() if name == "deflection_coefficient" else None
            user, given, errors = column_to_si(raw.frame.iloc[:, i], name, column.unit, alpha,
                                               column.header)
            values[given] = user[given]
            codes[given] = 1
            # the cells as written (for messages, one by one): not copied to objects
            table.extra["_raw"][name] = raw.frame.iloc[:, i].array
            for pos, err in errors.items():
                table.fail(pos, lambda _, e=err: e)
        table.values[name], table.sources[name] = values, codes
    law = text.get("law", np.full(n, "", dtype=object))
    bad_law = (law != "") & ~np.isin(law, list(LAWS))
    table.fail(np.flatnonzero(bad_law), lambda i: InputError(
        ", ".join(LAWS), column=table.column_name("law"), value=law[i]))
    text["law"] = np.where(law == "", DEFAULT_LAW, law).astype(object)
    table.extra["law_given"] = law != ""
    _radial_stress(table, overrides)
    _section_height(table, ids["tire"])
    for name, (value, method) in DEFAULTS.items():
        missing = np.isnan(table.values[name])
        table.values[name][missing] = value
        table.sources[name][missing] = source_code((SOURCE_DEFAULT, method))
    _check(table)
    return table


def _text_column(cells):
    """A column of text, stripped, with "" for blank cells: each distinct cell once (ids
    repeat over many rows)."""
    codes, distinct = pd.factorize(cells)          # a blank cell: code -1, the "" at the end
    return np.array([str(v).strip() for v in distinct] + [""], dtype=object)[codes]


def _lookup(table, kind):
    """Row → position in the bundled table of ``kind`` (-1 for none or unknown)."""
    known = paper.bundled(kind)[0].index
    ident = table.text[kind]
    codes, distinct = pd.factorize(ident)       # a few ids over many rows: look each up once
    pos = known.get_indexer(distinct)[codes] if len(distinct) else np.full(len(ident), -1)
    unknown = (pos < 0) & (ident != "")
    table.fail(np.flatnonzero(unknown), lambda i: InputError(
        "a bundled id: " + ", ".join(known), column=table.column_name(kind), value=ident[i]))
    return np.where(unknown, -1, pos)


def _override_layers(table, overrides, ids):
    """{input: [(row mask, SI value, source)]}, lowest precedence first."""
    if not overrides:
        return {}
    layers = {}
    known = {kind: paper.bundled(kind)[0].index for kind in ("tire", "soil")}
    for scope, ident, values in override_values(overrides):
        if scope == "all":
            mask = np.ones(table.n, dtype=bool)
        else:
            pos = known[scope].get_indexer([ident])[0]
            mask = ids[scope] == pos
        if not mask.any():
            continue
        for name, si in values.items():
            layers.setdefault(name, []).append(
                (mask, si, (SOURCE_OVERRIDE, f"{scope}{'' if scope == 'all' else ' ' + ident}")))
    return layers


def derived(table, name):
    """Mask of the rows whose ``name`` was derived from Table 1 (not given, not an estimate)."""
    codes = [j for j, pair in enumerate(table.source_list)
             if pair and pair[0] == paper.SOURCE_DERIVED]
    return np.isin(table.sources[name], codes)


def _section_height(table, tire_ids):
    """A derived h follows the row's own D: (D − rim diameter)/2; NaN if that is ≤ 0."""
    mask = derived(table, "section_height")
    if not mask.any():
        return
    h = 0.5 * (table.values["diameter"][mask] - paper.rim_diameters()[tire_ids[mask]])
    table.values["section_height"][mask] = np.where(h > 0, h, np.nan)


def _radial_stress(table, overrides):
    """q from the cone index (eq. 31) where the row gives CI and no q."""
    q, ci = table.values["q"], table.values["cone_index"]
    user_q, user_ci = table.sources["q"] == 1, table.sources["cone_index"] == 1
    both = user_q & user_ci
    table.fail(np.flatnonzero(both), lambda i: InputError(
        "a blank cone_index where q is given (give one of them)",
        column=table.column_name("cone_index"), value=table.written("cone_index", i)))
    use = ~both & (user_ci | (np.isnan(q) & ~np.isnan(ci)))
    if not use.any():
        return
    slope, intercept = eq31.PAPER_SLOPE, eq31.PAPER_INTERCEPT_KGF_CM2 * KGF_CM2
    method = "q = 0.7 CI − 0.6 kgf/cm²"
    if overrides and overrides.get("eq31"):
        slope, intercept = eq31_coefficients(overrides["eq31"])
        method = f"q = {slope:.4g} CI {intercept / KGF_CM2:+.4g} kgf/cm² (overridden eq. 31)"
    with np.errstate(invalid="ignore"):
        derived = eq31.radial_stress_from_cone_index(ci, slope, intercept, check=False)
    column = table.columns.get("cone_index")
    unit = column.unit if column else "kgf/cm**2"
    limit = -intercept / slope
    low = use & ~(derived > 0)
    table.fail(np.flatnonzero(low), lambda i: InputError(
        f"> {shown(limit, 'cone_index', unit)} (eq. 31 gives q ≤ 0 below it)",
        column=table.column_name("cone_index"), value=table.written("cone_index", i)))
    ok = use & (derived > 0)
    q[ok] = derived[ok]
    code = len(table.source_list)
    table.source_list.append((SOURCE_EQ31, method))
    table.sources["q"][ok] = code
    lo, hi = (v * KGF_CM2 for v in eq31.FIT_RANGE_KGF_CM2)
    outside = ok & ((ci < lo) | (ci > hi))
    table.warn(np.flatnonzero(outside), lambda i: (
        f"cone_index {ci[i] / KGF_CM2:.3g} kgf/cm² is outside 2.5–4.7 kgf/cm², the range "
        "eq. 31 was fitted on: q is extrapolated"))


def _check(table):
    """Missing inputs, values outside the model's domain, and derived values out of range."""
    v = table.values
    for name in REQUIRED:
        missing = np.flatnonzero(np.isnan(v[name]))
        table.fail(missing, lambda i, name=name: InputError(
            "a value with a unit in this row" + (f", or a {FIELDS[name].owner} id that "
                                                 "supplies it" if FIELDS[name].owner in
                                                 ("tire", "soil") else ""),
            column=table.column_name(name)))
    alpha = table.alpha()
    for name in INPUTS:
        if FIELDS[name].domain is None or name == "cone_index":
            continue
        lo, lo_in, hi, hi_in = FIELDS[name].domain
        x = v[name]
        with np.errstate(invalid="ignore"):
            bad = ~np.isnan(x) & ~(((x >= lo) if lo_in else (x > lo))
                                   & ((x <= hi) if hi_in else (x < hi)))
        column = table.columns.get(name)
        unit = column.unit if column else ""
        table.fail(np.flatnonzero(bad), lambda i, name=name, unit=unit: InputError(
            describe_domain(name, unit, alpha[i]), column=table.column_name(name),
            value=table.written(name, i)))
    for low, high in RANGE_BOUNDS.values():
        one = np.isnan(v[low]) != np.isnan(v[high])
        table.fail(np.flatnonzero(one), lambda i, low=low, high=high: InputError(
            f"both {low} and {high}, or neither (a range needs both ends)",
            column=table.column_name(high if np.isnan(v[high][i]) else low)))
        with np.errstate(invalid="ignore"):
            reversed_ = ~(v[low] < v[high]) & ~np.isnan(v[low]) & ~np.isnan(v[high])
        table.fail(np.flatnonzero(reversed_), lambda i, low=low, high=high: InputError(
            f"> {low} ({echo(table.written(low, i))}): a range's high end above its low end",
            column=table.column_name(high), value=table.written(high, i)))
    p = v["carcass_pressure"] + v["inflation_pressure"]
    table.fail(np.flatnonzero(~(p > 0) & ~np.isnan(p)), lambda i: InputError(
        "p0 + pi > 0 (carcass_pressure "
        f"{echo(table.written('carcass_pressure', i))} plus inflation_pressure)",
        column=table.column_name("inflation_pressure"),
        value=table.written("inflation_pressure", i)))
    has = {k: ~np.isnan(v[k]) for k in INPUTS}
    constants = has["deflection_coefficient"] & has["deflection_exponent"]
    table.fail(np.flatnonzero(~has["deflection"] & ~(constants & has["deflection_offset"])),
               lambda i: InputError("a value, or all of deflection_offset, "
                                    "deflection_coefficient, deflection_exponent",
                                    column=table.column_name("deflection")))
    table.fail(np.flatnonzero(~has["rigid_rolling_resistance_coefficient"]
                              & ~(constants & has["hysteresis"])),
               lambda i: InputError("a value, or all of hysteresis, deflection_coefficient, "
                                    "deflection_exponent",
                                    column=table.column_name("rigid_rolling_resistance_coefficient")))
    if table.ok.any():
        deflection = rigid_deflection(table)
        radius = 0.5 * v["diameter"]
        deep = np.flatnonzero(table.ok & ~(deflection < radius))
        table.fail(deep, lambda i: InputError(
            f"< the radius D/2 = {shown(radius[i], 'deflection', 'cm')}",
            column=table.column_name("deflection"), value=table.written("deflection", i))
            if table.sources["deflection"][i] == 1 else InputError(
            f"a load whose deflection on rigid ground (eq. 14) stays below the radius "
            f"(here δ = {shown(deflection[i], 'deflection', 'cm')} ≥ D/2 = "
            f"{shown(radius[i], 'deflection', 'cm')}; check load, pressures and the "
            "deflection constants)", column=table.column_name("load"),
            value=table.written("load", i)))
    _section_height_check(table)
    _own_ranges(table)
    column = table.columns.get("friction_angle")
    if column is not None:
        raw = table.extra["_raw"]["friction_angle"]
        in_degrees = np.array([_degrees(r, column.unit) for r in raw], dtype=bool)
        phi = np.degrees(v["friction_angle"])
        small = np.flatnonzero(in_degrees & (table.sources["friction_angle"] == 1)
                               & (phi > 0) & (phi < SMALL_FRICTION_ANGLE_DEG))
        table.warn(small, lambda i: (
            f"friction_angle {phi[i]:.3g}° is implausibly small for soil on rubber "
            f"(radians meant? {phi[i]:.3g} rad = {np.degrees(phi[i]):.3g}°)"))


def _section_height_check(table):
    """h < D/2 (the section is part of the radius); h/b beyond Table 1's tires is flagged."""
    v = table.values
    h, radius = v["section_height"], 0.5 * v["diameter"]
    column = table.columns.get("section_height")
    unit = column.unit if column else "cm"
    with np.errstate(invalid="ignore", divide="ignore"):
        # h = D/2 as written may differ from it in the last bit once in SI
        table.fail(np.flatnonzero(h >= radius * (1 - 1e-12)), lambda i: InputError(
            f"< D/2 = {shown(radius[i], 'section_height', unit or 'cm')} (the section height "
            "is part of the tire's radius)", column=table.column_name("section_height"),
            value=table.written("section_height", i)))
        ratio = h / v["width"]
        lo, hi = paper.section_height_ratios()
        odd = np.flatnonzero(table.ok & ((ratio < lo) | (ratio > hi)))
    table.warn(odd, lambda i: (
        f"section_height/width h/b = {ratio[i]:.3g} is outside {lo:.2f}–{hi:.2f}, the range "
        "of Table 1's tires (derived from Table 1, with h = (D − rim diameter)/2)"))


def _own_ranges(table):
    """Flag a value outside the case's own ``<name>_low``–``<name>_high`` range: the point
    results use the value, the uncertainty bands sample only the range."""
    v, given = table.values, {}
    for name, (low, high) in RANGE_BOUNDS.items():
        value = v[name]
        hard_ground = ("deflection", "rigid_rolling_resistance_coefficient")
        if name in hard_ground and np.isnan(value).any() and not np.isnan(v[low]).all():
            tire, _, load, *_ = model_arguments(table)
            computed = rigid_ground(tire, load)[hard_ground.index(name)]
            value = np.where(np.isnan(value), computed, value)
            given[name] = ~np.isnan(v[name])
        with np.errstate(invalid="ignore"):
            outside = np.flatnonzero(table.ok & ((value < v[low]) | (value > v[high])))
        column = table.columns.get(low)
        unit = column.unit if column else paper_unit(unit_for(name))

        def text(i, name=name, low=low, high=high, value=value, unit=unit):
            how = "" if given.get(name, np.ones(table.n, bool))[i] else \
                " (computed on rigid ground)"
            at = shown(value[i], name, unit)
            return (f"{name} {at}{how} is outside the case's own range "
                    f"{shown(v[low][i], name, unit)} to {shown(v[high][i], name, unit)} "
                    f"({low}, {high}): the point results use {at}, the uncertainty bands "
                    "sample the range only")
        table.warn(outside, text)


def rigid_deflection(table):
    """δ on rigid ground [m] of every row (eq. 14, or the deflection given)."""
    tire, _, load, *_ = model_arguments(table)
    with np.errstate(all="ignore"):
        return rigid_ground(tire, load)[0]


def runnable(table):
    """Rows whose values the model accepts as they stand now: p0 + pi > 0 and δ < D/2.

    For callers that change a resolved table's values (calibration trials).
    """
    v = table.values
    with np.errstate(invalid="ignore"):
        return (rigid_deflection(table) < 0.5 * v["diameter"]) & (
            v["carcass_pressure"] + v["inflation_pressure"] > 0)


def _degrees(cell, unit):
    """True when a cell's value was given in degrees (its own unit, else the column's)."""
    unit = cell_unit(cell, unit)
    try:
        return bool(unit) and abs(factor(unit, "rad") - np.pi / 180) < 1e-15
    except ValueError:
        return False


# --------------------------------------------------------------------------- predicting

#: The inputs :func:`model_arguments` passes to the model.
_MODEL_INPUTS = ("diameter", "width", "inflation_pressure", "carcass_pressure",
                 "deflection_offset", "deflection_coefficient", "deflection_exponent",
                 "hysteresis", "deflection", "rigid_rolling_resistance_coefficient", "q",
                 "adhesion", "friction_angle", "shear_modulus", "load", "slip", "k")


def model_arguments(table, mask=None):
    """(Tire, Soil, load, slip, law, k) for the rows of ``mask`` (all by default)."""
    if mask is not None and np.all(mask):
        mask = None                  # every row: no copies of a million-row table
    v = table.values if mask is None else {k: table.values[k][mask] for k in _MODEL_INPUTS}
    law = table.law if mask is None else table.law[mask]
    tire = Tire(v["diameter"], v["width"], v["inflation_pressure"], v["carcass_pressure"],
                v["deflection_offset"], v["deflection_coefficient"], v["deflection_exponent"],
                v["hysteresis"], v["deflection"], v["rigid_rolling_resistance_coefficient"])
    soil = Soil(v["q"], v["adhesion"], v["friction_angle"], v["shear_modulus"])
    return tire, soil, v["load"], v["slip"], np.asarray(law, dtype=str), v["k"]


def replaced(arguments, rows=None, **si_values):
    """The model's arguments ``(Tire, Soil, load, slip, law, k)`` with inputs replaced.

    ``si_values`` are SI values or arrays by input name (``q`` is the soil's radial
    stress). With ``rows`` (a mask over a table's rows), an array with one value per
    table row is cut to those rows; anything else is passed as given.
    """
    if rows is not None:
        si_values = {n: _pick(v, rows) for n, v in si_values.items()}
    tire, soil, load, slip, law, k = arguments
    tire = replace(tire, **{n: v for n, v in si_values.items() if hasattr(tire, n)})
    soil_fields = {n: v for n, v in si_values.items() if hasattr(soil, n)}
    if "q" in si_values:
        soil_fields["radial_stress"] = si_values["q"]
    return (tire, replace(soil, **soil_fields), si_values.get("load", load),
            si_values.get("slip", slip), law, si_values.get("k", k))


def predict_table(table, engine="auto", **si_values):
    """:func:`terra.predict` for every computable row, in one vectorised call.

    ``si_values`` replace inputs by SI values or arrays that broadcast against the rows
    (e.g. ``slip=1.0``); ``engine`` is predict's. Returns a :class:`~terra.model.Result`
    of ``table.n`` rows: rows with an error have state ``""`` and NaN results.
    """
    ok = table.ok
    result_fields = [f.name for f in fields(Result)]
    out = {name: np.full(table.n, np.nan) for name in result_fields}
    out["state"] = np.full(table.n, "", dtype=object)
    out["law"] = np.asarray(table.law, dtype=object).copy()
    if ok.any():
        with np.errstate(all="ignore"):
            result = predict(*replaced(model_arguments(table, ok), ok, **si_values),
                             engine=engine)
        for name in result_fields:
            value = getattr(result, name)
            out[name][ok] = value
    return Result(**out)


def _pick(value, ok):
    value = np.asarray(value)
    return value[ok] if value.ndim and value.shape[0] == ok.shape[0] else value


def case_arguments(table, i=0):
    """(Tire, Soil, load, slip, law, k) of one row, as scalars."""
    tire, soil, load, slip, law, k = model_arguments(table)
    pick = lambda obj: type(obj)(*(float(getattr(obj, f.name)[i]) for f in fields(obj)))  # noqa: E731
    return pick(tire), pick(soil), float(load[i]), float(slip[i]), str(law[i]), float(k[i])


def predict_case(case, overrides=None):
    """:func:`terra.predict` for one case given as a mapping (see :func:`resolve_case`)."""
    table = resolve_case(case, overrides)
    r = predict_table(table)
    return Result(**{f.name: (_scalar(getattr(r, f.name))) for f in fields(Result)})


def _scalar(value):
    item = np.asarray(value)[0]
    return str(item) if isinstance(item, str) else float(item)


def case_values(table, i=0):
    """{input name: :class:`~terra.io.paper.Value`} of one row, plus ``law`` as text."""
    out = {}
    for name in INPUTS:
        x = table.values[name][i]
        if not np.isnan(x):
            source, method = table.source(name, i)
            out[name] = Value(float(x), source, method)
    law_source = SOURCE_USER if table.extra["law_given"][i] else SOURCE_DEFAULT
    out["law"] = Value(np.nan, law_source, str(table.law[i]))
    return out


def estimated_inputs(table):
    """Per row, the names of the inputs that are estimates or assumptions (space-separated)."""
    estimated = [j for j, pair in enumerate(table.source_list) if pair and pair[0] in ESTIMATED]
    bits = np.zeros(table.n, dtype=np.int64)
    names = [n for n in INPUTS if n in table.sources]
    for b, name in enumerate(names):
        bits |= np.isin(table.sources[name], estimated).astype(np.int64) << b
    words = {int(m): " ".join(n for b, n in enumerate(names) if m >> b & 1)
             for m in np.unique(bits)}
    return pd.Series(bits).map(words).to_numpy(dtype=object)


def messages(table):
    """One line per row that cannot be computed, in row order."""
    return [str(table.errors[i].at(path="")) for i in sorted(table.errors)]
