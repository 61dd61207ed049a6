"""The selection report (terra.reports.selection, notebooks/selection_report.ipynb).

In-process checks of the report's tables and load line against terra.selection.select on
the bundled dumper (3 tires × 2 soils × 5 pressures, one tire that does not move on every
soil), and one real build of the report through ``terra reports --selection``.
"""

import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from terra import machine as machine_model, selection, site as on_site
from terra.batch import pdf_available
from terra.cli import main
from terra.io.site import read_site
from terra.reports import selection as report
from terra.reports.style import percent
from terra.units import KGF_CM2

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
DUMPER = str(EXAMPLES / "dumper.yaml")
SITE = str(EXAMPLES / "site-synthetic.csv")
TIRES = "23.5-25-12PR-Y103,66x43-25-6PR-SupTG,14.00-24-10PR-FG"
SOILS = "sandy-loam-w6.9,volcanic-clay-w98.2"
PRESSURES = "0.8:2.4:0.4 kgf/cm**2"
CHROMIUM = shutil.which("chromium")


@pytest.fixture(scope="module")
def sel():
    sel, there = report.select(*report.prepare(DUMPER, SOILS, TIRES, PRESSURES))
    assert there is None            # no site given
    return sel


def test_the_subset_has_a_ranked_pair_and_an_unranked_tire(sel):
    # what the checks below need of it: a runner-up with a reason, and a tire left out
    assert len(sel.order) == 2 and len(sel.tires) == 3
    assert "Runner-up:" in selection.recommendation(sel)


def test_ranking_table_is_the_selections(sel):
    table = report.ranking_table(sel)
    labels = [selection.tire_label(t) for t in sel.tires]
    rest = [t for t in range(len(sel.tires)) if t not in sel.order]
    assert table["Tire"].tolist() == [labels[t] for t in list(sel.order) + rest]
    assert table["Rank"].tolist() == [1, 2, "—"]
    for row, t in zip(table.itertuples(index=False), sel.order):
        np.testing.assert_allclose(float(row[2]), sel.softest[t] / KGF_CM2, rtol=5e-3)
        np.testing.assert_allclose(float(row[3]), sel.mean_energy[t] / 1000, rtol=5e-3)
    t = rest[0]
    fails = [s for s, c in zip(sel.soils, sel.chosen[t]) if c < 0]
    # Table 2's soils grouped by type, their water contents listed
    assert table["Not on"].iloc[-1] == "; ".join(
        f"{s.ident.split('-w')[0].replace('-', ' ')}, w = {s.ident.split('-w')[1]} %"
        for s in fails) and fails
    assert table["Moves on"].iloc[-1] == f"{len(sel.soils) - len(fails)} of 2 soils"


def test_the_schedule_is_the_chosen_pressures(sel):
    tables = report.schedule_tables(sel)
    assert [n for n, *_ in tables] == [selection.soil_name(s) for s in sel.soils]
    labels = [selection.tire_label(t) for t in sel.tires]
    left_out = 0
    for j, (_, table, sentence) in enumerate(tables):
        shown = [labels.index(n) for n in table["Tire"]]
        assert sorted(shown) == sorted(np.flatnonzero(sel.chosen[:, j] >= 0).tolist())
        for t in set(range(len(labels))) - set(shown):     # named, with why, below it
            assert labels[t] in sentence and sel.why_not(t, j).split(";")[0] in sentence
            left_out += 1
        for row in table.itertuples(index=False):
            t = labels.index(row.Tire)
            np.testing.assert_allclose(float(row[2]), sel.pressures[sel.chosen[t, j]] /
                                       KGF_CM2, rtol=5e-3)
            np.testing.assert_allclose(float(row[4]), sel.energy[t, j] / 1000, rtol=5e-3)
            np.testing.assert_allclose(float(row[6]), sel.minimum_cone_index[t, j] /
                                       KGF_CM2, rtol=5e-3)
            assert float(row[5]) <= sel.machine.maximum_deflection_ratio
    assert left_out >= 1


def test_the_load_line_passes_through_the_machines_own_softest_soil(sel):
    factors, lines = report.load_lines(sel, factors=[0.5, 1.0, 1.5])
    assert list(lines) == [selection.tire_label(sel.tires[t]) for t in sel.order]
    for t in sel.order:
        soil, pressure, ci = lines[selection.tire_label(sel.tires[t])]
        s = [selection.soil_name(x) for x in sel.soils].index(soil)
        # its hardest soil, the one that ranks it, at the chosen pressure there
        np.testing.assert_allclose(sel.minimum_cone_index[t, s], sel.softest[t], rtol=1e-12)
        assert pressure == sel.pressures[sel.chosen[t, s]]
        np.testing.assert_allclose(ci[1], sel.minimum_cone_index[t, s], rtol=1e-6)
        assert ci[0] < ci[1] < ci[2]           # a heavier machine needs a firmer soil
    alt = report.load_lines_alt(factors, lines, sel.machine)
    assert all(name in alt for name in lines) and len(alt) > 100


def test_assumptions_state_the_machines_limits(sel):
    lines = report.assumptions(sel)
    assert lines[:len(machine_model.ASSUMPTIONS)] == list(machine_model.ASSUMPTIONS)
    assert f"δ/h ≤ {sel.machine.maximum_deflection_ratio:.3g}" in " ".join(lines)


def test_selection_options_need_selection_and_a_bad_machine_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["reports", "--soils", "all", "-o", str(out), "--no-pdf"]) == 2
    err = capsys.readouterr().err
    assert "--soils is not allowed without --selection" in err and "Traceback" not in err
    bad = tmp_path / "bad.yaml"
    bad.write_text(Path(DUMPER).read_text().replace("wheels: 2 ", "wheels: 1.5 ", 1))
    assert main(["reports", "--selection", str(bad), "-o", str(out), "--no-pdf"]) == 2
    err = capsys.readouterr().err.strip()
    assert "axle 1: wheels: '1.5' is not allowed" in err and len(err.splitlines()) == 1, err
    assert main(["reports", "--selection", DUMPER, "--pressures", "2:1:0.1 kgf/cm**2",
                 "-o", str(out), "--no-pdf"]) == 2
    assert "--pressures" in capsys.readouterr().err
    assert not (out / "selection").exists()               # nothing built


# --- one real build --------------------------------------------------------------------

@pytest.fixture(scope="module")
def built(tmp_path_factory):
    out = tmp_path_factory.mktemp("selection") / "reports"
    code = main(["reports", "--selection", DUMPER, "--soils", SOILS, "--tires", TIRES,
                 "--pressures", PRESSURES, "--site", SITE, "-o", str(out), "--jobs", "1"]
                + ([] if pdf_available() else ["--no-pdf"]))
    assert code == 0
    return out


def _squeezed(text):
    return re.sub(r"\s+", "", text)


@pytest.mark.slow
@pytest.mark.browser
@pytest.mark.xdist_group("reports")
def test_the_built_report_answers_on_page_one(built, sel, tmp_path):
    html = (built / "selection" / "selection.html").read_text(encoding="utf-8")
    assert "<script" not in html.lower()
    alts = re.findall(r"<img [^>]*?alt=\"([^\"]*)\"", html)
    assert len(alts) == html.count("<img ") == 2 and min(map(len, alts)) > 100, alts
    assert "no-go hatched" in alts[1]     # the site's map, after the load line
    index = (built / "index.html").read_text(encoding="utf-8")
    assert 'href="selection/selection.html"' in index
    if CHROMIUM:
        from browser import probe_attributes

        script = ('<script>window.addEventListener("load", function () { var r = '
                  'document.documentElement; r.setAttribute("data-scroll-width", '
                  'r.scrollWidth); r.setAttribute("data-inner-width", window.innerWidth); '
                  '});</script>')
        attrs = probe_attributes(CHROMIUM, built / "selection" / "selection.html", script,
                                 tmp_path)
        assert int(attrs["scroll-width"]) <= int(attrs["inner-width"]) <= 1366, attrs
    if not pdf_available():
        pytest.skip("Chromium missing (apt-get install chromium): HTML checked only")
    text = subprocess.run(["pdftotext", "-layout", str(built / "selection" / "selection.pdf"),
                           "-"], capture_output=True, text=True, check=True).stdout
    pages = [p for p in text.split("\f") if p.strip()]
    assert len(pages) <= 5, len(pages)
    # the same sentence terra select prints, on page one (line breaks aside)
    assert _squeezed(selection.recommendation(sel)) in _squeezed(pages[0])
    assert "Inflation schedule on" in text and "Softest soil against load" in text
    # the site: its share no-go on page one and in its section, as terra.site computes it
    there = on_site.for_selection(sel, read_site(SITE))
    share = f"no-go on {percent(there.share_no_go)} of its area"
    assert _squeezed(share) in _squeezed(pages[0]) and "On the site" in text
    assert "synthetic example: not measured" in text


def test_with_uncertainty_the_report_says_so_and_its_seed_is_fixed(capsys, tmp_path):
    args = report.prepare(DUMPER, "volcanic-clay-w98.2", "66x43-25-6PR-SupTG",
                          "1.0:1.4:0.4 kgf/cm**2", uncertainty=20)
    a, _ = report.select(*args)
    b, _ = report.select(*args)
    assert a.samples == 20 and a.seed == b.seed == report.SEED
    np.testing.assert_array_equal(a.probability, b.probability)   # a rebuild: the same
    facts = " ".join(report.machine_facts(a))
    assert "over 20 Latin-hypercube samples" in facts and "95th percentile" in facts
    assert main(["reports", "--uncertainty", "20", "-o", str(tmp_path), "--no-pdf"]) == 2
    assert "--uncertainty is not allowed without --selection" in capsys.readouterr().err
    assert main(["reports", "--selection", DUMPER, "--uncertainty", "0", "-o", str(tmp_path),
                 "--no-pdf"]) == 2
    assert "--uncertainty" in capsys.readouterr().err
