"""``index.html``: an overview matrix of a build, then a sortable table of all reports.

The page is self-contained (the CSS and the one script that sorts the table are inlined
from ``templates/terra_index``); the overview needs no script at all: the figure shown
in its cells is chosen with radio buttons and CSS. What the overview shows (its row and
column fields, figures and categories) is the caller's ``MatrixSpec``; without one the
page is the table alone. A subtitle made by ``case_subtitle`` carries a case label,
shown in the cells and in the table:

>>> case_subtitle("sandy loam, w = 6.9 %", "wet run")
'sandy loam, w = 6.9 % · case wet run'
>>> split_case(_), split_case("sandy loam, w = 6.9 %")
(('sandy loam, w = 6.9 %', 'wet run'), ('sandy loam, w = 6.9 %', ''))

The table has one row per report; ``columns`` choose the summary fields shown:

>>> import tempfile
>>> from terra.batch import BuildResult, JobResult
>>> jobs = [JobResult("a", "Tire A", "soil 1", "built", summary={"pull_kN": 10.34})]
>>> with tempfile.TemporaryDirectory() as tmp:
...     page = write_index(BuildResult(Path(tmp), jobs, pdf=False), Path(tmp),
...                        columns=[("pull_kN", "Pull [kN]", ".1f")], title="Tires")
...     text = page.read_text(encoding="utf-8")
>>> page.name, "<h1>Tires</h1>" in text
('index.html', True)
>>> '<td class="num" data-sort="10.34">10.3</td>' in text
True
>>> 'class="matrix' in text      # no MatrixSpec: no overview
False
"""

from __future__ import annotations

import functools
import html
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import NamedTuple

from ..files import atomic_write
from ..resources import templates_dir
from .jobs import over_budget_words
from .summary import summary_fields

#: Between a subtitle's column part and its case label (see ``case_subtitle``).
CASE_MARK = " · case "


def case_subtitle(where: str, case: str) -> str:
    """A job subtitle naming the matrix column *where* and the case label *case*."""
    return f"{where}{CASE_MARK}{case}" if case else where


def split_case(subtitle: str) -> tuple[str, str]:
    """(column part, case label) of a subtitle; the label is "" when there is none."""
    where, mark, case = (subtitle or "").rpartition(CASE_MARK)
    return (where, case) if mark else (subtitle or "", "")


class Column(NamedTuple):
    """A table column: a summary field, a compact header and how to show its values.

    ``title`` is the full description (on hover). ``regime`` names the condition the
    value belongs to when it is not the base one (a key of ``MatrixSpec.regimes``); in a
    row whose category is the stuck one such values are labelled with it.
    """

    field: str
    label: str
    spec: str | None = None
    title: str = ""
    regime: str = ""


class Figure(NamedTuple):
    """A figure the overview can show in its cells."""

    field: str
    name: str        # "Peak force"
    symbol: str      # "F"
    unit: str        # "kN"; "" for none
    spec: str        # format spec, e.g. ".1f"
    regime: str = ""  # "" the base regime; else a key of MatrixSpec.regimes
    #: The value holds in every category, the stuck one included (a limit, say, rather
    #: than a result of that state): shown wherever it is given.
    every_category: bool = False

    @property
    def label(self) -> str:
        at = f" at {self.regime}" if self.regime else ""
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.name} {self.symbol}{at}{unit}"


class Category(NamedTuple):
    """A value of the summaries' category field (e.g. a state): how its cells look.

    ``hatch``, a second colour, stripes the cells in both colours (the stuck category).
    """

    name: str        # also a CSS class and variable name: letters, digits, "-" or "_"
    colour: str      # CSS colour of its cells, chips and legend swatch
    meaning: str = ""  # the legend's hover text
    hatch: str = ""


@dataclass(frozen=True)
class MatrixSpec:
    """What the overview reads from the summaries: a matrix of two keys, figures and a
    category that colours each cell.

    Reports whose summary has the ``row`` or ``column`` field are placed in a grid: one
    row per job ``title``, one column per job ``subtitle`` (without its case label), both
    in order of first appearance. A cell with several reports lists each by its case
    label. A failed job has no summary; it goes into the grid, marked as failed, when its
    title or subtitle names a row or column of the grid, or its subtitle carries a case
    label.
    """

    row: str
    column: str
    state: str = "state"  # the category field, under the ``base`` regime
    base: str = ""        # that regime's name, e.g. "towed"
    #: regime label -> the summary field holding the category under it
    regimes: Mapping[str, str] = field(default_factory=dict)
    figures: tuple[Figure, ...] = ()
    categories: tuple[Category, ...] = ()  # in legend order
    stuck: str = ""  # the category in which the reports give no value

    def category_css(self) -> str:
        """The colours of the categories: CSS variables and the ``st-<name>`` classes."""
        names = " ".join(f"--{c.name}:{c.colour};" for c in self.categories)
        rules = "".join(
            f".st-{c.name} {{ background: repeating-linear-gradient(135deg, var(--{c.name}) "
            f"0 6px, {c.hatch} 6px 9px) !important; }}\n" if c.hatch else
            f".st-{c.name} {{ background: var(--{c.name}) !important; }}\n"
            for c in self.categories)
        return f":root {{ {names} }}\n{rules}" if self.categories else ""


@dataclass(frozen=True)
class IndexSpec:
    """How ``build`` writes ``index.html``: the arguments of ``write_index``.

    ``columns`` of None shows every summary field under its own name; ``matrix`` of None
    leaves out the overview.
    """

    title: str = "Reports"
    columns: Sequence[tuple] | None = None
    extra_links: Sequence[tuple[str, str]] = ()
    matrix: MatrixSpec | None = None


@functools.lru_cache(maxsize=None)
def _static(name: str) -> str:
    """A file of ``templates/terra_index``: the page's CSS or its script."""
    return (templates_dir() / "terra_index" / name).read_text(encoding="utf-8")


_e = html.escape


def _number(value, spec: str | None) -> str:
    """*value* formatted; a ``g`` spec never falls into exponent notation below 10⁶."""
    if not spec:
        return format(value, ".4g") if isinstance(value, float) else str(value)
    text = format(value, spec)
    if "e" in text and spec.endswith("g") and 1 <= abs(value) < 1e6:
        text = format(value, ".0f")
    return text


def _fmt(value, spec: str | None) -> tuple[str, str, bool]:
    """Return (display text, sort key, is_number) for a summary value."""
    if value is None:
        return "—", "", False
    if isinstance(value, bool):
        return ("yes" if value else "no"), str(int(value)), False
    if isinstance(value, numbers.Real):
        return _number(value, spec), repr(value), True
    return str(value), str(value), False


def _href(path: Path | None, out_dir: Path) -> str:
    if path is None or not Path(path).exists():
        return ""
    return Path(path).resolve().relative_to(out_dir.resolve()).as_posix()


def _link(path: Path | None, out_dir: Path, label: str) -> str:
    href = _href(path, out_dir)
    return f'<a href="{_e(href)}">{label}</a>' if href else ""


def _two_lines(label: str, sep: str) -> tuple[str, str]:
    """Split a label for a compact header: "sandy loam, w = 6.9 %" -> two short lines."""
    if sep == "(" and label.endswith(")") and " (" in label:
        head, _, tail = label[:-1].rpartition(" (")
        return head, tail
    head, _, tail = label.partition(sep)
    return head, tail.replace(" = ", " ").strip()


# --- the overview matrix --------------------------------------------------------------


@dataclass
class _Place:
    job: object
    row: str
    col: str
    case: str


def _places(jobs, spec: MatrixSpec) -> list[_Place]:
    """The jobs that belong in the matrix, with their row, column and case label."""
    def has_fields(j):
        return spec.row in j.summary or spec.column in j.summary

    placed = [j for j in jobs if has_fields(j)]
    rows = {j.title for j in placed}
    cols = {split_case(j.subtitle)[0] for j in placed}
    out = []
    for j in jobs:
        where, case = split_case(j.subtitle)
        if has_fields(j) or (j.status == "failed" and not j.summary
                             and (j.title in rows or where in cols or case)):
            out.append(_Place(j, j.title, where, case))
    return out


def _cell_value(j, fig: Figure, spec: MatrixSpec) -> str:
    """The figure for one report: a number, or a word where the model gives none."""
    s = j.summary
    base = s.get(spec.state)
    own = s.get(spec.regimes.get(fig.regime, spec.state)) if fig.regime else base
    value = s.get(fig.field)
    if fig.every_category and value is not None:
        own = base = None
    if own == spec.stuck or (base == spec.stuck and value is None):
        return f'<span class="word">{_e(spec.stuck)}</span>'
    if value is None or isinstance(value, bool) or not isinstance(value, numbers.Real):
        return '<span class="word">—</span>'
    text = _e(_number(value, fig.spec))
    if base == spec.stuck:   # a result under another regime beside a stuck base one
        return (f'<span class="word">{_e(spec.stuck)}</span>'
                f'<small class="alt">at {_e(fig.regime)}: {text}</small>')
    return text


def _cell_title(p: _Place, spec: MatrixSpec) -> str:
    j = p.job
    head = f"{j.title} on {p.col}" + (f" — case {p.case}" if p.case else "")
    if j.status == "failed":
        return f"{head}\nfailed: {j.reason or 'see the report'}"
    s = j.summary
    states = [f"{spec.base or spec.state}: {s.get(spec.state) or '?'}"]
    states += [f"at {r}: {s[f]}" for r, f in spec.regimes.items() if s.get(f)]
    figs = []
    for fig in spec.figures:
        v = s.get(fig.field)
        if isinstance(v, numbers.Real) and not isinstance(v, bool):
            at = f" (at {fig.regime})" if fig.regime else ""
            figs.append(f"{fig.symbol} = {_number(v, fig.spec)} {fig.unit}".rstrip() + at)
    return "\n".join([head, "; ".join(states), " · ".join(figs)]).strip()


def _entry(p: _Place, spec: MatrixSpec, out_dir: Path) -> str:
    j = p.job
    if j.status == "failed":
        cls, body = "e failed", '<span class="v-all">✕ failed</span>'
    else:
        state = j.summary.get(spec.state)
        known = {c.name for c in spec.categories}
        cls = f"e st-{state}" if state in known else "e"
        body = "".join(f'<span class="v f{i}">{_cell_value(j, fig, spec)}</span>'
                       for i, fig in enumerate(spec.figures))
    case = f'<span class="c">{_e(p.case)}</span>' if p.case else ""
    href = _href(j.html, out_dir)
    attrs = (f'class="{cls}" title="{_e(_cell_title(p, spec))}" data-key="{_e(j.key)}" '
             f'data-status="{_e(j.status)}"')
    inner = case + body
    return f'<a {attrs} href="{_e(href)}">{inner}</a>' if href else f"<span {attrs}>{inner}</span>"


def _matrix(jobs, spec: MatrixSpec | None, out_dir: Path) -> tuple[str, str]:
    """(CSS, HTML) of the overview; both empty when no job belongs in it."""
    if spec is None:
        return "", ""
    places = _places(jobs, spec)
    if not places:
        return "", ""
    rows = list(dict.fromkeys(p.row for p in places))
    cols = list(dict.fromkeys(p.col for p in places))
    grid: dict[tuple[str, str], list[_Place]] = {}
    for p in places:
        grid.setdefault((p.row, p.col), []).append(p)

    figs = spec.figures
    radios = "".join(
        f'<input class="pick" type="radio" name="figure" id="fig{i}" value="{_e(f.field)}"'
        f'{" checked" if i == 0 else ""}>' for i, f in enumerate(figs))
    labels = "".join(f'<label for="fig{i}">{_e(f.label)}</label>' for i, f in enumerate(figs))
    counts = {c.name: 0 for c in spec.categories}
    failed = 0
    for p in places:
        if p.job.status == "failed":
            failed += 1
        elif p.job.summary.get(spec.state) in counts:
            counts[p.job.summary[spec.state]] += 1
    legend = "".join(f'<li title="{_e(c.meaning)}"><span class="sw st-{_e(c.name)}"></span>'
                     f'{_e(c.name)} <span class="n">{counts[c.name]}</span></li>'
                     for c in spec.categories)
    legend += (f'<li title="the report could not be computed; hover the cell for the reason">'
               f'<span class="sw failed"></span>failed <span class="n">{failed}</span></li>')

    # CSS that shows the chosen figure (and highlights its toggle) without a script
    css = "".join(
        f"#fig{i}:checked ~ .card .f{i} {{ display: inline-block; }}"
        f"#fig{i}:checked ~ .bar label[for=fig{i}] {{ background: #1c3d5a; color: #fff; }}"
        f"#fig{i}:focus-visible ~ .bar label[for=fig{i}] {{ outline: 2px solid #2b5d8a; "
        "outline-offset: -2px; }"
        for i in range(len(figs)))

    head = ['<th class="corner" scope="col"></th>']
    for c in cols:
        l1, l2 = _two_lines(c, ", ")
        line2 = f'<span class="l2">{_e(l2)}</span>' if l2 else ""
        head.append(f'<th scope="col" title="{_e(c)}">{_e(l1)}{line2}</th>')
    body = []
    for r in rows:
        l1, l2 = _two_lines(r, "(")
        line2 = f' <span class="l2">{_e(l2)}</span>' if l2 else ""
        cells = [f'<th class="rh" scope="row" title="{_e(r)}">{_e(l1)}{line2}</th>']
        for c in cols:
            here = grid.get((r, c), [])
            cls = "multi" if len(here) > 1 else ("none" if not here else "")
            entries = "".join(_entry(p, spec, out_dir) for p in here)
            cells.append(f'<td class="{cls}" data-row="{_e(r)}" data-col="{_e(c)}" '
                         f'data-n="{len(here)}">{entries}</td>')
        body.append(f"<tr>{''.join(cells)}</tr>")
    width = "" if len(cols) >= 5 else " narrow"
    css += f".matrix col.rh {{ width: {'15rem' if len(cols) >= 5 else 'auto'}; }}"
    group = '<span class="seg" role="radiogroup" aria-label="figure shown in the cells">'
    colour = spec.state + (f", {spec.base}" if spec.base else "")
    return css, f"""<section class="overview">
<div class="bar"><h2>Overview</h2>
<span class="hint">cell colour: {_e(colour)} · click a cell for its report</span></div>
{radios}
<div class="bar">{group}{labels}</span>
<ul class="legend">{legend}</ul></div>
<div class="card wrap pad">
<table class="matrix{width}">
<colgroup><col class="rh">{'<col>' * len(cols)}</colgroup>
<thead><tr>{''.join(head)}</tr></thead>
<tbody>
{chr(10).join(body)}
</tbody>
</table>
</div>
</section>"""


# --- the table ------------------------------------------------------------------------


def _value_cell(j, col: Column, spec: MatrixSpec | None, known_states: set[str]) -> str:
    value = j.summary.get(col.field)
    text, key, num = _fmt(value, col.spec)
    stuck = spec is not None and j.summary.get(spec.state) == spec.stuck
    if isinstance(value, str) and value in known_states:
        return (f'<td data-sort="{_e(key)}"><span class="chip st-{_e(value)}">'
                f"{_e(text)}</span></td>")
    if value is None and j.summary and stuck:
        why = f"{spec.stuck} ({col.regime or spec.base or spec.state}): the model gives no value"
        return f'<td class="num" data-sort=""><span class="na" title="{_e(why)}">—</span></td>'
    if num and stuck and col.regime:
        why = (f"{spec.base or spec.state}: {spec.stuck}; this is the result at {col.regime} "
               f"({spec.state} there: {j.summary.get(spec.regimes.get(col.regime, ''), '?')})")
        return (f'<td class="num" data-sort="{_e(key)}" title="{_e(why)}">{_e(text)}'
                f'<span class="tag">at {_e(col.regime)}</span></td>')
    cls = ' class="num"' if num else ""
    return f"<td{cls} data-sort=\"{_e(key)}\">{_e(text)}</td>"


def _th(label: str, title: str = "", cls: str = "") -> str:
    """A header cell; it wraps between words, but not inside "s = 1"."""
    attrs = (f' class="{cls}"' if cls else "") + (f' title="{_e(title)}"' if title else "")
    return f"<th{attrs}>{_e(label.replace(' = ', chr(0xA0) + '=' + chr(0xA0)))}</th>"


def _over_budget(jobs) -> str:
    """A line naming each report whose PDF is over its page budget, or ""."""
    over = [j for j in jobs if j.over_budget]
    if not over:
        return ""
    names = ", ".join(f'<a href="#{_e(j.key)}">{_e(j.key)}</a> ({j.pages} pages &gt; '
                      f"{j.page_budget})" for j in over)
    return (f'<p class="meta over-budget"><span class="n">{len(over)}</span> '
            f"{over_budget_words(len(over))}: {names}</p>")


def write_index(result, out_dir: Path, columns: Sequence[tuple] | None = None,
                title: str = "Reports",
                extra_links: Sequence[tuple[str, str]] = (),
                matrix: MatrixSpec | None = None) -> Path:
    """Write ``out_dir/index.html`` for *result* (a ``BuildResult``); return its path.

    Parameters
    ----------
    result : BuildResult
    out_dir : Path
        The reports folder; links are relative to it.
    columns : sequence of Column or tuples (field, label[, format_spec[, title[, regime]]])
        Summary fields to show, e.g. ``("drawbar_pull_kN", "P [kN]", ".2f", "Drawbar pull")``.
        Default: every summary field, labelled by its name.
    title : str
        Page heading.
    extra_links : sequence of (label, href)
        Further pages to link at the top (e.g. the validation report).
    matrix : MatrixSpec, optional
        The overview above the table; None leaves it out. It appears only when some
        summary has the spec's row or column field.
    """
    out_dir = Path(out_dir)
    jobs = result.jobs
    if columns is None:
        columns = [(f, f) for f in summary_fields(jobs)]
    cols = [Column(*c) for c in columns]
    known_states = {c.name for c in matrix.categories} if matrix else set()
    has_case = any(split_case(j.subtitle)[1] for j in jobs)
    has_pdf = any(j.pdf for j in jobs)

    colgroup = [f'<col style="width:{13 if has_case else 15.5}%">']
    head = [_th("Report", "title and subtitle; hover a name for the full text")]
    if has_case:
        colgroup.append('<col style="width:6.5%">')
        head.append(_th("Case", "the case label in the cases file"))
    colgroup.append('<col style="width:4.3rem">')
    head.append(_th("Status"))
    for c in cols:
        states = any(j.summary.get(c.field) in known_states for j in jobs)
        colgroup.append('<col style="width:6.3rem">' if states else "<col>")
        head.append(_th(c.label, c.title))
    colgroup.append(f'<col style="width:{"5.4rem" if has_pdf else "3.6rem"}">')
    head.append(_th("Files", "the report as HTML" + (" and PDF" if has_pdf else "")))

    rows = []
    for j in jobs:
        where, case = split_case(j.subtitle)
        full = j.title + (f" — {where}" if where else "")
        main, maker = _two_lines(j.title, "(")
        name = _link(j.html, out_dir, _e(main)) or _e(main)
        name += f' <span class="mk">{_e(maker)}</span>' if maker else ""
        sub = f'<span class="sub">{_e(where)}</span>' if where else ""
        blank = j.status == "failed" and not j.summary   # nothing computed
        reason = f'<div class="reason">{_e(j.reason)}</div>' if j.reason and not blank else ""
        cells = [f'<td class="name" data-sort="{_e(full)}" title="{_e(full)}">'
                 f'<span class="t">{name}</span>{sub}{reason}</td>']
        if has_case:
            cells.append(f'<td class="case" data-sort="{_e(case)}" title="{_e(case)}">'
                         f"{_e(case)}</td>")
        cells.append(f'<td><span class="status {j.status}">{j.status}</span></td>')
        if blank and cols:   # the reason across the empty value columns
            cells.append(f'<td class="reason" colspan="{len(cols)}">{_e(j.reason)}</td>')
        else:
            cells += [_value_cell(j, c, matrix, known_states) for c in cols]
        files = " ".join(x for x in (_link(j.html, out_dir, "HTML"),
                                     _link(j.pdf, out_dir, "PDF")) if x)
        if j.over_budget:
            files += (f' <span class="over" title="{j.pages} pages; its budget is '
                      f'{j.page_budget}">{j.pages} pp</span>')
        cells.append(f'<td class="files">{files}</td>')
        cls = ' class="failed"' if j.status == "failed" else ""
        rows.append(f'<tr{cls} id="{_e(j.key)}">{"".join(cells)}</tr>')

    def count(s):
        n = sum(j.status == s for j in jobs)
        cls = "zero" if n == 0 else ("bad" if s == "failed" else "")
        return f'<span class="{s} {cls}"><span class="n">{n}</span> {s}</span>'

    shown = ("built", "cached", "failed") + (("kept",) if any(j.status == "kept" for j in jobs)
                                             else ())  # kept: other builds' reports
    counts = '<span class="sep">·</span>'.join(count(s) for s in shown)
    links = "".join(f'<a href="{_e(href)}">{_e(label)}</a>' for label, href in extra_links)
    links_html = f'<p class="links">{links}</p>' if links else ""
    links_html += _over_budget(jobs)
    stamp = datetime.now().strftime("%Y-%m-%d %H:%M")
    meta = (f'{len(jobs)} reports<span class="sep">—</span>{counts}'
            f'<span class="sep">—</span>updated {stamp}')
    matrix_css, matrix_html = _matrix(jobs, matrix, out_dir)
    category_css = matrix.category_css() if matrix else ""
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(title)}</title>
<style>{_static("index.css")}{category_css}{matrix_css}</style>
</head>
<body>
<header>
<h1>{_e(title)}</h1>
<p class="meta counts">{meta}</p>
{links_html}
</header>
{matrix_html}
<section>
<div class="bar"><h2>All reports</h2>
<span class="hint">click a heading to sort · hover a heading or a name for the full text</span>
</div>
<div class="card wrap">
<table class="sortable">
<colgroup>{''.join(colgroup)}</colgroup>
<thead><tr>{''.join(head)}</tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
</div>
</section>
<script>{_static("sort.js")}</script>
</body>
</html>
"""
    path = out_dir / "index.html"
    atomic_write(path, page)
    return path
