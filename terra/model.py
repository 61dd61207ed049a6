"""One call from a tire, a soil, a load and a slip to the whole Fujimoto (1977) result.

This layer wires the equation modules together and names each result's state; it holds
no equation of its own.
"""

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from .equations import elastic_tire, hard_ground, soil as soil_strength
from .equations.elastic_tire import DEFAULT_EXPONENT, DEFAULT_LAW, LAWS

#: The named states of a result, in the order a reader meets them.
STATES = ("rigid", "elastic", "firm", "immobilised")
STATE_MEANING = {
    "rigid": "p0 + pi ≥ q: the tire does not deform and acts as a rigid wheel (eqs. 7–11)",
    "elastic": "p0 + pi < q: tire and soil both deform; rigid wheel of radius r′ (eqs. 17–30)",
    "firm": "load ≤ 2 r b q sin θ2: no rut forms, the tire deforms as on rigid ground",
    "immobilised": "load > the soil's capacity with the entry point at axle level: no equilibrium",
}


@dataclass(frozen=True)
class Tire:
    """A pneumatic tire. SI base units; arrays broadcast against each other.

    Its behaviour on rigid ground is given either by the constants of eqs. 12–16
    (δ0, a1, α and a2) or directly by ``deflection`` and
    ``rigid_rolling_resistance_coefficient`` at the load and pressure in use; a direct
    value, where given (not NaN), takes precedence over the constants.
    """

    diameter: Any                              #: D [m]
    width: Any                                 #: b [m]
    inflation_pressure: Any                    #: pi [Pa]
    carcass_pressure: Any                      #: p0 [Pa]
    deflection_offset: Any = np.nan            #: δ0 [m], eq. 12
    deflection_coefficient: Any = np.nan       #: a1 [m·Pa^α/N], eq. 13
    deflection_exponent: Any = np.nan          #: α [-], eq. 13
    hysteresis: Any = np.nan                   #: a2 [1/m], eq. 15
    deflection: Any = np.nan                   #: δ on rigid ground [m]
    rigid_rolling_resistance_coefficient: Any = np.nan  #: R0/W on rigid ground [-]


@dataclass(frozen=True)
class Soil:
    """A cohesive soil and its contact with rubber. SI base units."""

    radial_stress: Any                         #: q [Pa]
    adhesion: Any                              #: c′ [Pa]
    friction_angle: Any                        #: φ′ [rad]
    shear_modulus: Any                         #: K [m]


def _unit(unit, symbol, text):
    return field(metadata={"unit": unit, "symbol": symbol, "description": text})


@dataclass(frozen=True)
class Result:
    """Everything :func:`predict` gives for each case; ``units()`` names each field's unit."""

    state: Any = _unit("", "", "rigid, elastic, firm or immobilised (see STATE_MEANING)")
    sinkage: Any = _unit("m", "z′0", "rut depth, eq. 23 (eq. 11 when rigid)")
    rut_resistance: Any = _unit("N", "R′1", "rolling resistance from rut formation, eq. 22")
    tire_resistance: Any = _unit("N", "f′W", "rolling resistance from tire deformation")
    rolling_resistance: Any = _unit("N", "R′", "total rolling resistance, eq. 30")
    drawbar_pull: Any = _unit("N", "P′", "drawbar pull, eq. 21 (eq. 8 when rigid)")
    net_drawbar_pull: Any = _unit("N", "P′ − f′W",
                                  "pull left after the tire's own deformation resistance")
    torque: Any = _unit("N*m", "T′", "driving torque about the axle, eq. 28 (eq. 10)")
    theta0: Any = _unit("rad", "θ0", "central angle of the contact arc at O′, eq. 20")
    theta1: Any = _unit("rad", "θ1", "entry angle at the axle O")
    theta2: Any = _unit("rad", "θ2", "exit angle at the axle O, eq. 17")
    deformed_radius: Any = _unit("m", "r′", "radius of the contact arc, eq. 18")
    contact_half_angle: Any = _unit("rad", "θm", "half contact angle on rigid ground")
    deflection: Any = _unit("m", "δ", "deflection on rigid ground at this load, eq. 14")
    tire_resistance_coefficient: Any = _unit("", "f′", "eq. 29")
    stiffness_ratio: Any = _unit("", "x", "(p0 + pi)/q")
    critical_pressure: Any = _unit("Pa", "q − p0", "inflation pressure above which the tire is rigid")
    load_capacity: Any = _unit("N", "W(π/2)", "largest load carried with the entry at axle level")
    law: Any = _unit("", "g", "law g(x) used in eqs. 17 and 29")
    k: Any = _unit("", "k", "exponent of the law g(x)")

    @classmethod
    def units(cls):
        """{field name: unit string} (empty for dimensionless or text)."""
        return {f.name: f.metadata["unit"] for f in fields(cls)}

    @classmethod
    def symbols(cls):
        return {f.name: f.metadata["symbol"] for f in fields(cls)}

    @classmethod
    def descriptions(cls):
        return {f.name: f.metadata["description"] for f in fields(cls)}

    def as_dict(self):
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class Problem:
    """One input outside the model's domain."""

    field: str
    index: tuple
    value: float
    allowed: str

    def __str__(self):
        where = f"[{', '.join(map(str, self.index))}]" if self.index else ""
        return f"{self.field}{where} = {self.value!r} is not allowed; allowed: {self.allowed}"


# (lower, lower inclusive, upper, upper inclusive, unit): the model's validity table.
DOMAIN = {
    "diameter": (0.0, False, np.inf, False, "m"),
    "width": (0.0, False, np.inf, False, "m"),
    "inflation_pressure": (0.0, True, np.inf, False, "Pa"),
    "carcass_pressure": (0.0, True, np.inf, False, "Pa"),
    "load": (0.0, False, np.inf, False, "N"),
    "slip": (0.0, True, 1.0, True, ""),
    "radial_stress": (0.0, False, np.inf, False, "Pa"),
    "adhesion": (0.0, True, np.inf, False, "Pa"),
    "friction_angle": (0.0, True, 0.5 * np.pi, False, "rad"),
    "shear_modulus": (0.0, False, np.inf, False, "m"),
    "k": (0.0, False, np.inf, False, ""),
    "deflection_offset": (0.0, True, np.inf, False, "m"),
    "deflection_coefficient": (0.0, False, np.inf, False, "m*Pa**alpha/N"),
    "deflection_exponent": (0.0, False, np.inf, False, ""),
    "hysteresis": (0.0, True, np.inf, False, "1/m"),
    "deflection": (0.0, True, np.inf, False, "m"),
    "rigid_rolling_resistance_coefficient": (0.0, True, 1.0, False, ""),
    # not an input of Fujimoto's model: the cone-index cross-check models use it
    "section_height": (0.0, False, np.inf, False, "m"),
    # what a tire must do to count as moving (terra.mobility)
    "required_pull": (0.0, True, np.inf, False, "N"),
    "maximum_slip": (0.0, False, 1.0, True, ""),
    "maximum_sinkage": (0.0, False, np.inf, False, "m"),
}


def describe_domain(name):
    lo, lo_in, hi, hi_in, unit = DOMAIN[name]
    unit = f" {unit}" if unit else ""
    low = f"{'≥' if lo_in else '>'} {lo:g}{unit}"
    if np.isinf(hi):
        return low
    return f"{low} and {'≤' if hi_in else '<'} {hi:g}{unit}"


def _outside(name, values):
    lo, lo_in, hi, hi_in, _ = DOMAIN[name]
    above = values >= lo if lo_in else values > lo
    below = values <= hi if hi_in else values < hi
    return ~(above & below)


def check_inputs(tire, soil, load, slip, k=DEFAULT_EXPONENT, law=DEFAULT_LAW):
    """Every input outside the model's domain, as a list of :class:`Problem`.

    NaN in one of the tire's optional rigid-ground fields means "not given"; each case
    needs either ``deflection`` or (δ0, a1, α), and either
    ``rigid_rolling_resistance_coefficient`` or a2 with a1 and α.
    """
    problems = []
    laws = np.asarray(law)
    for index in zip(*np.nonzero(~np.isin(np.atleast_1d(laws), list(LAWS)))):
        value = np.atleast_1d(laws)[index]
        problems.append(Problem("law", index if laws.ndim else (), str(value),
                                ", ".join(map(repr, LAWS))))
    given = {f.name: getattr(tire, f.name) for f in fields(tire)}
    given.update({f.name: getattr(soil, f.name) for f in fields(soil)})
    given.update(load=load, slip=slip, k=k)
    arrays = dict(zip(given, np.broadcast_arrays(*(np.asarray(v, dtype=float)
                                                   for v in given.values()))))
    optional = {"deflection_offset", "deflection_coefficient", "deflection_exponent",
                "hysteresis", "deflection", "rigid_rolling_resistance_coefficient"}

    def report(name, mask, allowed):
        for index in zip(*np.nonzero(np.atleast_1d(mask))):
            value = np.atleast_1d(arrays[name])[index]
            problems.append(Problem(name, index if np.ndim(mask) else (), float(value), allowed))

    for name, values in arrays.items():
        bad = _outside(name, values)
        if name in optional:
            bad &= ~np.isnan(values)
        report(name, bad, describe_domain(name))
    report("inflation_pressure", arrays["inflation_pressure"] + arrays["carcass_pressure"] <= 0,
           "p0 + pi > 0")
    constants = ~np.isnan(arrays["deflection_coefficient"]) & ~np.isnan(arrays["deflection_exponent"])
    report("deflection", np.isnan(arrays["deflection"])
           & ~(constants & ~np.isnan(arrays["deflection_offset"])),
           "a value, or all of deflection_offset, deflection_coefficient, deflection_exponent")
    report("rigid_rolling_resistance_coefficient",
           np.isnan(arrays["rigid_rolling_resistance_coefficient"])
           & ~(constants & ~np.isnan(arrays["hysteresis"])),
           "a value, or all of hysteresis, deflection_coefficient, deflection_exponent")
    return problems


def rigid_ground(tire, load):
    """δ [m] and R0/W [-] on rigid ground: the direct values where given, else eqs. 14, 16.

    The input layer uses it to refuse a case whose deflection reaches the radius before
    the case is predicted.
    """
    with np.errstate(all="ignore"):
        consts = (tire.deflection_coefficient, tire.deflection_exponent, tire.carcass_pressure,
                  tire.inflation_pressure)
        deflection = np.where(np.isnan(tire.deflection),
                              hard_ground.deflection(load, tire.deflection_offset, *consts),
                              tire.deflection)
        coefficient = np.where(
            np.isnan(tire.rigid_rolling_resistance_coefficient),
            hard_ground.rolling_resistance(load, *consts, tire.hysteresis) / load,
            tire.rigid_rolling_resistance_coefficient)
    return deflection, coefficient


def predict(tire, soil, load, slip=0.0, law=DEFAULT_LAW, k=DEFAULT_EXPONENT, engine="auto"):
    """Performance of a pneumatic tire on yielding cohesive soil, Fujimoto (1977).

    Parameters
    ----------
    tire : Tire
    soil : Soil
    load : array_like
        Vertical wheel load, W [N].
    slip : array_like
        s [-], 0 (towed) to 1 (100 % slip).
    law : str or array_like of str
        g(x) of eqs. 17 and 29, a key of :data:`terra.equations.elastic_tire.LAWS`; an
        array gives each case its own law.
    k : array_like
        Exponent of the law [-].
    engine : {"auto", "numpy", "numba"}
        How the cases are computed: ``"numpy"`` evaluates the equation modules on whole
        arrays (the reference); ``"numba"`` runs one compiled kernel per case
        (``terra.equations._compiled``, the same equations and iteration, equal to
        rounding, several times faster; needs numba); ``"auto"`` (default) is numba for
        :data:`AUTO_MIN_CASES` cases or more where it can be imported, else numpy
        (below that, importing numba costs more than it saves).

    Returns
    -------
    Result
        Arrays of the broadcast shape of the inputs (scalars for scalar inputs). Where
        the state is ``immobilised`` the rut and force fields are NaN; where it is
        ``firm`` θ0 = 0, r′ = inf and the rut fields are 0.

    Raises
    ------
    ValueError
        For any input outside the model's domain, naming it (see :func:`check_inputs`).

    Examples
    --------
    The 14.00-24 10PR tire of Table 1 at pi = 1.2 kgf/cm² (p0 = 0.5 kgf/cm², δ = 7 cm and
    R0/W = 0.03 on rigid ground, given directly) under 2600 kgf on the volcanic clay of
    Table 2 with w = 98.2 %, K = 1.5 cm. pi is below the critical pressure q − p0, so the
    state is elastic; towed, P′ = −R′1 and T′ = 0.

    >>> import numpy as np
    >>> from terra.units import KGF, KGF_CM2
    >>> tire = Tire(diameter=1.326, width=0.367, inflation_pressure=1.2 * KGF_CM2,
    ...             carcass_pressure=0.5 * KGF_CM2, deflection=0.07,
    ...             rigid_rolling_resistance_coefficient=0.03)
    >>> soil = Soil(radial_stress=2.10 * KGF_CM2, adhesion=0.04 * KGF_CM2,
    ...             friction_angle=np.radians(29.0), shear_modulus=0.015)
    >>> r = predict(tire, soil, load=2600 * KGF, slip=0.0)
    >>> r.state, round(r.critical_pressure / KGF_CM2, 4)
    ('elastic', 1.6)
    >>> round(r.sinkage, 4), round(r.deformed_radius, 4)
    (0.0454, 1.2771)
    >>> round(r.rut_resistance / KGF, 1), round(r.drawbar_pull / KGF, 1), r.torque
    (349.6, -349.6, 0.0)
    >>> round(r.rolling_resistance / KGF, 1)
    370.8
    >>> spinning = predict(tire, soil, load=2600 * KGF, slip=1.0)
    >>> round(spinning.drawbar_pull / KGF, 1), round(spinning.torque / KGF, 1)
    (1049.7, 883.9)

    The paper's P′ (eq. 21) leaves out the tire's deformation resistance f′W;
    ``net_drawbar_pull`` = P′ − f′W is the pull left, −R′ when towed:

    >>> round(r.net_drawbar_pull / KGF, 1), round(spinning.net_drawbar_pull / KGF, 1)
    (-370.8, 1028.5)

    Both engines give the same result (to rounding):

    >>> reference = predict(tire, soil, load=2600 * KGF, slip=1.0, engine="numpy")
    >>> reference.state, round(reference.drawbar_pull / KGF, 1), round(reference.torque / KGF, 1)
    ('elastic', 1049.7, 883.9)
    """
    compiled = compiled_engine(engine)
    tire = Tire(*(np.asarray(getattr(tire, f.name), dtype=float) for f in fields(Tire)))
    soil = Soil(*(np.asarray(getattr(soil, f.name), dtype=float) for f in fields(Soil)))
    load, slip, k = (np.asarray(v, dtype=float) for v in (load, slip, k))
    problems = check_inputs(tire, soil, load, slip, k, law)
    if problems:
        raise ValueError(str(problems[0]) + (f" (and {len(problems) - 1} more problems)"
                                             if len(problems) > 1 else ""))
    if compiled is not None and engine == "auto":
        sizes = [np.size(getattr(tire, f.name)) for f in fields(Tire)]
        sizes += [np.size(getattr(soil, f.name)) for f in fields(Soil)]
        sizes += [np.size(v) for v in (load, slip, k, np.asarray(law))]
        if max(sizes) < AUTO_MIN_CASES:
            compiled = None
    if compiled is not None:
        return _predict_compiled(compiled, tire, soil, load, slip, law, k)
    radius = 0.5 * np.asarray(tire.diameter, dtype=float)
    q = soil.radial_stress
    tau_m = soil_strength.max_shear_stress(q, soil.adhesion, soil.friction_angle)
    deflection, rigid_coefficient = rigid_ground(tire, load)
    too_deep = ~(deflection < radius)
    if np.any(too_deep):
        raise ValueError(f"deflection = {float(np.asarray(deflection)[too_deep].flat[0]):.6g} m on rigid "
                         f"ground is not allowed; allowed: below the radius D/2 (check load, "
                         f"pressures and the deflection constants)")
    half_angle = hard_ground.contact_half_angle(deflection, radius)
    ratio = elastic_tire.stiffness_ratio(tire.carcass_pressure, tire.inflation_pressure, q)
    theta2 = elastic_tire.exit_angle(half_angle, ratio, law, k)
    f_prime = elastic_tire.tire_resistance_coefficient(rigid_coefficient, ratio, law, k)
    contact = (radius, tire.width)
    shear = (tau_m, slip, soil.shear_modulus)
    theta1, capacity = elastic_tire.entry_angle(load, theta2, *contact, q, *shear)

    stuck = np.isnan(theta1)
    state = np.select([stuck, np.asarray(ratio >= 1.0), theta1 == theta2],
                      ["immobilised", "rigid", "firm"], "elastic")
    # below the firm-ground load the soil does not yield: Coulomb's strength at σ = W/(bL)
    with np.errstate(invalid="ignore"):       # σ = inf where θ2 = 0, never firm
        tau_f = soil_strength.max_shear_stress(
            elastic_tire.firm_normal_stress(load, theta2, *contact), soil.adhesion,
            soil.friction_angle)
    values = elastic_tire.performance(theta1, theta2, *contact, q, *shear, tau_f)
    values["rolling_resistance"] = elastic_tire.rolling_resistance(
        values["rut_resistance"], f_prime, load)
    values["tire_resistance"] = elastic_tire.rolling_resistance(0.0, f_prime, load)
    values["net_drawbar_pull"] = elastic_tire.net_drawbar_pull(
        values["drawbar_pull"], f_prime, load)
    shape = state.shape
    out = dict(values, theta1=theta1,
               theta2=theta2, contact_half_angle=half_angle, deflection=deflection,
               tire_resistance_coefficient=f_prime, stiffness_ratio=ratio,
               critical_pressure=elastic_tire.critical_pressure(q, tire.carcass_pressure),
               load_capacity=capacity, k=k)
    out = {name: _shaped(value, shape) for name, value in out.items()}
    law = str(law) if np.ndim(law) == 0 else np.array(np.broadcast_to(law, shape))
    return Result(state=str(state) if not shape else state, law=law, **out)


def _shaped(value, shape):
    value = np.asarray(value, dtype=float)
    if not shape:
        return float(value)
    return value if value.shape == shape else np.array(np.broadcast_to(value, shape))


#: The engines :func:`predict` offers.
ENGINES = ("auto", "numpy", "numba")
#: Cases from which ``engine="auto"`` uses the compiled kernel: importing numba and
#: loading its cache takes about 0.4 s, which numpy's path spends on ~600,000 cases.
AUTO_MIN_CASES = 1_000_000
_compiled_module = []           # [module] once imported, [None] once found missing


def compiled_engine(engine):
    """The compiled module for ``engine``, or None for the numpy path."""
    if engine not in ENGINES:
        raise ValueError(f"engine = {engine!r} is not known; allowed: "
                         + ", ".join(map(repr, ENGINES)))
    if engine == "numpy":
        return None
    if not _compiled_module:
        try:                    # lazy: numba's import costs about 0.4 s, and it is optional
            from .equations import _compiled
        except ImportError:
            _compiled = None
        _compiled_module.append(_compiled)
    if _compiled_module[0] is None and engine == "numba":
        raise ImportError("engine='numba' needs the numba package; install it, or use "
                          "engine='numpy'")
    return _compiled_module[0]


def _predict_compiled(compiled, tire, soil, load, slip, law, k):
    """predict's cases through the compiled kernel (inputs already checked)."""
    given = dict({f.name: getattr(tire, f.name) for f in fields(Tire)},
                 **{f.name: getattr(soil, f.name) for f in fields(Soil)},
                 load=load, slip=slip, k=k)
    inputs = [given[name] for name in compiled.INPUTS]
    names = np.asarray(law)
    shape = np.broadcast_shapes(names.shape, *(np.shape(v) for v in inputs))
    codes = np.zeros(names.shape, dtype=np.int64)
    for code, name in enumerate(LAWS):
        if code:
            codes[names == name] = code
    inputs = [v if v.size == 1 or v.shape == shape else np.broadcast_to(v, shape)
              for v in inputs]
    if codes.size != 1 and codes.shape != shape:
        codes = np.broadcast_to(codes, shape)
    values, codes, state = compiled.evaluate(shape, inputs, codes)
    refused = codes == compiled.TOO_DEEP
    if refused.any():
        deflection = values[compiled.FIELDS.index("deflection")][refused][0]
        raise ValueError(f"deflection = {float(deflection):.6g} m on rigid "
                         f"ground is not allowed; allowed: below the radius D/2 (check load, "
                         f"pressures and the deflection constants)")
    state = state.reshape(shape)
    out = {name: values[j].reshape(shape) if shape else float(values[j, 0])
           for j, name in enumerate(compiled.FIELDS)}
    law = str(law) if np.ndim(law) == 0 else np.array(np.broadcast_to(law, shape))
    return Result(state=str(state) if not shape else state, law=law, **out)
