"""Overrides files: values that replace bundled estimates, per tire, per soil or for all.

Written by ``terra calibrate`` and read by ``terra reports --overrides``::

    # terra calibration overrides
    all:
      k: 1.42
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

A case's own value wins over an override for its tire or soil, which wins over ``all``,
which wins over the bundled data. ``eq31`` replaces eq. 31 where q comes from CI.

>>> data = {"all": {"k": 1.4}, "soil": {"sandy-loam-w6.9": {"shear_modulus": "2 cm"}}}
>>> check_overrides(data)
>>> [(scope, ident, {n: round(v, 4) for n, v in values.items()})
...  for scope, ident, values in override_values(data)]
[('all', '', {'k': 1.4}), ('soil', 'sandy-loam-w6.9', {'shear_modulus': 0.02})]
"""

from pathlib import Path

import yaml

from ..equations.cone_index import PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE
from . import paper
from .errors import InputError
from .schema import INPUTS
from .values import to_si

SECTIONS = ("all", "soil", "tire", "eq31")
#: Inputs an overrides file may set (not the operating point of a case).
OVERRIDABLE = tuple(n for n in INPUTS if n not in ("slip", "load", "inflation_pressure"))


class OverridesError(InputError):
    """An overrides file or mapping that cannot be used; names the entry at fault."""


def load_overrides(path):
    """Read and check an overrides YAML file; returns the mapping."""
    path = Path(path)
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise OverridesError(".yaml or .yml", path=str(path),
                             problem=f"an overrides file is YAML, not {path.suffix or 'no suffix'}")
    if not path.is_file():
        raise OverridesError("an existing overrides file", path=str(path),
                             problem="no such file")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except (yaml.YAMLError, UnicodeDecodeError):
        raise OverridesError("a YAML mapping with sections " + ", ".join(SECTIONS),
                             path=str(path), problem="not valid YAML") from None
    try:
        check_overrides(data)
    except InputError as err:
        raise err.at(path=str(path)) from None
    return data


def check_overrides(data):
    """Raise :class:`OverridesError` naming the first bad entry of an overrides mapping."""
    list(override_values(data))
    if data.get("eq31") is not None:
        eq31_coefficients(data["eq31"])


def override_values(data):
    """Yield ``(scope, id, {input: SI value})`` for ``all`` then each tire and soil entry."""
    if not isinstance(data, dict):
        raise OverridesError("a mapping with sections " + ", ".join(SECTIONS),
                             column="overrides", value=data)
    for section in data:
        if section not in SECTIONS:
            raise OverridesError(", ".join(SECTIONS), column="section", value=section)
    yield "all", "", _entry("all", data.get("all") or {})
    known = {"soil": paper.soil_ids(), "tire": paper.tire_ids()}
    for scope in ("tire", "soil"):
        section = data.get(scope) or {}
        if not isinstance(section, dict):
            raise OverridesError(f"a mapping of {scope} id to values", column=scope,
                                 value=section)
        for ident, entry in section.items():
            if str(ident) not in known[scope]:
                raise OverridesError("a bundled id: " + ", ".join(known[scope]),
                                     column=scope, value=str(ident))
            yield scope, str(ident), _entry(f"{scope}.{ident}", entry)


def _entry(where, entry):
    if not isinstance(entry, dict):
        raise OverridesError("a mapping of input name to value", column=where, value=entry)
    alpha = 1.0
    if "deflection_exponent" in entry:
        alpha = to_si("deflection_exponent", entry["deflection_exponent"],
                      column=f"{where}.deflection_exponent")
    elif "deflection_coefficient" in entry:
        raise OverridesError("deflection_exponent beside it (a1's unit carries α)",
                             column=f"{where}.deflection_coefficient",
                             problem="deflection_coefficient without deflection_exponent")
    out = {}
    for name, value in entry.items():
        if name not in OVERRIDABLE:
            raise OverridesError(", ".join(OVERRIDABLE), column=f"{where}.{name}",
                                 problem=f"{name!r} is not an input an override may set")
        out[name] = to_si(name, value, alpha=alpha, column=f"{where}.{name}")
    return out


def eq31_coefficients(eq31):
    """(slope [-], intercept [Pa]) of eq. 31 from an ``eq31`` entry."""
    if not isinstance(eq31, dict) or set(eq31) - {"slope", "intercept"}:
        raise OverridesError("a mapping with 'slope' and 'intercept'", column="eq31",
                             value=eq31)
    slope = to_si("k", eq31.get("slope", PAPER_SLOPE), column="eq31.slope")
    intercept = to_si("q", eq31.get("intercept", f"{PAPER_INTERCEPT_KGF_CM2} kgf/cm**2"),
                      column="eq31.intercept")
    return slope, intercept


def flat_overrides(data, tire=None, soil=None):
    """The overrides that apply to one tire and soil, as {input: text with unit}.

    For a notebook's ``overrides`` parameter: ``all``, then the tire's, then the soil's.
    """
    if not data:
        return {}
    out = dict(data.get("all") or {})
    if tire:
        out.update((data.get("tire") or {}).get(tire) or {})
    if soil:
        out.update((data.get("soil") or {}).get(soil) or {})
    return {n: (v if isinstance(v, str) else float(v)) for n, v in out.items()}
