"""``index.html``: a tire × soil picture of a build, then a sortable table of all reports.

The page is self-contained (inline CSS; one small inline script sorts the table) and the
overview needs no script at all: the figure shown in its cells is chosen with radio
buttons and CSS.

**Overview matrix.** Reports whose summary has the ``MatrixSpec.row`` or ``.column``
field (``tire``/``soil`` for terra's design reports) are placed in a grid: one row per
job ``title``, one column per job ``subtitle``, both in order of first appearance. A cell
is coloured by the summary's state, shows a figure and links to its report; a cell with
several reports (a cases file) lists each by its case label. A subtitle made by
``case_subtitle`` carries a case label, shown in the cells and in the table:

>>> case_subtitle("sandy loam, w = 6.9 %", "wet run")
'sandy loam, w = 6.9 % · case wet run'
>>> split_case(_), split_case("sandy loam, w = 6.9 %")
(('sandy loam, w = 6.9 %', 'wet run'), ('sandy loam, w = 6.9 %', ''))

A failed job has no summary; it goes into the matrix, marked as failed, when its title
or subtitle names a row or column of the grid, or its subtitle carries a case label.

**Table.** One row per report; ``columns`` choose the summary fields shown:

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
>>> 'class="matrix' in text      # no tire/soil in the summary: no overview
False
"""

from __future__ import annotations

import html
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import NamedTuple

from ..files import atomic_write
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
    value belongs to when it is not the towed one (e.g. ``"s = 1"``); in a row whose
    state is immobilised such values are labelled with it.
    """

    field: str
    label: str
    spec: str | None = None
    title: str = ""
    regime: str = ""


class Figure(NamedTuple):
    """A figure the overview can show in its cells."""

    field: str
    name: str        # "Rut depth"
    symbol: str      # "z′0"
    unit: str        # "cm"; "" for none
    spec: str        # format spec, e.g. ".1f"
    regime: str = ""  # "" towed; else a key of MatrixSpec.regimes, e.g. "s = 1"

    @property
    def label(self) -> str:
        at = f" at {self.regime}" if self.regime else ""
        unit = f" [{self.unit}]" if self.unit else ""
        return f"{self.name} {self.symbol}{at}{unit}"


@dataclass(frozen=True)
class MatrixSpec:
    """What the overview reads from the summaries; the defaults suit terra's reports."""

    row: str = "tire"
    column: str = "soil"
    state: str = "state"  # colours the cells
    #: regime label -> the summary field holding the state under it
    regimes: Mapping[str, str] = field(default_factory=lambda: {"s = 1": "state_full_slip"})
    figures: tuple[Figure, ...] = (
        Figure("sinkage_cm", "Rut depth", "z′0", "cm", ".3g"),
        Figure("rolling_resistance_kgf", "Rolling resistance", "R′", "kgf", ".0f"),
        Figure("max_drawbar_pull_kgf", "Max pull", "P′", "kgf", ".0f", "s = 1"),
        Figure("max_torque_kgf_m", "Max torque", "T′", "kgf·m", ".0f", "s = 1"),
        Figure("probability_immobilised", "Probability stuck", "P(stuck)", "", ".0%"),
    )
    #: (state, legend description), in legend order; "immobilised" is the stuck one
    states: tuple[tuple[str, str], ...] = (
        ("rigid", "p0 + pi ≥ q: the tire does not deform, it acts as a rigid wheel"),
        ("elastic", "p0 + pi < q: tire and soil both deform"),
        ("firm", "load ≤ 2 r b q sin θ2: no rut forms"),
        ("immobilised", "the load exceeds what the soil can carry: no rut depth, "
                        "resistance or towed pull"),
    )
    stuck: str = "immobilised"


MATRIX = MatrixSpec()

_CSS = """
:root { --ink:#1d2733; --muted:#5f6b7a; --line:#dde2e8; --accent:#235a8c; --bad:#b42318;
        --badbg:#fdf1f0; --head:#f3f5f8;
        --rigid:#b7cfea; --elastic:#a9dccb; --firm:#efe2a2; --immobilised:#f3bfb1;
        --other:#e3e6eb; }
* { box-sizing: border-box; }
body { font: 14px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue",
       Arial, sans-serif; color: var(--ink); margin: 0; padding: 1.3rem 1.4rem 3rem;
       background: #fafbfc; }
header { margin-bottom: 1.1rem; }
h1 { font-size: 1.45rem; margin: 0 0 .25rem; color: #1c3d5a; font-weight: 650; }
h2 { font-size: 1.05rem; margin: 0; color: #1c3d5a; font-weight: 650; }
.meta { color: var(--muted); margin: 0; font-size: .88rem; }
.meta .sep { margin: 0 .45rem; color: #b5bdc7; }
.counts .n { font-weight: 600; color: var(--ink); }
.counts .zero, .counts .zero .n { color: var(--muted); font-weight: 400; }
.counts .bad, .counts .bad .n { color: var(--bad); font-weight: 700; }
.links { margin: .35rem 0 0; font-size: .9rem; }
.links a { margin-right: 1rem; }
a { color: var(--accent); text-decoration: none; }
a:hover { text-decoration: underline; }
section { margin-bottom: 1.6rem; }
.card { background: #fff; border: 1px solid var(--line); border-radius: 6px; }
.bar { display: flex; flex-wrap: wrap; align-items: center; gap: .5rem 1.4rem;
       margin: 0 0 .6rem; }
.bar .hint { color: var(--muted); font-size: .85rem; }
/* figure selector: radio inputs kept focusable but out of sight, labels as a toggle */
.pick { position: absolute; opacity: 0; width: 1px; height: 1px; pointer-events: none; }
.seg { display: inline-flex; flex-wrap: wrap; border: 1px solid #c5ccd6; border-radius: 6px;
       overflow: hidden; background: #fff; font-size: .85rem; }
.seg label { padding: .28rem .7rem; cursor: pointer; border-left: 1px solid #c5ccd6;
             color: #344356; white-space: nowrap; }
.seg label:first-child { border-left: 0; }
.seg label:hover { background: #eef3f9; }
.legend { display: flex; flex-wrap: wrap; gap: .3rem .9rem; font-size: .82rem;
          color: var(--muted); margin: 0; padding: 0; list-style: none; }
.legend li { display: inline-flex; align-items: center; gap: .35rem; cursor: help; }
.sw { width: .95rem; height: .95rem; border-radius: 3px; display: inline-block;
      border: 1px solid rgba(0,0,0,.12); }
table.matrix { border-collapse: separate; border-spacing: 3px; width: 100%;
               table-layout: fixed; font-variant-numeric: tabular-nums; }
table.matrix.narrow { width: auto; }
table.matrix.narrow td, table.matrix.narrow thead th { width: 11.5rem; }
.matrix thead th { font-weight: 600; font-size: .8rem; line-height: 1.2; text-align: center;
                   vertical-align: bottom; padding: .2rem .15rem .3rem; color: #344356;
                   overflow: hidden; text-overflow: ellipsis; }
.matrix thead th .l2 { display: block; font-weight: 400; color: var(--muted); }
.matrix thead th.corner { text-align: left; font-weight: 400; color: var(--muted); }
.matrix th.rh { text-align: left; font-weight: 600; font-size: .82rem; padding: 0 .5rem 0 0;
                white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
.matrix th.rh .l2 { font-weight: 400; color: var(--muted); }
.matrix td { padding: 0; height: 2.5rem; vertical-align: middle; }
.matrix td.none { background: repeating-linear-gradient(135deg, #f4f6f8 0 4px, #fff 4px 8px);
                  border-radius: 4px; }
.matrix .e { display: flex; align-items: center; justify-content: center; gap: .4rem;
             min-height: 2.5rem; padding: .25rem .4rem; border-radius: 4px; color: var(--ink);
             text-decoration: none; text-align: center; line-height: 1.15;
             background: var(--other); }
.matrix td.multi .e { min-height: 0; justify-content: space-between; margin-bottom: 2px; }
.matrix td.multi .e:last-child { margin-bottom: 0; }
.matrix a.e:hover { outline: 2px solid #1c3d5a; outline-offset: -2px; text-decoration: none; }
.matrix .c { font-size: .75rem; color: #3c4a5c; overflow: hidden; text-overflow: ellipsis;
             white-space: nowrap; }
.matrix .v { display: none; font-size: .92rem; font-weight: 600; white-space: nowrap; }
.matrix .v small { font-weight: 400; font-size: .72rem; color: #3c4a5c; }
.matrix .v .alt { display: block; line-height: 1.1; }
.matrix .v .word { font-weight: 500; font-size: .8rem; font-style: italic; }
.st-rigid { background: var(--rigid) !important; }
.st-elastic { background: var(--elastic) !important; }
.st-firm { background: var(--firm) !important; }
.st-immobilised { background: repeating-linear-gradient(135deg, var(--immobilised) 0 6px,
                  #f7d3c9 6px 9px) !important; }
.matrix .e.failed { background: #fff !important; border: 2px solid var(--bad);
                    color: var(--bad); font-weight: 700; font-size: .82rem; }
.sw.failed { background: #fff; border: 2px solid var(--bad); }
.wrap { overflow-x: auto; }
.card.pad { padding: .35rem .4rem; }
table.sortable { border-collapse: collapse; width: 100%; table-layout: fixed;
                 font-variant-numeric: tabular-nums; font-size: .84rem; }
.sortable th, .sortable td { padding: .34rem .38rem; border-bottom: 1px solid var(--line);
                             text-align: left; vertical-align: top; overflow-wrap: break-word; }
.sortable th { background: var(--head); position: sticky; top: 0; cursor: pointer;
               user-select: none; font-weight: 600; font-size: .78rem; line-height: 1.25;
               vertical-align: bottom; color: #344356; overflow-wrap: normal; }
.sortable th[title] { text-decoration: underline dotted #9aa5b1; text-underline-offset: 3px; }
.sortable th:hover { background: #e7ebf0; }
.sortable th[aria-sort=ascending]::after { content: " \\25B2"; font-size: .7em; }
.sortable th[aria-sort=descending]::after { content: " \\25BC"; font-size: .7em; }
.sortable td.num { text-align: right; white-space: nowrap; }
.sortable td.case { white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
.sortable th.num { text-align: right; }
.sortable tbody tr:nth-child(even) { background: #fafbfc; }
.sortable tbody tr:hover { background: #eef4fb; }
.sortable tr.failed, .sortable tr.failed:hover { background: var(--badbg); }
.sortable td.name { overflow: hidden; }
.sortable .t, .sortable .sub { display: block; white-space: nowrap; overflow: hidden;
                               text-overflow: ellipsis; }
.sortable .sub { color: var(--muted); font-size: .78rem; }
.sortable .tag { display: block; font-size: .7rem; color: var(--muted); font-style: italic; }
.sortable .na { color: #98a2b3; cursor: help; }
.status { font-size: .74rem; padding: .05rem .4rem; border-radius: 999px; white-space: nowrap; }
.status.built, .status.cached { background: #ecfdf3; color: #067647; }
.status.failed { background: var(--bad); color: #fff; }
.chip { font-size: .76rem; padding: .05rem .35rem; border-radius: 3px; white-space: nowrap; }
.reason { color: var(--bad); font-size: .8rem; margin-top: .15rem; overflow-wrap: anywhere; }
.sortable td.reason { margin: 0; }
.sortable td.files { white-space: nowrap; overflow-wrap: normal; }
.files a { margin-right: .35rem; }
.sortable .mk { color: var(--muted); }
.sortable .chip { display: inline-block; max-width: 100%; overflow: hidden;
                  text-overflow: ellipsis; vertical-align: top; }
"""

# Click a header to sort by it; again to reverse. A column whose non-empty cells are all
# numbers sorts numerically, empty cells last.
_JS = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  var heads = table.tHead.rows[0].cells, body = table.tBodies[0];
  Array.prototype.forEach.call(heads, function (th, col) {
    th.addEventListener("click", function () {
      var asc = th.getAttribute("aria-sort") !== "ascending";
      Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", asc ? "ascending" : "descending");
      var rows = Array.prototype.slice.call(body.rows);
      var key = function (r) {   // a row with spanned cells sorts last
        var c = r.cells.length === heads.length ? r.cells[col] : null;
        if (!c) { return ""; }
        return c.dataset.sort !== undefined ? c.dataset.sort : c.textContent.trim(); };
      var numeric = rows.every(function (r) { var k = key(r); return k === "" || isFinite(k); });
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (x === "" || y === "") { return (x === "") - (y === ""); }
        var d = numeric ? x - y : x.localeCompare(y, undefined, {numeric: true});
        return asc ? d : -d;
      });
      rows.forEach(function (r) { body.appendChild(r); });
    });
  });
});
"""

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
    towed = s.get(spec.state)
    own = s.get(spec.regimes.get(fig.regime, spec.state)) if fig.regime else towed
    value = s.get(fig.field)
    if own == spec.stuck or (towed == spec.stuck and value is None):
        return f'<span class="word">{_e(spec.stuck)}</span>'
    if value is None or isinstance(value, bool) or not isinstance(value, numbers.Real):
        return '<span class="word">—</span>'
    text = _e(_number(value, fig.spec))
    if towed == spec.stuck:   # a result under another regime beside a stuck towed state
        return (f'<span class="word">{_e(spec.stuck)}</span>'
                f'<small class="alt">at {_e(fig.regime)}: {text}</small>')
    return text


def _cell_title(p: _Place, spec: MatrixSpec) -> str:
    j = p.job
    head = f"{j.title} on {p.col}" + (f" — case {p.case}" if p.case else "")
    if j.status == "failed":
        return f"{head}\nfailed: {j.reason or 'see the report'}"
    s = j.summary
    states = [f"towed: {s.get(spec.state) or '?'}"]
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
        known = {s for s, _ in spec.states}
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
    counts = {s: 0 for s, _ in spec.states}
    failed = 0
    for p in places:
        if p.job.status == "failed":
            failed += 1
        elif p.job.summary.get(spec.state) in counts:
            counts[p.job.summary[spec.state]] += 1
    legend = "".join(f'<li title="{_e(desc)}"><span class="sw st-{_e(s)}"></span>{_e(s)} '
                     f'<span class="n">{counts[s]}</span></li>' for s, desc in spec.states)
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
    return css, f"""<section class="overview">
<div class="bar"><h2>Overview</h2>
<span class="hint">cell colour: state, towed · click a cell for its report</span></div>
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
        why = f"{spec.stuck} ({col.regime or 'towed'}): the model gives no value"
        return f'<td class="num" data-sort=""><span class="na" title="{_e(why)}">—</span></td>'
    if num and stuck and col.regime:
        why = (f"towed: {spec.stuck}; this is the result at {col.regime} "
               f"(state there: {j.summary.get(spec.regimes.get(col.regime, ''), '?')})")
        return (f'<td class="num" data-sort="{_e(key)}" title="{_e(why)}">{_e(text)}'
                f'<span class="tag">at {_e(col.regime)}</span></td>')
    cls = ' class="num"' if num else ""
    return f"<td{cls} data-sort=\"{_e(key)}\">{_e(text)}</td>"


def _th(label: str, title: str = "", cls: str = "") -> str:
    """A header cell; it wraps between words, but not inside "s = 1"."""
    attrs = (f' class="{cls}"' if cls else "") + (f' title="{_e(title)}"' if title else "")
    return f"<th{attrs}>{_e(label.replace(' = ', chr(0xA0) + '=' + chr(0xA0)))}</th>"


def write_index(result, out_dir: Path, columns: Sequence[tuple] | None = None,
                title: str = "Reports",
                extra_links: Sequence[tuple[str, str]] = (),
                matrix: MatrixSpec | None = MATRIX) -> Path:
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
    matrix : MatrixSpec or None
        The overview above the table; None leaves it out. It appears only when some
        summary has the spec's row or column field.
    """
    out_dir = Path(out_dir)
    jobs = result.jobs
    if columns is None:
        columns = [(f, f) for f in summary_fields(jobs)]
    cols = [Column(*c) for c in columns]
    known_states = {s for s, _ in matrix.states} if matrix else set()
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
    stamp = datetime.now().strftime("%Y-%m-%d %H:%M")
    meta = (f'{len(jobs)} reports<span class="sep">—</span>{counts}'
            f'<span class="sep">—</span>updated {stamp}')
    matrix_css, matrix_html = _matrix(jobs, matrix, out_dir)
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{_e(title)}</title>
<style>{_CSS}{matrix_css}</style>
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
<script>{_JS}</script>
</body>
</html>
"""
    path = out_dir / "index.html"
    atomic_write(path, page)
    return path
