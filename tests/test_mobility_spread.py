"""How sure the mobility limits are (terra.mobility_spread)."""

import numpy as np
import pytest

from terra import mobility as mb
from terra import mobility_spread as ms
from terra.equations.cone_index import cone_index_from_radial_stress
from terra.io import cases
from terra.uncertainty import case_ranges

from conftest import KGF_CM2

N = 200
SEED = 7


@pytest.fixture(scope="module")
def case():
    table = cases.resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
                                "required_pull": "300 kgf"})
    return table, cases.model_arguments(table), case_ranges(table), mb.table_demand(table)


@pytest.fixture(scope="module")
def spread(case):
    table, *_ = case
    return ms.spread_table(table, N, SEED)


def test_with_95_percent_confidence_is_where_the_probability_reaches_095(case, spread):
    """At the p95 of the self-propelled CI limit, 95 % of the samples self-propel on a soil
    of that CI (eq. 31 with its scatter); just below it, fewer do."""
    _, args, ranges, demand = case
    p05, p50, p95 = spread.percentiles["minimum_cone_index_self_propelled"][0]
    assert p05 < p50 < p95
    ci = np.array([p95 * (1 + 1e-6), p95 * (1 - 1e-6), p05 * (1 + 1e-6), p05 * (1 - 1e-6)])
    p = ms.probability_self_propelled(mb.flat_arguments(args), ranges.repeat(4), demand,
                                      N, SEED, cone_index=ci)
    assert p[0] >= 0.95 > p[1]
    assert p[2] >= 0.05 > p[3]


def test_the_q_limits_spread_over_the_samples_own_limits(case, spread):
    """Each percentile is one sample's own limit, computed apart."""
    _, args, ranges, demand = case
    from terra.uncertainty import hypercube, outside_model, sample_arguments

    u = hypercube(ranges.names, N, SEED)
    sampled = sample_arguments(mb.flat_arguments(args), ranges, u)
    tire, bad = outside_model(sampled[0], sampled[2])
    flat = mb.flat_arguments((tire,) + tuple(sampled[1:]))
    towed, driven, _ = mb.limits(flat, mb.Demand(np.repeat(demand.required_pull, N)))
    for name, own in (("minimum_q_towed", towed), ("minimum_q_self_propelled", driven)):
        lo, mid, hi = spread.percentiles[name][0]
        values = np.sort(own[~bad[0]])
        assert lo in values and mid in values and hi in values
        assert np.mean(values <= hi) >= 0.95 > np.mean(values < hi)
    assert spread.excluded[0] == bad.mean()


def test_the_cone_index_limits_carry_eq_31s_scatter(spread):
    """Without scatter CI* would be eq. 31 inverted at each sample's q*: the spread of the
    CI limit is wider than that of the q limit mapped through the line."""
    q = spread.percentiles["minimum_q_self_propelled"][0]
    ci = spread.percentiles["minimum_cone_index_self_propelled"][0]
    plain = cone_index_from_radial_stress(q)
    assert ci[2] - ci[0] > plain[2] - plain[0]
    assert abs(ci[1] - plain[1]) < 0.5 * KGF_CM2


def test_the_probability_of_self_propelling_on_the_own_soil_counts_the_samples(case, spread):
    _, args, ranges, demand = case
    p = ms.probability_self_propelled(mb.flat_arguments(args), ranges, demand, N, SEED)
    assert p[0] == spread.probability_self_propelled[0]
    assert 0.0 <= p[0] <= 1.0
    # a load the soil cannot carry driven either: no sample self-propels
    heavy = cases.model_arguments(cases.resolve_case(
        {"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w123.6", "load": "9000 kgf",
         "required_pull": "3000 kgf"}))
    assert ms.probability_self_propelled(heavy, ranges, None, N, SEED)[0] < 0.05


def test_rows_with_errors_are_empty_and_the_others_computed(tmp_path):
    path = tmp_path / "cases.csv"
    path.write_text("tire,soil,load [kgf]\n14.00-24-10PR-FG,volcanic-clay-w98.2,2600\n"
                    "14.00-24-10PR-FG,volcanic-clay-w98.2,-1\n", encoding="utf-8")
    table = cases.read_cases(path)
    s = ms.spread_table(table, 50, 3)
    assert np.isfinite(s.percentiles["minimum_q_towed"][0]).all()
    assert np.isnan(s.percentiles["minimum_q_towed"][1]).all()
    assert np.isnan(s.probability_self_propelled[1]) and s.seed == 3


def test_a_sample_that_never_moves_makes_its_percentile_empty():
    table = cases.resolve_case({"tire": "10.00-20-10PR-FG", "soil": "volcanic-clay-w123.6",
                                "required_pull": f"{0.7 * 2600} kgf"})
    s = ms.spread_table(table, 50, 3)
    assert np.isnan(s.percentiles["minimum_q_self_propelled"][0][2])


def test_a_cone_index_limit_is_never_below_the_lines_zero():
    """A large residual of eq. 31 could put CI* below 0.857 kgf/cm², where the line gives
    q ≤ 0 and describes no soil: the limit stops there."""
    table = cases.resolve_case({"tire": "10.00-20-10PR-FG", "soil": "sandy-loam-w12.9",
                                "load": "650 kgf", "inflation_pressure": "1.2 kgf/cm**2"})
    s = ms.spread_table(table, 50, 1)
    low = s.percentiles["minimum_cone_index_self_propelled"][0][0]
    assert low == pytest.approx(0.6 / 0.7 * KGF_CM2, rel=1e-12)   # −0.14 without the floor
