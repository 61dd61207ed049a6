"""The rebuilt report pipeline, for real: MathML at build time, script-free HTML, PDFs
printed by a long-lived headless Chromium, and report kernels forked from a warm worker.

* math: ``math_to_placeholders`` / ``restore_math`` / ``mathml`` on edge cases and on every
  equation of real calculation sheets (one case per state: rigid, elastic, firm,
  immobilised towed, immobilised at every slip);
* HTML: a small notebook renders with MathML, alt texts, no script, in a few kB;
* PDF (skipped without Chromium; every print bounded in time): page count, running header
  and "page / total" footer, one browser reused, a dead or hung browser handled;
* forked kernels: preloaded modules reach the kernel, one process per report, no state
  leaks from one report to the next, a kernel dies with its worker, no folder left in
  $TMPDIR, and a real design report comes out identical with and without forking.
"""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import textwrap
import threading
import time
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest
from support import kill_session, process_alive, short_tmpdir, wait_until

from terra.batch import Job, build, chromium, render

HAS_CHROMIUM = chromium.find_chromium() is not None
needs_chromium = pytest.mark.skipif(
    not HAS_CHROMIUM, reason="Chromium not found (apt-get install chromium, or set TERRA_CHROMIUM)")
needs_poppler = pytest.mark.skipif(
    shutil.which("pdfinfo") is None or shutil.which("pdftotext") is None,
    reason="pdfinfo/pdftotext missing (apt-get install poppler-utils)")

MATHML_NS = "{http://www.w3.org/1998/Math/MathML}"
KERNEL_METADATA = {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                  "language": "python"},
                   "language_info": {"name": "python"}}

# One xdist worker: one Chromium for the PDF tests (which kill it, stop it), and the
# module's forked-kernel builds once.
pytestmark = pytest.mark.xdist_group("render-pdf")


# --- math -----------------------------------------------------------------------------


def test_placeholders_leave_code_and_escaped_dollars_alone():
    source = ("Code `$x$` costs \\$5, prices $5 and $6, and $a_1$ here.\n\n"
              "$$\\frac{a}{b}$$\n\n```\n$y$ in a fence\n```\n")
    out, found = render.math_to_placeholders(source)
    assert "`$x$`" in out and "\\$5" in out and "$5 and $6" in out
    assert "```\n$y$ in a fence\n```" in out
    assert out.count("TERRAMATH") == 2 and len(found) == 2
    assert "and TERRAMATH0X here" in out and "\n\nTERRAMATH1X\n\n" in out
    inline, block = (ET.fromstring(m) for m in found)
    assert inline.get("display") == "inline" and block.get("display") == "block"
    sub = inline.find(f".//{MATHML_NS}msub")
    assert [e.text for e in sub] == ["a", "1"]
    frac = block.find(f".//{MATHML_NS}mfrac")
    assert ["".join(e.itertext()) for e in frac] == ["a", "b"]


def test_multiline_display_math_is_one_equation():
    out, found = render.math_to_placeholders("before\n\n$$\nx = 1\n+ y\n$$\n\nafter")
    assert out == "before\n\nTERRAMATH0X\n\nafter" and len(found) == 1
    assert 'display="block"' in found[0] and "<mi>y</mi>" in found[0]


def test_restore_math_puts_back_many_placeholders():
    """13 equations: TERRAMATH1X must not eat the start of TERRAMATH11X (or 10X, 12X)."""
    source = " ".join(f"$x_{{{i}}}$" for i in range(13))
    out, found = render.math_to_placeholders(source)
    assert out == " ".join(f"TERRAMATH{i}X" for i in range(13))
    page = render.restore_math(f"<p>{out}</p>", found)
    assert "TERRAMATH" not in page
    maths = re.findall(r"<math\b.*?</math>", page, flags=re.S)
    assert [ET.fromstring(m).find(f".//{MATHML_NS}mn").text for m in maths] == \
        [str(i) for i in range(13)]


@pytest.mark.parametrize("tex", [r"\left( x", "x^", r"\begin{matrix} a"])
def test_bad_tex_raises_value_error_naming_it(tex):
    with pytest.raises(ValueError) as err:
        render.mathml(tex)
    assert repr(tex) in str(err.value)
    with pytest.raises(ValueError, match=re.escape(repr(tex))):
        render.math_to_placeholders(f"see ${tex}$ here")


def test_bad_tex_fails_the_render_naming_it():
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_markdown_cell(r"broken $\left( x$ math"))
    with pytest.raises(ValueError, match=re.escape(repr(r"\left( x"))):
        render.render_html(nb, "bad")


# Arity of the MathML elements latex2mathml builds from \frac, _, ^: a missing argument
# (e.g. "\frac{a}") converts without error but drops a child.
_ARITY = {"mfrac": 2, "msub": 2, "msup": 2, "msubsup": 3, "munder": 2, "mover": 2,
          "munderover": 3, "mroot": 2}


def check_mathml(markup: str, display: bool) -> None:
    """*markup* is one well-formed MathML element, fully translated from TeX."""
    root = ET.fromstring(markup)
    assert root.tag == f"{MATHML_NS}math"
    assert root.get("display") == ("block" if display else "inline")
    for el in root.iter():
        tag = el.tag.removeprefix(MATHML_NS)
        if tag in _ARITY:
            assert len(el) == _ARITY[tag], f"<{tag}> with {len(el)} children in {markup}"
        # an unknown TeX command comes out verbatim, e.g. <mi>\foo</mi>
        assert not re.search(r"\\[A-Za-z]", el.text or ""), f"untranslated {el.text!r}"


SHEET_CASES = [  # (tire, soil): (state towed, state at 100 % slip)
    (("10.00-20-10PR-FG", "sandy-loam-w6.9"), ("rigid", "rigid")),
    (("14.00-24-10PR-FG", "sandy-loam-w6.9"), ("elastic", "elastic")),
    (("14.00-24-12PR-Y67A", "volcanic-clay-w101.7"), ("firm", "firm")),
    (("10.00-20-10PR-FG", "volcanic-clay-w75.5"), ("immobilised", "rigid")),
    (("10.00-20-10PR-FG", "volcanic-clay-w115.5"), ("immobilised", "immobilised")),
]


def sheet_math(markdown: str) -> tuple[str, list[str]]:
    """Convert the math of *markdown*, checking each equation; return what convert gives."""
    out, found = render.math_to_placeholders(markdown)
    assert "$" not in out, [line for line in out.splitlines() if "$" in line][:3]
    displays = re.findall(r"\$\$(.+?)\$\$", markdown, flags=re.S)
    n_block = sum('display="block"' in m for m in found)
    assert n_block == len(displays)
    for markup in found:
        check_mathml(markup, 'display="block"' in markup)
    return out, found


@pytest.mark.parametrize("case, states", SHEET_CASES, ids=lambda v: "-".join(v))
def test_every_equation_of_a_calculation_sheet_converts(case, states):
    from terra.reports import design, sheet

    d = design.design(design.build_case(tire=case[0], soil=case[1]))
    assert (d.towed.state, d.spinning.state) == states
    markdown = sheet.calculation_sheet(d)
    _, found = sheet_math(markdown)
    assert len(found) >= 5

    # and through the exporter, as a displayed Markdown output of a report
    nb = nbformat.v4.new_notebook()
    cell = nbformat.v4.new_code_cell("calculation_sheet(d)")
    cell.outputs = [nbformat.v4.new_output("display_data", data={"text/markdown": markdown})]
    nb.cells.append(cell)
    page = render.render_html(nb, "sheet")
    assert len(re.findall(r"<math\b", page)) == len(found)
    assert "TERRAMATH" not in page and "$$" not in page and "<script" not in page.lower()


def test_every_bundled_case_calculation_sheet_converts():
    """All 104 Table 1 × Table 2 cases: every equation of every sheet is valid MathML."""
    from terra.io import paper
    from terra.reports import design, sheet

    states, n = set(), 0
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            d = design.design(design.build_case(tire=tire, soil=soil))
            states.add((d.towed.state, d.spinning.state))
            n += len(sheet_math(sheet.calculation_sheet(d))[1])
    assert states == {s for _, s in SHEET_CASES}
    assert n > 1000


# --- HTML -----------------------------------------------------------------------------


class Images(HTMLParser):
    def __init__(self):
        super().__init__()
        self.images = []

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            self.images.append(dict(attrs))


def figure_png() -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from terra.reports import plots

    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    png = plots.compact_png(fig)
    plt.close(fig)
    return png


def small_notebook() -> nbformat.NotebookNode:
    nb = nbformat.v4.new_notebook()
    nb.metadata["terra"] = {"title": "Tire & rut", "subtitle": "on sandy loam",
                            "version": "1.2.3", "date": "2024-01-02"}
    nb.cells.append(nbformat.v4.new_markdown_cell(
        "# Small report\n\nRut depth $z_0 = r (1 - \\cos\\theta_0)$, and\n\n"
        "$$\\frac{a}{b}$$\n\n| quantity | value |\n|---|---|\n| $x^2$ | 3 |\n\n"
        "It costs \\$5; the code `$y$` stays."))
    png = base64.b64encode(figure_png()).decode()
    cell = nbformat.v4.new_code_cell("SECRET_CODE_MARKER()")
    cell.outputs = [
        nbformat.v4.new_output("display_data", data={"image/png": png},
                               metadata={"image/png": {"alt": 'Rut "depth" <z> & more'}}),
        nbformat.v4.new_output("display_data", data={"image/png": png}),
        nbformat.v4.new_output("display_data", data={"text/markdown": r"Output $\theta_0$"}),
    ]
    nb.cells.append(cell)
    return nb


def test_small_notebook_renders_mathml_and_alt_text_without_script():
    page = render.render_html(small_notebook(), "small")
    assert "<script" not in page.lower() and "SECRET_CODE_MARKER" not in page
    assert "<title>Tire &amp; rut — on sandy loam</title>" in page
    maths = re.findall(r"<math\b.*?</math>", page, flags=re.S)
    assert len(maths) == 4  # z_0 = ..., a/b, x^2 in the table, θ0 in the Markdown output
    assert sum('display="block"' in m for m in maths) == 1
    for m in maths:
        ET.fromstring(m)
    assert re.search(r"<td><math\b[^>]*>.*?<msup>", page, flags=re.S)  # math in the table
    assert "<th>quantity</th>" in page
    assert "It costs $5; the code <code>$y$</code> stays." in page
    parser = Images()
    parser.feed(page)
    assert [img["alt"] for img in parser.images] == ['Rut "depth" <z> & more',
                                                     "Figure (no description given)"]
    assert all(img["src"].startswith("data:image/png;base64,") for img in parser.images)
    assert len(page.encode()) < 20_000, len(page.encode())  # CSS + 2 small figures


def test_show_displays_a_palette_png_with_alt_text(monkeypatch):
    import IPython.display
    from PIL import Image

    from terra.reports import design, plots

    shown = []
    monkeypatch.setattr(IPython.display, "display", lambda *objs, **kw: shown.extend(objs))
    d = design.design(design.build_case(tire="10.00-20-10PR-FG", soil="sandy-loam-w6.9"))
    plots.show_or_explain(plots.tire_in_rut, d)
    (image,) = shown
    assert image.metadata == {"alt": plots.alt_text(plots.tire_in_rut, d),
                              "print_width": plots.PRINT_WIDTHS["tire_in_rut"]}
    assert "rut depth z′0 = 13.4 cm" in image.metadata["alt"]
    png = Image.open(io.BytesIO(image.data))
    assert png.format == "PNG" and png.mode == "P"
    assert len(png.getcolors(maxcolors=256)) <= plots.PNG_COLOURS
    import matplotlib.pyplot as plt

    assert plt.get_fignums() == []  # closed after display


# --- PDF through Chromium ---------------------------------------------------------------

PRINT_LIMIT = 90.0  # [s] for one print, browser start included
HUNG_LIMIT = 120.0  # [s] after LOAD_TIMEOUT, for a stopped browser to be given up


def bounded(fn, *args, seconds=PRINT_LIMIT):
    """Call fn(*args) in a thread; fail (and kill the browser) if it takes over *seconds*."""
    box = {}

    def run():
        try:
            box["value"] = fn(*args)
        except BaseException as exc:  # noqa: BLE001 - handed back to the test
            box["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(seconds)
    if thread.is_alive():
        if chromium._BROWSER is not None:
            chromium._BROWSER._proc.kill()  # unblocks the reader
        thread.join(10)
        pytest.fail(f"{getattr(fn, '__name__', fn)} still running after {seconds} s")
    if "error" in box:
        raise box["error"]
    return box["value"]


THREE_PAGES = ("<!doctype html><html><head><meta charset='utf-8'></head><body>"
               "<div style='break-after: page'>Body of page one</div>"
               "<div style='break-after: page'>Body of page two</div>"
               "<div>Body of page three</div></body></html>")
HEADER = "<div style='font-size: 8pt; margin: 0 15mm'>Running header Ω</div>"
FOOTER = ("<div style='font-size: 8pt; margin: 0 15mm'><span class='pageNumber'></span> / "
          "<span class='totalPages'></span></div>")


def pdf_pages(pdf: bytes, tmp_path: Path) -> tuple[int, list[str]]:
    path = tmp_path / f"out-{time.monotonic_ns()}.pdf"
    path.write_bytes(pdf)
    info = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True, check=True,
                          timeout=60).stdout
    text = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True,
                          text=True, check=True, timeout=60).stdout
    pages = int(re.search(r"^Pages:\s+(\d+)", info, flags=re.M)[1])
    return pages, [p for p in text.split("\f") if p.strip()]


@needs_chromium
@needs_poppler
@pytest.mark.slow
@pytest.mark.browser
def test_print_pdf_pages_header_and_page_numbers(tmp_path):
    pdf = bounded(chromium.print_pdf, THREE_PAGES, HEADER, FOOTER)
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    n, pages = pdf_pages(pdf, tmp_path)
    assert n == 3 and len(pages) == 3
    for i, (text, body) in enumerate(zip(pages, ("one", "two", "three")), start=1):
        assert "Running header Ω" in text and f"Body of page {body}" in text
        # pdftotext drops the narrow spaces of the 8 pt footer: "1/3" for "1 / 3"
        assert re.search(rf"\b{i}\s*/\s*3\b", text), text


@needs_chromium
@needs_poppler
@pytest.mark.slow
@pytest.mark.browser
def test_render_pdf_carries_title_version_date_and_math(tmp_path):
    pdf = bounded(render.render_pdf, small_notebook(), "small")
    n, pages = pdf_pages(pdf, tmp_path)
    assert n == len(pages) >= 1  # figures take the full text width: two pages here
    for i, page in enumerate(pages, start=1):  # the running header and footer
        for shown in ("Tire & rut", "on sandy loam", "terra 1.2.3", "2024-01-02"):
            assert shown in page, (i, shown)
        assert re.search(rf"\b{i}\s*/\s*{n}\b", page), page
    text = "\n".join(pages)
    assert "Rut depth" in text and "It costs $5" in text and "Output" in text
    assert "$$" not in text and "\\frac" not in text and "\\cos" not in text
    assert "\N{MATHEMATICAL ITALIC SMALL Z}" in text  # z_0 typeset as math, not as TeX
    path = tmp_path / "small.pdf"
    path.write_bytes(pdf)
    images = subprocess.run(["pdfimages", "-list", str(path)], capture_output=True, text=True,
                            check=True, timeout=60).stdout.splitlines()[2:]
    assert len(images) >= 2


@needs_chromium
@pytest.mark.slow
@pytest.mark.browser
def test_successive_prints_reuse_one_browser(monkeypatch):
    bounded(chromium.print_pdf, THREE_PAGES)
    first = chromium.browser()
    pid = first._proc.pid
    started = []  # no browser start per print
    monkeypatch.setattr(chromium.Browser, "__init__",
                        lambda self, *a, **kw: started.append(a) or pytest.fail("a new browser"))
    for _ in range(2):
        assert bounded(chromium.print_pdf, THREE_PAGES).startswith(b"%PDF")
    assert chromium.browser() is first and first._proc.pid == pid and first.alive
    assert started == []


@needs_chromium
@pytest.mark.slow
@pytest.mark.browser
def test_dead_browser_is_replaced(tmp_path):
    bounded(chromium.print_pdf, THREE_PAGES)
    old = chromium.browser()
    os.kill(old._proc.pid, signal.SIGKILL)
    old._proc.wait(timeout=10)
    assert bounded(chromium.print_pdf, THREE_PAGES).startswith(b"%PDF")
    new = chromium.browser()
    assert new is not old and new.alive and new._proc.pid != old._proc.pid


@needs_chromium
@pytest.mark.slow
@pytest.mark.browser
def test_print_right_after_the_browser_was_killed_succeeds():
    """A Chromium killed between two prints: the next print_pdf starts a new one.

    Nothing waits for the kill to take effect: the print must not hand the job to the
    dying browser (its process is not reapable for some milliseconds after SIGKILL).
    """
    bounded(chromium.print_pdf, THREE_PAGES)
    old = chromium.browser()
    os.kill(old._proc.pid, signal.SIGKILL)
    try:
        pdf = bounded(chromium.print_pdf, THREE_PAGES)
    finally:
        old._proc.wait(timeout=10)
    assert pdf.startswith(b"%PDF") and chromium.browser() is not old


@needs_chromium
@pytest.mark.slow
@pytest.mark.browser
def test_hung_browser_is_replaced_after_the_timeout(monkeypatch):
    """A browser that stops answering is given up after LOAD_TIMEOUT, killed, and the
    print is done by a new one: not blocked for ever."""
    bounded(chromium.print_pdf, THREE_PAGES)
    b = chromium.browser()
    monkeypatch.setattr(chromium, "LOAD_TIMEOUT", 3.0)
    os.kill(b._proc.pid, signal.SIGSTOP)
    box = {}

    def run():
        try:
            box["pdf"] = chromium.print_pdf(THREE_PAGES)
        except Exception as exc:  # noqa: BLE001
            box["error"] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(3.0 + HUNG_LIMIT)  # a bound on blocking for ever, not a speed
    hung = thread.is_alive()
    if hung:
        os.kill(b._proc.pid, signal.SIGKILL)  # unblock the reader before failing
        thread.join(10)
    assert not hung, (f"print_pdf still blocked {HUNG_LIMIT:g} s after LOAD_TIMEOUT on a "
                      "stopped browser")
    assert box.get("pdf", b"").startswith(b"%PDF"), box
    assert b._proc.poll() is not None, "the hung browser was left running"
    assert chromium.browser() is not b


# --- forked kernels -------------------------------------------------------------------


def write_notebook(path: Path, parameters: str, *cells: str) -> Path:
    nb = nbformat.v4.new_notebook()
    nb.metadata.update(KERNEL_METADATA)
    nb.cells = [nbformat.v4.new_code_cell(parameters, metadata={"tags": ["parameters"]})]
    nb.cells += [nbformat.v4.new_code_cell(textwrap.dedent(c)) for c in cells]
    nbformat.write(nb, path)
    return path


def stream_text(ipynb: Path) -> str:
    nb = nbformat.read(ipynb, as_version=4)
    return "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.outputs if o.output_type == "stream")


PROBE_CELLS = (
    """\
    import sys, os
    print("probe", "preloaded" if "terra.reports.design" in sys.modules else "fresh",
          os.getpid(), os.getppid())
    """,
    """\
    import terra.reports.design as D
    print("marker", hasattr(D, "_test_marker"))
    D._test_marker = 1
    """,
    """\
    from ipykernel.kernelapp import IPKernelApp
    print("env", os.environ.get("TERRA_BATCH"), os.getcwd())
    print("connection", IPKernelApp.instance().connection_file)
    """,
    """\
    import matplotlib.pyplot as plt  # plain pyplot, no %matplotlib magic
    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1])
    plt.show()
    """,
)


def kernel_dirs(root: Path) -> list[str]:
    return sorted(p.name for p in root.glob("terra-kernel-*"))


@pytest.fixture(scope="module")
def forked(tmp_path_factory):
    """Two tiny reports built by one worker, with and without preloaded modules.

    $TMPDIR points at a private folder, so that the kernels' folders are seen there and
    the builds of other test runs on this machine do not interfere.
    """
    base = tmp_path_factory.mktemp("forked")
    tmp = short_tmpdir(base)
    notebook = write_notebook(base / "probe.ipynb", "label = 'x'", *PROBE_CELLS)
    jobs = [Job(f"r{i}", notebook, {"label": f"r{i}"}, f"Report {i}") for i in range(2)]
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("TMPDIR", str(tmp))
        mp.setattr(tempfile, "tempdir", None)
        warm = ("json", "terra.reports.design", "terra.reports.build:warm_up")
        for name, preload in (("preload", warm), ("plain", ())):
            result = build(jobs, base / name, n_jobs=1, pdf=False, preload=preload,
                           progress=False, index=None)
            assert [j.status for j in result.jobs] == ["built", "built"], \
                [j.reason for j in result.jobs]
            out[name] = [stream_text(j.ipynb) for j in result.jobs]
            out[f"{name}-notebooks"] = [nbformat.read(j.ipynb, as_version=4)
                                        for j in result.jobs]
    out["tmp"], out["notebook"] = tmp, notebook
    return out


def probe(text: str) -> tuple[str, int, int]:
    _, state, pid, ppid = re.search(r"^probe (\w+) (\d+) (\d+)$", text, flags=re.M)[0].split()
    return state, int(pid), int(ppid)


@pytest.mark.slow
def test_preloaded_modules_reach_the_forked_kernel(forked):
    (s1, pid1, worker1), (s2, pid2, worker2) = map(probe, forked["preload"])
    assert s1 == s2 == "preloaded"
    assert pid1 != pid2                      # one process per report ...
    assert worker1 == worker2 != os.getpid()  # ... both forked by the one worker
    assert pid1 != worker1 and pid2 != worker2


@pytest.mark.slow
def test_without_preload_the_module_is_imported_fresh(forked):
    (s1, pid1, _), (s2, pid2, _) = map(probe, forked["plain"])
    assert s1 == s2 == "fresh" and pid1 != pid2


@pytest.mark.slow
def test_module_state_does_not_leak_to_the_next_report(forked):
    for name in ("preload", "plain"):
        first, second = forked[name]
        assert probe(first)[2] == probe(second)[2]  # same worker ran both
        assert "marker False" in first and "marker False" in second, name


@pytest.mark.slow
def test_forked_kernel_environment(forked):
    for text in forked["preload"] + forked["plain"]:
        assert f"env 1 {forked['notebook'].parent}" in text


@pytest.mark.slow
def test_forked_kernel_shows_pyplot_figures(forked):
    """plt.show() in a kernel gives a PNG (a launched kernel does, inline backend)."""
    for name in ("preload", "plain"):
        for nb in forked[f"{name}-notebooks"]:
            outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
                       if o.output_type == "display_data"]
            kinds = [sorted(o.data) for o in outputs]
            assert ["image/png", "text/plain"] in kinds, (name, kinds)


@pytest.mark.slow
def test_kernels_leave_no_folder_in_tmpdir(forked):
    tmp = forked["tmp"]
    for text in forked["preload"] + forked["plain"]:
        connection = Path(re.search(r"^connection (.+)$", text, flags=re.M)[1])
        assert connection.parent.parent == tmp   # the kernels did live in this $TMPDIR
        assert re.fullmatch(r"terra-kernel-\d+-.+", connection.parent.name)
    assert kernel_dirs(tmp) == []


@pytest.mark.slow
def test_forked_kernels_print_nothing_on_the_build_output(tmp_path, capfd, monkeypatch):
    """A launched kernel is silent; a forked one must not print ipykernel's console banner
    ("NOTE: When using the `ipython kernel` entry point, Ctrl-C will not work ...")."""
    monkeypatch.setenv("TMPDIR", str(short_tmpdir(tmp_path)))
    notebook = write_notebook(tmp_path / "quiet.ipynb", "label = 'x'", "print('in the report')")
    capfd.readouterr()
    result = build([Job("quiet", notebook, {}, "Quiet")], tmp_path / "out", n_jobs=1,
                   pdf=False, preload=("json",), progress=False, index=None)
    assert result.jobs[0].status == "built"
    captured = capfd.readouterr()
    for stream in (captured.out, captured.err):
        assert "Ctrl-C will not work" not in stream and "--existing" not in stream, stream


BUILD_SCRIPT = """\
import sys
from pathlib import Path
from terra.batch import Job, build

if __name__ == "__main__":
    notebook, out, pidfile = sys.argv[1:4]
    build([Job("slow", Path(notebook), {{"pidfile": pidfile}}, "Slow")], Path(out), n_jobs=1,
          pdf=False, preload={preload!r}, progress=False, index=None)
"""


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
@pytest.mark.slow
def test_kernel_dies_with_its_worker(tmp_path):
    """A worker killed mid-report (OOM, kill -9) must not leave its kernel running.

    A kernel launched by jupyter_client watches its parent (JPY_PARENT_PID ->
    ipykernel's ParentPollerUnix) and exits within a second or so; a forked one must too.
    """
    pidfile = tmp_path / "pids.txt"
    notebook = write_notebook(tmp_path / "slow.ipynb", "pidfile = ''", """\
        import os, time, pathlib
        p = pathlib.Path(pidfile)
        p.with_suffix(".tmp").write_text(f"{os.getpid()} {os.getppid()}")
        p.with_suffix(".tmp").replace(p)
        time.sleep(120)
        """)
    script = tmp_path / "run_build.py"
    script.write_text(BUILD_SCRIPT.format(preload=("json",)))
    env = dict(os.environ, TMPDIR=str(short_tmpdir(tmp_path)))
    proc = subprocess.Popen([sys.executable, str(script), str(notebook), str(tmp_path / "out"),
                             str(pidfile)], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kernel = None
    try:
        wait_until(pidfile.exists, 120, "the report to start", proc)
        kernel, worker = map(int, pidfile.read_text().split())
        assert worker != proc.pid and process_alive(kernel)
        os.kill(worker, signal.SIGKILL)
        wait_until(lambda: not process_alive(kernel), 60,
                   f"kernel {kernel} to end after its worker {worker} was killed")
    finally:
        if kernel and process_alive(kernel):
            os.kill(kernel, signal.SIGKILL)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            kill_session(proc)


# --- forking changes no result ------------------------------------------------------------


def code_outputs(nb) -> list[list[dict]]:
    return [c.outputs for c in nb.cells if c.cell_type == "code"]


def assert_same_outputs(a, b, what: str) -> None:
    """Every output of *a* and *b* equal: texts, Markdown, HTML, PNG bytes, metadata."""
    oa, ob = code_outputs(a), code_outputs(b)
    assert len(oa) == len(ob)
    kinds = set()
    for i, (ca, cb) in enumerate(zip(oa, ob)):
        assert len(ca) == len(cb), f"{what}: code cell {i}: {len(ca)} vs {len(cb)} outputs"
        for x, y in zip(ca, cb):
            assert x.output_type == y.output_type, f"{what}: cell {i}"
            if "text" in x:
                assert x.text == y.text, f"{what}: cell {i} {x.get('name')}"
            for mime in set(x.get("data", {})) | set(y.get("data", {})):
                kinds.add(mime)
                vx, vy = x.get("data", {}).get(mime), y.get("data", {}).get(mime)
                if mime == "image/png":  # compare the decoded bytes
                    vx, vy = base64.b64decode(vx or ""), base64.b64decode(vy or "")
                assert vx == vy, f"{what}: cell {i} {mime} differs"
            assert x.get("metadata") == y.get("metadata"), f"{what}: cell {i} metadata"
    assert {"text/plain", "text/markdown", "text/html", "image/png"} <= kinds, kinds


@pytest.mark.slow
def test_forking_changes_no_result(tmp_path, monkeypatch):
    """One real design report: forked with PRELOAD, and launched (no fork). (Forked with no
    preload lies between the two: equal ends leave it nothing to differ by.)"""
    import papermill

    from terra.batch.kernel import IsolatedKernelManager
    from terra.reports.build import PRELOAD, default_jobs

    monkeypatch.setenv("TMPDIR", str(short_tmpdir(tmp_path)))
    monkeypatch.setattr(tempfile, "tempdir", None)
    job = default_jobs()[0]
    executed = {}
    result = build([job], tmp_path / "preload", n_jobs=1, pdf=False, preload=PRELOAD,
                   progress=False, index=None)
    assert result.jobs[0].status == "built", result.jobs[0].reason
    executed["preload"] = nbformat.read(result.jobs[0].ipynb, as_version=4)

    # the reference: a kernel started the ordinary way, by jupyter_client, in this process
    monkeypatch.setattr(IsolatedKernelManager, "fork_kernels", False)
    launched = tmp_path / "launched.ipynb"
    papermill.execute_notebook(str(job.notebook), str(launched), parameters=job.parameters,
                               kernel_name="python3", cwd=str(Path(job.notebook).parent),
                               progress_bar=False, kernel_manager_class=IsolatedKernelManager)
    executed["launched"] = nbformat.read(launched, as_version=4)

    assert_same_outputs(executed["preload"], executed["launched"], "forked vs launched")
    pngs = [o for c in code_outputs(executed["preload"]) for o in c
            if "image/png" in o.get("data", {})]
    assert len(pngs) >= 6
    assert kernel_dirs(short_tmpdir(tmp_path)) == []
