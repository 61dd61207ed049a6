"""The schema of every input terra reads: name, units, symbol, owner and domain.

One table serves every file terra reads (cases, measured data, load–deflection data)
and every notebook parameter. The model's domain is :data:`terra.model.DOMAIN`; each
field names its entry there.

>>> FIELDS["load"].si, FIELDS["load"].paper, FIELDS["load"].owner
('N', 'kgf', 'operation')
>>> FIELDS["q"].domain
(0.0, False, inf, False)
>>> unit_for("deflection_coefficient", alpha=0.93, system="paper")
'cm*(kgf/cm**2)**0.93/kgf'
>>> sorted(TABLES["deflection"].required)
['deflection', 'inflation_pressure', 'load', 'source', 'tire']
"""

from dataclasses import dataclass

from ..model import DOMAIN


@dataclass(frozen=True)
class Field:
    """One input or column.

    ``kind`` is ``"quantity"`` (a number, with a unit unless ``si`` is empty), ``"text"``
    (a name the model uses: ids, the law) or ``"label"`` (carried through, not used).
    Units with ``alpha`` take the row's α (``deflection_exponent``) as the exponent.
    """

    name: str
    si: str
    paper: str
    symbol: str
    description: str
    owner: str                  #: tire, soil, operation, model, measured or label
    kind: str = "quantity"
    model_name: str = None      #: key of terra.model.DOMAIN when it differs from name

    @property
    def domain(self):
        """(low, low included, high, high included) in SI, or None."""
        entry = DOMAIN.get(self.model_name or self.name)
        return entry[:4] if entry else None

    @property
    def dimensional(self):
        """True when a bare number is ambiguous: the value needs a unit (angles do)."""
        return self.kind == "quantity" and bool(self.si)


def _q(name, si, paper, symbol, description, owner, model_name=None):
    return Field(name, si, paper, symbol, description, owner, "quantity", model_name)


_FIELDS = [
    _q("diameter", "m", "cm", "D", "undeformed tire diameter", "tire"),
    _q("width", "m", "cm", "b", "tire section width", "tire"),
    _q("inflation_pressure", "Pa", "kgf/cm**2", "pi", "inflation pressure", "tire"),
    _q("carcass_pressure", "Pa", "kgf/cm**2", "p0",
       "carcass stiffness as an equivalent inflation pressure", "tire"),
    _q("load", "N", "kgf", "W", "vertical wheel load", "operation"),
    _q("slip", "", "", "s", "slip, 0 towed to 1 spinning in place", "operation"),
    _q("q", "Pa", "kgf/cm**2", "q", "radial stress on the contact", "soil", "radial_stress"),
    _q("cone_index", "Pa", "kgf/cm**2", "CI", "cone index (gives q through eq. 31)", "soil",
       "radial_stress"),
    _q("adhesion", "Pa", "kgf/cm**2", "c′", "soil–rubber adhesion", "soil"),
    _q("friction_angle", "rad", "deg", "φ′", "soil–rubber friction angle", "soil"),
    _q("shear_modulus", "m", "cm", "K", "shear deformation modulus", "soil"),
    _q("deflection", "m", "cm", "δ", "deflection on rigid ground at this load and pressure",
       "tire"),
    _q("rigid_rolling_resistance_coefficient", "", "", "R0/W",
       "rolling-resistance coefficient on rigid ground", "tire"),
    _q("deflection_offset", "m", "cm", "δ0", "deflection at zero load, eq. 12", "tire"),
    _q("deflection_coefficient", "m*Pa**alpha/N", "cm*(kgf/cm**2)**alpha/kgf", "a1",
       "deflection coefficient, eq. 13", "tire"),
    _q("deflection_exponent", "", "", "α", "pressure exponent of the deflection, eq. 13",
       "tire"),
    _q("hysteresis", "1/m", "1/cm", "a2", "hysteresis constant, eq. 15", "tire"),
    _q("section_height", "m", "cm", "h",
       "tire section height (used by the cone-index cross-check models only)", "tire"),
    _q("k", "", "", "k", "exponent of the law g(x), eqs. 17 and 29", "model"),
    _q("required_pull", "N", "kgf", "P_req", "drawbar load the tire must pull (mobility)",
       "operation"),
    _q("maximum_slip", "", "", "s_max", "largest slip at which the tire counts as moving "
       "itself (mobility)", "operation"),
    _q("maximum_sinkage", "m", "cm", "z_max", "largest admissible rut depth, e.g. the "
       "ground clearance (mobility)", "operation"),
    Field("tire", "", "", "", "a bundled Table 1 tire id", "tire", "text"),
    Field("soil", "", "", "", "a bundled Table 2 soil id", "soil", "text"),
    Field("law", "", "", "g", "law g(x) of eqs. 17 and 29", "model", "text"),
    Field("case", "", "", "", "a label for the case, carried through", "label", "label"),
    # a machine file (terra/io/machine.py): its axles and what the machine must do
    Field("name", "", "", "", "the machine's name", "machine", "label"),
    _q("wheels", "", "", "n", "wheels on the axle", "machine"),
    _q("axle_load", "N", "kgf", "W_axle", "vertical load on the axle, all its wheels", "machine",
       "load"),
    Field("driven", "", "", "", "whether the axle is driven: true or false", "machine", "text"),
    _q("grade", "percent", "%", "g", "grade the machine climbs, rise over run in percent",
       "machine"),
    _q("pressure_range_low", "Pa", "kgf/cm**2", "pi low", "lowest inflation pressure the "
       "operator may set (central tire inflation)", "machine", "inflation_pressure"),
    _q("pressure_range_high", "Pa", "kgf/cm**2", "pi high", "highest inflation pressure the "
       "operator may set (central tire inflation)", "machine", "inflation_pressure"),
    _q("maximum_deflection_ratio", "", "", "δ/h max", "largest admissible tire deflection on "
       "rigid ground over the section height", "machine"),
    # measured quantities (measured-data files)
    _q("sinkage", "m", "cm", "z′0", "measured rut depth of the towed wheel", "measured"),
    _q("rolling_resistance", "N", "kgf", "R′", "measured rolling resistance, towed",
       "measured"),
    Field("max_drawbar_pull", "N", "kgf", "P′", "measured drawbar pull at 100 % slip",
          "measured"),
    Field("max_torque", "N*m", "kgf*m", "T′", "measured driving torque at 100 % slip",
          "measured"),
    Field("test_id", "", "", "", "unique label of the test", "label", "label"),
    Field("source", "", "", "", "who measured it, or the figure it was digitised from",
          "label", "label"),
    Field("notes", "", "", "", "free text, kept but not used", "label", "label"),
    # a tire catalogue in Table 1's columns (terra/io/catalogue.py): descriptive columns
    Field("id", "", "", "", "the tire's name (a Table 1 id takes its bundled estimates)",
          "catalogue", "label"),
    Field("designation", "", "", "", "size and ply rating, e.g. 23.5-25 12PR (gives the rim "
          "diameter)", "catalogue", "label"),
    Field("d_over_b", "", "", "D/b", "diameter over width, kept but not used", "catalogue",
          "label"),
    Field("tread", "", "", "", "tread pattern, kept but not used", "catalogue", "label"),
    Field("maker", "", "", "", "the tire's maker, kept but not used", "catalogue", "label"),
    # a site file of points (terra/io/site.py): where each point is and what its soil is
    Field("point", "", "", "", "a label for the site's point, carried through", "site",
          "label"),
    _q("x", "m", "m", "x", "easting of the point", "site"),
    _q("y", "m", "m", "y", "northing of the point", "site"),
    _q("lat", "rad", "deg", "lat", "latitude of the point (a bare number: degrees)", "site"),
    _q("lon", "rad", "deg", "lon", "longitude of the point (a bare number: degrees)", "site"),
    Field("soil_type", "", "", "", "a soil type of Table 2, with water_content", "site",
          "text"),
    _q("water_content", "percent", "%", "w", "water content (a bare number: percent), from "
       "which c′ and φ′ are interpolated within the soil type", "site"),
]
#: Inputs whose uncertainty range a case may set with ``<name>_low`` and ``<name>_high``.
RANGED = ("shear_modulus", "carcass_pressure", "k", "rigid_rolling_resistance_coefficient",
          "deflection", "q")
_BY_NAME = {f.name: f for f in _FIELDS}
for _name in RANGED:
    _base = _BY_NAME[_name]
    for _end, _word in (("low", "lowest"), ("high", "highest")):
        _FIELDS.append(Field(f"{_name}_{_end}", _base.si, _base.paper, f"{_base.symbol} {_end}",
                             f"{_word} value of {_base.description} for the uncertainty "
                             "analysis (uniform between low and high)", "uncertainty",
                             model_name=_base.model_name or _name))
FIELDS = {f.name: f for f in _FIELDS}

#: Model inputs a case may give (quantities), in the order outputs list them.
INPUTS = tuple(f.name for f in _FIELDS if f.kind == "quantity"
               and f.owner not in ("measured", "machine", "site"))
#: The ``<name>_low``/``<name>_high`` pairs, by input.
RANGE_BOUNDS = {name: (f"{name}_low", f"{name}_high") for name in RANGED}
#: What a tire must do to count as moving: inputs of ``terra predict --mobility`` only.
MOBILITY_INPUTS = ("required_pull", "maximum_slip", "maximum_sinkage")
#: Text inputs the model uses.
TEXT_INPUTS = ("tire", "soil", "law")
#: Quantities measured in a test (Figs. 25–32): sinkage and R′ towed, P′ and T′ at s = 1.
MEASURED = ("sinkage", "rolling_resistance", "max_drawbar_pull", "max_torque")
#: Measured quantities whose measured value cannot be negative.
NON_NEGATIVE = ("sinkage", "rolling_resistance", "max_torque")


@dataclass(frozen=True)
class TableKind:
    """One kind of file: which columns it may have, which it needs, its XLSX sheet."""

    name: str
    allowed: tuple
    required: tuple = ()
    sheet: str = ""
    hint: dict = None          #: column name → why it is not allowed here
    only_sheet: bool = True    #: an XLSX workbook's only sheet serves when none is named so


TABLES = {
    "cases": TableKind("cases", INPUTS + TEXT_INPUTS + ("case",), sheet="cases"),
    "measured": TableKind(
        "measured", tuple(n for n in INPUTS if n not in ("slip",) + MOBILITY_INPUTS)
        + TEXT_INPUTS + MEASURED
        + ("test_id", "source", "notes"), ("test_id", "source"), sheet="measured",
        hint={"slip": "terra predicts the towed wheel (s = 0) and 100 % slip itself"}),
    "deflection": TableKind(
        "deflection", ("test_id", "tire", "load", "inflation_pressure", "deflection",
                       "carcass_pressure", "source", "notes"),
        ("tire", "load", "inflation_pressure", "deflection", "source"), sheet="deflection"),
    # one row per axle; the machine's own fields in the first row (terra/io/machine.py)
    "machine": TableKind(
        "machine", tuple(f.name for f in _FIELDS if f.owner == "machine")
        + ("required_pull", "maximum_slip", "tire", "inflation_pressure", "load")
        + tuple(f.name for f in _FIELDS if f.owner == "tire" and f.kind == "quantity"
                and f.name != "inflation_pressure")
        + tuple(f"{n}_{end}" for n in RANGED if FIELDS[n].owner == "tire"
                for end in ("low", "high")), sheet="machine", only_sheet=False),
    # one candidate tire per row, in Table 1's columns (terra/io/catalogue.py)
    "catalogue": TableKind(
        "catalogue", ("id", "tire", "designation", "d_over_b", "tread", "maker", "load",
                      "inflation_pressure")
        + tuple(f.name for f in _FIELDS if f.owner == "tire" and f.kind == "quantity"
                and f.name != "inflation_pressure")
        + tuple(f"{n}_{end}" for n in RANGED if FIELDS[n].owner == "tire"
                for end in ("low", "high")), sheet="tires"),
    # one point per row (terra/io/site.py)
    "site": TableKind(
        "site", tuple(f.name for f in _FIELDS if f.owner == "site") + ("source", "notes")
        + tuple(f.name for f in _FIELDS if f.owner == "soil")
        + tuple(f"{n}_{end}" for n in RANGED if FIELDS[n].owner == "soil"
                for end in ("low", "high")), sheet="site"),
}


def unit_for(name, alpha=1.0, system="si"):
    """The unit of a field in SI or the paper's system, with α substituted."""
    spec = FIELDS[name]
    unit = spec.si if system == "si" else spec.paper
    if float(alpha) == 1.0:
        return unit.replace("**alpha", "")
    return unit.replace("alpha", f"{float(alpha):g}")
