"""The app for people who don't code (terra.reports.app, ``terra app``).

In-process, without a frontend: the page's drop-downs, the go/no-go line against
terra.mobility and the model, the input layer's message for a refused value, the machine
tab against terra.selection and its one-line refusals, and the command's refusals (no
Voilà, a taken or bad port) and its Ctrl-C. Then one real server (``terra app`` on
127.0.0.1 and a free port, in a subprocess) and one headless Chromium driven over the
DevTools protocol: the page loads with no code on it, a slider dragged with the mouse
changes the displayed rut depth to what the report's path gives for the new value, a
click of the machine tab's "Choose tires" shows terra.selection's recommendation, no
error shows on the page or in the server's stderr, and SIGTERM stops the server and
every kernel it started.
"""

import argparse
import asyncio
import html
import json
import os
import re
import signal
import socket
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("ipywidgets")

from support import (kill_session, process_alive, python_env, short_tmpdir, start,  # noqa: E402
                     wait_until)

from terra import cli, machine, selection, serve  # noqa: E402
from terra.io import cases, paper  # noqa: E402
from terra.io.errors import InputError  # noqa: E402
from terra.io.machine import read_machine  # noqa: E402
from terra.mobility import limits, mobility  # noqa: E402
from terra.model import predict  # noqa: E402
from terra.reports import app, whatif  # noqa: E402
from terra.reports.style import strength  # noqa: E402
from terra.reports.design import build_case, design  # noqa: E402
from terra.units import KGF_CM2  # noqa: E402

# One xdist worker: the module's App, server and browser made once, the tests in order.
pytestmark = pytest.mark.xdist_group("app")

TIRE, SOIL = app.TIRE, app.SOIL


@pytest.fixture(scope="module")
def page_app():
    a = app.App()
    yield a
    a.close()


def shown_ci(q):
    """A q [Pa] as the line shows its cone index (eq. 31), in kgf/cm²."""
    from terra.equations.cone_index import cone_index_from_radial_stress

    return strength(float(cone_index_from_radial_stress(np.asarray([q]))[0]))


def self_propels_here(d):
    """The model itself, at the assumed 20 % slip: not immobilised and P′ − f′W ≥ 0."""
    r = predict(*cases.replaced(d.arguments, slip=0.2))
    return str(r.state) != "immobilised" and float(r.net_drawbar_pull) >= 0


def test_drop_downs_hold_the_tables_and_choosing_keeps_the_slip(page_app):
    a = page_app
    assert [v for _, v in a.tire.options] == paper.tire_ids()
    assert [v for _, v in a.soil.options] == paper.soil_ids()
    assert a.tire.value == TIRE and a.soil.value == SOIL
    assert a.panel.sliders["inflation_pressure"].value == pytest.approx(1.6)  # Table 1
    a.panel.sliders["slip"].value = 0.3
    a.panel.sliders["load"].value = 3000.0
    redraw = a.choose(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9")
    expected = design(build_case(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9",
                                 inputs={"slip": 0.3}))
    assert a.panel.sliders["slip"].value == pytest.approx(0.3)          # kept
    assert a.panel.sliders["load"].value == pytest.approx(2600.0)       # the new tire's
    assert a.panel.sliders["inflation_pressure"].value == pytest.approx(3.0)
    assert redraw.design.at_slip.drawbar_pull == pytest.approx(expected.at_slip.drawbar_pull,
                                                               rel=1e-9)
    assert "10.00-20 10PR FG (Bridgestone) on sandy loam" in a.panel.notes.value
    # the grey reference: the new case's own curves
    ref = np.asarray(a.panel.references["sinkage"].get_ydata(), dtype=float)
    sweep = whatif._sweep_of(expected, a.panel.slip)
    assert ref == pytest.approx(100 * sweep["sinkage"].values, rel=1e-9)
    a.choose(tire=TIRE, soil=SOIL)


@pytest.mark.parametrize("tire, soil, pressure, verdict", [
    (TIRE, SOIL, 1.2, "go"),
    ("10.00-20-10PR-FG", "volcanic-clay-w103.7", None, "towed only"),
    ("10.00-20-10PR-FG", "volcanic-clay-w115.5", None, "no-go"),   # no positive efficiency
])
def test_go_no_go_line_is_terra_mobility_and_the_verdict_the_model(page_app, tire, soil,
                                                                  pressure, verdict):
    a = page_app
    a.choose(tire=tire, soil=soil)
    if pressure is not None:
        a.panel.sliders["inflation_pressure"].value = pressure
    d = a.panel.design
    assert a.verdict == verdict
    assert (verdict == "go") == self_propels_here(d)
    assert (verdict == "no-go") == (d.towed.state == "immobilised")
    q_towed, q_self, _ = limits(d.arguments)
    assert a.line == ("self-propels at most 20 % slip (assumed) down to CI ≈ "
                      f"{shown_ci(q_self[0])} kgf/cm²; towed down to CI ≈ "
                      f"{shown_ci(q_towed[0])} kgf/cm²")
    assert f">{verdict}</span>" in a.go.value and html.escape(a.line) in a.go.value
    if verdict != "no-go":
        m = mobility(d.arguments)
        best = 100 * float(m.maximum_tractive_efficiency[0])
        assert f"best tractive efficiency {best:.0f} %" in a.go.value
    a.choose(tire=TIRE, soil=SOIL)


def test_moving_the_slip_does_not_recompute_the_line(page_app, monkeypatch):
    a = page_app
    calls, real = [], app.go_no_go
    monkeypatch.setattr(app, "go_no_go", lambda d: calls.append(d) or real(d))
    line = a.line
    a.panel.sliders["slip"].value = 0.55
    assert calls == [] and a.line == line                 # the line holds at every slip
    a.panel.sliders["shear_modulus"].value = 2.5
    assert len(calls) == 1
    a.panel.reset()


def test_a_refused_value_shows_the_input_layers_message(page_app):
    a = page_app
    load = a.panel.sliders["load"]
    load.max = 1e6
    load.value = 2e5                                       # δ on rigid ground beyond D/2
    with pytest.raises(InputError) as refused:
        cases.resolve_case({"tire": TIRE, "soil": SOIL, "load": "200000 kgf"})
    message = str(refused.value)
    assert message.startswith("load: '200000 kgf' is not allowed; allowed: a load whose")
    assert a.panel.last.error == message
    assert html.escape(message) in a.panel.table_html and "Traceback" not in a.panel.table_html
    assert a.verdict is None and "not computed" in a.go.value
    load.value = 2600.0
    assert a.panel.last.error == "" and a.verdict == "go"


# ---------------------------------------------------------------------- the machine tab

#: Three soils of Table 2 for the machine tab's tests (a selection over them: ~0.1 s).
MACHINE_SOILS = ["sandy-loam-w12.9", "volcanic-clay-w98.2", "volcanic-clay-w103.7"]


def test_the_machine_tab_shows_terra_selection_on_a_click(page_app):
    a = page_app
    tab = a.machine_tab
    assert a.tabs.titles == app.TABS and a.tabs.children[1] is tab.widget
    assert [v for _, v in tab.machine.options] == list(app.MACHINES)
    assert list(tab.soils) == paper.soil_ids() and all(b.value for b in tab.soils.values())
    assert tab.tires.value == tuple(paper.tire_ids())              # every Table 1 tire
    run = tab.run(machine="dumper", soils=MACHINE_SOILS)
    sel = selection.select(read_machine(app.EXAMPLES / "dumper.yaml"), MACHINE_SOILS,
                           pressures=None, tires=paper.tire_ids())
    best = sel.order[0]
    tire = paper.tire_ids()[best]
    assert run.error == "" and run.recommendation == selection.recommendation(sel)
    assert run.recommendation.startswith(f"Use tire {tire} at ")
    assert f"<b>{html.escape(run.recommendation)}</b>" in tab.output.value
    # the ranking: the ranked tires best first, their softest soil and mean energy
    ranked = run.ranking.iloc[:len(sel.order)]
    assert ranked["Tire"].tolist() == [paper.tire_ids()[t] for t in sel.order]
    assert ranked["Rank"].tolist() == list(range(1, len(sel.order) + 1))
    assert [float(x) for x in ranked["Softest soil, CI [kgf/cm²]"]] == pytest.approx(
        sel.softest[list(sel.order)] / KGF_CM2, rel=5e-3)
    assert [float(x) for x in ranked["Mean energy [kJ/m]"]] == pytest.approx(
        sel.mean_energy[list(sel.order)] / 1000, rel=5e-3)
    # the schedule: one chosen pressure per soil, the recommended tire's, within the range
    chosen = sel.chosen_pressures(best) / KGF_CM2
    assert run.schedule["Soil"].tolist() == [paper.soil_label(i) for i in MACHINE_SOILS]
    assert [float(x) for x in run.schedule["Pressure [kgf/cm²]"]] == pytest.approx(chosen,
                                                                                 rel=5e-3)
    assert np.all((chosen >= 0.8 - 1e-9) & (chosen <= 2.5 + 1e-9))   # dumper.yaml's range
    assert [float(x) for x in run.schedule["Energy [kJ/m]"]] == pytest.approx(
        sel.energy[best] / 1000, rel=5e-3)
    assert f"Inflation schedule of {tire}" in tab.output.value
    assert all(html.escape(x) in tab.output.value for x in machine.ASSUMPTIONS)
    assert "computed in" in tab.status.value and not tab.button.disabled
    tab.soils[MACHINE_SOILS[0]].value = False                # a change: not recomputed
    assert tab.last is run and "click Choose tires again" in tab.status.value


def test_the_machine_tab_says_computing_while_it_runs(page_app, monkeypatch):
    tab = page_app.machine_tab
    seen, real = [], selection.select
    monkeypatch.setattr(selection, "select", lambda *args, **kw: seen.append(
        (tab.status.value, tab.button.disabled)) or real(*args, **kw))
    tab.run(machine="trailer", soils=MACHINE_SOILS[:1], tires=paper.tire_ids()[:3])
    assert seen == [("<small>computing…</small>", True)]
    assert not tab.button.disabled
    # a towed machine: its cost is the towing force, as in the selection report
    assert "Mean towing force [kN]" in tab.last.ranking.columns
    assert "least towing force" in tab.output.value


def test_the_machine_tab_refuses_in_one_line(page_app, monkeypatch, tmp_path):
    tab = page_app.machine_tab
    assert tab.run(soils=[]).error == "choose at least one soil"
    assert tab.output.value == ("<p style='color:#d62728'><b>Not computed:</b> choose at "
                                "least one soil</p>")
    assert tab.run(soils=MACHINE_SOILS, tires=[]).error == "choose at least one candidate tire"
    monkeypatch.setattr(app, "EXAMPLES", tmp_path)           # as in a wheel: no examples/
    run = tab.run(machine="dumper", tires=paper.tire_ids())
    assert run.error == (f"{tmp_path / 'dumper.yaml'}: no such file; allowed: an existing "
                         "file") and run.selection is None
    monkeypatch.undo()

    def broken(*args, **kw):
        raise RuntimeError("something unforeseen")
    monkeypatch.setattr(selection, "select", broken)
    tab.button.click()                                       # the page's path: no traceback
    assert tab.output.value == ("<p style='color:#d62728'><b>Not computed:</b> "
                                "RuntimeError: something unforeseen</p>")
    assert not tab.button.disabled and tab.status.value == ""


# ---------------------------------------------------------------------- the command

def test_without_voila_one_line_says_what_to_install(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "voila.app", None)   # import voila.app: ImportError
    assert cli.main(["app", "--no-browser"]) == 2
    err = capsys.readouterr().err
    assert err == ("terra app: error: the app needs Voilà, which is not installed: "
                   "pip install 'terra[app]'\n")


@pytest.mark.parametrize("port", ["0", "65536", "http", "-1"])
def test_a_bad_port_is_refused_by_argparse(port, capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["app", "--port", port])
    assert stop.value.code == 2
    assert (f"argument --port: {port!r} is not allowed; allowed: a port number 1–65535"
            in capsys.readouterr().err)


def test_a_taken_port_is_refused_at_once(capsys):
    pytest.importorskip("voila")
    with socket.socket() as taken:
        taken.bind((serve.APP_HOST, 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert cli.main(["app", "--port", str(port), "--no-browser"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(
        f"terra app: error: --port {port}: 127.0.0.1:{port} is taken")


class FakeVoila:
    """Voilà's part in ``terra app``: its loop, stopped from outside; a Ctrl-C sent to
    this process once it runs (and a stop after 30 s, should nothing stop it)."""

    port = 1234

    def __init__(self):
        self.tornado_settings = {}
        self.shut = False

    def initialize(self, argv):
        self.argv = argv

    def start(self):
        from tornado.ioloop import IOLoop

        loop = IOLoop.current()
        loop.add_callback(os.kill, os.getpid(), signal.SIGINT)
        loop.call_later(30, loop.stop)
        loop.start()
        self.shut = True                      # Voilà's clean-up runs after its loop


def test_ctrl_c_stops_the_loop_and_the_clean_up_runs(capsys):
    caught = []
    guard = signal.signal(signal.SIGINT, lambda *a: caught.append(a))  # should it leak
    loop = asyncio.new_event_loop()
    asyncio.set_event_loop(loop)
    fake = FakeVoila()
    try:
        status = serve.serve(fake, Path("app.ipynb"),
                            argparse.Namespace(port=None, no_browser=True))
        restored = signal.getsignal(signal.SIGINT)
    finally:
        loop.close()
        asyncio.set_event_loop(None)
        handler = signal.signal(signal.SIGINT, guard)
    assert status == 130 and fake.shut and caught == []
    assert restored is handler
    assert {"--Voila.ip=127.0.0.1", "--no-browser", "--KernelManager.transport=ipc",
            "--VoilaConfiguration.strip_sources=True", f"--port={serve.APP_PORT}"} <= set(fake.argv)
    err = capsys.readouterr().err
    assert "terra app: http://127.0.0.1:1234/ (Ctrl-C to stop)" in err
    assert err.strip().endswith("terra app: interrupted; the server and its kernels are stopped")


# ---------------------------------------------------------------------- a real server

#: The results table's rut depth, towed, in the paper's unit, as the page shows it.
RUT = """(() => {
  for (const tr of document.querySelectorAll('tr')) {
    const td = tr.querySelectorAll('td');
    if (td.length && td[0].innerText.trim() === 'rut depth (towed)') return td[4].innerText.trim();
  }
  return null; })()"""
#: Errors the page's scripts raise or log, collected from before any of them runs.
COLLECT = """window.__terraErrors = [];
addEventListener('error', e => __terraErrors.push('error: ' + e.message));
addEventListener('unhandledrejection', e => __terraErrors.push('rejection: ' + e.reason));
const __terraConsoleError = console.error;
console.error = (...a) => { __terraErrors.push('console: ' + a.map(String).join(' '));
                            __terraConsoleError.apply(console, a); };"""
#: The server's one warning that is not ours: the app's notebook carries no signature
#: (trust only matters for outputs saved in a notebook; Voilà computes them afresh).
UNSIGNED = "WARNING | Notebook app.ipynb is not trusted"
PAGE_TIMEOUT = 180.0      # [s] the kernel's start and the notebook's run, on a busy machine


#: ``terra app ...`` in a subprocess of this checkout's Python.
SERVE = "import sys; from terra.cli import main; sys.exit(main(sys.argv[1:]))"


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Server:
    def __init__(self, folder):
        self.port = free_port()
        self.folder = folder
        self.tmp = short_tmpdir(folder)           # the kernels' Unix sockets live here
        self.log = folder / "stderr.txt"
        env = python_env(folder, JUPYTER_CONFIG_DIR=str(folder / "config"),
                         JUPYTER_DATA_DIR=str(folder / "data"),
                         JUPYTER_RUNTIME_DIR=str(folder / "runtime"))
        with open(self.log, "w") as err:
            self.proc = start(SERVE, ["app", "--port", self.port, "--no-browser"], cwd=folder,
                              env=env, stdout=err, stderr=err, start_new_session=True)
        self.url = f"http://127.0.0.1:{self.port}/"
        wait_until(lambda: f"terra app: {self.url} (Ctrl-C to stop)" in self.stderr(), 60,
                   "the app's address on its stderr", proc=self.proc)

    def stderr(self):
        return self.log.read_text(encoding="utf-8", errors="replace")


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    pytest.importorskip("voila")
    from terra.batch.chromium import find_chromium

    if find_chromium() is None:
        pytest.skip("Chromium not found (apt-get install chromium, or set TERRA_CHROMIUM)")
    s = Server(tmp_path_factory.mktemp("app"))
    yield s
    if s.proc.poll() is None:                     # a test failed before stopping it
        kill_session(s.proc)


class Page:
    """One tab of a headless Chromium on the app, driven over the DevTools protocol."""

    def __init__(self, url):
        from terra.batch.chromium import Browser

        self.browser = Browser()
        target = self.browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self.session = self.browser.call("Target.attachToTarget",
                                         {"targetId": target, "flatten": True})["sessionId"]
        self.call("Page.enable")
        self.call("Emulation.setDeviceMetricsOverride",
                  {"width": 1366, "height": 900, "deviceScaleFactor": 1, "mobile": False})
        self.call("Page.addScriptToEvaluateOnNewDocument", {"source": COLLECT})
        self.call("Page.navigate", {"url": url})

    def call(self, method, params=None):
        return self.browser.call(method, params, self.session)

    def js(self, expression):
        reply = self.call("Runtime.evaluate", {"expression": expression, "returnByValue": True})
        assert "exceptionDetails" not in reply, reply["exceptionDetails"]
        return reply["result"].get("value")

    def wait(self, expression, what, timeout=PAGE_TIMEOUT, proc=None):
        return wait_until(lambda: self.js(expression), timeout, what, proc=proc, interval=0.1)

    def drag(self, index, dx):
        """Drag slider ``index``'s handle by ``dx`` px with the mouse and let go."""
        x, y = self.js(f"""(() => {{
            const h = document.querySelectorAll('.widget-slider')[{index}]
                      .querySelector('.noUi-handle');
            h.scrollIntoView({{block: 'center'}});
            const r = h.getBoundingClientRect();
            return [r.x + r.width / 2, r.y + r.height / 2]; }})()""")
        mouse = lambda kind, at, **more: self.call("Input.dispatchMouseEvent", dict(  # noqa: E731
            type=kind, x=at, y=y, button="left", **more))
        mouse("mouseMoved", x)
        mouse("mousePressed", x, clickCount=1, buttons=1)
        for step in range(1, 11):
            mouse("mouseMoved", x + dx * step / 10, buttons=1)
        mouse("mouseReleased", x + dx, clickCount=1)

    def click(self, selector, text):
        """Click, with the mouse, the element of ``selector`` whose text is ``text``."""
        x, y = self.js(f"""(() => {{
            const e = Array.from(document.querySelectorAll({selector!r}))
                      .find(e => e.innerText.trim() === {text!r});
            e.scrollIntoView({{block: 'center'}});
            const r = e.getBoundingClientRect();
            return [r.x + r.width / 2, r.y + r.height / 2]; }})()""")
        for kind in ("mouseMoved", "mousePressed", "mouseReleased"):
            self.call("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y,
                                                   "button": "left", "clickCount": 1})

    def close(self):
        self.browser.close()


@pytest.fixture(scope="module")
def page(server):
    p = Page(server.url)
    yield p
    p.close()


def expected_rut(**values):
    """The rut depth (towed) the report's path shows for the app's case with ``values``."""
    table = whatif.table_of(design(build_case(tire=TIRE, soil=SOIL, **values)))
    return table[table["result"] == "rut depth (towed)"]["paper"].item()


@pytest.mark.slow
@pytest.mark.browser
def test_the_page_loads_with_the_panel_and_no_code(server, page):
    rut = page.wait(RUT, "the results table on the page", proc=server.proc)
    assert rut == expected_rut()
    sliders = page.js("Array.from(document.querySelectorAll('.widget-slider'))"
                      ".map(s => s.querySelector('.widget-label').innerText.trim())")
    assert sliders == ["pi [kgf/cm²]", "W [kgf]", "s [–]", "K [cm]", "p0 [kgf/cm²]"]
    choices = page.js("Array.from(document.querySelectorAll('.terra-one-tire select'))"
                      ".map(s => s.options[s.selectedIndex].text.replace(/\u00a0/g, ' '))")  # nbsp
    assert choices == [paper.tire_label(TIRE), paper.soil_label(SOIL)]
    text = page.js("document.body.innerText")
    assert "Go/no-go: go" in text and "down to CI ≈ 2.30 kgf/cm²" in text
    source = page.js("document.documentElement.outerHTML")
    assert "terra.reports import app" not in source and "app.show()" not in source
    assert page.js("document.querySelectorAll('.jp-InputArea, .jp-InputPrompt').length") == 0


@pytest.mark.slow
@pytest.mark.browser
def test_a_slider_dragged_in_chromium_changes_the_rut_depth(server, page):
    before = page.wait(RUT, "the results table on the page", proc=server.proc)
    readout = ("document.querySelectorAll('.widget-slider')[0]"
               ".querySelector('.widget-readout').innerText")
    assert page.js(readout) == "1.60"
    page.drag(0, -40)                                       # pi: 1.60 kgf/cm² to about 0.9
    after = page.wait(f"(() => {{ const r = {RUT}; return r !== {before!r} && r; }})()",
                      "the rut depth to change", timeout=60, proc=server.proc)
    pressure = float(page.js(readout))
    assert 0.5 < pressure < 1.5
    assert after == expected_rut(inflation_pressure=f"{pressure:.2f} kgf/cm**2")
    # the go/no-go line was redrawn with it
    d = design(build_case(tire=TIRE, soil=SOIL, inflation_pressure=f"{pressure:.2f} kgf/cm**2"))
    line = app.go_no_go(d)[1]
    page.wait(f"document.body.innerText.includes({line!r})", "the new go/no-go line", 60)


@pytest.mark.slow
@pytest.mark.browser
def test_the_machine_tab_in_chromium_chooses_on_a_click(server, page):
    page.wait(RUT, "the results table on the page", proc=server.proc)
    sel = selection.select(read_machine(app.EXAMPLES / "dumper.yaml"), paper.soil_ids())
    expected = selection.recommendation(sel)                  # the tab's defaults
    page.click(".lm-TabBar-tab", "Machine")
    visible = ("Array.from(document.querySelectorAll('.terra-machine button'))"
               ".some(b => b.offsetParent !== null && b.innerText.trim() === 'Choose tires')")
    page.wait(visible, "the machine tab shown", timeout=30)
    page.click(".terra-machine button", "Choose tires")
    page.wait(f"document.body.innerText.includes({expected!r})", "the recommendation", 60)
    best = paper.tire_ids()[sel.order[0]]
    text = page.js("document.body.innerText")
    assert f"Inflation schedule of {best}" in text and "computed in" in text
    page.click(".lm-TabBar-tab", "One tire")
    page.wait("document.querySelector('.terra-one-tire .widget-slider').offsetParent !== null",
              "the first tab shown again", timeout=30)


@pytest.mark.slow
@pytest.mark.browser
def test_no_error_on_the_page_or_in_the_servers_stderr(server, page):
    page.wait(RUT, "the results table on the page", proc=server.proc)
    assert page.js("window.__terraErrors") == []
    outputs = page.js("Array.from(document.querySelectorAll('.jp-OutputArea-output'))"
                      ".map(o => o.getAttribute('data-mime-type'))")
    assert outputs and not [m for m in outputs if m and ("stderr" in m or "error" in m)]
    text = page.js("document.body.innerText")
    assert "Traceback" not in text and "Not computed" not in text and "Error" not in text
    lines = server.stderr().splitlines()
    bad = [line for line in lines
           if re.search(r"ERROR|CRITICAL|Traceback|Exception|Error\b", line)
           or ("WARNING" in line and UNSIGNED not in line)]
    assert bad == [], "\n".join(lines)


@pytest.mark.slow
@pytest.mark.browser
def test_sigterm_stops_the_server_and_every_kernel(server, page):
    import psutil

    kernels = [p for p in psutil.Process(server.proc.pid).children(recursive=True)
               if "ipykernel" in " ".join(p.cmdline())]
    assert kernels, "the page's kernel is not running"
    # on 127.0.0.1 only: the server on the page's port alone, its kernels' channels on Unix
    # sockets (ipykernel keeps a loopback port of its own)
    listening = {p.pid: {(c.laddr.ip, c.laddr.port) for c in p.net_connections("inet")
                         if c.status == psutil.CONN_LISTEN}
                 for p in (psutil.Process(server.proc.pid), *kernels)}
    assert listening.pop(server.proc.pid) == {("127.0.0.1", server.port)}
    assert {ip for found in listening.values() for ip, _ in found} <= {"127.0.0.1"}
    files = [Path(k.cmdline()[k.cmdline().index("-f") + 1]) for k in kernels]
    assert all(f.parent.parent == server.tmp for f in files)     # voila_*/kernel-*.json
    assert all(json.loads(f.read_text())["transport"] == "ipc" for f in files)
    server.proc.send_signal(signal.SIGTERM)
    assert server.proc.wait(60) == 128 + signal.SIGTERM
    err = server.stderr()
    assert err.rstrip().endswith(
        "terra app: terminated (SIGTERM); the server and its kernels are stopped")
    assert "Kernel shutdown" in err
    wait_until(lambda: not any(process_alive(k.pid) for k in kernels), 30,
               "the kernels to be gone")
    assert list(server.tmp.glob("voila_*")) == []           # its connection files removed
