"""A site file: points where a machine may have to go, for a go/no-go map.

One point per row (CSV, XLSX with a sheet ``site`` or only one sheet, YAML):

- where it is: ``x`` and ``y`` with a unit (``x [m]``), or ``lat`` and ``lon`` (a bare
  number is degrees, as GIS exports write them);
- its soil: a Table 2 ``soil`` id, or a ``soil_type`` of Table 2 (``sandy loam``,
  ``volcanic clay``) with a ``water_content`` (a bare number is percent). For a type, c′
  and φ′ are interpolated linearly in w between that type's Table 2 soils (never
  extrapolated: w must lie within them), and the soil nearest in w supplies the rest (K,
  the uncertainty ranges);
- its strength: ``cone_index`` or ``q``, with a unit, in every row;
- optionally a ``point`` label and any other soil input (``adhesion``, ``friction_angle``,
  ``shear_modulus``, ranges), which wins over the soil's.

Every row goes through the cases input layer (:func:`terra.io.cases.resolve`) at once; the
first row it refuses stops the file with one line naming the row, the column as written,
the value and what is allowed.

>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "site.csv"
>>> _ = path.write_text("x [m],y [m],soil_type,water_content,cone_index [kgf/cm**2]\\n"
...                     "0,0,volcanic clay,90,3.2\\n10,0,volcanic clay,130,2.9\\n")
>>> read_site(path)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
terra.io.errors.InputError: .../site.csv: row 2: water_content: '130' is not allowed; allowed: 75.5–123.6 % ...
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from ..equations.cone_index import cone_index_from_radial_stress
from .cases import resolve
from .errors import InputError
from .machine import Spec, _ANY_TIRE
from .paper import bundled, soil_label, table2
from .schema import FIELDS
from .tables import Column, RawTable, read_table
from .values import blank, column_to_si, factor

#: The coordinate columns a site may give, in pairs.
PAIRS = (("x", "y"), ("lon", "lat"))
#: The unit of a coordinate or water content written as a bare number.
BARE = {"lat": "deg", "lon": "deg", "water_content": "percent"}
#: The soil inputs interpolated within a soil type.
INTERPOLATED = ("adhesion", "friction_angle")


@dataclass(frozen=True)
class Site:
    """A site's points, in file order."""

    path: str
    rows: np.ndarray            #: row numbers in the file (1 = first data row)
    points: tuple               #: labels ("" where none)
    x: np.ndarray               #: easting [m], or longitude [deg]
    y: np.ndarray               #: northing [m], or latitude [deg]
    geographic: bool            #: lat/lon rather than x/y
    soils: tuple                #: a soil Spec per point
    basis: tuple                #: how each point's soil was found, in words
    q: np.ndarray               #: radial stress [Pa] (given, or from the cone index)
    cone_index: np.ndarray      #: cone index [Pa] (given, or eq. 31 from q)
    interpolated: np.ndarray    #: c′ and φ′ interpolated from a soil type
    source: str = ""            #: the ``source`` every row names, if they name one

    def __len__(self):
        return len(self.rows)


def soil_types():
    """{type: (water contents [%], adhesion [Pa], friction angle [rad], ids)}, each
    sorted by water content, from Table 2."""
    t2 = table2()
    values = bundled("soil")[0]
    out = {}
    for kind, part in t2.groupby("soil", sort=False):
        part = part.sort_values("water_content")
        ids = list(part.index)
        out[_type_key(kind)] = (part["water_content"].to_numpy(float),
                                values.loc[ids, "adhesion"].to_numpy(float),
                                values.loc[ids, "friction_angle"].to_numpy(float), ids)
    return out


def _type_key(text):
    return " ".join(str(text).replace("_", " ").replace("-", " ").lower().split())


def read_site(path):
    """The :class:`Site` of a site file; InputError naming the row and column."""
    where = str(path)
    raw = read_table(Path(path), "site")
    if raw.errors:
        row, err = min(raw.errors.items())
        raise err.at(row=row, path=where)
    by_name = {c.name: (i, c) for i, c in enumerate(raw.columns)}
    pair = next((p for p in PAIRS if p[0] in by_name or p[1] in by_name), None)
    if pair is None or not all(n in by_name for n in pair) or any(
            n in by_name for p in PAIRS if p != pair for n in p):
        raise InputError("columns x and y with a unit (x [m]), or lat and lon (degrees); "
                         "one pair", path=where, problem="no coordinates: "
                         + ("the columns given are " + ", ".join(sorted(
                             n for p in PAIRS for n in p if n in by_name))
                            if pair else "no x/y or lat/lon columns"))
    if "q" not in by_name and "cone_index" not in by_name:
        raise InputError("a cone_index or q column with a unit, e.g. 'cone_index "
                         "[kgf/cm**2]'", path=where, problem="no soil strength")
    if "soil" not in by_name and "soil_type" not in by_name:
        raise InputError("a soil column (Table 2 ids) or soil_type and water_content",
                         path=where, problem="no soil")
    rows = np.asarray(raw.rows)
    errors = {}

    def cells(name):
        return raw.frame.iloc[:, by_name[name][0]] if name in by_name else pd.Series(
            [np.nan] * len(rows), dtype=object)

    def quantity(name):
        column = by_name[name][1]
        values, given, errs = column_to_si(cells(name), name, column.unit or BARE.get(name, ""),
                                           column=column.header)
        for i, err in errs.items():
            errors.setdefault(i, err)
        for i in np.flatnonzero(~given):
            errors.setdefault(i, InputError(_allowed(name), column=column.header))
        return values

    x, y = (quantity(n) for n in pair)
    if pair == ("lon", "lat"):
        x, y = np.degrees(x), np.degrees(y)
        for name, values, limit in (("lon", x, 180.0), ("lat", y, 90.0)):
            for i in np.flatnonzero(np.abs(values) > limit):
                errors.setdefault(i, InputError(
                    f"from −{limit:g} to {limit:g} degrees", column=by_name[name][1].header,
                    value=cells(name).iat[i]))
    ident, interp, basis = _soils(raw, by_name, cells, errors)
    if errors:
        i = min(errors)
        raise errors[i].at(row=int(rows[i]), path=where)
    table, names = _checked(raw, by_name, ident, interp)
    if table.errors:
        i = min(table.errors)
        raise table.errors[i].at(path=where)
    labels = tuple("" if blank(v) else str(v).strip() for v in cells("point"))
    soils = tuple(Spec("soil", ident[i], tuple(sorted(
        (n, float(table.values[n][i])) for n in names if table.sources[n][i] == 1)),
        labels[i] or f"row {rows[i]}") for i in range(len(rows)))
    q = table.values["q"]
    ci = table.values.get("cone_index", np.full(len(rows), np.nan))
    ci = np.where(np.isnan(ci), cone_index_from_radial_stress(q), ci)
    sources = {str(v).strip() for v in cells("source") if not blank(v)}
    return Site(where, rows, labels, x, y, pair == ("lon", "lat"), soils, tuple(basis),
                q.copy(), ci, ~np.isnan(interp[0]), sources.pop() if len(sources) == 1 else "")


def _allowed(name):
    f = FIELDS[name]
    unit = BARE.get(name) or f.paper
    return f"a number, in {unit}" if name in BARE else f"a value in {unit} ({f.description})"


def _soils(raw, by_name, cells, errors):
    """Each row's soil id (a type's nearest soil), its interpolated (c′, φ′) (NaN where
    none) and how it was found, in words; refused rows into ``errors``."""
    n = len(raw.rows)
    ident = np.array([str(v).strip() if isinstance(v, str) else "" for v in cells("soil")],
                     dtype=object)
    interp = np.full((2, n), np.nan)
    basis = [soil_label(i) if i else "" for i in ident]
    if "soil_type" not in by_name:
        return ident, interp, basis
    types = soil_types()
    kind = [_type_key(v) if isinstance(v, str) and v.strip() else "" for v in cells("soil_type")]
    w_column = by_name.get("water_content", (None, None))[1]
    if w_column is None:
        raise InputError("a water_content column (percent) beside soil_type", path=raw.path,
                         problem="soil_type without water_content")
    w = column_to_si(cells("water_content"), "water_content",
                     w_column.unit or "percent", column=w_column.header)[0] * 100.0
    type_header = by_name["soil_type"][1].header
    for i in range(n):
        if ident[i] and kind[i]:
            errors.setdefault(i, InputError("one of soil and soil_type per row",
                                            column=type_header, value=cells("soil_type").iat[i],
                                            problem=f"given with soil {ident[i]!r}"))
        elif not ident[i] and not kind[i]:
            errors.setdefault(i, InputError("a Table 2 soil id, or a soil_type: "
                                            + ", ".join(types), column=type_header))
        elif kind[i] and kind[i] not in types:
            errors.setdefault(i, InputError(", ".join(types) + " (the soil types of Table 2)",
                                            column=type_header, value=cells("soil_type").iat[i]))
        elif kind[i]:
            ws, c, phi, ids = types[kind[i]]
            if not ws[0] <= w[i] <= ws[-1]:
                errors.setdefault(i, InputError(
                    f"{ws[0]:g}–{ws[-1]:g} % (the {kind[i]} soils of Table 2: c′ and φ′ are "
                    "interpolated, not extrapolated)", column=w_column.header,
                    value=cells("water_content").iat[i]))
                continue
            interp[:, i] = np.interp(w[i], ws, c), np.interp(w[i], ws, phi)
            ident[i] = ids[int(np.argmin(np.abs(ws - w[i])))]
            basis[i] = (f"{kind[i]}, w = {w[i]:.3g} %: c′ and φ′ interpolated in w between "
                        f"Table 2's {kind[i]} soils; K from {ident[i]}")
    return ident, interp, basis


def _checked(raw, by_name, ident, interp):
    """The rows through the cases input layer, with a stand-in tire, load and pressure:
    ``(CaseTable, the soil inputs the rows may give)``."""
    soil_names = [c.name for c in raw.columns if FIELDS[c.name].owner in ("soil",)
                  or c.name.endswith(("_low", "_high"))]
    soil_names = [n for n in soil_names if n != "soil"]
    frame = {"tire": [_ANY_TIRE] * len(ident), "soil": list(ident),
             "load": [1000.0] * len(ident), "inflation_pressure": [1.0] * len(ident)}
    columns = [Column("tire", "tire", ""), Column("soil", "soil", ""),
               Column("load [kgf]", "load", "kgf"),
               Column("inflation_pressure [kgf/cm**2]", "inflation_pressure", "kgf/cm**2")]
    for name in soil_names:
        i, column = by_name[name]
        frame[name] = raw.frame.iloc[:, i].to_numpy(dtype=object)
        columns.append(column)
    for k, name in enumerate(INTERPOLATED):
        si = interp[k]
        if name in by_name:          # the row's own value wins; a blank takes the type's
            column = by_name[name][1]
            unit = column.unit or FIELDS[name].si
            cells = frame[name].copy()
            fill = np.array([blank(v) for v in cells]) & ~np.isnan(si)
            cells[fill] = si[fill] / factor(unit, FIELDS[name].si)
            frame[name] = cells
        elif not np.isnan(si).all():
            frame[name] = list(si)
            columns.append(Column(f"{name} [{FIELDS[name].si}]", name, FIELDS[name].si))
            soil_names.append(name)
    data = pd.DataFrame({k: pd.Series(v, dtype=object) for k, v in enumerate(frame.values())})
    return resolve(RawTable(data, columns, np.asarray(raw.rows), raw.path)), soil_names


__all__ = ["PAIRS", "Site", "read_site", "soil_types"]
