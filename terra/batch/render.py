r"""Render executed notebooks to self-contained HTML and to PDF (xelatex), in-process.

Both use the custom nbconvert templates in ``templates/`` (``terra_html``, ``terra_latex``):
code inputs and prompts hidden, cells tagged ``remove-cell`` (and papermill's parameter
cells) removed, a title block from ``nb.metadata["terra"]``, page numbers in the PDF.

The HTML needs no network: CSS is inlined, figures are data URIs, and math is typeset
by a vendored KaTeX (``templates/terra_html/static/katex``) inlined with its fonts.

nbconvert is imported lazily so that importing this module stays cheap.

A one-cell notebook with math comes out as one HTML page with KaTeX inlined:

>>> import nbformat
>>> nb = nbformat.v4.new_notebook()
>>> nb.cells.append(nbformat.v4.new_markdown_cell(r"Rut depth $z_0 = r (1 - \cos\theta_0)$"))
>>> page = render_html(nb, "demo")
>>> "<title>demo</title>" in page, "Rut depth" in page, "katex" in page
(True, True, True)
"""

from __future__ import annotations

import base64
import copy
import functools
import re
import shutil
import subprocess
from pathlib import Path

from ..resources import templates_dir
from .notebook import SUMMARY_MIME

TEMPLATES_DIR = templates_dir()
"""Default folder of the nbconvert templates (``templates/``, installed as terra.templates)."""

HTML_TEMPLATE = "terra_html"
LATEX_TEMPLATE = "terra_latex"
REMOVE_CELL_TAGS = ("remove-cell", "parameters", "injected-parameters")
LATEX_PASSES = 1  # no cross-references or page totals: one xelatex pass suffices

# Executables and LaTeX files the PDF path needs, with the Debian package providing each.
_PDF_EXECUTABLES = {"xelatex": "texlive-xetex", "pandoc": "pandoc"}
_PDF_TEX_FILES = {
    "adjustbox.sty": "texlive-latex-extra",
    "titling.sty": "texlive-latex-extra",
    "fancyhdr.sty": "texlive-latex-base",
    "booktabs.sty": "texlive-latex-recommended",
    "eurosym.sty": "texlive-fonts-recommended",
    "rsfs10.tfm": "texlive-fonts-recommended",
    "ulem.sty": "texlive-plain-generic",
    "soul.sty": "texlive-plain-generic",
    "DejaVuSerif.ttf": "fonts-dejavu-core",
}


@functools.lru_cache(maxsize=1)
def pdf_missing_packages() -> tuple[str, ...]:
    """Return the Debian packages to install for PDF output (empty when all present)."""
    missing = [pkg for exe, pkg in _PDF_EXECUTABLES.items() if shutil.which(exe) is None]
    kpsewhich = shutil.which("kpsewhich")
    if kpsewhich is None:
        missing += _PDF_TEX_FILES.values()
    else:
        found = subprocess.run([kpsewhich, *_PDF_TEX_FILES], capture_output=True, text=True)
        names = {Path(line).name for line in found.stdout.splitlines()}
        missing += [pkg for name, pkg in _PDF_TEX_FILES.items() if name not in names]
    return tuple(dict.fromkeys(missing))


def pdf_available() -> bool:
    """True when xelatex, pandoc and the LaTeX packages the template uses are installed.

    When False, ``pdf_missing_packages()`` lists the Debian packages to install.
    """
    return not pdf_missing_packages()


def pdf_unavailable_message() -> str:
    """One-line explanation of why PDF output is off and how to turn it on."""
    pkgs = " ".join(pdf_missing_packages())
    return f"PDF output disabled (missing tools): apt-get install --no-install-recommends {pkgs}"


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


_MATH = re.compile(r"\$|\\\(|\\\[|\\begin\{")


def _has_math(nb) -> bool:
    """True when a markdown cell or a LaTeX-only output may hold math for KaTeX."""
    for cell in nb.cells:
        if cell.cell_type == "markdown" and _MATH.search(cell.source):
            return True
        for out in cell.get("outputs", []):
            data = out.get("data", {})
            if "text/latex" in data and not {"text/html", "image/png", "image/svg+xml"} & set(data):
                return True
            if "text/markdown" in data and _MATH.search(data["text/markdown"]):
                return True
    return False


# --- HTML ---------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def katex_head(template_dir: Path = TEMPLATES_DIR) -> str:
    """Return ``<style>``/``<script>`` tags inlining KaTeX, its fonts and auto-render."""
    root = template_dir / HTML_TEMPLATE / "static" / "katex"

    def font_uri(match: re.Match) -> str:
        data = base64.b64encode((root / "fonts" / match[1]).read_bytes()).decode()
        return f'src:url(data:font/woff2;base64,{data}) format("woff2")'

    css = (root / "katex.min.css").read_text(encoding="utf-8")
    # Keep only the woff2 face of each font (every current browser reads it), inlined.
    css = re.sub(r'src:url\(fonts/([\w-]+\.woff2)\) format\("woff2"\)[^;}]*', font_uri, css)
    js = (root / "katex.min.js").read_text(encoding="utf-8")
    auto = (root / "auto-render.min.js").read_text(encoding="utf-8")
    start = (root.parent / "render-math.js").read_text(encoding="utf-8")
    for name, text in (("katex.min.js", js), ("auto-render.min.js", auto)):
        if "</script" in text.lower():
            raise ValueError(f"{name} contains '</script' and cannot be inlined")
    return (f"<style>{css}</style>\n<script>{js}</script>\n"
            f"<script>{auto}</script>\n<script>{start}</script>")


def _report_config():
    """nbconvert settings shared by both exporters: inputs, prompts and tagged cells hidden."""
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
    from nbconvert import HTMLExporter

    return HTMLExporter(config=_report_config(), template_name=HTML_TEMPLATE,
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
    resources = {
        "metadata": {"name": name},
        "terra_math_head": katex_head(template_dir) if _has_math(nb) else "",
    }
    body, _ = _html_exporter(template_dir).from_notebook_node(nb, resources=resources)
    return body


# --- PDF ----------------------------------------------------------------------------


@functools.lru_cache(maxsize=4)
def _pdf_exporter(template_dir: Path):
    from nbconvert import PDFExporter

    c = _report_config()
    c.PDFExporter.latex_count = LATEX_PASSES
    c.PDFExporter.verbose = False
    return PDFExporter(config=c, template_name=LATEX_TEMPLATE,
                       extra_template_basedirs=[str(template_dir)])


class PdfRenderError(RuntimeError):
    """xelatex failed; the message holds LaTeX's first error line."""


def render_pdf(nb, name: str = "report", template_dir: Path = TEMPLATES_DIR) -> bytes:
    """Return the PDF bytes of the executed notebook *nb* (xelatex, one pass).

    Raises
    ------
    PdfRenderError
        With the first ``!`` error line of the LaTeX log.
    """
    from nbconvert.exporters.pdf import LatexFailed

    nb = _strip_summary(nb)
    try:
        body, _ = _pdf_exporter(template_dir).from_notebook_node(
            nb, resources={"metadata": {"name": name}})
    except LatexFailed as exc:
        lines = [ln for ln in str(exc.output).splitlines() if ln.startswith("!")]
        raise PdfRenderError(f"xelatex failed: {lines[0] if lines else 'see LaTeX log'}") from exc
    return body
