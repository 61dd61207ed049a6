"""Property tests (hypothesis): predict over wide valid ranges, and its argument checks.

Valid inputs always give a named state with finite values (NaN forces only when
immobilised; zero rut when firm); a deflection at or beyond the radius is the one
derived quantity that may raise, and then names ``deflection``. Invalid arguments raise
ValueError naming the argument.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import terra
import terra.equations.elastic_tire
from terra import Soil, Tire

from conftest import CM, KGF, KGF_CM2

FORCES = ("sinkage", "rut_resistance", "rolling_resistance", "drawbar_pull", "torque")
SETTINGS = settings(max_examples=300, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def _floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def _log(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def cases(draw):
    diameter = draw(_floats(0.2, 4.0))
    width = draw(_floats(0.02, 2.0))
    constants = draw(st.booleans())
    common = dict(inflation_pressure=draw(_floats(0.0, 10.0)) * KGF_CM2,
                  carcass_pressure=draw(_floats(0.01, 3.0)) * KGF_CM2)
    if constants:
        hard = dict(deflection_offset=draw(_floats(0.0, 2.0)) * CM,
                    deflection_coefficient=draw(_log(1e-4, 0.05)) * CM / KGF * KGF_CM2,
                    deflection_exponent=draw(_floats(0.5, 1.5)),
                    hysteresis=draw(_log(1e-4, 0.1)) / CM)
    else:
        hard = dict(deflection=draw(_floats(0.0, 0.95)) * 0.5 * diameter,
                    rigid_rolling_resistance_coefficient=draw(_floats(0.0, 0.2)))
    tire = Tire(diameter, width, **common, **hard)
    soil = Soil(draw(_log(0.01, 50.0)) * KGF_CM2,
                draw(st.one_of(st.just(0.0), _floats(1e-4, 2.0))) * KGF_CM2,
                math.radians(draw(st.one_of(st.just(0.0), _floats(0.01, 60.0)))),
                draw(_log(1e-3, 0.2)))
    # τm = 0 (c′ = φ′ = 0) is its own test below: terra divides by it
    assume(soil.adhesion > 0 or soil.friction_angle > 0)
    load = draw(_log(1.0, 1e6))
    slip = draw(st.one_of(st.sampled_from([0.0, 1.0]), _floats(0.0, 1.0)))
    law = draw(st.sampled_from(sorted(terra.equations.elastic_tire.LAWS)))
    k = draw(_floats(0.2, 4.0))
    return tire, soil, load, slip, law, k


def _deflection(tire, load):
    if not math.isnan(tire.deflection):
        return tire.deflection
    return tire.deflection_offset + tire.deflection_coefficient * load \
        / (tire.carcass_pressure + tire.inflation_pressure) ** tire.deflection_exponent


@pytest.mark.slow
@SETTINGS
@given(cases())
def test_predict_gives_a_named_state_with_finite_values(case):
    tire, soil, load, slip, law, k = case
    if _deflection(tire, load) >= 0.5 * tire.diameter:
        with pytest.raises(ValueError, match="deflection"):
            terra.predict(tire, soil, load, slip, law, k)
        return
    res = terra.predict(tire, soil, load, slip, law, k)
    assert res.state in terra.STATES
    assert res.law == law and res.k == k
    for name in ("theta2", "contact_half_angle", "deflection", "tire_resistance",
                 "tire_resistance_coefficient", "stiffness_ratio", "load_capacity"):
        assert math.isfinite(getattr(res, name)), name
    if res.state == "immobilised":
        assert all(math.isnan(getattr(res, name)) for name in FORCES)
        assert load > res.load_capacity
        return
    assert all(math.isfinite(getattr(res, name)) for name in FORCES)
    assert load <= res.load_capacity
    assert 0 <= res.theta2 <= res.theta1 <= 0.5 * math.pi
    assert res.sinkage >= 0 and res.rut_resistance >= 0 and res.torque >= -1e-9 * load * tire.diameter
    assert res.rolling_resistance >= res.rut_resistance
    if res.state == "firm":
        assert res.sinkage == 0.0 and res.rut_resistance == 0.0 and res.theta0 == 0.0
    if res.state == "rigid":
        assert res.theta2 == 0.0 and res.tire_resistance == 0.0
        assert res.deformed_radius == pytest.approx(0.5 * tire.diameter, rel=1e-14)


@pytest.mark.slow
@SETTINGS
@given(cases())
def test_predict_more_slip_never_less_torque(case):
    """T′ grows with s at fixed load in every non-immobilised state (eqs. 10, 28)."""
    tire, soil, load, _, law, k = case
    assume(_deflection(tire, load) < 0.5 * tire.diameter)
    res = terra.predict(tire, soil, load, np.array([0.0, 0.5, 1.0]), law, k)
    ok = res.state != "immobilised"
    assume(ok.all())
    assert np.all(np.diff(res.torque) >= -1e-9 * np.abs(res.torque).max())


def test_frictionless_soil_is_a_valid_case():
    """c′ = 0 and φ′ = 0 are inside the validity table (adhesion ≥ 0, friction_angle ≥ 0),
    giving τm = 0: no shear, so W = r b q sin θ0 at any slip, P = −R, T = 0. terra instead
    computes ξ = q/τm = inf and reports every load as immobilised with NaN forces."""
    tire = Tire(1.0, 0.3, 0.0, 2.0 * KGF_CM2, deflection=0.0,
                rigid_rolling_resistance_coefficient=0.0)
    q = 1.0 * KGF_CM2
    soil = Soil(q, 0.0, 0.0, 0.015)
    load = 0.5 * 0.3 * q * math.sin(0.4)                 # r b q sin θ0 with θ0 = 0.4
    res = terra.predict(tire, soil, load, 1.0)
    assert res.state == "rigid"
    assert res.load_capacity == pytest.approx(0.5 * 0.3 * q, rel=1e-12)
    assert res.theta0 == pytest.approx(0.4, rel=1e-12)
    assert res.drawbar_pull == pytest.approx(-res.rut_resistance, rel=1e-12)
    assert res.torque == 0.0


def test_nearly_frictionless_soil_gives_the_towed_answer():
    """τm → 0+ (φ′ = 1e-300 rad): ξ = q/τm overflows to inf inside terra; the load must
    still be carried at sin θ0 = W/(r b q), not at an unrelated angle."""
    tire = Tire(1.0, 1.0, 0.0, 1.0 * KGF_CM2, deflection=0.0,
                rigid_rolling_resistance_coefficient=0.0)
    q = 1.0 * KGF_CM2
    res = terra.predict(tire, Soil(q, 0.0, 1e-300, 0.135), 1.0, 0.0)
    assert res.theta0 == pytest.approx(math.asin(1.0 / (0.5 * 1.0 * q)), rel=1e-9)


# ---------------------------------------------------------------- invalid arguments

def _valid():
    tire = Tire(1.08, 0.286, 3.0 * KGF_CM2, 0.5 * KGF_CM2, deflection_offset=0.0,
                deflection_coefficient=0.0057 * CM / KGF * KGF_CM2, deflection_exponent=1.0,
                hysteresis=0.014 / CM)
    soil = Soil(1.41 * KGF_CM2, 0.1 * KGF_CM2, math.radians(37.5), 0.015)
    return dict(tire=tire, soil=soil, load=2600 * KGF, slip=0.5, law="1-x^k", k=1.5)


BAD = {
    # argument: values outside the domain (NaN and ±inf are bad for every number)
    "load": [0.0, -1.0, -1e-300],
    "slip": [-1e-12, 1.0 + 1e-12, 2.0, -1.0],
    "k": [0.0, -1.5],
    "diameter": [0.0, -1.08],
    "width": [0.0, -0.3],
    "inflation_pressure": [-1.0],
    "carcass_pressure": [-1.0],
    "radial_stress": [0.0, -1e5],
    "adhesion": [-1.0],
    "friction_angle": [math.pi / 2, 2.0, -0.1],
    "shear_modulus": [0.0, -0.01],
    "deflection_coefficient": [0.0, -1.0],
    "deflection_exponent": [0.0, -1.0],
    "deflection_offset": [-0.01],
    "hysteresis": [-1.0],
}
TIRE_FIELDS = {"diameter", "width", "inflation_pressure", "carcass_pressure",
               "deflection_offset", "deflection_coefficient", "deflection_exponent",
               "hysteresis", "deflection", "rigid_rolling_resistance_coefficient"}
SOIL_FIELDS = {"radial_stress", "adhesion", "friction_angle", "shear_modulus"}


def _call_with(name, value):
    args = _valid()
    if name in TIRE_FIELDS:
        args["tire"] = Tire(**{**vars(args["tire"]), name: value})
    elif name in SOIL_FIELDS:
        args["soil"] = Soil(**{**vars(args["soil"]), name: value})
    else:
        args[name] = value
    return terra.predict(args["tire"], args["soil"], args["load"], args["slip"],
                         args["law"], args["k"])


def test_valid_reference_case_runs():
    assert _call_with("load", 2600 * KGF).state in terra.STATES


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(BAD)).flatmap(
    lambda name: st.tuples(st.just(name),
                           st.sampled_from(BAD[name] + [math.nan, math.inf, -math.inf]))))
def test_bad_argument_raises_value_error_naming_it(bad):
    name, value = bad
    if name in ("deflection_offset", "hysteresis") and math.isnan(value):
        return   # NaN means "not given" for the optional rigid-ground constants
    if name in ("deflection_offset", "deflection_coefficient", "deflection_exponent",
                "hysteresis") and value == math.inf:
        # inf hard-ground constants are outside the domain, a deflection of inf as well
        pass
    with pytest.raises(ValueError, match=name):
        _call_with(name, value)


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 9), st.sampled_from(["load", "slip", "width"]),
       st.sampled_from([-1.0, math.nan, math.inf]))
def test_bad_element_of_an_array_is_named_with_its_index(index, name, value):
    args = _valid()
    n = 10
    arrays = dict(load=np.full(n, args["load"]), slip=np.full(n, 0.5),
                  width=np.full(n, args["tire"].width))
    arrays[name][index] = value
    tire = Tire(**{**vars(args["tire"]), "width": arrays["width"]})
    with pytest.raises(ValueError, match=rf"{name}\[{index}\]"):
        terra.predict(tire, args["soil"], arrays["load"], arrays["slip"])


@pytest.mark.parametrize("law", ["x^k", "", "1-x**k", None])
def test_unknown_law_is_named(law):
    with pytest.raises(ValueError, match="law"):
        _call_with("law", law)


def test_missing_hard_ground_inputs_are_named():
    tire = Tire(1.08, 0.286, 3.0 * KGF_CM2, 0.5 * KGF_CM2)
    soil = _valid()["soil"]
    with pytest.raises(ValueError, match="deflection"):
        terra.predict(tire, soil, 2600 * KGF, 0.5)
    tire = Tire(1.08, 0.286, 3.0 * KGF_CM2, 0.5 * KGF_CM2, deflection=0.03)
    with pytest.raises(ValueError, match="rigid_rolling_resistance_coefficient"):
        terra.predict(tire, soil, 2600 * KGF, 0.5)


def test_deflection_beyond_radius_is_named():
    tire = Tire(1.08, 0.286, 3.0 * KGF_CM2, 0.5 * KGF_CM2, deflection=0.6,
                rigid_rolling_resistance_coefficient=0.03)
    with pytest.raises(ValueError, match="deflection"):
        terra.predict(tire, _valid()["soil"], 2600 * KGF, 0.5)
