"""Mobility limits, operating slip and tractive efficiency (terra.mobility).

The random cases are synthetic: Table 1's tires on Table 2's soils with load, inflation
pressure and soil strength q drawn at random (seeded), and a random demand.
"""

import re

import numpy as np
import pandas as pd
import pytest

from terra import mobility as mb
from terra.io import cases, paper

from conftest import KGF, KGF_CM2

N = 300


@pytest.fixture(scope="module")
def random_cases(tmp_path_factory):
    rng = np.random.default_rng(19)
    t1 = paper.table1()
    tires = rng.choice(paper.tire_ids(), N)
    own = t1.loc[tires]
    frame = pd.DataFrame({
        "tire": tires, "soil": rng.choice(paper.soil_ids(), N),
        "load [kgf]": own["load"].to_numpy() * rng.uniform(0.25, 2.0, N),
        "inflation_pressure [kgf/cm**2]": own["inflation_pressure"].to_numpy()
        * rng.uniform(0.3, 1.5, N),
        "q [kgf/cm**2]": np.exp(rng.uniform(np.log(0.15), np.log(8.0), N))})
    path = tmp_path_factory.mktemp("mobility") / "random.csv"
    frame.to_csv(path, index=False)
    table = cases.read_cases(path)
    assert table.ok.all()
    args = mb.flat_arguments(cases.model_arguments(table))
    load = args[2]
    sinkage = np.where(rng.uniform(size=N) < 0.3, rng.uniform(0.05, 0.4, N), np.nan)
    demand = mb.Demand(required_pull=rng.choice([0.0, 0.05, 0.2, 0.4], N) * load,
                       maximum_slip=rng.uniform(0.1, 0.35, N), maximum_sinkage=sinkage)
    return args, demand


def test_the_random_cases_cover_every_state(random_cases):
    args, _ = random_cases
    states = set(mb.evaluate(args).state)
    assert states == {"rigid", "elastic", "firm", "immobilised"}


def test_slip_within_the_maximum_decides_as_its_largest_value(random_cases):
    """Self-propelling is "some slip 0 < s ≤ maximum_slip"; terra checks s = maximum_slip,
    which holds because pull, capacity and rut depth are monotone in slip in the model."""
    args, demand = random_cases
    m = len(args[2])
    slips = np.linspace(0.0, 1.0, 21)[1:][None, :] * demand.maximum_slip[:, None]
    for q in (0.2 * KGF_CM2, 1.0 * KGF_CM2, 4.0 * KGF_CM2):
        r = mb.evaluate(args, q=np.full((m, 1), q), slip=slips)
        d = mb.demand_rows(demand, np.arange(m), 2)
        anywhere = (mb.makes_pull(r, d) & mb.within(r.sinkage, d.maximum_sinkage)).any(axis=1)
        assert np.array_equal(anywhere, mb.moves_at(args, demand, np.full(m, q))[1])
        with np.errstate(invalid="ignore"):
            assert not (np.diff(r.net_drawbar_pull, axis=1) < -1e-9 * args[2][:, None]).any()
            assert not (np.diff(r.sinkage, axis=1) > 1e-12).any()


def test_limits_are_where_the_tire_starts_to_move_for_good(random_cases):
    args, demand = random_cases
    q_towed, q_self, notes = mb.limits(args, demand)
    for which, limit in enumerate((q_towed, q_self)):
        inside = np.isfinite(limit) & (limit > mb.Q_SCAN[0] * (1 + 1e-9))
        assert inside.sum() > N // 3
        rows = np.flatnonzero(inside)
        sub = mb.demand_rows(demand, rows, 1)
        sub_args = mb.take(args, rows)
        above = mb.moves_at(sub_args, sub, limit[rows] * (1 + 1e-4))[which]
        below = mb.moves_at(sub_args, sub, limit[rows] * (1 - 1e-4))[which]
        assert above.all() and not below.any()
        # and it moves at every scanned strength above the limit
        q, towed, driven = mb.scan(sub_args, sub)
        mobile = (towed, driven)[which]
        assert mobile[q[None, :] >= limit[rows, None] * (1 + 1e-4)].all()
    never = np.isnan(q_self)
    assert all(any("does not self-propel at the top of the scan" in n for n in notes[i])
               for i in np.flatnonzero(never))


def test_a_limit_is_found_to_a_relative_1e_6(random_cases):
    """The bisection brackets the limit to better than 1e-6 of q."""
    args, demand = random_cases
    rows = np.arange(40)
    sub_args, sub = mb.take(args, rows), mb.demand_rows(demand, rows, 1)
    q_towed, _, _ = mb.limits(sub_args, sub)
    inside = np.flatnonzero(np.isfinite(q_towed) & (q_towed > mb.Q_SCAN[0] * 1.0001))
    pick = mb.take(sub_args, inside)
    d = mb.demand_rows(sub, inside, 1)
    assert mb.moves_at(pick, d, q_towed[inside] * (1 + 1e-6))[0].all()
    assert not mb.moves_at(pick, d, q_towed[inside] * (1 - 1e-6))[0].any()


def test_operating_slip_is_the_first_slip_that_makes_the_pull(random_cases):
    args, demand = random_cases
    slip, efficiency, notes = mb.operating_point(args, demand)
    found = np.flatnonzero(np.isfinite(slip) & (slip > 0))
    assert found.size > N // 3
    sub_args = mb.take(args, found)
    d = mb.demand_rows(demand, found, 1)
    at = mb.evaluate(sub_args, slip=slip[found])
    below = mb.evaluate(sub_args, slip=slip[found] - 1e-12)
    assert mb.makes_pull(at, d).all() and not mb.makes_pull(below, d).any()
    jump = below.state == "immobilised"
    assert all(any("jumps" in n for n in notes[i]) for i in found[jump])
    smooth = ~jump
    assert smooth.sum() > N // 4
    np.testing.assert_allclose(at.net_drawbar_pull[smooth], d.required_pull[smooth],
                               rtol=0, atol=1e-9 * KGF)
    none = np.isnan(slip)
    assert all(any("no slip up to 1 gives the required pull" in n for n in notes[i])
               for i in np.flatnonzero(none))
    defined = np.isfinite(efficiency)
    assert defined.sum() > N // 4
    assert ((efficiency[defined] >= 0) & (efficiency[defined] <= 1)).all()
    assert np.isnan(efficiency[demand.required_pull == 0]).all()


def test_the_best_tractive_efficiency_beats_a_fine_scan_and_stays_within_0_and_1(random_cases):
    args, _ = random_cases
    best, at = mb.best_efficiency(args)
    m = len(best)
    slips = np.linspace(0.0, 1.0, 2001)[1:]
    r = mb.evaluate(args, slip=np.broadcast_to(slips, (m, slips.size)))
    scan = mb.tractive_efficiency(r, slips, args[0].diameter[:, None])
    peak = np.where(scan > 0, scan, -np.inf).max(axis=1)
    peak[np.isinf(peak)] = np.nan
    found = np.isfinite(best)
    assert np.array_equal(found, np.isfinite(peak))
    assert ((best[found] > 0) & (best[found] <= 1)).all()
    assert (best[found] >= peak[found] - 1e-12).all()
    assert (best[found] - peak[found] < 1e-3).all()
    again = mb.tractive_efficiency(mb.evaluate(mb.take(args, np.flatnonzero(found)),
                                                slip=at[found]), at[found],
                                   args[0].diameter[found])
    np.testing.assert_allclose(again, best[found], rtol=1e-12)


def _case(**values):
    return cases.model_arguments(cases.resolve_case(values))


def test_a_light_tire_pulling_half_its_load_moves_on_two_bands_of_strength():
    args = _case(tire="10.00-20-10PR-FG", soil="sandy-loam-w12.9", load="650 kgf")
    demand = mb.Demand(required_pull=0.5 * 650 * KGF, maximum_slip=1.0)
    _, q_self, notes = mb.limits(args, demand)
    assert 4.0 < q_self[0] / KGF_CM2 < 4.6
    band = [n for n in notes[0] if "self-propels also on a lower band of strength" in n]
    low, high = map(float, re.search(r"q ≈ ([\d.]+)–([\d.]+) kgf/cm²", band[0]).groups())
    assert 0.3 < low < 0.4 and 2.0 < high < 2.5
    # at 20 % slip the upper band starts far higher and the lower one is gone
    _, q_self, notes = mb.limits(args, mb.Demand(required_pull=0.5 * 650 * KGF))
    assert q_self[0] > 2 * 4.6 * KGF_CM2 and not any("lower band" in n for n in notes[0])


def test_a_case_mobile_at_every_strength_scanned_says_so():
    args = _case(tire="10.00-20-10PR-FG", soil="volcanic-clay-w123.6", load="650 kgf")
    _, q_self, notes = mb.limits(args)
    assert q_self[0] == mb.Q_SCAN[0]
    assert any("self-propels at every strength scanned (q ≥ 0.1 kgf/cm²)" in n for n in notes[0])


def test_a_pull_that_jumps_from_immobilised_is_reported_as_a_jump():
    args = _case(tire="66x43-25-6PR-SupTG", soil="volcanic-clay-w123.6", load="5000 kgf",
                 q="0.2 kgf/cm**2")
    slip, _, notes = mb.operating_point(args)
    below = mb.evaluate(mb.flat_arguments(args), slip=slip - 1e-9)
    assert below.state[0] == "immobilised"
    assert mb.evaluate(mb.flat_arguments(args), slip=slip).net_drawbar_pull[0] > 0.01 * 5000 * KGF
    assert "jumps" in notes[0][0]



def test_a_tire_immobilised_at_every_slip_has_no_efficiency_and_says_why():
    args = _case(tire="10.00-20-10PR-FG", soil="volcanic-clay-w115.5")
    m = mb.mobility(args)
    assert np.isnan(m.maximum_tractive_efficiency[0]) and np.isnan(m.operating_slip[0])
    assert "immobilised at every slip" in m.notes[0]
    assert np.isfinite(m.minimum_q_self_propelled[0])
