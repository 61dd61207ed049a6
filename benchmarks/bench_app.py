"""How long the app takes to redraw after a change (target 0.3 s; printed, not asserted).

Run from the repository root::

    .venv/bin/python benchmarks/bench_app.py [--changes 20] [--no-browser]

Two measures:

- **in the kernel**: :class:`terra.reports.app.App` driven without a frontend, as the
  page's kernel runs it. For each slider, ``--changes`` moves across its range; each
  redraw's wall and CPU time (the panel's own clock: input layer, model, table, curves,
  PNG and the go/no-go line); a change of tire or soil (a new case, its grey curves
  and the redraw); and the machine tab's "Choose tires", :data:`CLICKS` times per example
  machine on every Table 2 soil and every Table 1 tire (terra.selection.select, the
  ranking, the schedule and their HTML). The first App is built and each path run once
  before timing, so imports and compilation are not counted.
- **in the browser** (unless ``--no-browser``; needs Voilà and Chromium): ``terra app``
  on a free port and headless Chromium over the DevTools protocol; the pressure slider
  dragged ``--changes`` times, :data:`QUIET` s apart, each timed in the page from the
  mouse's release to the moment the results table shows the new rut depth
  (``performance.now()``): what a user waits, the widgets' messages both ways included
  (the curves and the go/no-go line follow within the kernel's time above).

Wall time depends on what else the machine runs (the load average is printed); CPU
time much less.
"""

import argparse
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from terra.io import paper  # noqa: E402
from terra.reports import app  # noqa: E402

TARGET = 0.3                # [s] one change to its redraw
#: [s] between two drags in the browser: the kernel ends the previous redraw (the curves
#: and the go/no-go line follow the table) before the next change is timed.
QUIET = 1.0
#: Clicks of the machine tab's "Choose tires" timed per example machine.
CLICKS = 5


def line(label, seconds, cpu=None):
    ms = [1000 * s for s in seconds]
    text = (f"{label:<30} median {statistics.median(ms):6.0f} ms, max {max(ms):6.0f} ms"
            f" over {len(ms)}")
    if cpu:
        text += f" (CPU median {1000 * statistics.median(cpu):.0f} ms)"
    return text


def in_kernel(changes):
    a = app.App()
    a.panel.sliders["inflation_pressure"].value = 1.0       # warm-up: every path once
    a.choose(soil="sandy-loam-w6.9")
    a.choose(soil=app.SOIL)
    print(f"in the kernel ({app.TIRE} on {app.SOIL}), {changes} changes per slider:")
    worst = []
    for name, slider in a.panel.sliders.items():
        start = len(a.panel.history)
        cpu = []
        for value in np.linspace(slider.min, slider.max, changes + 1)[1:]:
            slider.value = float(value)
            cpu.append(a.panel.last.cpu_seconds)
        seconds = a.panel.history[start:]
        worst.append(statistics.median(seconds))
        print("  " + line(slider.description, seconds, cpu))
        a.panel.reset()
    choices = []
    for tire, soil in zip(a.tire.options[:changes], a.soil.options * changes):
        begin = time.perf_counter()
        a.choose(tire=tire[1], soil=soil[1])
        choices.append(time.perf_counter() - begin)
    print("  " + line("another tire or soil", choices))
    tab = a.machine_tab
    every = dict(soils=paper.soil_ids(), tires=paper.tire_ids())
    tab.run(**every)                                       # warm-up
    for name in app.MACHINES:
        clicks = [tab.run(machine=name, **every).seconds for _ in range(CLICKS)]
        print("  " + line(f"machine tab: {name}", clicks))
    a.close()
    return max(worst)


# ---------------------------------------------------------------------- in the browser

#: Times each change in the page: the mouse's release, then the rut depth's change.
TIMER = """window.__terraTimes = []; window.__terraUp = null;
addEventListener('mouseup', () => { __terraUp = performance.now(); }, true);
const __terraRut = () => { for (const tr of document.querySelectorAll('tr')) {
  const td = tr.querySelectorAll('td');
  if (td.length && td[0].innerText.trim() === 'rut depth (towed)') return td[4].innerText; }
  return null; };
let __terraLast = null;
new MutationObserver(() => { const r = __terraRut();
  if (r !== null && r !== __terraLast) { if (__terraUp !== null && __terraLast !== null)
    __terraTimes.push(performance.now() - __terraUp); __terraLast = r; } })
  .observe(document, {subtree: true, childList: true, characterData: true});"""


def wait(condition, timeout, what):
    deadline = time.monotonic() + timeout
    while not (value := condition()):
        if time.monotonic() > deadline:
            raise SystemExit(f"bench_app: timed out after {timeout:g} s waiting for {what}")
        time.sleep(0.05)
    return value


def in_browser(changes):
    try:
        import voila  # noqa: F401
    except ImportError:
        print("in the browser: skipped (Voilà not installed: pip install 'terra[app]')")
        return None
    from terra.batch.chromium import Browser, find_chromium

    if find_chromium() is None:
        print("in the browser: skipped (Chromium not found)")
        return None
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with tempfile.TemporaryDirectory(prefix="bench-app-") as tmp:
        log = Path(tmp) / "stderr.txt"
        with open(log, "w") as err:
            server = subprocess.Popen([sys.executable, "-m", "terra.cli", "app", "--port",
                                       str(port), "--no-browser"], stdout=err, stderr=err,
                                      start_new_session=True, cwd=tmp)
        browser = None
        try:
            url = f"http://127.0.0.1:{port}/"
            wait(lambda: url in log.read_text(), 60, "the server")
            browser = Browser()
            target = browser.call("Target.createTarget", {"url": "about:blank"})["targetId"]
            session = browser.call("Target.attachToTarget",
                                   {"targetId": target, "flatten": True})["sessionId"]

            def call(method, params=None):
                return browser.call(method, params, session)

            def js(expression):
                reply = call("Runtime.evaluate", {"expression": expression,
                                                  "returnByValue": True})
                return reply["result"].get("value")

            call("Page.enable")
            call("Emulation.setDeviceMetricsOverride", {"width": 1366, "height": 900,
                                                        "deviceScaleFactor": 1, "mobile": False})
            call("Page.addScriptToEvaluateOnNewDocument", {"source": TIMER})
            begin = time.perf_counter()
            call("Page.navigate", {"url": url})
            wait(lambda: js("__terraRut()"), 180, "the page")
            loaded = time.perf_counter() - begin
            for i in range(changes):
                x, y = js("""(() => { const h = document.querySelectorAll('.widget-slider')[0]
                    .querySelector('.noUi-handle'); const r = h.getBoundingClientRect();
                    return [r.x + r.width / 2, r.y + r.height / 2]; })()""")
                dx = -30 if i % 2 == 0 else 30
                call("Input.dispatchMouseEvent", {"type": "mousePressed", "x": x, "y": y,
                                                  "button": "left", "clickCount": 1})
                call("Input.dispatchMouseEvent", {"type": "mouseMoved", "x": x + dx, "y": y,
                                                  "button": "left", "buttons": 1})
                call("Input.dispatchMouseEvent", {"type": "mouseReleased", "x": x + dx, "y": y,
                                                  "button": "left", "clickCount": 1})
                wait(lambda: len(js("__terraTimes")) > i, 60, f"change {i + 1} to show")
                time.sleep(QUIET)           # the rest of the redraw (curves, go/no-go) ends
            times = [t / 1000 for t in js("__terraTimes")]
        finally:
            if browser is not None:
                browser.close()
            server.send_signal(signal.SIGTERM)
            server.wait(60)
    print(f"in the browser (terra app, headless Chromium; page loaded in {loaded:.1f} s):")
    print("  " + line("pi dragged, release to table", times))
    return statistics.median(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--changes", type=int, default=20, help="changes per measure")
    parser.add_argument("--no-browser", action="store_true", help="the kernel's measure only")
    args = parser.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    kernel = in_kernel(args.changes)
    browser = None if args.no_browser else in_browser(args.changes)
    print(f"target {1000 * TARGET:.0f} ms per change: slowest slider's median in the kernel "
          f"{1000 * kernel:.0f} ms" + ("" if browser is None else
                                       f", in the browser {1000 * browser:.0f} ms"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
