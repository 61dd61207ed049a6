"""The calculation sheet: each equation used, with this case's numbers, as a hand calculation.

The numbers are the model's own (inputs from the design, angles and results from
:func:`terra.predict`); this module only writes them out, in the paper's units
(kgf, cm, kgf/cm², degrees), as Markdown with TeX math.

>>> from terra.reports.design import build_case, design
>>> d = design(build_case(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2"))
>>> "= 0.04 + 2.1" in calculation_sheet(d) and "= 1.204" in calculation_sheet(d)
True
"""

import numpy as np

from ..io.schema import unit_for
from ..equations.elastic_tire import firm_contact_length, firm_load, firm_normal_stress
from ..equations.rigid_wheel import slip_number
from ..equations.soil import max_shear_stress
from ..units import convert, to_paper as paper_value


def _f(value, digits=4):
    """A number for the sheet: 4 significant figures, no exponent for ordinary sizes."""
    if value is None or not np.isfinite(value):
        return r"\infty" if value is not None and np.isinf(value) else "—"
    text = f"{value:.{digits}g}"
    if "e" in text:
        mant, exp = text.split("e")
        return rf"{mant}\times10^{{{int(exp)}}}"
    return text


def _deg(rad):
    return _f(np.degrees(rad)) + r"^\circ"


def _n(res, elastic, rigid):
    """The paper's equation number: the elastic tire's, or the rigid wheel's when θ2 = 0."""
    return elastic if res.theta2 > 0 else rigid


def _eq(number, body):
    return f"$$ {body} \\qquad \\text{{({number})}} $$"


def calculation_sheet(d):
    """Markdown of the hand calculation for one :class:`terra.reports.design.Design`."""
    v = d.value
    cm = lambda x: paper_value(x, "m")[0]          # noqa: E731
    kgf = lambda x: paper_value(x, "N")[0]         # noqa: E731
    ksc = lambda x: paper_value(x, "Pa")[0]        # noqa: E731
    t, s1 = d.towed, d.spinning
    r, b, W = cm(0.5 * v("diameter")), cm(v("width")), kgf(v("load"))
    q, c, phi = ksc(v("q")), ksc(v("adhesion")), v("friction_angle")
    pi, p0, K = ksc(v("inflation_pressure")), ksc(v("carcass_pressure")), cm(v("shear_modulus"))
    tau = float(max_shear_stress(q, c, phi))            # the model's own, in kgf/cm²
    out = ["**Units:** kgf, cm, kgf/cm², degrees (the paper's); r = D/2 = "
           f"{_f(r)} cm, b = {_f(b)} cm, W = {_f(W)} kgf.", ""]
    out.append("**1. Soil strength on the contact** (Mohr–Coulomb at normal stress q)")
    out.append(rf"$$ \tau_m = c' + q\tan\varphi' = {_f(c)} + {_f(q)}\tan {_deg(phi)} "
               rf"= {_f(tau)}\ \mathrm{{kgf/cm^2}} $$")
    out.append("**2. Tire on rigid ground at this load and pressure**")
    if "deflection" in d.inputs:
        out.append(rf"$$ \delta = {_f(cm(t.deflection))}\ \mathrm{{cm}} \quad\text{{(given)}} $$")
    else:
        a = v("deflection_exponent")
        a1_paper = float(convert(v("deflection_coefficient"), unit_for("deflection_coefficient", a),
                                 unit_for("deflection_coefficient", a, "paper")))
        out.append(_eq(14, rf"\delta = \delta_0 + \frac{{a_1 W}}{{(p_0+p_i)^\alpha}} = "
                           rf"{_f(cm(v('deflection_offset')))} + \frac{{{_f(a1_paper)}\times{_f(W)}}}"
                           rf"{{({_f(p0)}+{_f(pi)})^{{{_f(a)}}}}} = {_f(cm(t.deflection))}\ \mathrm{{cm}}"))
    out.append(rf"$$ \theta_m = \arccos\left(1 - \frac{{\delta}}{{r}}\right) = "
               rf"\arccos\left(1 - \frac{{{_f(cm(t.deflection))}}}{{{_f(r)}}}\right) = "
               rf"{_deg(t.contact_half_angle)} $$")
    out.append("**3. Tire stiffness against soil strength**")
    x = t.stiffness_ratio
    out.append(rf"$$ x = \frac{{p_0 + p_i}}{{q}} = \frac{{{_f(p0)} + {_f(pi)}}}{{{_f(q)}}} = {_f(x)} $$")
    law = {"1-x^k": r"1 - x^k", "(1-x)^k": r"(1 - x)^k"}[d.law]
    k = v("k")
    if x >= 1:
        out.append(rf"$$ x \ge 1 \;\Rightarrow\; \theta_2 = 0,\ r' = r,\ f' = 0 "
                   r"\quad\text{(rigid wheel, eqs. 7–11)} $$")
    else:
        out.append(_eq(17, rf"\theta_2 = \theta_m\,g(x) = \theta_m ({law}) = {_deg(t.contact_half_angle)}"
                           rf"\times {_f(t.theta2 / t.contact_half_angle)} = {_deg(t.theta2)},"
                           rf"\quad k = {_f(k)}"))
    out.append(rf"$$ q - p_0 = {_f(q)} - {_f(p0)} = {_f(q - p0)}\ \mathrm{{kgf/cm^2}}"
               r"\quad\text{(critical inflation pressure)} $$")
    out.append("**4. Towed tire (s = 0): entry angle from the load**")
    out += _entry(t, r, b, q, W, towed=True)
    if t.state not in ("immobilised",):
        out += _rut(t, r, b, q)
        out.append("**5. Rolling resistance from tire deformation, and the total**")
        rw = t.tire_resistance_coefficient / (t.theta2 / t.contact_half_angle) \
            if t.theta2 > 0 else None
        g_text = rf"\frac{{R_0}}{{W}}\,g(x) = {_f(rw)}\times{_f(t.theta2 / t.contact_half_angle)}" \
            if rw is not None else r"0 \quad (g = 0)"
        out.append(_eq(29, rf"f' = \frac{{a_1 a_2 W}}{{2(p_0+p_i)^\alpha}}\,g(x) = {g_text} = "
                           rf"{_f(t.tire_resistance_coefficient)}"))
        out.append(_eq(30, rf"R' = R'_1 + f'W = {_f(kgf(t.rut_resistance))} + "
                           rf"{_f(t.tire_resistance_coefficient)}\times{_f(W)} = "
                           rf"{_f(kgf(t.rolling_resistance))}\ \mathrm{{kgf}}"))
    out.append("**6. 100 % slip (s = 1): maximum drawbar pull and driving torque**")
    out += _entry(s1, r, b, q, W, towed=False, K=K)
    if s1.state == "firm":
        L = float(firm_contact_length(s1.theta2, r))
        sigma = float(firm_normal_stress(W, s1.theta2, r, b))   # in the sheet's kgf, cm
        tau_f = float(max_shear_stress(sigma, c, phi))
        out.append(rf"$$ L = 2r\sin\theta_2 = {_f(L)}\ \mathrm{{cm}},\quad "
                   rf"\sigma = \frac{{W}}{{bL}} = {_f(sigma)}\ \mathrm{{kgf/cm^2}},\quad "
                   rf"\tau_f = c' + \sigma\tan\varphi' = {_f(tau_f)}\ \mathrm{{kgf/cm^2}}"
                   r"\quad\text{(no yield: Coulomb at } \sigma < q) $$")
        out.append(rf"$$ P' = b L \tau_f\left[1 - \frac{{K}}{{sL}}\left(1 - e^{{-sL/K}}\right)\right] = "
                   rf"{_f(kgf(s1.drawbar_pull))}\ \mathrm{{kgf}}"
                   rf"\ \le c'bL + W\tan\varphi' = {_f(c * b * L + W * np.tan(phi))},\quad "
                   rf"T' = r\cos\theta_2\,P' = "
                   rf"{_f(paper_value(s1.torque, 'N*m')[0])}\ \mathrm{{kgf\,m}} $$")
    elif s1.state != "immobilised":
        rp, th0 = cm(s1.deformed_radius), s1.theta0
        lam = float(slip_number(1.0, rp, K))
        out.append(rf"$$ \lambda' = \frac{{s r'}}{{K}} = \frac{{1\times{_f(rp)}}}{{{_f(K)}}} = {_f(lam)} $$")
        out.append(_eq(_n(s1, 21, 8), rf"P' = r' b \tau_m\left[\sin\theta_0 + \xi(\cos\theta_0 - 1) - "
                           rf"\frac{{\lambda'\cos\theta_0 + \sin\theta_0 - \lambda' e^{{-\lambda'\theta_0}}}}"
                           rf"{{1+\lambda'^2}}\right] = {_f(kgf(s1.drawbar_pull))}\ \mathrm{{kgf}}"))
        out.append(rf"$$ \text{{with }} r' = {_f(rp)}\ \mathrm{{cm}},\ \theta_0 = {_deg(th0)},\ "
                   rf"\xi = q/\tau_m = {_f(q / tau)} $$")
        torque_eq = "28" if s1.theta2 > 0 else "10"
        out.append(_eq(torque_eq, rf"T' = b r' \tau_m\,[\dots] = "
                                  rf"{_f(paper_value(s1.torque, 'N*m')[0])}\ \mathrm{{kgf\,m}}"))
    if s1.state != "immobilised":
        out.append(rf"$$ P' - f'W = {_f(kgf(s1.drawbar_pull))} - {_f(s1.tire_resistance_coefficient)}"
                   rf"\times{_f(W)} = {_f(kgf(s1.net_drawbar_pull))}\ \mathrm{{kgf}}"
                   r"\quad\text{(net pull: the tire's own deformation loss taken off)} $$")
    return "\n\n".join(out)


def _entry(res, r, b, q, W, towed, K=None):
    lines = []
    if res.state == "immobilised":
        lines.append(rf"$$ W = {_f(W)} > W(\theta_1 = 90^\circ) = "
                     rf"{_f(paper_value(res.load_capacity, 'N')[0])}\ \mathrm{{kgf}}"
                     r"\;\Rightarrow\;\text{immobilised: no equilibrium} $$")
        return lines
    firm = float(firm_load(res.theta2, r, b, q))
    if res.theta2 > 0:
        relation = r"\le" if res.state == "firm" else ">"
        lines.append(rf"$$ W = {_f(W)}\ {relation}\ 2 r b q \sin\theta_2 = 2\times{_f(r)}\times"
                     rf"{_f(b)}\times{_f(q)}\times\sin{_deg(res.theta2)} = {_f(firm)}\ \mathrm{{kgf}}"
                     r"\quad\text{(firm-ground limit)} $$")
        if res.state == "firm":
            lines.append("No rut forms (firm): z′0 = 0, R′1 = 0, R′ = f′W.")
            return lines
    if towed:
        lines.append(_eq(_n(res, 19, 7), rf"W = b q r(\sin\theta_1 + \sin\theta_2):\quad {_f(W)} = "
                             rf"{_f(b)}\times{_f(q)}\times{_f(r)}\,(\sin\theta_1 + \sin{_deg(res.theta2)})"
                             rf"\;\Rightarrow\;\theta_1 = {_deg(res.theta1)}"))
    else:
        lines.append(_eq(_n(res, 19, 7), rf"W = r' b \tau_m[\dots](\theta_1;\ \lambda' = s r'/K = r'/{_f(K)})"
                             rf" = {_f(W)}\ \mathrm{{kgf}} \;\Rightarrow\; \theta_1 = {_deg(res.theta1)}"
                             r"\quad\text{(solved numerically)}"))
    return lines


def _rut(res, r, b, q):
    if res.state == "firm":
        return []
    rp = paper_value(res.deformed_radius, "m")[0]
    th0 = res.theta0
    lines = []
    if res.theta2 > 0:
        lines.append(_eq(18, rf"r' = r\frac{{\sin\frac{{\theta_1+\theta_2}}{{2}}}}{{\sin\frac{{\theta_1-\theta_2}}{{2}}}}"
                             rf" = {_f(r)}\times\frac{{\sin{_deg((res.theta1 + res.theta2) / 2)}}}"
                             rf"{{\sin{_deg((res.theta1 - res.theta2) / 2)}}} = {_f(rp)}\ \mathrm{{cm}}"))
    lines.append(_eq(20, rf"\theta_0 = \theta_1 - \theta_2 = {_deg(res.theta1)} - {_deg(res.theta2)} = {_deg(th0)}"))
    lines.append(_eq(_n(res, 23, 11), rf"z'_0 = r'(1 - \cos\theta_0) = {_f(rp)}\times(1 - \cos{_deg(th0)}) = "
                         rf"{_f(paper_value(res.sinkage, 'm')[0])}\ \mathrm{{cm}}"))
    lines.append(_eq(_n(res, 22, 9), rf"R'_1 = r' b q (1 - \cos\theta_0) = {_f(rp)}\times{_f(b)}\times{_f(q)}"
                         rf"\times(1 - \cos{_deg(th0)}) = {_f(paper_value(res.rut_resistance, 'N')[0])}"
                         r"\ \mathrm{kgf}"))
    return lines
