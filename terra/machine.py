"""A machine on a soil: its operating slip, energy per metre, state and softest soil.

A machine (:class:`terra.io.machine.Machine`) is a few axles of wheels, some driven. On a
soil, under :data:`ASSUMPTIONS`, its force balance at a slip s is

    F(s) = Σ driven axles n P_net(s) − Σ towed axles n R′  ≥  required pull + W sin β,

with n wheels per axle, P_net = P′ − f′W the net pull of one driven wheel at s, R′ the
rolling resistance of one towed wheel (s = 0), W the machine's weight and β = atan(g/100)
its grade. It *moves* at s when F(s) reaches the demand and no wheel is immobilised.
Within the model each driven wheel's net pull grows with slip and so does the load the
soil carries (``tests/test_mobility.py``; ``tests/test_machine.py`` checks F itself), so
the balance at ``maximum_slip`` decides whether the machine moves, and a bisection finds
the smallest slip that gives it: the operating slip (docs/machine.md).

The cases of one call are every candidate tire × soil × pressure (shape (T, S, P)), each
axle's wheels computed for all of them at once; only the axles are a loop.

The 2-axle rear-driven dumper of ``examples/dumper.yaml`` climbing its 5 % grade on the
volcanic clay of w = 98.2 %, at 1.2 and at 2.0 kgf/cm²:

>>> from terra.io.machine import Machine, Axle, Spec
>>> from terra.units import KGF, KGF_CM2
>>> dumper = Machine("dumper", (Axle(2, 3500 * KGF, False, 0, np.nan),
...                             Axle(2, 4500 * KGF, True, 0, np.nan)),
...                  (Spec("tire", "23.5-25-12PR-Y103"),), np.nan, (), grade=0.05)
>>> r = operate(dumper, ["volcanic-clay-w98.2"], np.array([1.2, 2.0]) * KGF_CM2)
>>> r.state[0, 0].tolist(), [round(float(s), 4) for s in r.operating_slip[0, 0]]
(['moves', 'immobilised'], [0.0545, nan])
>>> round(float(r.energy_per_metre[0, 0, 0]) / 1000, 1)      # kJ/m
23.3
>>> [round(float(ci) / KGF_CM2, 2) for ci in r.minimum_cone_index[0, 0]]  # estimates (eq. 31)
[3.42, 4.0]
>>> print(r.notes[0, 0, 1])
at 0.2 slip the driven wheels' pull less the towed wheels' resistance, 696.4 kgf, does not overcome the grade, 799 kgf
"""

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from . import mobility
from .equations.cone_index import FIT_RANGE_KGF_CM2, cone_index_from_radial_stress
from .io.cases import model_arguments, resolve
from .io.errors import InputError
from .io.machine import Spec, soil_specs, spec
from .io.schema import FIELDS
from .io.tables import RawTable, parse_headers
from .units import KGF, KGF_CM2

#: What the machine's results assume, one sentence each: shown wherever they are.
ASSUMPTIONS = (
    "All driven wheels run at one slip: a rigid drive line, with equal rolling radii r_e.",
    "Every wheel runs on undisturbed soil (a first pass): the model has no law for soil "
    "that a wheel ahead has already passed over.",
    "On a grade of g %, each wheel carries its load × cos(atan(g/100)) and the machine must "
    "overcome its total weight × sin(atan(g/100)).",
    "No load transfer between axles: neither the drawbar pull nor the grade moves load "
    "from one axle to another.",
    "A machine that needs more slip than maximum_slip (0.2 unless the file says otherwise) "
    "to make its pull is not counted as moving.",
    "A tire's deflection on rigid ground is held to maximum_deflection_ratio × its section "
    "height (δ/h ≤ 0.35 unless the file says otherwise): without such a limit the least "
    "rolling resistance always means the lowest pressure.",
)
#: A machine's states on a soil.
MOVES, WITHOUT_PULL, IMMOBILISED, TOWED = ("moves", "moves only without its required pull",
                                           "immobilised", "needs a tractor")
STATES = (MOVES, WITHOUT_PULL, IMMOBILISED, TOWED)
#: Pressures of the default sweep over a machine's pressure range (ends included).
PRESSURE_POINTS = 20
#: Per axle, the results kept at the operating slip (per wheel, SI).
AXLE_RESULTS = ("slip", "state", "sinkage", "rolling_resistance", "net_drawbar_pull", "torque",
                "effective_radius", "load", "deflection_ratio")


@dataclass(frozen=True)
class Wheels:
    """What the force balance needs, for m machine cases (flat arrays of shape (m,))."""

    args: tuple                 #: per axle, the model's flat arguments of one wheel
    wheels: np.ndarray          #: (A,) wheels per axle
    driven: np.ndarray          #: (A,) bool
    required_pull: np.ndarray   #: [N]
    grade_resistance: np.ndarray  #: W sin β [N]
    maximum_slip: np.ndarray

    @property
    def m(self):
        return len(self.required_pull)

    @property
    def demand(self):
        return self.required_pull + self.grade_resistance


@dataclass(frozen=True)
class MachineCases:
    """A machine's cases: candidate tires × soils × pressures, each axle's wheels resolved
    as rows of one case table (in the order axle, tire, soil, pressure)."""

    machine: object
    tires: tuple                #: the tire Spec of each candidate (None: the machine's own)
    soils: tuple
    pressures: np.ndarray       #: (P,) or (P, A) [Pa]
    table: object               #: the CaseTable of every axle's rows
    wheels: Wheels
    outside: np.ndarray         #: (m,) a case some axle's row cannot be computed for
    blocks: np.ndarray          #: (A,) which of the machine's tires each axle uses (samples)
    table_rows: np.ndarray      #: (A, m) each axle's table row per case (outside: a stand-in)

    @property
    def shape(self):
        return (len(self.tires), len(self.soils), len(self.pressures))


def default_pressures(machine):
    """The machine's own pressure, else :data:`PRESSURE_POINTS` over its range, else the
    axles' own (one case)."""
    if not np.isnan(machine.inflation_pressure):
        return np.array([machine.inflation_pressure])
    if machine.pressure_range:
        return np.linspace(*machine.pressure_range, PRESSURE_POINTS)
    return np.array([np.nan])


def machine_cases(machine, soils, pressures=None, tires=None):
    """The :class:`MachineCases` of ``machine`` on ``soils`` (Specs, bundled ids or
    mappings of soil inputs) at ``pressures`` [Pa] ((P,): every axle without its own
    pressure; (P, A): each axle's), on its own tires or every axle on each of ``tires``."""
    soils = soil_specs([soils] if isinstance(soils, (str, dict, Spec)) else soils)
    pressures = default_pressures(machine) if pressures is None else np.asarray(
        pressures, dtype=float)
    own = tires is None
    tires = (None,) if own else tuple(t if isinstance(t, Spec) else spec("tire", t, "tires")
                                      for t in tires)
    axles = machine.axles
    n_axles, shape = len(axles), (len(tires), len(soils), len(pressures))
    a, t, s, p = (x.ravel() for x in np.indices((n_axles,) + shape))
    beta = np.arctan(machine.grade)
    # each row's tire and soil as positions in lists of distinct specs: no loop over rows
    used = list(machine.tires) if own else list(dict.fromkeys(tires))
    tire_at = np.array([[x.tire if own else used.index(c) for c in tires] for x in axles])
    pressure = pressures[p] if pressures.ndim == 1 else pressures[p, a]
    fixed = np.array([x.inflation_pressure for x in axles])[a]
    if pressures.ndim == 1:
        pressure = np.where(np.isnan(fixed), pressure, fixed)
    columns = {"tire": None, "soil": None,
               "load": np.array([x.load for x in axles])[a] * np.cos(beta),
               "inflation_pressure": pressure}
    for kind, specs, at in (("tire", used, tire_at[a, t]), ("soil", list(soils), s)):
        columns[kind] = np.array([x.ident for x in specs], dtype=object)[at]
        columns.update(_spec_columns(specs, at))
    headers = [name if not FIELDS[name].si else f"{name} [{FIELDS[name].si}]" for name in columns]
    raw = RawTable(pd.DataFrame(dict(enumerate(columns.values()))), parse_headers(headers),
                   np.arange(1, len(a) + 1))
    table = resolve(raw)
    m = int(np.prod(shape))
    bad = np.zeros(n_axles * m, dtype=bool)
    bad[list(table.errors)] = True
    outside = bad.reshape(n_axles, m).any(axis=0)
    flat = mobility.flat_arguments(model_arguments(table))
    good = np.flatnonzero(~outside)
    stand_in = np.where(outside, good[0] if good.size else 0, np.arange(m))
    table_rows = np.arange(n_axles)[:, None] * m + stand_in
    args = tuple(mobility.take(flat, rows) for rows in table_rows)
    weight = machine.weight
    w = Wheels(args, np.array([float(x.wheels) for x in axles]),
               np.array([x.driven for x in axles]), np.full(m, machine.required_pull),
               np.full(m, weight * np.sin(beta)), np.full(m, machine.maximum_slip))
    blocks = np.array([x.tire if own else 0 for x in axles])
    return MachineCases(machine, tires, soils, pressures, table, w, outside, blocks, table_rows)


def _spec_columns(specs, at):
    """{input: SI value per row (NaN where a spec leaves it to its id)} of the distinct
    ``specs``, the rows' positions in them ``at``."""
    names = sorted({n for x in specs for n, _ in x.values})
    return {n: np.array([dict(x.values).get(n, np.nan) for x in specs], dtype=float)[at]
            for n in names}


# --------------------------------------------------------------------------- the balance

def _axle(w, axle, rows, slip, q):
    """(net pull, immobilised) of one wheel of ``axle``: at ``slip`` if driven, else s = 0."""
    kept = mobility.evaluate(w.args[axle], rows, q=q, slip=slip if w.driven[axle] else 0.0,
                             keep=lambda r, at: np.stack(
                                 [r.net_drawbar_pull, r.state == "immobilised"], axis=-1))
    return kept[..., 0], kept[..., 1] > 0.5


def balance(w, rows, slip, q=None, towed=None):
    """``(F, stuck)`` of the cases ``rows`` at ``slip`` (driven axles) and q (None: each
    case's own): F = Σ wheels × net pull (towed wheels at s = 0: −R′), summed in axle order,
    and stuck, (A, ...) whether each axle's wheels are immobilised. ``towed`` gives the
    towed axles' (pull, stuck) already computed for these rows and q."""
    total, stuck = 0.0, []
    ndim = max(np.ndim(slip), np.ndim(q), 1)
    for axle in range(len(w.wheels)):
        pull, st = towed[axle] if towed and axle in towed else _axle(w, axle, rows, slip, q)
        extra = (1,) * (ndim - np.ndim(pull))       # a towed axle's at s = 0, for every slip
        total = total + w.wheels[axle] * pull.reshape(pull.shape + extra)
        stuck.append(st.reshape(st.shape + extra))
    return total, np.array(np.broadcast_arrays(*stuck))


def moves(w, rows, q=None):
    """``(moves, moves without its required pull, stuck, F)`` of the cases ``rows`` at q:
    driven axles at ``maximum_slip``, towed ones at s = 0. A machine without a driven axle
    "moves" when it can be towed (no wheel immobilised)."""
    slip = w.maximum_slip[rows].reshape((-1,) + (1,) * (max(np.ndim(q), 1) - 1))
    total, stuck = balance(w, rows, slip, q)
    free = ~stuck.any(axis=0)
    if not w.driven.any():
        return free, free, stuck, total
    extra = (1,) * (np.ndim(total) - 1)
    demand = w.demand[rows].reshape((-1,) + extra)
    return (free & (total >= demand), free & (total >= w.grade_resistance[rows].reshape(
        (-1,) + extra)), stuck, total)


def operating_slip(w):
    """``(slip, jump)``: the smallest slip ≤ ``maximum_slip`` at which the machine moves
    (NaN where none does; 0 where it moves with every wheel free-rolling), bisected on
    0–1 in :data:`terra.mobility.SLIP_STEPS` fixed steps as terra.mobility does; jump where
    just below it a driven wheel is immobilised (the pull jumps there)."""
    m = w.m
    rows = np.arange(m)
    slip = np.full(m, np.nan)
    jump = np.zeros(m, dtype=bool)
    if not w.driven.any():
        return slip, jump
    towed = {a: _axle(w, a, rows, 0.0, None) for a in np.flatnonzero(~w.driven)}
    f0, stuck0 = balance(w, rows, np.zeros(m), towed=towed)
    slip[~stuck0.any(axis=0) & (f0 >= w.demand)] = 0.0
    todo = np.flatnonzero(np.isnan(slip) & moves(w, rows)[0])
    if todo.size:
        part = {a: (p[todo], s[todo]) for a, (p, s) in towed.items()}
        demand = w.demand[todo]
        lo, hi = np.zeros(todo.size), np.ones(todo.size)
        for _ in range(mobility.SLIP_STEPS):
            mid = 0.5 * (lo + hi)
            total, stuck = balance(w, todo, mid, towed=part)
            ok = ~stuck.any(axis=0) & (total >= demand)
            hi, lo = np.where(ok, mid, hi), np.where(ok, lo, mid)
        slip[todo] = hi
        jump[todo] = balance(w, todo, lo, towed=part)[1][w.driven].any(axis=0)
    return slip, jump


def axle_results(w, slip, section_height=None):
    """Per axle (A, m) arrays of :data:`AXLE_RESULTS`, one wheel each: driven axles at
    ``slip`` (m,; at ``maximum_slip`` where NaN), towed ones at s = 0; and the energy per
    metre Σ driven n T′/(r_e (1 − s)) (m,) [J/m]. δ/h needs ``section_height`` (A, m)."""
    out = {name: [] for name in AXLE_RESULTS}
    energy = np.zeros(w.m)
    for axle in range(len(w.wheels)):
        s = np.where(np.isnan(slip), w.maximum_slip, slip) if w.driven[axle] else np.zeros(w.m)
        r = mobility.evaluate(w.args[axle], slip=s)
        radius = mobility.effective_radius(r, w.args[axle][0].diameter)
        with np.errstate(all="ignore"):
            if w.driven[axle]:
                energy = energy + w.wheels[axle] * r.torque / (radius * (1.0 - s))
            ratio = (r.deflection / section_height[axle] if section_height is not None
                     else np.full(w.m, np.nan))
        for name, value in (("slip", s), ("state", r.state), ("sinkage", r.sinkage),
                            ("rolling_resistance", r.rolling_resistance),
                            ("net_drawbar_pull", r.net_drawbar_pull), ("torque", r.torque),
                            ("effective_radius", radius), ("load", w.args[axle][2]),
                            ("deflection_ratio", ratio)):
            out[name].append(value)
    out = {k: np.array(v, dtype=object if k == "state" else float) for k, v in out.items()}
    return out, energy


# --------------------------------------------------------------------------- the limit

def limits(w, q_scan=mobility.Q_SCAN, points=mobility.SCAN_POINTS, with_notes=True):
    """``(minimum_q, limit_axle, notes)`` of every case: the smallest q of the scan above
    which the machine moves at every q scanned (c′, φ′ and K as its soil gives them), found
    as terra.mobility finds a wheel's; limit_axle, the first axle immobilised just below it
    (−1: none, the pull falls short); notes as terra.mobility words them (with_notes=False:
    none, for samples)."""
    m = w.m
    q = np.geomspace(*q_scan, points)
    mobile = moves(w, np.arange(m), np.broadcast_to(q, (m, points)))[0]
    name, negation = ("moves", "move") if w.driven.any() else ("can be towed", "be towed")
    out, notes, lo, rows = mobility.bracket_limit(lambda at, r: moves(w, r, at)[0], q, mobile,
                                    (name, negation) if with_notes else None)
    limit_axle = np.full(m, -1)
    if rows.size:
        stuck = moves(w, rows, lo)[2]
        limit_axle[rows] = np.where(stuck.any(axis=0), np.argmax(stuck, axis=0), -1)
    for i in np.flatnonzero(np.isfinite(out)) if with_notes else ():
        ci = cone_index_from_radial_stress(out[i]) / KGF_CM2
        if not FIT_RANGE_KGF_CM2[0] <= ci <= FIT_RANGE_KGF_CM2[1]:
            notes[i].append(f"minimum_cone_index ≈ {ci:.3g} kgf/cm² lies outside "
                            f"{FIT_RANGE_KGF_CM2[0]}–{FIT_RANGE_KGF_CM2[1]} kgf/cm², the "
                            "range eq. 31 was fitted on")
    return out, limit_axle, notes


# --------------------------------------------------------------------------- results

@dataclass(frozen=True)
class MachineResult:
    """A machine on every soil of a call: arrays of shape (T, S, P) (tire, soil,
    pressure), per axle (A, T, S, P); SI."""

    cases: MachineCases
    state: np.ndarray               #: one of :data:`STATES` ("" outside the model)
    operating_slip: np.ndarray      #: the smallest slip ≤ maximum_slip that moves it
    net_pull: np.ndarray            #: F at the operating slip [N]
    drawbar_pull: np.ndarray        #: F − W sin β: what is left for a drawbar [N]
    rolling_resistance: np.ndarray  #: Σ n R′ of every wheel at its slip [N]
    towing_force: np.ndarray        #: to tow it, every wheel free-rolling, up its grade [N]
    tractive_efficiency: np.ndarray  #: drawbar power over axle power
    energy_per_metre: np.ndarray    #: Σ driven n T′/(r_e (1 − s)) [J/m]
    limiting_axle: np.ndarray       #: the first axle immobilised where it does not move (−1)
    deflection_within: np.ndarray   #: every axle's δ/h ≤ maximum_deflection_ratio
    minimum_q: np.ndarray           #: the softest soil it crosses, as q [Pa] (NaN: none)
    limit_axle: np.ndarray          #: the first axle immobilised just below it (−1: none)
    axles: dict                     #: AXLE_RESULTS → (A, T, S, P), one wheel
    notes: np.ndarray               #: "; "-joined, per case

    @property
    def minimum_cone_index(self):
        """The softest soil as CI, eq. 31 inverted: an estimate."""
        return cone_index_from_radial_stress(self.minimum_q)


def operate(machine, soils, pressures=None, tires=None, with_limits=True):
    """The machine on every soil at every pressure, on its tires or each candidate's
    (see :func:`machine_cases`): a :class:`MachineResult`. ``with_limits=False`` leaves
    out the softest soil (NaN), the costly part."""
    mc = machine if isinstance(machine, MachineCases) else machine_cases(
        machine, soils, pressures, tires)
    return result(mc, with_limits)


def result(mc, with_limits=True):
    """The :class:`MachineResult` of prepared cases (:func:`machine_cases`)."""
    w, m, shape = mc.wheels, mc.wheels.m, mc.shape
    heights = mc.table.values["section_height"][mc.table_rows]
    if mc.outside.all():                 # nothing to compute: every case says why
        return _outside(mc, heights)
    slip, jump = operating_slip(w)
    axles, energy = axle_results(w, slip, heights)
    ok, free_ok, stuck, f_max = moves(w, np.arange(m))
    wheels = w.wheels[:, None]
    found = ~np.isnan(slip)
    with np.errstate(all="ignore"):
        total = np.where(found, (wheels * axles["net_drawbar_pull"]).sum(axis=0), np.nan)
        drawbar = total - w.grade_resistance
        efficiency = np.where(found & (w.required_pull > 0) & (drawbar >= 0) & (energy > 0),
                              drawbar / energy, np.nan)
        resistance = (wheels * axles["rolling_resistance"]).sum(axis=0)
    towing = _towing_force(w)
    energy = np.where(found, energy, np.nan)
    if w.driven.any():
        state = np.where(ok, MOVES, np.where(free_ok, WITHOUT_PULL, IMMOBILISED))
    else:
        state = np.where(ok, TOWED, IMMOBILISED)
    state = np.where(mc.outside, "", state).astype(object)
    limiting = np.where(~ok & stuck.any(axis=0), np.argmax(stuck, axis=0), -1)
    ratio = np.where(mc.outside, np.nan, axles["deflection_ratio"])
    within = (ratio <= mc.machine.maximum_deflection_ratio).all(axis=0)
    if with_limits:
        minimum_q, limit_axle, limit_notes = limits(w)
    else:
        minimum_q, limit_axle, limit_notes = np.full(m, np.nan), np.full(m, -1), [[]] * m
    notes = _notes(mc, state, jump, stuck, f_max, towing, ratio, limit_notes)
    blank = lambda a: np.where(mc.outside, np.nan, a).reshape(shape)  # noqa: E731
    per_axle = {k: np.where(mc.outside, "" if v.dtype.kind in "OU" else np.nan, v).reshape(
        (len(heights),) + shape) for k, v in axles.items()}
    return MachineResult(
        mc, state.reshape(shape), blank(slip), blank(total), blank(drawbar), blank(resistance),
        blank(towing), blank(efficiency), blank(energy),
        np.where(mc.outside, -1, limiting).reshape(shape), (within & ~mc.outside).reshape(shape),
        blank(minimum_q), np.where(mc.outside, -1, limit_axle).reshape(shape), per_axle,
        notes.reshape(shape))


def _outside(mc, heights):
    """The result where no case can be computed: empty, each case's note saying why."""
    n, m, shape = len(heights), mc.wheels.m, mc.shape
    empty = np.full(shape, np.nan)
    axles = {k: np.full((n,) + shape, np.nan) for k in AXLE_RESULTS}
    axles["state"] = np.full((n,) + shape, "", dtype=object)
    notes = _notes(mc, np.full(m, "", dtype=object), np.zeros(m, bool), np.zeros((n, m), bool),
                   empty.ravel(), empty.ravel(), np.full((n, m), np.nan), [[]] * m)
    return MachineResult(mc, np.full(shape, "", dtype=object), *([empty] * 7),
                         np.full(shape, -1), np.zeros(shape, bool), empty, np.full(shape, -1),
                         axles, notes.reshape(shape))


def _towing_force(w):
    """Σ n R′ of every wheel free-rolling (s = 0), plus W sin β; NaN where one is stuck."""
    rows = np.arange(w.m)
    total, stuck = balance(replace(w, driven=np.zeros_like(w.driven)), rows, 0.0)
    return np.where(stuck.any(axis=0), np.nan, -total + w.grade_resistance)


def _notes(mc, state, jump, stuck, f_max, towing, ratio, limit_notes):
    """Per case, why it is in its state, and what else to know, "; "-joined."""
    w = mc.wheels
    force = lambda x: f"{x / KGF:.4g} kgf"  # noqa: E731
    out = [[] for _ in range(w.m)]
    errors = {}
    for row, err in sorted(mc.table.errors.items()):
        plain = InputError(err.allowed, column=err.column, value=err.value, problem=err.problem)
        errors.setdefault(row % w.m, f"axle {row // w.m + 1}: {plain}")
    for i, text in errors.items():
        out[i].append("outside the model: " + text)
    for i in np.flatnonzero(state == IMMOBILISED):
        axles = np.flatnonzero(stuck[:, i])
        if axles.size:
            out[i].append("the soil cannot carry the wheels of axle " + ", ".join(
                str(a + 1) for a in axles) + (f" (driven at {w.maximum_slip[i]:.3g} slip, "
                                              "towed free-rolling)" if w.driven.any() else
                                              " (free-rolling)"))
        else:
            out[i].append(f"at {w.maximum_slip[i]:.3g} slip the driven wheels' pull less the "
                          f"towed wheels' resistance, {force(f_max[i])}, does not "
                          f"overcome the grade, {force(w.grade_resistance[i])}")
    for i in np.flatnonzero(state == WITHOUT_PULL):
        out[i].append(f"at {w.maximum_slip[i]:.3g} slip the pull left, "
                      f"{force(f_max[i] - w.grade_resistance[i])}, falls short of the "
                      f"required pull, {force(w.required_pull[i])}")
    for i in np.flatnonzero(state == TOWED):
        out[i].append(f"no driven axle: a tractor must pull {force(towing[i])} (its rolling "
                      "resistance" + (" and the grade)" if w.grade_resistance[i] else ")"))
    for i in np.flatnonzero(jump):
        out[i].append("the pull jumps at the operating slip: just below it the soil cannot "
                      "carry a driven wheel")
    over = ratio > mc.machine.maximum_deflection_ratio
    for i in np.flatnonzero(over.any(axis=0)):
        out[i].append("δ/h above maximum_deflection_ratio "
                      f"{mc.machine.maximum_deflection_ratio:.3g} on axle " + ", ".join(
                          f"{a + 1} ({ratio[a, i]:.3g})" for a in np.flatnonzero(over[:, i])))
    for i in range(w.m):
        if not mc.outside[i]:
            out[i] += limit_notes[i]
    return np.array(["; ".join(n) for n in out], dtype=object)
