"""Will it move? The softest soil a tire crosses, its operating slip and tractive efficiency.

For one tire at its load and inflation pressure, on the case's soil with only its strength
q varied (c′, φ′ and K as the case gives them), over :data:`Q_SCAN`:

- *moves towed* at q: the towed tire (s = 0) is not immobilised and its rut depth is
  within ``maximum_sinkage`` (when given);
- *self-propels* at q: some slip 0 < s ≤ ``maximum_slip`` gives a state that is not
  immobilised, a rut within ``maximum_sinkage`` and a net pull P′ − f′W ≥
  ``required_pull``. Within the model the net pull and the load the soil can carry grow
  with slip and the rut depth does not (``tests/test_mobility.py`` checks it), so the
  slip ``maximum_slip`` itself decides;
- the limits, ``minimum_q_towed`` and ``minimum_q_self_propelled``: the smallest q* of the
  scan above which the tire moves at **every** q scanned (docs/mobility.md).

The operating point is at the case's own soil: the smallest slip giving the required
pull, the tractive efficiency there, and the best one over 0 < s ≤ 1.

The 14.00-24 10PR tire of Table 1 at 2600 kgf and 1.2 kgf/cm² on the volcanic clay of
w = 98.2 % (q = 2.10 kgf/cm², c′ = 0.04 kgf/cm², φ′ = 29°, K = 1.5 cm):

>>> from terra.model import Soil, Tire
>>> from terra.units import KGF, KGF_CM2
>>> tire = Tire(diameter=1.326, width=0.367, inflation_pressure=1.2 * KGF_CM2,
...             carcass_pressure=0.5 * KGF_CM2, deflection=0.07,
...             rigid_rolling_resistance_coefficient=0.03)
>>> soil = Soil(radial_stress=2.10 * KGF_CM2, adhesion=0.04 * KGF_CM2,
...             friction_angle=np.radians(29.0), shear_modulus=0.015)
>>> m = mobility((tire, soil, 2600 * KGF, 0.0, "1-x^k", 1.5))
>>> [round(float(q[0]) / KGF_CM2, 3) for q in (m.minimum_q_towed, m.minimum_q_self_propelled)]
[1.069, 1.01]
>>> round(float(m.minimum_cone_index_self_propelled[0]) / KGF_CM2, 2)
2.3
>>> round(float(m.maximum_tractive_efficiency[0]), 3), round(float(m.slip_at_maximum_tractive_efficiency[0]), 3)
(0.573, 0.153)

Pulling 500 kgf on its own soil it runs at 9.4 % slip, with 54 % of the axle's power
reaching the drawbar:

>>> m = mobility((tire, soil, 2600 * KGF, 0.0, "1-x^k", 1.5), Demand(required_pull=500 * KGF))
>>> round(float(m.operating_slip[0]), 4), round(float(m.tractive_efficiency[0]), 3)
(0.094, 0.54)
"""

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from .equations.cone_index import FIT_RANGE_KGF_CM2, cone_index_from_radial_stress
from .model import Soil, Tire, compiled_engine, predict
from .units import KGF_CM2

#: The range of q scanned for the limits [Pa]: from a very soft clay to a firm one.
Q_SCAN = (0.1 * KGF_CM2, 20.0 * KGF_CM2)
#: Points of the scan, evenly spaced in log q (about 8.8 % apart over Q_SCAN); each limit
#: is then bisected to :data:`Q_TOLERANCE`.
SCAN_POINTS = 64
#: Relative accuracy of a limit in q.
Q_TOLERANCE = 1e-7
#: Bisection steps in slip: the operating slip to 2⁻⁵⁰ ≈ 1e-15.
SLIP_STEPS = 50
#: The default largest slip at which a wheel counts as moving itself: an assumption,
#: stated wherever it is used (at 100 % slip the wheel spins in place).
MAXIMUM_SLIP = 0.2
#: Slips of the coarse search for the best tractive efficiency (0 < s ≤ 1), then refined
#: by golden sections to :data:`EFFICIENCY_TOLERANCE` in slip.
EFFICIENCY_GRID = 21
EFFICIENCY_TOLERANCE = 1e-7
#: Case × point pairs in one model call at most (memory; the results do not depend on it).
CHUNK = 400_000


@dataclass(frozen=True)
class Demand:
    """What a tire must do to count as moving. SI; arrays broadcast against the cases."""

    required_pull: Any = 0.0            #: drawbar load to pull, a fixed force [N]
    maximum_slip: Any = MAXIMUM_SLIP    #: largest slip counted as moving itself [-]
    maximum_sinkage: Any = np.nan       #: largest rut depth, e.g. ground clearance [m]


@dataclass(frozen=True)
class Mobility:
    """The limits and the operating point of m cases (arrays of shape (m,), SI)."""

    minimum_q_towed: np.ndarray
    minimum_q_self_propelled: np.ndarray
    operating_slip: np.ndarray
    tractive_efficiency: np.ndarray
    maximum_tractive_efficiency: np.ndarray
    slip_at_maximum_tractive_efficiency: np.ndarray
    notes: np.ndarray                   #: per case, "; "-joined warnings ("" when none)

    @property
    def minimum_cone_index_towed(self):
        """CI through eq. 31 inverted: an estimate (docs/mobility.md)."""
        return cone_index_from_radial_stress(self.minimum_q_towed)

    @property
    def minimum_cone_index_self_propelled(self):
        return cone_index_from_radial_stress(self.minimum_q_self_propelled)


#: Columns of :class:`Mobility` as outputs show them: (name, SI unit, description).
COLUMNS = (
    ("minimum_q_towed", "Pa", "smallest q above which the towed tire always moves"),
    ("minimum_q_self_propelled", "Pa",
     "smallest q above which the driven tire always makes the required pull"),
    ("minimum_cone_index_towed", "Pa", "minimum_q_towed as CI through eq. 31 (an estimate)"),
    ("minimum_cone_index_self_propelled", "Pa",
     "minimum_q_self_propelled as CI through eq. 31 (an estimate)"),
    ("operating_slip", "", "smallest slip giving the required pull on the case's soil"),
    ("tractive_efficiency", "", "drawbar power over axle power at the operating slip"),
    ("maximum_tractive_efficiency", "", "best tractive efficiency over 0 < s ≤ 1"),
    ("slip_at_maximum_tractive_efficiency", "", "the slip of the best tractive efficiency"),
)


def engine():
    """The engine every mobility computation uses, whatever the number of cases: the
    compiled one where installed, so that parts of a file give the numbers of one pass."""
    return "numpy" if compiled_engine("auto") is None else "numba"


def flat_arguments(arguments):
    """``(Tire, Soil, load, slip, law, k)`` broadcast to one 1-D shape (m,)."""
    tire, soil, load, slip, law, k = arguments
    values = [getattr(tire, f.name) for f in fields(Tire)]
    values += [getattr(soil, f.name) for f in fields(Soil)] + [load, slip, k]
    shape = np.broadcast_shapes(np.shape(law), *(np.shape(v) for v in values))
    size = int(np.prod(shape)) if shape else 1
    flat = [np.broadcast_to(np.asarray(v, dtype=float), shape).reshape(size) for v in values]
    law = np.broadcast_to(np.asarray(law, dtype=str), shape).reshape(size)
    nt = len(fields(Tire))
    ns = nt + len(fields(Soil))
    return (Tire(*flat[:nt]), Soil(*flat[nt:ns]), flat[ns], flat[ns + 1], law, flat[ns + 2])


def take(args, rows):
    """The flat arguments of the cases ``rows``."""
    tire, soil, load, slip, law, k = args
    return (Tire(*(getattr(tire, f.name)[rows] for f in fields(Tire))),
            Soil(*(getattr(soil, f.name)[rows] for f in fields(Soil))),
            load[rows], slip[rows], law[rows], k[rows])


def table_demand(table, mask=None):
    """The :class:`Demand` of a case table's rows (those of ``mask``): its
    ``required_pull``, ``maximum_slip`` and ``maximum_sinkage`` columns, defaults where empty."""
    v = table.values
    pick = lambda name: np.asarray(v[name] if mask is None else v[name][mask])  # noqa: E731
    return full_demand(Demand(pick("required_pull"), pick("maximum_slip"), pick("maximum_sinkage")),
                   len(pick("load")))


def full_demand(demand, m):
    """``demand`` (None: the defaults) broadcast to m cases, defaults where NaN."""
    demand = Demand() if demand is None else demand
    values = [np.broadcast_to(np.asarray(getattr(demand, f.name), dtype=float), (m,))
              for f in fields(Demand)]
    return Demand(*(np.where(np.isnan(v), d, v) if f.name != "maximum_sinkage" else v
                    for v, f, d in zip(values, fields(Demand), (0.0, MAXIMUM_SLIP, np.nan))))


def evaluate(args, rows=None, q=None, slip=None, keep=None):
    """predict for the cases ``rows`` (all by default) at q and slip of shape (len(rows), G)
    or (len(rows),); the case's own value where None. Chunked by :data:`CHUNK`; ``keep``,
    if given, maps each chunk's Result (and its rows' positions) to what is kept, joined.
    """
    tire, soil, load, own_slip, law, k = args
    rows = np.arange(len(load)) if rows is None else rows
    ndim = max(np.ndim(q), np.ndim(slip), 1)
    own = lambda a: a[rows].reshape((-1,) + (1,) * (ndim - 1))  # noqa: E731
    q = own(soil.radial_stress) if q is None else np.asarray(q, dtype=float)
    slip = own(own_slip) if slip is None else np.asarray(slip, dtype=float)
    shape = np.broadcast_shapes(q.shape, slip.shape, (len(rows),) + (1,) * (ndim - 1))
    width = int(np.prod(shape[1:])) if len(shape) > 1 else 1
    step = max(1, CHUNK // width)
    q, slip = np.broadcast_to(q, shape), np.broadcast_to(slip, shape)
    extra = (1,) * (len(shape) - 1)
    parts = []
    for start in range(0, max(len(rows), 1), step):      # no rows: one empty call
        sel = rows[start:start + step]
        col = lambda a: a[sel].reshape((len(sel),) + extra)  # noqa: E731
        t = Tire(*(col(getattr(tire, f.name)) for f in fields(Tire)))
        s = Soil(q[start:start + step], *(col(getattr(soil, f.name)) for f in fields(Soil)[1:]))
        with np.errstate(all="ignore"):
            result = predict(t, s, col(load), slip[start:start + step], col(law), col(k),
                             engine=engine())
        parts.append(result if keep is None else keep(result, slice(start, start + step)))
    if len(parts) == 1:
        return parts[0]
    if keep is not None:
        return np.concatenate(parts)
    return type(parts[0])(**{f.name: np.concatenate([getattr(p, f.name) for p in parts])
                            for f in fields(parts[0])})


def within(value, limit):
    """``value ≤ limit``, NaN limit meaning none (NaN value: not within)."""
    return np.isnan(limit) | (value <= limit)


def moves_towed(result, demand):
    """The towed tire moves: not immobilised, its rut within ``maximum_sinkage``."""
    return (result.state != "immobilised") & within(result.sinkage, demand.maximum_sinkage)


def makes_pull(result, demand):
    """Not immobilised and a net pull P′ − f′W of at least ``required_pull``."""
    return (result.state != "immobilised") & (result.net_drawbar_pull >= demand.required_pull)


def self_propelling(result, demand):
    """Makes the pull (:func:`makes_pull`) with its rut within ``maximum_sinkage``."""
    return makes_pull(result, demand) & within(result.sinkage, demand.maximum_sinkage)


def demand_rows(demand, rows, ndim):
    return Demand(*(np.asarray(getattr(demand, f.name))[rows].reshape((-1,) + (1,) * (ndim - 1))
                    for f in fields(Demand)))


def moves_at(args, demand, q, rows=None, which=(0, 1)):
    """(moves towed, self-propels) of the flat cases ``args`` (those of ``rows``, all by
    default) at the strengths q, of shape (len(rows),) or (len(rows), points); with
    ``which`` = (0,) or (1,), only that one (the other is None)."""
    rows = np.arange(len(args[2])) if rows is None else rows
    d = demand_rows(full_demand(demand, len(args[2])), rows, np.ndim(q))
    part = lambda at: Demand(*(getattr(d, f.name)[at] for f in fields(Demand)))  # noqa: E731
    out = [None, None]
    if 0 in which:
        out[0] = evaluate(args, rows, q=q, slip=0.0,
                           keep=lambda r, at: moves_towed(r, part(at)))
    if 1 in which:
        out[1] = evaluate(args, rows, q=q, slip=d.maximum_slip,
                           keep=lambda r, at: self_propelling(r, part(at)))
    return tuple(out)


def scan(args, demand=None, q_scan=Q_SCAN, points=SCAN_POINTS):
    """The q grid and, per case and point, whether the tire moves towed and self-propels.

    ``args`` are the model's arguments (any broadcastable shapes; flattened to m cases).
    Returns (q of shape (points,), towed (m, points), self-propelled (m, points)).
    """
    args = flat_arguments(args)
    m = len(args[2])
    q = np.geomspace(*q_scan, points)
    towed, driven = moves_at(args, full_demand(demand, m), np.broadcast_to(q, (m, points)))
    return q, towed, driven


def bracket_limit(mobile_at, q, mobile, words):
    """The smallest q* above which ``mobile`` holds at every q scanned, bisected in log q
    to :data:`terra.Q_TOLERANCE` in fixed steps (each case's result its own);
    ``mobile_at(q, rows)`` decides at other strengths. Returns (q*, notes, the last q
    below q* tried, the rows bisected); ``words`` (what it does, its negation) word the
    notes, None for none."""
    m = len(mobile)
    out = np.full(m, np.nan)
    notes = [[] for _ in range(m)]
    always = mobile.all(axis=1)
    out[always] = q[0]
    last = np.where(always, -1, mobile.shape[1] - 1 - np.argmax(~mobile[:, ::-1], axis=1))
    never = ~always & (last == len(q) - 1)
    if words:
        scan_notes(notes, q, mobile, always, never, last, *words)
    rows = np.flatnonzero(~always & ~never)
    lo = np.empty(0)
    if rows.size:
        lo, hi = q[last[rows]], q[last[rows] + 1]
        steps = int(np.ceil(np.log2(np.log(q[1] / q[0]) / Q_TOLERANCE)))
        for _ in range(steps):
            mid = np.sqrt(lo * hi)
            ok = mobile_at(mid, rows)
            hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
        out[rows] = hi
    return out, notes, lo, rows


def scan_notes(notes, q, mobile, always, never, last, name, negation):
    """The notes on a scan: moves always, never, and on a lower band below a gap."""
    unit = lambda x: f"{x / KGF_CM2:.3g}"  # noqa: E731
    for i in np.flatnonzero(always):
        notes[i].append(f"{name} at every strength scanned (q ≥ {unit(q[0])} kgf/cm²)")
    for i in np.flatnonzero(never):
        notes[i].append(f"does not {negation} at the top of the scan (q = {unit(q[-1])} "
                        "kgf/cm²)")
    for i in np.flatnonzero(~always):
        below = mobile[i, :last[i]] if not never[i] else mobile[i]
        if below.any():
            j = np.flatnonzero(below)
            notes[i].append(f"{name} also on a lower band of strength, q ≈ {unit(q[j[0]])}–"
                            f"{unit(q[j[-1]])} kgf/cm² (to the scan's steps), below a gap where "
                            "it does not")


def _limit(args, demand, q, mobile, which):
    """The smallest q* above which ``mobile`` holds at every scanned q, and notes."""
    words = (("moves towed", "move towed"), ("self-propels", "self-propel"))[which]
    out, notes, _, _ = bracket_limit(
        lambda at, rows: moves_at(args, demand, at, rows, (which,))[which], q, mobile, words)
    return out, notes


def limits(args, demand=None, q_scan=Q_SCAN, points=SCAN_POINTS):
    """``(minimum_q_towed, minimum_q_self_propelled, notes)`` of every case (SI, (m,))."""
    args = flat_arguments(args)
    m = len(args[2])
    demand = full_demand(demand, m)
    q, towed, driven = scan(args, demand, q_scan, points)
    q_towed, notes_towed = _limit(args, demand, q, towed, 0)
    q_self, notes_self = _limit(args, demand, q, driven, 1)
    notes = [a + b for a, b in zip(notes_towed, notes_self)]
    for i in range(m):
        for label, value in (("towed", q_towed[i]), ("self_propelled", q_self[i])):
            ci = cone_index_from_radial_stress(value) / KGF_CM2
            if np.isfinite(ci) and not FIT_RANGE_KGF_CM2[0] <= ci <= FIT_RANGE_KGF_CM2[1]:
                notes[i].append(f"minimum_cone_index_{label} ≈ {ci:.3g} kgf/cm² lies outside "
                                f"{FIT_RANGE_KGF_CM2[0]}–{FIT_RANGE_KGF_CM2[1]} kgf/cm², the "
                                "range eq. 31 was fitted on")
    return q_towed, q_self, notes


def effective_radius(result, diameter):
    """r_e = r cos θ2: the axle to the bottom of the rut (r where the tire is rigid, θ2 = 0)."""
    return 0.5 * np.asarray(diameter) * np.cos(result.theta2)


def tractive_efficiency(result, slip, diameter):
    """Drawbar power over axle power, P_net (1 − s) r_e / T′ (NaN where T′ ≤ 0)."""
    with np.errstate(all="ignore"):
        power = result.net_drawbar_pull * (1.0 - np.asarray(slip)) * effective_radius(result, diameter)
        return np.where(result.torque > 0, power / np.where(result.torque > 0, result.torque, 1.0),
                        np.nan)


def operating_point(args, demand=None):
    """The smallest slip giving ``required_pull`` on the case's own soil, and the tractive
    efficiency there: ``(operating_slip, tractive_efficiency, notes)`` of every case."""
    args = flat_arguments(args)
    m = len(args[2])
    demand = full_demand(demand, m)
    rows = np.arange(m)
    at = lambda s, r=rows: evaluate(args, r, slip=s)  # noqa: E731
    slip = np.full(m, np.nan)
    notes = [[] for _ in range(m)]
    start, top = at(np.zeros(m)), at(np.ones(m))
    slip[makes_pull(start, demand)] = 0.0
    never = ~makes_pull(top, demand)
    for i in np.flatnonzero(never):
        notes[i].append("no slip up to 1 gives the required pull on this soil"
                        + (" (immobilised at every slip)" if top.state[i] == "immobilised" else ""))
    rows = np.flatnonzero(np.isnan(slip) & ~never)
    if rows.size:
        d = demand_rows(demand, rows, 1)
        lo, hi = np.zeros(rows.size), np.ones(rows.size)
        for _ in range(SLIP_STEPS):
            mid = 0.5 * (lo + hi)
            ok = makes_pull(at(mid, rows), d)
            hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
        slip[rows] = hi
        below = at(lo, rows)
        for i, stuck in zip(rows, below.state == "immobilised"):
            if stuck:
                notes[i].append("the pull jumps at the operating slip: just below it the soil "
                                "cannot carry the load")
    result = at(np.nan_to_num(slip))
    efficiency = tractive_efficiency(result, slip, args[0].diameter)
    efficiency = np.where(np.isnan(slip) | (demand.required_pull == 0)
                          | ~(result.net_drawbar_pull >= 0), np.nan, efficiency)
    return slip, efficiency, notes


def best_efficiency(args):
    """``(maximum_tractive_efficiency, slip_at_it)`` over 0 < s ≤ 1 of every case.

    A coarse search over :data:`EFFICIENCY_GRID` slips, then golden sections between the
    neighbours of the best one. NaN where the net pull is negative at every slip.
    """
    args = flat_arguments(args)
    m = len(args[2])
    rows = np.arange(m)
    grid = np.linspace(0.0, 1.0, EFFICIENCY_GRID)[1:]
    diameter = args[0].diameter

    def te(s, r=rows):
        res = evaluate(args, r, slip=s)
        value = tractive_efficiency(res, s, diameter[r].reshape((-1,) + (1,) * (np.ndim(s) - 1)))
        return np.where(np.isnan(value), -np.inf, value)

    coarse = te(np.broadcast_to(grid, (m, grid.size)))
    j = np.argmax(coarse, axis=1)
    best = coarse[rows, j]
    found = best > 0
    lo = grid[np.maximum(j - 1, 0)] * (j > 0)
    hi = grid[np.minimum(j + 1, grid.size - 1)]
    golden = 0.5 * (np.sqrt(5.0) - 1.0)
    a, b = lo[found], hi[found]
    r = rows[found]
    c, d = b - golden * (b - a), a + golden * (b - a)
    fc, fd = te(c, r), te(d, r)
    # a fixed number of steps, from the widest bracket (two grid steps): each case's own
    steps = int(np.ceil(np.log(2.0 / (EFFICIENCY_GRID - 1) / EFFICIENCY_TOLERANCE)
                        / np.log(1.0 / golden)))
    for _ in range(steps if r.size else 0):
        left = fc >= fd                 # the maximum lies in [a, d]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_new = np.where(left, b - golden * (b - a), d)
        d_new = np.where(left, c, a + golden * (b - a))
        fresh = np.where(left, c_new, d_new)
        value = te(fresh, r)
        fc, fd = np.where(left, value, fd), np.where(left, fc, value)
        c, d = c_new, d_new
    slip = np.full(m, np.nan)
    efficiency = np.full(m, np.nan)
    if r.size:
        mid = np.where(fc >= fd, c, d)
        peak = np.maximum(fc, fd)
        better = peak >= best[found]
        slip[found] = np.where(better, mid, grid[j[found]])
        efficiency[found] = np.where(better, peak, best[found])
    return efficiency, slip


def mobility(args, demand=None, q_scan=Q_SCAN, points=SCAN_POINTS):
    """Every limit and the operating point of the cases ``args`` (:class:`Mobility`)."""
    args = flat_arguments(args)
    q_towed, q_self, notes = limits(args, demand, q_scan, points)
    slip, efficiency, operating_notes = operating_point(args, demand)
    best, best_slip = best_efficiency(args)
    joined = np.array(["; ".join(a + b) for a, b in zip(notes, operating_notes)], dtype=object)
    return Mobility(q_towed, q_self, slip, efficiency, best, best_slip, joined)


__all__ = ["COLUMNS", "Demand", "MAXIMUM_SLIP", "Mobility", "Q_SCAN", "limits",
           "mobility", "moves_towed", "makes_pull", "operating_point", "best_efficiency",
           "scan", "tractive_efficiency", "effective_radius"]
