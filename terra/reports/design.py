"""What a design report computes: one case, towed and at 100 % slip, and its sweeps.

Every number comes from :func:`terra.predict` through the input layer
(:mod:`terra.io.cases`); the wording lives in :mod:`terra.reports.text` and the figures
in :mod:`terra.reports.plots`.

>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
...                       inflation_pressure="1.2 kgf/cm**2"))
>>> d.towed.state, round(d.towed.sinkage * 100, 2), round(d.spinning.drawbar_pull / KGF)
('elastic', 4.54, 1049)
"""

from dataclasses import dataclass, fields, replace

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from .. import crosscheck, uncertainty
from ..equations.elastic_tire import firm_load
from ..io import cases
from ..io.errors import InputError
from ..io.parameters import check_slip_range
from ..mobility import tractive_efficiency
from ..model import Result, predict, rigid_ground
from ..units import KGF  # noqa: F401 (the doctests)


@dataclass(frozen=True)
class Design:
    """One tire on one soil: the resolved inputs and the towed and 100 %-slip results."""

    inputs: dict          #: {name: terra.io.paper.Value}, SI
    table: object         #: the one-row terra.io.cases.CaseTable it was resolved from
    arguments: tuple      #: (Tire, Soil, load, slip, law, k) of terra.predict, scalars
    towed: Result         #: at s = 0 (rut depth, rolling resistance)
    spinning: Result      #: at s = 1 (maximum drawbar pull and torque)
    at_slip: Result       #: at the case's own slip

    @property
    def law(self):
        return self.inputs["law"].method

    def value(self, name):
        return self.inputs[name].value


def build_case(tire=None, soil=None, load=None, inflation_pressure=None, inputs=None,
               overrides=None, law=None, k=None, required_pull=None, maximum_slip=None,
               maximum_sinkage=None):
    """A case from a report's parameters: ids, then overrides, then explicit inputs.

    Values are strings with units (``"3000 kgf"``) or pint Quantities; plain numbers only
    for dimensionless inputs (slip, k, maximum_slip, ...). ``required_pull``,
    ``maximum_slip`` and ``maximum_sinkage`` are what the tire must do to count as moving
    (terra.mobility); None leaves their defaults.
    """
    case = {"tire": tire, "soil": soil}
    for group, values in (("overrides", overrides or {}), ("inputs", inputs or {})):
        if not isinstance(values, dict):
            raise InputError("a dict of input names to values with units", column=group,
                             value=values)
        case.update(values)
    for name, value in (("load", load), ("inflation_pressure", inflation_pressure),
                        ("law", law), ("k", k), ("required_pull", required_pull),
                        ("maximum_slip", maximum_slip), ("maximum_sinkage", maximum_sinkage)):
        if value is not None:
            case[name] = value
    return {n: v for n, v in case.items() if v is not None}


def design(case):
    """Resolve a case (see :mod:`terra.io.cases`); predict it towed, at 100 % slip and at its slip.

    Raises :class:`terra.io.errors.InputError` with one clear line for bad input.
    """
    table = cases.resolve_case(case)
    arguments = cases.case_arguments(table)
    return Design(cases.case_values(table), table, arguments, _predict(arguments, slip=0.0),
                  _predict(arguments, slip=1.0), _predict(arguments))


def _predict(arguments, **si_values):
    """predict() with some inputs replaced by SI values or arrays."""
    return predict(*cases.replaced(arguments, **si_values))


def _flattened(arguments, shape):
    """Every argument broadcast to ``shape`` and flattened: m cases of 1-D arrays."""
    tire, soil, load, slip, law, k = arguments
    flat = lambda value: np.broadcast_to(np.asarray(value, dtype=float), shape).ravel()  # noqa: E731
    size = int(np.prod(shape))
    return (replace(tire, **{f.name: flat(getattr(tire, f.name)) for f in fields(tire)}),
            replace(soil, **{f.name: flat(getattr(soil, f.name)) for f in fields(soil)}),
            flat(load), flat(slip), np.full(size, law, dtype=object), flat(k))


def slip_sweep(d, slip_range=(0.0, 1.0), n=51):
    """P′, P′ − f′W, T′, z′0 and the tractive efficiency (terra.mobility) over a slip
    range, 0–1 by default (DataFrame in SI, index slip [-])."""
    lo, hi = check_slip_range(slip_range)
    slip = np.linspace(lo, hi, n)
    r = _predict(d.arguments, slip=slip)
    return pd.DataFrame({"drawbar_pull": r.drawbar_pull,
                         "net_drawbar_pull": r.net_drawbar_pull, "torque": r.torque,
                         "sinkage": r.sinkage, "state": r.state,
                         "tractive_efficiency": tractive_efficiency(r, slip, d.value("diameter"))},
                        index=pd.Index(slip, name="slip"))


def pressure_grid(d, n=121, low=None, high=None):
    """The inflation pressures [Pa] of a report's pressure curve (:func:`pressure_sweep`).

    From a tenth of the critical pressure q − p0 (or of the tire's own pressure, the
    smaller of the two) to 1.5 times the larger of the two, so both regimes show.
    """
    critical = d.towed.critical_pressure
    own = d.value("inflation_pressure")
    top = max(critical, own)
    if low is None:
        low = 0.1 * (min(own, critical) if critical > 0 else own)
    high = 1.5 * top if high is None else high
    return np.linspace(max(low, 1.0), high, n)


def pressure_sweep(d, n=121, low=None, high=None):
    """Towed R′1, f′W and R′ against inflation pressure (DataFrame in SI, index pi [Pa]).

    Over :func:`pressure_grid`: from a tenth of the critical pressure q − p0 (or of the
    tire's own pressure) to 1.5 times the larger of the two, so both regimes show.
    """
    pressure = pressure_grid(d, n, low, high)
    _require_constants(d)
    r = _predict(d.arguments, inflation_pressure=pressure, slip=0.0)
    return pd.DataFrame({"rut_resistance": r.rut_resistance, "tire_resistance": r.tire_resistance,
                         "rolling_resistance": r.rolling_resistance, "sinkage": r.sinkage,
                         "state": r.state}, index=pd.Index(pressure, name="inflation_pressure"))


def _require_constants(d):
    """Direct rigid-ground values hold at one load and pressure only: refuse to sweep them."""
    direct = [n for n in ("deflection", "rigid_rolling_resistance_coefficient") if n in d.inputs]
    if direct:
        raise ValueError(f"{', '.join(direct)} given directly hold at one load and pressure; "
                         "a sweep needs the constants of eqs. 12–16 (deflection_offset, "
                         "deflection_coefficient, deflection_exponent, hysteresis)")


def least_resistance_pressure(d):
    """Inflation pressure of least towed R′ [Pa] within the sweep's range, and that R′ [N].

    None, None where the direct rigid-ground values prevent a pressure sweep or the soil
    cannot carry the tire anywhere in the range.
    """
    try:
        sweep = pressure_sweep(d)
    except ValueError:
        return None, None
    finite = sweep["rolling_resistance"].dropna()
    if finite.empty:
        return None, None
    i = int(np.argmin(finite.values))
    grid = finite.index.values
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]

    def resistance(p):
        value = _predict(d.arguments, inflation_pressure=p, slip=0.0).rolling_resistance
        return value if np.isfinite(value) else np.inf

    if hi > lo:
        best = minimize_scalar(resistance, bounds=(lo, hi), method="bounded",
                               options={"xatol": 1e-6 * hi})
        return float(best.x), float(best.fun)
    return float(grid[i]), float(finite.values[i])


def load_sweep(d, n=61):
    """Towed sinkage and rolling resistance against load, up to 1.5× the case's load."""
    load = np.linspace(0.05, 1.5, n) * d.value("load")
    _require_constants(d)
    r = _predict(d.arguments, load=load, slip=0.0)
    return pd.DataFrame({"sinkage": r.sinkage, "rolling_resistance": r.rolling_resistance,
                         "state": r.state}, index=pd.Index(load, name="load"))


def firm_limit(d):
    """The towed load below which no rut forms, 2 r b q sin θ2 [N]."""
    return float(firm_load(d.towed.theta2, 0.5 * d.value("diameter"), d.value("width"),
                           d.value("q")))


def _carried(d, slip, **si_values):
    """Whether the soil carries the tire (state not immobilised) with inputs replaced.

    One array input in ``si_values`` (a load or an inflation pressure, SI) gives one
    answer per value. Values at which the deflection on rigid ground would reach the
    radius are outside the model and count as not carried.
    """
    (name, values), = si_values.items()
    values = np.atleast_1d(np.asarray(values, dtype=float))
    tire, soil, load, *_ = cases.replaced(d.arguments, slip=slip, **{name: values})
    deflection, _ = rigid_ground(tire, load)
    inside = np.broadcast_to(np.asarray(deflection) < 0.5 * d.value("diameter"), values.shape)
    out = np.zeros(values.shape, dtype=bool)
    if inside.any():
        r = _predict(d.arguments, slip=slip, **{name: values[inside]})
        out[inside] = np.atleast_1d(r.state) != "immobilised"
    return out


def _edge(d, slip, name, carried, lost, rtol):
    """Bisect between a value of ``name`` the soil carries and one it does not [SI]."""
    while abs(lost - carried) > rtol * max(abs(carried), abs(lost)):
        middle = 0.5 * (carried + lost)
        if _carried(d, slip, **{name: middle})[0]:
            carried = middle
        else:
            lost = middle
    return carried


#: Relative tolerance of the loads and pressures found by bisection (:func:`max_load`,
#: :func:`carrying_pressures`); the value returned is always one the soil carries.
MOBILITY_RTOL = 1e-6


def max_load(d, slip=0.0, rtol=MOBILITY_RTOL, n=200):
    """The largest load [N] the soil carries at this tire, inflation pressure and slip.

    Every load from a small one up to the value returned is carried (state not
    immobilised); just above it the tire is immobilised. The load changes the deflection
    δ (eq. 14), hence θ2 and the capacity W(θ1 = π/2), so this is the root of
    W = W(π/2; W), not the capacity reported at the case's own load. Found on a
    logarithmic grid of ``n`` loads and refined by bisection with :func:`terra.predict`
    to ``rtol``; the value returned is one the soil carries. Where the deflection on
    rigid ground reaches the radius before the soil fails, the limit is that load (the
    model's edge). NaN if even 1 % of the case's load is not carried.

    Where δ and R0/W are given directly they are held at their values, so the result is
    the capacity ``load_capacity`` of the case's own result at that slip.

    >>> d = design(build_case(tire="10.00-20-10PR-FG", soil="volcanic-clay-w75.5"))
    >>> d.towed.state, round(max_load(d) / KGF), round(max_load(d, slip=1.0) / KGF)
    ('immobilised', 2178, 3952)
    """
    own = d.value("load")
    reference = _predict(d.arguments, slip=slip).load_capacity
    if any(name in d.inputs for name in ("deflection", "rigid_rolling_resistance_coefficient")):
        return float(reference)
    top = 4.0 * max(own, float(reference) if np.isfinite(reference) else own)
    grid = np.geomspace(0.01 * own, top, n)
    for _ in range(8):                       # widen until the soil fails or δ reaches r
        carried = _carried(d, slip, load=grid)
        if not carried.all():
            break
        grid = np.geomspace(grid[-1], 4.0 * grid[-1], n)
    else:
        return np.inf
    first = int(np.argmin(carried))
    if first == 0:
        return np.nan
    return float(_edge(d, slip, "load", grid[first - 1], grid[first], rtol))


def carrying_pressures(d, slip=0.0, rtol=MOBILITY_RTOL, n=121):
    """The inflation pressures [Pa] at which the soil carries this load, as intervals.

    Scans the range of the report's pressure curve (:func:`pressure_grid`) at the case's
    load and the given slip; returns ``(intervals, (low, high))``: a list of
    ``(from, to)`` pairs where the state is not immobilised, each edge refined by
    bisection to ``rtol`` (the edges returned are carried; an edge at the end of the
    range is that end), and the range scanned. ``None, range`` where δ or R0/W are given
    directly (they hold at one pressure only).
    """
    grid = pressure_grid(d, n)
    scanned = (float(grid[0]), float(grid[-1]))
    try:
        _require_constants(d)
    except ValueError:
        return None, scanned
    carried = _carried(d, slip, inflation_pressure=grid)
    intervals, start = [], None
    for i, ok in enumerate(carried):
        if ok and start is None:
            start = grid[0] if i == 0 else _edge(d, slip, "inflation_pressure", grid[i],
                                                grid[i - 1], rtol)
        if start is not None and (not ok or i == len(grid) - 1):
            end = grid[i] if ok else _edge(d, slip, "inflation_pressure", grid[i - 1],
                                           grid[i], rtol)
            intervals.append((float(start), float(end)))
            start = None
    return intervals, scanned


def mobility(d):
    """What would make the tire mobile, towed and at 100 % slip.

    ``{"max_load": (towed, full slip) [N] from :func:`max_load`, "limited_by": (towed,
    full slip), each "soil" (immobilised just above) or "deflection" (δ reaches r just
    above), "pressures": (towed, full slip) intervals [Pa] from
    :func:`carrying_pressures`, "range": the pressures scanned (low, high) [Pa]}``.
    """
    towed, towed_range = carrying_pressures(d, 0.0)
    full, _ = carrying_pressures(d, 1.0)
    loads = (max_load(d, 0.0), max_load(d, 1.0))
    return {"max_load": loads, "limited_by": tuple(_limited_by(d, w) for w in loads),
            "pressures": (towed, full), "range": towed_range}


def _limited_by(d, load):
    """"soil" where the soil fails just above ``load``; "deflection" where δ reaches r."""
    if not np.isfinite(load):
        return "soil"
    tire, _, above, *_ = cases.replaced(d.arguments, load=load * (1 + 4 * MOBILITY_RTOL))
    deflection, _ = rigid_ground(tire, above)
    return "deflection" if float(deflection) >= 0.5 * d.value("diameter") else "soil"


#: The slips of a report's cross-check table: towed, 20 % and 100 % [-].
CROSS_CHECK_SLIPS = (0.0, 0.2, 1.0)


def cross_check(d, slip=CROSS_CHECK_SLIPS):
    """Fujimoto and the cone-index models at each slip, and the notes on them.

    Returns ``(frame, notes)``: a DataFrame in SI indexed by slip [-] with Fujimoto's
    ``state``, ``rolling_resistance``, ``drawbar_pull`` and ``net_drawbar_pull`` and every
    column of :data:`terra.crosscheck.COLUMNS`; and the distinct notes (why a model is
    empty, CI inverted from q) as a list of sentences.
    """
    slip = np.atleast_1d(np.asarray(slip, dtype=float))
    r = _predict(d.arguments, slip=slip)
    check, _ = crosscheck.cross_check_cases(d.table, d.towed, crosscheck.MODEL_KEYS, slip=slip)
    frame = pd.DataFrame({"state": r.state, "rolling_resistance": r.rolling_resistance,
                          "drawbar_pull": r.drawbar_pull, "net_drawbar_pull": r.net_drawbar_pull,
                          **check.values}, index=pd.Index(slip, name="slip"))
    notes = []
    for text in check.notes:
        notes += [n for n in text.split("; ") if n and n not in notes]
    if cases.derived(d.table, "section_height")[0]:
        notes.append("h = (D − rim diameter)/2 from the tire designation (derived)")
    return frame, notes


#: Samples and seed of a report's uncertainty bands (the seed is printed in the report).
BAND_SAMPLES = 4000
SWEEP_BAND_SAMPLES = 1000
BAND_SEED = uncertainty.DEFAULT_SEED


def spread(d, n=BAND_SAMPLES, seed=BAND_SEED, **si_values):
    """The 5–95 % spread of the results from the declared ranges (see terra.uncertainty).

    ``si_values`` replace inputs by SI values or arrays (a sweep); every point of a
    sweep shares the same ``n`` samples. Returns a :class:`terra.uncertainty.Propagation`
    over the points of ``si_values`` broadcast and flattened (one point when none is
    given).
    """
    shape = np.broadcast(*(np.asarray(v, dtype=float) for v in si_values.values())).shape \
        if si_values else ()
    shape = shape or (1,)
    arguments = _flattened(cases.replaced(d.arguments, **si_values), shape)
    ranges = uncertainty.case_ranges(d.table).repeat(int(np.prod(shape)))
    return uncertainty.propagate_arguments(arguments, ranges, n, seed)


def result_spread(d, n=BAND_SAMPLES, seed=BAND_SEED):
    """:func:`spread` towed (first point) and at 100 % slip (second)."""
    return spread(d, n, seed, slip=np.array([0.0, 1.0]))


def sensitivity(d, n=512, seed=BAND_SEED):
    """Sobol total-order indices of the towed rut depth and rolling resistance.

    Where no uncertain input moves them (a towed rigid wheel depends on q, b and r alone;
    a tire immobilised in every sample has none), the maximum pull and torque at 100 %
    slip instead. ``attrs["slip"]`` says which.
    """
    ranges = uncertainty.case_ranges(d.table)
    table = None
    for at, outputs in ((0.0, ("sinkage", "rolling_resistance")),
                        (1.0, ("drawbar_pull", "torque"))):
        arguments = _flattened(cases.replaced(d.arguments, slip=at), (1,))
        table = uncertainty.sensitivity(arguments, ranges, outputs, n=n, seed=seed)
        table.attrs["slip"] = at
        if len(table) and not table[list(outputs)].isna().all().all():
            break
    return table
