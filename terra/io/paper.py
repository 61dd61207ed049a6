"""The paper's data (Tables 1 and 2) and the estimates for what it does not give.

Files in ``terra/data``: ``fujimoto1977_table1_tires.csv`` and
``fujimoto1977_table2_soils.csv`` hold the tables in the paper's units with a stable
``id`` per row; ``estimates.csv`` holds, with a ``source`` and ``method`` per value, the
constants the paper does not print (δ0, a1, α, p0, a2 per tire; K per soil).
Headers read ``name [unit]``; values are converted to SI on load.
"""

import hashlib
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import numpy as np
import pandas as pd

from .errors import echo
from .schema import unit_for
from .tables import split_header
from .values import factor

TABLE1 = "fujimoto1977_table1_tires.csv"
TABLE2 = "fujimoto1977_table2_soils.csv"
ESTIMATES = "estimates.csv"
SOURCE_TABLE1 = "Fujimoto (1977), Table 1"
SOURCE_TABLE2 = "Fujimoto (1977), Table 2"
SOURCE_DERIVED = "derived from Table 1"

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


@lru_cache(maxsize=None)
def bundled(kind):
    """The bundled inputs of every tire or soil in SI: ``(values, sources)``.

    ``values`` is a DataFrame indexed by id with one column per input (NaN where the
    data give none); ``sources`` holds a :class:`Value`-style ``(source, method)`` pair
    per cell (None where there is no value). Units are converted once per column.
    """
    table_name, columns, source = ((TABLE1, TIRE_INPUTS, SOURCE_TABLE1) if kind == "tire"
                                   else (TABLE2, SOIL_INPUTS, SOURCE_TABLE2))
    frame, units = _table(table_name)
    values = pd.DataFrame(index=frame.index)
    sources = pd.DataFrame(index=frame.index)
    for col, name in columns.items():
        values[name] = frame[col].to_numpy(float) * factor(units[col], unit_for(name))
        sources[name] = [(source, "")] * len(frame)
    if kind == "tire":
        rim = rim_diameters()
        values["section_height"] = 0.5 * (values["diameter"] - rim)
        sources["section_height"] = [
            (SOURCE_DERIVED, f"h = (D − rim diameter)/2, rim {r / factor('in', 'm'):g} in "
                             f"from the designation {d}")
            for r, d in zip(rim, frame["designation"])]
    est = _estimates()
    est = est[est["kind"] == kind]
    for quantity, part in est.groupby("quantity", sort=False):
        unit = part["unit"].iloc[0] if isinstance(part["unit"].iloc[0], str) else ""
        si = part["value"].to_numpy(float) * (factor(unit, unit_for(quantity)) if unit else 1.0)
        values.loc[part["id"].to_numpy(), quantity] = si
        if quantity not in sources:
            sources[quantity] = None
        for ident, src, method in zip(part["id"], part["source"], part["method"]):
            sources.at[ident, quantity] = (src, method)
    return values, sources


@lru_cache(maxsize=None)
def rim_diameters():
    """Rim diameter [m] of every Table 1 tire, in the order of :func:`tire_ids`."""
    frame = _table(TABLE1)[0]
    return np.array([rim_diameter(d) for d in frame["designation"]]) * factor("in", "m")


def rim_diameter(designation):
    """Rim diameter [in] from a tire designation: the number after the dash.

    >>> rim_diameter("14.00-24 10PR"), rim_diameter("64×31-25 12PR")
    (24.0, 25.0)
    """
    match = re.match(r"^[^-]+-(\d+(?:\.\d+)?)\b", str(designation).strip())
    if not match:
        raise ValueError(f"designation = {designation!r} names no rim diameter; allowed: "
                         "'<section>-<rim in inches> …', e.g. 14.00-24 10PR")
    return float(match.group(1))


def _values(kind, ident):
    values, sources = bundled(kind)
    known = list(values.index)
    if ident not in known:
        raise ValueError(f"{kind} = {echo(ident)!r} is not a bundled {kind} id; allowed: "
                         + ", ".join(known))
    out = {}
    for name in values.columns:
        v = values.at[ident, name]
        if not np.isnan(v):
            src, method = sources.at[ident, name]
            out[name] = Value(float(v), src, method)
    return out


def tire_values(ident):
    """{input name: :class:`Value`} for a Table 1 tire, estimates included."""
    return _values("tire", ident)


def soil_values(ident):
    """{input name: :class:`Value`} for a Table 2 soil, estimates included."""
    return _values("soil", ident)


def tire_label(ident):
    """``14.00-24 10PR FG (Bridgestone)`` for a Table 1 id; any other id as written.

    A label names a report; an id that is not bundled is the input layer's to refuse.
    """
    frame = _table(TABLE1)[0]
    if ident not in frame.index:
        return str(ident)
    row = frame.loc[ident]
    return f"{row['designation']} {row['tread']} ({row['maker']})"


def soil_label(ident):
    """``volcanic clay, w = 98.2 %`` for a Table 2 id; any other id as written."""
    frame = _table(TABLE2)[0]
    if ident not in frame.index:
        return str(ident)
    row = frame.loc[ident]
    return f"{row['soil']}, w = {row['water_content']:g} %"


@lru_cache(maxsize=None)
def section_height_ratios():
    """(lowest, highest) h/b of Table 1's tires, h derived as (D − rim diameter)/2."""
    values = bundled("tire")[0]
    ratio = (values["section_height"] / values["width"]).to_numpy()
    return float(ratio.min()), float(ratio.max())


def data_fingerprint():
    """sha256 over the bundled data files, for caches that depend on them."""
    digest = hashlib.sha256()
    for name in (TABLE1, TABLE2, ESTIMATES):
        digest.update(resources.files("terra.data").joinpath(name).read_bytes())
    return digest.hexdigest()
