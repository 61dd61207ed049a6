"""The app for people who don't code: one page of drop-downs and sliders, served by Voilà.

``terra app`` serves ``notebooks/app.ipynb`` (no code shown), whose one cell displays
:class:`App`: a tire of Table 1 and a soil of Table 2 chosen from drop-downs; the
what-if panel of the design notebook (:mod:`terra.reports.whatif`: sliders for pi, W, s,
K and p0, the results table and the slip curves); and the go/no-go line of
:func:`terra.mobility.mobility` (:func:`go_no_go`), all redrawn on each change. Every
value goes through the input layer (:func:`terra.io.cases.resolve_case`): one it refuses
shows its one-line message. docs/app.md says more.

Driving it without a browser (as the tests do):

>>> a = App(tire="14.00-24-10PR-FG", soil="volcanic-clay-w98.2")
>>> a.panel.design.towed.state
'rigid'
>>> a.panel.sliders["inflation_pressure"].value = 1.2             # kgf/cm²
>>> a.panel.design.towed.state, a.verdict
('elastic', 'go')
>>> print(a.line)
self-propels at most 20 % slip (assumed) down to CI ≈ 2.30 kgf/cm²; towed down to CI ≈ 2.38 kgf/cm²
>>> r = a.choose(tire="10.00-20-10PR-FG", soil="volcanic-clay-w115.5")
>>> r.design.towed.state, a.verdict, a.panel.sliders["inflation_pressure"].value
('immobilised', 'no-go', 3.0)
>>> a.close()
"""

import html

import numpy as np

from ..equations.cone_index import cone_index_from_radial_stress
from ..io import cases, paper
from ..mobility import MAXIMUM_SLIP, Q_SCAN, flat_arguments, mobility, moves_at
from ..units import KGF_CM2
from . import whatif
from .design import build_case, design
from .style import strength

#: The case the app opens on: a Table 1 tire on a Table 2 soil of the paper.
TIRE, SOIL = "14.00-24-10PR-FG", "volcanic-clay-w98.2"

#: The panel's words on this page (no report, no parameters cell to edit).
WORDS = {
    "caption": ("Choose a tire and a soil, then move a slider: the model runs again and the "
                "table, the curves and the go/no-go line are redrawn (a slider counts when "
                "you let go of it; you can also click its number and type one). Grey: the "
                "tire and soil at the values of the paper's tables. <b>No 5–95 % ranges "
                "here</b>: the design reports (<code>terra reports</code>) give them."),
    "reference": "tables' values", "value": "the tables' value",
    "reset": "back to the tables' values"}

#: The verdicts of :func:`go_no_go` and their colours.
COLOURS = {"go": "#2ca02c", "towed only": "#ff7f0e", "no-go": "#d62728"}


def _down_to(q, ci):
    """"down to CI ≈ 2.30 kgf/cm²", or where the limit is the scan's end."""
    if np.isnan(q):
        return f"on no soil of the scan (up to q = {Q_SCAN[1] / KGF_CM2:.3g} kgf/cm²)"
    if q <= Q_SCAN[0]:
        return f"on every soil of the scan, down to CI ≈ {strength(ci)} kgf/cm²"
    return f"down to CI ≈ {strength(ci)} kgf/cm²"


def go_no_go(d):
    """(verdict, line, here, notes) of Design ``d`` at the defaults of :mod:`terra.mobility`
    (no required pull, at most 20 % slip, no rut-depth limit).

    ``line``: how soft a soil of this type (only its strength q varied) the tire still
    crosses, self-propelled and towed, as a cone index (eq. 31 inverted: an estimate).
    ``verdict`` on the case's own soil: "go" (self-propels), "towed only" or "no-go";
    ``here`` says it in words; ``notes``: terra.mobility's own notes on the limits.
    """
    args = flat_arguments(d.arguments)
    m = mobility(args)
    q_limits = (m.minimum_q_self_propelled, m.minimum_q_towed)
    best, at = float(m.maximum_tractive_efficiency[0]), \
        float(m.slip_at_maximum_tractive_efficiency[0])
    notes = str(m.notes[0])
    towed, driven = moves_at(args, None, args[1].radial_stress)
    shown = [(float(q[0]), float(cone_index_from_radial_stress(q)[0])) for q in q_limits]
    line = (f"self-propels at most {100 * MAXIMUM_SLIP:.0f} % slip (assumed) "
            f"{_down_to(*shown[0])}; towed {_down_to(*shown[1])}")
    q = d.value("q")
    soil = (f"this soil, q = {strength(q)} kgf/cm² (CI ≈ "
            f"{strength(float(cone_index_from_radial_stress(q)))} kgf/cm² by eq. 31)")
    if driven[0]:
        verdict, here = "go", f"on {soil} it self-propels"
    elif towed[0]:
        verdict, here = "towed only", (f"on {soil} it moves towed but does not "
                                       f"self-propel at {100 * MAXIMUM_SLIP:.0f} % slip")
    else:
        verdict, here = "no-go", (f"on {soil} it moves neither towed (immobilised) nor "
                                  f"driven at {100 * MAXIMUM_SLIP:.0f} % slip")
    if np.isfinite(best):
        here += f"; best tractive efficiency {100 * best:.0f} % at {100 * at:.0f} % slip"
    return verdict, line, here, [n for n in notes.split("; ") if n]


class App:
    """The app's page: drop-downs for the tire and the soil over the what-if panel.

    ``tire`` and ``soil`` are the Dropdowns (Table 1 and Table 2 ids as values);
    ``panel`` the :class:`terra.reports.whatif.WhatIf` (its sliders, table and curves);
    ``go`` the HTML of the go/no-go line, redrawn within each of the panel's redraws.
    :meth:`choose` changes the tire or the soil (the slip slider is kept; the others
    go to the new case's values).
    """

    def __init__(self, tire=TIRE, soil=SOIL):
        import ipywidgets as widgets

        layout = widgets.Layout(width="26em")
        style = {"description_width": "3em"}
        self.tire = widgets.Dropdown(options=[(paper.tire_label(i), i) for i in paper.tire_ids()],
                                     value=tire, description="tire", layout=layout, style=style)
        self.soil = widgets.Dropdown(options=[(paper.soil_label(i), i) for i in paper.soil_ids()],
                                     value=soil, description="soil", layout=layout, style=style)
        self.go = widgets.HTML()
        self.verdict, self.line = None, ""
        self._holding = False
        self._cached = None                   # (arguments but the slip, go_no_go's answer)
        case = build_case(tire=tire, soil=soil)
        self.panel = whatif.panel(design(case), case, words=WORDS, after=[self._go_no_go])
        for dropdown in (self.tire, self.soil):
            dropdown.observe(self._chosen, names="value")
        self.widget = widgets.VBox([
            widgets.HTML("<h2>terra: a tire on soft soil</h2><p>After Fujimoto (1977): "
                         "rut depth, rolling resistance, drawbar pull and torque of one "
                         "wheel, and whether it moves.</p>"),
            widgets.HBox([self.tire, self.soil]), self.go, self.panel.widget])

    def _go_no_go(self, d):
        """The panel's redraw hook: the go/no-go line of its new Design."""
        if d is None:
            self.verdict, self.line = None, ""
            self.go.value = "<p><b>Go/no-go:</b> not computed (see the table).</p>"
            return
        # the line does not depend on the slip; repr: NaN (an input not given) equals itself
        key = repr(cases.replaced(d.arguments, slip=0.0))
        if self._cached is None or self._cached[0] != key:
            self._cached = key, go_no_go(d)
        self.verdict, self.line, here, notes = self._cached[1]
        small = "".join(f"<br><small>{html.escape(n)}</small>" for n in notes)
        self.go.value = (f'<p class="terra-go"><b>Go/no-go: <span style="color:'
                         f'{COLOURS[self.verdict]}">{self.verdict}</span></b> — '
                         f"{html.escape(here)}.<br>On this soil type (only its strength "
                         f"varied) it {html.escape(self.line)}.{small}</p>")

    def _chosen(self, change):
        if not self._holding:
            self.choose()

    def choose(self, tire=None, soil=None):
        """Another tire and/or soil (ids); returns the panel's Redraw (None when refused)."""
        self._holding = True
        try:
            if tire is not None:
                self.tire.value = tire
            if soil is not None:
                self.soil.value = soil
        finally:
            self._holding = False
        case = build_case(tire=self.tire.value, soil=self.soil.value)
        try:
            d = design(case)
        except ValueError as err:             # the input layer's one line
            self.go.value = f"<p style='color:#d62728'><b>Not computed:</b> " \
                            f"{html.escape(str(err))}</p>"
            return None
        return self.panel.rebase(d, case)

    def close(self):
        """Close the widgets (frees their comms in a kernel)."""
        self.panel.close()
        for w in (self.widget, self.tire, self.soil, self.go):
            w.close()

    def _ipython_display_(self):
        from IPython.display import display

        display(self.widget)


def show(**options):
    """Display the :class:`App` (``options``: its tire and soil) in the kernel; return it."""
    from IPython.display import display

    a = App(**options)
    display(a.widget)
    return a
