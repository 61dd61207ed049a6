"""Tests of terra.batch through the real machinery (papermill, nbconvert, Chromium).

One module-scoped build of a small test notebook (two good jobs, one forced failure,
MPLBACKEND=Agg in the parent environment) feeds most tests; rebuild tests work on copies.
PDF and browser tests are skipped only when Chromium is absent (the PDF is the HTML
printed by headless Chromium).
"""

from __future__ import annotations

import concurrent.futures
import json
import math
import os
import re
import shutil
import subprocess
import time
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest
from support import file_identities

from terra.batch import Job, build, pdf_available, render, write_index
from terra.batch.jobs import KEY_MAX, key_for
from terra.batch.kernel import INLINE_BACKEND, IsolatedKernelManager, kernel_env
from terra.batch.notebook import SUMMARY_MIME, summary_bundle, table_bundle
from terra.batch.summary import read_summary

DATA = Path(__file__).parent / "data"
NOTEBOOK = DATA / "reporting_basic.ipynb"
EMPTY = Path(__file__).parents[1] / "notebooks" / "_empty.ipynb"
VERSION = "9.9.9-test"
HAS_PDF = pdf_available()
needs_pdf = pytest.mark.skipif(
    not HAS_PDF, reason=f"PDF tools missing: apt-get install {' '.join(render.pdf_missing_packages())}")
CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="chromium not installed (apt-get install chromium)")
needs_pdftools = pytest.mark.skipif(shutil.which("pdftotext") is None,
                                    reason="pdftotext/pdfimages missing (apt-get install poppler-utils)")


def make_jobs(alpha_load=2.5):
    return [
        Job("alpha", NOTEBOOK, {"load": alpha_load, "label": "alpha"}, "Tire Alpha", "on soil A"),
        Job("beta", NOTEBOOK, {"load": 7.25, "label": "beta"}, "Tire Beta", "on soil B"),
        Job("broken", NOTEBOOK, {"load": 1.0, "label": "gamma", "fail": True}, "Tire Gamma"),
    ]


COLUMNS = [("peak_kN", "Peak [kN]", ".3f"), ("load", "Load [-]"), ("label", "Label")]


# One xdist worker builds this module's reports and test_reports_build.py's, one after
# the other (each build runs two report processes, each with a Chromium), once.
pytestmark = pytest.mark.xdist_group("reports")


@pytest.fixture(scope="module")
def reporting_built(tmp_path_factory):
    """The reference build, run with MPLBACKEND=Agg to prove figures still appear."""
    out = tmp_path_factory.mktemp("reports")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MPLBACKEND", "Agg")
        result = build(make_jobs(), out, n_jobs=2, pdf=True, progress=False, version=VERSION,
                       extra_fingerprint="data-v1")
    return result


def by_key(result):
    return {j.key: j for j in result.jobs}


def html_text(path: Path) -> str:
    """Visible text of an HTML file (script and style contents dropped)."""

    class Text(HTMLParser):
        def __init__(self):
            super().__init__()
            self.parts, self.skip = [], 0

        def handle_starttag(self, tag, attrs):
            self.skip += tag in ("script", "style")

        def handle_endtag(self, tag):
            self.skip -= tag in ("script", "style")

        def handle_data(self, data):
            if not self.skip:
                self.parts.append(data)

    parser = Text()
    parser.feed(path.read_text(encoding="utf-8") if isinstance(path, Path) else path)
    return " ".join(parser.parts)


def pdf_text(path: Path) -> str:
    return subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True,
                          text=True, check=True).stdout


# --- the build ------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.browser
def test_statuses_and_failure_isolated(reporting_built):
    jobs = by_key(reporting_built)
    assert jobs["alpha"].status == jobs["beta"].status == "built"
    assert jobs["broken"].status == "failed"
    assert jobs["broken"].reason.startswith("ValueError: forced failure for gamma")
    assert not reporting_built.ok
    assert reporting_built.summary_line().startswith("3 reports: 2 built, 0 cached, 1 failed")


@pytest.mark.slow
@pytest.mark.browser
def test_parameters_appear_in_html(reporting_built):
    text = html_text(by_key(reporting_built)["alpha"].html)
    assert "peak value 2.5000 for alpha" in text
    assert "Tire Alpha" in text and "on soil A" in text and f"terra {VERSION}" in text


@pytest.mark.slow
@pytest.mark.browser
def test_code_and_removed_cells_hidden_in_html(reporting_built):
    html = by_key(reporting_built)["alpha"].html.read_text()
    for marker in ("CODE_MARKER_SHOULD_NOT_APPEAR", "REMOVED_MARKER_SHOULD_NOT_APPEAR",
                   "n_points = 50", "Parameters", "In&nbsp;[", "display_summary"):
        assert marker not in html


@pytest.mark.slow
@pytest.mark.browser
def test_figure_embedded_in_html_despite_agg(reporting_built):
    html = by_key(reporting_built)["alpha"].html.read_text()
    assert re.search(r'<img [^>]*src="data:image/png;base64,', html)


@pytest.mark.slow
@pytest.mark.browser
def test_table_in_html(reporting_built):
    html = by_key(reporting_built)["alpha"].html.read_text()
    assert 'class="dataframe"' in html and "<caption>Sampled points &amp; values</caption>" in html


@needs_pdf
@needs_pdftools
@pytest.mark.slow
@pytest.mark.browser
def test_pdf_text_figure_table(reporting_built):
    job = by_key(reporting_built)["beta"]
    assert job.pdf and job.pdf.exists()
    text = pdf_text(job.pdf)
    assert "peak value 7.2500 for beta" in text
    assert "Tire Beta" in text and "on soil B" in text and f"terra {VERSION}" in text
    flat = " ".join(text.split())  # the caption wraps at the width of the narrow table
    assert "Sampled points & values" in flat and "p_1%" in text  # the table
    for marker in ("CODE_MARKER_SHOULD_NOT_APPEAR", "REMOVED_MARKER_SHOULD_NOT_APPEAR",
                   "n_points = 50"):
        assert marker not in text
    images = subprocess.run(["pdfimages", "-list", str(job.pdf)], capture_output=True,
                            text=True, check=True).stdout.splitlines()[2:]
    assert any(" image " in line for line in images)


@pytest.mark.slow
@pytest.mark.browser
def test_summary_read_back(reporting_built):
    alpha = by_key(reporting_built)["alpha"]
    assert alpha.summary == {"label": "alpha", "load": 2.5, "peak_kN": 2.5, "n_points": 50,
                             "ok": True}
    assert read_summary(nbformat.read(alpha.ipynb, as_version=4)) == alpha.summary


@pytest.mark.slow
@pytest.mark.browser
def test_summary_tables(reporting_built):
    import csv

    from openpyxl import load_workbook

    out = reporting_built.out_dir
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["key"] for r in rows] == ["alpha", "beta", "broken"]
    assert rows[1]["peak_kN"] == "7.25" and rows[2]["status"] == "failed"
    assert "forced failure" in rows[2]["reason"]
    ws = load_workbook(out / "summary.xlsx").active
    values = list(ws.values)
    assert values[0][:5] == ("key", "title", "subtitle", "status", "reason")
    assert values[1][0] == "alpha" and values[1][values[0].index("peak_kN")] == 2.5


@pytest.mark.slow
@pytest.mark.browser
def test_failed_job_keeps_readable_outputs(reporting_built):
    job = by_key(reporting_built)["broken"]
    nb = nbformat.read(job.ipynb, as_version=4)
    assert nb.metadata.papermill.exception is True
    assert "forced failure for gamma" in html_text(job.html)
    assert job.pdf is None and not (job.ipynb.parent / "broken.pdf").exists()
    assert not (job.ipynb.parent / "fingerprint.json").exists()  # never cached


@pytest.mark.slow
@pytest.mark.browser
def test_index_marks_failure(reporting_built):
    page = (reporting_built.out_dir / "index.html").read_text()
    assert '<tr class="failed" id="broken">' in page
    assert "ValueError: forced failure for gamma" in page
    assert 'href="alpha/alpha.html"' in page
    if HAS_PDF:
        assert 'href="alpha/alpha.pdf"' in page


@pytest.mark.slow
@pytest.mark.browser
def test_no_temp_files_left(reporting_built):
    leftovers = [p for p in reporting_built.out_dir.rglob("*") if ".tmp" in p.name]
    assert leftovers == []


class Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        self.refs += [(tag, k, v) for k, v in attrs if k in ("src", "href") and v]


def external_refs(path: Path) -> list:
    """src/href values that leave the report: web URLs or files outside its folder."""
    parser = Refs()
    text = path.read_text(encoding="utf-8")
    parser.feed(text)
    bad = []
    root = path.parent.parent.resolve()  # the reports folder
    for tag, attr, value in parser.refs:
        if value.startswith(("#", "data:")):
            continue
        if "://" in value or value.startswith("//"):
            bad.append((tag, attr, value))
        elif not (path.parent / value).resolve().is_relative_to(root):
            bad.append((tag, attr, value))
    if "url(http" in text or "@import" in text:
        bad.append(("css", "url", "http"))
    return bad


@pytest.mark.slow
@pytest.mark.browser
def test_html_self_contained(reporting_built):
    for job in reporting_built.jobs:
        assert external_refs(job.html) == []
    assert external_refs(reporting_built.out_dir / "index.html") == []
    html = by_key(reporting_built)["alpha"].html.read_text()
    assert "require.js" not in html and "cdnjs" not in html and "jsdelivr" not in html
    # math is MathML made at build time: no script, and the $ delimiters are consumed
    assert "<math" in html and 'display="block"' in html and "<script" not in html
    text = html_text(html)
    assert "$$" not in text and "$x^2$" not in text and "\\frac" not in text


# --- rebuilds -------------------------------------------------------------------------


def copy_reports(result, tmp_path) -> Path:
    out = tmp_path / "reports"
    shutil.copytree(result.out_dir, out)
    return out


@pytest.mark.slow
@pytest.mark.browser
def test_no_change_rebuild_is_cached_and_runs_nothing(reporting_built, tmp_path,
                                                      monkeypatch):
    out = copy_reports(reporting_built, tmp_path)
    reports = {key: file_identities(out / key) for key in ("alpha", "beta")}
    started = []  # no worker pool, so no kernel, for cached jobs
    monkeypatch.setattr(concurrent.futures.ProcessPoolExecutor, "__init__",
                        lambda self, *a, **kw: started.append(a) or pytest.fail("a pool"))
    result = build(make_jobs()[:2], out, n_jobs=2, progress=False, version=VERSION,
                   extra_fingerprint="data-v1")
    assert [j.status for j in result.jobs] == ["cached", "cached"]
    assert by_key(result)["alpha"].summary["peak_kN"] == 2.5  # summary from the manifest
    assert started == [] and [j.timings for j in result.jobs] == [{}, {}]
    for key, files in reports.items():  # every file of both reports as it was
        assert len(files) >= 3 and file_identities(out / key) == files, key


@pytest.mark.slow
@pytest.mark.browser
def test_failed_job_reruns(reporting_built, tmp_path):
    out = copy_reports(reporting_built, tmp_path)
    result = build(make_jobs()[2:], out, n_jobs=1, pdf=False, progress=False, version=VERSION,
                   extra_fingerprint="data-v1")
    assert result.jobs[0].status == "failed" and result.jobs[0].timings["execute"] > 0


@pytest.mark.slow
@pytest.mark.browser
def test_one_parameter_change_reruns_one_job(reporting_built, tmp_path):
    out = copy_reports(reporting_built, tmp_path)
    result = build(make_jobs(alpha_load=3.0)[:2], out, n_jobs=2, progress=False,
                   version=VERSION, extra_fingerprint="data-v1")
    assert [j.status for j in result.jobs] == ["built", "cached"]
    assert "peak value 3.0000 for alpha" in html_text(result.jobs[0].html)


@pytest.mark.slow
@pytest.mark.browser
def test_extra_fingerprint_change_reruns(reporting_built, tmp_path):
    out = copy_reports(reporting_built, tmp_path)
    jobs = make_jobs()[:1]
    result = build(jobs, out, pdf=HAS_PDF, progress=False, version=VERSION,
                   extra_fingerprint="data-v2")
    assert result.jobs[0].status == "built"


@pytest.mark.slow
@pytest.mark.browser
def test_interrupted_job_is_rebuilt(reporting_built, tmp_path):
    """A kill between the outputs and the manifest leaves no manifest: the job reruns."""
    out = copy_reports(reporting_built, tmp_path)
    (out / "beta" / "fingerprint.json").unlink()
    stale = out / "beta" / ".beta.html.deadbeef.tmp.html"
    stale.write_text("half-written")
    result = build(make_jobs()[:2], out, n_jobs=2, progress=False, version=VERSION,
                   extra_fingerprint="data-v1")
    assert [j.status for j in result.jobs] == ["cached", "built"]
    assert not stale.exists()
    manifest = json.loads((out / "beta" / "fingerprint.json").read_text())
    assert all((out / "beta" / name).exists() for name in manifest["outputs"].values())


@pytest.mark.slow
@pytest.mark.browser
def test_missing_output_invalidates_cache(reporting_built, tmp_path):
    out = copy_reports(reporting_built, tmp_path)
    (out / "alpha" / "alpha.html").unlink()
    result = build(make_jobs()[:1], out, progress=False, version=VERSION,
                   extra_fingerprint="data-v1")
    assert result.jobs[0].status == "built" and result.jobs[0].html.exists()


@pytest.mark.slow
def test_pdf_unavailable_builds_html_only(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(render, "pdf_available", lambda: False)
    monkeypatch.setattr(render, "pdf_missing_packages", lambda: ("chromium",))
    result = build([Job("floor", EMPTY, {}, "Floor")], tmp_path, pdf=True, progress=False)
    assert result.pdf is False and result.jobs[0].status == "built"
    assert result.jobs[0].pdf is None and result.jobs[0].html.exists()
    err = capsys.readouterr().err
    assert ("PDF output disabled (Chromium not found): apt-get install --no-install-recommends "
            "chromium, or set TERRA_CHROMIUM") in err


# --- browser --------------------------------------------------------------------------


def chromium(args, tmp_path, url) -> subprocess.CompletedProcess:
    profile = tmp_path / f"chromium-{time.monotonic_ns()}"
    cmd = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
           "--no-first-run", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", f"--user-data-dir={profile}", *args, url]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90)


@needs_chromium
@pytest.mark.parametrize("page", ["index.html", "alpha/alpha.html"])
@pytest.mark.slow
@pytest.mark.browser
def test_page_renders_in_browser(reporting_built, tmp_path, page):
    import matplotlib.image

    url = (reporting_built.out_dir / page).as_uri()
    png = tmp_path / "shot.png"
    chromium([f"--screenshot={png}", "--window-size=1200,1600", "--virtual-time-budget=5000"],
             tmp_path, url)
    pixels = matplotlib.image.imread(png)[..., :3]
    assert pixels.std() > 0.02 and (pixels < 0.5).mean() > 0.002  # not blank: dark text, lines

    dom = chromium(["--dump-dom", "--virtual-time-budget=5000"], tmp_path, url).stdout
    assert "</html>" in dom
    text = html_text(dom)
    assert "$$" not in text and "$x^2$" not in text  # typeset, delimiters consumed
    if page != "index.html":
        # MathML, typeset by the browser itself: display and inline math, no script
        assert re.search(r'<math[^>]* display="block"', dom)
        assert re.search(r'<math[^>]* display="inline"', dom)
        assert "<script" not in dom


# --- units ----------------------------------------------------------------------------


@pytest.mark.slow
def test_kernel_manager_uses_private_ipc_dir():
    import asyncio

    async def run():
        km = IsolatedKernelManager(kernel_name="python3")
        assert km.transport == "ipc"
        assert Path(km.connection_file).parent == Path(km.private_dir)
        assert km.ip.startswith(km.private_dir)
        await km.start_kernel()
        try:
            assert (Path(km.private_dir) / "kernel.json").exists()
        finally:
            await km.shutdown_kernel(now=True)
        return km.private_dir

    assert not Path(asyncio.run(run())).exists()


def test_kernel_env_overrides_mplbackend():
    env = kernel_env({"MPLBACKEND": "Agg", "PYTHONPATH": "/x"})
    assert env["MPLBACKEND"] == INLINE_BACKEND
    assert env["PYTHONPATH"].split(os.pathsep)[-1] == "/x"


def test_summary_bundle_validates():
    bundle = summary_bundle({"a": 1, "b": float("nan"), "c": "x", "d": True})
    assert bundle[SUMMARY_MIME] == {"a": 1, "b": None, "c": "x", "d": True}
    np = pytest.importorskip("numpy")
    assert summary_bundle({"f": np.float64(2.5)})[SUMMARY_MIME]["f"] == 2.5
    with pytest.raises(TypeError, match="'lst' is a list"):
        summary_bundle({"lst": [1, 2]})


def test_table_bundle_html_and_text():
    pd = pytest.importorskip("pandas")
    df = pd.DataFrame({"W [kN]": [1.23456, math.pi], "note": ["50%", "a_b"]})
    bundle = table_bundle(df, caption="Loads & notes", index=False)
    assert set(bundle) == {"text/html", "text/plain"}     # the PDF prints the HTML
    assert "<caption>Loads &amp; notes</caption>" in bundle["text/html"]
    assert "1.235" in bundle["text/html"] and "3.142" in bundle["text/html"]
    assert "a_b" in bundle["text/plain"]


def test_job_validation(tmp_path):
    with pytest.raises(ValueError, match="appears twice"):
        build([Job("a", EMPTY, {}, "A"), Job("a", EMPTY, {}, "A")], tmp_path, progress=False)
    with pytest.raises(ValueError, match="letters, digits"):
        build([Job("a/b", EMPTY, {}, "A")], tmp_path, progress=False)
    with pytest.raises(ValueError, match="JSON-serialisable"):
        build([Job("a", EMPTY, {"x": object()}, "A")], tmp_path, progress=False)
    with pytest.raises(FileNotFoundError):
        build([Job("a", tmp_path / "missing.ipynb", {}, "A")], tmp_path, progress=False)
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=f"has {KEY_MAX + 1} characters; allowed: at most "
                                         f"{KEY_MAX}"):
        build([Job("a" * (KEY_MAX + 1), EMPTY, {}, "A")], out, progress=False)
    for budget in (0, 2.5, True, "5"):
        with pytest.raises(ValueError, match=f"page_budget = {budget!r} is not allowed"):
            build([Job("a", EMPTY, {}, "A", page_budget=budget)], out, progress=False)
    assert not out.exists()                              # refused before anything was made


def test_a_long_text_gets_a_short_key_of_its_own_and_a_short_one_keeps_its_slug():
    """Past KEY_MAX characters a key is a readable prefix and a hash of the whole text:
    two texts that differ only at their end get two keys, and the same text always the
    same one (so its report is found again, cached). Up to KEY_MAX, the slug as before."""
    a, b = (f"001-{'L' * 299}{end}" for end in "ab")
    assert key_for(a) != key_for(b) and key_for(a) == key_for(a)
    assert key_for(a).startswith("001-LLLL") and len(key_for(a)) < KEY_MAX
    old_slug = lambda text: re.sub(r"[^A-Za-z0-9._-]+", "-", text).strip("-") or "case"  # noqa: E731
    for text in ("001-wet run", "002-Ü ber/alles?", "003-" + "x" * (KEY_MAX - 4), "004-!!!",
                 "005-" + "y. " * 65, "", "é"):
        assert key_for(text) == old_slug(text) and len(key_for(text)) <= KEY_MAX, text


@pytest.mark.slow
@pytest.mark.browser
def test_write_index_columns_and_links(reporting_built, tmp_path):
    path = write_index(reporting_built, reporting_built.out_dir, COLUMNS, title="Fleet",
                       extra_links=[("Validation report", "validation/validation.html")])
    page = path.read_text()
    assert "<th>Peak [kN]</th>" in page and ">2.500<" in page and 'data-sort="2.5"' in page
    assert 'href="validation/validation.html">Validation report</a>' in page


# ---------------------------------------------------------------- refused before any work
# A build that would overwrite one of its inputs, or a folder that cannot be written, is
# refused before the folder is made, locked or written in: the folder is left as it was.

GOOD_CASES = "case,tire,soil\ngood,14.00-24-10PR-FG,volcanic-clay-w98.2\n"


def _tree(folder):
    return {str(p.relative_to(folder)): p.read_bytes() if p.is_file() else None
            for p in sorted(Path(folder).rglob("*"))}


@pytest.mark.parametrize("written", ["a/a.html", "a/a.ipynb", "a/fingerprint.json",
                                     "summary.csv", "index.html"])
def test_build_refuses_an_input_it_would_write(tmp_path, written):
    from terra.files import OutputError

    out = tmp_path / "out"
    (out / "a").mkdir(parents=True)
    target = out / written
    target.write_text("an input")
    os.link(target, tmp_path / "input.csv")                  # the same file by another name
    before = _tree(tmp_path)
    with pytest.raises(OutputError) as caught:
        build([Job("a", EMPTY, {}, "A")], out, progress=False,
              inputs=[("cases file", tmp_path / "input.csv"), ("overrides file", None)])
    assert str(caught.value).startswith(f"{target}: would overwrite the cases file "
                                        f"{tmp_path / 'input.csv'}; allowed: a cases file "
                                        f"that is none of the files written in {out}")
    assert _tree(tmp_path) == before


def _reports(capsys, *argv):
    from terra.cli import main

    code = main(["reports", "--no-pdf", *map(str, argv)])
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return code, err


@pytest.mark.parametrize("name, option", [("summary.csv", "--cases"),
                                          ("summary.xlsx", "--cases"),
                                          ("index.html", "--measured"),
                                          ("summary.csv", "--measured")])
def test_reports_refuses_an_input_among_the_files_it_writes(tmp_path, capsys, name, option):
    out = tmp_path / "reports"
    out.mkdir()
    given = out / name
    given.write_text(GOOD_CASES)
    before = _tree(tmp_path)
    code, err = _reports(capsys, option, given, "-o", out)
    what = "cases file" if option == "--cases" else "measured-data file"
    assert code == 2, err
    assert err.splitlines() == [f"terra reports: error: {given}: would overwrite the {what}; "
                                f"allowed: a {what} that is none of the files written in "
                                f"{out} (summary.csv, summary.xlsx, index.html and each "
                                "report's files)"]
    assert _tree(tmp_path) == before


def test_reports_refuses_a_link_to_its_cases_file(tmp_path, capsys):
    cases = tmp_path / "cases.csv"
    cases.write_text(GOOD_CASES)
    out = tmp_path / "reports"
    out.mkdir()
    os.symlink(cases, out / "summary.csv")
    before = _tree(tmp_path)
    code, err = _reports(capsys, "--cases", cases, "-o", out)
    assert code == 2 and f"{out / 'summary.csv'}: would overwrite the cases file" in err, err
    assert _tree(tmp_path) == before and cases.read_text() == GOOD_CASES


@pytest.mark.parametrize("output, message", [("afile", "afile: is a file, not a folder"),
                                             ("afile/reports", "'{tmp}/afile' is a file")])
def test_reports_folder_that_cannot_be_made_is_refused_at_once(tmp_path, capsys, output,
                                                               message):
    (tmp_path / "afile").write_text("x")
    code, err = _reports(capsys, "-o", tmp_path / output)
    assert code == 2 and message.format(tmp=tmp_path) in err, err
    assert "Errno" not in err and len(err.splitlines()) == 1
    assert sorted(os.listdir(tmp_path)) == ["afile"] and (tmp_path / "afile").read_text() == "x"


def test_reports_folder_that_may_not_be_written_is_refused_at_once(tmp_path, capsys,
                                                                   monkeypatch):
    """As root, permissions stop nobody: what terra asks (os.access) answers no here."""
    from terra import files

    real = os.access
    monkeypatch.setattr(files.os, "access",
                        lambda p, m, **k: False if Path(p) == tmp_path else real(p, m, **k))
    code, err = _reports(capsys, "-o", tmp_path / "reports")
    assert code == 2, err
    assert f"{tmp_path / 'reports'}: permission denied: cannot write in the folder" in err
    assert os.listdir(tmp_path) == []
@pytest.mark.parametrize("n_jobs", [0, -3, 1.5, True, "2"])
def test_n_jobs_below_one_is_refused_before_anything_is_made(n_jobs, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ValueError) as caught:
        build(make_jobs(), out, n_jobs=n_jobs, pdf=False, progress=False)
    assert str(caught.value) == (f"n_jobs = {n_jobs!r} is not allowed; allowed: a whole "
                                 "number of workers ≥ 1, or None for all cores")
    assert not out.exists()


def pdf_page_count(path: Path) -> int:
    """The pages of a PDF as poppler counts them (not as terra does)."""
    info = subprocess.run(["pdfinfo", str(path)], capture_output=True, text=True,
                          check=True).stdout
    return int(re.search(r"^Pages:\s+(\d+)", info, flags=re.M)[1])


@pytest.mark.slow
@pytest.mark.browser
@needs_pdf
@needs_pdftools
def test_a_pdf_over_its_page_budget_is_named_in_the_last_line_and_the_index(tmp_path,
                                                                            capsys):
    """A report of several pages of text with a budget of one page: no tighter print
    fits it, so the build names it with its pages (counted by the build, as poppler
    counts them) in its last line and in the index, again when it is cached. A report
    within its budget and one without a budget are not named."""
    nb = nbformat.v4.new_notebook()
    nb.cells.append(nbformat.v4.new_markdown_cell(
        "\n\n".join(f"Paragraph {i} of a long report." for i in range(100))))
    long = tmp_path / "long.ipynb"
    nbformat.write(nb, long)
    nb.cells[0].source = "One paragraph."
    short = tmp_path / "short.ipynb"
    nbformat.write(nb, short)
    jobs = [Job("long", long, {}, "Long", page_budget=1),
            Job("short", short, {}, "Short", page_budget=1), Job("free", long, {}, "Free")]
    out = tmp_path / "out"
    for status in ("built", "cached"):
        result = build(jobs, out, n_jobs=2, pdf=True, progress=True)
        last = capsys.readouterr().err.strip().splitlines()[-1]
        pages = {j.key: pdf_page_count(j.pdf) for j in result.jobs}
        assert {j.key: j.pages for j in result.jobs} == pages
        assert pages["long"] == pages["free"] > 1 and pages["short"] == 1
        assert [j.status for j in result.jobs] == [status] * 3
        assert [j.key for j in result.over_budget] == ["long"]
        named = f"1 PDF over its page budget: long ({pages['long']} pages > 1)"
        assert last.startswith(f"3 reports: {3 * (status == 'built')} built") and \
            last.endswith(f"; {named} (see {out / 'index.html'})"), last
        index = re.sub(r"\s+", " ", html_text(out / "index.html"))
        assert named in index and "short (" not in index and "free (" not in index
