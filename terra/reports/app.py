"""The app for people who don't code: one page of drop-downs and sliders, served by Voilà.

``terra app`` serves ``notebooks/app.ipynb`` (no code shown), whose one cell displays
:class:`App`: a tire of Table 1 and a soil of Table 2 chosen from drop-downs; the
what-if panel of the design notebook (:mod:`terra.reports.whatif`: sliders for pi, W, s,
K and p0, the results table and the slip curves); and the go/no-go line of
:func:`terra.mobility.mobility` (:func:`go_no_go`), all redrawn on each change. Every
value goes through the input layer (:func:`terra.io.cases.resolve_case`): one it refuses
shows its one-line message. That is the page's first tab; its second, "Machine"
(:class:`MachineTab`), takes an example machine of ``examples/``, soils of Table 2 and
candidate tires of Table 1 and, on a click of "Choose tires", shows
:func:`terra.selection.select`'s recommendation, ranking and the recommended tire's
inflation schedule. docs/app.md says more.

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
>>> m = a.machine_tab.run(machine="dumper",
...                       soils=["sandy-loam-w6.9", "volcanic-clay-w98.2"])
>>> print(m.recommendation.split(";")[0])
Use tire 66x43-25-6PR-SupTG at 1.52 kgf/cm² on sandy loam, w = 6.9 %
>>> m.schedule[["Soil", "Pressure [kgf/cm²]"]].values.tolist()
[['sandy loam, w = 6.9 %', '1.52'], ['volcanic clay, w = 98.2 %', '1.16']]
>>> a.machine_tab.run(soils=[]).error
'choose at least one soil'
>>> a.close()
"""

import html
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .. import selection
from ..equations.cone_index import cone_index_from_radial_stress
from ..io import cases, paper
from ..io.machine import read_machine
from ..mobility import MAXIMUM_SLIP, Q_SCAN, flat_arguments, mobility, moves_at
from ..units import KGF_CM2
from . import selection as selection_report, whatif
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
#: The page's two tabs.
TABS = ("One tire", "Machine")

#: The machine tab's example machines: ``examples/<name>.yaml`` of the repository (the
#: wheel does not ship examples/; there the tab says the file is missing, in one line).
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
MACHINES = ("dumper", "loader", "trailer")
MACHINE_CAPTION = (
    "Choose an example machine, the soils it must cross and the candidate tires, then click "
    "<b>Choose tires</b>. As <code>terra select</code> does, each candidate goes on every "
    "axle at each pressure of the machine's range (or at its own pressure, where its file "
    "sets one), on each soil; the tires that move the machine on every soil are ranked by "
    "the softest soil they cross, then by energy per metre. No 5–95 % ranges here.")
#: Tire ids and numbers on one line each; the tables' last column ("Not on") wraps.
MACHINE_STYLE = (".terra-machine td, .terra-machine th {white-space: nowrap; padding-right: "
                 "1em} .terra-machine td:last-child {white-space: normal}")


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
    """The app's page: on its first tab, drop-downs for the tire and the soil over the
    what-if panel; on its second, the :class:`MachineTab` (``machine_tab``).

    ``tire`` and ``soil`` are the Dropdowns (Table 1 and Table 2 ids as values);
    ``panel`` the :class:`terra.reports.whatif.WhatIf` (its sliders, table and curves);
    ``go`` the HTML of the go/no-go line, redrawn within each of the panel's redraws;
    ``tabs`` the Tab holding both (:data:`TABS`).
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
        self.machine_tab = MachineTab()
        one = widgets.VBox([widgets.HBox([self.tire, self.soil]), self.go, self.panel.widget])
        one.add_class("terra-one-tire")
        self.tabs = widgets.Tab(children=[one, self.machine_tab.widget], titles=TABS)
        self.widget = widgets.VBox([
            widgets.HTML("<h2>terra: tires on soft soil</h2><p>After Fujimoto (1977): "
                         "rut depth, rolling resistance, drawbar pull and torque of one "
                         "wheel, and whether it moves; on the Machine tab, the tires and "
                         "pressures for a machine.</p>"),
            self.tabs])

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
        self.machine_tab.close()
        for w in (self.widget, self.tabs, self.tire, self.soil, self.go):
            w.close()

    def _ipython_display_(self):
        from IPython.display import display

        display(self.widget)


# --------------------------------------------------------------------------- the machine tab

@dataclass(frozen=True)
class MachineRun:
    """One click of "Choose tires": the Selection and what the tab shows of it."""

    selection: object             #: the terra.selection.Selection; None where refused
    recommendation: str           #: terra.selection.recommendation's sentences
    ranking: pd.DataFrame         #: terra.reports.selection.ranking_table
    schedule: pd.DataFrame        #: :func:`schedule_of`
    html: str                     #: the tab's output
    error: str                    #: the one line of a refusal ("" where computed)
    seconds: float                #: the click's wall time [s]


def schedule_of(sel):
    """The recommended tire's inflation schedule, one row per soil: its row of each soil's
    table of :func:`terra.reports.selection.schedule_tables` (chosen pressure [kgf/cm²],
    operating slip, cost, δ/h, minimum CI). Empty where no tire moves on every soil."""
    if not sel.order:
        return pd.DataFrame()
    best = selection.tire_label(sel.tires[sel.order[0]])
    rows = [table[table["Tire"] == best].drop(columns=["Rank", "Tire"]).assign(Soil=name)
            for name, table, _ in selection_report.schedule_tables(sel)]
    out = pd.concat(rows, ignore_index=True)
    return out[["Soil"] + [c for c in out.columns if c != "Soil"]]


def _machine_label(name):
    """The drop-down's label of example ``name``: the machine's own name and its file."""
    path = EXAMPLES / f"{name}.yaml"
    try:
        return f"{read_machine(path).name} (examples/{path.name})"
    except (ValueError, OSError):             # said in one line when chosen
        return f"examples/{path.name}"


def _table(df):
    return df.to_html(index=False, border=0, justify="left", na_rep="—")


def _refused(error):
    return f"<p style='color:#d62728'><b>Not computed:</b> {html.escape(error)}</p>"


def machine_html(sel, recommendation, ranking, schedule):
    """The machine tab's output: the recommendation in bold, what was tried, the ranking,
    the recommended tire's inflation schedule and the model's assumptions."""
    e = html.escape
    driven = sel.machine.driven
    cost = "energy per metre" if driven else "towing force (the machine is towed)"
    facts = "".join(f"<li>{e(x)}</li>" for x in selection_report.machine_facts(sel))
    parts = [f'<p class="terra-recommendation"><b>{e(recommendation)}</b></p>',
             f"<small><ul>{facts}</ul></small>",
             "<h4>Ranking</h4><p><small>By the softest soil crossed: the largest, over the "
             "chosen soils, of the machine's minimum cone index at the chosen pressure (eq. "
             f"31 inverted: an estimate); then by the mean {e(cost)} at the chosen "
             "pressures. No rank: the tire does not move the machine on every soil.</small>"
             f"</p>{_table(ranking)}"]
    if len(schedule):
        best = selection.tire_label(sel.tires[sel.order[0]])
        parts.append(
            f"<h4>Inflation schedule of {e(best)}</h4><p><small>On each soil, the pressure "
            f"of least {e(cost)} among those at which the machine moves with every axle's "
            "δ/h within the limit; slip: the machine's operating slip there; Min CI: the "
            f"softest soil it crosses at that pressure.</small></p>{_table(schedule)}")
    else:
        parts.append("<h4>Inflation schedule</h4><p>None: no candidate tire moves the machine "
                     "on every chosen soil.</p>")
    assumed = "".join(f"<li>{e(x)}</li>" for x in selection_report.assumptions(sel))
    parts.append(f"<h4>Assumptions</h4><small><ul>{assumed}</ul></small>")
    return "".join(parts)


class MachineTab:
    """The page's second tab: an example machine, soils and candidate tires; on a click of
    "Choose tires", :func:`terra.selection.select` and its recommendation, ranking and
    inflation schedule (0.1–0.4 s over every soil and tire: on the click, not on each
    tick of a check box).

    ``machine`` is a Dropdown of :data:`MACHINES`; ``soils`` a Checkbox per Table 2 soil
    (id → Checkbox; all ticked); ``tires`` a SelectMultiple of Table 1 (all chosen);
    ``status`` and ``output`` HTML. :meth:`run` sets any of the three and computes, as the
    click does; ``last`` is the latest :class:`MachineRun`.
    """

    def __init__(self, machine=MACHINES[0]):
        import ipywidgets as widgets

        self.machine = widgets.Dropdown(options=[(_machine_label(n), n) for n in MACHINES],
                                        value=machine, description="machine",
                                        layout=widgets.Layout(width="38em"),
                                        style={"description_width": "5em"})
        self.soils = {i: widgets.Checkbox(value=True, description=paper.soil_label(i),
                                          indent=False) for i in paper.soil_ids()}
        ids = paper.tire_ids()
        self.tires = widgets.SelectMultiple(options=[(paper.tire_label(i), i) for i in ids],
                                            value=tuple(ids), rows=min(len(ids), 10),
                                            layout=widgets.Layout(width="26em"))
        self.button = widgets.Button(description="Choose tires", button_style="primary")
        self.status = widgets.HTML()
        self.output = widgets.HTML("<p>Nothing computed yet: click <b>Choose tires</b>.</p>")
        self.last = None
        self._holding = False
        self.button.on_click(self._clicked)
        for w in (self.machine, self.tires, *self.soils.values()):
            w.observe(self._changed, names="value")
        self.widget = widgets.VBox([
            widgets.HTML(f"<style>{MACHINE_STYLE}</style><p>{MACHINE_CAPTION}</p>"),
            self.machine,
            widgets.HBox([
                widgets.VBox([widgets.HTML("<b>Soils</b> (Table 2)"), *self.soils.values()]),
                widgets.VBox([widgets.HTML("<b>Candidate tires</b> (Table 1; Ctrl- or "
                                           "Shift-click to choose several)"), self.tires])]),
            widgets.HBox([self.button, self.status]), self.output])
        self.widget.add_class("terra-machine")

    def _changed(self, change):
        if not self._holding and self.last is not None:
            self.status.value = ("<small>Changed since the results below: click Choose "
                                 "tires again.</small>")

    def _clicked(self, button):
        try:
            self._compute()
        except Exception as err:          # on the page: one line, never a traceback
            self.button.disabled = False
            self.status.value = ""
            self.output.value = _refused(f"{type(err).__name__}: {err}")

    def run(self, machine=None, soils=None, tires=None):
        """Set the machine (a :data:`MACHINES` name), the soils and the tires (ids; None:
        as they are) and compute, as a click does; return the :class:`MachineRun`."""
        self._holding = True
        try:
            if machine is not None:
                self.machine.value = machine
            if soils is not None:
                unknown = set(soils) - set(self.soils)
                if unknown:
                    raise ValueError(f"not a soil of Table 2: {', '.join(sorted(unknown))}")
                for i, box in self.soils.items():
                    box.value = i in soils
            if tires is not None:
                self.tires.value = tuple(tires)
        finally:
            self._holding = False
        return self._compute()

    def _compute(self):
        start = time.perf_counter()
        self.button.disabled = True
        self.status.value = "<small>computing…</small>"
        soils = [i for i, box in self.soils.items() if box.value]
        tires = list(self.tires.value)
        sel = None
        try:
            # select() has no message of its own for nothing to try
            if not soils:
                raise ValueError("choose at least one soil")
            if not tires:
                raise ValueError("choose at least one candidate tire")
            m = read_machine(EXAMPLES / f"{self.machine.value}.yaml")
            sel = selection.select(m, soils, pressures=None, tires=tires)
        except (ValueError, OSError) as err:   # the input layer's one line
            error = str(err)
        finally:
            self.button.disabled = False
        if sel is None:
            empty = pd.DataFrame()
            self.output.value = _refused(error)
            self.status.value = ""
            self.last = MachineRun(None, "", empty, empty, self.output.value, error,
                                   time.perf_counter() - start)
            return self.last
        recommendation = selection.recommendation(sel)
        ranking = selection_report.ranking_table(sel)
        schedule = schedule_of(sel)
        self.output.value = machine_html(sel, recommendation, ranking, schedule)
        seconds = time.perf_counter() - start
        self.status.value = f"<small>computed in {1000 * seconds:.0f} ms</small>"
        self.last = MachineRun(sel, recommendation, ranking, schedule, self.output.value, "",
                               seconds)
        return self.last

    def close(self):
        for w in (self.widget, self.machine, self.tires, self.button, self.status,
                  self.output, *self.soils.values()):
            w.close()


def show(**options):
    """Display the :class:`App` (``options``: its tire and soil) in the kernel; return it."""
    from IPython.display import display

    a = App(**options)
    display(a.widget)
    return a
