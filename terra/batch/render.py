r"""Render executed notebooks to self-contained HTML, and print that HTML to PDF.

One template (``templates/terra_html``) serves both: code inputs and prompts hidden,
cells tagged ``remove-cell`` (and papermill's parameter cells) removed, a title block
from ``nb.metadata["terra"]``, and one stylesheet with print rules. The PDF is the same
page printed by headless Chromium (``terra.batch.chromium``), with a running header and
page numbers, so the two formats cannot drift apart.

The HTML needs no script and no network: math is converted to MathML at build time
(latex2mathml), CSS is inlined, figures are data URIs with alt text.

nbconvert is imported lazily so that importing this module stays cheap.

A one-cell notebook with math comes out as one HTML page with MathML and no script:

>>> import nbformat
>>> nb = nbformat.v4.new_notebook()
>>> nb.cells.append(nbformat.v4.new_markdown_cell(r"Rut depth $z_0 = r (1 - \cos\theta_0)$"))
>>> page = render_html(nb, "demo")
>>> "<title>demo</title>" in page, "Rut depth" in page, "<math" in page, "<script" in page
(True, True, True, False)
"""

from __future__ import annotations

import copy
import functools
import html as _html
import re
from pathlib import Path

from ..resources import templates_dir
from .chromium import ChromiumError, find_chromium, print_pdf
from .notebook import SUMMARY_MIME

TEMPLATES_DIR = templates_dir()
"""Default folder of the nbconvert templates (``templates/``, installed as terra.templates)."""

HTML_TEMPLATE = "terra_html"
REMOVE_CELL_TAGS = ("remove-cell", "parameters", "injected-parameters")


def pdf_missing_packages() -> tuple[str, ...]:
    """Return the Debian packages to install for PDF output (empty when all present)."""
    return () if find_chromium() else ("chromium",)


def pdf_available() -> bool:
    """True when a Chromium to print the PDFs with is installed."""
    return not pdf_missing_packages()


def pdf_unavailable_message() -> str:
    """One-line explanation of why PDF output is off and how to turn it on."""
    pkgs = " ".join(pdf_missing_packages())
    return (f"PDF output disabled (Chromium not found): apt-get install --no-install-recommends "
            f"{pkgs}, or set TERRA_CHROMIUM to a Chrome/Chromium executable")


# --- notebook preparation -------------------------------------------------------------


def _strip_summary(nb):
    """Return a copy of *nb* without summary outputs (they have no visible form)."""
    nb = copy.deepcopy(nb)
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        cell.outputs = [o for o in cell.get("outputs", [])
                        if set(o.get("data", {})) - {SUMMARY_MIME} or "data" not in o]
    return nb


# Math spans of markdown: $$display$$ first, then $inline$ (not \$, not "$ 5").
_MATH_SPAN = re.compile(r"\$\$(.+?)\$\$|(?<![\\$])\$(?=\S)([^$\n]+?)(?<=\S)\$(?!\d)", re.S)
_CODE_SPAN = re.compile(r"(```.*?```|`[^`\n]*`)", re.S)
_PLACEHOLDER = "TERRAMATH{}X"


@functools.lru_cache(maxsize=4096)
def mathml(tex: str, display: bool = False) -> str:
    """MathML for the TeX *tex* (latex2mathml); raises ValueError naming the TeX."""
    from latex2mathml.converter import convert

    try:
        return convert(tex.strip(), display="block" if display else "inline")
    except Exception as exc:  # noqa: BLE001 - the converter raises several types
        raise ValueError(f"cannot convert the math {tex!r} to MathML: {exc}") from None


def math_to_placeholders(source: str) -> tuple[str, list[str]]:
    """Replace the math of markdown *source* by placeholders; return it and the MathML."""
    found: list[str] = []

    def swap(match: re.Match) -> str:
        display = match[1] is not None
        found.append(mathml(match[1] if display else match[2], display))
        return _PLACEHOLDER.format(len(found) - 1)

    parts = _CODE_SPAN.split(source)  # odd items are code: left as they are
    return "".join(p if i % 2 else _MATH_SPAN.sub(swap, p) for i, p in enumerate(parts)), found


def restore_math(page: str, found: list[str]) -> str:
    for i, markup in enumerate(found):  # the closing X keeps TERRAMATH1X out of TERRAMATH11X
        page = page.replace(_PLACEHOLDER.format(i), markup)
    return page


# --- HTML ---------------------------------------------------------------------------


def _report_config():
    """nbconvert settings of the report exporter: inputs, prompts and tagged cells hidden."""
    from traitlets.config import Config

    c = Config()
    c.TagRemovePreprocessor.enabled = True
    c.TagRemovePreprocessor.remove_cell_tags = set(REMOVE_CELL_TAGS)
    c.TemplateExporter.exclude_input = True
    c.TemplateExporter.exclude_input_prompt = True
    c.TemplateExporter.exclude_output_prompt = True
    return c


@functools.lru_cache(maxsize=4)
def _html_exporter(template_dir: Path):
    from jinja2 import pass_context
    from nbconvert import HTMLExporter

    class ReportExporter(HTMLExporter):
        """nbconvert's HTML exporter with markdown math as MathML instead of MathJax."""

        @pass_context
        def markdown2html(self, context, source):
            source, found = math_to_placeholders(source)
            return restore_math(super().markdown2html(context, source), found)

    return ReportExporter(config=_report_config(), template_name=HTML_TEMPLATE,
                          extra_template_basedirs=[str(template_dir)])


def render_html(nb, name: str = "report", template_dir: Path = TEMPLATES_DIR) -> str:
    """Return the self-contained HTML of the executed notebook *nb*.

    Parameters
    ----------
    nb : nbformat.NotebookNode
        Executed notebook; ``nb.metadata["terra"]`` (title, subtitle, version, date)
        feeds the title block.
    name : str
        Fallback title when the notebook has no ``metadata.title``.
    template_dir : Path
        Folder holding the ``terra_html`` template.
    """
    nb = _strip_summary(nb)
    body, _ = _html_exporter(template_dir).from_notebook_node(
        nb, resources={"metadata": {"name": name}})
    return body


# --- PDF ----------------------------------------------------------------------------

_RUNNING = ('<div style="font: 7.5pt \'DejaVu Sans\', sans-serif; color: #5d6b7a; width: 100%; '
            'margin: 0 15mm; display: flex; justify-content: space-between;">{}</div>')


class PdfRenderError(RuntimeError):
    """Chromium could not print the report; the message says why."""


#: Values of the CSS variable ``--print-fit`` tried in turn while a PDF is over its page
#: budget. The page's print rules may tighten their layout by it (the report template
#: narrows its figures); 1 is the page as designed, printed without the variable.
PRINT_FIT = (1.0, 0.9, 0.8)

_PAGE_OBJECT = re.compile(rb"/Type\s*/Page(?![A-Za-z])")


def pdf_pages(pdf: bytes | None) -> int | None:
    """How many pages the PDF *pdf* has: its page objects, which Chromium writes in the
    clear; None for no PDF, or one that hides them (in compressed object streams).

    >>> pdf_pages(b"<</Type /Pages /Count 2 /Kids [3 0 R 4 0 R]>> <</Type /Page>> "
    ...           b"<</Type/Page /Parent 2 0 R>>")
    2
    >>> pdf_pages(b"%PDF-1.7 (object streams only)") is None
    True
    """
    return (len(_PAGE_OBJECT.findall(pdf)) or None) if pdf else None


def _with_fit(page: str, fit: float) -> str:
    """*page* with ``--print-fit: fit`` set on its root element."""
    style = f"<style>:root {{ --print-fit: {fit:g}; }}</style>"
    head, sep, rest = page.partition("</head>")
    return f"{head}{style}{sep}{rest}" if sep else style + page


def _running_texts(nb) -> tuple[str, str]:
    t = nb.metadata.get("terra", {})
    esc = _html.escape
    title = esc(t.get("title") or nb.metadata.get("title", ""))
    header = _RUNNING.format(f"<span>{title}</span><span>{esc(t.get('subtitle', ''))}</span>")
    version = f"terra {esc(t['version'])}" if t.get("version") else ""
    footer = _RUNNING.format(f"<span>{version}</span><span><span class=\"pageNumber\"></span> / "
                             f"<span class=\"totalPages\"></span></span>"
                             f"<span>{esc(t.get('date', ''))}</span>")
    return header, footer


def render_pdf(nb, name: str = "report", template_dir: Path = TEMPLATES_DIR,
               html: str | None = None, page_budget: int | None = None) -> bytes:
    """Return the PDF bytes of the executed notebook *nb*: its HTML printed by Chromium.

    Pass *html* when it has been rendered already (``render_html``), to render it once.
    With a *page_budget*, a PDF over it is printed again at each tighter ``PRINT_FIT``
    until one is within it; when none is, the one with the fewest pages is returned
    (the build names it: see ``JobResult.over_budget``).

    Raises
    ------
    PdfRenderError
        When Chromium is missing or fails on the page.
    """
    page = html if html is not None else render_html(nb, name, template_dir)
    header, footer = _running_texts(nb)
    best = None
    try:
        for fit in PRINT_FIT if page_budget else PRINT_FIT[:1]:
            pdf = print_pdf(page if fit == 1 else _with_fit(page, fit), header, footer)
            pages = pdf_pages(pdf)
            if pages is None or not page_budget or pages <= page_budget:
                return pdf
            if best is None or pages < best[1]:
                best = pdf, pages
    except ChromiumError as exc:
        raise PdfRenderError(str(exc)) from exc
    return best[0]
