"""Figures for the design report, in the paper's units with SI on a second axis.

Each function takes a :class:`terra.reports.design.Design` and returns a matplotlib Figure.

>>> from terra.reports.design import build_case, design
>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2"))
>>> fig = tire_in_rut(d)
>>> fig.axes[0].get_title()
'Tire in its rut, to scale, towed — state: rigid'
>>> plt.close(fig)
"""

import io

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Arc, Circle

from .. import crosscheck
from ..equations.cone_index_models import MODELS
from ..io.parameters import check_slip_range
from ..units import KGF, KGF_CM2, to_paper
from . import design as D
from .style import STATE_COLOURS

#: The design report's matplotlib settings (its notebook, the batch's warm-up, the tests).
#: Glyphs unhinted: FreeType's autohinter costs a fifth of a figure's drawing and the
#: PNGs are not shown at a size where hinting helps.
REPORT_STYLE = {"figure.dpi": 110, "savefig.dpi": 110, "font.size": 9,
                "text.hinting": "no_hinting"}
#: Colours kept in a figure's PNG: enough for antialiased lines and translucent bands,
#: few enough for a palette PNG of a third of the size of a full-colour one.
PNG_COLOURS = 160


def compact_png(fig, dpi=None):
    """PNG bytes of *fig* as a palette image.

    The figures have fixed margins (``_margins``) and are drawn once, straight into the
    palette image; only one drawn to scale, whose axes keep their aspect inside a wider
    figure, is cropped to its bounding box, which costs a second drawing.
    """
    from PIL import Image

    dpi = dpi or plt.rcParams["savefig.dpi"]
    dpi = fig.dpi if dpi == "figure" else dpi          # matplotlib's default savefig.dpi
    if any(ax.get_aspect() != "auto" for ax in fig.axes):
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
        image = Image.open(io.BytesIO(buf.getvalue()))
    else:
        fig.set_dpi(dpi)
        fig.canvas.draw()
        image = Image.frombuffer("RGBA", fig.canvas.get_width_height(physical=True),
                                 fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
    out = io.BytesIO()
    image.convert("RGB").quantize(PNG_COLOURS, method=Image.Quantize.FASTOCTREE).save(
        out, format="png")
    return out.getvalue()


def show(fig, alt, print_width=None):
    """Display *fig* as a compact PNG carrying the alt text *alt*, and close it.

    *print_width* (a CSS length such as ``"70%"``) narrows it on the printed page only;
    figures otherwise print at the full text width.
    """
    from IPython.display import Image, display

    png = compact_png(fig)
    plt.close(fig)
    metadata = {"alt": alt} | ({"print_width": print_width} if print_width else {})
    display(Image(data=png, format="png", metadata=metadata))


#: The to-scale drawing is as tall as it is wide over its rut; printed narrower than the
#: text so that a page holds it with the figures around it.
PRINT_WIDTHS = {"tire_in_rut": "62%"}


def show_or_explain(plot, d, *args, alt=None):
    """Show a figure with its alt text (``alt``, or :func:`alt_text`'s), or one line
    saying why it cannot be drawn."""
    from IPython.display import Markdown, display

    try:
        fig = plot(d, *args)
    except ValueError as err:
        display(Markdown(f"*Not drawn: {err}.*"))
        return
    show(fig, alt or alt_text(plot, d), PRINT_WIDTHS.get(getattr(plot, "__name__", "")))


_ALT = {
    "tire_in_rut": "Drawing to scale of the towed tire in its rut (the paper's Fig. 14): the "
                   "undeformed circle about the axle, the contact arc and the flattened part; "
                   "rut depth z′0 = {sinkage}.",
    "slip_curves": "Four panels against slip from 0 to 100 %: drawbar pull P′ and net pull "
                   "P′ − f′W [kgf] with the tractive efficiency [%] beside it, driving torque "
                   "T′ [kgf·m] and sinkage [cm], each with the 5–95 % band of the uncertain "
                   "inputs shaded; P′ at 100 % slip = {pull}.",
    "pressure_curve": "Towed rolling resistance R′ [kgf] against inflation pressure, split into "
                      "the rut term R′1 and the tire-deformation term f′W, with the critical "
                      "pressure and this case's pressure marked.",
    "load_curve": "Towed sinkage [cm] against wheel load [kgf] at this inflation pressure, with "
                  "its 5–95 % band and this case's load marked.",
    "cross_check_curves": "Net pull [kgf] against slip: Fujimoto's P′ and P′ − f′W beside the "
                          "net pull of each cone-index model (Wismer–Luth, Brixius, VTI).",
    "sensitivity_chart": "Bar chart of Sobol total-order indices: the share of the variance of "
                         "each result due to each uncertain input, interactions included.",
}


def alt_text(plot, d):
    """One-sentence description of the figure *plot* draws for the design *d*."""
    def paper(value, unit, label):
        v = to_paper(value, unit)[0]
        return "not defined (immobilised)" if not np.isfinite(v) else f"{v:.3g} {label}"

    template = _ALT.get(getattr(plot, "__name__", ""), "Figure: {title}.")
    return template.format(sinkage=paper(d.towed.sinkage, "m", "cm"),
                           pull=paper(d.spinning.drawbar_pull, "N", "kgf"),
                           title=getattr(plot, "__name__", "figure").replace("_", " "))


def _require_finite(values, where):
    """Refuse an empty figure: say why there is nothing to draw."""
    if not np.isfinite(np.asarray(values, dtype=float)).any():
        raise ValueError(f"the tire is immobilised {where}, so there is nothing to plot")


def si_axis(ax, factor, label):
    """A right-hand axis in SI: value_SI = value_paper × factor."""
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * factor, lambda v: v / factor))
    sec.set_ylabel(label)
    return sec


def _margins(fig, left=0.85, right=0.8, top=0.35, bottom=0.5, hspace=0.0):
    """Fixed margins [in] in place of tight_layout, which lays every axis out once more
    before the drawing does (a third of a figure's cost). They hold six-character tick
    labels with the axis label beside them (tests/test_reports_plots.py checks no text is cut).
    Titles are set at y = 1 (no axis has ticks on top): matplotlib then skips placing them
    above the axes' bounding boxes, which measures every secondary axis (a sixth of a
    figure's cost)."""
    w, h = fig.get_size_inches()
    fig.subplots_adjust(left=left / w, right=1 - right / w, top=1 - top / h,
                        bottom=bottom / h, hspace=hspace)


def tire_in_rut(d, result=None, ax=None):
    """The tire in its rut, to scale (Fig. 14 geometry): circle, arc AB of radius r′, O, O′."""
    res = d.towed if result is None else result
    r = 50.0 * d.value("diameter")                       # cm
    fig, ax = (ax.figure, ax) if ax is not None else plt.subplots(figsize=(7.5, 3.3))
    ax.add_patch(Circle((0, 0), r, fill=False, ls="--", lw=1, color="0.5",
                        label="undeformed tire"))
    ax.plot(0, 0, "ko")
    ax.annotate("O", (0, 0), xytext=(6, 6), textcoords="offset points")
    span = 1.6 * r
    soil = dict(color="#c8a97e", alpha=0.55, lw=0)
    if res.state == "immobilised":
        ax.fill_between([-span, span], -1.15 * r, -r, **soil)
        ax.text(0, -0.35 * r, "immobilised:\nno equilibrium\nwithin the model",
                ha="center", va="center", color=STATE_COLOURS["immobilised"], fontsize=12)
    else:
        t1, t2 = res.theta1, res.theta2
        ax_, ay_ = -r * np.sin(t2), -r * np.cos(t2)      # A, exit at the rut bottom
        bx, by = r * np.sin(t1), -r * np.cos(t1)         # B, entry at the soil surface
        bottom = min(ay_, by) - 0.25 * r
        if res.state == "firm":
            ax.fill_between([-span, span], bottom, ay_, **soil)
            ax.plot([ax_, -ax_], [ay_, ay_], color="k", lw=2.5, label="flat contact (no rut)")
        else:
            rp = 100.0 * res.deformed_radius
            ox, oy = ax_, ay_ + rp                       # O′ above A at distance r′
            th = np.linspace(0.0, res.theta0, 200)
            arc_x, arc_y = ox + rp * np.sin(th), oy - rp * np.cos(th)
            ax.fill_between(np.r_[-span, arc_x, span], bottom,
                            np.r_[ay_, arc_y, by], **soil)
            ax.plot(arc_x, arc_y, color="k", lw=2.5, label="contact arc AB, radius r′")
            if res.theta2 > 0:
                ax.plot(ox, oy, "ks")
                ax.annotate("O′", (ox, oy), xytext=(6, 6), textcoords="offset points")
                ax.plot([ox, ax_], [oy, ay_], color="0.3", lw=0.8, ls=":")
                ax.plot([ox, bx], [oy, by], color="0.3", lw=0.8, ls=":")
                ax.annotate(f"r′ = {rp:.1f} cm", ((ox + bx) / 2, (oy + by) / 2),
                            xytext=(8, 0), textcoords="offset points", fontsize=9)
            ax.plot([0, ax_], [0, ay_], color="0.5", lw=0.6)
            ax.plot([0, bx], [0, by], color="0.5", lw=0.6)
            ax.annotate("", (span * 0.92, ay_), (span * 0.92, by),
                        arrowprops=dict(arrowstyle="<->", color="k"))
            ax.text(span * 0.94, (ay_ + by) / 2, f"z′0 = {100 * res.sinkage:.2f} cm",
                    va="center", fontsize=9)
        for name, (x, y) in {"A": (ax_, ay_), "B": (bx, by)}.items():
            ax.plot(x, y, "o", color="k", ms=4)
            ax.annotate(name, (x, y), xytext=(-12 if name == "A" else 6, -14),
                        textcoords="offset points")
        ax.text(-span * 0.95, ay_ + 0.03 * r, "rut", fontsize=9, va="bottom")
        ax.text(span * 0.55, by + 0.03 * r, "soil surface", fontsize=9, va="bottom")
        ax.add_patch(Arc((0, 0), 0.5 * r, 0.5 * r, theta1=-90, theta2=-90 + np.degrees(t1),
                         color="0.3", lw=0.8))
        ax.annotate(f"θ1 = {np.degrees(t1):.1f}°\nθ2 = {np.degrees(t2):.1f}°",
                    (0, -0.3 * r), xytext=(-span * 0.95, -0.25 * r), fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-span, span * 1.35)
    top = max(1.1 * r, 100 * (res.deformed_radius if np.isfinite(res.deformed_radius) else 0)
              - r + 0.1 * r) if res.state not in ("firm", "immobilised") else 1.1 * r
    ax.set_ylim(-1.3 * r, top)
    ax.set_xlabel("horizontal position [cm] (travel to the right)")
    ax.set_ylabel("height above the axle [cm]")
    ax.set_title(f"Tire in its rut, to scale, towed — state: {res.state}", y=1.0)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.2)
    return fig


def slip_curves(d, slip_range=(0.0, 1.0), n=D.BAND_SAMPLES, seed=D.BAND_SEED, limits=None):
    """Drawbar pull, tractive efficiency beside it, torque and sinkage against slip (0–1
    by default). With ``limits`` (:class:`terra.reports.mobility_map.CaseLimits`), the
    largest slip counted as moving, the best efficiency and, when the case must pull a
    load, its operating point."""
    sweep = D.slip_sweep(d, slip_range)
    _require_finite(sweep["drawbar_pull"], "at every slip in the range")
    s = sweep.index.values * 100
    fig, grid = plt.subplots(2, 2, figsize=(7.5, 3.7), sharex=True)
    axes = [grid[0, 0], grid[1, 0], grid[1, 1]]
    specs = [("drawbar_pull", 1 / KGF, "pull P′ [kgf]", KGF / 1000, "[kN]"),
             ("torque", 1 / KGF, "torque T′ [kgf·m]", KGF / 1000, "[kN·m]"),
             ("sinkage", 100.0, "sinkage z′0 [cm]", 10.0, "[mm]")]
    lo, hi = sweep.index.values[[0, -1]]
    band_slip = lo + (hi - lo) * BAND_SLIPS
    band = D.spread(d, n, seed, slip=band_slip)
    for ax, (col, scale, label, si, si_label) in zip(axes, specs):
        _band(ax, 100 * band_slip, band.percentiles[col] * scale)
        ax.plot(s, sweep[col].values * scale, color="k",
                label="P′ (eq. 21)" if ax is axes[0] else None)
        _mark_states(ax, s, sweep["state"].values)
        ax.set_ylabel(label)
        si_axis(ax, si, si_label)
        ax.grid(alpha=0.3)
    axes[0].plot(s, sweep["net_drawbar_pull"].values / KGF, color="k", ls="--",
                 label="net P′ − f′W")
    axes[0].fill_between([], [], [], color=BAND_COLOUR, alpha=0.35,
                         label=f"5–95 % ({band.n:,} samples;\nnot immobilised)")
    axes[0].axhline(0, color="0.5", lw=0.8)
    _efficiency_panel(grid[0, 1], s, sweep, limits, axes[0])
    if limits is not None and np.isfinite(limits.value("maximum_sinkage")):
        depth = 100 * limits.value("maximum_sinkage")
        axes[2].axhline(depth, color="#d62728", ls=":", lw=1)
        axes[2].text(s[-1], depth, f"maximum_sinkage {depth:.3g} cm ", fontsize=7, ha="right",
                     va="bottom", color="#d62728")
    axes[0].legend(loc="lower right", fontsize=7)
    for ax in grid[1]:
        ax.set_xlabel("slip s [%]")
    fig.suptitle("Against slip (s = 100 %: maximum pull and torque)", fontsize=9, y=0.99)
    _margins(fig, top=0.4, hspace=0.12)
    fig.subplots_adjust(wspace=0.62)
    return fig


def _efficiency_panel(ax, s, sweep, limits, pull_ax):
    """Tractive efficiency P_net (1 − s) r_e / T′ against slip [%], where the net pull is
    not negative; the operating point, the best efficiency and s_max marked."""
    te = np.where(sweep["net_drawbar_pull"].values >= 0, sweep["tractive_efficiency"].values,
                  np.nan)
    ax.plot(s, 100 * te, color="#2a7f62", lw=1.5)
    ax.set_ylabel("tractive efficiency [%]")
    ax.set_ylim(0, 100)
    ax.grid(alpha=0.3)
    if limits is None:
        return
    smax = limits.value("maximum_slip")
    ax.axvline(100 * smax, color="0.35", ls=":", lw=1)
    ax.text(100 * smax, 97, f" s_max = {100 * smax:.3g} %"
            + (" (assumed)" if limits.slip_assumed else ""),
            fontsize=7, va="top")
    best, at = limits.value("maximum_tractive_efficiency"), \
        limits.value("slip_at_maximum_tractive_efficiency")
    if np.isfinite(best):
        ax.plot(100 * at, 100 * best, "^", color="#2a7f62", ms=6,
                label=f"best {100 * best:.0f} % at s = {100 * at:.3g} %")
    pull, slip = limits.value("required_pull"), limits.value("operating_slip")
    if pull > 0:
        pull_ax.axhline(pull / KGF, color="#d62728", ls=":", lw=1)
        if np.isfinite(slip):
            te_op = limits.value("tractive_efficiency")
            pull_ax.plot(100 * slip, pull / KGF, "o", color="#d62728", ms=5,
                         label=f"required {pull / KGF:,.0f} kgf at s = {100 * slip:.3g} %")
            if np.isfinite(te_op):
                ax.plot(100 * slip, 100 * te_op, "o", color="#d62728", ms=5,
                        label=f"operating point: {100 * te_op:.0f} %")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="lower right", fontsize=7)


BAND_COLOUR = "#9ab3d5"
#: Where in the slip range the band against slip is computed: close where the results
#: bend, near no slip, wide where they are nearly straight (26 points; the curves 51).
#: With 4,000 samples that is 104,000 model runs: on the compiled engine
#: (terra.uncertainty.COMPILED_FROM), as the 51 points were.
BAND_SLIPS = np.array([0.0, 0.01, 0.02, 0.03, 0.04, 0.05, 0.065, 0.08, 0.1, 0.12, 0.14,
                       0.17, 0.2, 0.24, 0.28, 0.33, 0.4, 0.47, 0.55, 0.63, 0.71, 0.79,
                       0.86, 0.92, 0.97, 1.0])


def _band(ax, x, percentiles):
    """Shade the 5–95 % band of (points × [p05, p50, p95]) percentiles."""
    percentiles = np.asarray(percentiles, dtype=float)
    ax.fill_between(x, percentiles[:, 0], percentiles[:, 2], color=BAND_COLOUR, alpha=0.35,
                    lw=0)


def _mark_states(ax, x, states):
    """Shade the x ranges by state when more than one occurs."""
    states = np.asarray(states)
    if len(set(states)) < 2:
        return
    start = 0
    for i in range(1, len(states) + 1):
        if i == len(states) or states[i] != states[start]:
            ax.axvspan(x[start], x[min(i, len(x) - 1)], color=STATE_COLOURS[states[start]],
                       alpha=0.08, lw=0)
            # x in data, y in axes units: the label stays inside however the axes rescale
            ax.text(x[start], 0.98, f" {states[start]}", fontsize=7, va="top",
                    color=STATE_COLOURS[states[start]], transform=ax.get_xaxis_transform())
            start = i


def pressure_curve(d, seed=D.BAND_SEED, best=None):
    """Towed R′ split into R′1 and f′W against inflation pressure, critical and best marked;
    ``best``, :func:`terra.reports.design.least_resistance_pressure` where it is known."""
    sweep = D.pressure_sweep(d)
    _require_finite(sweep["rolling_resistance"], "towed at every pressure in the range")
    p = sweep.index.values / KGF_CM2
    fig, ax = plt.subplots(figsize=(7.5, 2.85))
    r1 = np.nan_to_num(sweep["rut_resistance"].values / KGF)
    fw = np.nan_to_num(sweep["tire_resistance"].values / KGF)
    ok = np.isfinite(sweep["rolling_resistance"].values)
    ax.fill_between(p, 0, np.where(ok, r1, np.nan), color="#c8a97e", alpha=0.7,
                    label="R′1 (rut formation)")
    ax.fill_between(p, np.where(ok, r1, np.nan), np.where(ok, r1 + fw, np.nan),
                    color="#7aa6c2", alpha=0.7, label="f′W (tire deformation)")
    grid = np.linspace(p[0], p[-1], 25) * KGF_CM2
    band = D.spread(d, D.SWEEP_BAND_SAMPLES, seed, slip=0.0, inflation_pressure=grid)
    ax.fill_between(grid / KGF_CM2, band.percentiles["rolling_resistance"][:, 0] / KGF,
                    band.percentiles["rolling_resistance"][:, 2] / KGF, facecolor="none",
                    edgecolor="k", hatch="....", lw=0, alpha=0.5,
                    label=f"R′ 5–95 % ({band.n:,} samples; not immobilised)")
    ax.plot(p, sweep["rolling_resistance"].values / KGF, color="k", lw=1.5, label="R′ total")
    crit = d.towed.critical_pressure / KGF_CM2
    if crit > 0:
        ax.axvline(crit, color=STATE_COLOURS["rigid"], ls="--", lw=1)
        ax.text(crit, ax.get_ylim()[1] * 0.97, f" critical q − p0 = {crit:.2f}", fontsize=8,
                va="top", color=STATE_COLOURS["rigid"])
    best_p, best_r = D.least_resistance_pressure(d) if best is None else best
    if best_p is not None:
        ax.plot(best_p / KGF_CM2, best_r / KGF, "v", color="#d62728", ms=9,
                label=f"least R′: {best_r / KGF:.0f} kgf at {best_p / KGF_CM2:.2f} kgf/cm²")
    own = d.value("inflation_pressure") / KGF_CM2
    ax.axvline(own, color="0.3", ls=":", lw=1)
    ax.text(own, ax.get_ylim()[1] * 0.85, " this tire", fontsize=8, va="top")
    if (~ok).any():
        ax.text(0.02, 0.02, "blank: immobilised", transform=ax.transAxes, fontsize=8,
                color=STATE_COLOURS["immobilised"])
    ax.set_xlabel("inflation pressure pi [kgf/cm²]")
    ax.set_ylabel("towed rolling resistance [kgf]")
    si_axis(ax, KGF / 1000, "[kN]")
    ax.set_xlim(p[0], p[-1])
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    ax.set_title("Rolling resistance against inflation pressure (towed)", y=1.0)
    _margins(fig)
    return fig


def load_curve(d, seed=D.BAND_SEED):
    """Towed sinkage against load, the case's load and the soil's capacity marked."""
    sweep = D.load_sweep(d)
    _require_finite(sweep["sinkage"], "towed at every load in the range")
    w = sweep.index.values / KGF
    fig, ax = plt.subplots(figsize=(7.5, 2.6))
    grid = np.linspace(w[0], w[-1], 25) * KGF
    band = D.spread(d, D.SWEEP_BAND_SAMPLES, seed, slip=0.0, load=grid)
    _band(ax, grid / KGF, band.percentiles["sinkage"] * 100)
    ax.fill_between([], [], [], color=BAND_COLOUR, alpha=0.35,
                    label=f"5–95 % ({band.n:,} samples of the assumptions; not immobilised)")
    ax.plot(w, sweep["sinkage"].values * 100, color="k", label="z′0")
    ax.legend(loc="upper left", bbox_to_anchor=(0, 0.92), fontsize=8)  # under the state labels
    _mark_states(ax, w, sweep["state"].values)
    ax.axvline(d.value("load") / KGF, color="0.3", ls=":", lw=1)
    ax.text(d.value("load") / KGF, 0, " this load", fontsize=8, va="bottom")
    cap = d.towed.load_capacity / KGF
    if cap < w[-1]:
        ax.axvline(cap, color=STATE_COLOURS["immobilised"], ls="--", lw=1)
        ax.text(cap, ax.get_ylim()[1] * 0.9, f" capacity {cap:.0f} kgf", fontsize=8,
                color=STATE_COLOURS["immobilised"])
    ax.set_xlabel("load W [kgf]")
    ax.set_ylabel("towed sinkage z′0 [cm]")
    si_axis(ax, 10.0, "[mm]")
    ax.grid(alpha=0.3)
    ax.set_title("Sinkage against load (towed)", y=1.0)
    _margins(fig)
    return fig


#: Colours of the cone-index models in the cross-check figure.
MODEL_COLOURS = {"wismer-luth": "#ff7f0e", "brixius": "#17becf", "vti": "#e377c2"}


def cross_check_curves(d, slip_range=(0.0, 1.0)):
    """Net pull against slip: Fujimoto's P′ and P′ − f′W beside each cone-index model.

    Each model is drawn solid over the slips it was fitted on and dashed beyond; where
    its source states no range the assumed one (terra.crosscheck.ASSUMED_FITTED_SLIP) is
    used and the legend says so.
    """
    lo, hi = check_slip_range(slip_range)
    slip = np.linspace(lo, hi, 101)
    frame, _ = D.cross_check(d, slip)
    s = slip * 100
    fig, ax = plt.subplots(figsize=(7.5, 2.95))
    ax.plot(s, frame["drawbar_pull"] / KGF, color="k", lw=1.8, label="Fujimoto P′ (eq. 21)")
    ax.plot(s, frame["net_drawbar_pull"] / KGF, color="0.45", lw=1.8,
            label="Fujimoto net P′ − f′W")
    plotted = [frame["drawbar_pull"].values, frame["net_drawbar_pull"].values]
    assumed = False
    for model, _, _, pull in crosscheck.COMPARABLE:
        if pull is None or not np.isfinite(frame[pull]).any():
            continue
        low, high, stated = crosscheck.fitted_slip(model)
        assumed |= not stated
        inside = (slip >= low) & (slip <= high)
        y = frame[pull].values / KGF
        plotted.append(frame[pull].values)
        colour = MODEL_COLOURS[model]
        ax.plot(s, np.where(inside, y, np.nan), color=colour, lw=1.4,
                label=MODELS[model].label)
        beyond = ~inside
        first = np.argmax(beyond)
        if beyond.any() and first > 0:
            beyond[first - 1] = True                 # join the dashed part to the solid one
        ax.plot(s, np.where(beyond, y, np.nan), color=colour, lw=1.4, ls="--")
    if assumed:
        low, high = crosscheck.ASSUMED_FITTED_SLIP
        ax.plot([], [], color="0.3", ls="--", label=f"model beyond {high:.0%} slip (assumed "
                                                     "fitted range: sources state none)")
    if not np.isfinite(frame["drawbar_pull"]).any():
        ax.text(0.5, 0.5, "Fujimoto: immobilised at every slip", transform=ax.transAxes,
                ha="center", color=STATE_COLOURS["immobilised"])
    values = np.concatenate(plotted) / KGF
    values = values[np.isfinite(values)]
    top = max(values.max(initial=0.0), 1.0)
    floor = values.min(initial=0.0)
    # VTI's log10(s/Ssp) dives without bound as s → 0: keep it from setting the scale
    ax.set_ylim(max(floor - 0.05 * top, -0.8 * top), 1.08 * top)
    ax.axhline(0, color="0.5", lw=0.8)
    ax.set_xlabel("slip s [%]")
    ax.set_ylabel("net pull [kgf]")
    si_axis(ax, KGF / 1000, "[kN]")
    ax.set_title("Pull against slip: Fujimoto and the cone-index models (prediction against "
                 "prediction; RCI = CI)", fontsize=9, y=1.0)
    ax.legend(loc="lower right", fontsize=7)
    ax.grid(alpha=0.3)
    _margins(fig)
    return fig


#: Labels of the uncertain inputs in the sensitivity chart.
INPUT_LABELS = {"shear_modulus": "K (shear modulus)", "carcass_pressure": "p0 (carcass)",
                "k": "k (law exponent)", "law": "law g(x)",
                "rigid_rolling_resistance_coefficient": "R0/W (hard ground)",
                "deflection": "δ (torus estimate)", "q": "q (from CI, eq. 31)"}


def sensitivity_chart(d, seed=D.BAND_SEED):
    """Sobol total-order indices: which assumption matters most for rut depth and R′."""
    table = D.sensitivity(d, seed=seed)
    if table.empty:
        raise ValueError("no input of this case has a declared uncertainty (every value is "
                         "given), so there is no sensitivity to show")
    if table.attrs.get("stuck", 0.0) == 1.0:
        raise ValueError("the tire is immobilised in every sample of the uncertain inputs, "
                         "towed and at 100 % slip")
    if table.isna().all().all():
        raise ValueError("no uncertain input changes this case's results")
    columns = [c for c in ("sinkage", "rolling_resistance", "drawbar_pull", "torque",
                           "immobilised") if c in table]
    labels = {"sinkage": "rut depth z′0", "rolling_resistance": "rolling resistance R′",
              "drawbar_pull": "max. drawbar pull P′", "torque": "max. torque T′",
              "immobilised": "being immobilised"}
    order = table[columns].fillna(0).max(axis=1).sort_values().index
    fig, ax = plt.subplots(figsize=(7.5, 0.26 * len(order) + 1.05))
    y = np.arange(len(order))
    height = 0.8 / len(columns)
    for j, (col, colour) in enumerate(zip(columns, ("#4c72b0", "#dd8452", "#d62728"))):
        ax.barh(y + (j - (len(columns) - 1) / 2) * height, table.loc[order, col].fillna(0),
                height, color=colour, label=labels[col])
    ax.set_yticks(y, [INPUT_LABELS.get(n, n) for n in order])
    ax.set_xlim(0, 1.05)
    ax.set_xlabel("Sobol total-order index (share of the variance involving this input)")
    stuck = table.attrs.get("stuck", 0.0)
    note = f"; immobilised in {stuck:.0%} of samples (taken as the worst value)" if stuck else ""
    where = "towed" if table.attrs.get("slip", 0.0) == 0.0 else \
        "at 100 % slip (no declared input moves the towed results)"
    ax.set_title(f"Which assumption matters most, {where}\n({table.attrs.get('n', 0):,} model "
                 f"runs{note})", fontsize=9, y=1.0)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(axis="x", alpha=0.3)
    _margins(fig, left=1.45, right=0.2, top=0.5)
    return fig

