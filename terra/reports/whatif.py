"""A what-if panel for the design notebook: sliders that redraw the results and the slip curves.

:func:`panel` gives sliders for pi, W, s, K and p0 (the paper's units), the headline table
and the slip curves of one :class:`terra.reports.design.Design`, re-running
:func:`terra.predict` on the case's own arguments at each move (the uncertainty bands are
not recomputed; the caption says so). :func:`show` displays it in a live kernel and does
nothing, without importing ipywidgets, in the batch's kernels (:data:`BATCH_VARIABLE`).
docs/whatif.md says more.

Driving the panel without a frontend (as the tests do):

>>> from terra.reports.design import build_case, design
>>> d = design(build_case(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9"))
>>> w = panel(d)
>>> w.design.towed.state
'rigid'
>>> w.sliders["inflation_pressure"].value = 1.5          # kgf/cm²: below q − p0
>>> w.design.towed.state, round(w.design.value("inflation_pressure") / 98066.5, 6)
('elastic', 1.5)
>>> w.set(slip=0.35).table.iloc[-4][["result", "paper", "paper unit"]].tolist()
['drawbar pull at s = 0.35', '1078', 'kgf']
>>> w.close()
"""

import io
import os
import time
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..io import cases
from ..io.paper import Value
from ..io.parameters import check_slip_range
from ..io.schema import FIELDS
from ..model import Result, predict
from ..uncertainty import case_ranges, declared_ranges
from ..units import KGF, convert, paper_unit, pretty, to_paper
from .design import slip_sweep
from .style import kgf, kgf_cm2, shown
from .text import results_table, title as case_title

#: Set (to anything but "", "0", "false" or "no") in the batch's report kernels:
#: :func:`show` then builds nothing.
BATCH_VARIABLE = "TERRA_BATCH"  # = terra.batch.kernel.BATCH_ENV (not imported: jupyter_client)

#: The inputs the panel moves, in the order of its sliders.
INPUTS = ("inflation_pressure", "load", "slip", "shear_modulus", "carcass_pressure")
#: Slider range as factors on the case's value, for the inputs without a declared range.
FACTORS = {"inflation_pressure": (0.3, 2.0), "load": (0.3, 2.0)}
#: Slider steps in the paper's units, and the readouts.
STEPS = {"inflation_pressure": 0.01, "load": 10.0, "slip": 0.01, "shear_modulus": 0.05,
         "carcass_pressure": 0.01}
READOUT = {"inflation_pressure": ".2f", "load": ".0f", "slip": ".2f", "shear_modulus": ".2f",
           "carcass_pressure": ".3f"}
#: Points of the slip curves.
SWEEP_POINTS = 101
#: Where a case has p0 = 0 (no relative range): the slider's top [kgf/cm²].
P0_TOP_WHEN_ZERO = 1.0
#: Resolution of the figure [dots per inch]; its size [in].
DPI = 90
FIGSIZE = (7.5, 6.6)

CAPTION = (
    "<b>What if?</b> Move a slider to re-run the model for this case with that input "
    "changed (the other inputs as resolved above). Not kept: to put a change in the report, "
    "edit the parameters cell and run all. <b>The 5–95 % ranges and bands are not "
    "recomputed here</b> (that takes thousands of model runs per change): the table has "
    "no range column and the curves no band; the report's ranges above are for the "
    "report's own inputs. Grey: the report's case.")


def batch():
    """True in a batch report kernel (:data:`BATCH_VARIABLE` set)."""
    return os.environ.get(BATCH_VARIABLE, "").strip().lower() not in ("", "0", "false", "no")


def show(d, case=None, **options):
    """Display the what-if panel of ``d`` in a live kernel; return it (None when not shown).

    Returns None and builds nothing in a batch report kernel (:func:`batch`) or where no
    kernel runs (plain Python, terminal IPython). Without ipywidgets it displays one line
    saying what to install. ``options`` go to :func:`panel`.
    """
    if batch():
        return None
    try:
        from IPython import get_ipython
    except ImportError:
        return None
    shell = get_ipython()
    if shell is None or getattr(shell, "kernel", None) is None:
        return None
    from IPython.display import Markdown, display

    try:
        import ipywidgets  # noqa: F401
    except ImportError:
        display(Markdown("*The what-if panel needs ipywidgets (see environment.txt).*"))
        return None
    w = panel(d, case, **options)
    display(w.widget)
    return w


@dataclass(frozen=True)
class Redraw:
    """What one change redrew: the inputs (SI), the results and how long it took."""

    inputs: dict          #: {input name: SI value} of the panel's inputs
    design: object        #: the Design with those inputs (None when the model refused them)
    table: pd.DataFrame   #: the results table shown (empty when refused)
    table_html: str       #: the HTML of the table widget
    sweep: pd.DataFrame   #: the slip curves in SI, index slip [-] (empty when refused)
    error: str            #: why the model refused the inputs, or ""
    seconds: float        #: wall time of the redraw: model, table, figure and PNG
    cpu_seconds: float    #: the process's CPU time in it (the same on a busy machine)


def panel(d, case=None, slip_range=(0.0, 1.0), words=None, after=()):
    """The :class:`WhatIf` panel of a Design (``case``, the report's case, for its title and
    the input layer)."""
    return WhatIf(d, case, slip_range, words, after)


#: The panel's words where it sits in a design report; another page (the app) gives its own.
WORDS = {"caption": CAPTION, "reference": "report's case", "value": "the report's value",
         "reset": "back to the report's values"}


class WhatIf:
    """Sliders, a results table and the slip curves of one case, redrawn on every change.

    ``sliders[name]`` are ipywidgets FloatSliders in the paper's units (names of
    :data:`INPUTS`); setting a slider's ``value`` redraws (``continuous_update=False``:
    while dragging, only the release counts). :meth:`set` moves several at once with one
    redraw and returns the :class:`Redraw`; :attr:`last` is the latest one. ``figure`` is
    a matplotlib Figure (not pyplot's: the inline backend does not show it) drawn into
    the ``image`` widget; ``lines`` and ``markers`` are its Line2D objects by result.

    With the case's mapping (``case``), every redraw resolves the case with the moved
    inputs through the input layer (:func:`terra.io.cases.resolve_case`): a value it
    refuses shows its one-line message. :meth:`rebase` puts another case in the panel.
    ``after`` are callables given each redraw's Design (None when refused), run within
    its time; ``words`` replace those of :data:`WORDS`.
    """

    def __init__(self, d, case=None, slip_range=(0.0, 1.0), words=None, after=()):
        import ipywidgets as widgets

        lo, hi = check_slip_range(slip_range)
        self.words = {**WORDS, **(words or {})}
        self.after = list(after)
        self.slip = np.linspace(lo, hi, SWEEP_POINTS)
        self._holding = False
        self.history = []
        self.scale = {n: float(convert(1.0, paper_unit(FIELDS[n].si), FIELDS[n].si))
                      for n in INPUTS}
        self.sliders = {}
        for name in INPUTS:
            spec = FIELDS[name]
            unit = pretty(paper_unit(spec.si))
            slider = widgets.FloatSlider(
                step=STEPS[name],
                description=f"{spec.symbol} [{unit}]" if spec.si else f"{spec.symbol} [–]",
                readout_format=READOUT[name], continuous_update=False,
                style={"description_width": "7em"}, layout=widgets.Layout(width="26em"))
            slider.observe(self._changed, names="value")
            self.sliders[name] = slider
        self.reset_button = widgets.Button(description=self.words["reset"],
                                           layout=widgets.Layout(width="26em"))
        self.reset_button.on_click(lambda _: self.reset())
        self.status = widgets.HTML()
        self.table_widget = widgets.HTML()
        self.image = widgets.Image(format="png")
        self.notes = widgets.HTML()
        self.widget = widgets.VBox([
            self.notes,
            widgets.HBox([widgets.VBox(list(self.sliders.values())
                                       + [self.reset_button, self.status]),
                          self.table_widget]),
            self.image])
        self._configure(d, case)
        self._build_figure()
        self.redraw()

    def _configure(self, d, case, keep=()):
        """The sliders' ranges, values (but those of ``keep``) and notes for case ``d``."""
        self.base = d
        self.case = case
        #: inputs given directly at one load and pressure (δ, R0/W): pi and W stay fixed
        self.fixed = [n for n in ("deflection", "rigid_rolling_resistance_coefficient")
                      if n in d.inputs]
        self.initial = {n: d.value(n) for n in INPUTS}
        self._holding = True
        try:
            for name, slider in self.sliders.items():
                low, high = self._range(name)
                value = slider.value if name in keep else self.initial[name] / self.scale[name]
                if low > slider.max:          # bounds in an order the slider accepts
                    slider.max, slider.min = high, low
                else:
                    slider.min, slider.max = low, high
                slider.value = value
                slider.disabled = name in ("inflation_pressure", "load") and bool(self.fixed)
                unit = pretty(paper_unit(FIELDS[name].si))
                slider.tooltip = (f"{FIELDS[name].description}; {self.words['value']} "
                                  f"{self.initial[name] / self.scale[name]:.4g} {unit}")
        finally:
            self._holding = False
        notes = self.words["caption"]
        if self.fixed:
            notes += (" <i>pi and W are fixed: this case gives "
                      f"{' and '.join(FIELDS[n].symbol for n in self.fixed)} directly, which "
                      "hold at its own load and pressure only.</i>")
        title = ""
        if case is not None:
            title = f"<b>{case_title(d, case)}</b><br>"
        self.notes.value = title + notes

    def rebase(self, d, case=None, keep=("slip",)):
        """Put case ``d`` (its mapping ``case``) in the panel: the sliders at its values
        (those of ``keep`` where they are), its curves as the grey reference; redraw."""
        self._configure(d, case, keep)
        base = _sweep_of(d, self.slip)
        for column, line in self.references.items():
            line.set_ydata(base[column].values * self._scales[column])
        self._background = None               # the axes' background: drawn anew
        return self.redraw()

    # ------------------------------------------------------------------ inputs

    def _range(self, name):
        """Slider bounds in the paper's units, always holding the case's value."""
        value = self.initial[name]
        if name == "slip":
            low, high = 0.0, 1.0
        elif name in FACTORS:
            low, high = (f * value for f in FACTORS[name])
        else:                                 # K, p0: the declared (or the case's) range
            ranges = case_ranges(self.base.table, {name: declared_ranges()[name]})
            low, high = float(ranges.low[name][0]), float(ranges.high[name][0])
            if name == "carcass_pressure" and not high > low:
                low, high = 0.0, P0_TOP_WHEN_ZERO * self.scale[name]
            low, high = min(low, value), max(high, value)
        if not high > low:                    # a zero pressure: no relative range
            high = low + 100 * STEPS[name] * self.scale[name]
        return low / self.scale[name], high / self.scale[name]

    def inputs(self):
        """{name: SI value} of the sliders; the case's own value where a slider is unmoved."""
        out = {}
        for name, slider in self.sliders.items():
            value = slider.value * self.scale[name]
            out[name] = self.initial[name] if np.isclose(
                slider.value, self.initial[name] / self.scale[name], rtol=1e-12, atol=0) \
                else value
        return out

    def set(self, **values):
        """Move sliders (paper units, by input name) with one redraw; return the Redraw."""
        unknown = set(values) - set(self.sliders)
        if unknown:
            raise ValueError(f"{', '.join(sorted(unknown))} is not a slider; allowed: "
                             + ", ".join(INPUTS))
        self._holding = True
        try:
            for name, value in values.items():
                self.sliders[name].value = value
        finally:
            self._holding = False
        return self.redraw()

    def reset(self):
        """Every slider back to the report's value; return the Redraw."""
        return self.set(**{n: self.initial[n] / self.scale[n] for n in INPUTS})

    def _changed(self, change):
        if not self._holding:
            self.redraw()

    # ------------------------------------------------------------------ computing

    def compute(self, si):
        """The Design and slip sweep for the panel's inputs ``si`` (SI), in one model call.

        The case with the moved inputs, resolved by the input layer (without the case's
        mapping: its arguments with ``si`` replaced, :func:`terra.io.cases.replaced`), at
        s = 0, 1, the chosen slip and the sweep's slips. Raises ValueError (an InputError
        from the input layer) where the inputs are refused.
        """
        d = self.base
        moved = {n: v for n, v in si.items() if v != d.value(n)}
        if self.case is None:
            table = d.table
            arguments = cases.replaced(d.arguments, **{n: v for n, v in si.items()
                                                       if n != "slip"}, slip=float(si["slip"]))
        else:
            table = cases.resolve_case(self._case_with(moved))
            arguments = cases.case_arguments(table)
        slips = np.r_[0.0, 1.0, si["slip"], self.slip]
        with np.errstate(all="ignore"):
            r = predict(*cases.replaced(arguments, slip=slips))
        inputs = dict(d.inputs)
        for name, value in moved.items():
            inputs[name] = Value(float(value), "what-if", "set in the what-if panel")
        new = replace(d, inputs=inputs, table=table, arguments=arguments, towed=_pick(r, 0),
                      spinning=_pick(r, 1), at_slip=_pick(r, 2))
        sweep = pd.DataFrame({"drawbar_pull": r.drawbar_pull[3:],
                              "net_drawbar_pull": r.net_drawbar_pull[3:],
                              "torque": r.torque[3:], "sinkage": r.sinkage[3:],
                              "state": r.state[3:]}, index=pd.Index(self.slip, name="slip"))
        return new, sweep

    def _case_with(self, moved):
        """The case's mapping with the moved inputs ({name: SI}) written as a user would,
        in the sliders' units (12 figures: the layer's message repeats the value)."""
        case = {k: v for k, v in self.case.items()
                if str(k).split("[")[0].strip() not in moved}
        for name, value in moved.items():
            unit = paper_unit(FIELDS[name].si)
            number = f"{value / self.scale[name]:.12g}"
            case[name] = f"{number} {unit}" if unit else float(number)
        return case

    # ------------------------------------------------------------------ drawing

    def redraw(self):
        """Re-run the model on the sliders' inputs; redraw the table and the curves."""
        start, cpu = time.perf_counter(), time.process_time()
        si = self.inputs()
        try:
            new, sweep = self.compute(si)
            error = ""
        except ValueError as err:
            new, sweep, error = None, pd.DataFrame(), str(err)
        if new is None:
            table = pd.DataFrame()
            html = (f"<p style='color:#d62728'><b>Not computed:</b> {_escape(error)}</p>")
        else:
            table = table_of(new)
            html = _state_line(new) + table.to_html(index=False, border=0, justify="left",
                                                    na_rep="—") + _warnings(new.table)
        self.table_widget.value = html
        self._draw_curves(new, sweep, si["slip"])
        for hook in self.after:
            hook(new)
        seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
        self.status.value = f"<small>redrawn in {1000 * seconds:.0f} ms</small>"
        self.last = Redraw(si, new, table, html, sweep, error, seconds, cpu)
        self.history.append(seconds)
        return self.last

    def _build_figure(self):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        from .plots import si_axis  # lazy: pyplot only when a panel is drawn, not in a batch

        fig = Figure(figsize=FIGSIZE, dpi=DPI)
        FigureCanvasAgg(fig)
        axes = fig.subplots(3, 1, sharex=True)
        s = 100 * self.slip
        base = _sweep_of(self.base, self.slip)
        self.lines, self.markers, self.cursors = {}, {}, []
        specs = [(axes[0], "drawbar_pull", 1 / KGF, "-", "drawbar pull P′ [kgf]", KGF / 1000,
                  "[kN]"),
                 (axes[0], "net_drawbar_pull", 1 / KGF, "--", None, None, None),
                 (axes[1], "torque", 1 / KGF, "-", "torque T′ [kgf·m]", KGF / 1000, "[kN·m]"),
                 (axes[2], "sinkage", 100.0, "-", "sinkage z′0 [cm]", 10.0, "[mm]")]
        self._scales = {}
        self.references = {}
        for ax, column, scale, style, label, si, si_label in specs:
            (self.references[column],) = ax.plot(
                s, base[column].values * scale, color="0.7", ls=style, lw=1.2,
                label=self.words["reference"] if column == "drawbar_pull" else None)
            (self.lines[column],) = ax.plot(s, np.full_like(s, np.nan), color="k", ls=style,
                                            lw=1.5, label={"drawbar_pull": "P′ (eq. 21)",
                                                           "net_drawbar_pull": "net P′ − f′W"
                                                           }.get(column))
            (self.markers[column],) = ax.plot([np.nan], [np.nan], "o", color="#d62728",
                                              ms=5, clip_on=False)
            self._scales[column] = scale
            if label:
                ax.set_ylabel(label)
                si_axis(ax, si, si_label)
                ax.grid(alpha=0.3)
                self.cursors.append(ax.axvline(np.nan, color="#d62728", lw=0.8, ls=":"))
        axes[0].axhline(0, color="0.5", lw=0.8)
        axes[0].legend(loc="lower right", fontsize=7)
        axes[-1].set_xlabel("slip s [%]")
        axes[-1].set_xlim(s[0], s[-1])
        # a title of the longest kind while laying out, so that tight_layout leaves room
        # (y given: matplotlib then skips placing titles clear of the ticks at every draw)
        for ax in axes[1:]:
            ax.set_title("", y=1.0)
        self.title = axes[0].set_title("s = 100 % (immobilised): P′ = −0000 kgf, "
                                       "T′ = 0000 kgf·m, z′0 = 00.0 cm", fontsize=9, y=1.0)
        fig.tight_layout()
        self.figure, self.axes = fig, axes
        self._animated = [*self.lines.values(), *self.markers.values(), *self.cursors,
                          self.title]
        for artist in self._animated:
            artist.set_animated(True)
        self._background = None
        self.full_redraws = 0

    def _draw_curves(self, new, sweep, slip):
        from matplotlib import rc_context

        s = 100 * self.slip
        for column, line in self.lines.items():
            scale = self._scales[column]
            values = sweep[column].values * scale if new is not None else np.full_like(s, np.nan)
            line.set_data(s, values)
            at = getattr(new.at_slip, column) * scale if new is not None else np.nan
            self.markers[column].set_data([100 * slip], [at])
        for cursor in self.cursors:
            cursor.set_xdata([100 * slip, 100 * slip])
        if new is None:
            self.title.set_text("not computed: the model refuses these inputs")
        else:
            r = new.at_slip
            self.title.set_text(
                f"s = {100 * slip:.0f} %: immobilised, the soil cannot carry the load"
                if r.state == "immobilised" else
                f"s = {100 * slip:.0f} % ({r.state}): P′ = "
                f"{shown(kgf(r.drawbar_pull))} kgf, "
                f"T′ = {shown(to_paper(r.torque, 'N*m')[0])} kgf·m, "
                f"z′0 = {shown(100 * r.sinkage)} cm")
        full = self._background is None
        for ax in self.axes:
            before = ax.get_ylim()
            ax.relim()
            with rc_context({"axes.autolimit_mode": "round_numbers"}):
                ax.autoscale_view(scalex=False)   # limits on ticks: they change less often
            if _keeps(before, ax.get_ylim()):
                ax.set_ylim(before, auto=True)
            else:
                full = True
        self.full_redraws += full
        self.image.value = self._render(full)

    def _render(self, full):
        """The figure as PNG: the axes, ticks and grey curves from a cached background
        (redrawn only when an axis' limits change), the moving artists drawn over it."""
        from PIL import Image

        canvas = self.figure.canvas
        if full:
            canvas.draw()                     # everything but the animated artists
            self._background = canvas.copy_from_bbox(self.figure.bbox)
        else:
            canvas.restore_region(self._background)
        for artist in self._animated:
            artist.axes.draw_artist(artist)
        buffer = io.BytesIO()
        Image.fromarray(np.asarray(canvas.buffer_rgba())).save(buffer, format="png",
                                                               compress_level=1)
        return buffer.getvalue()

    # ------------------------------------------------------------------ access

    @property
    def design(self):
        """The Design of the latest redraw (None when the model refused its inputs)."""
        return self.last.design

    @property
    def table_html(self):
        """The HTML of the results table as shown."""
        return self.table_widget.value

    @property
    def last_redraw_seconds(self):
        return self.last.seconds

    def close(self):
        """Close the widgets (frees their comms in a kernel)."""
        for w in [self.widget, self.image, self.table_widget, self.status, self.notes,
                  self.reset_button, *self.sliders.values()]:
            w.close()

    def _ipython_display_(self):
        from IPython.display import display

        display(self.widget)


def table_of(d):
    """The results table of :func:`terra.reports.text.results_table` and the chosen slip's rows."""
    s = d.value("slip")
    r = d.at_slip
    rows = [(f"drawbar pull at s = {s:.2f}", "P′", r.drawbar_pull, "N"),
            (f"net drawbar pull at s = {s:.2f}", "P′ − f′W", r.net_drawbar_pull, "N"),
            (f"driving torque at s = {s:.2f}", "T′", r.torque, "N*m"),
            (f"rut depth at s = {s:.2f}", "z′0", r.sinkage, "m")]
    extra = []
    for label, symbol, value, unit in rows:
        pv, pu = to_paper(value, unit)
        si_v, si_u = (value / 1000.0, "kN" if unit == "N" else "kN·m") \
            if unit in ("N", "N*m") else (value, "m")
        extra.append({"result": label, "symbol": symbol, "SI": shown(si_v), "SI unit": si_u,
                      "paper": shown(pv), "paper unit": pretty(pu)})
    return pd.concat([results_table(d), pd.DataFrame(extra)], ignore_index=True)


#: An axis keeps its limits while the new curves fill at least this share of them.
KEEP_SHARE = 0.6


def _keeps(before, after):
    """True when limits ``before`` hold the limits ``after`` autoscaling asks for and the
    curves still fill :data:`KEEP_SHARE` of them: no new background needed."""
    (b0, b1), (a0, a1) = sorted(before), sorted(after)
    return b0 <= a0 and a1 <= b1 and (a1 - a0) >= KEEP_SHARE * (b1 - b0)


def _state_line(d):
    """The states, towed, at the chosen slip and at s = 1, and the critical pressure."""
    crit = kgf_cm2(d.towed.critical_pressure)
    return (f"<p>State: towed <b>{d.towed.state}</b>, at s = {d.value('slip'):.2f} "
            f"<b>{d.at_slip.state}</b>, at s = 1 <b>{d.spinning.state}</b>; critical "
            f"pressure q − p0 = {crit:.3g} kgf/cm².</p>")


def _warnings(table):
    """The input layer's warnings on the case (legal but implausible values), or ""."""
    found = table.warnings.get(0, []) if table is not None else []
    return "".join(f"<p><small>Note: {_escape(w)}</small></p>" for w in found)


def _pick(result, i):
    """Case ``i`` of an array Result, as scalars."""
    out = {}
    for name, value in result.as_dict().items():
        item = np.asarray(value)[i] if np.ndim(value) else value
        out[name] = str(item) if name in ("state", "law") else float(item)
    return Result(**out)


def _sweep_of(d, slip):
    """The report's own slip curves (the grey reference), through the report's sweep."""
    try:
        return slip_sweep(d, (slip[0], slip[-1]), n=len(slip))
    except ValueError:
        return pd.DataFrame({c: np.full(len(slip), np.nan) for c in
                             ("drawbar_pull", "net_drawbar_pull", "torque", "sinkage")})


def _escape(text):
    import html

    return html.escape(text)
