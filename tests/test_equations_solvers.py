"""The entry-angle solvers: θ0 from eq. 7 (rigid wheel) and θ1 from eq. 19 (elastic tire).

Each is checked over 2·10⁵ random cases at once: the load recomputed from the returned
angle with terra's own ``supported_load`` must match the given load to a relative 1e-10;
the angle must lie in (0, π/2] (rigid) or (θ2, π/2] (elastic); NaN must mean exactly
"load above capacity", with the capacity W(π/2) recomputed here from eqs. 7 and 19.
"""

import threading
import time

import numpy as np
import pytest
from numpy.testing import assert_allclose

from terra.equations import elastic_tire, rigid_wheel

HALF_PI = 0.5 * np.pi
N = 200_000
RESIDUAL = 1e-10


def _loguniform(rng, lo, hi, n):
    return np.exp(rng.uniform(np.log(lo), np.log(hi), n))


def _contacts(rng, n):
    """Wide random (r, b, q, τm, s, K) in SI: ratios far beyond the paper's soils."""
    r = rng.uniform(0.1, 2.0, n)
    b = rng.uniform(0.05, 1.5, n)
    q = _loguniform(rng, 1e3, 1e7, n)
    tau_m = q * _loguniform(rng, 1e-3, 10.0, n)
    s = np.where(rng.random(n) < 0.2, 0.0, np.where(rng.random(n) < 0.2, 1.0, rng.random(n)))
    K = _loguniform(rng, 1e-4, 0.2, n)
    return r, b, q, tau_m, s, K


def _fractions(rng, n):
    """Load over capacity: log-uniform down to 1e-9, and a fifth above 1 (immobilised)."""
    return np.where(rng.random(n) < 0.2, rng.uniform(1.0, 1.5, n),
                    _loguniform(rng, 1e-9, 1.0, n))


def _capacity_rigid(r, b, q, tau_m, s, K):
    """Eq. 7 at θ0 = π/2, written out afresh (1 − (λ + e^(−λπ/2))/(1 + λ²) regrouped
    as (λ² − λ − expm1(−λπ/2))/(1 + λ²) so that it keeps its digits as λ → 0)."""
    lam = s * r / K
    xi = q / tau_m
    return r * b * tau_m * (xi + (lam ** 2 - lam - np.expm1(-lam * HALF_PI)) / (1 + lam ** 2))


def _capacity_elastic(theta2, r, b, q, tau_m, s, K):
    """Eq. 19 at θ1 = π/2, with r′ from eq. 18 and θ0 from eq. 20, written out afresh."""
    theta0 = HALF_PI - theta2
    rp = r * np.sin((HALF_PI + theta2) / 2) / np.sin(theta0 / 2)
    lam = s * rp / K
    xi = q / tau_m
    vers = 2 * np.sin(theta0 / 2) ** 2
    return rp * b * tau_m * (xi * np.sin(theta0) + (lam ** 2 * vers - lam * np.sin(theta0)
                                                    - np.expm1(-lam * theta0)) / (1 + lam ** 2))


# One xdist worker: the module's fixtures computed once.
pytestmark = pytest.mark.xdist_group("solvers")


@pytest.fixture(scope="module")
def rigid_run():
    rng = np.random.default_rng(7)
    r, b, q, tau_m, s, K = _contacts(rng, N)
    capacity = _capacity_rigid(r, b, q, tau_m, s, K)
    load = capacity * _fractions(rng, N)
    load[:1000] = rigid_wheel.supported_load(HALF_PI, *(a[:1000] for a in (r, b, q, tau_m, s, K)))
    theta0, cap = rigid_wheel.entry_angle(load, r, b, q, tau_m, s, K)
    return dict(r=r, b=b, q=q, tau_m=tau_m, s=s, K=K, load=load, capacity=capacity,
                theta0=theta0, cap=cap)


@pytest.fixture(scope="module")
def elastic_run():
    rng = np.random.default_rng(8)
    r, b, q, tau_m, s, K = _contacts(rng, N)
    theta2 = rng.uniform(0.0, 1.0, N) * np.where(rng.random(N) < 0.05, 0.0, 1.0)
    firm = 2 * r * b * q * np.sin(theta2)
    capacity = _capacity_elastic(theta2, r, b, q, tau_m, s, K)
    load = firm + (capacity - firm) * _fractions(rng, N)
    below = rng.random(N) < 0.05
    load[below] = firm[below] * rng.uniform(0.0, 1.0, below.sum())
    load[:1000] = elastic_tire.supported_load(HALF_PI, theta2[:1000],
                                              *(a[:1000] for a in (r, b, q, tau_m, s, K)))
    load = np.where(load > 0, load, capacity * 1e-9)
    theta1, cap = elastic_tire.entry_angle(load, theta2, r, b, q, tau_m, s, K)
    return dict(r=r, b=b, q=q, tau_m=tau_m, s=s, K=K, theta2=theta2, load=load, firm=firm,
                capacity=capacity, theta1=theta1, cap=cap)


def test_rigid_load_residual(rigid_run):
    d = rigid_run
    ok = ~np.isnan(d["theta0"])
    assert ok.sum() > 0.7 * N
    W = rigid_wheel.supported_load(d["theta0"][ok], d["r"][ok], d["b"][ok], d["q"][ok],
                                   d["tau_m"][ok], d["s"][ok], d["K"][ok])
    residual = np.abs(W / d["load"][ok] - 1)
    assert residual.max() <= RESIDUAL, (residual.max(), np.argmax(residual))


def test_rigid_angle_range_and_capacity(rigid_run):
    d = rigid_run
    assert_allclose(d["cap"], d["capacity"], rtol=1e-12)
    stuck = d["load"] > d["cap"]
    assert stuck.sum() > 0.05 * N
    np.testing.assert_array_equal(np.isnan(d["theta0"]), stuck)
    theta0 = d["theta0"][~stuck]
    assert np.all((theta0 > 0) & (theta0 <= HALF_PI))
    # W is flat at π/2 when λ is small (dW/dθ0 = 0 there at s = 0): θ0 to √eps only
    assert_allclose(d["theta0"][:1000], HALF_PI, rtol=0, atol=1e-7)


def test_elastic_load_residual(elastic_run):
    d = elastic_run
    ok = ~np.isnan(d["theta1"]) & (d["load"] > d["firm"])
    assert ok.sum() > 0.7 * N
    W = elastic_tire.supported_load(d["theta1"][ok], d["theta2"][ok], d["r"][ok], d["b"][ok],
                                    d["q"][ok], d["tau_m"][ok], d["s"][ok], d["K"][ok])
    residual = np.abs(W / d["load"][ok] - 1)
    assert residual.max() <= RESIDUAL, (residual.max(), np.flatnonzero(ok)[np.argmax(residual)])


def test_elastic_angle_range_firm_and_capacity(elastic_run):
    d = elastic_run
    assert_allclose(d["cap"], d["capacity"], rtol=1e-12)
    firm = d["load"] <= elastic_tire.firm_load(d["theta2"], d["r"], d["b"], d["q"])
    stuck = ~firm & (d["load"] > d["cap"])
    assert firm.sum() > 0.03 * N and stuck.sum() > 0.05 * N
    np.testing.assert_array_equal(np.isnan(d["theta1"]), stuck)
    np.testing.assert_array_equal(d["theta1"][firm], d["theta2"][firm])
    rutted = ~firm & ~stuck
    theta1 = d["theta1"][rutted]
    assert np.all((theta1 > d["theta2"][rutted]) & (theta1 <= HALF_PI))


EXTREMES = [
    # r, b, q, τm, s, K: huge λ, tiny λ, ξ → 0, ξ → ∞, a tiny narrow wheel on a huge one
    (10.0, 2.0, 1e2, 1e9, 1.0, 1e-12),
    (0.01, 0.01, 1e9, 1e-3, 1.0, 1e3),
    (0.5, 0.3, 1e-6, 1e8, 1e-15, 0.015),
    (0.5, 0.3, 1e8, 1e-6, 0.5, 0.015),
    (1e3, 1e-4, 1.0, 1.0, 1.0, 1e-9),
]
FRACTIONS = np.array([1e-300, 1e-200, 1e-30, 1e-12, 1e-6, 0.5, 1 - 1e-15, 1.0, 1 + 1e-12])


@pytest.mark.timeout(60)  # a solver that does not return fails here, by name
@pytest.mark.parametrize("contact", EXTREMES)
def test_solvers_return_for_extreme_ratios(contact):
    """Far outside any soil: the solvers still return, in range, NaN exactly above their
    capacity. (Load accuracy is not asked here: see the test below.)"""
    r, b, q, tau_m, s, K = contact
    cap = rigid_wheel.supported_load(HALF_PI, *contact)
    loads = cap * FRACTIONS
    theta0, capacity = rigid_wheel.entry_angle(loads, *contact)
    np.testing.assert_array_equal(np.isnan(theta0), loads > capacity)
    ok = ~np.isnan(theta0)
    assert np.all((theta0[ok] > 0) & (theta0[ok] <= HALF_PI))
    for theta2 in (1e-12, 0.3, 1.2):
        firm = 2 * r * b * q * np.sin(theta2)
        cap = elastic_tire.supported_load(HALF_PI, theta2, *contact)
        loads = firm + (cap - firm) * FRACTIONS
        theta1, capacity = elastic_tire.entry_angle(loads, theta2, *contact)
        np.testing.assert_array_equal(np.isnan(theta1), loads > capacity)
        ok = ~np.isnan(theta1)
        assert np.all((theta1[ok] >= theta2) & (theta1[ok] <= HALF_PI))
        np.testing.assert_array_equal(theta1[ok] == theta2, loads[ok] <= firm)


def _eq7_bracket_decimal(theta0, xi, lam):
    """The bracket of eq. 7 in 60-digit decimal arithmetic (Taylor series for sin, cos)."""
    from decimal import Decimal as D, localcontext

    with localcontext() as ctx:
        ctx.prec = 60
        t, x, lam = D(theta0), D(xi), D(lam)

        def series(z, start, step):
            total, term, n = D(0), start, 0
            for _ in range(120):
                total += term
                term = step(term, n)
                n += 1
            return total

        exp = (-lam * t).exp()
        sin = series(t, t, lambda term, n: -term * t * t / ((2 * n + 2) * (2 * n + 3)))
        cos = series(t, D(1), lambda term, n: -term * t * t / ((2 * n + 1) * (2 * n + 2)))
        return float(x * sin + (1 - cos) - (lam * sin - cos + exp) / (1 + lam * lam))


@pytest.mark.parametrize("xi, lam", [(1e-9, 1e-9), (1e-6, 1e-9), (1e-3, 1e-6), (1.0, 0.0),
                                     (0.5, 3.0), (2.0, 500.0)])
@pytest.mark.parametrize("theta0", [HALF_PI, 0.3])
def test_eq7_keeps_its_digits_when_shear_dominates_and_slip_is_small(theta0, xi, lam):
    """W/(r b τm) from eq. 7 to 1e-12 against 60-digit arithmetic.

    With ξ = q/τm ≪ 1 and λ ≪ 1 the bracket is small while its terms are O(1): written
    as vers − (λ sin θ0 + expm1(−λθ0) + vers)/(1 + λ²) it loses the 1 − cos θ0 digits
    (1e-14 of 1 at π/2), so the load, the capacity W(π/2) and with them the solved angles
    are off by 1e-8 relative at ξ = λ = 1e-9 and by 0.1 % at ξ ≈ λ ≈ 1e-14.
    """
    expected = _eq7_bracket_decimal(theta0, xi, lam)
    r, b, tau_m, K = 1.0, 1.0, 1.0, 1.0
    got = rigid_wheel.supported_load(theta0, r, b, xi * tau_m, tau_m, lam * K / r, K)
    assert_allclose(got, expected, rtol=1e-12)
