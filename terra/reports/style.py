"""How the reports show a value: significant figures, the paper's units, state colours.

>>> force(10290.0), shown(float("nan"))
(('1,049 kgf', '10.29 kN'), '—')
"""

import numpy as np

from ..units import to_paper

#: Colour of each state in the summary box and the figures (terra.reports.page_one, plots).
STATE_COLOURS = {"rigid": "#1f77b4", "elastic": "#2ca02c", "firm": "#9467bd",
                 "immobilised": "#d62728"}


def shown(value):
    """A result for a table: 4 significant figures, a dash where the model gives none."""
    return "—" if not np.isfinite(value) else f"{value:.4g}"


def number(value, digits=4):
    """A value to ``digits`` significant figures, without exponent, thousands grouped.

    >>> number(15448.3), number(4.5432), number(0.0454321), number(float("nan"))
    ('15,450', '4.543', '0.04543', '—')
    """
    if not np.isfinite(value):
        return "—"
    if value == 0:
        return "0"
    rounded = float(f"{value:.{digits - 1}e}")
    exponent = int(np.floor(np.log10(abs(rounded))))
    return f"{rounded:,.{max(digits - 1 - exponent, 0)}f}"


def percent(p):
    """A probability as a reader wants it: "0 %", "<1 %", "37 %", ">99 %", "100 %"."""
    if p is None or not np.isfinite(p):
        return "—"
    if 0 < p < 0.01:
        return "<1 %"
    if 0.99 < p < 1:
        return ">99 %"
    return f"{100 * p:.0f} %"


def kgf(value):
    """A force [N] in kgf."""
    return to_paper(value, "N")[0]


def kgf_cm2(value):
    """A pressure [Pa] in kgf/cm²."""
    return to_paper(value, "Pa")[0]


def strength(value):
    """A cone index or radial stress [Pa] in kgf/cm², as mobility limits are read:
    two decimals below 10, three significant figures from there.

    >>> strength(2.3 * 98066.5), strength(12.4 * 98066.5)
    ('2.30', '12.4')
    """
    v = kgf_cm2(value)
    return f"{v:.3g}" if v >= 10 else f"{v:.2f}"


def force(value):
    """"1,050 kgf" and its SI form "10.29 kN"."""
    return f"{number(kgf(value))} kgf", f"{number(value / 1000)} kN"


def pressure(value):
    """"1.2 kgf/cm²" and its SI form "118 kPa"."""
    return f"{kgf_cm2(value):.3g} kgf/cm²", f"{value / 1000:.3g} kPa"
