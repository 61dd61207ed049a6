"""Physics tests: terra against Fujimoto (1977) (see docs/model.md), not against itself.

Expected values are derived here from the paper's equations: their identities and limits, and
direct numerical quadrature (scipy.integrate.quad) of integrals (2)–(5) and (24) with
the contact geometry of Fig. 14 built from coordinates, not from terra's formulas.
Regression pins live apart, in test_model_regression.py.
"""

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.integrate import quad

import terra
from terra import Soil, Tire
from terra.equations import cone_index, elastic_tire, rigid_wheel
from terra.io import paper

from conftest import CM, KGF, KGF_CM2, random_cases, take

IDENTITY = 1e-9
QUADRATURE = 1e-7


# ---------------------------------------------------------------- independent references

def _integrate(f, a, b, layer=None, size=1.0):
    """∫a^b f, split near b where the shear has a boundary layer of width ``layer``;
    ``size`` bounds |f|, for an absolute tolerance on integrals that cancel to 0."""
    cuts = [a, b]
    if layer is not None and layer < b - a:
        cuts = [a, b - 40 * layer, b - layer, b] if 40 * layer < b - a else [a, b - layer, b]
    return sum(quad(f, lo, hi, epsabs=1e-14 * size * (b - a), epsrel=1e-12, limit=200)[0]
               for lo, hi in zip(cuts[:-1], cuts[1:]))


def rigid_quadrature(theta0, r, b, q, tau_m, s, K):
    """W, P, R, T, z0 by quadrature of integrals (2)–(5), j = s r (θ0 − θ) (eq. 6)."""
    lam = s * r / K

    def tau(t):
        return tau_m * -np.expm1(-lam * (theta0 - t))

    layer = 1 / lam if lam > 0 else None
    size = q + tau_m
    W = r * b * _integrate(lambda t: q * np.cos(t) + tau(t) * np.sin(t), 0, theta0, layer, size)
    P = r * b * _integrate(lambda t: tau(t) * np.cos(t) - q * np.sin(t), 0, theta0, layer, size)
    R = r * b * _integrate(lambda t: q * np.sin(t), 0, theta0, None, size)
    T = r * r * b * _integrate(tau, 0, theta0, layer, size)
    return W, P, R, T, r * (1 - np.cos(theta0))


def arc_geometry(theta1, theta2, r):
    """Fig. 14 from coordinates (axle O at the origin, x forward, y up).

    A = exit on the undeformed circle θ2 behind the vertical, B = entry θ1 ahead; O′ on
    the vertical through A, equidistant from A and B. Returns O′, r′, θ0 (angle AO′B)
    and the rut depth y_B − y_A.
    """
    ax, ay = -r * np.sin(theta2), -r * np.cos(theta2)
    bx, by = r * np.sin(theta1), -r * np.cos(theta1)
    y = ((bx - ax) ** 2 + by ** 2 - ay ** 2) / (2 * (by - ay))
    r_prime = y - ay
    theta0 = np.arctan2(bx - ax, y - by)
    return (ax, y), r_prime, theta0, by - ay


def elastic_quadrature(theta1, theta2, r, b, q, tau_m, s, K):
    """W, P′ and T′ about O by quadrature over the arc AB of Fig. 14.

    At a point D at angle θ from O′A the tire receives the radial stress q towards O′
    and the shear τ = τm(1 − e^(−λ′(θ0 − θ))), λ′ = s r′/K, along the arc's tangent.
    The torque is the full moment about O of both stresses (the radial one cancels by
    symmetry), so it also checks the lever arm h(θ) of eq. (24).
    """
    (ox, oy), rp, theta0, _ = arc_geometry(theta1, theta2, r)
    lam = s * rp / K

    def parts(t):
        tau = tau_m * -np.expm1(-lam * (theta0 - t))
        fx = tau * np.cos(t) - q * np.sin(t)
        fy = tau * np.sin(t) + q * np.cos(t)
        dx, dy = ox + rp * np.sin(t), oy - rp * np.cos(t)
        return fx, fy, dx * fy - dy * fx

    layer = 1 / lam if lam > 0 else None
    size = q + tau_m
    W = b * rp * _integrate(lambda t: parts(t)[1], 0, theta0, layer, size)
    P = b * rp * _integrate(lambda t: parts(t)[0], 0, theta0, layer, size)
    T = b * rp * _integrate(lambda t: parts(t)[2], 0, theta0, layer, size * (rp + np.hypot(ox, oy)))
    return W, P, T


def random_soil_contact(rng):
    """One random (r, b, q, τm, s, K) in SI over realistic ranges."""
    r = rng.uniform(0.25, 1.0)
    b = rng.uniform(0.15, 1.1)
    q = rng.uniform(0.3, 5.0) * KGF_CM2
    c = rng.uniform(0.0, 0.5) * KGF_CM2
    phi = np.radians(rng.uniform(0.0, 40.0))
    s = rng.choice([0.0, 1e-9, 1.0, rng.uniform(0, 1), rng.uniform(0, 1)])
    K = rng.uniform(0.2, 4.0) * CM
    return r, b, q, c + q * np.tan(phi), s, K


# ---------------------------------------------------------------- closed forms vs quadrature

def test_rigid_closed_forms_match_quadrature(rng):
    for _ in range(200):
        r, b, q, tau_m, s, K = random_soil_contact(rng)
        theta0 = rng.uniform(0.01, 0.5 * np.pi)
        W, P, R, T, z0 = rigid_quadrature(theta0, r, b, q, tau_m, s, K)
        args = (theta0, r, b, q, tau_m, s, K)
        scale = r * b * (q + tau_m)
        assert_allclose(rigid_wheel.supported_load(*args), W, rtol=QUADRATURE)
        assert_allclose(rigid_wheel.drawbar_pull(*args), P, rtol=QUADRATURE,
                        atol=1e-9 * scale)
        assert_allclose(rigid_wheel.rut_resistance(theta0, r, b, q), R, rtol=QUADRATURE)
        assert_allclose(rigid_wheel.driving_torque(theta0, r, b, tau_m, s, K), T,
                        rtol=QUADRATURE, atol=1e-9 * scale * r)
        assert_allclose(rigid_wheel.sinkage(theta0, r), z0, rtol=IDENTITY)


def test_elastic_closed_forms_match_quadrature(rng):
    for i in range(200):
        r, b, q, tau_m, s, K = random_soil_contact(rng)
        theta2 = 0.0 if i % 20 == 0 else rng.uniform(0.002, 0.7)
        theta1 = theta2 + rng.uniform(0.01, 0.5 * np.pi - theta2)
        (ox, oy), r_prime, theta0, depth = arc_geometry(theta1, theta2, r)
        W, P, T = elastic_quadrature(theta1, theta2, r, b, q, tau_m, s, K)
        scale = r_prime * b * (q + tau_m)
        assert_allclose(elastic_tire.contact_angle(theta1, theta2), theta0, rtol=IDENTITY)
        assert_allclose(elastic_tire.deformed_radius(theta1, theta2, r), r_prime, rtol=IDENTITY)
        assert_allclose(elastic_tire.axle_offset(theta1, theta2, r), np.hypot(ox, oy),
                        rtol=IDENTITY, atol=1e-12 * r)
        assert_allclose(elastic_tire.sinkage(theta1, theta2, r), depth, rtol=IDENTITY)
        args = (theta1, theta2, r, b, q, tau_m, s, K)
        assert_allclose(elastic_tire.supported_load(*args), W, rtol=QUADRATURE)
        assert_allclose(elastic_tire.drawbar_pull(*args), P, rtol=QUADRATURE, atol=1e-9 * scale)
        assert_allclose(elastic_tire.rut_resistance(theta1, theta2, r, b, q),
                        r_prime * b * q * (1 - np.cos(theta0)), rtol=IDENTITY)
        assert_allclose(elastic_tire.axle_torque(theta1, theta2, r, b, tau_m, s, K), T,
                        rtol=QUADRATURE, atol=1e-9 * scale * r)


def test_torque_eq28_written_out_matches_eq24():
    """Eq. 28 term by term as printed (no rearrangement) against terra and eq. 24."""
    r, b, q, tau_m, s, K = 0.55, 0.36, 1.41 * KGF_CM2, 0.19 * KGF_CM2, 0.7, 1.5 * CM
    for theta2, theta1 in [(0.05, 0.3), (0.3, 0.9), (0.6, 1.5), (0.01, 0.011)]:
        theta0 = theta1 - theta2
        rp = r * np.sin((theta1 + theta2) / 2) / np.sin(theta0 / 2)
        lam = s * rp / K
        a, cot, e = r * np.sin(theta2), 1 / np.tan(theta0 / 2), np.exp(-lam * theta0)
        bracket = (rp * theta0 - a * np.sin(theta0) * cot + a * (np.cos(theta0) - 1)
                   - rp / lam * (1 - e)
                   + a * cot * (lam * np.cos(theta0) + np.sin(theta0) - lam * e) / (1 + lam ** 2)
                   + a * (lam * np.sin(theta0) - np.cos(theta0) + e) / (1 + lam ** 2))
        expected = b * rp * tau_m * bracket
        got = elastic_tire.axle_torque(theta1, theta2, r, b, tau_m, s, K)
        assert_allclose(got, expected, rtol=1e-9)
        assert_allclose(got, elastic_quadrature(theta1, theta2, r, b, q, tau_m, s, K)[2],
                        rtol=QUADRATURE)


# ---------------------------------------------------------------- identities and limits

@pytest.fixture
def mixed(rng):
    tire, soil, load, slip = random_cases(rng, 4000)
    return tire, soil, load, slip, terra.predict(tire, soil, load, slip)


def test_towed_wheel_pull_is_minus_rut_resistance_and_no_torque(rng):
    tire, soil, load, _ = random_cases(rng, 4000)
    res = terra.predict(tire, soil, load, 0.0)
    rutted = np.isin(res.state, ["rigid", "elastic"])
    assert rutted.sum() > 500 and (res.state == "elastic").sum() > 100
    assert_allclose(res.drawbar_pull[rutted], -res.rut_resistance[rutted], rtol=IDENTITY)
    firm = res.state == "firm"
    assert firm.sum() > 100
    # eq. 28 at λ′ = 0 is a difference of equal terms (−2 r sin θ2 + 2 r sin θ2): zero to
    # rounding, so compare with the torque scale W r rather than demand an exact 0
    known = ~np.isnan(res.torque)
    assert_allclose(res.torque[known], 0.0, atol=1e-13 * (load * tire.diameter).max())
    np.testing.assert_array_equal(res.drawbar_pull[firm], 0.0)


def test_exit_angle_zero_is_the_rigid_wheel(rng):
    for _ in range(100):
        r, b, q, tau_m, s, K = random_soil_contact(rng)
        theta1 = rng.uniform(0.01, 0.5 * np.pi)
        assert_allclose(elastic_tire.deformed_radius(theta1, 0.0, r), r, rtol=1e-15)
        assert_allclose(elastic_tire.axle_torque(theta1, 0.0, r, b, tau_m, s, K),
                        rigid_wheel.driving_torque(theta1, r, b, tau_m, s, K), rtol=1e-12)
        for name in ("supported_load", "drawbar_pull"):
            assert_allclose(getattr(elastic_tire, name)(theta1, 0.0, r, b, q, tau_m, s, K),
                            getattr(rigid_wheel, name)(theta1, r, b, q, tau_m, s, K),
                            rtol=1e-12)


def test_rut_resistance_is_b_q_z_and_rut_depth_geometry(mixed):
    tire, soil, load, slip, res = mixed
    rutted = np.isin(res.state, ["rigid", "elastic"])
    q = np.broadcast_to(soil.radial_stress, res.state.shape)
    b = np.broadcast_to(tire.width, res.state.shape)
    r = 0.5 * np.broadcast_to(tire.diameter, res.state.shape)
    assert_allclose(res.rut_resistance[rutted], (b * q * res.sinkage)[rutted], rtol=IDENTITY)
    t1, t2, t0 = res.theta1, res.theta2, res.theta0
    assert_allclose(res.theta0[rutted], (t1 - t2)[rutted], rtol=IDENTITY)
    with np.errstate(invalid="ignore"):          # firm: r′ = inf, θ0 = 0
        arc_depth = res.deformed_radius * (1 - np.cos(t0))
    assert_allclose(res.sinkage[rutted], arc_depth[rutted],
                    rtol=QUADRATURE)
    # r (cos θ2 − cos θ1), written without cancellation
    assert_allclose(res.sinkage[rutted],
                    (2 * r * np.sin((t1 + t2) / 2) * np.sin((t1 - t2) / 2))[rutted],
                    rtol=IDENTITY)
    rigid = res.state == "rigid"
    np.testing.assert_array_equal(res.theta2[rigid], 0.0)
    assert_allclose(res.deformed_radius[rigid], r[rigid], rtol=1e-15)


def test_towed_load_is_b_q_r_sum_of_sines(rng):
    for _ in range(100):
        r, b, q, tau_m, _, K = random_soil_contact(rng)
        theta2 = rng.uniform(0.0, 0.7)
        theta1 = theta2 + rng.uniform(1e-4, 0.5 * np.pi - theta2)
        assert_allclose(elastic_tire.supported_load(theta1, theta2, r, b, q, tau_m, 0.0, K),
                        b * q * r * (np.sin(theta1) + np.sin(theta2)), rtol=IDENTITY)
    tire, soil, load, _ = random_cases(rng, 2000)
    res = terra.predict(tire, soil, load, 0.0)
    ok = np.isin(res.state, ["rigid", "elastic"])
    expected = tire.width * soil.radial_stress * 0.5 * tire.diameter \
        * (np.sin(res.theta1) + np.sin(res.theta2))
    assert_allclose(load[ok], expected[ok], rtol=IDENTITY)


def _fixed_exit_tire(rng, n):
    """Elastic-range tires whose rigid-ground deflection is given directly, so θ2 does
    not move with the load and the firm boundary 2 r b q sin θ2 is known exactly."""
    diameter = rng.uniform(0.8, 1.7, n)
    tire = Tire(diameter, rng.uniform(0.25, 0.8, n), rng.uniform(0.3, 1.0, n) * KGF_CM2,
                0.3 * KGF_CM2, deflection=0.5 * diameter * rng.uniform(0.01, 0.2, n),
                rigid_rolling_resistance_coefficient=0.03)
    soil = Soil(rng.uniform(2.0, 4.0, n) * KGF_CM2, rng.uniform(0, 0.4, n) * KGF_CM2,
                np.radians(rng.uniform(5, 40, n)), rng.uniform(0.5, 3.0, n) * CM)
    return tire, soil


@pytest.mark.parametrize("slip", [0.0, 0.2, 1.0])
def test_pull_and_torque_continuous_across_firm_boundary(rng, slip):
    tire, soil = _fixed_exit_tire(rng, 50)
    r = 0.5 * tire.diameter
    x = (tire.carcass_pressure + tire.inflation_pressure) / soil.radial_stress
    theta_m = np.arccos(1 - tire.deflection / r)
    theta2 = theta_m * (1 - x ** 1.5)                         # eq. 17, law 1 − x^k
    boundary = 2 * r * tire.width * soil.radial_stress * np.sin(theta2)
    below = terra.predict(tire, soil, boundary * (1 - 1e-6), slip)
    above = terra.predict(tire, soil, boundary * (1 + 1e-6), slip)
    assert set(below.state) == {"firm"} and set(above.state) == {"elastic"}
    assert_allclose(above.theta2, theta2, rtol=IDENTITY)
    scale = tire.width * (soil.radial_stress + 1e5) * 2 * r * np.sin(theta2)
    jump_p = np.abs(above.drawbar_pull - below.drawbar_pull)
    jump_t = np.abs(above.torque - below.torque)
    assert np.all(jump_p <= 1e-4 * np.abs(below.drawbar_pull) + 1e-6 * scale), jump_p / scale
    assert np.all(jump_t <= 1e-4 * np.abs(below.torque) + 1e-6 * scale * r), jump_t / scale
    assert_allclose(above.rolling_resistance, below.rolling_resistance, rtol=1e-4)
    np.testing.assert_array_equal(below.sinkage, 0.0)
    np.testing.assert_array_equal(below.rut_resistance, 0.0)
    assert np.all(above.sinkage < 1e-5 * r)


def test_elastic_formulas_tend_to_firm_limits(rng):
    """θ1 → θ2+ in eqs. 21 and 28 against the firm-ground limit (docs/model.md):
    r′θ0 → L = 2 r sin θ2 and λ′θ0 → sL/K, so P′ → b τm L (1 − (1 − e^(−X))/X), X = sL/K,
    and the lever arm h(θ) → r cos θ2, so T′ → r cos θ2 P′."""
    for _ in range(50):
        r, b, q, tau_m, s, K = random_soil_contact(rng)
        theta2 = rng.uniform(0.02, 0.7)
        L = 2 * r * np.sin(theta2)
        X = s * L / K
        P_limit = b * tau_m * L * (1 - (-np.expm1(-X) / X if X > 0 else 1.0))
        T_limit = r * np.cos(theta2) * P_limit
        shear = (b, tau_m, s, K)
        assert_allclose(elastic_tire.firm_drawbar_pull(theta2, r, *shear), P_limit,
                        rtol=1e-9, atol=1e-12 * b * tau_m * L)
        assert_allclose(elastic_tire.firm_axle_torque(theta2, r, *shear), T_limit,
                        rtol=1e-9, atol=1e-12 * b * tau_m * L * r)
        scale = b * (q + tau_m) * L
        previous = np.inf
        for eps in (1e-3, 1e-4, 1e-5, 1e-6):
            P = elastic_tire.drawbar_pull(theta2 + eps, theta2, r, b, q, *shear[1:])
            T = elastic_tire.axle_torque(theta2 + eps, theta2, r, *shear)
            err = max(abs(P - P_limit) / scale, abs(T - T_limit) / (scale * r))
            assert err < 20 * eps
            assert err <= previous
            previous = err


@pytest.mark.parametrize("slip", [0.0, 0.05, 0.2, 1.0])
def test_firm_traction_within_coulomb_limit(rng, slip):
    """Below the firm-ground load the flat contact L = 2 r sin θ2 carries W at
    σ = W/(bL) < q: P′ = b L τf (1 − (K/(sL))(1 − e^(−sL/K))) with τf = c′ + σ tan φ′,
    so P′ ≤ c′ b L + W tan φ′ (Coulomb), T′ = r cos θ2 P′, and no rut."""
    tire, soil = _fixed_exit_tire(rng, 200)
    r = 0.5 * tire.diameter
    x = (tire.carcass_pressure + tire.inflation_pressure) / soil.radial_stress
    theta2 = np.arccos(1 - tire.deflection / r) * (1 - x ** 1.5)
    L = 2 * r * np.sin(theta2)
    load = tire.width * soil.radial_stress * L * rng.uniform(0.05, 0.999, 200)
    res = terra.predict(tire, soil, load, slip)
    assert set(res.state) == {"firm"}
    coulomb = soil.adhesion * tire.width * L + load * np.tan(soil.friction_angle)
    X = slip * L / soil.shear_modulus
    mobilised = 1 - (-np.expm1(-X) / X if slip > 0 else 1.0)
    assert_allclose(res.drawbar_pull, coulomb * mobilised, rtol=1e-9, atol=1e-9)
    assert np.all(res.drawbar_pull <= coulomb * (1 + 1e-12))
    assert_allclose(res.torque, r * np.cos(theta2) * res.drawbar_pull, rtol=1e-12)
    np.testing.assert_array_equal(res.sinkage, 0.0)
    if slip == 1.0:    # well mobilised: P′ is most of the Coulomb limit
        assert np.all(res.drawbar_pull > coulomb * (1 - soil.shear_modulus / L) * (1 - 1e-12))


def test_paper_matrix_firm_cases_within_coulomb_limit():
    """The bundled 13 × 8 matrix at 100 % slip: every firm case's P′ ≤ c′ b L + W tan φ′
    (the earlier τm-based firm state gave up to P′/W ≈ 1.5 here)."""
    from terra.io.cases import predict_case, resolve_case
    firm = 0
    for tire_id in paper.tire_ids():
        for soil_id in paper.soil_ids():
            case = {"tire": tire_id, "soil": soil_id, "slip": 1.0}
            res = predict_case(case)
            if res.state != "firm":
                continue
            firm += 1
            v = resolve_case(case).values
            L = v["diameter"] * np.sin(res.theta2)
            limit = v["adhesion"] * v["width"] * L + v["load"] * np.tan(v["friction_angle"])
            assert res.drawbar_pull <= limit * (1 + 1e-12), (tire_id, soil_id)
            assert res.drawbar_pull / v["load"] < 1.0
    assert firm >= 10       # 15 with the bundled estimates


def test_net_drawbar_pull_is_minus_total_resistance_when_towed(rng):
    """P′ − f′W: −R′ exactly at s = 0 (eq. 30), and P′ − f′W below P′ by f′W at any slip."""
    tire, soil, load, _ = random_cases(rng, 300)
    towed = terra.predict(tire, soil, load, 0.0)
    ok = towed.state != "immobilised"
    np.testing.assert_array_equal(towed.net_drawbar_pull[ok], -towed.rolling_resistance[ok])
    spinning = terra.predict(tire, soil, load, 0.7)
    ok = spinning.state != "immobilised"
    assert_allclose(spinning.drawbar_pull[ok] - spinning.net_drawbar_pull[ok],
                    spinning.tire_resistance[ok], rtol=1e-12, atol=1e-9)
    assert np.isnan(spinning.net_drawbar_pull[~ok]).all()


def test_tire_resistance_tends_to_rigid_ground_eq16():
    """As q → ∞, f′W → R0 = a1 a2 W² / (2 (p0 + pi)^α) (eq. 16)."""
    a1, alpha, a2 = 0.005 * CM / KGF * KGF_CM2, 1.0, 0.01 / CM
    tire = Tire(1.1, 0.3, 2.0 * KGF_CM2, 0.5 * KGF_CM2, deflection_offset=0.0,
                deflection_coefficient=a1, deflection_exponent=alpha, hysteresis=a2)
    load = 2600 * KGF
    R0 = a1 * a2 * load ** 2 / (2 * (2.5 * KGF_CM2) ** alpha)
    for law in elastic_tire.LAWS:
        errors = []
        for q in (1e7, 1e9, 1e11, 1e13):
            res = terra.predict(tire, Soil(q, 0.0, 0.5, 0.015), load, 0.5, law=law)
            x = 2.5 * KGF_CM2 / q
            deficit = x ** 1.5 if law == "1-x^k" else -np.expm1(1.5 * np.log1p(-x))
            assert_allclose(1 - res.tire_resistance / R0, deficit, rtol=1e-3)
            errors.append(abs(res.tire_resistance / R0 - 1))
        assert errors[-1] < 1e-7
        assert errors == sorted(errors, reverse=True)


def test_rigid_exactly_when_stiffness_reaches_soil_strength():
    q = 2.0 * KGF_CM2
    soil = Soil(q, 0.1 * KGF_CM2, np.radians(30), 0.015)
    p0 = 0.5 * KGF_CM2
    critical = q - p0
    for pi in (critical, np.nextafter(critical, np.inf), 1.3 * critical):
        tire = Tire(1.1, 0.3, pi, p0, deflection=0.03, rigid_rolling_resistance_coefficient=0.03)
        res = terra.predict(tire, soil, np.array([5000.0, 20000.0]), np.array([0.0, 1.0]))
        assert list(res.state) == ["rigid", "rigid"]
        np.testing.assert_array_equal(res.theta2, 0.0)
        np.testing.assert_array_equal(res.tire_resistance, 0.0)
        assert_allclose(res.critical_pressure, critical, rtol=1e-15)
    for pi in (np.nextafter(critical, 0), 0.9 * critical, 0.0):
        tire = Tire(1.1, 0.3, pi, p0, deflection=0.03, rigid_rolling_resistance_coefficient=0.03)
        res = terra.predict(tire, soil, np.array([100.0, 20000.0]), np.array([0.0, 1.0]))
        assert "rigid" not in set(res.state)


def test_state_rigid_iff_pressure_at_or_above_critical(mixed):
    tire, soil, load, slip, res = mixed
    stiff = tire.carcass_pressure + tire.inflation_pressure >= soil.radial_stress
    known = res.state != "immobilised"
    np.testing.assert_array_equal(res.state[known] == "rigid", stiff[known])
    np.testing.assert_array_equal(res.theta2[stiff], 0.0)
    assert np.all(res.theta2[~stiff] > 0)


@pytest.mark.parametrize("law", sorted(elastic_tire.LAWS))
@pytest.mark.parametrize("k", [0.5, 1.0, 1.5, 3.0])
def test_deformation_laws(law, k):
    assert elastic_tire.deformation_factor(0.0, law, k) == 1.0
    assert elastic_tire.deformation_factor(1.0, law, k) == 0.0
    x = np.linspace(0.0, 1.5, 3001)
    g = elastic_tire.deformation_factor(x, law, k)
    assert np.all(np.diff(g) <= 0) and np.all(np.diff(g[x < 1]) < 0)
    np.testing.assert_array_equal(g[x >= 1], 0.0)
    expected = 1 - x ** k if law == "1-x^k" else (1 - np.minimum(x, 1)) ** k
    assert_allclose(g[x < 1], expected[x < 1], rtol=1e-14, atol=1e-15)


def test_unknown_law_names_the_argument():
    with pytest.raises(ValueError, match="law"):
        elastic_tire.deformation_factor(0.5, "x^k")


def test_eq31_cone_index():
    ci = np.array([0.86, 1.0, 2.5, 2.8, 3.1, 3.6, 4.0, 4.7, 10.0])
    q = cone_index.radial_stress_from_cone_index(ci * KGF_CM2)
    assert_allclose(q, (0.7 * ci - 0.6) * KGF_CM2, rtol=1e-12)
    for bad in (0.857, 0.5, 0.0, -1.0, np.nan):
        with pytest.raises(ValueError, match="cone_index"):
            cone_index.radial_stress_from_cone_index(bad * KGF_CM2)
    with pytest.raises(ValueError, match="cone_index"):
        cone_index.radial_stress_from_cone_index(np.array([3.0, 0.8]) * KGF_CM2)


# ---------------------------------------------------------------- trends

def test_sinkage_grows_with_load_and_falls_with_q(rng):
    tire, soil, load, slip = random_cases(rng, 120)
    seen = set()
    for i in range(120):
        t, s, w, sl = take(tire, soil, load, slip, i)
        cap = 0.5 * t.diameter / 2 * (t.carcass_pressure + t.inflation_pressure) \
            / t.deflection_coefficient
        loads = np.linspace(0.01, 1.0, 200) * cap
        res = terra.predict(t, s, loads, sl)
        ok = np.isin(res.state, ["rigid", "elastic", "firm"])
        seen |= set(res.state[ok])
        assert np.all(np.diff(res.sinkage[ok]) >= 0), i
        assert np.all(np.diff(res.sinkage[res.state == "elastic"]) > 0), i
        qs = np.linspace(0.3, 5.0, 200) * KGF_CM2
        res = terra.predict(t, Soil(qs, s.adhesion, s.friction_angle, s.shear_modulus), w, sl)
        ok = np.isin(res.state, ["rigid", "elastic", "firm"])
        seen |= set(res.state[ok])
        assert np.all(np.diff(res.sinkage[ok]) <= 0), i
        assert np.all(np.diff(res.sinkage[res.state == "rigid"]) < 0), i
    assert seen == {"rigid", "elastic", "firm"}


# ---------------------------------------------------------------- arrays, shapes, states

FIELDS = [name for name in terra.Result.units() if name not in ("state", "law")]


def test_arrays_give_the_scalar_answers(rng):
    tire, soil, load, slip = random_cases(rng, 300)
    res = terra.predict(tire, soil, load, slip)
    assert set(res.state) == set(terra.STATES)
    for i in range(300):
        one = terra.predict(*take(tire, soil, load, slip, i))
        assert isinstance(one.state, str) and one.state == res.state[i]
        for name in FIELDS:
            value = getattr(one, name)
            assert isinstance(value, float), name
            assert_allclose(value, getattr(res, name)[i], rtol=1e-12, atol=0, equal_nan=True,
                            err_msg=f"{name}, case {i}")


def test_same_shape_out_as_in(rng):
    tire = Tire(1.08, 0.286, 3.0 * KGF_CM2, 0.5 * KGF_CM2, deflection_offset=0.0,
                deflection_coefficient=0.0057 * CM / KGF * KGF_CM2, deflection_exponent=1.0,
                rigid_rolling_resistance_coefficient=0.03)
    soil = Soil(1.41 * KGF_CM2, 0.1 * KGF_CM2, np.radians(37.5), 0.015)
    scalar = terra.predict(tire, soil, 2600 * KGF, 0.5)
    assert isinstance(scalar.state, str)
    assert all(isinstance(getattr(scalar, n), float) for n in FIELDS)
    loads = np.array([500.0, 2600.0, 9000.0]) * KGF
    line = terra.predict(tire, soil, loads, 0.5)
    assert line.state.shape == (3,) and all(getattr(line, n).shape == (3,) for n in FIELDS)
    grid = terra.predict(tire, soil, loads[:, None], np.array([0.0, 0.25, 0.5, 1.0]))
    assert grid.state.shape == (3, 4) and all(getattr(grid, n).shape == (3, 4) for n in FIELDS)
    for n in FIELDS:
        assert_allclose(getattr(grid, n)[:, 2], getattr(line, n), rtol=1e-12, equal_nan=True)
    wide = terra.predict(Tire(np.array([[1.0], [1.4]]), 0.3, 2.0 * KGF_CM2, 0.5 * KGF_CM2,
                              deflection=0.03, rigid_rolling_resistance_coefficient=0.03),
                         soil, np.array([1000.0, 3000.0, 8000.0]) * KGF, 1.0)
    assert wide.state.shape == (2, 3) and wide.theta1.shape == (2, 3)
    one = terra.predict(tire, soil, np.array([2600 * KGF]), 0.5)
    assert one.state.shape == (1,) and one.sinkage.shape == (1,)
    assert_allclose(one.sinkage[0], scalar.sinkage, rtol=1e-12)


def test_lists_are_array_like():
    """predict documents ``load`` and ``slip`` as array_like: a list must do as an array."""
    tire = Tire(1.1, 0.3, 1.0 * KGF_CM2, 0.5 * KGF_CM2, deflection_offset=0.0,
                deflection_coefficient=0.005 * CM / KGF * KGF_CM2, deflection_exponent=1.0,
                rigid_rolling_resistance_coefficient=0.03)
    soil = Soil(2.0 * KGF_CM2, 0.1 * KGF_CM2, np.radians(30), 0.015)
    expected = terra.predict(tire, soil, np.array([5000.0, 20000.0]), np.array([0.0, 1.0]))
    got = terra.predict(tire, soil, [5000.0, 20000.0], [0.0, 1.0])
    assert_allclose(got.sinkage, expected.sinkage, rtol=1e-15)


def test_every_state_reached_and_described(mixed):
    *_, res = mixed
    assert set(res.state) == set(terra.STATES)
    stuck = res.state == "immobilised"
    for name in ("sinkage", "rut_resistance", "rolling_resistance", "drawbar_pull", "torque",
                 "theta0", "theta1"):
        assert np.all(np.isnan(getattr(res, name)[stuck])), name
        assert np.all(np.isfinite(getattr(res, name)[~stuck])), name
    firm = res.state == "firm"
    np.testing.assert_array_equal(res.theta0[firm], 0.0)
    assert np.all(np.isinf(res.deformed_radius[firm]))
