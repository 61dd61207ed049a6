"""Will it move? A design report's mobility limits and its two go/no-go maps.

For the case's tire at its load and inflation pressure, on its soil type with only the
strength varied (:mod:`terra.mobility`): the softest soil it crosses towed and
self-propelled, how sure that is (:mod:`terra.mobility_spread`), and two maps of the four
outcomes over cone index × load and cone index × inflation pressure, with the probability
of self-propelling and the cone-index models' limits
(:func:`terra.crosscheck.minimum_cone_index`). The wording is
:mod:`terra.reports.mobility_text`; the figures are here.

Each map row is one load (or pressure) and its cells the cone indices, q from eq. 31:
every cell of a map is one vectorised call of the model.

>>> from terra.reports.design import build_case, design
>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
...                       inflation_pressure="1.2 kgf/cm**2"))
>>> c = case_limits(d, n=None)
>>> round(float(c.mobility.minimum_cone_index_self_propelled[0]) / KGF_CM2, 2), c.self_here
(2.3, True)
"""

import re
from dataclasses import dataclass, fields

import numpy as np

from .. import crosscheck, mobility as mb, mobility_spread
from ..equations.cone_index import cone_index_from_radial_stress, radial_stress_from_cone_index
from ..io import cases
from ..model import rigid_ground
from ..uncertainty import case_ranges, outside_model
from ..units import KGF, KGF_CM2
from .design import BAND_SEED, pressure_grid

#: Rows and columns of each map (loads or pressures × cone indices).
MAP_CELLS = 25
#: Samples of the uncertain inputs behind the maps' probability contours, and behind the
#: summary's "with 95 % confidence" (the same seed as the report's bands).
MAP_SAMPLES = 200
LIMIT_SAMPLES = MAP_SAMPLES
#: The load map's rows: the case's load times 2^x, x from −2 to 1, so that one row is the
#: case itself.
MAP_SPAN = (-2.0, 1.0)
#: The probability of self-propelling is computed on every second row (the case's among
#: them) and column, the contours drawn over those cells.
PROBABILITY_STRIDE = 2
#: The contours drawn of the probability of self-propelling.
CONTOURS = (0.05, 0.5, 0.95)
#: Outcome of a map cell; OUTSIDE where δ on rigid ground reaches the radius (or R0/W ≥ 1).
NEITHER, TOWED_ONLY, SELF_ONLY, BOTH, OUTSIDE = 0, 1, 2, 3, -1
#: The direct rigid-ground inputs a map holds fixed along its axis.
DIRECT = ("deflection", "rigid_rolling_resistance_coefficient")


@dataclass(frozen=True)
class CaseLimits:
    """The case's own limits, operating point and how sure (SI; arrays of shape (1,))."""

    demand: mb.Demand
    mobility: mb.Mobility
    spread: object          #: terra.mobility_spread.MobilitySpread, or None
    cone_index: float       #: the case's q as CI, eq. 31 inverted: where the maps place it [Pa]
    measured: float         #: the soil's own CI (given or Table 2) [Pa]; NaN where none
    towed_here: bool        #: moves towed on its own soil
    self_here: bool         #: self-propels on its own soil
    slip_assumed: bool      #: maximum_slip is the default, an assumption

    def value(self, name):
        """A scalar of :class:`terra.mobility.Mobility` (or of the demand)."""
        source = self.demand if name in (f.name for f in fields(mb.Demand)) else self.mobility
        return float(np.asarray(getattr(source, name))[0])

    def percentile(self, name, i):
        """p05 (i = 0), p50 (1) or p95 (2) of a limit; NaN without uncertainty."""
        return np.nan if self.spread is None else float(self.spread.percentiles[name][0][i])


def case_demand(d):
    """What the case's tire must do (:class:`terra.mobility.Demand`, shape (1,))."""
    return mb.table_demand(d.table)


def case_mobility(d, demand=None, maps=None):
    """:class:`terra.mobility.Mobility` of the case (:func:`terra.mobility.mobility`); with
    ``maps`` (:func:`mobility_maps`) its limits are their case row's, the same numbers
    (each case's limits are its own, whatever is computed with it)."""
    demand = case_demand(d) if demand is None else demand
    row = None if maps is None else maps[0].case_row
    if row is None:
        return mb.mobility(d.arguments, demand)
    args = mb.flat_arguments(d.arguments)
    slip, te, operating_notes = mb.operating_point(args, demand)
    best, best_slip = mb.best_efficiency(args)
    notes = "; ".join(list(maps[0].limit_notes[row]) + operating_notes[0])
    return mb.Mobility(maps[0].towed_q[[row]], maps[0].self_q[[row]], slip, te, best, best_slip,
                       np.array([notes], dtype=object))


def case_limits(d, n=LIMIT_SAMPLES, seed=BAND_SEED, maps=None):
    """The case's :class:`CaseLimits`; with ``n`` samples (None: none) their percentiles;
    ``maps`` (:func:`mobility_maps`) saves computing its limits again."""
    demand = case_demand(d)
    args = mb.flat_arguments(d.arguments)
    spread = None if not n else mobility_spread.spread_arguments(
        d.arguments, case_ranges(d.table), demand, n, seed)
    towed, driven = mb.moves_at(args, demand, args[1].radial_stress)
    return CaseLimits(demand, case_mobility(d, demand, maps), spread, own_cone_index(d),
                      float(d.table.values["cone_index"][0]), bool(towed[0]), bool(driven[0]),
                      "maximum_slip" not in d.inputs)


def own_cone_index(d):
    """The case's q as a cone index, eq. 31 inverted [Pa]: on the scale of the limits,
    which are the q limits so converted (a soil's measured CI may lie off eq. 31)."""
    return float(cone_index_from_radial_stress(d.value("q")))


@dataclass(frozen=True)
class MobilityMap:
    """One go/no-go map: the outcome of every cell (rows: ``axis`` values, columns: CI)."""

    axis: str                 #: "load" or "inflation_pressure"
    values: np.ndarray        #: (rows,) SI
    cone_index: np.ndarray    #: (columns,) [Pa]
    outcome: np.ndarray       #: (rows, columns): NEITHER, TOWED_ONLY, SELF_ONLY, BOTH, OUTSIDE
    probability: np.ndarray   #: (rows, columns) of self-propelling; NaN where not computed
    towed_q: np.ndarray       #: (rows,) minimum_q_towed [Pa], NaN: none in the scan
    self_q: np.ndarray        #: (rows,) minimum_q_self_propelled [Pa]
    limit_notes: list         #: (rows,) each row's notes on its limits (terra.mobility)
    peers: dict               #: model key → (rows,) its minimum cone index [Pa]
    peer_notes: list          #: the peers' notes, one per model and reason (its first row's)
    held: tuple               #: direct inputs held fixed along the axis (δ, R0/W)
    case: tuple               #: (CI [Pa], the case's value of ``axis``)
    own_soil: np.ndarray      #: (rows,) self-propels on the case's own soil (its own q)
    samples: int
    seed: int

    @property
    def case_row(self):
        """The row that is the case itself (its own load or pressure), or None."""
        at = np.flatnonzero(self.values == self.case[1])
        return int(at[0]) if at.size else None

    @property
    def towed_limit(self):
        """minimum_cone_index_towed of each row [Pa] (eq. 31 inverted)."""
        return cone_index_from_radial_stress(self.towed_q)

    @property
    def self_limit(self):
        """minimum_cone_index_self_propelled of each row [Pa]."""
        return cone_index_from_radial_stress(self.self_q)


def map_values(d, axis, rows=MAP_CELLS):
    """A map's rows [SI], one of them the case's own value, exactly.

    Loads: the case's times 2^x, x evenly from −2 to 1. Inflation pressures: over the
    range of the report's pressure curve (:func:`terra.reports.design.pressure_grid`, so
    that page one's pressures and the map's agree), geometric on either side of the
    case's own.
    """
    own = d.value(axis)
    if axis == "load":
        return own * 2.0 ** np.linspace(*MAP_SPAN, rows)
    low, high = pressure_grid(d, 2)
    below = int(round((rows - 1) * np.log(own / low) / np.log(high / low)))
    below = min(max(below, 1), rows - 2)
    return np.r_[np.geomspace(low, own, below + 1)[:-1], np.geomspace(own, high, rows - below)]


def _row_limits(args, demand, inside):
    """(towed, self-propelled) q limits of the rows ``inside`` [Pa] (NaN elsewhere), and
    each row's notes (terra.mobility.limits)."""
    out = np.full((2, len(inside)), np.nan)
    notes = [[] for _ in inside]
    rows = np.flatnonzero(inside)
    if rows.size:
        q_towed, q_self, found = mb.limits(mb.take(args, rows), _demand_rows(demand, rows.size))
        out[:, rows] = q_towed, q_self
        for i, n in zip(rows, found):
            notes[i] = n
    return out[0], out[1], notes


def _demand_rows(demand, m):
    """The case's demand for m rows or cells."""
    return mb.Demand(*(np.repeat(np.asarray(getattr(demand, f.name))[:1], m)
                       for f in fields(mb.Demand)))


def _peers(d, args, demand):
    """Each cone-index model's limit per row [Pa] (δ of eq. 14 at the row's load and
    pressure), and each row's notes on them."""
    deflection, _ = rigid_ground(args[0], args[2])
    height = d.value("section_height") if "section_height" in d.inputs else np.nan
    check = crosscheck.minimum_cone_index(
        float(demand.required_pull[0]), float(demand.maximum_slip[0]), args[0].width,
        args[0].diameter, args[2], deflection, height)
    return {key: np.asarray(check.values[column]) for key, (column, _, _)
            in crosscheck.PEER_LIMIT_COLUMNS.items()}, np.asarray(check.notes, dtype=object)


def _distinct(notes):
    """The rows' notes, one per model and reason: the first row's wording of each."""
    out = []
    for text in notes:
        for note in str(text).split("; "):
            kind = re.sub(r"[\d.]+", "", note)
            if note and kind not in (re.sub(r"[\d.]+", "", n) for n in out):
                out.append(note)
    return out


def ci_range(d, limits, own):
    """The cone indices [Pa] a map spans: both limits at every row in view, and the case's
    own CI, from 0.75× the softest to 1.3× the firmest; within the scan of
    :data:`terra.mobility.Q_SCAN` and at most 4× the case's own figures."""
    scan = cone_index_from_radial_stress(np.array(mb.Q_SCAN))
    values = np.asarray(limits, dtype=float).ravel()
    values = values[np.isfinite(values)]
    case = [v for v in own if np.isfinite(v)]
    low = min([*values, *case], default=scan[0])
    high = max([*values, *case], default=scan[1])
    high = min(high, 4.0 * max(case)) if case else high
    low = max(scan[0], 0.75 * low)
    return low, min(scan[1], max(1.3 * high, 1.5 * low))


def mobility_maps(d, cells=MAP_CELLS, samples=MAP_SAMPLES, seed=BAND_SEED):
    """The two maps, over cone index × load and × inflation pressure, on one CI range.

    Both maps' rows are computed together: their limits in one call of
    :func:`terra.mobility.limits`, every cell in one of :func:`terra.mobility.moves_at`
    (with a last column at the case's own q, for :attr:`MobilityMap.own_soil`), and the
    probability of self-propelling, on every :data:`PROBABILITY_STRIDE`-th row and
    column, in one of :func:`terra.mobility_spread.probability_self_propelled`.
    ``samples`` = 0 leaves out the probability. Returns ``(load_map, pressure_map)``.
    """
    demand = case_demand(d)
    axes = ("load", "inflation_pressure")
    values = [map_values(d, axis, cells) for axis in axes]
    load = np.r_[values[0], np.full(cells, d.value("load"))]
    pressure = np.r_[np.full(cells, d.value("inflation_pressure")), values[1]]
    args = mb.flat_arguments(cases.replaced(d.arguments, load=load, inflation_pressure=pressure))
    _, bad = outside_model(args[0], args[2])
    inside = np.flatnonzero(~np.asarray(bad))
    towed_q, self_q, limit_notes = _row_limits(args, demand, ~np.asarray(bad))
    ci = np.geomspace(*ci_range(d, cone_index_from_radial_stress(np.r_[towed_q, self_q]),
                                [own_cone_index(d)]), cells)
    outcome = np.full((2 * cells, cells), OUTSIDE)
    own_soil = np.zeros(2 * cells, dtype=bool)
    probability = np.full(outcome.shape, np.nan)
    if inside.size:
        sub = mb.take(args, inside)
        q = np.c_[np.broadcast_to(radial_stress_from_cone_index(ci), (inside.size, cells)),
                  sub[1].radial_stress]
        towed, driven = mb.moves_at(sub, _demand_rows(demand, inside.size), q)
        outcome[inside] = np.where(towed[:, :-1], TOWED_ONLY, NEITHER) + 2 * driven[:, :-1]
        own_soil[inside] = driven[:, -1]
        rows = inside[inside % cells % PROBABILITY_STRIDE == 0]
        columns = np.arange(0, cells, PROBABILITY_STRIDE)
        if samples and rows.size:
            cell = np.repeat(rows, columns.size)
            p = mobility_spread.probability_self_propelled(
                mb.take(args, cell), case_ranges(d.table).repeat(cell.size),
                _demand_rows(demand, cell.size), samples, seed,
                cone_index=np.tile(ci[columns], rows.size))
            probability[np.ix_(rows, columns)] = p.reshape(rows.size, columns.size)
    peers, notes = _peers(d, args, demand)
    held = tuple(n for n in DIRECT if n in d.inputs)
    out = []
    for i, axis in enumerate(axes):
        part = slice(i * cells, (i + 1) * cells)
        out.append(MobilityMap(axis, values[i], ci, outcome[part], probability[part],
                               towed_q[part], self_q[part], limit_notes[part],
                               {k: v[part] for k, v in peers.items()},
                               _distinct(notes[part]), held, (own_cone_index(d), d.value(axis)),
                               own_soil[part], samples, seed))
    return tuple(out)


def pressures_self_propelling(pressure_map):
    """The pressures [Pa] of the pressure map at which the tire self-propels on its own
    soil, as ``(intervals of the map's values, (lowest, highest) of the map)``."""
    values, ok = pressure_map.values, pressure_map.own_soil
    intervals, start = [], None
    for i, good in enumerate(ok):
        if good and start is None:
            start = values[i]
        if start is not None and (not good or i == len(ok) - 1):
            intervals.append((float(start), float(values[i] if good else values[i - 1])))
            start = None
    return intervals, (float(values[0]), float(values[-1]))


# --------------------------------------------------------------------------- the figure

#: The four outcomes' colours (pale: the lines drawn on them stay legible), and OUTSIDE's.
OUTCOME_COLOURS = {BOTH: "#bfe3b4", SELF_ONLY: "#b3d3ec", TOWED_ONLY: "#f5d79a",
                   NEITHER: "#f2b8ad", OUTSIDE: "#dcdcdc"}
OUTCOME_LABELS = {BOTH: "moves towed and self-propels", SELF_ONLY: "self-propels only",
                  TOWED_ONLY: "moves towed only", NEITHER: "neither",
                  OUTSIDE: "outside the model (δ ≥ r)"}
#: Line styles of the probability contours, by level.
CONTOUR_STYLES = {0.05: ":", 0.5: "--", 0.95: "-"}


def _log_ticks(low, high):
    """Round values for a log axis from ``low`` to ``high``: 1-2-5 per decade, or 1, 1.5,
    2, 3, 5, 7 where the axis spans less than a decade and a half."""
    steps = (1, 2, 5) if high / low > 30 else (1, 1.5, 2, 3, 5, 7)
    decades = range(int(np.floor(np.log10(low))), int(np.ceil(np.log10(high))) + 1)
    return [v for e in decades for m in steps if low <= (v := m * 10.0 ** e) <= high]


def _edges(values):
    """Cell edges of geometrically spaced centres: their geometric midpoints."""
    mid = np.sqrt(values[1:] * values[:-1])
    return np.r_[values[0] ** 2 / mid[0], mid, values[-1] ** 2 / mid[-1]]


def _panel(ax, m, scale, label):
    """One map on ``ax``: outcomes, probability contours, limits, peers, the case."""
    from matplotlib.colors import BoundaryNorm, ListedColormap  # lazy: matplotlib, figures only

    from .plots import MODEL_COLOURS  # lazy: plots imports design; kept out of the numbers

    keys = sorted(OUTCOME_COLOURS)
    cmap = ListedColormap([OUTCOME_COLOURS[k] for k in keys])
    norm = BoundaryNorm(np.arange(len(keys) + 1) - 1.5, cmap.N)
    x, y = m.cone_index / KGF_CM2, m.values * scale
    ax.pcolormesh(_edges(x), _edges(y), m.outcome, cmap=cmap, norm=norm, shading="flat",
                  rasterized=True)
    rows, columns = (np.isfinite(m.probability).any(axis=a) for a in (1, 0))
    if rows.sum() >= 2 and np.nanmax(m.probability) > min(CONTOURS) \
            and np.nanmin(m.probability) < max(CONTOURS):
        ax.contour(x[columns], y[rows], m.probability[np.ix_(rows, columns)],
                   levels=list(CONTOURS),
                   colors="#1c3d5a", linewidths=0.9,
                   linestyles=[CONTOUR_STYLES[c] for c in CONTOURS])
    ax.plot(m.self_limit / KGF_CM2, y, color="k", lw=1.4)
    ax.plot(m.towed_limit / KGF_CM2, y, color="k", lw=1.0, ls=(0, (4, 2)))
    for key, values in m.peers.items():
        ax.plot(values / KGF_CM2, y, color=MODEL_COLOURS[key], lw=1.3)
    ax.plot(m.case[0] / KGF_CM2, m.case[1] * scale, marker="*", ms=11, color="k", mec="w",
            mew=0.8, ls="none")
    ax.set_xscale("log")
    ax.set_yscale("log")             # the rows are geometric: each as tall as the next
    ax.set_xlim(x[0] / (x[1] / x[0]) ** 0.5, x[-1] * (x[1] / x[0]) ** 0.5)
    ax.set_ylim(_edges(y)[0], _edges(y)[-1])
    for limits, set_ticks in ((ax.get_xlim(), ax.set_xticks), (ax.get_ylim(), ax.set_yticks)):
        ticks = _log_ticks(*limits)
        set_ticks(ticks, [f"{t:,.0f}" if t >= 100 else f"{t:g}" for t in ticks])
        set_ticks([], minor=True)
    ax.set_xlabel("cone index CI [kgf/cm²]")
    ax.set_ylabel(label)


def maps_figure(d, maps, limits=None):
    """The two go/no-go maps side by side, with one legend below them.

    ``maps`` from :func:`mobility_maps`; ``limits`` (:class:`CaseLimits`) only for the
    legend's wording of the demand. Raises ValueError where no cell could be computed.
    """
    import matplotlib.pyplot as plt  # lazy: matplotlib, figures only
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from .plots import MODEL_COLOURS, _margins  # lazy: as in _panel

    if all((m.outcome == OUTSIDE).all() for m in maps):
        raise ValueError("the deflection on rigid ground reaches the radius at every load and "
                         "pressure of the maps, so there is nothing to map")
    demand = case_demand(d) if limits is None else limits.demand
    fig, axes = plt.subplots(1, 2, figsize=(7.5, 3.8))
    load, pressure = maps
    _panel(axes[0], load, 1 / KGF, "load W [kgf]")
    _panel(axes[1], pressure, 1 / KGF_CM2, "inflation pressure pi [kgf/cm²]")
    axes[0].set_title(f"Over load, at pi = {d.value('inflation_pressure') / KGF_CM2:.3g} "
                      "kgf/cm²", fontsize=8.5, y=1.0)
    axes[1].set_title(f"Over inflation pressure, at W = {d.value('load') / KGF:,.0f} kgf",
                      fontsize=8.5, y=1.0)
    handles = [Patch(color=OUTCOME_COLOURS[k], label=OUTCOME_LABELS[k])
               for k in (BOTH, SELF_ONLY, TOWED_ONLY, NEITHER)]
    if any((m.outcome == OUTSIDE).any() for m in maps):
        handles.append(Patch(color=OUTCOME_COLOURS[OUTSIDE], label=OUTCOME_LABELS[OUTSIDE]))
    handles += [Line2D([], [], color="k", lw=1.4, label="Fujimoto: self-propelled limit"),
                Line2D([], [], color="k", lw=1.0, ls=(0, (4, 2)), label="Fujimoto: towed limit")]
    if load.samples and np.isfinite(load.probability).any():
        handles += [Line2D([], [], color="#1c3d5a", lw=0.9, ls=CONTOUR_STYLES[c],
                           label=f"P(self-propels) = {100 * c:.0f} %") for c in CONTOURS]
    handles += [Line2D([], [], color=MODEL_COLOURS[k], lw=1.3,
                       label=f"{crosscheck.SHORT[k]} limit (empirical)")
                for k in load.peers if np.isfinite(np.r_[load.peers[k], pressure.peers[k]]).any()]
    handles.append(Line2D([], [], marker="*", ms=10, color="k", ls="none", label="this case"))
    smax, pull = float(demand.maximum_slip[0]), float(demand.required_pull[0])
    what = f"self-propels: at most {100 * smax:.3g} % slip" + (
        f", pulling {pull / KGF:,.0f} kgf" if pull > 0 else "") + "; CI → q by eq. 31" + (
        "; δ and R0/W held as given" if load.held else "")
    fig.legend(handles=handles, loc="lower center", ncol=4, fontsize=7, frameon=False,
               handlelength=2.0, columnspacing=1.0, title=what, title_fontsize=7.5)
    _margins(fig, left=0.75, right=0.15, top=0.3, bottom=1.35)
    fig.subplots_adjust(wspace=0.3)
    return fig


__all__ = ["BOTH", "CONTOURS", "CaseLimits", "LIMIT_SAMPLES", "MAP_CELLS",
           "MAP_SAMPLES", "MobilityMap", "NEITHER", "OUTSIDE", "SELF_ONLY", "TOWED_ONLY",
           "case_limits", "case_mobility", "ci_range", "map_values", "maps_figure", "mobility_maps",
           "pressures_self_propelling"]
