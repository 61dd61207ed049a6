"""The selection report's tables, figure and words, from a :class:`terra.selection.Selection`.

The ranking, the inflation schedule and the recommendation are terra.selection's
(:func:`~terra.selection.select`, :func:`~terra.selection.frame`,
:func:`~terra.selection.recommendation`); this module only picks their columns for the page
and adds the one computation of its own: each ranked tire's softest soil as the machine's
loads are scaled (:func:`load_lines`), in one call of :func:`terra.machine.limits`.

>>> from terra.io.machine import Machine, Axle, Spec
>>> dumper = Machine("dumper", (Axle(2, 3500 * KGF, False, 0, np.nan),
...                             Axle(2, 4500 * KGF, True, 0, np.nan)),
...                  (Spec("tire", "23.5-25-12PR-Y103"),), np.nan,
...                  (0.8 * KGF_CM2, 2.5 * KGF_CM2), grade=0.05)
>>> sel, _ = select(dumper, ["sandy-loam-w6.9"], np.array([0.8, 1.2, 1.6]) * KGF_CM2,
...                 ["23.5-25-12PR-Y103", "66x43-25-6PR-SupTG"])
>>> ranking_table(sel)["Tire"].tolist()
['66x43-25-6PR-SupTG', '23.5-25-12PR-Y103']
"""

from pathlib import Path

import numpy as np
import pandas as pd

from .. import machine as machine_model, mobility, selection, site as on_site
from ..equations.cone_index import cone_index_from_radial_stress
from ..io import catalogue, paper, parameters
from ..io.machine import read_machine
from ..io.site import read_site
from ..uncertainty import DEFAULT_SEED
from ..units import KGF, KGF_CM2
from .style import number, percent

#: The load factors of the softest-soil line: the machine's loads × these.
LOAD_FACTORS = (0.5, 1.5)
LOAD_POINTS = 11
#: At most this many ranked tires get a line (the figure stays readable).
LINES = 6
#: The seed of the report's uncertainty samples: the design reports' bands' own.
SEED = DEFAULT_SEED


def prepare(machine, soils, tires=None, pressures=None, prefix="", site=None,
            uncertainty=None):
    """The report's parameters through ``terra select``'s input layer: ``(machine, soils,
    pressures, tires, samples, site)`` for :func:`select`. ``machine`` a machine file;
    ``soils`` and ``tires`` as ``--soils``/``--tires`` (None: every Table 1 tire);
    ``pressures`` as ``--pressures`` (None: the machine's own sweep); ``site`` a site file
    or None; ``uncertainty`` a sample count or None. A bad one's message names it with
    ``prefix`` ("--" for the command line's options, "" for the notebook's parameters)."""
    if uncertainty is not None:
        uncertainty = parameters.check_samples(uncertainty, f"{prefix}uncertainty")
    m = read_machine(machine)
    s = catalogue.argument(soils, "soil", f"{prefix}soils")
    t = None if tires is None else catalogue.argument(tires, "tire", f"{prefix}tires")
    p = None if pressures is None else parameters.check_pressures(pressures, f"{prefix}pressures")
    return m, s, p, t, uncertainty, None if site is None else read_site(site)


def select(machine, soils, pressures=None, tires=None, samples=None, site=None):
    """``(Selection, SiteResult or None)``: :func:`terra.selection.select` as ``terra
    select`` calls it, with the report's fixed seed under uncertainty (a rebuild gives the
    same report), and the site's go/no-go for the tire it recommends."""
    sel = selection.select(machine, soils, pressures, tires, samples=samples,
                           seed=SEED if samples else None)
    there = None if site is None else on_site.for_selection(sel, site, samples=samples,
                                                             seed=SEED if samples else None)
    return sel, there


def _paper(sel):
    return selection.frame(sel, "paper")


def ranking_table(sel):
    """One row per candidate, ranked ones first (best first): its softest soil, mean cost
    and on how many soils it moves, or why not."""
    f = _paper(sel)
    energy = "mean_energy_per_metre [kgf*m/m]" if sel.machine.driven else \
        "mean_towing_force [kgf]"
    rows = []
    for tire, part in f.groupby("tire [-]", sort=False):
        t = [selection.tire_label(x) for x in sel.tires].index(tire)
        moves = int((sel.chosen[t] >= 0).sum())
        fails = [s for s, c in zip(sel.soils, sel.chosen[t]) if c < 0]
        fails = "any of them" if len(fails) == len(sel.soils) > 1 else _soil_list(fails)
        cost = part[energy].iloc[0]
        rows.append({
            "Rank": part["rank [-]"].iloc[0] or "—", "Tire": tire,
            "Softest soil, CI [kgf/cm²]": number(part["softest_soil_cone_index "
                                                        "[kgf/cm**2]"].iloc[0], 3),
            ("Mean energy [kJ/m]" if sel.machine.driven else "Mean towing force [kN]"):
                number(cost * (KGF / 1000), 3),
            "Moves on": f"{moves} of {len(sel.soils)} soils",
            "Not on": fails or "—"})
    return pd.DataFrame(rows)


def _soil_list(soils):
    """Soils in few words: Table 2's grouped by type ("volcanic clay, w = 98.2, 115.5 %"),
    the others by name; a ranking table's column stays narrow."""
    table = paper.table2()
    groups, others = {}, []
    for soil in soils:
        if soil.ident in table.index and not soil.values:
            row = table.loc[soil.ident]
            groups.setdefault(row["soil"], []).append(f"{row['water_content']:g}")
        else:
            others.append(selection.soil_name(soil))
    return "; ".join([f"{k}, w = {', '.join(v)} %" for k, v in groups.items()] + others)


def schedule_tables(sel):
    """The inflation schedule: per soil, ``(soil name, table, sentence)``: the chosen
    pressure of each tire that moves there, ranked tires first, and what it costs; the
    sentence names the others, grouped by why not (their full notes are terra select's)."""
    f = _paper(sel)
    driven = sel.machine.driven
    labels = [selection.tire_label(x) for x in sel.tires]
    out = []
    for j, soil in enumerate(sel.soils):
        part = f[f["soil [-]"] == (soil.ident or soil.label)]
        t = np.array([labels.index(n) for n in part["tire [-]"]])
        moving = sel.chosen[t, j] >= 0
        part, t = part[moving], t[moving]
        table = pd.DataFrame({
            "Rank": [r or "—" for r in part["rank [-]"]],
            "Tire": part["tire [-]"].tolist(),
            "Pressure [kgf/cm²]": [_pressures(sel.chosen_pressures(i)[j]) for i in t],
            "Slip": [number(x, 3) for x in part["operating_slip [-]"]],
            ("Energy [kJ/m]" if driven else "Towing force [kN]"): [
                number(x * KGF / 1000, 3) for x in part[
                    "energy_per_metre [kgf*m/m]" if driven else "towing_force [kgf]"]],
            "δ/h": [number(x, 3) for x in part["deflection_ratio [-]"]],
            "Min CI [kgf/cm²]": [number(x, 3) for x in part["minimum_cone_index [kgf/cm**2]"]]})
        why = {}
        for i in range(len(sel.tires)):
            if sel.chosen[i, j] < 0:
                why.setdefault(sel.why_not(i, j).split(";")[0], []).append(labels[i])
        sentence = ("Not moving here: " + "; ".join(f"{', '.join(n)} ({w})"
                                                    for w, n in why.items()) + "."
                    if why else "Every candidate moves here.")
        out.append((selection.soil_name(soil), table, sentence))
    return out


def _pressures(p):
    values = np.atleast_1d(p)
    if not np.isfinite(values).all():
        return "none"
    return " / ".join(f"{v / KGF_CM2:.3g}" for v in values)


# --------------------------------------------------------------------------- the load line

def load_lines(sel, factors=None, lines=LINES):
    """Each ranked tire's softest soil against load: ``(factors, {tire label: (soil name,
    pressure [Pa], minimum CI [Pa] per factor)})``, on its hardest soil (the one that
    ranks it) at its chosen pressure there, the machine's loads and its grade resistance
    × each factor; the required pull unchanged. One call of terra.machine.limits."""
    factors = np.linspace(*LOAD_FACTORS, LOAD_POINTS) if factors is None else np.asarray(
        factors, dtype=float)
    tires = list(sel.order[:lines])
    if not tires:
        return factors, {}
    hardest = [int(np.nanargmax(np.where(np.isnan(sel.minimum_cone_index[t]), np.inf,
                                         sel.minimum_cone_index[t]))) for t in tires]
    flat = np.ravel_multi_index((tires, hardest, [sel.chosen[t, s] for t, s in
                                                  zip(tires, hardest)]), sel.chosen.shape
                                + (len(sel.pressures),))
    w = sel.result.cases.wheels
    rows = np.repeat(flat, len(factors))
    k = np.tile(factors, len(tires))
    args = []
    for a in w.args:
        tire, soil, load, slip, law, kk = mobility.take(a, rows)
        args.append((tire, soil, load * k, slip, law, kk))
    scaled = machine_model.Wheels(tuple(args), w.wheels, w.driven, w.required_pull[rows],
                                  w.grade_resistance[rows] * k, w.maximum_slip[rows])
    ci = cone_index_from_radial_stress(machine_model.limits(scaled, with_notes=False)[0])
    ci = ci.reshape(len(tires), len(factors))
    return factors, {selection.tire_label(sel.tires[t]): (
        selection.soil_name(sel.soils[s]), float(sel.pressures[sel.chosen[t, s]]), ci[i])
        for i, (t, s) in enumerate(zip(tires, hardest))}


def plot_load_lines(factors, lines, machine):
    """The softest soil each ranked tire crosses against the machine's load."""
    import matplotlib.pyplot as plt     # lazy: matplotlib for the figure only

    fig, ax = plt.subplots(figsize=(7.0, 3.4 + 0.18 * len(lines)))
    weight = machine.weight / KGF / 1000 * factors
    for name, (soil, p, ci) in lines.items():
        ax.plot(weight, ci / KGF_CM2, marker="o", markersize=3,
                label=f"{name} at {p / KGF_CM2:.3g} kgf/cm² ({soil})")
    ax.axvline(machine.weight / KGF / 1000, color="0.5", linestyle=":", linewidth=1)
    ax.set_xlabel("Machine weight [t] (its loads × 0.5–1.5; dotted: as given)")
    ax.set_ylabel("Minimum cone index [kgf/cm²]")
    ax.set_title("Softest soil crossed against load")
    ax.grid(True, alpha=0.3)
    # below the axes: the lines cross, and a legend inside would hide some of them
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=1,
              frameon=False)
    fig.tight_layout()
    return fig


def load_lines_alt(factors, lines, machine):
    """The figure in words: each line's ends."""
    if not lines:
        return "No tire moves on every soil, so no softest-soil line is drawn."
    weight = machine.weight / KGF / 1000
    parts = [f"{name} at {p / KGF_CM2:.3g} kgf/cm² on {soil}: minimum cone index "
             f"{number(ci[0] / KGF_CM2, 3)} kgf/cm² at {number(weight * factors[0], 3)} t to "
             f"{number(ci[-1] / KGF_CM2, 3)} kgf/cm² at {number(weight * factors[-1], 3)} t"
             for name, (soil, p, ci) in lines.items()]
    return ("Line chart of the softest soil each ranked tire crosses, as minimum cone "
            "index against machine weight: " + "; ".join(parts) + ".")


# --------------------------------------------------------------------------- words

def machine_facts(sel):
    """Page one's lines on the machine and what was tried."""
    m = sel.machine
    axles = "; ".join(f"axle {i + 1}: {a.wheels} wheels × {number(a.load / KGF, 4)} kgf, "
                      + ("driven" if a.driven else "not driven")
                      for i, a in enumerate(m.axles))
    p = np.atleast_1d(sel.pressures) / KGF_CM2
    return [
        f"Machine: {m.name}, {number(m.weight / KGF, 4)} kgf in all ({axles}).",
        f"It must overcome a grade of {m.grade * 100:.3g} % and a required drawbar pull of "
        f"{number(m.required_pull / KGF, 4)} kgf, at a slip of at most {m.maximum_slip:.3g}.",
        f"Tried: {len(sel.tires)} tires × {len(sel.soils)} soils × {len(sel.pressures)} "
        f"pressures from {p.min():.3g} to {p.max():.3g} kgf/cm² (one pressure for every axle), "
        f"keeping only pressures with δ/h ≤ {m.maximum_deflection_ratio:.3g}.",
        f"{len(sel.order)} of the {len(sel.tires)} tires move the machine on every soil.",
    ] + ([f"Uncertainty: a pressure counts as moving where the machine moves with "
          f"probability ≥ {percent(selection.CONFIDENCE)} over {sel.samples} Latin-hypercube "
          f"samples (seed {sel.seed}); the ranking uses the 95th percentile of each tire's "
          "softest soil."] if sel.samples else [])


def assumptions(sel):
    """The machine model's assumptions, and the limits as this machine sets them."""
    m = sel.machine
    return list(machine_model.ASSUMPTIONS) + [
        f"This machine's limits: δ/h ≤ {m.maximum_deflection_ratio:.3g} and slip ≤ "
        f"{m.maximum_slip:.3g}.",
        "The softest soil is the smallest q above which the machine always moves, given as "
        "a cone index through eq. 31 (q = 0.7 CI − 0.6 kgf/cm²) inverted: an estimate."]


def site_fact(there):
    """Page one's line on the site: the share no-go with the tire it is drawn for."""
    return (f"On the site {Path(there.site.path).name}: no-go on "
            f"{percent(there.share_no_go)} of its {there.share_of} with tire "
            f"{selection.tire_label(there.tire)} (see \"On the site\").")


def summary(sel, there=None):
    """The batch's summary record of the report."""
    best = sel.order[0] if sel.order else None
    return {"machine": sel.machine.name, "tires": len(sel.tires), "soils": len(sel.soils),
            "samples": sel.samples,
            "site_no_go_share": None if there is None else there.share_no_go,
            "pressures": len(sel.pressures), "tires_moving": len(sel.order),
            "best_tire": selection.tire_label(sel.tires[best]) if best is not None else None,
            "softest_soil_cone_index_kgf_cm2":
                sel.softest[best] / KGF_CM2 if best is not None else None,
            "recommendation": selection.recommendation(sel)}
