"""What a design report needs from the model: one case, its sweeps, its tables.

Everything here calls :func:`terra.predict` through :mod:`terra.cases`; the report
notebook only presents what these functions return.
"""

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd
from scipy.optimize import minimize_scalar

from ..io import cases, paper
from ..io.cases import INPUTS, PAPER_UNITS
from ..model import STATE_MEANING, Result, predict
from ..units import ureg

@dataclass(frozen=True)
class Design:
    """One tire on one soil: the resolved inputs and the towed and 100 %-slip results."""

    inputs: dict          #: {name: terra.paper.Value}, SI
    towed: Result         #: at s = 0 (rut depth, rolling resistance)
    spinning: Result      #: at s = 1 (maximum drawbar pull and torque)
    at_slip: Result       #: at the case's own slip

    @property
    def law(self):
        return self.inputs["law"].method

    def value(self, name):
        return self.inputs[name].value


def build_case(tire=None, soil=None, load=None, inflation_pressure=None, inputs=None,
               overrides=None, law=None, k=None):
    """A case from a report's parameters: ids, then overrides, then explicit inputs.

    Values are strings with units (``"3000 kgf"``), pint Quantities, or numbers in SI.
    """
    case = {"tire": tire, "soil": soil}
    for group, values in (("overrides", overrides or {}), ("inputs", inputs or {})):
        if not isinstance(values, dict):
            raise cases.InputError(f"{group} = {values!r} is not allowed; allowed: a dict of "
                                   "input names to values with units")
        case.update(values)
    for name, value in (("load", load), ("inflation_pressure", inflation_pressure),
                        ("law", law), ("k", k)):
        if value is not None:
            case[name] = value
    return {n: v for n, v in case.items() if v is not None}


def design(case):
    """Resolve a case (see :mod:`terra.cases`) and predict it towed, at 100 % slip and at its slip.

    Raises :class:`terra.cases.InputError` with one clear line for bad input.
    """
    inputs = cases.resolve(case)
    try:
        towed = _predict(inputs, slip=0.0)
        spinning = _predict(inputs, slip=1.0)
        at_slip = _predict(inputs)
    except cases.InputError:
        raise
    except ValueError as err:
        raise cases.InputError(str(err)) from None
    return Design(inputs, towed, spinning, at_slip)


def title(d, case):
    """Report title: the tire and the soil, by their table labels or as given."""
    tire = paper.tire_label(case["tire"]) if "tire" in case else \
        f"tire D = {100 * d.value('diameter'):.0f} cm, b = {100 * d.value('width'):.0f} cm"
    soil = paper.soil_label(case["soil"]) if "soil" in case else \
        f"soil q = {paper_value(d.value('q'), 'Pa')[0]:.3g} kgf/cm²"
    return f"{tire} on {soil}"


def result_notes(d):
    """One line per result that needs a word: immobilised or firm."""
    notes = []
    for label, r in (("towed", d.towed), ("at 100 % slip", d.spinning)):
        if r.state == "immobilised":
            notes.append(f"- {label.capitalize()}: **immobilised** — the soil carries at most "
                         f"{paper_value(r.load_capacity, 'N')[0]:.4g} kgf "
                         f"({r.load_capacity / 1000:.4g} kN) {label}; the results are blank.")
        elif r.state == "firm":
            notes.append(f"- {label.capitalize()}: **firm** — no rut forms; R′ = f′W and P′, T′ "
                         "are the flat-contact limits.")
    return "\n".join(notes) or "All results are within the model's range."


def show_or_explain(plot, d, *args):
    """Show a figure, or one line saying why it cannot be drawn for this case."""
    import matplotlib.pyplot as plt
    from IPython.display import Markdown, display

    try:
        plot(d, *args)
    except ValueError as err:
        display(Markdown(f"*Not drawn: {err}.*"))
        return
    plt.show()


def summary(d, case):
    """The flat record the batch reads back from the report (paper units in the names)."""
    kgf = lambda v: paper_value(v, "N")[0]  # noqa: E731
    best_p, best_r = least_resistance_pressure(d)
    return {
        "tire": case.get("tire", ""), "soil": case.get("soil", ""),
        "title": title(d, case),
        "state": d.towed.state, "state_full_slip": d.spinning.state, "law": d.law,
        "k": d.value("k"),
        "load_kgf": kgf(d.value("load")),
        "inflation_pressure_kgf_cm2": paper_value(d.value("inflation_pressure"), "Pa")[0],
        "critical_pressure_kgf_cm2": paper_value(d.towed.critical_pressure, "Pa")[0],
        "sinkage_cm": paper_value(d.towed.sinkage, "m")[0],
        "rut_resistance_kgf": kgf(d.towed.rut_resistance),
        "tire_resistance_kgf": kgf(d.towed.tire_resistance),
        "rolling_resistance_kgf": kgf(d.towed.rolling_resistance),
        "max_drawbar_pull_kgf": kgf(d.spinning.drawbar_pull),
        "max_torque_kgf_m": paper_value(d.spinning.torque, "N*m")[0],
        "load_capacity_kgf": kgf(d.towed.load_capacity),
        "least_resistance_pressure_kgf_cm2": None if best_p is None else best_p / 98066.5,
        "sinkage_m": d.towed.sinkage, "rolling_resistance_N": d.towed.rolling_resistance,
        "max_drawbar_pull_N": d.spinning.drawbar_pull, "max_torque_N_m": d.spinning.torque,
        "estimated_inputs": ", ".join(n for n, v in d.inputs.items()
                                      if v.source in ("estimate", "assumption")),
    }


def _predict(inputs, **si_values):
    """predict() with some inputs replaced by SI values or arrays."""
    tire, soil, load, slip, law, k = cases.model_arguments(inputs)
    tire_fields = {n: v for n, v in si_values.items() if hasattr(tire, n)}
    soil_fields = {n: v for n, v in si_values.items() if hasattr(soil, n)}
    if "q" in si_values:
        soil_fields["radial_stress"] = si_values["q"]
    tire, soil = replace(tire, **tire_fields), replace(soil, **soil_fields)
    return predict(tire, soil, si_values.get("load", load), si_values.get("slip", slip), law,
                   si_values.get("k", k))


def slip_sweep(d, slip_range=(0.0, 1.0), n=51):
    """P′, T′ and z′0 over a slip range, 0–1 by default (DataFrame in SI, index slip [-])."""
    lo, hi = (float(s) for s in slip_range)
    if not 0.0 <= lo < hi <= 1.0:
        raise cases.InputError(f"slip_range = {list(slip_range)!r} is not allowed; allowed: "
                               "[low, high] with 0 ≤ low < high ≤ 1")
    slip = np.linspace(lo, hi, n)
    r = _predict(d.inputs, slip=slip)
    return pd.DataFrame({"drawbar_pull": r.drawbar_pull, "torque": r.torque,
                         "sinkage": r.sinkage, "state": r.state},
                        index=pd.Index(slip, name="slip"))


def pressure_sweep(d, n=121, low=None, high=None):
    """Towed R′1, f′W and R′ against inflation pressure (DataFrame in SI, index pi [Pa]).

    The range runs from a tenth of the critical pressure q − p0 (or of the tire's own
    pressure) to 1.5 times the larger of the two, so both regimes show.
    """
    critical = d.towed.critical_pressure
    own = d.value("inflation_pressure")
    top = max(critical, own)
    low = 0.1 * min(own, critical) if critical > 0 else 0.1 * own if low is None else low
    high = 1.5 * top if high is None else high
    pressure = np.linspace(max(low, 1.0), high, n)
    _require_constants(d)
    r = _predict(d.inputs, inflation_pressure=pressure, slip=0.0)
    return pd.DataFrame({"rut_resistance": r.rut_resistance, "tire_resistance": r.tire_resistance,
                         "rolling_resistance": r.rolling_resistance, "sinkage": r.sinkage,
                         "state": r.state}, index=pd.Index(pressure, name="inflation_pressure"))


def _require_constants(d):
    """Direct rigid-ground values hold at one load and pressure only: refuse to sweep them."""
    direct = [n for n in ("deflection", "rigid_rolling_resistance_coefficient") if n in d.inputs]
    if direct:
        raise ValueError(f"{', '.join(direct)} given directly hold at one load and pressure; "
                         "a sweep needs the constants of eqs. 12–16 (deflection_offset, "
                         "deflection_coefficient, deflection_exponent, hysteresis)")


def least_resistance_pressure(d):
    """Inflation pressure of least towed R′ [Pa] within the sweep's range, and that R′ [N].

    None, None where the direct rigid-ground values prevent a pressure sweep or the soil
    cannot carry the tire anywhere in the range.
    """
    try:
        sweep = pressure_sweep(d)
    except ValueError:
        return None, None
    finite = sweep["rolling_resistance"].dropna()
    if finite.empty:
        return None, None
    i = int(np.argmin(finite.values))
    grid = finite.index.values
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]

    def resistance(p):
        value = _predict(d.inputs, inflation_pressure=p, slip=0.0).rolling_resistance
        return value if np.isfinite(value) else np.inf

    if hi > lo:
        best = minimize_scalar(resistance, bounds=(lo, hi), method="bounded",
                               options={"xatol": 1e-6 * hi})
        return float(best.x), float(best.fun)
    return float(grid[i]), float(finite.values[i])


def load_sweep(d, n=61):
    """Towed sinkage and rolling resistance against load, up to 1.5× the case's load."""
    load = np.linspace(0.05, 1.5, n) * d.value("load")
    _require_constants(d)
    r = _predict(d.inputs, load=load, slip=0.0)
    return pd.DataFrame({"sinkage": r.sinkage, "rolling_resistance": r.rolling_resistance,
                         "state": r.state}, index=pd.Index(load, name="load"))


def paper_value(value, unit):
    """A SI value in the paper's unit: (number, unit)."""
    target = PAPER_UNITS.get(unit, unit)
    if not unit or unit == target:
        return float(value), unit
    return float(ureg.Quantity(value, unit).to(target).magnitude), target


#: Short source labels for the inputs table; the long form goes in its notes.
SHORT_SOURCE = {paper.SOURCE_TABLE1: "Table 1", paper.SOURCE_TABLE2: "Table 2"}


#: SI units as shown in tables (prefixed so that the numbers read easily).
SI_DISPLAY = {"Pa": "kPa", "N": "kN", "N*m": "kN*m"}


def _shown(value):
    """A result for a table: 4 significant figures, a dash where the model gives none."""
    return "—" if not np.isfinite(value) else f"{value:.4g}"


def _num(value):
    return f"{value:.4g}" if isinstance(value, float) else str(value)


def inputs_table(d):
    """Every input: symbol, value in the paper's units and in SI, and a short source.

    Returns (table, notes): the notes say how each estimate or assumption was made,
    numbered as the table's source column refers to them.
    """
    alpha = d.inputs.get("deflection_exponent", paper.Value(1.0, "")).value
    rows, notes = [], []
    for name, spec in INPUTS.items():
        if name not in d.inputs:
            continue
        v = d.inputs[name]
        si_unit = cases.unit_for(name, alpha)
        p_unit = cases.unit_for(name, alpha, "paper")
        pv = ureg.Quantity(v.value, si_unit).to(p_unit).magnitude if p_unit and si_unit else v.value
        shown_unit = SI_DISPLAY.get(si_unit, si_unit)
        sv = ureg.Quantity(v.value, si_unit).to(shown_unit).magnitude if si_unit else v.value
        source = SHORT_SOURCE.get(v.source, v.source)
        if v.method:
            if v.method not in notes:
                notes.append(v.method)
            source += f" [{notes.index(v.method) + 1}]"
        rows.append({"symbol": spec.symbol, "input": spec.description, "value": _num(pv),
                     "unit": _pretty(p_unit), "SI value": _num(sv),
                     "SI unit": _pretty(shown_unit), "source": source})
    rows.append({"symbol": "g", "input": "law of eqs. 17 and 29", "value": d.law,
                 "unit": "–", "SI value": d.law, "SI unit": "–",
                 "source": d.inputs["law"].source})
    return pd.DataFrame(rows), notes


def inputs_notes(notes):
    """The numbered notes of :func:`inputs_table` as Markdown."""
    return "\n".join(f"{i}. {note}" for i, note in enumerate(notes, start=1))


def _pretty(unit):
    return (unit.replace("**2", "²").replace("**3", "³").replace("*", "·")
            .replace("deg", "°").replace("**1", "") if unit else "–")


def results_table(d):
    """The headline results, towed and at 100 % slip, in SI and the paper's units."""
    items = [("rut depth (towed)", "z′0", d.towed.sinkage, "m"),
             ("rut resistance (towed)", "R′1", d.towed.rut_resistance, "N"),
             ("tire-deformation resistance (towed)", "f′W", d.towed.tire_resistance, "N"),
             ("rolling resistance (towed)", "R′", d.towed.rolling_resistance, "N"),
             ("maximum drawbar pull (s = 1)", "P′", d.spinning.drawbar_pull, "N"),
             ("maximum driving torque (s = 1)", "T′", d.spinning.torque, "N*m"),
             ("rut depth at s = 1", "z′0", d.spinning.sinkage, "m")]
    rows = []
    for label, symbol, value, unit in items:
        pv, pu = paper_value(value, unit)
        si_v, si_u = (value / 1000.0, "kN" if unit == "N" else "kN·m") if unit in ("N", "N*m") \
            else (value, "m")
        rows.append({"result": label, "symbol": symbol, "SI": _shown(si_v), "SI unit": si_u,
                     "paper": _shown(pv), "paper unit": _pretty(pu)})
    return pd.DataFrame(rows)


def state_explanation(d):
    """A few sentences on the state and why it applies, with the critical pressure."""
    r = d.towed
    pi, p0, q = (d.value(n) for n in ("inflation_pressure", "carcass_pressure", "q"))
    kgf = lambda v: paper_value(v, "Pa")[0]  # noqa: E731
    crit = r.critical_pressure
    text = [f"**State (towed): {r.state}.** {STATE_MEANING[r.state]}."]
    relation = "≥" if p0 + pi >= q else "<"
    text.append(f"p0 + pi = {kgf(p0):.3g} + {kgf(pi):.3g} = {kgf(p0 + pi):.3g} kgf/cm² "
                f"{relation} q = {kgf(q):.3g} kgf/cm².")
    if crit > 0:
        side = "above" if pi >= crit else "below"
        text.append(f"The critical inflation pressure q − p0 = {kgf(crit):.3g} kgf/cm² "
                    f"({crit / 1000:.4g} kPa); the tire's {kgf(pi):.3g} kgf/cm² is {side} it, so "
                    + ("the tire acts as a rigid wheel." if side == "above"
                       else "the tire deforms on this soil."))
    else:
        text.append(f"q − p0 = {kgf(crit):.3g} kgf/cm² ≤ 0: the tire is rigid on this soil at "
                    "any inflation pressure.")
    if r.state == "firm":
        text.append(f"The load {paper_value(d.value('load'), 'N')[0]:.4g} kgf is at or below "
                    f"2 r b q sin θ2 = "
                    f"{paper_value(firm_limit(d), 'N')[0]:.4g} kgf: the soil carries it on the "
                    "flat contact without a rut.")
    if r.state == "immobilised":
        text.append(f"The soil carries at most {paper_value(r.load_capacity, 'N')[0]:.4g} kgf "
                    "towed with the entry point at axle level; the load is "
                    f"{paper_value(d.value('load'), 'N')[0]:.4g} kgf. No rut depth, rolling "
                    "resistance or towed pull can be predicted.")
    if d.spinning.state != r.state:
        text.append(f"At 100 % slip the state is **{d.spinning.state}**: "
                    f"{STATE_MEANING[d.spinning.state]}.")
    return " ".join(text)


def firm_limit(d):
    """The towed load below which no rut forms, 2 r b q sin θ2 [N]."""
    from ..equations.elastic_tire import firm_load

    return float(firm_load(d.towed.theta2, 0.5 * d.value("diameter"), d.value("width"),
                           d.value("q")))


def assumptions(d):
    """The estimated and assumed inputs, and what the model leaves out, as text lines."""
    lines = []
    for name, v in d.inputs.items():
        if v.source in ("estimate", "assumption"):
            lines.append(f"{INPUTS[name].description} ({INPUTS[name].symbol}) is an "
                         f"**{v.source}**: {v.method}.")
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
