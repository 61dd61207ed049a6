"""A catalogue of candidate tires in Table 1's columns, for ``terra select --tires FILE``.

One tire per row (CSV, XLSX with a sheet ``tires`` or only one sheet, YAML), in Table 1's
columns: ``id``, ``designation``, ``diameter``, ``width``, and optionally ``d_over_b``,
``inflation_pressure``, ``load``, ``tread``, ``maker`` (kept but not used: the machine
gives each wheel's load, the selection its pressures). A row whose ``id`` is a Table 1
id is that tire, its bundled estimates included; the values the row gives win over the
id's. A tire **not in Table 1** has no bundled estimates of δ0, a1, α (eq. 13), p0 and a2
(eq. 15): its row must give ``deflection_offset``, ``deflection_coefficient``,
``deflection_exponent``, ``carcass_pressure`` and ``hysteresis`` (or ``deflection`` and
``rigid_rolling_resistance_coefficient``), each with its unit. Its section height h (for
the deflection limit δ/h) is ``section_height`` if given, else (D − rim diameter)/2 with
the rim diameter read from the designation, as for Table 1's tires. A row that cannot be
computed stops the file with one line naming the row, the field and the value.

>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "tires.csv"
>>> _ = path.write_text("id,designation,diameter [mm],width [mm]\\n"
...                     "14.00-24-10PR-FG,14.00-24 10PR,1340,375\\n"
...                     "my-tire,16.9-28 8PR,1480,429\\n")
>>> read_catalogue(path)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
terra.io.machine.MachineError: .../tires.csv: row 2: tire: carcass_pressure: missing; allowed: ...
"""

import difflib
import math
from dataclasses import replace
from pathlib import Path

from .errors import InputError
from .machine import SOIL_FIELDS, TIRE_FIELDS, spec
from .paper import bundled, rim_diameter, soil_ids, tire_ids
from .tables import read_table
from .values import blank, factor, to_si

#: Table 1's descriptive columns: read, kept but not used by the model.
DESCRIPTIVE = ("designation", "d_over_b", "tread", "maker", "load", "inflation_pressure")


def read_catalogue(path):
    """The tire Specs of a catalogue file, in its order; MachineError naming the row."""
    where = str(path)
    raw = read_table(Path(path), "catalogue")
    if raw.errors:
        row, err = min(raw.errors.items())
        raise InputError(err.allowed, row=row, column=err.column, value=err.value,
                         path=where, problem=err.problem)
    names = [c.name for c in raw.columns]
    if "id" in names and "tire" in names:
        raise InputError("one of 'id' (Table 1's column) and 'tire'", path=where,
                         column="tire", problem="given with an 'id' column")
    bundled = set(tire_ids())
    out, seen = [], {}
    for row, cells in zip(raw.rows, raw.frame.itertuples(index=False)):
        at = f"{where}: row {int(row)}"
        given = {c: v for c, v in zip(raw.columns, cells) if not blank(v)}
        ident = next((str(v).strip() for c, v in given.items() if c.name in ("id", "tire")),
                     "")
        if not ident:
            raise InputError("a name for the tire (a Table 1 id takes its estimates)",
                             path=where, row=int(row), column="id")
        if ident in seen:
            raise InputError("each tire once", path=where, row=int(row), column="id",
                             value=ident, problem=f"also in row {seen[ident]}")
        seen[ident] = int(row)
        mapping = {c.header: v for c, v in given.items() if c.name in TIRE_FIELDS
                   and c.name != "tire"}
        if ident in bundled:
            mapping["tire"] = ident
        elif "section_height" not in {c.name for c in given}:
            height = _section_height(given, where, int(row))
            if height is not None:
                mapping["section_height"] = f"{height!r} m"
        try:
            tire = spec("tire", mapping, at)
        except InputError as err:
            if "id" in names and err.column == "tire":  # the row's id, as Table 1 names it
                raise InputError(err.allowed, path=where, row=int(row), column="id",
                                 value=ident, problem=err.problem) from None
            raise
        out.append(_unchanged(tire) if ident in bundled else replace(tire, label=ident))
    return tuple(out)


def _section_height(given, where, row):
    """h = (D − rim diameter)/2 [m] from the row's diameter and designation; None when
    either is missing (the tire spec then asks for section_height)."""
    by_name = {c.name: (c, v) for c, v in given.items()}
    if "diameter" not in by_name or "designation" not in by_name:
        return None
    column, value = by_name["diameter"]
    try:
        diameter = to_si("diameter", value, column.unit, column=column.header)
    except InputError as err:
        raise err.at(row=row, path=where) from None
    designation = by_name["designation"][1]
    try:
        rim = rim_diameter(designation) * factor("in", "m")
    except ValueError:
        raise InputError("'<section>-<rim in inches> …', e.g. 14.00-24 10PR, or a "
                         "section_height column", path=where, row=row, value=designation,
                         column=by_name["designation"][0].header,
                         problem=f"{designation!r} names no rim diameter") from None
    return 0.5 * (diameter - rim)


def _unchanged(tire):
    """A Table 1 tire without the values its row repeats from Table 1 (its diameter and
    width, as Table 1 gives them, change nothing)."""
    values, _ = bundled("tire")
    kept = tuple((n, v) for n, v in tire.values if not (
        n in values and math.isclose(v, float(values.at[tire.ident, n]), rel_tol=1e-12)))
    return replace(tire, values=kept, label="")


def read_soils(path):
    """The soil Specs of a soils file: one soil per row, a Table 2 ``soil`` id and/or
    the soil's inputs (``q`` or ``cone_index``, ``adhesion``, ``friction_angle``,
    ``shear_modulus``, ranges), read as a cases file's soil columns are."""
    where = str(path)
    raw = read_table(Path(path), "cases")
    if raw.errors:
        row, err = min(raw.errors.items())
        raise err.at(row=row, path=where)
    for c in raw.columns:
        if c.name not in SOIL_FIELDS and c.name != "case":
            raise InputError("a soil's columns: " + ", ".join(SOIL_FIELDS) + " (and case, "
                             "a label)", path=where, column=c.header,
                             problem=f"{c.name!r} is not a soil's input")
    out = []
    for row, cells in zip(raw.rows, raw.frame.itertuples(index=False)):
        given = {c: v for c, v in zip(raw.columns, cells) if not blank(v)}
        label = next((str(v).strip() for c, v in given.items() if c.name == "case"), "")
        mapping = {c.header if c.name != "soil" else "soil": v for c, v in given.items()
                   if c.name != "case"}
        soil = spec("soil", mapping, f"{where}: row {int(row)}")
        out.append(replace(soil, label=label) if label else soil)
    return tuple(out)


def argument(text, kind, option):
    """``--soils``/``--tires``: ``all`` (every bundled one), comma-separated bundled ids,
    or a file (a soils file, or a tire catalogue): Specs."""
    text = str(text).strip()
    path = Path(text)
    if path.suffix.lower() in (".csv", ".xlsx", ".yaml", ".yml") or path.exists():
        return read_soils(path) if kind == "soil" else read_catalogue(path)
    ids = tire_ids() if kind == "tire" else soil_ids()
    if text == "all":
        return tuple(spec(kind, i) for i in ids)
    out = []
    for item in (t.strip() for t in text.split(",")):
        if item not in ids:
            close = difflib.get_close_matches(item, ids, n=1)
            raise InputError((f"did you mean {close[0]!r}? " if close else "")
                             + f"'all', comma-separated Table {1 if kind == 'tire' else 2} "
                             "ids, or a file (.csv, .xlsx, .yaml)", column=option, value=item,
                             problem=f"{item!r} is neither a bundled {kind} id nor a file")
        out.append(spec(kind, item))
    return tuple(out)
