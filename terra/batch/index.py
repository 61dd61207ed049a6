"""``index.html``: one self-contained, sortable table of all reports of a build.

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
"""

from __future__ import annotations

import html
import numbers
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path

from ._atomic import atomic_write
from .summary import summary_fields

_CSS = """
:root { --ink:#1d2733; --muted:#667085; --line:#d9dee5; --accent:#2b5d8a; --bad:#b42318;
        --badbg:#fef3f2; }
* { box-sizing: border-box; }
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue",
       Arial, sans-serif; color: var(--ink); margin: 0; padding: 2rem; background: #fafbfc; }
header { max-width: 100%; margin-bottom: 1.2rem; }
h1 { font-size: 1.6rem; margin: 0 0 .3rem; color: #1c3d5a; }
.meta { color: var(--muted); margin: 0 0 .6rem; font-size: .9rem; }
.counts span { display: inline-block; margin-right: .8rem; }
.counts .failed { color: var(--bad); font-weight: 600; }
.links a { margin-right: 1rem; }
a { color: var(--accent); text-decoration: none; }
a:hover { text-decoration: underline; }
.wrap { overflow-x: auto; background: #fff; border: 1px solid var(--line); border-radius: 6px; }
table { border-collapse: collapse; width: 100%; font-variant-numeric: tabular-nums; }
th, td { padding: .45rem .7rem; border-bottom: 1px solid var(--line); text-align: left;
         vertical-align: top; }
th { background: #f2f4f7; position: sticky; top: 0; cursor: pointer; user-select: none;
     white-space: nowrap; font-weight: 600; }
th:hover { background: #e6eaf0; }
th[aria-sort=ascending]::after { content: " \\25B2"; font-size: .7em; }
th[aria-sort=descending]::after { content: " \\25BC"; font-size: .7em; }
td.num { text-align: right; }
tbody tr:nth-child(even) { background: #fafbfc; }
tbody tr:hover { background: #eef4fb; }
tr.failed, tr.failed:hover { background: var(--badbg); }
.status { font-size: .8rem; padding: .1rem .45rem; border-radius: 999px; white-space: nowrap; }
.status.built, .status.cached { background: #ecfdf3; color: #067647; }
.status.failed { background: var(--bad); color: #fff; }
.reason { color: var(--bad); font-size: .85rem; margin-top: .2rem; }
.sub { color: var(--muted); font-size: .85rem; }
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
      var key = function (r) { var c = r.cells[col]; return c.dataset.sort !== undefined ?
        c.dataset.sort : c.textContent.trim(); };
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


def _fmt(value, spec: str | None) -> tuple[str, str, bool]:
    """Return (display text, sort key, is_number) for a summary value."""
    if value is None:
        return "—", "", False
    if isinstance(value, bool):
        return ("yes" if value else "no"), str(int(value)), False
    if isinstance(value, numbers.Real):
        text = format(value, spec) if spec else (format(value, ".4g") if isinstance(value, float)
                                                  else str(value))
        return text, repr(value), True
    return str(value), str(value), False


def _link(path: Path | None, out_dir: Path, label: str) -> str:
    if path is None or not Path(path).exists():
        return ""
    href = Path(path).resolve().relative_to(out_dir.resolve()).as_posix()
    return f'<a href="{html.escape(href)}">{label}</a>'


def write_index(result, out_dir: Path, columns: Sequence[tuple] | None = None,
                title: str = "Reports",
                extra_links: Sequence[tuple[str, str]] = ()) -> Path:
    """Write ``out_dir/index.html`` for *result* (a ``BuildResult``); return its path.

    Parameters
    ----------
    result : BuildResult
    out_dir : Path
        The reports folder; links are relative to it.
    columns : sequence of (field, label) or (field, label, format_spec), optional
        Summary fields to show, e.g. ``("drawbar_pull_kN", "Drawbar pull [kN]", ".2f")``.
        Default: every summary field, labelled by its name.
    title : str
        Page heading.
    extra_links : sequence of (label, href)
        Further pages to link at the top (e.g. the validation report).
    """
    out_dir = Path(out_dir)
    jobs = result.jobs
    if columns is None:
        columns = [(f, f) for f in summary_fields(jobs)]
    cols = [(c[0], c[1], c[2] if len(c) > 2 else None) for c in columns]

    head = "".join(f"<th>{html.escape(h)}</th>" for h in
                   ["Report", "Status", *(label for _, label, _ in cols), "HTML", "PDF"])
    rows = []
    for j in jobs:
        cells = []
        name = _link(j.html, out_dir, html.escape(j.title)) or html.escape(j.title)
        sub = f'<div class="sub">{html.escape(j.subtitle)}</div>' if j.subtitle else ""
        reason = f'<div class="reason">{html.escape(j.reason)}</div>' if j.reason else ""
        cells.append(f'<td data-sort="{html.escape(j.title)}">{name}{sub}{reason}</td>')
        cells.append(f'<td><span class="status {j.status}">{j.status}</span></td>')
        for fld, _, spec in cols:
            text, key, num = _fmt(j.summary.get(fld), spec)
            cls = ' class="num"' if num else ""
            cells.append(f'<td{cls} data-sort="{html.escape(key)}">{html.escape(text)}</td>')
        cells.append(f"<td>{_link(j.html, out_dir, 'HTML')}</td>")
        cells.append(f"<td>{_link(j.pdf, out_dir, 'PDF')}</td>")
        cls = ' class="failed"' if j.status == "failed" else ""
        rows.append(f'<tr{cls} id="{html.escape(j.key)}">{"".join(cells)}</tr>')

    counts = "".join(
        f'<span class="{s}">{sum(j.status == s for j in jobs)} {s}</span>'
        for s in ("built", "cached", "failed"))
    links = "".join(f'<a href="{html.escape(href)}">{html.escape(label)}</a>'
                    for label, href in extra_links)
    links_html = f'<p class="links">{links}</p>' if links else ""
    stamp = datetime.now().strftime("%Y-%m-%d %H:%M")
    page = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(title)}</title>
<style>{_CSS}</style>
</head>
<body>
<header>
<h1>{html.escape(title)}</h1>
<p class="meta">{len(jobs)} reports, updated {stamp}. Click a column heading to sort.</p>
<p class="counts">{counts}</p>
{links_html}
</header>
<div class="wrap">
<table class="sortable">
<thead><tr>{head}</tr></thead>
<tbody>
{chr(10).join(rows)}
</tbody>
</table>
</div>
<script>{_JS}</script>
</body>
</html>
"""
    path = out_dir / "index.html"
    atomic_write(path, page)
    return path
