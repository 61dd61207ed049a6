"""A site's go/no-go map for the selection report, from a :class:`terra.site.SiteResult`.

Points that form a full regular grid are drawn as a raster of cells, any others as
markers. With uncertainty each point is coloured by the probability that the machine
moves there; without, by the machine's state. No-go points are hatched (cells) or
crossed (markers), so the map reads in grey print too. Faint lines of equal cone index
show the soil under the colours.

>>> import numpy as np
>>> from terra.io.machine import read_machine
>>> from terra.io.site import read_site
>>> from terra.selection import select
>>> from terra.site import for_selection
>>> sel = select(read_machine("examples/dumper.yaml"), ["volcanic-clay-w98.2"],
...              tires=["66x43-25-6PR-SupTG"])
>>> r = for_selection(sel, read_site("examples/site-synthetic.csv"))
>>> print(site_lines(r)[0])  # doctest: +ELLIPSIS
Site: site-synthetic.csv, 425 points (a 25 × 17 grid at 25 × 25 m), synthetic example: not measured.
"""

from pathlib import Path

import numpy as np

from ..io.paper import soil_label
from ..selection import CONFIDENCE, tire_label
from ..units import KGF_CM2
from .style import percent

#: The machine's states and their colours on a map without uncertainty.
STATE_COLOURS = {"moves": "#2ca02c", "moves only without its required pull": "#ffbf47",
                 "needs a tractor": "#ffbf47", "immobilised": "#d62728"}
OTHER_COLOUR = "#b0b0b0"
HATCH = "////"


def site_lines(result):
    """The site section's lines: the site, the tire and pressures, the share no-go."""
    site = result.site
    grid = result.grid
    where = f"{len(site)} points"
    if grid is not None:
        xs, ys, _ = grid
        unit = "°" if site.geographic else " m"
        where += (f" (a {xs.size} × {ys.size} grid at {xs[1] - xs[0]:.3g} × "
                  f"{ys[1] - ys[0]:.3g}{unit})")
    source = site.source
    p = np.atleast_1d(np.unique(np.round(np.asarray(result.pressures, float) / KGF_CM2, 3),
                                axis=0))
    pressures = ", ".join(" / ".join(f"{v:.3g}" for v in np.atleast_1d(x)) for x in p)
    sure = (f" with probability ≥ {percent(CONFIDENCE)} ({result.selection.samples} samples)"
            if result.probability is not None else "")
    lines = [
        f"Site: {Path(site.path).name}, {where}" + (f", {source}" if source else "") + ".",
        f"Tire {tire_label(result.tire)} on every axle, at the pressures of its inflation "
        f"schedule ({pressures} kgf/cm²): at each point the one of least energy at which "
        f"the machine moves{sure}.",
        f"No-go on {percent(result.share_no_go)} of the site's {result.share_of}"
        + (" (equal cells)" if result.share_of == "area" and not site.geographic else "")
        + (" (cells weighted by cos(lat))" if result.share_of == "area" and site.geographic
           else "") + f": {int((~result.go).sum())} of {len(site)} points."]
    if site.interpolated.any():
        kinds = sorted({b.split(",")[0] for b, i in zip(site.basis, site.interpolated) if i})
        lines.append(f"Soil at {int(site.interpolated.sum())} points from its type and water "
                     f"content ({', '.join(kinds)}): c′ and φ′ interpolated in w between "
                     "Table 2's soils of that type, K and the uncertainty ranges from the "
                     "nearest of them (an estimate).")
    elif site.soils:
        lines.append("Soil at each point: " + ", ".join(sorted({soil_label(s.ident)
                                                                for s in site.soils})) + ".")
    return lines


def boundary(result):
    """(largest CI of a no-go point, smallest CI of a go point) [Pa], NaN where none."""
    ci = result.site.cone_index
    worst_go = ci[~result.go].max() if (~result.go).any() else np.nan
    best = ci[result.go].min() if result.go.any() else np.nan
    return worst_go, best


def plot_site(result):
    """The map: cells or markers coloured by probability or state, no-go hatched."""
    import matplotlib.pyplot as plt   # lazy: matplotlib for the figure only
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    site = result.site
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    colours = [STATE_COLOURS.get(s, OTHER_COLOUR) for s in result.state]
    probability = result.probability
    handles = []
    if result.grid is not None:
        xs, ys, cell = result.grid
        ex, ey = _edges(xs), _edges(ys)
        if probability is not None:
            z = np.full(xs.size * ys.size, np.nan)
            z[cell] = probability
            mesh = ax.pcolormesh(ex, ey, z.reshape(ys.size, xs.size), cmap="RdYlGn",
                                 vmin=0.0, vmax=1.0, shading="flat")
            fig.colorbar(mesh, ax=ax, label="Probability of moving", shrink=0.85)
        else:
            states = list(dict.fromkeys(result.state))
            z = np.full(xs.size * ys.size, np.nan)
            z[cell] = [states.index(s) for s in result.state]
            cmap = ListedColormap([STATE_COLOURS.get(s, OTHER_COLOUR) for s in states])
            ax.pcolormesh(ex, ey, z.reshape(ys.size, xs.size), cmap=cmap, vmin=-0.5,
                          vmax=len(states) - 0.5, shading="flat")
            handles += [Patch(facecolor=STATE_COLOURS.get(s, OTHER_COLOUR), label=s)
                        for s in states]
        nogo = np.zeros(xs.size * ys.size)
        nogo[cell] = ~result.go
        # the no-go cells again, transparent but hatched: the hatch follows the cells
        hatched = ax.pcolor(ex, ey, np.ma.masked_equal(nogo.reshape(ys.size, xs.size), 0),
                            cmap=ListedColormap([(0, 0, 0, 0)]), edgecolors="k",
                            linewidths=0.0)
        hatched.set_hatch(HATCH)
        ci = np.full(xs.size * ys.size, np.nan)
        ci[cell] = site.cone_index / KGF_CM2
        levels = _levels(site.cone_index / KGF_CM2)
        if levels.size:
            lines = ax.contour(xs, ys, ci.reshape(ys.size, xs.size), levels=levels,
                               colors="0.2", linewidths=0.6, alpha=0.7)
            ax.clabel(lines, fontsize=6, fmt="CI %.3g")
    else:
        if probability is not None:
            points = ax.scatter(site.x, site.y, c=probability, cmap="RdYlGn", vmin=0.0,
                                vmax=1.0, s=28, edgecolors="0.3", linewidths=0.3)
            fig.colorbar(points, ax=ax, label="Probability of moving", shrink=0.85)
        else:
            ax.scatter(site.x, site.y, c=colours, s=28, edgecolors="0.3", linewidths=0.3)
            handles += [Patch(facecolor=STATE_COLOURS.get(s, OTHER_COLOUR), label=s)
                        for s in dict.fromkeys(result.state)]
        ax.scatter(site.x[~result.go], site.y[~result.go], marker="x", c="k", s=14,
                   linewidths=0.8)
    handles.append(Patch(facecolor="white", edgecolor="k", hatch=HATCH if result.grid
                         is not None else "", label="no-go" + ("" if result.grid is not None
                                                                else " (×)")))
    if site.geographic:
        ax.set_xlabel("Longitude [°]")
        ax.set_ylabel("Latitude [°]")
        ax.set_aspect(1.0 / np.cos(np.radians(np.mean(site.y))))
    else:
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
    ax.set_title(f"Go/no-go on the site: {tire_label(result.tire)}, no-go on "
                 f"{percent(result.share_no_go)} of its {result.share_of}", fontsize=9)
    ax.legend(handles=handles, fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13),
              ncol=len(handles), frameon=False)
    fig.tight_layout()
    return fig


def _levels(ci):
    """Whole-number cone indices [kgf/cm²] within the site's: few lines, read at a glance."""
    return np.arange(np.ceil(np.nanmin(ci)), np.floor(np.nanmax(ci)) + 1.0)


def _edges(values):
    half = 0.5 * (values[1] - values[0])
    return np.concatenate([values - half, [values[-1] + half]])


def site_alt(result):
    """The map in words: the share no-go and the cone indices on either side."""
    no, go = boundary(result)
    kind = "raster of the site's grid cells" if result.grid is not None else \
        "map of the site's points"
    colour = ("coloured by the probability that the machine moves" if result.probability
              is not None else "coloured by the machine's state")
    text = (f"A {kind}, {colour}, no-go hatched: no-go on {percent(result.share_no_go)} of "
            f"its {result.share_of}")
    if np.isfinite(no) and np.isfinite(go):
        text += (f"; no-go points have a cone index up to {no / KGF_CM2:.3g} kgf/cm², go "
                 f"points from {go / KGF_CM2:.3g} kgf/cm²")
    return text + "."


__all__ = ["boundary", "plot_site", "site_alt", "site_lines"]
