"""The words of a design report: titles, tables, the state and why, the assumptions.

Everything computed comes from :mod:`terra.reports.design`; this module only words it,
in the paper's units with SI beside them (:mod:`terra.reports.style`). Page one's
sentences and advice are here; its HTML is :mod:`terra.reports.page_one`.

>>> from terra.reports.design import build_case, design
>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
...                       inflation_pressure="1.2 kgf/cm**2"))
>>> title(d, {"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2"})
'14.00-24 10PR FG (Bridgestone) on volcanic clay, w = 98.2 %'
>>> results_table(d).iloc[0].to_dict()["paper"]
'4.543'
"""

import numpy as np
import pandas as pd

from ..io import paper
from ..io.cases import ESTIMATED
from ..io.schema import FIELDS, INPUTS, unit_for
from ..model import STATE_MEANING
from ..units import SI_DISPLAY, convert, paper_unit, pretty, to_paper
from ..units import KGF_CM2
from ..crosscheck import COMPARABLE, NUMERICS, SHORT, VTI_NO_PULL_TOWED
from ..uncertainty import case_ranges, declared_ranges
from .design import BAND_SEED, cross_check, firm_limit, least_resistance_pressure, mobility
from .mobility_map import LIMIT_SAMPLES, MAP_SAMPLES, case_limits, mobility_maps
from .mobility_text import summary_fields
from .style import kgf, kgf_cm2, number, percent, shown

#: Short source labels for the inputs table; the long form goes in its notes.
SHORT_SOURCE = {paper.SOURCE_TABLE1: "Table 1", paper.SOURCE_TABLE2: "Table 2"}


def title(d, case):
    """Report title: the tire and the soil, by their table labels or as given."""
    tire = paper.tire_label(case["tire"]) if "tire" in case else \
        f"tire D = {100 * d.value('diameter'):.0f} cm, b = {100 * d.value('width'):.0f} cm"
    soil = paper.soil_label(case["soil"]) if "soil" in case else \
        f"soil q = {kgf_cm2(d.value('q')):.3g} kgf/cm²"
    return f"{tire} on {soil}"


def result_notes(d):
    """One line per result that needs a word: immobilised or firm."""
    notes = []
    for label, r in (("towed", d.towed), ("at 100 % slip", d.spinning)):
        if r.state == "immobilised":
            notes.append(f"- {label.capitalize()}: **immobilised** — the soil carries at most "
                         f"{kgf(r.load_capacity):.4g} kgf "
                         f"({r.load_capacity / 1000:.4g} kN) {label}; the results are blank.")
        elif r.state == "firm":
            notes.append(f"- {label.capitalize()}: **firm** — no rut forms; R′ = f′W, and P′, T′ "
                         "come from Coulomb's strength τf = c′ + σ tan φ′ on the flat contact.")
    return "\n".join(notes) or "All results are within the model's range."


def _num(value):
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def inputs_table(d):
    """Every input: symbol, value in the paper's units and in SI, and a short source.

    Returns (table, notes): the notes say how each estimate or assumption was made,
    numbered as the table's source column refers to them.
    """
    alpha = d.inputs.get("deflection_exponent", paper.Value(1.0, "")).value
    rows, notes = [], []
    for name in INPUTS:
        if name not in d.inputs:
            continue
        spec, v = FIELDS[name], d.inputs[name]
        si_unit = unit_for(name, alpha)
        p_unit = unit_for(name, alpha, "paper")
        pv = float(convert(v.value, si_unit, p_unit)) if p_unit and si_unit else v.value
        shown_unit = SI_DISPLAY.get(si_unit, si_unit)
        sv = float(convert(v.value, si_unit, shown_unit)) if si_unit else v.value
        source = SHORT_SOURCE.get(v.source, v.source)
        if v.method:
            if v.method not in notes:
                notes.append(v.method)
            source += f" [{notes.index(v.method) + 1}]"
        rows.append({"symbol": spec.symbol, "input": spec.description, "value": _num(pv),
                     "unit": pretty(p_unit), "SI value": _num(sv),
                     "SI unit": pretty(shown_unit), "source": source})
    rows.append({"symbol": "g", "input": "law of eqs. 17 and 29", "value": d.law,
                 "unit": "–", "SI value": d.law, "SI unit": "–",
                 "source": d.inputs["law"].source})
    return pd.DataFrame(rows), notes


def inputs_notes(notes):
    """The numbered notes of :func:`inputs_table` as Markdown."""
    return "\n".join(f"{i}. {note}" for i, note in enumerate(notes, start=1))


def results_table(d, spread=None):
    """The headline results, towed and at 100 % slip, in SI and the paper's units.

    With ``spread`` (:func:`terra.reports.design.result_spread`), a column gives each
    propagated result's 5–95 % range in the paper's units.
    """
    items = [("rut depth (towed)", "z′0", d.towed.sinkage, "m", ("sinkage", 0)),
             ("rut resistance (towed)", "R′1", d.towed.rut_resistance, "N", None),
             ("tire-deformation resistance (towed)", "f′W", d.towed.tire_resistance, "N", None),
             ("rolling resistance (towed)", "R′", d.towed.rolling_resistance, "N",
              ("rolling_resistance", 0)),
             ("maximum drawbar pull (s = 1)", "P′", d.spinning.drawbar_pull, "N",
              ("drawbar_pull", 1)),
             ("net drawbar pull (s = 1)", "P′ − f′W", d.spinning.net_drawbar_pull, "N",
              ("net_drawbar_pull", 1)),
             ("maximum driving torque (s = 1)", "T′", d.spinning.torque, "N*m", ("torque", 1)),
             ("rut depth at s = 1", "z′0", d.spinning.sinkage, "m", ("sinkage", 1))]
    rows = []
    for label, symbol, value, unit, spread_of in items:
        pv, pu = to_paper(value, unit)
        si_v, si_u = (value / 1000.0, "kN" if unit == "N" else "kN·m") if unit in ("N", "N*m") \
            else (value, "m")
        row = {"result": label, "symbol": symbol, "SI": shown(si_v), "SI unit": si_u,
               "paper": shown(pv), "paper unit": pretty(pu)}
        if spread is not None:
            row["5–95 % (paper)"] = "" if spread_of is None else _band(
                spread.percentiles[spread_of[0]][spread_of[1]], unit)
        rows.append(row)
    return pd.DataFrame(rows)


def _band(percentiles, unit):
    """"lo – hi" of a (p05, p50, p95) triple in the paper's units; "—" if none."""
    lo, _, hi = (to_paper(v, unit)[0] for v in percentiles)
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "—"
    if f"{lo:.4g}" == f"{hi:.4g}":
        return "no declared uncertainty moves it"
    return f"{lo:.4g} – {hi:.4g}"


#: Above this probability of being immobilised a report says so in its first lines.
STUCK_WARNING = 0.01


def uncertainty_notes(d, spread):
    """What the 5–95 % ranges mean, which inputs were varied, and the seed."""
    ranges = case_ranges(d.table)
    declared = declared_ranges()
    lines = []
    for name in ranges.names:
        if not ranges.active[name][0]:
            continue
        label = FIELDS[name].description if name in FIELDS else name
        if ranges.origin[name][0] == "user":
            lo, hi = (to_paper(ranges.low[name][0], FIELDS[name].si)[0],
                      to_paper(ranges.high[name][0], FIELDS[name].si)[0])
            lines.append(f"{label}: uniform {lo:.4g}–{hi:.4g} "
                         f"{pretty(paper_unit(FIELDS[name].si))} (the case's own range)")
        else:
            spec = declared[name]
            # the reasoning is the same in every report: on screen, not in the printed PDF
            lines.append(f"{label}: {_describe(spec)} (**{spec.source}**"
                         f"<span class=\"terra-screen-only\">: {spec.reasoning}</span>)")
    intro = (f"5–95 % ranges from {spread.n:,} Latin-hypercube samples (seed {spread.seed}) of "
             "the inputs below; percentiles over the samples that are not immobilised. They "
             "cover these assumptions, not the model's own form error. Everything else is "
             "taken as exact: values given in the case, overrides (a calibration's too), and "
             "the paper's Tables 1 and 2 (D, b, W, q, c′, φ′)."
             "<span class=\"terra-print-only\"> The reasoning behind each range is in this "
             "report's HTML page and in terra's docs/uncertainty.md.</span>")
    return intro, lines


def _describe(spec):
    if spec.distribution == "choice":
        return "either reading, equally likely"
    if spec.distribution == "normal":
        return "normal about the case's value"
    if spec.relative:
        return f"{spec.distribution}, × {spec.low:.3g} to × {spec.high:.3g} the case's value"
    unit = paper_unit(FIELDS[spec.quantity].si) if spec.quantity in FIELDS else ""
    lo, hi = (convert(v, FIELDS[spec.quantity].si, unit) for v in (spec.low, spec.high))
    shape = "triangular, peak at the case's value" if spec.distribution == "triangular" \
        else spec.distribution
    return f"{shape}, {lo:.3g}–{hi:.3g}" + (f" {pretty(unit)}" if unit else "")


def state_explanation(d):
    """A few sentences on the state and why it applies, with the critical pressure."""
    r = d.towed
    pi, p0, q = (d.value(n) for n in ("inflation_pressure", "carcass_pressure", "q"))
    crit = r.critical_pressure
    text = [f"**State (towed): {r.state}.** {STATE_MEANING[r.state]}."]
    relation = "≥" if p0 + pi >= q else "<"
    text.append(f"p0 + pi = {kgf_cm2(p0):.3g} + {kgf_cm2(pi):.3g} = {kgf_cm2(p0 + pi):.3g} kgf/cm² "
                f"{relation} q = {kgf_cm2(q):.3g} kgf/cm².")
    if crit > 0:
        side = "above" if pi >= crit else "below"
        text.append(f"The critical inflation pressure q − p0 = {kgf_cm2(crit):.3g} kgf/cm² "
                    f"({crit / 1000:.4g} kPa); the tire's {kgf_cm2(pi):.3g} kgf/cm² is {side} it, so "
                    + ("the tire acts as a rigid wheel." if side == "above"
                       else "the tire deforms on this soil."))
    else:
        text.append(f"q − p0 = {kgf_cm2(crit):.3g} kgf/cm² ≤ 0: the tire is rigid on this soil at "
                    "any inflation pressure.")
    if r.state == "firm":
        text.append(f"The load {kgf(d.value('load')):.4g} kgf is at or below "
                    f"2 r b q sin θ2 = "
                    f"{kgf(firm_limit(d)):.4g} kgf: the soil carries it on the "
                    "flat contact without a rut.")
    if r.state == "immobilised":
        text.append(f"The soil carries at most {kgf(r.load_capacity):.4g} kgf "
                    "towed with the entry point at axle level; the load is "
                    f"{kgf(d.value('load')):.4g} kgf. No rut depth, rolling "
                    "resistance or towed pull can be predicted.")
    if d.spinning.state != r.state:
        text.append(f"At 100 % slip the state is **{d.spinning.state}**: "
                    f"{STATE_MEANING[d.spinning.state]}.")
    return " ".join(text)


def assumptions(d):
    """Which inputs are not measured, the law, and what the model leaves out, as text lines."""
    estimated = [FIELDS[name].symbol for name, v in d.inputs.items() if v.source in ESTIMATED]
    lines = []
    if estimated:  # how each was made is in the Inputs notes: said once, there
        lines.append(f"Not measured: {', '.join(estimated)} — each an **estimate** or "
                     "**assumption**, marked in the Inputs table with how it was made.")
    lines.append(f"The law g(x) of eqs. 17 and 29 is **{d.law}** with k = {d.value('k'):g} "
                 "(reconstructed: the printed forms are illegible in the scan).")
    lines += [
        "Constant radial stress q over the contact; Janosi–Hanamoto shear with the "
        "small-sinkage shear displacement j = s r′(θ0 − θ) (eq. 6).",
        "No elastic rebound of the soil: rut depth equals sinkage. A towed wheel is treated "
        "as non-slipping (s = 0).",
        "Left out: soil bulldozing ahead of the tire, multi-pass effects, tread pattern, lug "
        "action, dynamic effects, and the tire's lateral deformation.",
    ]
    return lines


def cross_check_table(d):
    """Towed resistance and net pull at 20 % and 100 % slip: Fujimoto and each model.

    Paper units (kgf); each model's value also as a ratio to Fujimoto's (R′ towed,
    P′ − f′W at a slip). Returns ``(table, notes)``; the notes say why a cell is empty.
    """
    frame, notes = cross_check(d)
    notes = [n for n in notes if n != VTI_NO_PULL_TOWED]      # the table shows no towed pull
    towed, mid, full = (frame.iloc[i] for i in range(3))

    def ratio(value, reference):
        return f"{value / reference:.2f}" if np.isfinite(value) and np.isfinite(reference) \
            and reference != 0 else "—"

    one = lambda v: "1" if np.isfinite(v) else "—"  # noqa: E731
    rows = [{"": "Fujimoto (1977): R′, P′ − f′W",
             "towed resistance [kgf]": shown(kgf(towed.rolling_resistance)),
             "÷ F. (towed)": one(towed.rolling_resistance),
             "net pull s = 20 % [kgf]": shown(kgf(mid.net_drawbar_pull)),
             "÷ F. (20 %)": one(mid.net_drawbar_pull),
             "net pull s = 100 % [kgf]": shown(kgf(full.net_drawbar_pull)),
             "÷ F. (100 %)": one(full.net_drawbar_pull)},
            {"": "Fujimoto (1977): P′ (eq. 21, the paper's)", "towed resistance [kgf]": "",
             "÷ F. (towed)": "", "net pull s = 20 % [kgf]": shown(kgf(mid.drawbar_pull)),
             "÷ F. (20 %)": ratio(mid.drawbar_pull, mid.net_drawbar_pull),
             "net pull s = 100 % [kgf]": shown(kgf(full.drawbar_pull)),
             "÷ F. (100 %)": ratio(full.drawbar_pull, full.net_drawbar_pull)}]
    for _, label, resistance, pull in COMPARABLE:
        row = {"": label, "towed resistance [kgf]": shown(kgf(towed[resistance])),
               "÷ F. (towed)": ratio(towed[resistance], towed.rolling_resistance)}
        for at, name in ((mid, "20 %"), (full, "100 %")):
            value = at[pull] if pull else np.nan
            row[f"net pull s = {name} [kgf]"] = shown(kgf(value)) if pull else ""
            row[f"÷ F. ({name})"] = ratio(value, at.net_drawbar_pull) if pull else ""
        rows.append(row)
    numerics = ", ".join(f"{symbol} = {towed[column]:.3g} ({SHORT[model]})"
                         for model, (column, symbol) in NUMERICS.items()
                         if np.isfinite(towed[column]))
    if numerics:
        notes = [f"Numerics at this load: {numerics}. Turnage's clay numeric has no published "
                 "pull or resistance equation to go with it."] + notes
    notes.append("Assumed for every model: RCI = CI; the Wismer–Luth torque takes r = D/2 − δ. "
                 "Towed resistance is each model's motion resistance at s = 0 (Brixius's "
                 "includes its +0.04, so its net traction there is −W/Bn, not −MR).")
    return pd.DataFrame(rows), notes


def cross_check_ranges(d):
    """{"towed resistance" | "net pull at 100 % slip": (Fujimoto, lowest, highest model)} [N].

    Only quantities where Fujimoto and at least one model give a value.
    """
    frame, _ = cross_check(d)
    towed, full = frame.iloc[0], frame.iloc[-1]
    out = {}
    for what, fujimoto, values in (
            ("towed resistance", towed.rolling_resistance, [towed[r] for _, _, r, _ in COMPARABLE]),
            ("net pull at 100 % slip", full.net_drawbar_pull,
             [full[p] for _, _, _, p in COMPARABLE if p])):
        values = np.array([v for v in values if np.isfinite(v)])
        if np.isfinite(fujimoto) and len(values):
            out[what] = (float(fujimoto), float(values.min()), float(values.max()))
    return out


def ratio_range(fujimoto, lo, hi):
    """"a–b", the models' values ÷ Fujimoto's, or why there is no meaningful ratio.

    >>> ratio_range(100.0, 80.0, 120.0), ratio_range(-112.0, -832.1, 367.5)
    ('0.80–1.20', 'opposite signs')
    >>> ratio_range(-100.0, -150.0, -50.0)
    '0.50–1.50'
    """
    if fujimoto == 0 or not (lo > 0 and fujimoto > 0 or hi < 0 and fujimoto < 0):
        return "opposite signs"
    a, b = sorted((lo / fujimoto, hi / fujimoto))
    return f"{a:.2f}–{b:.2f}"


def cross_check_sentence(d):
    """One sentence on where Fujimoto and the cone-index models agree, from the numbers."""
    parts = []
    for what, (fujimoto, lo, hi) in cross_check_ranges(d).items():
        where = ("within the models' range" if lo <= fujimoto <= hi else
                 "above all of them" if fujimoto > hi else "below all of them")
        ratios = ratio_range(fujimoto, lo, hi)
        ratios = ("some models and Fujimoto differ in sign" if ratios == "opposite signs"
                  else f"model ÷ Fujimoto {ratios}")
        parts.append(f"{what} {kgf(fujimoto):.4g} kgf against the models' "
                     f"{kgf(lo):.4g} to {kgf(hi):.4g} kgf ({where}; {ratios})")
    if not parts:
        return ("Fujimoto's model finds the tire immobilised here, so there is nothing to set "
                "beside the cone-index models' values.")
    return "Fujimoto gives " + "; and ".join(parts) + "."


def pressure_ranges_short(intervals, scanned):
    """Intervals of pressure [Pa] as a short string in kgf/cm² for the summary record.

    >>> from terra.units import KGF_CM2 as P
    >>> pressure_ranges_short([(0.091 * P, 0.638 * P)], (0.091 * P, 4.5 * P))
    '0.091–0.638'
    >>> pressure_ranges_short([], (0.052 * P, 4.5 * P)), pressure_ranges_short(None, (P, P))
    ('none in 0.052–4.5', None)
    """
    if intervals is None:
        return None
    if not intervals:
        lo, hi = (kgf_cm2(v) for v in scanned)
        return f"none in {lo:.3g}–{hi:.3g}"
    return "; ".join(f"{kgf_cm2(a):.3g}–{kgf_cm2(b):.3g}" for a, b in intervals)


def summary(d, case, spread=None, facts=None):
    """The flat record the batch reads back from the report (paper units in the names).

    ``facts`` (:func:`summary_facts`) saves recomputing what the summary box computed.
    """
    facts = facts or summary_facts(d, spread)
    best_p, best_r = facts["best"]
    mobile = facts["mobility"]
    ranges = cross_check_ranges(d)

    def ratios(what):
        return ratio_range(*ranges[what]) if what in ranges else "—"

    return {
        "tire": case.get("tire", ""), "soil": case.get("soil", ""),
        "title": title(d, case),
        "state": d.towed.state, "state_full_slip": d.spinning.state, "law": d.law,
        "k": d.value("k"),
        "load_kgf": kgf(d.value("load")),
        "inflation_pressure_kgf_cm2": kgf_cm2(d.value("inflation_pressure")),
        "critical_pressure_kgf_cm2": kgf_cm2(d.towed.critical_pressure),
        "sinkage_cm": to_paper(d.towed.sinkage, "m")[0],
        "rut_resistance_kgf": kgf(d.towed.rut_resistance),
        "tire_resistance_kgf": kgf(d.towed.tire_resistance),
        "rolling_resistance_kgf": kgf(d.towed.rolling_resistance),
        "max_drawbar_pull_kgf": kgf(d.spinning.drawbar_pull),
        "max_net_drawbar_pull_kgf": kgf(d.spinning.net_drawbar_pull),
        "probability_immobilised": None if spread is None
        else float(spread.probabilities["immobilised"][0]),
        "probability_immobilised_full_slip": None if spread is None
        else float(spread.probabilities["immobilised"][1]),
        "sinkage_p05_cm": None if spread is None else to_paper(spread.percentiles["sinkage"][0][0], "m")[0],
        "sinkage_p95_cm": None if spread is None else to_paper(spread.percentiles["sinkage"][0][2], "m")[0],
        "rolling_resistance_p05_kgf": None if spread is None
        else kgf(spread.percentiles["rolling_resistance"][0][0]),
        "rolling_resistance_p95_kgf": None if spread is None
        else kgf(spread.percentiles["rolling_resistance"][0][2]),
        "uncertainty_seed": None if spread is None else spread.seed,
        "cross_check_resistance_ratio": ratios("towed resistance"),
        "cross_check_pull_ratio": ratios("net pull at 100 % slip"),
        "max_torque_kgf_m": to_paper(d.spinning.torque, "N*m")[0],
        "load_capacity_kgf": kgf(d.towed.load_capacity),
        "least_resistance_pressure_kgf_cm2": None if best_p is None else best_p / KGF_CM2,
        "sinkage_m": d.towed.sinkage, "rolling_resistance_N": d.towed.rolling_resistance,
        "max_drawbar_pull_N": d.spinning.drawbar_pull,
        "max_net_drawbar_pull_N": d.spinning.net_drawbar_pull, "max_torque_N_m": d.spinning.torque,
        "estimated_inputs": ", ".join(n for n, v in d.inputs.items()
                                      if v.source in ESTIMATED),
        "max_load_towed_kgf": kgf(mobile["max_load"][0]),
        "max_load_full_slip_kgf": kgf(mobile["max_load"][1]),
        "mobile_pressures_kgf_cm2": pressure_ranges_short(mobile["pressures"][0],
                                                          mobile["range"]),
        "mobile_pressures_full_slip_kgf_cm2": pressure_ranges_short(mobile["pressures"][1],
                                                                    mobile["range"]),
        "recommendation": recommendation(d, facts),
        **summary_fields(facts["limits"]),
    }


# ---------------------------------------------------------------------------------------
# What page one says (terra.reports.page_one lays it out): the states, the pressures
# that carry the load, and the advice

#: From this probability of being immobilised (towed or at 100 % slip) the
#: recommendation is about the stuck risk rather than the inflation pressure.
HIGH_STUCK_RISK = 0.10
#: A pressure change that cuts the towed R′ by less than this share is not recommended:
#: the case is at or near its optimum.
NEAR_OPTIMUM = 0.02
#: Below this fraction of the tire's own pressure, advice to lower it says to check the
#: tire's rating (terra knows no rated pressures).
RATED_CHECK = 0.7


def pressure_intervals(intervals, scanned, note=True):
    """Where a load is carried, from :func:`terra.reports.design.carrying_pressures`.

    >>> from terra.units import KGF_CM2 as P
    >>> pressure_intervals([(0.1 * P, 0.64 * P)], (0.1 * P, 4.5 * P))
    'pi ≤ 0.64 kgf/cm² (of 0.1–4.5 scanned)'
    >>> pressure_intervals([], (0.1 * P, 4.5 * P))
    'none in 0.1–4.5 kgf/cm²'
    >>> pressure_intervals([(0.1 * P, 4.5 * P)], (0.1 * P, 4.5 * P))
    'all of 0.1–4.5 kgf/cm²'

    ``note=False`` leaves out "(of … scanned)".
    """
    lo, hi = (kgf_cm2(v) for v in scanned)
    span = f"{lo:.3g}–{hi:.3g}"
    if intervals is None:
        return "not scanned (δ, R0/W given directly)"
    if not intervals:
        return f"none in {span} kgf/cm²"
    parts = []
    for a, b in intervals:
        at_low, at_high = np.isclose(a, scanned[0]), np.isclose(b, scanned[1])
        if at_low and at_high:
            return f"all of {span} kgf/cm²"
        parts.append(f"pi ≤ {kgf_cm2(b):.3g}" if at_low else
                     f"pi ≥ {kgf_cm2(a):.3g}" if at_high else
                     f"{kgf_cm2(a):.3g} ≤ pi ≤ {kgf_cm2(b):.3g}")
    return " or ".join(parts) + " kgf/cm²" + (f" (of {span} scanned)" if note else "")


def _pressure_move(intervals, scanned, pi):
    """"lower the inflation pressure to 0.638 kgf/cm² or less" towards the nearest interval."""
    a, b = min(intervals, key=lambda ab: 0.0 if ab[0] <= pi <= ab[1]
               else min(abs(pi - ab[0]), abs(pi - ab[1])))
    if b < pi:
        return f"lower the inflation pressure to {kgf_cm2(b):.3g} kgf/cm² or less" + (
            "" if np.isclose(a, scanned[0]) else f" (not below {kgf_cm2(a):.3g})")
    if a > pi:
        return f"raise the inflation pressure to {kgf_cm2(a):.3g} kgf/cm² or more" + (
            "" if np.isclose(b, scanned[1]) else f" (not above {kgf_cm2(b):.3g})")
    return "keep the inflation pressure"


def state_line(d, r):
    """The state of one result (towed or at 100 % slip) and why, in one clause."""
    pi, p0, q = (d.value(n) for n in ("inflation_pressure", "carcass_pressure", "q"))
    load = d.value("load")
    crit = r.critical_pressure
    if r.state == "immobilised":
        return (f"W = {number(kgf(load))} kgf exceeds the {number(kgf(r.load_capacity))} kgf "
                "the soil carries with the entry point at axle level: no equilibrium")
    if r.state == "firm":
        return (f"W = {number(kgf(load))} kgf ≤ 2 r b q sin θ2 = "
                f"{number(kgf(firm_limit(d)))} kgf: the soil carries it without a rut")
    if r.state == "rigid":
        why = (f"pi = {kgf_cm2(pi):.3g} ≥ q − p0 = {kgf_cm2(crit):.3g} kgf/cm²" if crit > 0
               else f"q − p0 = {kgf_cm2(crit):.3g} kgf/cm² ≤ 0")
        return f"{why}: the tire acts as a rigid wheel of radius r = D/2"
    return (f"pi = {kgf_cm2(pi):.3g} < q − p0 = {kgf_cm2(crit):.3g} kgf/cm²: tire and soil "
            f"both deform, a rigid wheel of radius r′ = {100 * r.deformed_radius:.4g} cm")


def summary_facts(d, spread=None):
    """Everything page one needs beyond the results: mobility and the best pressure.

    ``{"mobility": terra.reports.design.mobility(d), "best": (pressure [Pa], R′ [N]) or
    (None, None), "stuck": (towed, full slip) probabilities or (None, None), "limits" and
    "maps": the softest soil crossed and the go/no-go maps (terra.reports.mobility_map;
    their percentiles and contours with ``spread``'s seed, none without it)}``.
    """
    stuck = (None, None) if spread is None else tuple(
        float(spread.probabilities["immobilised"][i]) for i in (0, 1))
    seed = BAND_SEED if spread is None else spread.seed
    maps = mobility_maps(d, samples=MAP_SAMPLES if spread is not None else 0, seed=seed)
    limits = case_limits(d, LIMIT_SAMPLES if spread is not None else None, seed, maps)
    return {"mobility": mobility(d), "best": least_resistance_pressure(d), "stuck": stuck,
            "limits": limits, "maps": maps}


def recommendation(d, facts):
    """One sentence of advice computed from the case's numbers (see :func:`summary_facts`)."""
    m, (best_p, best_r) = facts["mobility"], facts["best"]
    load, pi = d.value("load"), d.value("inflation_pressure")
    stuck = [p or 0.0 for p in facts["stuck"]]
    for i, (r, label) in enumerate(((d.towed, "towed"), (d.spinning, "at 100 % slip"))):
        if r.state != "immobilised":
            continue
        intervals = m["pressures"][i]
        limit = number(kgf(m["max_load"][i]))
        if intervals:
            return (f"Immobilised {label}: lower the load to at most {limit} kgf at this "
                    f"pressure, or {_pressure_move(intervals, m['range'], pi)}, where the soil "
                    f"carries {number(kgf(load))} kgf {label}.")
        if intervals is None:
            return (f"Immobilised {label}: lower the load to at most {limit} kgf (δ and R0/W "
                    "were given directly, so no other inflation pressure was tried).")
        low, high = (kgf_cm2(v) for v in m["range"])
        advice = (f"Immobilised {label} at every inflation pressure in {low:.3g}–{high:.3g} "
                  f"kgf/cm²: lower the load to at most {limit} kgf, or use a wider or larger "
                  "tire")
        full = m["pressures"][1]
        if i == 0 and full:  # the box's "Pressures that carry it, at s = 1" is not empty
            move = _pressure_move(full, m["range"], pi)
            advice += (f"; at 100 % slip the soil carries {number(kgf(load))} kgf "
                       + ("at this inflation pressure" if move.startswith("keep")
                          else f"if you {move}"))
        return advice + "."
    worst = int(np.argmax(stuck))
    if stuck[worst] >= HIGH_STUCK_RISK:
        label = ("towed", "at 100 % slip")[worst]
        margin = m["max_load"][worst] / load - 1.0
        advice = (f"High stuck risk ({percent(stuck[worst])} of the samples {label}): the "
                  f"soil's nominal limit, {number(kgf(m['max_load'][worst]))} kgf, is only "
                  f"{100 * margin:.0f} % above the load; reduce the load")
        if best_p is not None and best_p < pi:
            advice += f" or lower the inflation pressure towards {kgf_cm2(best_p):.3g} kgf/cm²"
        return advice + "."
    if best_p is None:
        if any(n in d.inputs for n in ("deflection", "rigid_rolling_resistance_coefficient")):
            return ("No pressure advice: δ and R0/W were given directly, and hold at this "
                    "pressure only; give the constants of eqs. 12–16 to sweep it.")
        return "No inflation pressure in the range carries the load towed: reduce the load."
    own = d.towed.rolling_resistance
    saving = (own - best_r) / own if np.isfinite(own) and own > 0 else 0.0
    best = f"{kgf_cm2(best_p):.3g} kgf/cm²"
    if saving < NEAR_OPTIMUM:
        return (f"At or near its optimum: pi = {kgf_cm2(pi):.3g} kgf/cm² gives R′ within "
                f"{max(100 * saving, 0):.1f} % of the least, {number(kgf(best_r))} kgf at "
                f"{best}; keep the pressure.")
    edge = ""
    low, high = m["range"]
    if np.isclose(best_p, low, rtol=1e-3) or np.isclose(best_p, high, rtol=1e-3):
        edge = " (the end of the range scanned: check the tire's rated pressures)"
    verb = "Lower" if best_p < pi else "Raise"
    if best_p < RATED_CHECK * pi and not edge:
        edge = " (if the tire is rated for it at this load)"
    risk = f"; stuck risk {percent(max(stuck))}" if max(stuck) > STUCK_WARNING else ""
    return (f"{verb} the inflation pressure towards {best}{edge} to reduce R′ by "
            f"{100 * saving:.0f} %, from {number(kgf(own))} to {number(kgf(best_r))} kgf{risk}.")

