"""The paper's data (Tables 1 and 2) and the estimates for what it does not give.

Files in ``terra/data``: ``fujimoto1977_table1_tires.csv`` and
``fujimoto1977_table2_soils.csv`` hold the tables in the paper's units with a stable
``id`` per row; ``estimates.csv`` holds, with a ``source`` and ``method`` per value, the
constants the paper does not print (δ0, a1, α, p0, a2 per tire; K per soil).
Headers read ``name [unit]``; values are converted to SI on load.
"""

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import pandas as pd

from ..units import ureg

TABLE1 = "fujimoto1977_table1_tires.csv"
TABLE2 = "fujimoto1977_table2_soils.csv"
ESTIMATES = "estimates.csv"
SOURCE_TABLE1 = "Fujimoto (1977), Table 1"
SOURCE_TABLE2 = "Fujimoto (1977), Table 2"

#: Columns of the tables that are model inputs: table column → input name.
TIRE_INPUTS = {"diameter": "diameter", "width": "width",
               "inflation_pressure": "inflation_pressure", "load": "load"}
SOIL_INPUTS = {"q": "q", "adhesion": "adhesion", "friction_angle": "friction_angle",
               "cone_index": "cone_index"}


@dataclass(frozen=True)
class Value:
    """One input value in SI base units, with where it came from."""

    value: float
    source: str          #: e.g. "Fujimoto (1977), Table 1", "estimate", "assumption", "user"
    method: str = ""     #: how an estimate or assumption was made


def split_header(header):
    """``"diameter [mm]"`` → ``("diameter", "mm")``; ``[-]`` or no brackets → ``""``."""
    name, _, rest = header.partition("[")
    unit = rest.rstrip().rstrip("]").strip() if rest else ""
    return name.strip(), "" if unit == "-" else unit


def to_si(value, unit):
    """A number in ``unit`` as a float in SI base units (angles in radians)."""
    if not unit:
        return float(value)
    return float(ureg.Quantity(float(value), unit).to_base_units().magnitude)


def _read(name):
    with resources.files("terra.data").joinpath(name).open(encoding="utf-8") as f:
        return pd.read_csv(f, dtype={"id": str})


@lru_cache(maxsize=None)
def _table(name):
    frame = _read(name).set_index("id")
    units = dict(split_header(h) for h in frame.columns)
    frame.columns = [split_header(h)[0] for h in frame.columns]
    return frame, units


def table1():
    """Table 1 as printed (paper units in ``attrs["units"]``), indexed by tire id."""
    frame, units = _table(TABLE1)
    frame = frame.copy()
    frame.attrs["units"] = units
    return frame


def table2():
    """Table 2 as printed (paper units in ``attrs["units"]``), indexed by soil id."""
    frame, units = _table(TABLE2)
    frame = frame.copy()
    frame.attrs["units"] = units
    return frame


@lru_cache(maxsize=None)
def _estimates():
    return _read(ESTIMATES)


def estimates():
    """The estimated and assumed constants, one row per (kind, id, quantity)."""
    return _estimates().copy()


def tire_ids():
    return list(_table(TABLE1)[0].index)


def soil_ids():
    return list(_table(TABLE2)[0].index)


def _check_id(kind, ident, known):
    if ident not in known:
        raise ValueError(f"{kind} = {ident!r} is not a bundled {kind} id; allowed: "
                         + ", ".join(known))


def _values(kind, ident, table_name, columns, source):
    frame, units = _table(table_name)
    _check_id(kind, ident, list(frame.index))
    row = frame.loc[ident]
    out = {name: Value(to_si(row[col], units[col]), source) for col, name in columns.items()}
    est = _estimates()
    for rec in est[(est["kind"] == kind) & (est["id"] == ident)].itertuples():
        unit = rec.unit if isinstance(rec.unit, str) else ""
        out[rec.quantity] = Value(to_si(rec.value, unit), rec.source, rec.method)
    return out


def tire_values(ident):
    """{input name: :class:`Value`} for a Table 1 tire, estimates included."""
    return _values("tire", ident, TABLE1, TIRE_INPUTS, SOURCE_TABLE1)


def soil_values(ident):
    """{input name: :class:`Value`} for a Table 2 soil, estimates included."""
    return _values("soil", ident, TABLE2, SOIL_INPUTS, SOURCE_TABLE2)


def tire_label(ident):
    row = _table(TABLE1)[0].loc[ident]
    return f"{row['designation']} {row['tread']} ({row['maker']})"


def soil_label(ident):
    row = _table(TABLE2)[0].loc[ident]
    return f"{row['soil']}, w = {row['water_content']:g} %"


def data_fingerprint():
    """sha256 over the bundled data files, for caches that depend on them."""
    digest = hashlib.sha256()
    for name in (TABLE1, TABLE2, ESTIMATES):
        digest.update(resources.files("terra.data").joinpath(name).read_bytes())
    return digest.hexdigest()
