"""Page one of a design report: the summary box, an HTML fragment with inline styles.

The numbers come from :mod:`terra.reports.design`, the sentences from
:mod:`terra.reports.text`; this module lays them out.
"""

import html

import numpy as np

from ..equations.elastic_tire import firm_contact_length, firm_normal_stress
from ..units import to_paper
from .design import firm_limit
from .mobility_text import softest_soil
from .style import STATE_COLOURS, force, kgf, kgf_cm2, number, percent, pressure
from .text import STUCK_WARNING, pressure_intervals, recommendation, state_line, summary_facts

_BOX = ("border:1px solid #9fb3c8;border-left:5px solid {colour};background:#f6f8fa;"
        "padding:.55rem .85rem .6rem;margin:0 0 1.2rem;font-size:.9rem;line-height:1.35;"
        "color:#1f2328;break-inside:avoid;page-break-inside:avoid")
_CELL = "padding:.14rem .5rem .14rem 0;border:none;vertical-align:top;background:none;"
_SMALL = "font-size:.82em;color:#57606a"


def _row(label, value, extra="", cls=""):
    return (f'<tr class="terra-summary-row{(" " + cls) if cls else ""}">'
            f'<th scope="row" style="{_CELL}text-align:left;font-weight:600;white-space:nowrap">'
            f'{label}</th><td style="{_CELL}text-align:left">{value}</td>'
            f'<td style="{_CELL}text-align:left;{_SMALL}">{extra}</td></tr>')


def _with_si(paper_text, si_text):
    return f'{html.escape(paper_text)} <span class="terra-summary-si" style="{_SMALL}">' \
           f'({html.escape(si_text)})</span>'


def summary_box(d, case, spread=None, facts=None):
    """Page one of a design report: the answer, as an HTML fragment.

    A ``<section class="terra-summary">``: the state and why (towed, and at 100 % slip if
    different); z′0, R′, P′ and T′ (s = 1) in the paper's units with SI beside them and
    their 5–95 % ranges from ``spread`` (:func:`terra.reports.design.result_spread`); the
    probability of being immobilised; the critical pressure and the pressure of least
    R′; the largest load the soil carries; what would make an immobilised case mobile;
    why a firm case makes no rut; and one recommendation computed from these numbers.
    Inline styles only (legible without the report's CSS); no scripts, nothing external.
    """
    facts = facts or summary_facts(d, spread)
    m = facts["mobility"]
    towed, full = d.towed, d.spinning
    load, pi = d.value("load"), d.value("inflation_pressure")
    esc = html.escape

    state = (f'<strong style="color:{STATE_COLOURS[towed.state]}">{towed.state.capitalize()}'
             f'</strong> {"towed and at 100 % slip" if full.state == towed.state else "towed"}'
             f" — {esc(state_line(d, towed))}.")
    if full.state != towed.state:
        state += (f' At 100 % slip <strong style="color:{STATE_COLOURS[full.state]}">'
                  f"{full.state}</strong> — {esc(state_line(d, full))}.")

    def band(name, i, unit):
        if spread is None:
            return ""
        lo, hi = (to_paper(v, unit)[0]
                  for v in spread.percentiles[name][i][[0, 2]])
        if not (np.isfinite(lo) and np.isfinite(hi)):
            return "5–95 %: — (immobilised in every sample)"
        if number(lo) == number(hi):
            return "5–95 %: no declared uncertainty moves it"
        shown = {"m": "cm", "N": "kgf", "N*m": "kgf·m"}[unit]
        return f"5–95 %: {number(lo)} – {number(hi)} {shown}"

    def result(value, unit, immobile):
        if not np.isfinite(value):
            return '<span style="color:#d62728">— immobilised</span>' if immobile else "—"
        if unit == "m":
            return _with_si(f"{number(100 * value)} cm", f"{number(value)} m")
        if unit == "N":
            return _with_si(*force(value))
        return _with_si(f"{number(to_paper(value, 'N*m')[0])} kgf·m",
                        f"{number(value / 1000)} kN·m")

    rows = [
        _row("Rut depth z′0 (towed)",
             result(towed.sinkage, "m", towed.state == "immobilised"), band("sinkage", 0, "m")),
        _row("Rolling resistance R′ (towed)",
             result(towed.rolling_resistance, "N", towed.state == "immobilised"),
             band("rolling_resistance", 0, "N")),
        _row("Max. drawbar pull P′ (s = 1)",
             result(full.drawbar_pull, "N", full.state == "immobilised"),
             band("drawbar_pull", 1, "N")),
        _row("Max. torque T′ (s = 1)",
             result(full.torque, "N*m", full.state == "immobilised"), band("torque", 1, "N*m")),
    ]
    stuck_towed, stuck_full = facts["stuck"]
    if spread is not None:
        colour = "#d62728" if max(stuck_towed, stuck_full) > STUCK_WARNING else "inherit"
        rows.append(_row("Risk of getting stuck",
                         f'<span style="color:{colour}">{percent(stuck_towed)} towed, '
                         f"{percent(stuck_full)} at 100 % slip</span>",
                         f"share of {spread.n:,} samples immobilised"))
    crit = towed.critical_pressure
    side = ("above it: acts as a rigid wheel" if pi >= crit else "below it: deforms") \
        if crit > 0 else "≤ 0: a rigid wheel at any pi"
    rows.append(_row("Critical pressure q − p0", _with_si(*pressure(crit)),
                     esc(f"this tire {kgf_cm2(pi):.3g} kgf/cm², {side}")))
    best_p, best_r = facts["best"]
    if best_p is not None:
        rows.append(_row("Least R′ at pressure", _with_si(*pressure(best_p)),
                         esc(f"R′ = {number(kgf(best_r))} kgf there (towed)")))
    else:
        why = ("δ, R0/W given directly: not swept" if m["pressures"][0] is None
               else "no pressure scanned carries the load towed")
        rows.append(_row("Least R′ at pressure", "—", esc(why)))
    limits = [f"{number(kgf(w))} kgf {label}" + (" (δ reaches r)" if by == "deflection" else "")
              for w, by, label in zip(m["max_load"], m["limited_by"], ("towed", "at s = 1"))]
    here = f"this load {number(kgf(load))} kgf at pi = {kgf_cm2(pi):.3g} kgf/cm²" + (
        "; δ held as given" if m["pressures"][0] is None else "")
    rows.append(_row("Largest load carried", esc(" · ".join(limits)), esc(here)))
    label, value, note = softest_soil(d, facts["limits"], facts["maps"][1])
    rows.append(_row(label, esc(value), esc(note), cls="terra-summary-softest"))
    if "immobilised" in (towed.state, full.state):
        for i, label in enumerate(("towed", "at s = 1")):
            rows.append(_row(f"Pressures that carry it, {label}",
                             esc(pressure_intervals(m["pressures"][i], m["range"])),
                             esc(f"W = {number(kgf(load))} kgf, same tire"),
                             cls="terra-summary-mobility"))
    firm_note = ""
    if towed.state == "firm":
        r = 0.5 * d.value("diameter")
        length = firm_contact_length(towed.theta2, r)
        sigma = firm_normal_stress(load, towed.theta2, r, d.value("width"))
        firm_note = (
            f'<p class="terra-summary-firm" style="margin:.35rem 0 0">'
            f"<strong>No rut forms.</strong> {esc(number(kgf(load)))} kgf is below the "
            f"{esc(number(kgf(firm_limit(d))))} kgf (2 r b q sin θ2) that the flat contact, "
            f"L = 2 r sin θ2 = {100 * length:.3g} cm long, carries without yielding: it bears "
            f"σ = W/(bL) = {kgf_cm2(sigma):.3g} kgf/cm² ≤ q = {kgf_cm2(d.value('q')):.3g} "
            f"kgf/cm², so R′ = f′W (tire deformation only).</p>")
    law = f"law g = {d.law}, k = {d.value('k'):g}"
    header = (f'<h2 class="terra-summary-title" style="font-size:1.1rem;margin:0 0 .35rem;'
              f'color:#1c3d5a;border:none">Summary '
              f'<span style="font-weight:normal;font-size:.85rem;color:#57606a">— '
              f"{esc(f'W = {number(kgf(load))} kgf ({number(load / 1000)} kN), pi = ')}"
              f"{esc(f'{kgf_cm2(pi):.3g} kgf/cm² ({pi / 1000:.3g} kPa), {law}')}</span></h2>")
    advice = (f'<p class="terra-summary-recommendation" style="margin:.45rem 0 0;padding:.35rem '
              f'.55rem;background:#fff;border:1px solid #d0d7de">'
              f"<strong>Recommendation.</strong> {esc(recommendation(d, facts))}</p>")
    box = _BOX.format(colour=STATE_COLOURS[towed.state])
    return (f'<section class="terra-summary" style="{box}">{header}'
            f'<p class="terra-summary-state" style="margin:0 0 .35rem">{state}</p>'
            f'<table class="terra-summary-table" style="border-collapse:collapse;width:100%;'
            f'margin:0;font-size:1em;table-layout:auto">'
            f"<tbody>{''.join(rows)}</tbody></table>{firm_note}{advice}</section>")
