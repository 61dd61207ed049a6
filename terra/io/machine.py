"""Machine files in: a machine's axles, its tires and what it must do, validated.

A machine file is YAML (one mapping) or an XLSX workbook with a sheet ``machine`` (one
row per axle, the machine's own fields in the first row). Every value with a dimension
carries its unit, as everywhere in terra (``"3000 kgf"``, or the unit in the key or
header: ``load [kgf]: 3000``). A bad field stops the file with one
:class:`MachineError` naming the file, the axle, the field, the value as written and
what is allowed. Each axle's tire is resolved exactly as a cases row is
(:func:`terra.io.cases.resolve`): a Table 1 id, a full tire spec with a cases file's input
names, or an id with some of its values changed.

>>> import tempfile, pathlib
>>> path = pathlib.Path(tempfile.mkdtemp()) / "dumper.yaml"
>>> _ = path.write_text('''
... name: dumper
... tire: 23.5-25-12PR-Y103
... pressure_range: [1.0 kgf/cm**2, 2.5 kgf/cm**2]
... grade: 8 %
... axles:
...   - {wheels: 2, axle_load: 7000 kgf, driven: false}
...   - {wheels: 2, load: 4500 kgf, driven: true}
... ''')
>>> m = read_machine(path)
>>> [(a.wheels, round(a.load / KGF), a.driven) for a in m.axles], m.tires[0].ident
([(2, 3500, False), (2, 4500, True)], '23.5-25-12PR-Y103')
>>> round(m.weight / KGF), m.grade, m.maximum_deflection_ratio
(16000, 0.08, 0.35)
>>> _ = (path.parent / "bad.yaml").write_text(path.read_text().replace("2, load", "1.5, load"))
>>> read_machine(path.parent / "bad.yaml")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
terra.io.machine.MachineError: .../bad.yaml: axle 2: wheels: '1.5' is not allowed; allowed: a whole number of wheels on the axle, ≥ 1
"""

import difflib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from ..units import KGF  # noqa: F401 (the doctests)
from . import paper
from .cases import resolve_case
from .errors import MISSING, InputError, TableError, echo
from .schema import FIELDS, RANGED, TABLES
from .tables import check_file, read_table, split_header
from .values import blank, describe_domain, to_si
from .yamlfile import load_yaml

#: The default largest deflection on rigid ground over the section height, δ/h: an
#: assumption, stated where it is used (without such a limit the least rolling
#: resistance always means the lowest pressure).
MAXIMUM_DEFLECTION_RATIO = 0.35
#: The default largest slip at which the machine counts as moving itself (as
#: :data:`terra.mobility.MAXIMUM_SLIP`): an assumption.
MAXIMUM_SLIP = 0.2
#: Largest grade, in either direction, as a fraction (100 %: 45°).
MAXIMUM_GRADE = 1.0
#: A machine's own fields; an axle's; a tire spec's (a cases file's input names).
MACHINE_FIELDS = ("name", "axles", "tire", "inflation_pressure", "pressure_range",
                  "required_pull", "grade", "maximum_deflection_ratio", "maximum_slip")
AXLE_FIELDS = ("wheels", "load", "axle_load", "driven", "tire", "inflation_pressure")
TIRE_FIELDS = ("tire",) + tuple(
    n for n in TABLES["machine"].allowed if FIELDS[n].owner in ("tire", "uncertainty")
    and n not in ("tire", "inflation_pressure"))
SOIL_FIELDS = ("soil",) + tuple(n for n, f in FIELDS.items() if f.owner == "soil"
                                and f.kind == "quantity") + tuple(
    f"{n}_{end}" for n in RANGED if FIELDS[n].owner == "soil" for end in ("low", "high"))
#: Columns of a machine sheet that belong to the machine, given in its first row.
SHEET_MACHINE = ("name", "pressure_range_low", "pressure_range_high", "required_pull",
                 "grade", "maximum_deflection_ratio", "maximum_slip")
SUFFIXES = (".yaml", ".yml", ".xlsx")


class MachineError(InputError):
    """A bad field of a machine file: ``path: axle N: field: ...`` (no axle for the
    machine's own fields; the sheet's row where it differs from the axle's number)."""

    def __init__(self, allowed, *, axle=None, **where):
        self.axle = axle
        super().__init__(allowed, **where)

    def where(self):
        axle = self.axle is not None and f"axle {self.axle}" + (
            f" (row {self.row})" if self.row is not None and self.row != self.axle else "")
        parts = [str(self.path) if self.path else None, axle,
                 echo(self.column) if self.column else None]
        return ": ".join(p for p in parts if p)

    def at(self, *, row=None, path=None):
        return type(self)(self.allowed, axle=self.axle, column=self.column, value=self.value,
                          row=self.row if row is None else row,
                          path=self.path if path is None else path, problem=self.problem)


@dataclass(frozen=True)
class Spec:
    """A tire or a soil as a cases row gives it: a bundled id and/or inputs (SI)."""

    kind: str                  #: "tire" or "soil"
    ident: str = ""            #: a bundled id ("" for none)
    values: tuple = ()         #: ((input name, SI value), ...), sorted: they win over the id's
    label: str = ""

    def __post_init__(self):
        if not self.label:
            object.__setattr__(self, "label", self.ident + (
                " (" + ", ".join(n for n, _ in self.values) + " changed)"
                if self.ident and self.values else "") or f"a {self.kind} spec")


@dataclass(frozen=True)
class Axle:
    wheels: int
    load: float                #: per wheel on level ground [N]
    driven: bool
    tire: int                  #: index into Machine.tires
    inflation_pressure: float  #: its own [Pa]; NaN: the machine's, or from its range


@dataclass(frozen=True)
class Machine:
    """A machine of axles, in SI. ``grade`` is rise over run (0.08 for 8 %)."""

    name: str
    axles: tuple
    tires: tuple               #: distinct tire Specs; axles sharing one share its samples
    inflation_pressure: float  #: NaN where a range (or every axle) gives the pressure
    pressure_range: tuple      #: (low, high) [Pa], or () for none
    required_pull: float = 0.0
    grade: float = 0.0
    maximum_deflection_ratio: float = MAXIMUM_DEFLECTION_RATIO
    maximum_slip: float = MAXIMUM_SLIP
    path: str = ""

    @property
    def weight(self):
        """Σ wheels × load per wheel [N]."""
        return float(sum(a.wheels * a.load for a in self.axles))

    @property
    def driven(self):
        return any(a.driven for a in self.axles)


@dataclass(frozen=True)
class _Entry:
    value: object
    unit: str
    header: str


class _Place:
    """Where a field is: the file, the axle and its sheet row, a prefix (``tire: ``)."""

    def __init__(self, path, axle=None, row=None, prefix=""):
        self.path, self.axle, self.row, self.prefix = path, axle, row, prefix

    def error(self, allowed, column, value=MISSING, problem=None):
        return MachineError(allowed, axle=self.axle, row=self.row, path=self.path,
                            column=self.prefix + column, value=value, problem=problem)

    def inner(self, prefix):
        return _Place(self.path, self.axle, self.row, self.prefix + prefix)


# --------------------------------------------------------------------------- reading

def read_machine(path):
    """The :class:`Machine` of a YAML or XLSX machine file; MachineError or TableError."""
    path = Path(path)
    where = str(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise TableError(", ".join(SUFFIXES), path=where,
                         problem=f"unknown file type {suffix or '(none)'!r} for a machine")
    check_file(path, suffix if suffix == ".xlsx" else ".yaml")
    fields, axles = _read_xlsx(path) if suffix == ".xlsx" else _read_yaml(path)
    return _machine(fields, axles, where)


def _read_yaml(path):
    where = str(path)
    try:
        data = load_yaml(path.read_text(encoding="utf-8"), "axles")
    except (yaml.YAMLError, UnicodeDecodeError) as err:
        mark = getattr(err, "problem_mark", None)
        raise TableError("valid YAML: a mapping of the machine's fields (docs/machine.md)",
                         path=where, problem="not valid YAML" + (
                             f" at line {mark.line + 1}" if mark else "")) from None
    except TableError as err:     # a key written twice, aliases standing for too much
        raise MachineError(err.allowed, axle=err.row, column=err.column, value=err.value,
                           path=where, problem=err.problem) from None
    top = _Place(where)
    if not isinstance(data, dict):
        raise TableError("a mapping of the machine's fields: name, axles, tire, ...",
                         path=where, problem=f"{type(data).__name__} where a mapping belongs")
    fields = _entries(data, MACHINE_FIELDS, top)
    axles = fields.pop("axles", None)
    if axles is None or not isinstance(axles.value, list) or not axles.value:
        raise top.error("a list of axles, each with wheels, load (or axle_load) and driven",
                        "axles", MISSING if axles is None or blank(axles.value) else axles.value)
    out = []
    for k, item in enumerate(axles.value, start=1):
        place = _Place(where, k)
        if not isinstance(item, dict):
            raise place.error("a mapping of the axle's fields: " + ", ".join(AXLE_FIELDS),
                              "axle", item)
        out.append((place, _entries(item, AXLE_FIELDS, place)))
    return fields, out


def _entries(mapping, allowed, place):
    """{field: _Entry} of a mapping, keys read as ``name [unit]``; unknown ones refused."""
    out = {}
    for key, value in mapping.items():
        header = str(key).strip()
        try:
            name, unit = split_header(header)
        except ValueError as err:
            raise place.error(str(err), header, problem="field not of the form 'name [unit]'")
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1)
            raise place.error((f"did you mean {close[0]!r}? " if close else "")
                              + "known fields: " + ", ".join(allowed), header,
                              problem=f"unknown field {echo(name)!r}")
        if name in out:
            raise place.error("each field once", header,
                              problem=f"given twice (also as {out[name].header!r})")
        if unit and name in ("name", "driven", "tire", "axles", "soil"):
            raise place.error(f"{name!r} without a unit", header,
                              problem=f"{name} takes no unit")
        if not blank(value):
            out[name] = _Entry(value, unit, header)
    return out


def _read_xlsx(path):
    """One row per axle; the machine's fields in the first row (later rows: blank or
    the same), each axle's tire in its own row."""
    where = str(path)
    raw = read_table(path, "machine")
    if raw.errors:
        row, err = min(raw.errors.items())
        raise MachineError(err.allowed, axle=list(raw.rows).index(row) + 1, row=row,
                           column=err.column, value=err.value, path=where, problem=err.problem)
    fields, axles = {}, []
    for k, (row, cells) in enumerate(zip(raw.rows, raw.frame.itertuples(index=False)), 1):
        place = _Place(where, k, int(row))
        entries = {c.name: _Entry(v, c.unit, c.header) for c, v in zip(raw.columns, cells)
                   if not blank(v)}
        for name in SHEET_MACHINE:
            if name not in entries:
                continue
            entry = entries.pop(name)
            if k == 1:
                fields[name] = entry
            elif name not in fields or fields[name].value != entry.value:
                raise place.error(f"blank, or {_written(fields.get(name))} as in the first "
                                  "row (a machine's own field is given once)",
                                  entry.header, entry.value)
        tire = {n: entries.pop(n) for n in list(entries) if n in TIRE_FIELDS}
        if tire:
            entries["tire"] = _Entry(tire, "", "tire")
        axles.append((place, entries))
    low, high = fields.pop("pressure_range_low", None), fields.pop("pressure_range_high", None)
    if low or high:
        fields["pressure_range"] = _Entry({"low": low, "high": high}, "", "pressure_range")
    return fields, axles


def _written(entry):
    return "the value" if entry is None else repr(echo(entry.value))


# --------------------------------------------------------------------------- checking

def _machine(fields, axles, path):
    top = _Place(path)
    name = fields.get("name")
    if name is None:
        raise top.error("the machine's name, e.g. 'name: site dumper'", "name")
    if isinstance(name.value, (dict, list)):
        raise top.error("a name (text)", name.header, name.value)
    required = _quantity(fields, "required_pull", top, 0.0)
    grade = _quantity(fields, "grade", top, 0.0)
    if abs(grade) > MAXIMUM_GRADE:
        raise top.error("between -100 % and 100 % (45°)", fields["grade"].header,
                        fields["grade"].value)
    ratio = _quantity(fields, "maximum_deflection_ratio", top, MAXIMUM_DEFLECTION_RATIO)
    if not 0 < ratio <= 1:
        entry = fields["maximum_deflection_ratio"]
        raise top.error("> 0 and ≤ 1 (δ/h on rigid ground)", entry.header, entry.value)
    slip = _quantity(fields, "maximum_slip", top, MAXIMUM_SLIP)
    pressure = _quantity(fields, "inflation_pressure", top, np.nan)
    pressure_range = _pressure_range(fields.get("pressure_range"), top)
    if pressure_range and not np.isnan(pressure):
        raise top.error("one of inflation_pressure and pressure_range", "pressure_range",
                        fields["pressure_range"].value,
                        problem="given with an inflation_pressure")
    tires, keys, built = [], {}, []
    own_tire = fields.get("tire")
    for place, entries in axles:
        wheels = _wheels(entries, place)
        load = _load(entries, place, wheels)
        driven = _driven(entries, place)
        axle_pressure = _quantity(entries, "inflation_pressure", place, np.nan)
        tire_entry = entries.get("tire", own_tire)
        if tire_entry is None:
            raise place.error("a Table 1 tire id or a tire spec, on the axle or for the "
                              "machine", "tire")
        where = place if "tire" in entries else top
        at = axle_pressure if not np.isnan(axle_pressure) else pressure if not np.isnan(
            pressure) else pressure_range[1] if pressure_range else np.nan
        if np.isnan(at):
            raise place.error("a value with a unit, on the axle or for the machine, or the "
                              "machine's pressure_range", "inflation_pressure")
        spec = _tire(tire_entry, where, place, entries, load, at, fields)
        key = (spec.ident, spec.values)
        if key not in keys:
            keys[key] = len(tires)
            tires.append(spec)
        built.append(Axle(wheels, load, driven, keys[key], axle_pressure))
    return Machine(str(name.value).strip(), tuple(built), tuple(tires), pressure,
                   pressure_range, required, grade, ratio, slip, path)


def _quantity(entries, name, place, default):
    """A field's value in SI, within the model's domain where it has one."""
    entry = entries.get(name)
    if entry is None:
        return default
    try:
        value = to_si(name, entry.value, entry.unit, column=entry.header)
    except InputError as err:
        raise place.error(err.allowed, entry.header, entry.value, err.problem) from None
    domain = FIELDS[name].domain
    if domain is not None:
        lo, lo_in, hi, hi_in = domain
        if not ((value >= lo if lo_in else value > lo) and (value <= hi if hi_in else value < hi)):
            raise place.error(describe_domain(name, entry.unit or FIELDS[name].paper),
                              entry.header, entry.value)
    return value


def _wheels(entries, place):
    entry = entries.get("wheels")
    if entry is None:
        raise place.error("a whole number of wheels on the axle, ≥ 1", "wheels")
    value = _quantity(entries, "wheels", place, np.nan)
    if not (value >= 1 and float(value).is_integer()):
        raise place.error("a whole number of wheels on the axle, ≥ 1", entry.header, entry.value)
    return int(value)


def _load(entries, place, wheels):
    if "load" in entries and "axle_load" in entries:
        entry = entries["axle_load"]
        raise place.error("one of load (per wheel) and axle_load", entry.header, entry.value,
                          problem="given with a load per wheel")
    if "load" in entries:
        return _quantity(entries, "load", place, np.nan)
    if "axle_load" in entries:
        return _quantity(entries, "axle_load", place, np.nan) / wheels
    raise place.error("a load per wheel, or the axle_load, with a unit, e.g. '3000 kgf'", "load")


def _driven(entries, place):
    entry = entries.get("driven")
    if entry is None:
        raise place.error("true or false", "driven")
    value = entry.value
    if isinstance(value, str) and value.strip().lower() in ("true", "false"):
        return value.strip().lower() == "true"
    if not isinstance(value, (bool, np.bool_)):
        raise place.error("true or false", entry.header, value)
    return bool(value)


def _pressure_range(entry, place):
    """(low, high) [Pa] from ``[low, high]`` or ``{low: , high: }``; () for none."""
    if entry is None:
        return ()
    allowed = ("[low, high], each with a unit, with 0 ≤ low < high, e.g. "
               "[1.0 kgf/cm**2, 2.4 kgf/cm**2]")
    value = entry.value
    if isinstance(value, dict) and set(value) <= {"low", "high"}:
        ends = [value.get("low"), value.get("high")]
    elif isinstance(value, list) and len(value) == 2:
        ends = value
    else:
        raise place.error(allowed, entry.header, value)
    out = []
    for end, name in zip(ends, ("pressure_range_low", "pressure_range_high")):
        if not isinstance(end, _Entry):
            end = _Entry(end, entry.unit, entry.header)
        if end.value is None:
            raise place.error(allowed, end.header if end.header != entry.header else name)
        try:
            out.append(_quantity({name: end}, name, place, np.nan))
        except MachineError as err:
            raise place.error(allowed if end.header == entry.header else err.allowed,
                              end.header, end.value, err.problem) from None
    if not out[0] < out[1]:
        high = ends[1] if isinstance(ends[1], _Entry) else None
        raise place.error(allowed, high.header if high else entry.header,
                          high.value if high else value)
    return tuple(out)


# --------------------------------------------------------------------------- tires and soils

#: The load and pressure a tire alone is checked at, where the caller gives none; a
#: tire refused at the load is checked again near zero load (see :func:`spec`).
STAND_INS = {"load": "1000 kgf", "inflation_pressure": "1 kgf/cm**2"}
NEAR_ZERO_LOAD = "0.001 kgf"
#: The soil a tire is resolved with when only the tire is checked (any will do).
_ANY_SOIL = "volcanic-clay-w98.2"
_ANY_TIRE = "14.00-24-10PR-FG"


def _tire(entry, where, axle, entries, load, pressure, fields):
    """The tire Spec of an axle, resolved at its load and pressure as a cases row is."""
    given = entry.value
    if isinstance(given, dict) and all(isinstance(v, _Entry) for v in given.values()):
        spec = given                    # a sheet's row: its tire columns, already read
    elif isinstance(given, dict):
        spec = _entries(given, TIRE_FIELDS, where.inner("tire: "))
    elif isinstance(given, list):
        raise where.error("a Table 1 tire id, or a mapping of a tire's inputs", entry.header, given)
    else:
        spec = {"tire": _Entry(str(given).strip(), "", entry.header)}
    pressure_entry = entries.get("inflation_pressure", fields.get("inflation_pressure"))
    row = {e.header if n != "tire" else "tire": e.value for n, e in spec.items()}
    # SI values as text, repr's digits: read back exactly
    row.update({"load": f"{load!r} N", "inflation_pressure": f"{pressure!r} Pa",
                "soil": _ANY_SOIL})
    try:
        table = resolve_case(row)
    except InputError as err:
        name = err.field
        if name == "load":
            entry = entries.get("load", entries.get("axle_load"))
            raise axle.error(err.allowed, entry.header, entry.value, err.problem) from None
        if name == "inflation_pressure" and pressure_entry is not None:
            raise (axle if "inflation_pressure" in entries else _Place(axle.path)).error(
                err.allowed, pressure_entry.header, pressure_entry.value, err.problem) from None
        column = err.column if name != "tire" else spec["tire"].header
        prefix = "" if name == "tire" and entry.header == column else "tire: "
        raise where.inner(prefix).error(err.allowed, column, err.value, err.problem) from None
    if np.isnan(table.values["section_height"][0]):
        raise where.inner("tire: ").error(
            "a value with a unit, e.g. '30 cm' (h, for the deflection limit δ/h), or a "
            "Table 1 tire id that supplies it", "section_height")
    values = tuple(sorted((n, float(table.values[n][0])) for n in spec if n != "tire"
                          and table.sources[n][0] == 1))
    ident = str(table.text["tire"][0])
    return Spec("tire", ident, values)


def spec(kind, given, where="", check=True):
    """A tire or soil :class:`Spec` from a bundled id or a mapping of a cases file's
    inputs (values with units), checked by resolving it as a cases row; InputError naming
    ``where`` and the input when it cannot be computed."""
    allowed = TIRE_FIELDS if kind == "tire" else SOIL_FIELDS
    place = _Place(where or None, prefix=f"{kind}: " if isinstance(given, dict) else "")
    entries = _entries(given, allowed, place) if isinstance(given, dict) else {
        kind: _Entry(str(given).strip(), "", kind)}
    row = {e.header if n != kind else kind: e.value for n, e in entries.items()}
    other = {"tire": _ANY_TIRE, "soil": _ANY_SOIL}
    row.setdefault("soil" if kind == "tire" else "tire", other["soil" if kind == "tire"
                                                               else "tire"])
    stand_ins = {}
    if kind == "tire":                  # any load and pressure: the tire is checked
        stand_ins = {n: v for n, v in STAND_INS.items() if n not in row}
        row.update(stand_ins)
    try:
        table = resolve_case(row)
    except InputError as err:
        if err.field not in stand_ins:
            raise place.error(err.allowed, err.column, err.value, err.problem) from None
        # the stand-in load is not the user's: only a tire whose δ reaches the radius at
        # a load near zero is wrong in itself (the machine's loads are checked with it)
        try:
            table = resolve_case({**row, "load": NEAR_ZERO_LOAD})
        except InputError as again:
            if again.field not in stand_ins:
                raise place.error(again.allowed, again.column, again.value,
                                  again.problem) from None
            culprit = next((e for n, e in entries.items()
                            if n in ("deflection", "deflection_offset")), None)
            found = re.search(r"here (δ = [^;)]*)", again.allowed)
            raise place.error(
                "a deflection on rigid ground below the radius D/2 at small loads (eq. 13: "
                "δ = δ0 + a1 W/(pi + p0)^α)", culprit.header if culprit else "tire",
                culprit.value if culprit else given,
                f"near zero load {found.group(1) if found else 'δ ≥ D/2'}: the tire's "
                "deflection reaches its radius at any load") from None
    values = tuple(sorted((n, float(table.values[n][0])) for n in entries if n != kind
                          and table.sources[n][0] == 1))
    return Spec(kind, str(table.text[kind][0]), values)


def soil_specs(items, where="soils"):
    """Soil Specs of bundled ids and/or mappings of soil inputs (``q`` or ``cone_index``,
    ``adhesion``, ``friction_angle``, ``shear_modulus``, ranges)."""
    return tuple(s if isinstance(s, Spec) else spec("soil", s, where) for s in items)


def bundled_soils():
    """Every Table 2 soil, as Specs."""
    return tuple(Spec("soil", ident) for ident in paper.soil_ids())


def bundled_tires():
    """Every Table 1 tire, as Specs."""
    return tuple(Spec("tire", ident) for ident in paper.tire_ids())


__all__ = ["AXLE_FIELDS", "Axle", "MACHINE_FIELDS", "MAXIMUM_DEFLECTION_RATIO", "Machine",
           "MachineError", "Spec", "TIRE_FIELDS", "bundled_soils", "bundled_tires",
           "read_machine", "soil_specs", "spec"]
