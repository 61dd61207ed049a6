"""The design reports through the real machinery: papermill, nbconvert, Chromium.

Three cases from a cases file: an elastic tire, an immobilised one, and a row with a bad
input that must fail alone; two reports that printed over their page budget as designed;
cases files with odd rows (unknown ids, long labels). Slow (about a minute on two cores);
everything else in the suite stays independent of it.
"""

import csv
import re
import shutil
import subprocess

import numpy as np
import pytest
from support import file_identities

import terra
from terra.reports import build as reports
from terra.io import paper
from terra.io.cases import predict_case
from terra.batch import IndexSpec, build, pdf_available
from terra.units import KGF

CHROMIUM = shutil.which("chromium")

CASES = """case,tire,soil,inflation_pressure [kgf/cm**2],shear_modulus [cm]
elastic,64x31-25-12PR-G29,volcanic-clay-w115.5,0.3,
immobilised,10.00-20-10PR-FG,volcanic-clay-w115.5,,
broken,10.00-20-10PR-FG,sandy-loam-w6.9,,-1
"""
ELASTIC = {"tire": "64x31-25-12PR-G29", "soil": "volcanic-clay-w115.5",
           "inflation_pressure": "0.3 kgf/cm**2"}


# One xdist worker builds this module's reports and test_batch.py's, one after the
# other (each build runs two report processes, each with a Chromium), once.
pytestmark = [pytest.mark.slow, pytest.mark.browser, pytest.mark.xdist_group("reports")]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    root = tmp_path_factory.mktemp("design")
    cases = root / "cases.csv"
    cases.write_text(CASES)
    jobs, refused = reports.case_jobs(cases)
    assert refused == ["row 3: shear_modulus [cm]: '-1' is not allowed; allowed: > 0 cm"]
    spec = IndexSpec(title="test", columns=reports.INDEX_COLUMNS, matrix=reports.INDEX_MATRIX)
    result = build(jobs, root / "reports", n_jobs=2, pdf=pdf_available(), progress=False,
                   extra_fingerprint=reports.fingerprint_extra(cases), index=spec)
    return result, jobs, spec, cases


def _job(result, label):
    return next(j for j in result.jobs if j.key.endswith(label))


def _text(path):
    return re.sub(r"\s+", " ", path.read_text(encoding="utf-8"))


def _pdf_text(path):
    out = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True,
                         text=True, check=True).stdout
    return re.sub(r"\s+", " ", out)


def test_a_bad_row_fails_alone_and_the_index_says_why(built):
    result, *_ = built
    assert [j.status for j in result.jobs] == ["built", "built", "failed"]
    broken = _job(result, "broken")
    assert "shear_modulus" in broken.reason and "-1" in broken.reason
    assert broken.ipynb.exists() and broken.html.exists()     # the error stays readable
    index = _text(result.out_dir / "index.html")
    assert "failed" in index and "shear_modulus" in index


def test_summary_is_terras_own(built):
    result, *_ = built
    summary = _job(result, "elastic").summary
    r0, r1 = predict_case(ELASTIC), predict_case(dict(ELASTIC, slip=1.0))
    assert summary["state"] == r0.state == "elastic"
    np.testing.assert_allclose(summary["sinkage_m"], r0.sinkage, rtol=1e-12)
    np.testing.assert_allclose(summary["rolling_resistance_N"], r0.rolling_resistance,
                               rtol=1e-12)
    np.testing.assert_allclose(summary["max_drawbar_pull_N"], r1.drawbar_pull, rtol=1e-12)
    np.testing.assert_allclose(summary["max_torque_N_m"], r1.torque, rtol=1e-12)
    immobilised = _job(result, "immobilised").summary
    assert immobilised["state"] == "immobilised" and immobilised["sinkage_cm"] is None
    assert immobilised["load_capacity_kgf"] > 0


def _expected_numbers():
    r0, r1 = predict_case(ELASTIC), predict_case(dict(ELASTIC, slip=1.0))
    return [f"{100 * r0.sinkage:.4g}", f"{r0.rolling_resistance / KGF:.4g}",
            f"{r1.drawbar_pull / KGF:.4g}", f"{r1.torque / KGF:.4g}"]


def test_html_shows_terras_numbers_and_figures(built):
    result, *_ = built
    html = _text(_job(result, "elastic").html)
    for number in _expected_numbers():
        assert f">{number}<" in html.replace(" <", "<").replace("> ", ">"), number
    # rut, slip, pressure, load, cross-check, sensitivity, the go/no-go maps
    assert html.count('src="data:image/png;base64,') >= 7
    assert not re.search(r"""(src|href)=["']https?://""", html)


@pytest.mark.skipif(not pdf_available(), reason="Chromium missing (apt-get install chromium)")
def test_pdf_shows_terras_numbers_and_figures(built):
    result, *_ = built
    job = _job(result, "elastic")
    text = _pdf_text(job.pdf)
    for number in _expected_numbers():
        assert f" {number} " in text, number
    assert "$$" not in text and "\\frac" not in text
    images = subprocess.run(["pdfimages", "-list", str(job.pdf)], capture_output=True,
                            text=True, check=True).stdout.splitlines()[2:]
    assert len(images) >= 4
    assert "immobilised" in _pdf_text(_job(result, "immobilised").pdf)


def test_rerun_with_nothing_changed_executes_nothing(built):
    result, jobs, spec, cases = built
    before = {j.key: file_identities(result.out_dir / j.key) for j in result.jobs}
    again = build(jobs, result.out_dir, n_jobs=2, pdf=result.pdf, progress=False,
                  extra_fingerprint=reports.fingerprint_extra(cases), index=spec)
    assert [j.status for j in again.jobs] == ["cached", "cached", "failed"]
    # only the failed one ran again: the others' files are untouched, its own rewritten
    cached, failed = again.jobs[:2], again.jobs[2]
    assert [j.timings for j in cached] == [{}, {}] and failed.timings["execute"] > 0
    for job in cached:
        assert len(before[job.key]) >= 3
        assert file_identities(result.out_dir / job.key) == before[job.key], job.key
    assert file_identities(result.out_dir / failed.key)[failed.ipynb] != \
        before[failed.key][failed.ipynb]


def _wismer_luth_by_hand():
    """Wismer–Luth towed force TF = W (1.2/Cn + 0.04), Cn = CI b d / W, from Tables 1–2 [kgf]."""
    tire, soil = paper.table1().loc[ELASTIC["tire"]], paper.table2().loc[ELASTIC["soil"]]
    load = tire["load"]                                     # kgf
    cn = soil["cone_index"] * (tire["width"] / 10) * (tire["diameter"] / 10) / load  # kgf/cm², cm
    return load * (1.2 / cn + 0.04)


def test_cross_check_section_in_summary_html_and_pdf(built):
    result, *_ = built
    job = _job(result, "elastic")
    r1 = predict_case(dict(ELASTIC, slip=1.0))
    np.testing.assert_allclose(job.summary["max_net_drawbar_pull_N"], r1.net_drawbar_pull,
                               rtol=1e-12)
    assert re.fullmatch(r"\d\.\d\d–\d\.\d\d", job.summary["cross_check_resistance_ratio"])
    expected = f"{_wismer_luth_by_hand():.4g}"
    html = _text(job.html).replace(" <", "<").replace("> ", ">")
    assert "Cross-check against the cone-index models" in html
    assert f">{expected}<" in html, expected
    assert "prediction against prediction" in html and "RCI = CI is an assumption" in html
    if result.pdf:
        text = _pdf_text(job.pdf)
        assert "Cross-check against the cone-index models" in text
        assert f" {expected} " in text, expected
        assert "RCI = CI is an assumption" in text


@pytest.mark.skipif(CHROMIUM is None, reason="chromium missing (apt-get install chromium)")
@pytest.mark.parametrize("page", ["index.html", "report"])
def test_pages_render_in_chromium(built, tmp_path, page):
    import matplotlib.image

    result, *_ = built
    path = result.out_dir / page if page == "index.html" else _job(result, "elastic").html
    flags = [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={tmp_path}/p",
             "--virtual-time-budget=10000"]
    png = tmp_path / "shot.png"
    subprocess.run(flags + [f"--screenshot={png}", "--window-size=1200,1600", path.as_uri()],
                   capture_output=True, timeout=120)
    pixels = matplotlib.image.imread(png)[..., :3]
    assert pixels.std() > 0.05 and (pixels < 0.5).mean() > 0.005       # not blank
    dom = subprocess.run(flags + ["--dump-dom", path.as_uri()], capture_output=True,
                         text=True, timeout=120).stdout
    visible = re.sub(r"<(script|style)[^>]*>.*?</\1>", "", dom, flags=re.S)
    visible = re.sub(r"<annotation[^>]*>.*?</annotation>", "", visible, flags=re.S)
    assert "$$" not in visible and "\\frac" not in re.sub(r"<[^>]+>", "", visible)
    if page == "report":       # the cross-check section, as the browser shows it
        shown = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", visible))
        assert "Cross-check against the cone-index models" in shown
        assert f" {_wismer_luth_by_hand():.4g} " in shown
    if page == "report":
        assert "<math" in dom and "<script" not in dom     # MathML, no script


def test_uncertainty_in_the_report_and_the_summary(built):
    """The 5–95 % column, the Sobol chart, the seed, and the stuck risk up front."""
    from terra import uncertainty
    from terra.io.cases import resolve_case
    from terra.reports.design import BAND_SAMPLES, BAND_SEED

    result, *_ = built
    job = _job(result, "elastic")
    spread = uncertainty.propagate(resolve_case(dict(ELASTIC, slip=0.0)), BAND_SAMPLES, BAND_SEED)
    lo, _, hi = spread.percentiles["sinkage"][0] * 100
    np.testing.assert_allclose([job.summary["sinkage_p05_cm"], job.summary["sinkage_p95_cm"]],
                               [lo, hi], rtol=1e-9)
    assert job.summary["probability_immobilised"] == spread.probabilities["immobilised"][0]
    html = _text(job.html)
    assert "5–95 % (paper)" in html and f"{lo:.4g} – {hi:.4g}" in html
    assert f"seed {BAND_SEED}" in html
    assert "Not drawn" not in html           # every figure drawn, the Sobol chart included
    stuck = _job(result, "immobilised")
    assert stuck.summary["probability_immobilised"] == 1.0
    first = _text(stuck.html)
    shown = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", first))
    # page one's summary box, before the inputs: the stuck risk and what would make it mobile
    assert first.index('class="terra-summary"') < first.index("Inputs")
    assert shown.index("Risk of getting stuck 100 % towed") < shown.index("Inputs")
    assert shown.index("Largest load carried") < shown.index("Inputs")
    assert "Pressures that carry it, towed" in shown
    assert "Risk of getting stuck" not in first[:first.index('class="terra-summary"')]
    assert first.count("Risk of getting stuck") == 1          # cell 2 no longer repeats it
    if result.pdf:
        assert "Risk of getting stuck" in _pdf_text(stuck.pdf)
        assert "Largest load carried" in _pdf_text(stuck.pdf)


# --- pages people read ------------------------------------------------------------------

HEADINGS = ("Inputs", "State", "Calculation sheet", "Results", "How far to trust these numbers",
            "Will it move? The softest soil it crosses",
            "Pictures", "Cross-check against the cone-index models", "Assumptions")
MAX_HTML_BYTES = 400_000
MAX_PDF_PAGES = reports.DESIGN_PAGE_BUDGET


def _pdf_pages(path):
    """The text of each page (pdftotext), as lists of non-empty lines."""
    out = subprocess.run(["pdftotext", "-layout", str(path), "-"], capture_output=True,
                         text=True, check=True).stdout
    return [[ln.strip() for ln in page.splitlines() if ln.strip()] for page in out.split("\f")
            if page.strip()]


def test_html_is_light_script_free_and_described(built):
    result, *_ = built
    for job in result.jobs:
        if job.status == "failed":
            continue
        page = job.html.read_text(encoding="utf-8")
        assert job.html.stat().st_size <= MAX_HTML_BYTES, (job.key, job.html.stat().st_size)
        assert "<script" not in page
        alts = re.findall(r"<img [^>]*?alt=\"([^\"]*)\"", page)
        # every figure described; an immobilised case says why some are not drawn
        assert len(alts) == page.count("<img ") >= (7 if "elastic" in job.key else 2), job.key
        assert all(len(a) > 40 and "no description" not in a for a in alts), alts


@pytest.mark.skipif(not pdf_available(), reason="Chromium missing (apt-get install chromium)")
def test_pdf_page_one_answers_and_no_heading_is_left_alone(built):
    result, *_ = built
    for label in ("elastic", "immobilised"):
        job = _job(result, label)
        pages = _pdf_pages(job.pdf)
        assert len(pages) <= MAX_PDF_PAGES, (label, len(pages))
        # page one carries every number of the summary box
        html = job.html.read_text(encoding="utf-8")
        start = html.index(">", html.index('class="terra-summary"')) + 1   # past its style
        box = html[start:html.index("</section>", start)]
        numbers = set(re.findall(r"\d[\d,]*\.?\d*", re.sub(r"<[^>]+>", " ", box)))
        first = " ".join(pages[0])
        missing = [n for n in numbers if n not in first]
        assert len(numbers) > 10 and not missing, missing
        # the last lines of a page, above the footer, are never a section heading
        for i, page in enumerate(pages[:-1]):
            body = [ln for ln in page if not ln.startswith("terra ")]
            assert body[-1] not in HEADINGS, (label, i + 1, body[-1])


#: Two of the longest design reports, each of another tire and soil: before the mobility
#: section they printed a page over their budget at full width (their Assumptions spilled).
SPILLED = ("23.5-25-12PR-Y103__sandy-loam-w6.9", "66x43-25-6PR-SupTG__volcanic-clay-w103.7")


@pytest.fixture(scope="module")
def spilled(tmp_path_factory):
    jobs = [j for j in reports.default_jobs() if j.key in SPILLED]
    assert [j.page_budget for j in jobs] == [MAX_PDF_PAGES] * len(SPILLED)
    return build(jobs, tmp_path_factory.mktemp("spilled"), n_jobs=2, pdf=pdf_available(),
                 progress=False, index=None, version=terra.__version__)  # as terra reports


@pytest.mark.skipif(not pdf_available(), reason="Chromium missing (apt-get install chromium)")
def test_reports_that_spilled_hold_their_page_budget_whole(spilled):
    """Within six pages, as the build counts them and as poppler does, with every
    section there to its last line."""
    assert [j.status for j in spilled.jobs] == ["built"] * len(SPILLED)
    assert not spilled.over_budget and "over" not in spilled.summary_line()
    for job in spilled.jobs:
        pages = _pdf_pages(job.pdf)
        assert job.pages == len(pages) <= MAX_PDF_PAGES, (job.key, job.pages, len(pages))
        text = " ".join(" ".join(page) for page in pages)
        assert all(heading in text for heading in HEADINGS), job.key
        assert "and the tire's lateral deformation." in " ".join(pages[-1]), job.key  # its end


@pytest.mark.skipif(CHROMIUM is None, reason="chromium missing (apt-get install chromium)")
def test_report_fits_a_1366px_window(built, tmp_path):
    result, *_ = built
    page = _job(result, "elastic").html
    from browser import probe_attributes

    script = ('<script>window.addEventListener("load", function () { var r = '
              'document.documentElement; r.setAttribute("data-scroll-width", r.scrollWidth); '
              'r.setAttribute("data-inner-width", window.innerWidth); });</script>')
    attrs = probe_attributes(CHROMIUM, page, script, tmp_path)
    assert int(attrs["scroll-width"]) <= int(attrs["inner-width"]) <= 1366, attrs


def test_the_softest_soil_crossed_in_summary_index_and_pdf(built):
    """The self-propelled limit: the summary record's is terra.mobility's, the index shows
    it as a column and a figure, page one of the PDF gives it, the maps are described."""
    from terra import mobility
    from terra.equations.cone_index import cone_index_from_radial_stress
    from terra.io.cases import case_arguments, resolve_case

    result, *_ = built
    job = _job(result, "elastic")
    table = resolve_case(ELASTIC)
    limits = mobility.limits(case_arguments(table), mobility.table_demand(table))
    np.testing.assert_allclose(job.summary["minimum_cone_index_self_propelled_Pa"],
                               cone_index_from_radial_stress(limits[1][0]), rtol=1e-12)
    ci = job.summary["minimum_cone_index_self_propelled_kgf_cm2"]
    index = _text(result.out_dir / "index.html")
    assert "CI* driven [kgf/cm²]" in index and f">{ci:.3g}<" in index
    html = _text(job.html)
    assert "Softest soil crossed" in html and "Go/no-go maps" in html
    assert re.search(r'<img [^>]*alt="Two go/no-go maps over cone index', html)
    assert _job(result, "immobilised").summary["minimum_cone_index_self_propelled_kgf_cm2"] > 0
    if result.pdf:
        first = " ".join(_pdf_pages(job.pdf)[0])
        assert "Softest soil crossed" in first and f"{ci:.2f}" in first


def test_unknown_ids_fail_alone_through_terra_reports(tmp_path, capsys, monkeypatch):
    """``terra reports --cases`` with unknown tire and soil ids: each of those rows gets its
    report, which fails with the input layer's message; the good row is built; status 1."""
    from terra import cli

    monkeypatch.setattr(reports, "VALIDATION_NOTEBOOK", tmp_path / "absent.ipynb")  # cases only
    cases = tmp_path / "cases.csv"
    text = ("case,tire,soil\ngood,64x31-25-12PR-G29,volcanic-clay-w115.5\n"
            "badtire,14.00-24-99PR-XX,volcanic-clay-w115.5\nbadsoil,64x31-25-12PR-G29,clay\n")
    cases.write_text(text)
    out = tmp_path / "out"
    code = cli.main(["reports", "--cases", str(cases), "-o", str(out), "--no-pdf",
                     "--jobs", "1"])
    err = capsys.readouterr().err
    assert code == 1 and "Traceback" not in err and "KeyError" not in err, err
    for key, message in (("002-badtire", "tire: '14.00-24-99PR-XX' is not allowed"),
                         ("003-badsoil", "soil: 'clay' is not allowed")):
        assert f"failed: {key}: InputError: {message}" in err, err
        assert (out / key / f"{key}.html").is_file()         # the error stays readable
    assert "row 2: tire: '14.00-24-99PR-XX'" in err and "row 3: soil: 'clay'" in err
    assert (out / "001-good" / "001-good.html").is_file()
    index = _text(out / "index.html")
    assert "14.00-24-99PR-XX" in index and "failed" in index
    assert cases.read_text() == text                          # the cases file untouched


def test_long_labels_build_in_folders_of_their_own_and_keep_their_text(tmp_path, capsys,
                                                                       monkeypatch):
    """Two 300-character labels that differ only at their end, and one whose key is
    KEY_MAX long: each is built in its own folder (a prefix and a hash of the label past
    KEY_MAX, today's name up to it), shows its whole label, and is cached when rebuilt."""
    from terra import cli
    from terra.batch.index import split_case
    from terra.batch.jobs import KEY_MAX, key_for

    monkeypatch.setattr(reports, "VALIDATION_NOTEBOOK", tmp_path / "absent.ipynb")  # cases only
    labels = ["L" * 299 + "a", "L" * 299 + "b", "E" * (KEY_MAX - 4)]
    cases = tmp_path / "cases.csv"
    cases.write_text("case,tire,soil\n" + "".join(f"{label},10.00-20-10PR-FG,volcanic-clay-w115.5\n"
                                                  for label in labels))
    out = tmp_path / "out"
    args = ["reports", "--cases", str(cases), "-o", str(out), "--no-pdf", "--jobs", "2"]
    assert cli.main(args) == 0
    assert "3 reports: 3 built, 0 cached, 0 failed" in capsys.readouterr().err
    keys = [key_for(f"{row:03d}-{label}") for row, label in enumerate(labels, start=1)]
    assert keys[2] == f"003-{labels[2]}" and len(keys[2]) == KEY_MAX     # as named before
    assert len(set(keys)) == 3 and keys[0].startswith("001-LLL") and len(keys[0]) < 100
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(keys)
    summary = {row["key"]: row for row in csv.DictReader((out / "summary.csv").open())}
    for key, label in zip(keys, labels):
        page = (out / key / f"{key}.html").read_text(encoding="utf-8")
        assert f"<p class=\"subtitle\">volcanic clay, w = 115.5 % · case {label}</p>" in page
        assert split_case(summary[key]["subtitle"])[1] == label
    assert cli.main(args) == 0
    assert "3 reports: 0 built, 3 cached, 0 failed" in capsys.readouterr().err
