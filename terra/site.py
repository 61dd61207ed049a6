"""A machine on a site: each point's go/no-go, and how much of the site is no-go.

A site's points (:func:`terra.io.site.read_site`) are soils like any other: the machine,
every axle on one tire, is tried on each point at each pressure it is given, through
:func:`terra.selection.select`, and a point is **go** where the machine moves there at
one of those pressures with every axle's δ/h within the limit (with uncertainty: moves
with probability ≥ 95 %). The pressure of a go point is the one of least energy per metre
among those: where the operator, setting the schedule's pressures, would run. Given a
:class:`~terra.selection.Selection`, :func:`on_site` takes its recommended tire and the
pressures of that tire's inflation schedule.

The share no-go is of the site's **area** where the points form a full regular grid
(equal cells on x/y; on lat/lon each cell weighted by cos(lat), its area on the sphere),
else of its **points**.

>>> from terra.io.machine import Machine, Axle, Spec
>>> from terra.io.site import Site
>>> from terra.units import KGF, KGF_CM2
>>> dumper = Machine("dumper", (Axle(2, 3500 * KGF, False, 0, np.nan),
...                             Axle(2, 4500 * KGF, True, 0, np.nan)),
...                  (Spec("tire", "23.5-25-12PR-Y103"),), np.nan, (1.2 * KGF_CM2,) * 2)
>>> q = np.array([1.0, 2.0, 3.0, 4.0]) * KGF_CM2
>>> soils = tuple(Spec("soil", "volcanic-clay-w98.2", (("q", v),)) for v in q)
>>> site = Site("synthetic", np.arange(1, 5), ("",) * 4, np.array([0., 1, 0, 1]),
...             np.array([0., 0, 1, 1]), False, soils, ("",) * 4, q, q, np.zeros(4, bool))
>>> r = on_site(dumper, site, "23.5-25-12PR-Y103", np.array([1.2 * KGF_CM2]))
>>> r.go.tolist(), r.share_no_go, r.share_of
([False, True, True, True], 0.25, 'area')
"""

from dataclasses import dataclass

import numpy as np

from . import selection
from .io.machine import spec

#: Relative tolerance on a grid's spacing: coordinates written to a few decimals.
GRID_TOLERANCE = 1e-6


@dataclass(frozen=True)
class SiteResult:
    """The machine on each point of a site (arrays in the site's point order)."""

    site: object
    tire: object                #: the tire Spec on every axle
    pressures: np.ndarray       #: the pressures tried [Pa], (P,) or (P, A)
    selection: object           #: the Selection over the points as soils (one tire)
    go: np.ndarray              #: (N,) moves at one of the pressures
    probability: np.ndarray     #: (N,) probability of moving there, or None
    pressure: np.ndarray        #: (N,) or (N, A) the pressure set there [Pa]; the
                                #: closest one at a no-go point
    state: np.ndarray           #: (N,) the machine's state there
    grid: tuple                 #: (x values, y values, (N,) cell index) or None
    weights: np.ndarray         #: (N,) each point's share of the site
    share_no_go: float

    @property
    def share_of(self):
        return "area" if self.grid is not None else "points"

    @property
    def why(self):
        """(N,) why each no-go point is no-go ("" at a go point)."""
        return np.array([self.selection.why_not(0, s) for s in range(len(self.go))],
                        dtype=object)


def on_site(machine, site, tire, pressures, samples=None, seed=None):
    """The :class:`SiteResult` of ``machine`` with ``tire`` (a Spec or Table 1 id) on every
    axle at ``pressures`` [Pa] on ``site``'s points; ``samples``: with uncertainty."""
    tire = tire if not isinstance(tire, str) else spec("tire", tire, "tire")
    sel = selection.select(machine, site.soils, pressures, [tire], samples=samples,
                           seed=seed, with_limits=False)
    chosen = sel.chosen[0]
    if sel.probability is not None:
        closest = np.where(sel.within[0], sel.probability[0], -1.0)
    else:
        pull = np.nan_to_num(sel.result.drawbar_pull[0], nan=-np.inf)
        closest = np.where(sel.within[0], pull, -np.inf)
    at = np.where(chosen >= 0, chosen, np.argmax(closest, axis=1))
    n = np.arange(len(chosen))
    probability = None if sel.probability is None else sel.probability[0, n, at]
    grid = grid_of(site.x, site.y)
    weights = np.ones(len(n)) if grid is None or not site.geographic else np.cos(
        np.radians(site.y))
    weights = weights / weights.sum()
    go = chosen >= 0
    return SiteResult(site, tire, sel.pressures, sel, go, probability, sel.pressures[at],
                      sel.result.state[0, n, at], grid, weights, float(weights[~go].sum()))


def site_tire(sel):
    """The tire a site map is drawn for: the recommended one; where none is ranked, the
    one moving on the most soils (the first on a tie)."""
    if sel.order:
        return sel.order[0]
    return max(range(len(sel.tires)), key=lambda t: ((sel.chosen[t] >= 0).sum(), -t))


def schedule_pressures(sel, t):
    """The distinct pressures of tire ``t``'s inflation schedule, lowest first; every
    pressure tried where it has none."""
    used = np.unique(sel.chosen[t][sel.chosen[t] >= 0])
    return sel.pressures[used] if used.size else sel.pressures


def for_selection(sel, site, samples=None, seed=None):
    """:func:`on_site` for the selection's site tire at its schedule's pressures."""
    t = site_tire(sel)
    return on_site(sel.machine, site, sel.tires[t], schedule_pressures(sel, t),
                   samples=samples, seed=seed)


def grid_of(x, y):
    """``(x values, y values, cell index)`` where the points are every node of a regular
    grid, each once; None otherwise. The cell index is ``j * len(x values) + i``."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    axes = []
    for v in (x, y):
        values = np.unique(v)
        if values.size < 2:
            return None
        step = np.diff(values)
        if not np.allclose(step, step[0], rtol=GRID_TOLERANCE, atol=0.0):
            return None
        axes.append(values)
    xs, ys = axes
    if xs.size * ys.size != x.size:
        return None
    cell = np.searchsorted(ys, y) * xs.size + np.searchsorted(xs, x)
    if np.unique(cell).size != cell.size:
        return None
    return xs, ys, cell


def frame(result, system="si"):
    """One row per point: where, its soil, and the machine there; ``name [unit]``."""
    import pandas as pd  # lazy: pandas for the table only

    from .units import convert  # lazy: with the table only

    site = result.site
    data = {}

    def put(name, values, unit):
        target = selection.target_unit(unit, system)
        data[f"{name} [{target or '-'}]"] = convert(np.asarray(values, dtype=float), unit,
                                                    target)

    data["row [-]"] = site.rows
    data["point [-]"] = list(site.points)
    if site.geographic:
        data["lat [deg]"], data["lon [deg]"] = site.y, site.x
    else:
        data["x [m]"], data["y [m]"] = site.x, site.y
    data["soil [-]"] = [s.ident for s in site.soils]
    data["soil_basis [-]"] = list(site.basis)
    put("cone_index", site.cone_index, "Pa")
    put("q", site.q, "Pa")
    data["tire [-]"] = selection.tire_label(result.tire)
    data["go [-]"] = np.where(result.go, "go", "no-go")
    data["state [-]"] = result.state
    if result.probability is not None:
        put("probability_moves", result.probability, "")
    pressure = np.asarray(result.pressure, dtype=float)
    if pressure.ndim == 2:
        for a in range(pressure.shape[1]):
            put(f"inflation_pressure_axle_{a + 1}", pressure[:, a], "Pa")
    else:
        put("inflation_pressure", pressure, "Pa")
    r, s = result.selection.result, np.arange(len(result.go))
    at = np.maximum(result.selection.chosen[0], 0)
    put("operating_slip", np.where(result.go, r.operating_slip[0, s, at], np.nan), "")
    driven = result.selection.machine.driven
    put("energy_per_metre" if driven else "towing_force",
        np.where(result.go, result.selection.energy[0], np.nan), "J/m" if driven else "N")
    data["notes [-]"] = result.why
    return pd.DataFrame(data)


__all__ = ["SiteResult", "for_selection", "frame", "grid_of", "on_site", "schedule_pressures",
           "site_tire"]
