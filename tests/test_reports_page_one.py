"""Page one of a design report: the summary box and the mobility figures behind it."""

import html
import re

import numpy as np
import pytest

from terra.io import paper
from terra.reports import design, page_one, style, text
from terra.units import KGF, KGF_CM2

ELASTIC = {"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2"}
SAMPLES = 400          # enough for the box's ranges; the report uses design.BAND_SAMPLES


def _case(**values):
    case = design.build_case(**values)
    return case, design.design(case)


def _shown(box):
    """The box as a reader sees it: tags dropped, entities decoded, spaces collapsed."""
    return re.sub(r"\s+", " ", html.unescape(re.sub(r"<[^>]+>", " ", box)))


def _first(state):
    for tire in paper.tire_ids():
        for soil in paper.soil_ids():
            case, d = _case(tire=tire, soil=soil)
            if d.towed.state == state:
                return case, d
    raise AssertionError(f"no {state} case in the 13 × 8 matrix")


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("summary-box")


@pytest.fixture(scope="module")
def elastic():
    case, d = _case(**ELASTIC, inflation_pressure="1.2 kgf/cm**2")
    spread = design.result_spread(d, SAMPLES, design.BAND_SEED)
    return case, d, spread, page_one.summary_box(d, case, spread)


@pytest.fixture(scope="module")
def immobilised():
    case, d = _first("immobilised")
    spread = design.result_spread(d, SAMPLES, design.BAND_SEED)
    return case, d, spread, page_one.summary_box(d, case, spread)


def test_box_is_a_self_contained_section(elastic):
    *_, box = elastic
    assert box.startswith('<section class="terra-summary"') and box.endswith("</section>")
    assert "<script" not in box and not re.search(r"(src|href)=", box)
    assert "@import" not in box and "url(" not in box
    assert box.count("<tr") <= 16          # compact: fits one A4 page with the title block


def test_box_shows_the_reports_own_numbers(elastic):
    _, d, spread, box = elastic
    shown = _shown(box)
    assert d.towed.state == "elastic" and "Elastic towed and at 100 % slip" in shown
    expected = [f"{style.number(100 * d.towed.sinkage)} cm",
                f"({style.number(d.towed.sinkage)} m)",
                f"{style.number(d.towed.rolling_resistance / KGF)} kgf",
                f"({style.number(d.towed.rolling_resistance / 1000)} kN)",
                f"{style.number(d.spinning.drawbar_pull / KGF)} kgf",
                f"{style.number(d.spinning.torque / KGF)} kgf·m",
                f"({style.number(d.spinning.torque / 1000)} kN·m)",
                f"{d.towed.critical_pressure / KGF_CM2:.3g} kgf/cm²"]
    for name, i, scale, unit in (("sinkage", 0, 100, "cm"),
                                 ("rolling_resistance", 0, 1 / KGF, "kgf"),
                                 ("drawbar_pull", 1, 1 / KGF, "kgf"),
                                 ("torque", 1, 1 / KGF, "kgf·m")):
        lo, _, hi = spread.percentiles[name][i] * scale
        expected.append(f"5–95 %: {style.number(lo)} – {style.number(hi)} {unit}")
    best_p, best_r = design.least_resistance_pressure(d)
    expected += [f"{best_p / KGF_CM2:.3g} kgf/cm²", f"R′ = {style.number(best_r / KGF)} kgf"]
    expected.append(f"{style.percent(spread.probabilities['immobilised'][0])} towed, "
                    f"{style.percent(spread.probabilities['immobilised'][1])} at 100 % slip")
    for item in expected:
        assert item in shown, item
    # the 5–95 % bands are those of the summary record the index reads
    record = text.summary(d, ELASTIC, spread)
    band = f"{style.number(record['sinkage_p05_cm'])} – {style.number(record['sinkage_p95_cm'])}"
    assert f"5–95 %: {band} cm" in shown
    assert f"{style.number(record['max_load_towed_kgf'])} kgf towed" in shown
    assert record["recommendation"] in shown


def test_recommendation_follows_the_case():
    best_p = None
    sentences = {}
    for label, pressure in (("above", "1.2"), ("below", "0.5")):
        case, d = _case(**ELASTIC, inflation_pressure=f"{pressure} kgf/cm**2")
        facts = text.summary_facts(d)
        best_p = facts["best"][0]
        sentences[label] = text.recommendation(d, facts)
        saving = 1 - facts["best"][1] / d.towed.rolling_resistance
        assert f"by {100 * saving:.0f} %" in sentences[label]
        assert f"towards {best_p / KGF_CM2:.3g} kgf/cm²" in sentences[label]
    assert 0.5 * KGF_CM2 < best_p < 1.2 * KGF_CM2
    assert sentences["above"].startswith("Lower the inflation pressure")
    assert sentences["below"].startswith("Raise the inflation pressure")
    case, d = _case(**ELASTIC, inflation_pressure=f"{best_p} Pa")
    at_best = text.recommendation(d, text.summary_facts(d))
    assert at_best.startswith("At or near its optimum")
    assert len({*sentences.values(), at_best}) == 3


def test_high_stuck_risk_says_reduce_the_load():
    _, d = _case(**ELASTIC, inflation_pressure="1.2 kgf/cm**2")
    limit = design.max_load(d)
    case, near = _case(**ELASTIC, inflation_pressure="1.2 kgf/cm**2",
                       load=f"{0.95 * limit} N")
    spread = design.result_spread(near, SAMPLES, design.BAND_SEED)
    risk = spread.probabilities["immobilised"][0]
    assert near.towed.state == "elastic" and risk >= text.HIGH_STUCK_RISK
    sentence = text.recommendation(near, text.summary_facts(near, spread))
    assert sentence.startswith(f"High stuck risk ({style.percent(risk)}")
    assert f"{style.number(limit / KGF)} kgf" in sentence and "5 % above the load" in sentence


def test_immobilised_case_says_what_would_make_it_mobile(immobilised):
    case, d, spread, box = immobilised
    shown = _shown(box)
    m = design.mobility(d)
    assert "Immobilised towed" in shown and "— immobilised" in shown
    assert f"{style.number(m['max_load'][0] / KGF)} kgf towed · " \
           f"{style.number(m['max_load'][1] / KGF)} kgf at s = 1" in shown
    for i, label in enumerate(("towed", "at s = 1")):
        assert f"Pressures that carry it, {label} " \
               f"{text.pressure_intervals(m['pressures'][i], m['range'])}" in shown
    sentence = text.recommendation(d, text.summary_facts(d, spread))
    assert sentence in shown
    assert f"lower the load to at most {style.number(m['max_load'][0] / KGF)} kgf" in sentence
    record = text.summary(d, case, spread)
    assert record["max_load_towed_kgf"] == pytest.approx(m["max_load"][0] / KGF)
    assert record["max_load_full_slip_kgf"] == pytest.approx(m["max_load"][1] / KGF)
    assert record["mobile_pressures_kgf_cm2"] == text.pressure_ranges_short(m["pressures"][0],
                                                                           m["range"])
    assert record["state"] == "immobilised"        # existing keys unchanged


def _state(d, slip, **si_values):
    return design._predict(d.arguments, slip=slip, **si_values).state


@pytest.mark.parametrize("slip", [0.0, 1.0])
def test_largest_load_is_the_limit(immobilised, slip):
    _, d, *_ = immobilised
    limit = design.max_load(d, slip)
    assert 0 < limit < np.inf
    assert _state(d, slip, load=limit) != "immobilised"
    assert _state(d, slip, load=1.02 * limit) == "immobilised"
    assert _state(d, slip, load=(1 + 1e-5) * limit) == "immobilised"     # the tolerance is tight
    # W(π/2) at the case's own load is not the answer: δ, hence θ2, moves with the load
    if slip == 0.0:
        assert limit < d.value("load")
        assert _state(d, 0.0, load=0.5 * limit) != "immobilised"


def test_largest_load_of_a_mobile_case_is_above_its_load():
    _, d = _case(**ELASTIC, inflation_pressure="1.2 kgf/cm**2")
    limit = design.max_load(d)
    assert limit > d.value("load")
    assert _state(d, 0.0, load=limit) == "elastic"
    assert _state(d, 0.0, load=1.02 * limit) == "immobilised"
    # the capacity reported at the case's load is not the limit (it depends on the load)
    assert not np.isclose(limit, d.towed.load_capacity, rtol=1e-3)


def test_carrying_pressures_are_where_the_load_is_carried(immobilised):
    _, d, *_ = immobilised
    intervals, (low, high) = design.carrying_pressures(d, 0.0)
    grid = design.pressure_grid(d)
    assert (low, high) == (grid[0], grid[-1])
    assert intervals, "the bundled immobilised case chosen is carried at some pressure"
    for a, b in intervals:
        for p in (a, b, 0.5 * (a + b)):
            assert _state(d, 0.0, inflation_pressure=p) != "immobilised"
        if b < high:
            assert _state(d, 0.0, inflation_pressure=1.02 * b) == "immobilised"
        if a > low:
            assert _state(d, 0.0, inflation_pressure=0.98 * a) == "immobilised"
    assert _state(d, 0.0) == "immobilised"                  # the case's own pressure is not


def test_none_in_the_range_when_no_pressure_carries_it():
    case, d = _case(tire="10.00-20-10PR-FG", soil="volcanic-clay-w115.5")
    intervals, (low, high) = design.carrying_pressures(d, 0.0)
    assert d.towed.state == "immobilised" and intervals == []
    shown = _shown(page_one.summary_box(d, case))
    assert f"none in {low / KGF_CM2:.3g}–{high / KGF_CM2:.3g} kgf/cm²" in shown
    assert "at every inflation pressure in" in shown


def test_firm_case_says_no_rut_and_why():
    case, d = _first("firm")
    shown = _shown(page_one.summary_box(d, case))
    limit = design.firm_limit(d)
    assert d.value("load") <= limit
    assert "No rut forms." in shown
    assert f"{style.number(d.value('load') / KGF)} kgf is below the " \
           f"{style.number(limit / KGF)} kgf (2 r b q sin θ2)" in shown
    assert f"q = {d.value('q') / KGF_CM2:.3g} kgf/cm²" in shown
    assert "0 cm (0 m)" in shown                            # z′0 = 0


def test_number_format():
    assert style.number(2600.0) == "2,600" and style.number(1049.7) == "1,050"
    assert style.number(9999.7) == "10,000" and style.number(-0.0123456) == "-0.01235"
    assert style.percent(0.0) == "0 %" and style.percent(0.004) == "<1 %"
    assert style.percent(0.996) == ">99 %" and style.percent(1.0) == "100 %"


STUCK = {"tire": "10.00-20-10PR-FG", "soil": "volcanic-clay-w115.5"}  # at its 2,600 kgf


def test_immobilised_towed_at_every_pressure_names_those_that_carry_it_at_full_slip():
    """No pressure carries the load towed, some do at 100 % slip: the recommendation
    says which, with the numbers of the box's own "Pressures that carry it" rows."""
    case, d = _case(**STUCK)
    facts = text.summary_facts(d)
    m = facts["mobility"]
    (low, high), = m["pressures"][1]
    assert m["pressures"][0] == [] and low == m["range"][0]
    assert high < d.value("inflation_pressure")         # lowering it is the move
    shown = _shown(page_one.summary_box(d, case, facts=facts))
    assert f"Pressures that carry it, at s = 1 pi ≤ {high / KGF_CM2:.3g} kgf/cm²" in shown
    sentence = text.recommendation(d, facts)
    assert sentence in shown
    assert sentence.startswith("Immobilised towed at every inflation pressure in ")
    assert f"lower the load to at most {style.number(m['max_load'][0] / KGF)} kgf" in sentence
    assert sentence.endswith(
        f"; at 100 % slip the soil carries {style.number(d.value('load') / KGF)} kgf if you "
        f"lower the inflation pressure to {high / KGF_CM2:.3g} kgf/cm² or less.")


def test_carried_at_full_slip_at_its_own_pressure_says_so():
    _, d = _case(**STUCK)
    facts = text.summary_facts(d)
    scanned = facts["mobility"]["range"]
    facts["mobility"] = dict(facts["mobility"], pressures=([], [scanned]))
    assert text.recommendation(d, facts).endswith(
        "; at 100 % slip the soil carries 2,600 kgf at this inflation pressure.")


def test_immobilised_at_every_pressure_at_both_slips_keeps_the_advice():
    _, d = _case(**STUCK, load="4000 kgf")
    facts = text.summary_facts(d)
    m = facts["mobility"]
    assert m["pressures"] == ([], []) and d.spinning.state == "immobilised"
    low, high = (p / KGF_CM2 for p in m["range"])
    assert text.recommendation(d, facts) == (
        f"Immobilised towed at every inflation pressure in {low:.3g}–{high:.3g} kgf/cm²: "
        f"lower the load to at most {style.number(m['max_load'][0] / KGF)} kgf, or use a "
        "wider or larger tire.")
