"""The design notebook's what-if panel (terra.reports.whatif), driven without a frontend.

Every number the panel shows must be the one the report's own path gives for the same
inputs: ``design.design(design.build_case(...))`` with the moved input given as a value
with its unit. The table shows 4 significant figures, so it is compared within half a
unit of its last digit; the panel's Design and curves (full precision) to 1e-9.
"""

import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from terra.reports import design, text, whatif  # noqa: E402
from terra.units import KGF  # noqa: E402

TIRE, SOIL = "10.00-20-10PR-FG", "sandy-loam-w6.9"
CASE = {"tire": TIRE, "soil": SOIL}


def direct(**values):
    """The report's Design for this tire and soil with ``values`` (strings with units)."""
    known = {n: values.pop(n) for n in ("load", "inflation_pressure") if n in values}
    return design.design(design.build_case(tire=TIRE, soil=SOIL, inputs=values, **known))


def row(table, label):
    """The row of a results table whose ``result`` is ``label``."""
    hit = table[table["result"] == label]
    assert len(hit) == 1, f"{label!r} not in {list(table['result'])}"
    return hit.iloc[0]


def close_to_shown(shown, value):
    """``shown`` (4 significant figures) is ``value`` rounded: within half its last digit."""
    number = float(shown)
    digits = 4 - 1 - int(np.floor(np.log10(abs(value)))) if value else 0
    return abs(number - value) <= 0.5 * 10.0 ** -digits * (1 + 1e-9)


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("whatif")


@pytest.fixture(scope="module")
def report():
    return design.design(design.build_case(tire=TIRE, soil=SOIL))


@pytest.fixture
def w(report):
    panel = whatif.panel(report, CASE)
    yield panel
    panel.close()


def line(w, name):
    return np.asarray(w.lines[name].get_ydata(), dtype=float)


def test_sliders_start_at_the_case_with_units_and_ranges(w, report):
    s = w.sliders
    assert s["inflation_pressure"].description == "pi [kgf/cm²]"
    assert s["load"].description == "W [kgf]"
    assert s["slip"].description == "s [–]"
    assert s["shear_modulus"].description == "K [cm]"
    assert s["carcass_pressure"].description == "p0 [kgf/cm²]"
    assert all(not slider.continuous_update for slider in s.values())
    assert s["inflation_pressure"].value == pytest.approx(3.0)
    assert (s["inflation_pressure"].min, s["inflation_pressure"].max) == pytest.approx((0.9, 6.0))
    assert (s["load"].min, s["load"].max) == pytest.approx((780.0, 5200.0))
    assert (s["slip"].min, s["slip"].max) == (0.0, 1.0)
    assert (s["shear_modulus"].min, s["shear_modulus"].max) == pytest.approx((0.5, 3.0))
    assert (s["carcass_pressure"].min, s["carcass_pressure"].max) == pytest.approx((0.3, 0.7))
    # unmoved, the panel shows exactly the report's numbers
    assert w.inputs()["inflation_pressure"] == report.value("inflation_pressure")
    first = text.results_table(report)
    shown = w.last.table.iloc[:len(first)]
    assert shown[["result", "SI", "paper"]].values.tolist() == \
        first[["result", "SI", "paper"]].values.tolist()
    assert "not recomputed" in w.widget.children[0].value


def test_pressure_slider_recomputes_table_and_curves(w):
    before = line(w, "drawbar_pull").copy()
    w.sliders["inflation_pressure"].value = 1.5            # kgf/cm², below q − p0 = 2.05
    expected = direct(inflation_pressure="1.5 kgf/cm**2")
    got = w.design
    assert got.towed.state == expected.towed.state == "elastic"
    for name in ("sinkage", "rolling_resistance"):
        assert getattr(got.towed, name) == pytest.approx(getattr(expected.towed, name), rel=1e-9)
    for name in ("drawbar_pull", "torque"):
        assert getattr(got.spinning, name) == pytest.approx(getattr(expected.spinning, name),
                                                            rel=1e-9)
    resistance = row(w.last.table, "rolling resistance (towed)")
    assert close_to_shown(resistance["paper"], expected.towed.rolling_resistance / KGF)
    assert f"<td>{resistance['paper']}</td>" in w.table_html
    pull = row(w.last.table, "maximum drawbar pull (s = 1)")
    assert close_to_shown(pull["paper"], expected.spinning.drawbar_pull / KGF)
    # the curves: the report's slip sweep at that pressure, in kgf, over 0–100 %
    sweep = design.slip_sweep(expected, n=whatif.SWEEP_POINTS)
    assert np.asarray(w.lines["drawbar_pull"].get_xdata()) == pytest.approx(100 * sweep.index)
    assert line(w, "drawbar_pull") == pytest.approx(sweep["drawbar_pull"].values / KGF, rel=1e-9)
    assert line(w, "sinkage") == pytest.approx(100 * sweep["sinkage"].values, rel=1e-9)
    assert not np.allclose(before, line(w, "drawbar_pull"))
    assert w.last.seconds > 0 and w.image.value[:8] == b"\x89PNG\r\n\x1a\n"


def test_slip_slider_moves_the_marker_and_the_slip_rows(w):
    curves = line(w, "torque").copy()
    w.sliders["slip"].value = 0.35
    expected = direct(slip=0.35).at_slip
    assert list(w.markers["drawbar_pull"].get_xdata()) == pytest.approx([35.0])
    assert list(w.markers["drawbar_pull"].get_ydata()) == pytest.approx(
        [expected.drawbar_pull / KGF], rel=1e-9)
    assert list(w.markers["sinkage"].get_ydata()) == pytest.approx([100 * expected.sinkage],
                                                                   rel=1e-9)
    assert all(list(c.get_xdata()) == pytest.approx([35.0, 35.0]) for c in w.cursors)
    assert close_to_shown(row(w.last.table, "drawbar pull at s = 0.35")["paper"],
                          expected.drawbar_pull / KGF)
    assert close_to_shown(row(w.last.table, "driving torque at s = 0.35")["paper"],
                          expected.torque / KGF)
    assert "drawbar pull at s = 0.35" in w.table_html
    assert line(w, "torque") == pytest.approx(curves)       # slip moves the marker only
    w.sliders["slip"].value = 0.8
    assert list(w.markers["torque"].get_xdata()) == pytest.approx([80.0])
    assert "drawbar pull at s = 0.80" in w.table_html


@pytest.mark.parametrize("name, value, given", [
    ("load", 2000.0, {"load": "2000 kgf"}),
    ("shear_modulus", 2.5, {"shear_modulus": "2.5 cm"}),
    ("carcass_pressure", 0.65, {"carcass_pressure": "0.65 kgf/cm**2"}),
])
def test_each_slider_matches_the_report_path(w, name, value, given):
    w.sliders["inflation_pressure"].value = 1.5             # elastic: every input matters
    w.sliders[name].value = value
    expected = direct(inflation_pressure="1.5 kgf/cm**2", **given)
    assert w.design.towed.sinkage == pytest.approx(expected.towed.sinkage, rel=1e-9)
    assert w.design.spinning.torque == pytest.approx(expected.spinning.torque, rel=1e-9)
    assert close_to_shown(row(w.last.table, "rut depth (towed)")["paper"],
                          100 * expected.towed.sinkage)


def test_set_moves_several_sliders_with_one_redraw_and_reset(w, report):
    n = len(w.history)
    redraw = w.set(inflation_pressure=1.2, slip=0.5)
    assert len(w.history) == n + 1 and redraw is w.last
    assert redraw.inputs["slip"] == 0.5
    assert redraw.design.at_slip.drawbar_pull == pytest.approx(
        direct(inflation_pressure="1.2 kgf/cm**2", slip=0.5).at_slip.drawbar_pull, rel=1e-9)
    with pytest.raises(ValueError, match="not a slider"):
        w.set(q=1.0)
    back = w.reset()
    assert back.design.towed.sinkage == report.towed.sinkage
    assert back.design.spinning.drawbar_pull == report.spinning.drawbar_pull


def test_inputs_the_model_refuses_are_said_not_raised(w):
    w.sliders["load"].max = 1e6
    w.sliders["load"].value = 2e5                           # δ on rigid ground beyond D/2
    assert w.design is None and "deflection" in w.last.error
    assert "Not computed" in w.table_html
    assert np.isnan(line(w, "drawbar_pull")).all()
    w.sliders["load"].value = 2600.0
    assert w.design is not None and w.last.error == ""


def test_direct_rigid_ground_values_fix_pressure_and_load():
    d = direct(deflection="5 cm", rigid_rolling_resistance_coefficient=0.03)
    w = whatif.panel(d)
    try:
        assert w.sliders["inflation_pressure"].disabled and w.sliders["load"].disabled
        assert not w.sliders["shear_modulus"].disabled
        assert "pi and W are fixed" in w.widget.children[0].value
    finally:
        w.close()


def test_show_builds_nothing_in_a_batch_kernel(report, monkeypatch):
    monkeypatch.setenv(whatif.BATCH_VARIABLE, "1")
    monkeypatch.setattr(whatif, "panel", lambda *a, **k: pytest.fail("panel built"))
    assert whatif.batch() and whatif.show(report, CASE) is None
    monkeypatch.setenv(whatif.BATCH_VARIABLE, "0")
    assert not whatif.batch()
    assert whatif.show(report, CASE) is None                # no kernel here either


@pytest.mark.slow
def test_show_in_batch_imports_neither_ipywidgets_nor_matplotlib():
    code = ("import sys\n"
            "from terra.reports import design, whatif\n"
            f"d = design.design(design.build_case(tire={TIRE!r}, soil={SOIL!r}))\n"
            "assert whatif.show(d, {}) is None\n"
            "print(sorted(m for m in ('ipywidgets', 'matplotlib') if m in sys.modules))\n")
    env = dict(os.environ, **{whatif.BATCH_VARIABLE: "1"})
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip() == "[]"


@pytest.mark.slow
def test_redraw_time_is_measured_and_reported(w):
    """Median over 20 changes of each kind (printed; wall time is not asserted)."""
    times, cpu, full = {}, {}, {}
    for name, values in (("inflation_pressure", np.linspace(0.9, 6.0, 20)),
                         ("slip", np.linspace(0.05, 1.0, 20)),
                         ("load", np.linspace(800.0, 5200.0, 20))):
        start, redrawn, cpu[name] = len(w.history), w.full_redraws, []
        for value in values:
            w.sliders[name].value = float(value)
            cpu[name].append(w.last.cpu_seconds)
        times[name], full[name] = w.history[start:], w.full_redraws - redrawn
    for name, seconds in times.items():
        assert len(seconds) == 20 and all(s > 0 for s in seconds)
        print(f"\nwhat-if redraw, {name}: median {1000 * np.median(seconds):.0f} ms, "
              f"max {1000 * np.max(seconds):.0f} ms over 20 changes "
              f"(CPU median {1000 * np.median(cpu[name]):.0f} ms; {full[name]} of them "
              f"redrew the axes; load average {os.getloadavg()[0]:.1f})")
    assert w.last_redraw_seconds == w.history[-1]


#: The notebook cell (tagged ``remove-cell``) that shows the panel.
WHATIF_CELL = '''\
# What-if panel: sliders that re-run the model for this case (live JupyterLab only; the
# cell is tagged remove-cell, and batch kernels, which set TERRA_BATCH, build nothing).
from terra.reports import whatif

what_if = whatif.show(d, case, slip_range=slip_range)'''


def run_cell(env):
    """Run the what-if cell after a minimal setup in a real kernel with ``env``."""
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from jupyter_client import KernelManager

    setup = (f"from terra.reports import design\n"
             f"case = design.build_case(tire={TIRE!r}, soil={SOIL!r})\n"
             "d = design.design(case)\nslip_range = [0.0, 1.0]")
    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell(setup),
        nbformat.v4.new_code_cell(WHATIF_CELL, metadata={"tags": ["remove-cell"]}),
        nbformat.v4.new_code_cell("print(what_if is None)")])
    km = KernelManager(kernel_name="python3")
    km.start_kernel(env=env)
    try:
        nbclient.NotebookClient(nb, km=km, timeout=120).execute()
    finally:
        km.shutdown_kernel(now=True)
    return nb


@pytest.mark.slow
def test_notebook_cell_shows_the_panel_live_and_nothing_in_batch_kernels():
    from terra.batch.kernel import kernel_env

    batch_env = kernel_env()
    assert batch_env.get(whatif.BATCH_VARIABLE) == "1", \
        "terra.batch.kernel.kernel_env must set TERRA_BATCH=1"
    nb = run_cell(batch_env)
    assert nb.cells[1].outputs == [] and nb.cells[2].outputs[0]["text"].strip() == "True"
    assert "widgets" not in nb.metadata                 # no widget state saved by the batch
    live_env = {k: v for k, v in batch_env.items() if k != whatif.BATCH_VARIABLE}
    nb = run_cell(live_env)
    views = [o for o in nb.cells[1].outputs
             if "application/vnd.jupyter.widget-view+json" in o.get("data", {})]
    assert len(views) == 1 and nb.cells[2].outputs[0]["text"].strip() == "False"


def test_the_design_notebook_cell_is_removed_from_reports():
    from terra.resources import notebook

    nbformat = pytest.importorskip("nbformat")
    nb = nbformat.read(str(notebook("design_report.ipynb")), as_version=4)
    cells = [c for c in nb.cells if c.cell_type == "code" and "whatif.show" in c.source]
    if not cells:
        pytest.skip("the design notebook has no what-if cell yet")
    assert len(cells) == 1 and "remove-cell" in cells[0].metadata.get("tags", [])
