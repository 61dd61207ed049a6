"""Read the two measured-data files: tests (Figs. 25–32) and load–deflection points.

Both are refused as a whole when a row is bad, every bad row named once
(:class:`MeasuredDataError`); the columns and rules are in docs/measured-data.md.
"""

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import paper
from .cases import CaseTable, resolve
from .errors import InputError, TableError
from .schema import FIELDS, MEASURED, NON_NEGATIVE
from .tables import RawTable, read_table
from .values import column_to_si, describe_domain
from ..units import paper_unit

#: The quantities of a load–deflection file, in SI once read.
DEFLECTION_QUANTITIES = ("load", "inflation_pressure", "deflection", "carcass_pressure")


class MeasuredDataError(InputError):
    """Measured data with rows that cannot be used; one line per bad row.

    ``errors`` holds one :class:`~terra.io.errors.InputError` per bad row (its first
    problem), in row order; ``row``, ``column``, ``value`` and ``allowed`` are the first's.
    """

    def __init__(self, errors, path=None):
        self.errors = [e.at(path=path) if path and not e.path else e for e in errors]
        first = self.errors[0]
        super().__init__(first.allowed, column=first.column, value=first.value,
                         row=first.row, path=first.path, problem=first.problem)

    def _text(self):
        return "\n".join(str(e) for e in self.errors)

    def at(self, *, row=None, path=None):
        return type(self)(self.errors, path)


class _Refusals:
    """The first problem of each bad row of a file, raised together at the end."""

    def __init__(self, rows, path, problems=()):
        self.rows, self.path, self.problems = rows, path, dict(problems)

    def __call__(self, positions, error):
        """Refuse the rows at ``positions`` with ``error(position)``, unless refused already."""
        for i in np.atleast_1d(positions):
            row = int(self.rows[i])
            self.problems.setdefault(row, error(int(i)).at(row=row, path=self.path))

    def check(self):
        """Raise :class:`MeasuredDataError` listing every bad row, if there is one."""
        if self.problems:
            raise MeasuredDataError([self.problems[r] for r in sorted(self.problems)],
                                    self.path)


@dataclass
class MeasuredData:
    """Measured tests: their inputs as one resolved case table, the measurements in SI.

    ``columns`` maps each of :data:`terra.io.schema.MEASURED` to an SI array (m, N, N·m;
    NaN where not measured), one value per test in file order. ``raw`` is the file as
    read, kept so the tests can be resolved again with overrides (:meth:`resolved`).
    """

    raw: RawTable
    table: CaseTable
    columns: dict
    path: str = ""

    def __len__(self):
        return self.table.n

    def text(self, name):
        """A label column (test_id, source, notes, tire, soil) as an object array."""
        return self.table.text.get(name, np.full(self.table.n, "", dtype=object))

    @property
    def test_id(self):
        return self.text("test_id")

    @property
    def source(self):
        return self.text("source")

    def matrix(self):
        """(tests × quantities) measured values in SI, in the order of ``MEASURED``."""
        return np.column_stack([self.columns[q] for q in MEASURED])

    def resolved(self, overrides=None):
        """The tests as a fresh :class:`~terra.io.cases.CaseTable`, with ``overrides``."""
        return resolve(self.raw, overrides)

    def frame(self):
        """One row per test: row, labels and the measured values in SI, for display."""
        data = {"row": self.table.rows}
        data.update({n: self.text(n) for n in ("test_id", "source", "tire", "soil", "notes")})
        data.update({f"{q} [{FIELDS[q].si}]": v for q, v in self.columns.items()})
        return pd.DataFrame(data)


def read_measured(path):
    """Read a measured-data file of tests (CSV, XLSX sheet ``measured``, or YAML).

    Returns
    -------
    MeasuredData
        The tests' inputs resolved as cases (``table``) and the measured quantities in
        SI (``columns``), in file order.

    Raises
    ------
    TableError
        For a file that cannot be read at all: no such file, unknown or duplicated
        column, a unit of the wrong kind, no ``test_id``/``source`` column, no measured
        column, no data rows.
    MeasuredDataError
        Listing every bad row, one line each: blank ``test_id`` or ``source``, duplicate
        ``test_id``, a value that is not a finite number, a negative sinkage, rolling
        resistance or torque, a row with no measured value, or inputs the model cannot
        run (the first problem of each row).
    """
    raw = read_table(path, "measured")
    if not any(raw.column(q) for q in MEASURED):
        raise TableError("at least one of " + ", ".join(
            f"'{q} [{paper_unit(FIELDS[q].si)}]'" for q in MEASURED),
            path=raw.path, problem="no measured column")
    table = resolve(raw)
    rows = table.rows
    refuse = _Refusals(rows, raw.path)
    for name, allowed in (("test_id", "a label unique to the test"),
                          ("source", "who measured it, or the figure it was digitised from")):
        refuse(np.flatnonzero(table.text[name] == ""),
               lambda i, name=name, allowed=allowed: InputError(
                   allowed, column=table.column_name(name)))
    ids = pd.Series(table.text["test_id"])
    first = pd.Series(np.arange(table.n)).groupby(ids.to_numpy()).transform("first")
    duplicate = ids.duplicated().to_numpy() & (ids != "").to_numpy()
    refuse(np.flatnonzero(duplicate), lambda i: InputError(
        f"a test_id not used before (it is in row {rows[first[i]]})",
        column=table.column_name("test_id"), value=ids[i]))
    columns, measured_any = {}, np.zeros(table.n, dtype=bool)
    for q in MEASURED:
        si, column = FIELDS[q].si, raw.column(q)
        if column is None:
            columns[q] = np.full(table.n, np.nan)
            continue
        cells = raw.frame.iloc[:, raw.columns.index(column)]
        values, given, errors = column_to_si(cells, q, column.unit, column=column.header)
        for i, err in sorted(errors.items()):
            refuse(i, lambda _, err=err: err)
        if q in NON_NEGATIVE:
            refuse(np.flatnonzero(given & (values < 0)), lambda i, column=column: InputError(
                f"≥ 0 {column.unit or si} (a measured {q.replace('_', ' ')} is not negative)",
                column=column.header, value=cells.iloc[i]))
        measured_any |= given
        columns[q] = values
    refuse(np.flatnonzero(~measured_any), lambda i: InputError(
        "at least one of " + ", ".join(raw.column(q).header for q in MEASURED
                                       if raw.column(q)),
        problem="no measured value"))
    for i, err in table.errors.items():        # inputs the model cannot run
        refuse(i, lambda _, err=err: err)
    refuse.check()
    return MeasuredData(raw, table, columns, raw.path)


def read_deflection(path):
    """Read a load–deflection file (tire on rigid ground; CSV, XLSX or YAML) into SI.

    Columns (:data:`terra.io.schema.TABLES` ``["deflection"]``): ``tire`` (a bundled id,
    or any label if ``carcass_pressure`` is given), ``load``, ``inflation_pressure``,
    ``deflection``, ``source``; optional ``carcass_pressure`` (else the tire id's value),
    ``test_id``, ``notes``.

    Returns
    -------
    pandas.DataFrame
        One row per point: ``tire``, ``source``, ``test_id``, ``notes``, ``row`` and the
        quantities in SI (``carcass_pressure`` NaN where blank); ``attrs["path"]``.

    Raises
    ------
    TableError
        For a file that cannot be read at all.
    MeasuredDataError
        Listing every bad row, one line each: a blank tire, source or value, a value that
        is not a finite number, a load ≤ 0, a negative pressure, a deflection ≤ 0, or a
        tire that is not a bundled id without ``carcass_pressure``.
    """
    raw = read_table(path, "deflection")
    rows = raw.rows
    refuse = _Refusals(rows, raw.path, raw.errors)

    def cells(name):
        column = raw.column(name)
        return None if column is None else raw.frame.iloc[:, raw.columns.index(column)]

    out = {"row": rows}
    for name in ("tire", "source", "test_id", "notes"):
        text = cells(name)
        out[name] = (np.full(len(rows), "", dtype=object) if text is None else
                     text.map(lambda v: "" if v is None or v != v else str(v).strip())
                     .to_numpy(dtype=object))
        if name in ("tire", "source"):
            refuse(np.flatnonzero(out[name] == ""), lambda i, name=name: InputError(
                "a bundled tire id, or a label with carcass_pressure" if name == "tire"
                else "who measured it", column=raw.column(name).header))
    for name in DEFLECTION_QUANTITIES:
        column, text = raw.column(name), cells(name)
        if column is None:
            out[name] = np.full(len(rows), np.nan)
            continue
        values, given, errors = column_to_si(text, name, column.unit, column=column.header)
        for i, err in sorted(errors.items()):
            refuse(i, lambda _, err=err: err)
        if name != "carcass_pressure":
            refuse(np.flatnonzero(~given), lambda i, column=column: InputError(
                "a number with a unit in every row", column=column.header))
        with np.errstate(invalid="ignore"):
            low = given & ~(values > 0 if name in ("load", "deflection") else values >= 0)
        refuse(np.flatnonzero(low), lambda i, name=name, column=column: InputError(
            ("> 0 " + (column.unit or FIELDS[name].si)) if name in ("load", "deflection")
            else describe_domain(name, column.unit), column=column.header,
            value=text.iloc[i]))
        out[name] = values
    unknown = ~np.isin(out["tire"], paper.tire_ids()) & (out["tire"] != "")
    refuse(np.flatnonzero(unknown & np.isnan(out["carcass_pressure"])), lambda i: InputError(
        "a bundled tire id, or a carcass_pressure column value for this tire",
        column=raw.column("tire").header, value=out["tire"][i]))
    refuse.check()
    frame = pd.DataFrame(out)
    frame.attrs["path"] = raw.path
    return frame
