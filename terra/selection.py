"""Choosing a machine's tires and pressures: the one home of the ranking that
``terra select`` and the selection report share.

Every candidate tire is tried on the whole machine (every axle on it) at every pressure
of a range, on every soil, in one call of :func:`terra.machine.operate` (shape
(T, S, P)). A pressure is *admissible* where every axle's δ/h is within the machine's
``maximum_deflection_ratio`` (0.35 unless the file says otherwise: an assumption, see
:data:`terra.machine.ASSUMPTIONS`), and *moving* where the machine moves there (with
uncertainty: moves with probability ≥ :data:`CONFIDENCE`). For each tire and soil the
**chosen pressure** is the admissible moving one of least energy per metre: the inflation
schedule an operator would set. The tires that move on every soil are ranked by the
softest soil they cross (the largest, over the soils, of the machine's minimum cone
index at the chosen pressure; with uncertainty its 95th percentile), then by the mean
over the soils of the energy per metre at the chosen pressures (docs/machine.md,
"Choosing tires and pressures").

A machine with no driven axle is towed: it "moves" where it can be towed, and its cost
is the towing force, the work a tractor does per metre (N = J/m).

>>> from terra.io.machine import Machine, Axle, Spec
>>> from terra.units import KGF, KGF_CM2
>>> dumper = Machine("dumper", (Axle(2, 3500 * KGF, False, 0, np.nan),
...                             Axle(2, 4500 * KGF, True, 0, np.nan)),
...                  (Spec("tire", "23.5-25-12PR-Y103"),), np.nan,
...                  (0.8 * KGF_CM2, 2.5 * KGF_CM2), grade=0.05)
>>> s = select(dumper, ["volcanic-clay-w98.2"], np.array([0.8, 1.2, 2.0]) * KGF_CM2,
...            ["23.5-25-12PR-Y103", "14.00-24-10PR-FG"])
>>> [s.tires[t].ident for t in s.order]
['23.5-25-12PR-Y103']
>>> round(float(s.pressures[s.chosen[0, 0]]) / KGF_CM2, 2)
0.8
"""

from dataclasses import dataclass, replace

import numpy as np

from . import machine as machine_model, mobility
from .equations.cone_index import cone_index_from_radial_stress
from .io.machine import Spec, bundled_tires, soil_specs, spec
from .io import paper
from .units import KGF_CM2

#: With uncertainty, the probability of moving a pressure needs to count as moving.
CONFIDENCE = 0.95
#: With uncertainty, the percentile of the minimum cone index the ranking uses (of
#: terra.uncertainty.PERCENTILES: 5, 50, 95).
RANKED_PERCENTILE = 2
#: The energy per metre in the paper's units.
PAPER_ENERGY = "kgf*m/m"


@dataclass(frozen=True)
class Selection:
    """What :func:`select` found; (T, S, P) arrays over tires × soils × pressures, SI."""

    machine: object
    tires: tuple                   #: candidate tire Specs
    soils: tuple                   #: soil Specs
    pressures: np.ndarray          #: (P,) every axle's, or (P, A) each axle's [Pa]
    result: object                 #: the MachineResult of every case (no limits)
    probability: np.ndarray        #: (T, S, P) probability of moving, or None
    within: np.ndarray             #: (T, S, P) every axle's δ/h within the limit
    moving: np.ndarray             #: (T, S, P) admissible and moving
    chosen: np.ndarray             #: (T, S) index into pressures of the chosen; −1: none
    energy: np.ndarray             #: (T, S) cost at the chosen pressure [J/m]
    minimum_q: np.ndarray          #: (T, S) softest soil at the chosen pressure [Pa]
    minimum_cone_index: np.ndarray  #: (T, S) the same as CI (eq. 31 inverted) [Pa]
    percentiles: dict              #: with uncertainty: limit → (T, S, 3) at the chosen
    softest: np.ndarray            #: (T,) the largest minimum CI over the soils (ranked)
    mean_energy: np.ndarray        #: (T,) mean over the soils of the chosen cost [J/m]
    order: tuple                   #: the tires moving on every soil, best first
    samples: int = 0
    seed: int = None

    @property
    def per_axle(self):
        return self.pressures.ndim == 2

    @property
    def ranked(self):
        """Rank (1 best) of each tire; 0 for a tire that does not move on every soil."""
        out = np.zeros(len(self.tires), dtype=int)
        out[list(self.order)] = np.arange(1, len(self.order) + 1)
        return out

    def chosen_pressures(self, t):
        """(S,) or (S, A) the chosen pressures of tire ``t`` [Pa], NaN where none."""
        p = self.pressures[np.maximum(self.chosen[t], 0)].astype(float)
        p[self.chosen[t] < 0] = np.nan
        return p

    def why_not(self, t, s):
        """Why tire ``t`` has no chosen pressure on soil ``s`` ("" where it has one)."""
        if self.chosen[t, s] >= 0:
            return ""
        if not self.within[t, s].any():
            return ("no pressure of the range keeps every axle's δ/h within "
                    f"{self.machine.maximum_deflection_ratio:.3g}")
        if self.probability is not None:
            best = np.nanmax(np.where(self.within[t, s], self.probability[t, s], np.nan))
            return (f"it moves with probability {best:.0%} at best at the admissible "
                    f"pressures, below {CONFIDENCE:.0%}")
        # the admissible pressure where it comes closest: the highest drawbar pull
        pull = np.where(self.within[t, s], self.result.drawbar_pull[t, s], np.nan)
        at = int(np.nanargmax(pull)) if np.isfinite(pull).any() else int(
            np.argmax(self.within[t, s]))
        return (f"{self.result.state[t, s, at] or 'outside the model'} at every admissible "
                f"pressure; at {_pressure_text(self.pressures[at])}: "
                f"{self.result.notes[t, s, at]}")


def _pressure_text(p):
    values = np.atleast_1d(p) / KGF_CM2
    return " / ".join(f"{v:.3g}" for v in values) + " kgf/cm²"


def tire_label(tire):
    """A candidate's name: its Table 1 id (and what was changed), or its catalogue label."""
    return tire.label if tire.label else tire.ident


def candidate_tires(tires=None):
    """Tire Specs from None (every Table 1 tire), Specs, ids or mappings of tire inputs."""
    if tires is None:
        return bundled_tires()
    return tuple(t if isinstance(t, Spec) else spec("tire", t, "tires") for t in tires)


def pressure_grid(machine, pressures, per_axle=False):
    """The pressures tried: (P,) for every axle, or with ``per_axle`` every combination
    of them over the axles without a pressure of their own, (P^n, A). None: the
    machine's own sweep (:func:`terra.machine.default_pressures`)."""
    pressures = machine_model.default_pressures(machine) if pressures is None else (
        np.asarray(pressures, dtype=float))
    if not per_axle:
        return pressures
    fixed = np.array([a.inflation_pressure for a in machine.axles])
    free = np.flatnonzero(np.isnan(fixed))
    grid = np.tile(fixed, (len(pressures) ** free.size, 1))
    if free.size:
        mesh = np.meshgrid(*[pressures] * free.size, indexing="ij")
        grid[:, free] = np.stack([m.ravel() for m in mesh], axis=-1)
    return grid


def select(machine, soils, pressures=None, tires=None, per_axle=False, samples=None,
           seed=None, with_limits=True):
    """The :class:`Selection` of ``machine`` on ``soils`` over ``pressures`` [Pa] (None:
    the machine's own sweep) and candidate ``tires`` (None: every Table 1 tire).
    ``samples``: with uncertainty, N Latin-hypercube samples (not with ``per_axle``).
    ``with_limits=False`` leaves out the softest soils (NaN), and so the ranking's first
    key: for a site's points, where only each one's go/no-go is asked."""
    from . import machine_spread   # lazy: the uncertainty machinery only when asked for

    if per_axle and samples:
        raise ValueError("per-axle pressures are tried without uncertainty only: leave out "
                         "--per-axle or --uncertainty")
    soils = soil_specs(soils)
    tires = candidate_tires(tires)
    for name, given in (("soils", soils), ("tires", tires)):
        if not len(given):
            raise ValueError(f"{name}: none given; allowed: at least one")
    grid = pressure_grid(machine, pressures, per_axle)
    mc = machine_model.machine_cases(machine, soils, grid, tires)
    r = machine_model.operate(mc, None, with_limits=False)
    driven = machine.driven
    goal = machine_model.MOVES if driven else machine_model.TOWED
    cost = r.energy_per_metre if driven else r.towing_force
    probability = spread = None
    if samples:
        spread = machine_spread.spread(mc, n=samples, seed=seed, with_limits=False)
        probability = spread.probability_moves
        moves = probability >= CONFIDENCE
        moves &= np.isfinite(cost)
    else:
        moves = (r.state == goal) & np.isfinite(cost)
    within = r.deflection_within
    moving = moves & within
    masked = np.where(moving, cost, np.inf)
    chosen = np.where(moving.any(axis=2), np.argmin(masked, axis=2), -1)
    T, S, _ = mc.shape
    t, s = np.indices((T, S))
    at = np.maximum(chosen, 0)
    energy = np.where(chosen >= 0, cost[t, s, at], np.nan)
    flat = np.ravel_multi_index((t, s, at), mc.shape)[chosen >= 0]
    minimum_q = np.full((T, S), np.nan)
    if flat.size and with_limits:
        minimum_q[chosen >= 0] = machine_model.limits(_subset(mc.wheels, flat))[0]
    minimum_ci = cone_index_from_radial_stress(minimum_q)
    percentiles = {}
    if samples and flat.size and with_limits:
        only = np.ones(mc.wheels.m, dtype=bool)
        only[flat] = False
        sure = machine_spread.spread(replace(mc, outside=mc.outside | only), n=samples,
                                     seed=spread.seed, with_limits=True)
        percentiles = {k: v[t, s, at] for k, v in sure.percentiles.items()}
        for v in percentiles.values():
            v[chosen < 0] = np.nan
        ranked_ci = percentiles["minimum_cone_index"][..., RANKED_PERCENTILE]
    else:
        ranked_ci = minimum_ci
    everywhere = (chosen >= 0).all(axis=1)
    with np.errstate(all="ignore"):
        # a limit the scan cannot give (NaN) counts as the hardest soil: worst
        softest = np.where(everywhere, np.nanmax(np.where(np.isnan(ranked_ci), np.inf,
                                                          ranked_ci), axis=1), np.nan)
        mean_energy = np.where(everywhere, energy.mean(axis=1), np.nan)
    order = tuple(int(i) for i in sorted(np.flatnonzero(everywhere),
                                         key=lambda i: (softest[i], mean_energy[i], i)))
    return Selection(machine, tires, soils, grid, r, probability, within, moving, chosen,
                     energy, minimum_q, minimum_ci, percentiles, softest, mean_energy, order,
                     int(samples or 0), None if spread is None else spread.seed)


def _subset(w, rows):
    """The machine cases ``rows`` of ``w``, as their own Wheels."""
    return machine_model.Wheels(tuple(mobility.take(a, rows) for a in w.args), w.wheels,
                                w.driven, w.required_pull[rows], w.grade_resistance[rows],
                                w.maximum_slip[rows])


# --------------------------------------------------------------------------- in words

def recommendation(sel):
    """Page one's answer in one or two sentences: the tire, its pressures, the runner-up
    and why it comes second; or why no tire serves."""
    names = [soil_name(x) for x in sel.soils]
    if not sel.order:
        closest = _closest(sel)
        return ("No candidate tire moves the machine on every soil at a pressure within "
                f"δ/h ≤ {sel.machine.maximum_deflection_ratio:.3g}"
                + (f" with probability ≥ {CONFIDENCE:.0%}" if sel.samples else "") + "."
                + (f" Closest: {closest}" if closest else ""))
    best = sel.order[0]
    text = (f"Use tire {tire_label(sel.tires[best])} at "
            + "; ".join(f"{_pressure_text(p)} on {n}"
                        for p, n in zip(sel.chosen_pressures(best), names)) + ".")
    second = runner_up(sel)
    return text + (" " + second if second else "")


def runner_up(sel):
    """Why the second tire of the ranking comes after the first; where no other tire
    moves on every soil, the one that moves on the most, and where it does not."""
    if len(sel.order) < 2:
        closest = _closest(sel)
        return (f"Runner-up: {closest}" if closest else
                "" if len(sel.tires) < 2 else "No other candidate moves on any of the soils.")
    a, b = sel.order[0], sel.order[1]
    what = "its 95th percentile of " if sel.samples else ""
    ci = lambda t: f"{sel.softest[t] / KGF_CM2:.3g} kgf/cm²"  # noqa: E731
    kj = lambda t: f"{sel.mean_energy[t] / 1000:.3g} kJ/m"  # noqa: E731
    if sel.softest[b] > sel.softest[a]:
        why = (f"it needs a firmer soil: {what}the minimum cone index on its hardest soil "
               f"is {ci(b)}, against {ci(a)}")
    else:
        why = (f"it crosses as soft a soil ({ci(b)}) but costs more: {kj(b)} on average "
               f"over the soils, against {kj(a)}")
    return f"Runner-up: {tire_label(sel.tires[b])}, because {why}."


def _closest(sel):
    """The unranked tire moving on the most soils, in words; "" where none moves at all."""
    rest = [t for t in range(len(sel.tires)) if t not in sel.order]
    if not rest:
        return ""
    b = max(rest, key=lambda t: ((sel.chosen[t] >= 0).sum(), -t))
    if not (sel.chosen[b] >= 0).any():
        return ""
    fails = [soil_name(x) for x, c in zip(sel.soils, sel.chosen[b]) if c < 0]
    return (f"{tire_label(sel.tires[b])}, which moves on {(sel.chosen[b] >= 0).sum()} of the "
            f"{len(sel.soils)} soils, not on {', '.join(fails)}.")


# --------------------------------------------------------------------------- the table

def target_unit(unit, system):
    """A column's unit in ``system`` ("si" or "paper"). The paper has no energy unit:
    kgf·m per metre, as its torques are kgf·m."""
    from .units import paper_unit  # lazy: with the table only

    if system != "paper":
        return unit
    return PAPER_ENERGY if unit == "J/m" else paper_unit(unit)


def soil_name(soil):
    return paper.soil_label(soil.ident) if soil.ident else soil.label


def frame(sel, system="si"):
    """The selection as a table: one row per tire × soil, ranked tires first (best
    first), then the others; columns ``name [unit]`` in SI or the paper's units."""
    import pandas as pd     # lazy: pandas only for the table, not for the ranking

    from .units import convert  # lazy: with the table only

    T, S = sel.chosen.shape
    order = list(sel.order) + [t for t in range(T) if t not in sel.order]
    t = np.repeat(order, S)
    s = np.tile(np.arange(S), T)
    at = np.maximum(sel.chosen[t, s], 0)
    none = sel.chosen[t, s] < 0
    r = sel.result
    data = {}

    def put(name, values, unit):
        target = target_unit(unit, system)
        values = np.where(none, np.nan, np.asarray(values, dtype=float)) if np.ndim(
            values) == 1 and len(values) == len(t) else values
        data[f"{name} [{target or '-'}]"] = convert(values, unit, target)

    data["rank [-]"] = [int(sel.ranked[i]) or "" for i in t]
    data["tire [-]"] = [tire_label(sel.tires[i]) for i in t]
    data["soil [-]"] = [sel.soils[j].ident or sel.soils[j].label for j in s]
    pressure = sel.pressures[at]
    if sel.per_axle:
        for a in range(pressure.shape[1]):
            put(f"inflation_pressure_axle_{a + 1}", pressure[:, a], "Pa")
    else:
        put("inflation_pressure", pressure, "Pa")
    data["state [-]"] = np.where(none, "", r.state[t, s, at])
    if sel.probability is not None:
        put("probability_moves", sel.probability[t, s, at], "")
    put("operating_slip", r.operating_slip[t, s, at], "")
    put("energy_per_metre" if sel.machine.driven else "towing_force",
        sel.energy[t, s], "J/m" if sel.machine.driven else "N")
    put("tractive_efficiency", r.tractive_efficiency[t, s, at], "")
    # fmax: NaN where every axle's is (a tire outside the model), without a warning
    put("deflection_ratio", np.fmax.reduce(r.axles["deflection_ratio"][:, t, s, at], axis=0),
        "")
    put("minimum_cone_index", sel.minimum_cone_index[t, s], "Pa")
    put("minimum_q", sel.minimum_q[t, s], "Pa")
    for name, values in sel.percentiles.items():
        for k, label in enumerate(("p05", "p50", "p95")):
            put(f"{name}_{label}", values[t, s, k], "Pa")
    data["pressures_within_deflection [-]"] = sel.within[t, s].sum(axis=-1)
    data["pressures_moving [-]"] = sel.moving[t, s].sum(axis=-1)
    put("softest_soil_cone_index", sel.softest[t], "Pa")
    put("mean_energy_per_metre" if sel.machine.driven else "mean_towing_force",
        sel.mean_energy[t], "J/m" if sel.machine.driven else "N")
    data["notes [-]"] = [sel.why_not(i, j) or r.notes[i, j, sel.chosen[i, j]]
                         for i, j in zip(t, s)]
    return pd.DataFrame(data)
