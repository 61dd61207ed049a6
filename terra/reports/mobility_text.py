"""The words of a design report's "Will it move?": page one's line on the softest soil
the tire crosses, the section's table and sentences, and the summary record's fields.

The numbers come from :mod:`terra.reports.mobility_map` (:class:`CaseLimits`, the maps).

>>> from terra.reports.design import build_case, design
>>> from terra.reports.mobility_map import case_limits
>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2",
...                       inflation_pressure="1.2 kgf/cm**2"))
>>> softest_soil(d, case_limits(d, n=None))[1]
'self-propels, at most 20 % slip (assumed), on this soil type down to CI ≈ 2.30 kgf/cm²; towed down to 2.38'
"""

import numpy as np
import pandas as pd

from ..equations.cone_index import cone_index_from_radial_stress
from ..mobility import Q_SCAN
from ..units import KGF, KGF_CM2
from .mobility_map import CONTOURS, pressures_self_propelling
from .style import percent, strength


def _how(d, c):
    """"at most 20 % slip (assumed)" and, with a required pull, "pulling 500 kgf"."""
    smax = c.value("maximum_slip")
    text = f"at most {100 * smax:.3g} % slip" + (" (assumed)" if c.slip_assumed else "")
    pull = c.value("required_pull")
    return text + (f", pulling {pull / KGF:,.0f} kgf" if pull > 0 else "")


def _limit(c, which):
    """(CI limit [Pa], q limit [Pa]) of "towed" or "self_propelled"."""
    m = c.mobility
    return (float(getattr(m, f"minimum_cone_index_{which}")[0]),
            float(getattr(m, f"minimum_q_{which}")[0]))


def _lowest(c, which, i):
    """A percentile of a CI limit, "≤ 1.00" where eq. 31's scatter takes it below the CI of
    the scan's lowest q (the samples' CI can fall below where eq. 31 gives q > 0)."""
    v = c.percentile(f"minimum_cone_index_{which}", i)
    floor = float(cone_index_from_radial_stress(Q_SCAN[0]))
    return f"≤ {strength(floor)}" if v < floor else strength(v)


def _down_to(c, which, confidence=True, short=False):
    """"down to CI ≈ 2.30 kgf/cm², 2.96 with 95 % confidence" (``short``: "down to
    2.30"), or the scan's end."""
    ci, q = _limit(c, which)
    if np.isnan(ci):
        return "on no soil of the scan"
    if q <= Q_SCAN[0]:
        unit = "" if short else " kgf/cm²"
        return f"on every soil of the scan, down to CI ≈ {strength(ci)}{unit}"
    text = f"down to {strength(ci)}" if short else f"down to CI ≈ {strength(ci)} kgf/cm²"
    p95 = c.percentile(f"minimum_cone_index_{which}", 2)
    if confidence and c.spread is not None:
        text += (f", {strength(p95)} with 95 % confidence" if np.isfinite(p95)
                 else ", no 95 % figure (over 5 % of the samples never do in the scan)")
    return text


def _needs(d, c, which, short=False):
    """"CI ≥ 3.90 kgf/cm², q 1.5 % higher than this soil's (5.29 with 95 % confidence)"."""
    ci, q = _limit(c, which)
    if np.isnan(ci):
        return f"a soil firmer than the scan's firmest (q = {Q_SCAN[1] / KGF_CM2:.3g} kgf/cm²)"
    p95 = c.percentile(f"minimum_cone_index_{which}", 2)
    sure = f" ({strength(p95)} with 95 % confidence)" if np.isfinite(p95) else ""
    higher = 100 * (q / d.value("q") - 1)
    return (f"CI ≥ {strength(ci)}{'' if short else ' kgf/cm²'}, q {higher:.2g} % "
            f"higher{'' if short else ' than this soil' + chr(8217) + 's'}{sure}")


def softest_soil(d, c, pressure_map=None):
    """Page one's line: (label, value, note), plain text.

    How soft a soil of this type (only its strength varied) the tire still crosses at its
    load and pressure, towed and self-propelled; where it does not move on its own soil,
    how much firmer the soil must be and whether driving is enough. ``pressure_map``
    (:func:`terra.reports.mobility_map.mobility_maps`) adds, for a tire that does not
    self-propel here, the pressures of the map at which it would.
    """
    how = _how(d, c)
    stuck = ("immobilised towed here" if d.towed.state == "immobilised"
             else "towed, its rut is deeper than maximum_sinkage here")
    if c.self_here and c.towed_here:
        where = _down_to(c, "self_propelled")
        where = where.replace("of the scan", "of this type scanned") if where.startswith("on") \
            else f"on this soil type {where}"
        value = f"self-propels, {how}, {where}; towed {_down_to(c, 'towed', False, True)}"
    elif c.self_here:
        value = (f"{stuck}: moving towed needs {_needs(d, c, 'towed')}; driving is enough: "
                 f"it self-propels, {how}, {_down_to(c, 'self_propelled')}")
    else:
        towed = (f"moves towed {_down_to(c, 'towed', False)}" if c.towed_here
                 else f"{stuck}: moving towed needs {_needs(d, c, 'towed')}")
        driving = "does not self-propel here" if c.towed_here else \
            "driving is not enough at this pressure"
        value = (f"{towed}; {driving}, {how}: that needs "
                 f"{_needs(d, c, 'self_propelled', short=not c.towed_here)}")
        if pressure_map is not None:
            intervals, (low, high) = pressures_self_propelling(pressure_map)
            span = f"{low / KGF_CM2:.3g}–{high / KGF_CM2:.3g}"
            if intervals:
                shown = " or ".join(f"{a / KGF_CM2:.3g}–{b / KGF_CM2:.3g}" for a, b in intervals)
                value += (f"; at pi = {shown} kgf/cm² (of the map's {span}) it self-propels on "
                          "this soil")
            else:
                value += f"; nor at any pressure of the map ({span} kgf/cm²)"
    same = not np.isfinite(c.measured) or abs(c.measured - c.cone_index) < 0.005 * KGF_CM2
    measured = "" if same else f"; {strength(c.measured)} measured"
    note = (f"this soil: q = {strength(d.value('q'))} kgf/cm² (CI {strength(c.cone_index)} by "
            f"eq. 31{measured}); CI limits: q limits through eq. 31, an estimate")
    if c.spread is not None:
        note += f"; {c.spread.n:,} samples"
    return "Softest soil crossed", value, note


def limits_table(d, c):
    """The limits, towed and self-propelled: q and CI, their 5–95 % and on this soil."""
    rows = []
    for which, label, here in (("towed", "moves towed (s = 0)", c.towed_here),
                               ("self_propelled", f"self-propels, {_how(d, c)}", c.self_here)):
        ci, q = _limit(c, which)
        band = "—"
        if c.spread is not None:
            lo, hi = (c.percentile(f"minimum_cone_index_{which}", i) for i in (0, 2))
            low = _lowest(c, which, 0)
            band = f"{low} – {strength(hi)}" if np.isfinite(lo) and np.isfinite(hi) else \
                f"{low} – none in the scan" if np.isfinite(lo) else "none in the scan"
        rows.append({"": label,
                     "limit q* [kgf/cm²]": ("none in the scan" if np.isnan(q)
                                            else f"{q / KGF_CM2:.3g}"),
                     "limit CI [kgf/cm²] (eq. 31)": "—" if np.isnan(ci) else strength(ci),
                     "CI 5–95 %": band, "on this soil": "yes" if here else "no"})
    return pd.DataFrame(rows)


def operating_sentences(d, c):
    """The operating point and the best tractive efficiency, in a sentence or two."""
    pull, slip = c.value("required_pull"), c.value("operating_slip")
    te, best = c.value("tractive_efficiency"), c.value("maximum_tractive_efficiency")
    at = c.value("slip_at_maximum_tractive_efficiency")
    out = []
    if pull > 0:
        out.append(f"Pulling {pull / KGF:,.0f} kgf on this soil it runs at s = {100 * slip:.3g} %"
                   + (f", with a tractive efficiency of {100 * te:.0f} %" if np.isfinite(te)
                      else "")
                   + "." if np.isfinite(slip) else
                   f"No slip up to 100 % gives a net pull of {pull / KGF:,.0f} kgf on this soil.")
    out.append(f"The best tractive efficiency, {100 * best:.0f} %, is at s = {100 * at:.3g} %."
               if np.isfinite(best) else "The net pull is negative at every slip: there is no "
               "tractive efficiency to give.")
    if c.spread is not None:
        p = float(c.spread.probability_self_propelled[0])
        out.append(f"It self-propels on this soil in {percent(p)} of {c.spread.n:,} samples of "
                   "the uncertain inputs.")
    return " ".join(out)


#: The limits as terra.mobility's notes name them, and as a sentence does.
LIMIT_WORDS = {"minimum_cone_index_towed": "towed", "minimum_cone_index_self_propelled":
               "self-propelled"}
FITTED = "the range eq. 31 was fitted on"


def limits_notes(c):
    """The limits' warnings (terra.mobility) as sentences, those on eq. 31's fitted range
    in one."""
    notes = [n for n in str(c.mobility.notes[0]).split("; ") if n]
    text = [n[0].upper() + n[1:] + "." for n in notes if FITTED not in n]
    outside = [LIMIT_WORDS[n.split(" ≈ ")[0]] for n in notes if FITTED in n]
    if outside:
        text.append(f"The {' and the '.join(outside)} limit"
                    f"{'s lie' if len(outside) > 1 else ' lies'} outside 2.5–4.7 kgf/cm², the "
                    "cone indices eq. 31 was fitted on.")
    return " ".join(text)


#: Why a cone-index model's limit is missing, from the words of its note
#: (terra.crosscheck.minimum_cone_index).
PEER_REASONS = (("never reaches", "never reach the pull ratio required_pull/W at s ≤ s_max"),
                ("needs section_height", "need the section height h"),
                ("δ ≥ h", "have δ ≥ h"))


def _missing_peers(maps):
    """"Wismer–Luth and Brixius never reach …" for the models whose curve is missing."""
    parts = []
    for words, reason in PEER_REASONS:
        names = list(dict.fromkeys(n.split(":")[0] for m in maps for n in m.peer_notes
                                   if words in n))
        if names:
            parts.append(f"{' and '.join(names)} {reason}")
    return "" if not parts else " Where a curve stops, " + "; ".join(parts) + "."


def maps_caption(d, maps):
    """What the maps show and hold fixed, as Markdown."""
    load, _ = maps
    held = (" δ and R0/W, given directly, are held at their values (they hold at this load "
            "and pressure only)." if load.held else "")
    levels = " / ".join(f"{100 * c:.0f}" for c in CONTOURS)
    samples = (f"; the {levels} % contours of the probability of self-propelling "
               f"({load.samples:,} samples, eq. 31's scatter included, seed {load.seed})"
               if load.samples else "")
    return (f"**Go/no-go maps** from a quarter to twice the case's load (left) and over the "
            f"inflation pressures of the pressure curve (right): each cell a soil of this type "
            f"with q from CI by eq. 31"
            f"{samples}; the limits of Fujimoto (black) and of the cone-index models "
            "(RCI = CI assumed; empirical fits to other tires and soils)."
            f"{_missing_peers(maps)}{held}")


def maps_alt(d, maps, c):
    """The maps' alt text: what they show and where this case lies."""
    ci = _limit(c, "self_propelled")[0]
    limit = "none in the scan" if np.isnan(ci) else f"CI ≈ {strength(ci)} kgf/cm²"
    return ("Two go/no-go maps over cone index (log scale) against load and against "
            "inflation pressure, coloured by outcome: moves towed and self-propels, "
            "self-propels only, moves towed only, neither; with the 5, 50 and 95 % contours "
            "of the probability of self-propelling, Fujimoto's limits and the cone-index "
            f"models' limits. This case, at CI ≈ {strength(c.cone_index)} kgf/cm², "
            f"{'self-propels' if c.self_here else 'does not self-propel'}; its self-propelled "
            f"limit is {limit}.")


def summary_fields(c):
    """The summary record's mobility fields (paper units in the names, and SI)."""
    def ci(which, i=None):
        v = _limit(c, which)[0] if i is None else c.percentile(f"minimum_cone_index_{which}", i)
        return None if not np.isfinite(v) else v / KGF_CM2

    finite = lambda v: None if not np.isfinite(v) else v  # noqa: E731
    return {
        "minimum_cone_index_self_propelled_kgf_cm2": ci("self_propelled"),
        "minimum_cone_index_towed_kgf_cm2": ci("towed"),
        "minimum_cone_index_self_propelled_p95_kgf_cm2": ci("self_propelled", 2),
        "minimum_cone_index_self_propelled_Pa": finite(_limit(c, "self_propelled")[0]),
        "minimum_cone_index_towed_Pa": finite(_limit(c, "towed")[0]),
        "probability_self_propelled": None if c.spread is None
        else finite(float(c.spread.probability_self_propelled[0])),
        "required_pull_kgf": c.value("required_pull") / KGF,
        "maximum_slip": c.value("maximum_slip"),
        "operating_slip": finite(c.value("operating_slip")),
        "tractive_efficiency": finite(c.value("tractive_efficiency")),
        "maximum_tractive_efficiency": finite(c.value("maximum_tractive_efficiency")),
    }
