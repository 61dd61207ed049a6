"""The peers' mobility limits (terra.crosscheck.minimum_cone_index) against brute force.

The limit of a model is the smallest cone index at which its net pull ratio reaches
required_pull / W at some slip 0 < s ≤ maximum_slip (docs/cross-check.md, "Mobility
limits of the peers"). It is checked against a scan of CI × slip through the forward
equations of terra.equations.cone_index_models, at CI·(1 ± 1e-6), and against the
ceilings and Brixius's peak slip written out here with plain math.

Inputs are synthetic (seeded numpy), not the paper's: tire sizes, deflections and
loads spanning and exceeding Table 1, required ratios 0–0.85, maximum slips 1–100 %.
"""

import math

import numpy as np
import pytest

from terra import crosscheck
from terra.crosscheck import PEER_LIMIT_COLUMNS, VTI_DEEP, minimum_cone_index
from terra.equations import cone_index_limits as limits
from terra.equations import cone_index_models as cim

from conftest import KGF

COLUMN = {key: column for key, (column, _, _) in PEER_LIMIT_COLUMNS.items()}
#: Cases within this of a model's ceiling need a CI beyond any scan; they are left out
#: of the brute-force comparison only.
NEAR_CEILING = 0.01


def random_cases(seed, n):
    """(ρ, s_max, b, d, W, δ, h) for ``n`` synthetic cases, SI."""
    rng = np.random.default_rng(seed)
    d = rng.uniform(0.6, 2.0, n)
    b = d * rng.uniform(0.15, 0.7, n)
    h = b * rng.uniform(0.48, 1.0, n)
    delta = h * rng.uniform(0.05, 0.45, n)
    w = rng.uniform(300.0, 8000.0, n) * KGF
    rho = rng.uniform(0.0, 0.85, n)
    smax = np.exp(rng.uniform(np.log(0.01), 0.0, n))
    return rho, smax, b, d, w, delta, h


def hand_ceiling(key, smax, b, d):
    """Each model's net pull ratio as its numeric → ∞, from the printed equations."""
    if key == "wismer-luth":
        return np.full(np.shape(smax), 0.75 - 0.04)
    if key == "brixius":
        return 0.88 * (1.0 - np.exp(-7.5 * smax))
    return np.minimum(0.5 * np.log10(smax / 0.005) * (1.0 + b / d) ** 0.25, 1.0 - 0.011)


def net_pull_ratio(key, ci, slip, b, d, w, delta, h):
    """The model's net pull ratio through the forward equations (arrays broadcast)."""
    if key == "wismer-luth":
        return cim.wismer_luth_net_pull(cim.wismer_luth_numeric(ci, b, d, w), slip)
    if key == "brixius":
        return cim.brixius_net_traction(cim.brixius_numeric(ci, b, d, w, delta, h), slip)
    nc = cim.vti_numeric(cim.vti_numeric_zero_slip(ci, b, d, w, delta, h), b, d)
    return cim.vti_gross_traction_cap(cim.vti_net_pull(nc, slip, b, d),
                                      cim.vti_motion_resistance(nc))


def best_on_grid(key, ci, smax, case, n_slip):
    """Max over s = s_max·(1..n)/n of the ratio: ci (cases, m) → (cases, m)."""
    _, _, b, d, w, delta, h = (np.asarray(a)[:, None, None] for a in case)
    slip = smax[:, None, None] * np.arange(1, n_slip + 1) / n_slip
    pull = net_pull_ratio(key, ci[:, :, None], slip, b, d, w, delta, h)
    if key != "brixius":
        # Wismer–Luth and VTI do not fall with slip: their best is at s_max.
        assert np.all(np.diff(pull, axis=-1) >= -1e-15)
    return pull.max(axis=-1)


def brute_force(key, case):
    """The first CI of a two-pass geometric scan that reaches ρ, and the one before it.

    Pass 1 scans CI b d / W over 1e-2–1e5 (ratio 1.106), pass 2 the two steps before the
    first reached point of pass 1 (ratio 1.0017), each against the best over a slip
    grid. NaN where nothing in the scan reaches ρ.
    """
    rho, smax, b, d, w = case[:5]
    scale = (w / (b * d))[:, None]
    g1 = np.geomspace(1e-2, 1e5, 160)
    reached = best_on_grid(key, scale * g1, smax, case, 48) >= rho[:, None]
    found = reached.any(axis=1)
    k = np.argmax(reached, axis=1)
    assert not reached[:, 0].any(), "scan starts too high"
    lo = g1[np.maximum(k - 2, 0)]
    ci2 = scale * np.geomspace(lo, g1[k], 120, axis=1)
    reached2 = best_on_grid(key, ci2, smax, case, 200) >= rho[:, None]
    j = np.argmax(reached2, axis=1)
    assert np.all(j[found] >= 1), "pass 2 does not bracket the limit"
    rows = np.arange(len(rho))
    first = np.where(found, ci2[rows, j], np.nan)
    before = np.where(found, ci2[rows, np.maximum(j - 1, 0)], np.nan)
    return first, before


@pytest.fixture(scope="module")
def cases():
    case = random_cases(7, 200)
    return case, minimum_cone_index(case[0] * case[4], *case[1:])


@pytest.mark.parametrize("key", list(PEER_LIMIT_COLUMNS))
def test_limit_matches_a_brute_force_scan(cases, key):
    case, check = cases
    rho, smax, b, d = case[:4]
    far = np.abs(rho - hand_ceiling(key, smax, b, d)) > NEAR_CEILING
    sub = tuple(a[far] for a in case)
    first, before = brute_force(key, sub)
    ci = check.values[COLUMN[key]][far]
    # Both sides of the threshold occur, and both unreachable and reachable cases.
    assert 20 <= np.isnan(first).sum() and 100 <= (~np.isnan(first)).sum()
    np.testing.assert_array_equal(np.isnan(ci), np.isnan(first))
    ok = ~np.isnan(first)
    # The scan's first reached CI truly reaches ρ (a slip grid under-estimates the best),
    # so the limit is at or below it; the one before it is short of ρ on the grid, so the
    # limit is above it but for the grid's under-estimate of Brixius's peak (< 1e-3).
    assert np.all(ci[ok] <= first[ok] * (1 + 1e-12))
    assert np.all(ci[ok] >= before[ok] * (1 - 1e-3))
    assert np.median(first[ok] / before[ok]) < 1.002


@pytest.mark.parametrize("key", list(PEER_LIMIT_COLUMNS))
def test_reached_just_above_the_limit_and_not_just_below(key):
    rho, smax, b, d, w, delta, h = case = random_cases(11, 400)
    ci = minimum_cone_index(rho * w, *case[1:]).values[COLUMN[key]]
    ok = ~np.isnan(ci) & (rho < hand_ceiling(key, smax, b, d) - 1e-3)
    assert ok.sum() > 200
    rho, smax, b, d, w, delta, h, ci = (a[ok] for a in (*case, ci))
    # The slip that shows it reaches: s_max, or Brixius's peak where that is lower.
    if key == "brixius":
        bn = cim.brixius_numeric(ci, b, d, w, delta, h)
        peak = np.log(13.2 * (1 - np.exp(-0.1 * bn)) * np.sqrt(bn)) / 7.5
        witness = np.minimum(peak, smax)
        assert np.all(witness > 0)
    else:
        witness = smax
    up = ci * (1 + 1e-6)
    assert np.all(net_pull_ratio(key, up, witness, b, d, w, delta, h) >= rho)
    # Just below, no slip up to s_max reaches it: not on a fine grid, nor at s_max or the
    # peak slip of Brixius's formula.
    down = ci * (1 - 1e-6)
    slips = np.concatenate([smax[:, None] * np.linspace(1e-4, 1, 1001), witness[:, None]], 1)
    below = net_pull_ratio(key, down[:, None], slips, *(a[:, None] for a in (b, d, w, delta, h)))
    assert np.all(below.max(axis=1) < rho)


def test_at_the_limit_the_ratio_is_met_exactly():
    rho, smax, b, d, w, delta, h = random_cases(3, 300)
    cn = limits.wismer_luth_minimum_numeric(rho, smax)
    bn = limits.brixius_minimum_numeric(rho, smax)
    nc = limits.vti_minimum_numeric(rho, smax, b, d)
    got = {"wismer-luth": cim.wismer_luth_net_pull(cn, smax),
           "brixius": limits.brixius_best_net_traction(bn, smax),
           "vti": cim.vti_gross_traction_cap(cim.vti_net_pull(nc, smax, b, d),
                                             cim.vti_motion_resistance(nc))}
    for key, value in got.items():
        ok = ~np.isnan(value)
        assert ok.sum() > 150, key
        np.testing.assert_allclose(value[ok], rho[ok], rtol=0, atol=1e-12, err_msg=key)
        # NaN exactly where ρ is at or above the ceiling of the printed equations.
        np.testing.assert_array_equal(~ok, rho >= hand_ceiling(key, smax, b, d), err_msg=key)


def test_vti_limit_where_the_gross_traction_cap_binds():
    # At s_max = 1 and ρ = 0.98 the slip term reaches ρ first (Nc ≈ 21) and the cap
    # 1 − MR/W, 5.07/Nc^1.71 + 0.011 ≤ 0.02, decides; at ρ = 0.989 no Nc gives it.
    b, d = 0.367, 1.326
    nc = limits.vti_minimum_numeric(np.array([0.98, 0.989]), 1.0, b, d)
    assert nc[0] == pytest.approx((5.07 / (0.989 - 0.98)) ** (1 / 1.71), rel=1e-14)
    assert cim.vti_net_pull(nc[0], 1.0, b, d) > 0.98 + 1e-3
    assert 1 - cim.vti_motion_resistance(nc[0]) == pytest.approx(0.98, abs=1e-14)
    assert np.isnan(nc[1])
    check = minimum_cone_index(**tire(required_pull=0.989 * 2600 * KGF, maximum_slip=1.0),
                               models=("vti",))
    assert check.notes.item() == ("VTI: net pull ratio never reaches 0.989 at s ≤ 1 "
                                  "(at most 0.989 at any CI)")


def test_ceilings_are_the_printed_equations_at_infinite_numeric():
    smax, b, d = np.array([0.004, 0.05, 0.2, 1.0]), 0.367, 1.326
    np.testing.assert_allclose(limits.wismer_luth_ceiling(smax), 0.71, rtol=1e-15)
    for key, got in (("brixius", limits.brixius_ceiling(smax)),
                     ("vti", limits.vti_ceiling(smax, b, d))):
        np.testing.assert_allclose(got, hand_ceiling(key, smax, b, d), rtol=1e-14)


def test_brixius_peak_slip_is_the_argmax_of_the_net_traction():
    bn = np.geomspace(1.0, 1.5e4, 30)
    slip = np.linspace(0.0, 1.0, 100_001)
    numerical = slip[np.argmax(cim.brixius_net_traction(bn[:, None], slip), axis=1)]
    formula = limits.brixius_peak_slip(bn)
    np.testing.assert_allclose(formula, numerical, rtol=0, atol=1.01e-5)
    assert np.all((formula > 0.03) & (formula < 1))
    hand = [math.log(13.2 * (1 - math.exp(-0.1 * x)) * math.sqrt(x)) / 7.5 for x in bn]
    np.testing.assert_allclose(formula, hand, rtol=1e-13)
    # Below Bn ≈ 0.85 the net traction falls from s = 0 on: s* < 0 and the best slip is 0.
    small = np.array([0.3, 0.8])
    assert np.all(limits.brixius_peak_slip(small) < 0)
    assert np.all(np.argmax(cim.brixius_net_traction(small[:, None], slip), axis=1) == 0)
    np.testing.assert_array_equal(limits.brixius_best_slip(small, 0.2), 0.0)
    np.testing.assert_array_equal(limits.brixius_best_slip(np.array([10.0, 1e4]), 0.2), 0.2)


def tire(**changes):
    """The 14.00-24 10PR tire under 2600 kgf, δ = 7 cm, pulling 0.1 W at up to 20 % slip."""
    w = 2600 * KGF
    case = dict(required_pull=0.1 * w, maximum_slip=0.2, width=0.367, diameter=1.326,
                load=w, deflection=0.07, section_height=0.3582)
    return {**case, **changes}


def test_unreachable_ratio_gives_nan_and_says_why():
    w = 2600 * KGF
    check = minimum_cone_index(**tire(required_pull=[0.69 * w, 0.75 * w]))
    wl, bx, vti = (check.values[COLUMN[k]] for k in ("wismer-luth", "brixius", "vti"))
    assert np.isfinite(wl[0]) and np.isnan(bx[0]) and np.isfinite(vti[0])
    assert np.isnan(wl[1]) and np.isnan(bx[1]) and np.isfinite(vti[1])
    assert check.notes[0] == ("Brixius: net traction ratio never reaches 0.69 at s ≤ 0.2 "
                              "(at most 0.684 at any CI)")
    assert check.notes[1] == (
        "Wismer–Luth: net pull ratio never reaches 0.75 at s ≤ 0.2 (at most 0.71 at any CI); "
        "Brixius: net traction ratio never reaches 0.75 at s ≤ 0.2 (at most 0.684 at any CI)")
    # Below VTI's zero-pull slip floor of 0.5 % no CI gives a pull.
    check = minimum_cone_index(**tire(maximum_slip=0.004, required_pull=0.0))
    assert np.isnan(check.values[COLUMN["vti"]]).all()
    assert "VTI: net pull ratio never reaches 0 at s ≤ 0.004 (at most -0.0515 at any CI)" \
        in check.notes.item()


def test_missing_or_too_small_section_height():
    check = minimum_cone_index(**tire(section_height=[np.nan, 0.05]))
    wl, bx, vti = (check.values[COLUMN[k]] for k in ("wismer-luth", "brixius", "vti"))
    assert np.isfinite(wl).all() and wl[0] == wl[1]
    assert np.isnan(bx[0]) and np.isfinite(bx[1]) and np.isnan(vti).all()
    assert check.notes[0] == "Brixius: needs section_height; VTI: needs section_height"
    assert check.notes[1] == VTI_DEEP


def test_bad_required_pull_or_maximum_slip_empties_the_case_only():
    check = minimum_cone_index(**tire(required_pull=[-1.0, 0.0, 0.0, 0.0],
                                      maximum_slip=[0.2, 0.0, 1.5, 1.0]))
    for column in COLUMN.values():
        assert np.isnan(check.values[column][:3]).all()
        assert np.isfinite(check.values[column][3])
    assert list(check.notes) == ["required_pull = -1 N is not allowed (≥ 0 N)",
                                 "maximum_slip = 0 is not allowed (0 < s ≤ 1)",
                                 "maximum_slip = 1.5 is not allowed (0 < s ≤ 1)", ""]


def test_models_shapes_and_batch_independence():
    assert minimum_cone_index(**tire(), models=("turnage",)).values == {}
    only = minimum_cone_index(**tire(), models=("brixius",))
    assert list(only.values) == ["brixius_minimum_cone_index"] and only.notes.item() == ""
    grid = minimum_cone_index(**tire(required_pull=np.array([[0.0], [1e3], [5e3]]),
                                     maximum_slip=[0.05, 0.1, 0.2, 0.4]))
    assert all(v.shape == (3, 4) for v in grid.values.values()) and grid.notes.shape == (3, 4)
    # More pull, or less slip allowed, needs a firmer soil.
    for v in grid.values.values():
        assert np.all(np.diff(v, axis=0) > 0) and np.all(np.diff(v, axis=1) < 0)
    # Each case's limit does not depend on what it is computed with. Alone means a part
    # of one row, as partitions cut them: a 0-d scalar would take numpy's scalar math
    # path, which on AVX-512 machines differs from the array path in the last bit.
    case = random_cases(5, 300)
    together = minimum_cone_index(case[0] * case[4], *case[1:])
    for i in (0, 17, 123, 299):
        alone = minimum_cone_index(case[0][i:i + 1] * case[4][i:i + 1],
                                   *(a[i:i + 1] for a in case[1:]))
        for column, value in together.values.items():
            np.testing.assert_array_equal(alone.values[column], value[i:i + 1])
        assert alone.notes.item() == together.notes[i]


def test_columns_name_si_pascals_for_every_model_with_a_pull():
    assert set(PEER_LIMIT_COLUMNS) == {k for k in crosscheck.MODEL_KEYS if k != "turnage"}
    assert {unit for _, unit, _ in PEER_LIMIT_COLUMNS.values()} == {"Pa"}


def test_geometric_bracket_steps_each_element_on_its_own():
    from terra.equations._solve import geometric_bracket

    def fun(x, target):
        return x - target, np.ones_like(x)

    lo, hi = geometric_bracket(fun, 1.0, (np.array([3.0, 0.3, 1.0, np.nan, 1e300]),))
    np.testing.assert_array_equal(lo, [2.0, 0.25, 1.0, np.nan, 2.0 ** 996])
    np.testing.assert_array_equal(hi, [4.0, 0.5, 1.0, np.nan, 2.0 ** 997])
    # No sign change within the steps allowed: NaN, the others unaffected.
    lo, hi = geometric_bracket(fun, 1.0, (np.array([3.0, 1e9]),), maxiter=10)
    np.testing.assert_array_equal(lo, [2.0, np.nan])
    np.testing.assert_array_equal(hi, [4.0, np.nan])
