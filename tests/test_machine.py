"""A machine on a soil (terra.machine, terra.machine_spread).

The machines are the bundled examples and small synthetic ones on Table 1's tires; the
soils Table 2's, some with q changed (synthetic) to reach every state.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from terra import machine as mc_
from terra import machine_spread as msp
from terra import mobility as mb
from terra.io import cases, paper
from terra.io.machine import Axle, Machine, Spec, bundled_soils, read_machine
from terra.model import predict
from terra.uncertainty import case_ranges, hypercube

from conftest import KGF, KGF_CM2

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SOILS = bundled_soils() + tuple(Spec("soil", s, (("q", q * KGF_CM2),)) for s, q in (
    ("volcanic-clay-w98.2", 0.6), ("volcanic-clay-w123.6", 0.8), ("sandy-loam-w12.9", 1.0),
    ("volcanic-clay-w115.5", 0.45)))
PRESSURES = np.array([0.8, 1.4, 2.2]) * KGF_CM2


def one_wheel(load, driven=True, pull=0.0, slip=0.2, tire="14.00-24-10PR-FG"):
    return Machine("one wheel", (Axle(1, load * KGF, driven, 0, np.nan),),
                   (Spec("tire", tire),), np.nan, (), required_pull=pull * KGF, maximum_slip=slip)


@pytest.fixture(scope="module")
def dumper():
    m = read_machine(EXAMPLES / "dumper.yaml")
    m = replace(m, required_pull=200 * KGF)
    return m, mc_.operate(m, SOILS, PRESSURES)


def flat(a):
    return np.asarray(a).reshape(-1)


# --------------------------------------------------------------------------- one wheel

@pytest.mark.parametrize("load,pull,slip", [(2600, 300, 0.2), (1500, 600, 0.35), (4000, 0, 0.15)])
def test_a_one_wheel_machine_is_terra_mobilitys_wheel_exactly(load, pull, slip):
    machine = one_wheel(load, pull=pull, slip=slip)
    r = mc_.operate(machine, SOILS, PRESSURES)
    args = r.cases.wheels.args[0]
    demand = mb.Demand(required_pull=pull * KGF, maximum_slip=slip)
    own, _, _ = mb.operating_point(args, demand)
    _, q_self, notes = mb.limits(args, demand)
    moving = flat(r.state) == mc_.MOVES
    assert 0 < moving.sum() < moving.size
    assert np.array_equal(flat(r.operating_slip)[moving], own[moving])
    assert not (own[~moving] <= slip).any()
    np.testing.assert_array_equal(flat(r.minimum_q), q_self)
    for mine, theirs in zip(flat(r.notes), notes):
        for n in theirs:
            if "towed" not in n:
                n = n.replace("self-propels", "moves").replace("self-propel", "move")
                assert n.replace("_self_propelled", "") in mine
    te = mb.tractive_efficiency(mb.evaluate(args, slip=np.nan_to_num(own)), own,
                                args[0].diameter)
    te = np.where(moving & (pull > 0), te, np.nan)
    np.testing.assert_allclose(flat(r.tractive_efficiency), te, rtol=1e-12)


def test_a_towed_one_wheel_machine_is_terra_mobilitys_towed_limit():
    r = mc_.operate(one_wheel(2600, driven=False), SOILS, PRESSURES)
    q_towed, _, _ = mb.limits(r.cases.wheels.args[0])
    np.testing.assert_array_equal(flat(r.minimum_q), q_towed)
    towed = mb.moves_towed(mb.evaluate(r.cases.wheels.args[0], slip=0.0), mb.full_demand(None, 1))
    assert np.array_equal(flat(r.state) == mc_.TOWED, towed)
    assert set(flat(r.state)) == {mc_.TOWED, mc_.IMMOBILISED}


def test_the_wheels_are_the_cases_rows_terra_predict_resolves():
    m = read_machine(EXAMPLES / "dumper.yaml")
    r = mc_.machine_cases(m, ["volcanic-clay-w98.2"], np.array([1.2 * KGF_CM2]))
    row = cases.model_arguments(cases.resolve_case({
        "tire": "23.5-25-12PR-Y103", "soil": "volcanic-clay-w98.2", "load": "4500 kgf",
        "inflation_pressure": "1.2 kgf/cm**2"}))
    tire, soil, load, *_ = r.wheels.args[1]
    assert load[0] == pytest.approx(4500 * KGF * np.cos(np.arctan(0.05)), rel=1e-15)
    for a, b in ((tire, row[0]), (soil, row[1])):
        for name in a.__dataclass_fields__:
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), name)


# --------------------------------------------------------------------------- the balance

def test_the_balance_grows_with_slip_so_the_maximum_slip_decides():
    """F(s) never falls as s grows and a wheel once carried stays carried: a machine that
    moves at some s ≤ maximum_slip moves at maximum_slip (the rule terra.machine uses)."""
    loader = read_machine(EXAMPLES / "loader.yaml")
    dumper = read_machine(EXAMPLES / "dumper.yaml")
    slips = np.linspace(0.0, 1.0, 41)
    for machine in (loader, dumper, replace(dumper, grade=0.2)):
        w = mc_.machine_cases(machine, SOILS, PRESSURES).wheels
        rows = np.arange(w.m)
        total, stuck = mc_.balance(w, rows, np.broadcast_to(slips, (w.m, slips.size)))
        with np.errstate(invalid="ignore"):
            assert not (np.diff(total, axis=1) < -1e-9 * machine.weight).any()
        assert not (stuck[:, :, 1:] & ~stuck[:, :, :-1]).any()
        ok = ~stuck.any(axis=0) & (total >= w.demand[:, None])
        within = slips <= machine.maximum_slip
        assert np.array_equal(ok[:, within].any(axis=1), mc_.moves(w, rows)[0])


def test_the_force_balance_holds_at_the_operating_slip_and_fails_just_below(dumper):
    machine, r = dumper
    w = r.cases.wheels
    slip = flat(r.operating_slip)
    rows = np.flatnonzero(slip > 0)
    assert rows.size > 10 and (slip[rows] <= machine.maximum_slip).all()
    total, stuck = mc_.balance(w, rows, slip[rows])
    assert (total >= w.demand[rows]).all() and not stuck.any()
    below, stuck_below = mc_.balance(w, rows, slip[rows] - 1e-12)
    assert not (~stuck_below.any(axis=0) & (below >= w.demand[rows])).any()
    jump = stuck_below.any(axis=0)
    np.testing.assert_allclose(total[~jump], w.demand[rows][~jump], rtol=0,
                               atol=1e-9 * machine.weight)
    np.testing.assert_allclose(flat(r.net_pull)[rows], total, rtol=1e-15)
    assert set(flat(r.state)) >= {mc_.MOVES, mc_.WITHOUT_PULL, mc_.IMMOBILISED}


def test_a_grade_adds_its_share_of_the_weight_and_lightens_every_wheel():
    dumper = read_machine(EXAMPLES / "dumper.yaml")
    beta = np.arctan(dumper.grade)
    r = mc_.operate(dumper, SOILS[:6], PRESSURES)
    w = r.cases.wheels
    np.testing.assert_allclose(w.grade_resistance, dumper.weight * np.sin(beta), rtol=1e-15)
    for a, axle in enumerate(dumper.axles):
        np.testing.assert_allclose(w.args[a][2], axle.load * np.cos(beta), rtol=1e-15)
    # the same as the level machine with lighter wheels and the grade as a pull
    level = replace(dumper, grade=0.0, required_pull=dumper.weight * np.sin(beta), axles=tuple(
        replace(axle, load=axle.load * np.cos(beta)) for axle in dumper.axles))
    s = mc_.operate(level, SOILS[:6], PRESSURES)
    np.testing.assert_array_equal(s.operating_slip, r.operating_slip)
    np.testing.assert_array_equal(s.state == mc_.MOVES, r.state == mc_.MOVES)
    np.testing.assert_array_equal(s.energy_per_metre, r.energy_per_metre)
    np.testing.assert_array_equal(s.minimum_q, r.minimum_q)
    # and climbing costs: no case moves more easily uphill
    flat_r = mc_.operate(replace(dumper, grade=0.0), SOILS[:6], PRESSURES, with_limits=False)
    uphill = flat(r.state) == mc_.MOVES
    assert (flat(flat_r.state)[uphill] == mc_.MOVES).all()
    assert (flat(flat_r.operating_slip)[uphill] <= flat(r.operating_slip)[uphill]).all()


def test_energy_per_metre_is_the_driven_torque_over_the_travel_by_hand(dumper):
    """Σ driven n T′/(r_e (1 − s)), with T′ and θ2 from terra.predict on the axle's own case."""
    machine, r = dumper
    loader = read_machine(EXAMPLES / "loader.yaml")
    for m, result in ((machine, r), (loader, mc_.operate(loader, SOILS[:4], with_limits=False))):
        beta = np.arctan(m.grade)
        for index in zip(*np.nonzero(np.isfinite(result.energy_per_metre))):
            t, s, p = index
            slip = result.operating_slip[index]
            energy = 0.0
            for a, axle in enumerate(m.axles):
                if not axle.driven:
                    continue
                soil = result.cases.soils[s]
                case = {"tire": m.tires[axle.tire].ident, "soil": soil.ident,
                        "load": f"{float(axle.load * np.cos(beta))!r} N",
                        "inflation_pressure": f"{float(result.cases.pressures[p])!r} Pa"}
                case.update({n: f"{v!r} Pa" for n, v in soil.values})
                tire, soil_, load, *_ = cases.model_arguments(cases.resolve_case(case))
                one = predict(tire, soil_, load, slip)
                radius = 0.5 * tire.diameter[0] * np.cos(one.theta2[0])
                energy += axle.wheels * one.torque[0] / (radius * (1 - slip))
            assert result.energy_per_metre[index] == pytest.approx(energy, rel=1e-12)
        assert np.isfinite(result.energy_per_metre).sum() >= 4


def test_tractive_efficiency_is_the_drawbar_power_over_the_axle_power(dumper):
    _, r = dumper
    te, pull, energy = (flat(x) for x in (r.tractive_efficiency, r.drawbar_pull,
                                          r.energy_per_metre))
    found = np.isfinite(te)
    assert found.sum() > 5
    assert ((te[found] > 0) & (te[found] <= 1)).all()
    np.testing.assert_allclose(te[found], pull[found] / energy[found], rtol=1e-15)
    none = read_machine(EXAMPLES / "dumper.yaml")           # no required pull: 0 by definition
    assert np.isnan(mc_.operate(none, SOILS[:3], with_limits=False).tractive_efficiency).all()


# --------------------------------------------------------------------------- the limit

def test_the_limit_brackets_where_the_machine_starts_to_move_for_good(dumper):
    for m, r in (dumper, (None, mc_.operate(read_machine(EXAMPLES / "trailer.yaml"), SOILS))):
        w, q = r.cases.wheels, flat(r.minimum_q)
        rows = np.flatnonzero(np.isfinite(q) & (q > mb.Q_SCAN[0] * 1.0001))
        assert rows.size > 5
        assert mc_.moves(w, rows, q[rows] * (1 + 1e-4))[0].all()
        assert not mc_.moves(w, rows, q[rows] * (1 - 1e-4))[0].any()
        grid = np.geomspace(q[rows] * (1 + 1e-4), mb.Q_SCAN[1], 12).T
        assert mc_.moves(w, rows, grid)[0].all()
        # the axle named is the one stuck just below, or none where the pull falls short
        stuck = mc_.moves(w, rows, q[rows] * (1 - 1e-6))[2]
        np.testing.assert_array_equal(flat(r.limit_axle)[rows], np.where(
            stuck.any(axis=0), np.argmax(stuck, axis=0), -1))
    ci = flat(dumper[1].minimum_cone_index)
    np.testing.assert_allclose(ci, (flat(dumper[1].minimum_q) / KGF_CM2 + 0.6) / 0.7 * KGF_CM2)


# --------------------------------------------------------------------------- states

def test_a_trailer_needs_a_tractor_and_says_how_hard_it_must_pull():
    trailer = read_machine(EXAMPLES / "trailer.yaml")
    r = mc_.operate(trailer, SOILS, with_limits=False)
    state = flat(r.state)
    assert set(state) == {mc_.TOWED, mc_.IMMOBILISED}
    assert np.isnan(r.operating_slip).all() and np.isnan(r.energy_per_metre).all()
    towed = state == mc_.TOWED
    resistance = (r.cases.wheels.wheels[:, None] * r.axles["rolling_resistance"].reshape(2, -1))
    np.testing.assert_allclose(flat(r.towing_force)[towed], resistance.sum(axis=0)[towed],
                               rtol=1e-12)
    assert all("a tractor must pull" in n for n in flat(r.notes)[towed])
    assert (flat(r.limiting_axle)[~towed] >= 0).all()
    uphill = mc_.operate(replace(trailer, grade=0.1), SOILS[:1], with_limits=False)
    level = r.towing_force[0, 0, 0]
    assert uphill.towing_force[0, 0, 0] > level + trailer.weight * np.sin(np.arctan(0.1)) * 0.9


def test_the_loader_moves_only_without_its_push_on_the_wettest_clay():
    loader = read_machine(EXAMPLES / "loader.yaml")
    r = mc_.operate(loader, ["volcanic-clay-w115.5", "volcanic-clay-w98.2"])
    assert r.state[0, :, 0].tolist() == [mc_.WITHOUT_PULL, mc_.MOVES]
    assert "falls short of the required pull, 1500 kgf" in r.notes[0, 0, 0]
    assert np.isnan(r.operating_slip[0, 0, 0]) and r.operating_slip[0, 1, 0] > 0


def test_each_case_of_a_vectorised_call_is_the_case_computed_alone():
    m = read_machine(EXAMPLES / "dumper.yaml")
    tires = ["23.5-25-12PR-Y103", "18.00-25-12PR-PL", "14.00-24-10PR-FG"]
    soils = ["volcanic-clay-w98.2", SOILS[-1]]
    r = mc_.operate(m, soils, PRESSURES, tires)
    assert r.state.shape == (3, 2, 3) and r.axles["sinkage"].shape == (2, 3, 2, 3)
    for t, s, p in [(0, 0, 0), (1, 1, 2), (2, 0, 1)]:
        alone = mc_.operate(m, [soils[s]], PRESSURES[p:p + 1], [tires[t]])
        for name in ("state", "operating_slip", "energy_per_metre", "minimum_q", "notes"):
            assert getattr(alone, name)[0, 0, 0] == getattr(r, name)[t, s, p] or (
                np.isnan(getattr(alone, name)[0, 0, 0]) and np.isnan(getattr(r, name)[t, s, p]))


def test_the_deflection_ratio_is_delta_over_the_section_height(dumper):
    machine, r = dumper
    h = 0.5 * (1617 - 25 * 25.4) / 1000            # (D − rim)/2 of 23.5-25, Table 1
    ratio = r.axles["deflection_ratio"]
    d = r.axles["load"]                            # the deflection grows with the load
    assert (ratio[1] > ratio[0]).all() and (d[1] > d[0]).all()
    r0 = mc_.machine_cases(machine, ["volcanic-clay-w98.2"], PRESSURES[:1])
    delta = predict(*r0.wheels.args[1][:4]).deflection
    assert ratio[1, 0, 0, 0] == pytest.approx(delta[0] / h, rel=1e-12)
    assert np.array_equal(r.deflection_within, (ratio <= 0.35).all(axis=0))
    tight = mc_.operate(replace(machine, maximum_deflection_ratio=0.2), SOILS[:2], PRESSURES,
                        with_limits=False)
    assert not tight.deflection_within[0, :, 0].any() and tight.deflection_within[0, :, 2].all()
    assert "δ/h above maximum_deflection_ratio 0.2 on axle 2" in tight.notes[0, 0, 0]


def test_a_pressure_the_model_cannot_take_leaves_its_cases_empty_and_says_why():
    m = read_machine(EXAMPLES / "dumper.yaml")
    r = mc_.operate(m, SOILS[:2], np.array([-1.0, 1.2]) * KGF_CM2)
    assert (r.state[0, :, 0] == "").all() and np.isnan(r.minimum_q[0, :, 0]).all()
    assert r.notes[0, 0, 0].startswith("outside the model: axle 1: inflation_pressure [Pa]: "
                                       "'-98066.5' is not allowed; allowed: ≥ 0 Pa")
    assert (r.state[0, :, 1] != "").all()


# --------------------------------------------------------------------------- uncertainty

def test_axles_on_one_tire_draw_its_constants_together():
    two = Machine("two tires", (Axle(2, 3000 * KGF, True, 0, np.nan),
                                Axle(2, 3000 * KGF, True, 0, np.nan),
                                Axle(2, 2500 * KGF, False, 1, np.nan)),
                  (Spec("tire", "17.5-25-12PR-Y67A"), Spec("tire", "14.00-24-12PR-Y67A")),
                  1.2 * KGF_CM2, ())
    c = mc_.machine_cases(two, ["volcanic-clay-w98.2", "sandy-loam-w12.9"])
    ranges = case_ranges(c.table)
    columns, index = msp.hypercube_columns(ranges, c.blocks)
    u = hypercube(columns, 64, 3)
    w, bad = msp.sample(c, ranges, u, index, np.arange(2))
    p0 = [w.args[a][0].carcass_pressure for a in range(3)]
    k = [w.args[a][5] for a in range(3)]
    modulus = [w.args[a][1].shear_modulus for a in range(3)]
    np.testing.assert_array_equal(p0[0], p0[1])        # one tire: the same p0 per sample
    assert not np.isclose(p0[0], p0[2] * p0[0].mean() / p0[2].mean()).all()
    np.testing.assert_array_equal(k[0], k[2])          # the model's k: one for all
    np.testing.assert_array_equal(modulus[0], modulus[2])   # the soil's K: one for all
    assert len(columns) == len(ranges.names) + 3       # p0, δ, R0/W of the second tire
    assert bad.shape == (2, 64)


def test_the_probability_of_moving_counts_the_samples_and_the_limit_spreads(dumper):
    machine, _ = dumper
    soils = ["volcanic-clay-w98.2", "volcanic-clay-w115.5", "sandy-loam-w6.9"]
    s = msp.spread(machine, soils, PRESSURES[:2], n=40, seed=5)
    p = s.probability_moves
    assert ((p >= 0) & (p <= 1)).all() and p.shape == (1, 3, 2)
    assert 0 < p.min() < 1 or (p.min() == 0 and p.max() == 1)
    lo, mid, hi = np.moveaxis(s.percentiles["minimum_cone_index"], -1, 0)
    assert (lo <= mid).all() and (mid <= hi).all() and (lo < hi).any()
    # each percentile is one sample's own limit, and the probability is the share moving
    c = mc_.machine_cases(machine, soils[:1], PRESSURES[:1])
    ranges = case_ranges(c.table)
    columns, index = msp.hypercube_columns(ranges, c.blocks)
    w, bad = msp.sample(c, ranges, hypercube(columns, 40, 5), index, np.arange(1))
    own = mc_.limits(w, with_notes=False)[0][~bad[0]]
    assert set(s.percentiles["minimum_q"][0, 0, 0]) <= set(own)
    moving = mc_.moves(w, np.arange(w.m))[0][~bad[0]]
    assert s.probability_moves[0, 0, 0] == moving.mean()
    again = msp.spread(machine, soils[:1], PRESSURES[:1], n=40, seed=5, with_limits=False)
    assert again.probability_moves[0, 0, 0] == s.probability_moves[0, 0, 0]
    assert again.percentiles == {}


def test_a_call_where_no_case_can_be_computed_is_empty_and_says_why():
    m = read_machine(EXAMPLES / "dumper.yaml")
    r = mc_.operate(m, SOILS[:2], np.array([-1.0]) * KGF_CM2)
    assert (r.state == "").all() and np.isnan(r.energy_per_metre).all()
    assert all(n.startswith("outside the model: axle 1") for n in flat(r.notes))
