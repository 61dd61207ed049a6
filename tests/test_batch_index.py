"""``index.html``: the tire × soil overview and the table under it.

Fast: no notebook is run. The jobs are the real ones (``default_jobs``, ``case_jobs``,
so titles, subtitles and keys are terra's own), but every summary here is SYNTHETIC —
made-up numbers shaped like ``terra.reports.text.summary`` to exercise the layout, not
results of the model. The real end-to-end index is checked in test_reports_build.py.
"""

import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import pytest

from terra.batch import BuildResult, JobResult
from terra.batch.index import split_case
from terra.io import paper
from terra.reports.build import INDEX_COLUMNS, case_jobs, default_jobs, validation_job, write_index

CHROMIUM = shutil.which("chromium")
STATES = ("rigid", "elastic", "firm", "immobilised")


def synthetic_summary(tire, soil, i):
    """A SYNTHETIC summary (made-up numbers, for layout only), state cycling with *i*."""
    state = STATES[i % 4]
    stuck = state == "immobilised"
    return {"tire": tire or "", "soil": soil or "", "state": state,
            "state_full_slip": "rigid" if stuck else state,
            "probability_immobilised": 1.0 if stuck else 0.0,
            "inflation_pressure_kgf_cm2": 1.5, "critical_pressure_kgf_cm2": 1.2,
            "sinkage_cm": None if stuck else 10.0 + i,
            "rolling_resistance_kgf": None if stuck else 500.0 + i,
            "max_drawbar_pull_kgf": 700.0 + i, "max_net_drawbar_pull_kgf": 650.0 + i,
            "max_torque_kgf_m": 900.0 + i,
            "minimum_cone_index_self_propelled_kgf_cm2": 2.0 + 0.01 * i,
            "cross_check_resistance_ratio": "0.5–0.9", "cross_check_pull_ratio": "opposite signs"}


def fake_outputs(out_dir, job):
    """An HTML file where the build would put the report (the index links only to files
    that exist)."""
    path = Path(out_dir) / job.key / f"{job.key}.html"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("<html></html>")
    return path


def synthetic_default_build(out_dir, failed=()):
    """All Table 1 × Table 2 jobs plus validation, SYNTHETIC summaries; keys in *failed*
    fail (no summary, like a notebook that stopped early)."""
    results = []
    for i, job in enumerate(default_jobs()):
        html = fake_outputs(out_dir, job)
        if job.key in failed:
            results.append(JobResult(job.key, job.title, job.subtitle, "failed",
                                     f"ValueError: synthetic failure of {job.key}", html=html))
        else:
            results.append(JobResult(job.key, job.title, job.subtitle, "built", html=html,
                                     summary=synthetic_summary(job.parameters["tire"],
                                                               job.parameters["soil"], i)))
    v = validation_job()
    results.append(JobResult(v.key, v.title, v.subtitle, "built", html=fake_outputs(out_dir, v),
                             summary={"n_points": 12}))
    return BuildResult(Path(out_dir), results, pdf=False)


class Page(HTMLParser):
    """Matrix cells (``td[data-row]``), their entries, and the counts line."""

    def __init__(self):
        super().__init__()
        self.cells, self.entries, self.counts = [], [], []
        self._in_counts = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-row" in a:
            self.cells.append(dict(a, entries=[]))
        if "data-key" in a:
            self.entries.append(a)
            self.cells[-1]["entries"].append(a)
        if tag == "p" and "counts" in a.get("class", "").split():
            self._in_counts = True
        if self._in_counts and tag == "span" and a.get("class"):
            self.counts.append(a["class"].split())

    def handle_endtag(self, tag):
        if tag == "p":
            self._in_counts = False


def parse(path):
    page = Page()
    text = Path(path).read_text(encoding="utf-8")
    page.feed(text)
    return page, text


def counts_class(page, status):
    return next(c for c in page.counts if status in c)


def test_one_cell_per_tire_and_soil(tmp_path):
    jobs = default_jobs()
    failed = {jobs[17].key}
    page, _ = parse(write_index(synthetic_default_build(tmp_path, failed), tmp_path,
                                INDEX_COLUMNS, title="t"))
    tires = [paper.tire_label(t) for t in paper.tire_ids()]
    soils = [paper.soil_label(s) for s in paper.soil_ids()]
    pairs = [(c["data-row"], c["data-col"]) for c in page.cells]
    assert len(pairs) == len(tires) * len(soils) == len(set(pairs))
    assert pairs == [(t, s) for t in tires for s in soils]        # Table 1 × Table 2 order
    assert all(len(c["entries"]) == 1 for c in page.cells)
    # every report of the grid once, and the validation report not in it
    keys = [e["data-key"] for e in page.entries]
    assert sorted(keys) == sorted(j.key for j in jobs)


def test_cells_link_to_their_reports(tmp_path):
    page, _ = parse(write_index(synthetic_default_build(tmp_path), tmp_path, INDEX_COLUMNS))
    for entry in page.entries:
        key = entry["data-key"]
        assert entry["href"] == f"{key}/{key}.html"
        assert (tmp_path / entry["href"]).is_file()


def test_failed_job_is_marked_in_its_cell(tmp_path):
    jobs = default_jobs()
    bad = jobs[17]
    page, _ = parse(write_index(synthetic_default_build(tmp_path, {bad.key}), tmp_path,
                                INDEX_COLUMNS))
    cell = next(c for c in page.cells if c["entries"][0]["data-key"] == bad.key)
    assert (cell["data-row"], cell["data-col"]) == (bad.title, bad.subtitle)
    entry = cell["entries"][0]
    assert entry["data-status"] == "failed" and "failed" in entry["class"].split()
    assert f"synthetic failure of {bad.key}" in entry["title"]
    assert all(e["data-status"] != "failed" for e in page.entries if e is not entry)
    assert counts_class(page, "failed") == ["failed", "bad"]


def test_zero_failures_are_not_styled_as_failure(tmp_path):
    page, text = parse(write_index(synthetic_default_build(tmp_path), tmp_path, INDEX_COLUMNS))
    cls = counts_class(page, "failed")
    assert "bad" not in cls and "zero" in cls
    assert re.search(r"\.counts \.bad[^{]*\{[^}]*var\(--bad\)", text)       # red only for .bad
    assert not re.search(r"\.counts \.zero[^{]*\{[^}]*var\(--bad\)", text)
    assert 'class="failed"' not in text.split("<tbody>", 2)[-1]            # no failed row


def test_figure_selector_and_immobilised_cells(tmp_path):
    result = synthetic_default_build(tmp_path)
    page, text = parse(write_index(result, tmp_path, INDEX_COLUMNS))
    radios = re.findall(r'<input class="pick" type="radio" name="figure" id="fig(\d)" '
                        r'value="([^"]+)"( checked)?>', text)
    fields = [f for _, f, _ in radios]
    assert fields[:3] == ["sinkage_cm", "rolling_resistance_kgf", "max_drawbar_pull_kgf"]
    assert [c for *_, c in radios] == [" checked"] + [""] * (len(radios) - 1)
    for label in ("Rut depth z′0 [cm]", "Rolling resistance R′ [kgf]",
                  "Max pull P′ at s = 1 [kgf]"):
        assert f">{label}</label>" in text
    # an immobilised cell says so for the towed figures, and labels the s = 1 pull
    stuck = next(j for j in result.jobs if j.summary.get("state") == "immobilised")
    entry = re.search(rf'<a [^>]*data-key="{re.escape(stuck.key)}"[^>]*>(.*?)</a>', text).group(1)
    figs = re.findall(r'<span class="v f(\d)">(.*?)</span>(?=<span class="v|$)', entry)
    shown = {int(i): re.sub(r"<[^>]+>", " ", v).split() for i, v in figs}
    assert shown[0] == ["immobilised"] and shown[1] == ["immobilised"]
    assert shown[2][0] == "immobilised" and "s = 1:" in " ".join(shown[2])
    assert "st-immobilised" in entry_class(text, stuck.key)


def test_the_self_propelled_limit_shows_in_every_state(tmp_path):
    """The softest soil crossed is a limit, not a result of the state: an immobilised
    report shows it in the overview and the table as any other does."""
    result = synthetic_default_build(tmp_path)
    _, text = parse(write_index(result, tmp_path, INDEX_COLUMNS))
    fields = re.findall(r'name="figure" id="fig(\d)" value="([^"]+)"', text)
    i = next(int(n) for n, f in fields if f == "minimum_cone_index_self_propelled_kgf_cm2")
    assert ">Softest soil, driven CI* [kgf/cm²]</label>" in text
    assert ">CI* driven [kgf/cm²]</th>" in text
    for state in ("immobilised", "rigid"):
        job = next(j for j in result.jobs if j.summary.get("state") == state)
        value = f"{job.summary['minimum_cone_index_self_propelled_kgf_cm2']:.3g}"
        entry = re.search(rf'<a [^>]*data-key="{re.escape(job.key)}"[^>]*>(.*?)</a>',
                          text).group(1)
        assert re.search(rf'<span class="v f{i}">{re.escape(value)}</span>', entry), entry
        row = re.search(rf'<tr id="{re.escape(job.key)}">(.*?)</tr>', text).group(1)
        assert f">{value}</td>" in row


def entry_class(text, key):
    return re.search(rf'<a class="([^"]+)"[^>]*data-key="{re.escape(key)}"', text).group(1)


def test_table_labels_pull_of_immobilised_rows(tmp_path):
    result = synthetic_default_build(tmp_path)
    _, text = parse(write_index(result, tmp_path, INDEX_COLUMNS))
    stuck = next(j for j in result.jobs if j.summary.get("state") == "immobilised")
    row = re.search(rf'<tr id="{re.escape(stuck.key)}">(.*?)</tr>', text).group(1)
    pull = f"{stuck.summary['max_drawbar_pull_kgf']:.4g}"
    assert re.search(rf'>{pull}<span class="tag">at s = 1</span>', row)
    assert 'title="immobilised (towed): the model gives no value">—' in row      # z′0, R′
    # compact headers, the full description on hover
    assert '<th title="Rut depth z′0, towed">z′0 [cm]</th>' in text


CASES = """case,tire,soil,inflation_pressure [kgf/cm**2],shear_modulus [cm]
baseline,10.00-20-10PR-FG,sandy-loam-w6.9,,
low pressure,10.00-20-10PR-FG,sandy-loam-w6.9,1.0,
broken,10.00-20-10PR-FG,volcanic-clay-w115.5,,-1
big,64x31-25-12PR-G29,volcanic-clay-w115.5,,
"""


def test_cases_share_cells_and_show_their_labels(tmp_path):
    cases = tmp_path / "cases.csv"
    cases.write_text(CASES)
    jobs, refused = case_jobs(cases)
    assert len(refused) == 1 and "shear_modulus" in refused[0]
    assert [split_case(j.subtitle)[1] for j in jobs] == ["baseline", "low pressure", "broken",
                                                        "big"]
    out = tmp_path / "reports"
    results = []
    for i, job in enumerate(jobs):
        html = fake_outputs(out, job)
        if job.key.endswith("broken"):
            results.append(JobResult(job.key, job.title, job.subtitle, "failed",
                                     "InputError: synthetic", html=html))
        else:
            results.append(JobResult(job.key, job.title, job.subtitle, "built", html=html,
                                     summary=synthetic_summary(job.parameters["tire"],
                                                               job.parameters["soil"], i)))
    page, text = parse(write_index(BuildResult(out, results, pdf=False), out, INDEX_COLUMNS))
    # 2 tires × 2 soils in the cases' order; the two sandy-loam cases share one cell
    t1, t2 = paper.tire_label("10.00-20-10PR-FG"), paper.tire_label("64x31-25-12PR-G29")
    s1, s2 = paper.soil_label("sandy-loam-w6.9"), paper.soil_label("volcanic-clay-w115.5")
    cells = {(c["data-row"], c["data-col"]): c for c in page.cells}
    assert list(cells) == [(t1, s1), (t1, s2), (t2, s1), (t2, s2)]
    assert [e["data-key"] for e in cells[t1, s1]["entries"]] == [jobs[0].key, jobs[1].key]
    assert cells[t2, s1]["entries"] == [] and cells[t2, s1]["data-n"] == "0"
    assert cells[t1, s2]["entries"][0]["data-status"] == "failed"
    for label in ("baseline", "low pressure", "broken", "big"):
        assert f'<span class="c">{label}</span>' in text                       # in the cell
        assert f'<td class="case" data-sort="{label}" title="{label}">{label}</td>' in text
    assert "<th title=\"the case label in the cases file\">Case</th>" in text
    assert "InputError: synthetic" in text


def test_unknown_ids_get_their_jobs_named_as_written(tmp_path):
    """A row with an unknown tire or soil id gets its job (titled by the id as written),
    which fails with the input layer's message; the others are planned as usual."""
    cases = tmp_path / "cases.csv"
    cases.write_text("case,tire,soil\ngood,10.00-20-10PR-FG,sandy-loam-w6.9\n"
                     "badtire,14.00-24-99PR-XX,sandy-loam-w6.9\n"
                     "badsoil,10.00-20-10PR-FG,clay\n")
    jobs, refused = case_jobs(cases)
    assert [j.key for j in jobs] == ["001-good", "002-badtire", "003-badsoil"]
    assert [m.split(": ")[:3] for m in refused] == [
        ["row 2", "tire", "'14.00-24-99PR-XX' is not allowed; allowed"],
        ["row 3", "soil", "'clay' is not allowed; allowed"]]
    assert jobs[0].title == paper.tire_label("10.00-20-10PR-FG") != "10.00-20-10PR-FG"
    assert jobs[1].title == "14.00-24-99PR-XX" and jobs[1].parameters["tire"] == "14.00-24-99PR-XX"
    assert split_case(jobs[2].subtitle) == ("clay", "badsoil")
    assert jobs[2].parameters["soil"] == "clay"
    out = tmp_path / "reports"
    results = [JobResult(j.key, j.title, j.subtitle, "failed", f"InputError: {m}",
                         html=fake_outputs(out, j)) for j, m in zip(jobs[1:], refused)]
    results.insert(0, JobResult(jobs[0].key, jobs[0].title, jobs[0].subtitle, "built",
                                html=fake_outputs(out, jobs[0]),
                                summary=synthetic_summary("10.00-20-10PR-FG",
                                                          "sandy-loam-w6.9", 0)))
    page, text = parse(write_index(BuildResult(out, results, pdf=False), out, INDEX_COLUMNS))
    assert "14.00-24-99PR-XX" in text and "&#x27;clay&#x27; is not allowed" in text
    assert [e["data-status"] for e in page.entries] == ["built", "failed", "failed"]


def test_no_overview_without_tire_or_soil(tmp_path):
    result = BuildResult(tmp_path, [JobResult("a", "A", "", "built", summary={"x": 1.0}),
                                    JobResult("b", "B", "", "failed", "boom")], pdf=False)
    _, text = parse(write_index(result, tmp_path, [("x", "X [-]", ".2f")]))
    assert 'class="matrix' not in text and "<th>X [-]</th>" in text and "boom" in text


# --- in a browser -----------------------------------------------------------------------

# Injected into a temp copy of the page only (the product page carries no probe).
PROBE = """<script>
window.addEventListener("load", function () {
  var root = document.documentElement, shown = function (cls) {
    return getComputedStyle(document.querySelector(".matrix " + cls)).display; };
  root.setAttribute("data-scroll-width", root.scrollWidth);
  root.setAttribute("data-inner-width", window.innerWidth);
  root.setAttribute("data-boxes-scrolling", Array.prototype.filter.call(   // scroll in a box
    document.querySelectorAll(".wrap"), function (b) { return b.scrollWidth > b.clientWidth; }
  ).length);
  root.setAttribute("data-f0", shown(".f0")); root.setAttribute("data-f2", shown(".f2"));
  document.querySelector("label[for=fig2]").click();
  root.setAttribute("data-f0-after", shown(".f0"));
  root.setAttribute("data-f2-after", shown(".f2"));
});
</script>"""


@pytest.mark.skipif(CHROMIUM is None, reason="chromium missing (apt-get install chromium)")
@pytest.mark.slow
@pytest.mark.browser
def test_index_fits_a_1366px_window(tmp_path):
    """105 reports (SYNTHETIC summaries, one failed) lay out without horizontal scrolling."""
    out = tmp_path / "reports"
    result = synthetic_default_build(out, {default_jobs()[17].key})
    assert len(result.jobs) == 105
    page = write_index(result, out, INDEX_COLUMNS,
                       title="terra — design reports (Fujimoto 1977), synthetic layout test",
                       extra_links=[("Validation report", "validation/validation.html")])
    from browser import probe_attributes

    attrs = probe_attributes(CHROMIUM, page, PROBE, tmp_path)
    assert "scroll-width" in attrs, attrs
    scroll, inner = int(attrs["scroll-width"]), int(attrs["inner-width"])
    assert scroll <= inner <= 1366, (scroll, inner)
    assert attrs["boxes-scrolling"] == "0"          # nor inside the table's own box
    # the figure selector is CSS: z′0 shown by default, P′ after choosing it
    assert attrs["f0"] != "none" and attrs["f2"] == "none"
    assert attrs["f0-after"] == "none" and attrs["f2-after"] != "none"


def test_pdfs_over_their_page_budget_are_named_with_their_pages(tmp_path):
    """Each report whose PDF is over its job's page budget: named in a line under the
    counts, linked to its row, and marked in its Files cell; none over budget, no line."""
    result = synthetic_default_build(tmp_path)
    within = write_index(result, tmp_path).read_text(encoding="utf-8")
    assert 'class="meta over-budget"' not in within and 'class="over"' not in within
    jobs = result.jobs
    for job, pages in zip(jobs[:3], (6, 5, 7)):
        job.pages, job.page_budget = pages, 5
    jobs[3].pages = 9                                        # no budget: never over it
    text = write_index(result, tmp_path).read_text(encoding="utf-8")
    line = re.search(r'<p class="meta over-budget">(.*?)</p>', text)[1]
    shown = re.sub(r"<[^>]+>", "", line).replace("&gt;", ">")
    assert shown == (f"2 PDFs over their page budget: {jobs[0].key} (6 pages > 5), "
                     f"{jobs[2].key} (7 pages > 5)")
    assert f'href="#{jobs[0].key}"' in line and f'<tr id="{jobs[0].key}">' in text
    assert text.count('<span class="over" title="6 pages; its budget is 5">6 pp</span>') == 1
    assert text.count('class="over"') == 2
