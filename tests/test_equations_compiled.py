"""The compiled engine against the reference: predict(engine="numba") vs engine="numpy".

The numpy path is the reference (docs/model.md); ``terra.equations._compiled`` must give
every Result field to a relative 1e-10, the same states and the same NaN and inf
patterns, on many random cases of all four states, both laws and slips 0..1 (exactly 0
and 1 included), scalar, array and broadcast inputs, and on the firm and immobilised
boundaries. The first test shows that the comparison used here does fail on a
difference of 1e-9.

The two engines call different exponentials, arcsines and powers (numpy's own SIMD
ones, the C library's), equal to an ulp. Where an output is ill-conditioned, an ulp of
θ1 or θ2 is more than 1e-10 of it, in either engine: the rut outputs within 0.1 % of
the firm load (θ0 = θ1 − θ2 ≪ θ1), θ1 at the capacity (W is flat at its maximum), pull
and torque where they are differences of larger terms (see FLOOR), θ2 and f′ as
x = (p0 + pi)/q → 1 (1 − x^k cancels; one case in 10⁷ random cases differs by 1.7e-10).
The boundary tests compare there to what that conditioning allows.
"""

import doctest
import math
import multiprocessing
import os
import threading
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import terra
from terra import Result, Soil, Tire, model
from terra.equations import _solve, elastic_tire, hard_ground, soil as soil_strength

from conftest import CM, KGF, KGF_CM2, random_cases

_compiled = pytest.importorskip("terra.equations._compiled")

RTOL = 1e-10
LAWS = sorted(elastic_tire.LAWS)


#: Absolute floor of the comparison, per unit of W (pull) or of W r (torque): these are
#: differences of larger terms. Eq. 28 with θ2 > 0 and θ0 → 0 sums terms in cot(θ0/2),
#: where one ulp of θ1 (the engines' exponentials differ by an ulp) moves T′ by up to
#: 1.4e-10 of itself, seen in 2 of 1.3·10⁷ random cases (θ0 = 4e-5 and 1e-4, T′ = 1e-4
#: and 1e-2 W r). So pull and torque agree to 1e-10 of max(|value|, 0.1 W (r)).
FLOOR = 1e-11
CANCELLING = {"drawbar_pull": 0, "net_drawbar_pull": 0, "torque": 1}


def assert_same(got, ref, rtol=RTOL, load=None, radius=None):
    """Every field of two Results equal to ``rtol``, states and NaN/inf identical.

    With ``load`` and ``radius``, pull and torque may also differ by FLOOR W (r).
    """
    for f in fields(Result):
        a, b = getattr(got, f.name), getattr(ref, f.name)
        assert type(a) is type(b), f.name
        if f.name in ("state", "law"):
            np.testing.assert_array_equal(a, b, err_msg=f.name)
            assert np.shape(a) == np.shape(b), f.name
            continue
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape and a.dtype == b.dtype, f.name
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=f"{f.name}: NaN")
        np.testing.assert_array_equal(np.isinf(a), np.isinf(b), err_msg=f"{f.name}: inf")
        finite = np.isfinite(b)
        np.testing.assert_array_equal(a[~finite], b[~finite], err_msg=f.name)
        limit = np.broadcast_to(rtol, b.shape) * np.abs(b)
        if load is not None and f.name in CANCELLING:
            limit = limit + FLOOR * np.abs(load) * np.asarray(radius) ** CANCELLING[f.name]
        limit = np.broadcast_to(limit, b.shape)[finite]
        excess = np.abs(a[finite] - b[finite]) - limit
        if np.any(excess > 0):
            i = np.argmax(excess)
            raise AssertionError(f"{f.name}: {np.sum(excess > 0)} of {excess.size} differ "
                                 f"beyond the tolerance, e.g. {a[finite][i]!r} against "
                                 f"{b[finite][i]!r} (allowed ±{limit[i]:.3g})")


def both(*args, **kwargs):
    return (terra.predict(*args, engine="numba", **kwargs),
            terra.predict(*args, engine="numpy", **kwargs))


def wide_cases(rng, n):
    """Random cases far beyond random_cases: hard-ground inputs as constants (any α) or
    direct values per case, τm = 0 soils, one law and k per case."""
    tire, soil, load, slip = random_cases(rng, n)
    direct = rng.random(n) < 0.4
    radius = 0.5 * tire.diameter
    exponent = np.where(rng.random(n) < 0.5, 1.0, rng.uniform(0.5, 1.5, n))
    a1 = tire.deflection_coefficient * (tire.carcass_pressure + tire.inflation_pressure) \
        ** (exponent - 1.0)
    a1 = np.where(direct, np.nan, a1)
    hysteresis = np.where(rng.random(n) < 0.5, rng.uniform(0.0, 0.1, n) / CM, np.nan)
    # R0/W direct where a2 is not given or a1, α are not
    r0w = np.where(np.isnan(hysteresis) | direct, tire.rigid_rolling_resistance_coefficient,
                   np.nan)
    tire = replace(tire, deflection_offset=np.where(direct, np.nan, rng.uniform(0, 1, n) * CM),
                   deflection_coefficient=a1,
                   deflection_exponent=np.where(direct, np.nan, exponent),
                   hysteresis=hysteresis,
                   deflection=np.where(direct, rng.uniform(0.0, 0.45, n) * radius, np.nan),
                   rigid_rolling_resistance_coefficient=r0w)
    frictionless = rng.random(n) < 0.05
    soil = replace(soil, adhesion=np.where(frictionless, 0.0, soil.adhesion),
                   friction_angle=np.where(frictionless, 0.0, soil.friction_angle))
    law = np.array(LAWS)[rng.integers(0, 2, n)]
    k = rng.uniform(0.3, 3.0, n)
    return tire, soil, load, slip, law, k


def test_the_comparison_can_fail(rng):
    tire, soil, load, slip = random_cases(rng, 2000)
    ref = terra.predict(tire, soil, load, slip, engine="numpy")
    assert_same(ref, ref)
    for name in ("sinkage", "torque", "load_capacity"):
        values = getattr(ref, name).copy()
        i = np.flatnonzero(np.isfinite(values) & (values != 0))[7]
        values[i] *= 1 + 1e-9
        with pytest.raises(AssertionError, match=name):
            assert_same(replace(ref, **{name: values}), ref)
    radius = 0.5 * tire.diameter
    torque = ref.torque.copy()
    torque[np.nanargmax(torque / (load * radius))] *= 1 + 1e-9
    with pytest.raises(AssertionError, match="torque"):
        assert_same(replace(ref, torque=torque), ref, load=load, radius=radius)
    state = ref.state.copy()
    state[0] = "elastic" if state[0] != "elastic" else "rigid"
    with pytest.raises(AssertionError, match="state"):
        assert_same(replace(ref, state=state), ref)
    with pytest.raises(AssertionError, match="theta1"):
        assert_same(replace(ref, theta1=np.where(ref.state == "immobilised", 0.0, ref.theta1)),
                    ref)


@pytest.mark.parametrize("law", LAWS)
def test_random_cases_agree(rng, law):
    tire, soil, load, slip = random_cases(rng, 100_000)
    got, ref = both(tire, soil, load, slip, law)
    assert set(np.unique(ref.state)) == set(terra.STATES)
    assert np.any(slip == 0.0) and np.any(slip == 1.0)
    assert_same(got, ref, load=load, radius=0.5 * tire.diameter)


def test_wide_cases_agree_with_a_law_and_k_per_case(rng):
    tire, soil, load, slip, law, k = wide_cases(rng, 100_000)
    got, ref = both(tire, soil, load, slip, law, k)
    assert set(np.unique(ref.state)) == set(terra.STATES)
    for name in LAWS:
        assert set(np.unique(ref.state[law == name])) == set(terra.STATES)
    assert_same(got, ref, load=load, radius=0.5 * tire.diameter)


@pytest.mark.slow
def test_both_kernels_and_any_batch_give_the_same_bits(rng):
    tire, soil, load, slip, law, k = wide_cases(rng, 20_000)
    given = dict({f.name: getattr(tire, f.name) for f in fields(Tire)},
                 **{f.name: getattr(soil, f.name) for f in fields(Soil)},
                 load=load, slip=slip, k=k)
    inputs = [np.asarray(given[name], dtype=float) for name in _compiled.INPUTS]
    codes = (law == "(1-x)^k").astype(np.int64)
    serial = _compiled.evaluate(load.shape, inputs, codes, parallel=False)
    parallel = _compiled.evaluate(load.shape, inputs, codes, parallel=True)
    np.testing.assert_array_equal(serial[0], parallel[0])
    np.testing.assert_array_equal(serial[1], parallel[1])
    np.testing.assert_array_equal(serial[2], parallel[2])
    np.testing.assert_array_equal(serial[2], np.array(terra.STATES)[serial[1]])
    # a case's answer does not depend on what it is batched with
    part = slice(1234, 1300)
    alone = _compiled.evaluate((66,), [v[part] for v in inputs], codes[part])
    np.testing.assert_array_equal(alone[0], serial[0][:, part])


def test_firm_and_immobilised_boundaries_agree(rng):
    tire, soil, load, slip = random_cases(rng, 20_000)
    ref = terra.predict(tire, soil, load, slip, engine="numpy")
    # δ given directly, so that θ2 and the firm load do not move with the load
    tire = replace(tire, deflection=ref.deflection)
    radius, width, q = 0.5 * tire.diameter, tire.width, soil.radial_stress
    deforms = ref.theta2 > 0
    # on the boundary itself: each engine's own firm load (its θ2 may differ by an ulp)
    for factor in (1.0, 1 - 1e-12):
        runs = []
        for engine in ("numba", "numpy"):
            theta2 = terra.predict(tire, soil, load, slip, engine=engine).theta2
            at = np.where(deforms, elastic_tire.firm_load(theta2, radius, width, q) * factor,
                          load)
            runs.append(terra.predict(tire, soil, at, slip, engine=engine))
        assert np.all(runs[1].state[deforms] == "firm")
        assert_same(*runs)
    # just above it: elastic with a shallow rut
    firm = elastic_tire.firm_load(ref.theta2, radius, width, q)
    for factor in (1 + 1e-9, 1 + 1e-6, 1 + 1e-4, 1.003, 1.01):
        got, ref = both(tire, soil, np.where(deforms, firm * factor, load), slip)
        assert np.mean(ref.state[deforms] == "elastic") > 0.5
        if factor > 1.002:
            assert_same(got, ref)
            continue
        # θ0 = θ1 − θ2 keeps only the digits of θ1 that θ2 does not cancel, and near the
        # firm load the rounding of W(θ1) moves θ1 by a few hundred ulps in either
        # engine: relative differences of ~200 ε θ1/θ0 in θ0, r′ and the rut outputs and
        # up to ~2,000 ε θ1/θ0 in T′ (measured). Allowed: 10⁴ ε θ1/θ0; θ1 itself 1e-10.
        np.testing.assert_allclose(got.theta1, ref.theta1, rtol=RTOL)
        with np.errstate(divide="ignore", invalid="ignore"):
            cond = np.where(ref.state == "elastic", ref.theta1 / ref.theta0, 0.0)
        assert np.nanmax(cond) > 0.05 / (factor - 1)
        assert_same(got, ref, rtol=RTOL + 1e4 * np.finfo(float).eps * cond)
    # the capacity: at it (each engine's own) the entry is at axle level, above it stuck.
    # W(θ1) is flat at its maximum (towed, dW/dθ1 = 0 at θ1 = π/2), so there a load
    # residual of 1e-12 leaves θ1 uncertain by ~1e-6: each engine must carry the load to
    # 1e-10 and agree on the state and every field that does not depend on θ1.
    tau_m = soil_strength.max_shear_stress(q, soil.adhesion, soil.friction_angle)
    for factor in (1.0, 1 - 1e-12):
        runs = []
        for engine in ("numba", "numpy"):
            at = terra.predict(tire, soil, load, slip, engine=engine).load_capacity * factor
            run = terra.predict(tire, soil, at, slip, engine=engine)
            carried = elastic_tire.supported_load(run.theta1, run.theta2, radius, width, q,
                                                  tau_m, slip, soil.shear_modulus)
            np.testing.assert_allclose(carried, at, rtol=RTOL)
            runs.append(run)
        assert not np.any(runs[1].state == "immobilised")
        np.testing.assert_array_equal(runs[0].state, runs[1].state)
        for name in ("theta2", "contact_half_angle", "deflection", "load_capacity",
                     "tire_resistance", "critical_pressure", "stiffness_ratio"):
            np.testing.assert_allclose(*(getattr(r, name) for r in runs), rtol=RTOL,
                                       err_msg=name)
    for factor in (0.999, 1 + 1e-12, 1.001):
        got, ref = both(tire, soil, runs[1].load_capacity * factor, slip)
        assert np.all((ref.state == "immobilised") == (factor > 1))
        assert_same(got, ref)


def _paper_case():
    tire = Tire(diameter=1.326, width=0.367, inflation_pressure=1.2 * KGF_CM2,
                carcass_pressure=0.5 * KGF_CM2, deflection=0.07,
                rigid_rolling_resistance_coefficient=0.03)
    soil = Soil(radial_stress=2.10 * KGF_CM2, adhesion=0.04 * KGF_CM2,
                friction_angle=np.radians(29.0), shear_modulus=1.5 * CM)
    return tire, soil


@pytest.mark.parametrize("slip", [0.0, 0.2, 1.0])
@pytest.mark.parametrize("law", LAWS)
def test_scalar_inputs_give_scalars(slip, law):
    tire, soil = _paper_case()
    got, ref = both(tire, soil, 2600 * KGF, slip, law)
    assert isinstance(got.state, str) and isinstance(got.sinkage, float)
    assert isinstance(got.law, str)
    assert_same(got, ref)
    if slip == 0.0:
        assert got.torque == 0.0 and got.drawbar_pull == -got.rut_resistance


@pytest.mark.parametrize("pressure, load, state", [
    (1.2, 2600, "elastic"), (3.0, 2600, "rigid"), (1.2, 300, "firm"), (1.2, 2e5, "immobilised")])
def test_each_state_as_a_scalar(pressure, load, state):
    tire, soil = _paper_case()
    tire = replace(tire, inflation_pressure=pressure * KGF_CM2)
    got, ref = both(tire, soil, load * KGF, 0.5)
    assert ref.state == state
    assert_same(got, ref)


def test_broadcast_inputs_agree():
    tire, soil = _paper_case()
    pressures = np.linspace(0.3, 3.0, 7)[:, None, None] * KGF_CM2
    loads = np.array([100.0, 1000, 2600, 8000, 30000])[None, :, None] * KGF
    slips = np.linspace(0.0, 1.0, 11)
    tire = replace(tire, inflation_pressure=pressures)
    got, ref = both(tire, soil, loads, slips)
    assert got.state.shape == (7, 5, 11)
    assert set(np.unique(ref.state)) == set(terra.STATES)
    assert_same(got, ref)
    # a law per slip, and k as a column
    laws = np.array(LAWS * 6)[:11]
    got, ref = both(tire, soil, loads, slips, laws, np.array([1.0, 1.5, 2.5])[:, None, None, None])
    assert got.state.shape == (3, 7, 5, 11) and got.law.shape == (3, 7, 5, 11)
    assert_same(got, ref)


def test_read_only_and_strided_inputs(rng):
    tire, soil, load, slip = random_cases(rng, 4000)
    def every_other(obj):
        return type(obj)(*(np.asarray(getattr(obj, f.name))[::2]
                           if np.ndim(getattr(obj, f.name)) else getattr(obj, f.name)
                           for f in fields(obj)))
    view = np.broadcast_to(load[::2], (2, 2000))        # read-only, strided, broadcast
    assert not view.flags.writeable
    got, ref = both(every_other(tire), every_other(soil), view, slip[::2])
    assert got.state.shape == (2, 2000)
    assert_same(got, ref)


def test_too_deep_is_refused_with_the_same_message():
    tire, soil = _paper_case()
    tire = replace(tire, deflection=np.nan, deflection_offset=0.0,
                   deflection_coefficient=hard_ground.torus_estimate(1.326, 0.367)["coefficient"],
                   deflection_exponent=1.0)
    loads = np.array([2600.0, 60000.0, 90000.0]) * KGF
    messages = []
    for engine in ("numba", "numpy"):
        with pytest.raises(ValueError, match="deflection") as error:
            terra.predict(tire, soil, loads, 0.5, engine=engine)
        messages.append(str(error.value))
    assert messages[0] == messages[1]


def test_bad_inputs_are_refused_before_either_engine():
    tire, soil = _paper_case()
    for engine in ("numba", "numpy"):
        with pytest.raises(ValueError, match="slip"):
            terra.predict(tire, soil, 2600 * KGF, 1.5, engine=engine)
        with pytest.raises(ValueError, match="law"):
            terra.predict(tire, soil, 2600 * KGF, 0.5, law="x^k", engine=engine)


def test_engine_choice(monkeypatch):
    tire, soil = _paper_case()
    with pytest.raises(ValueError, match="engine"):
        terra.predict(tire, soil, 2600 * KGF, engine="fortran")
    assert model.compiled_engine("auto") is _compiled
    assert model.compiled_engine("numba") is _compiled
    assert model.compiled_engine("numpy") is None
    # without numba: auto falls back to numpy, numba is an error
    monkeypatch.setattr(model, "_compiled_module", [None])
    assert model.compiled_engine("auto") is None
    with pytest.raises(ImportError, match="numba"):
        terra.predict(tire, soil, 2600 * KGF, engine="numba")
    fallback = terra.predict(tire, soil, 2600 * KGF)
    assert_same(fallback, terra.predict(tire, soil, 2600 * KGF, engine="numpy"), rtol=0.0)


@pytest.mark.slow
def test_concurrent_callers_each_get_their_own_answer(rng, monkeypatch):
    monkeypatch.setattr(_compiled, "PARALLEL_MIN_CASES", 1000)
    batches = [random_cases(np.random.default_rng(seed), 30_000) for seed in range(4)]
    expected = [terra.predict(*b, engine="numpy") for b in batches]
    results = [None] * 4

    def run(j):
        results[j] = terra.predict(*batches[j], engine="numba")
    threads = [threading.Thread(target=run, args=(j,)) for j in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for got, ref in zip(results, expected):
        assert_same(got, ref)


def _log(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


@st.composite
def extreme_cases(draw):
    """One case anywhere in the domain: tiny to huge loads, soils, moduli and angles."""
    diameter = draw(st.floats(0.2, 4.0))
    tire = Tire(diameter, draw(st.floats(0.02, 2.0)), draw(st.floats(0.0, 10.0)) * KGF_CM2,
                draw(st.floats(0.01, 3.0)) * KGF_CM2,
                deflection=draw(st.floats(0.0, 0.95)) * 0.5 * diameter,
                rigid_rolling_resistance_coefficient=draw(st.floats(0.0, 0.2)))
    soil = Soil(draw(_log(0.01, 50.0)) * KGF_CM2,
                draw(st.one_of(st.just(0.0), st.floats(1e-4, 2.0))) * KGF_CM2,
                draw(st.one_of(st.sampled_from([0.0, 1e-300, 1e-8]),
                               st.floats(0.0, 60.0).map(math.radians))),
                draw(_log(1e-3, 0.2)))
    slip = draw(st.one_of(st.sampled_from([0.0, 1.0, 1e-12]), st.floats(0.0, 1.0)))
    return (tire, soil, draw(_log(1.0, 1e6)), slip, draw(st.sampled_from(LAWS)),
            draw(st.floats(0.2, 4.0)))


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(extreme_cases())
def test_extreme_scalar_cases_agree(case):
    assert_same(*both(*case))


def test_the_kernel_follows_the_numpy_path_s_constants():
    # a change there must be copied into _compiled.py, which also renews numba's cache
    assert _compiled.TOLERANCE == _solve.RESIDUAL_TOLERANCE
    assert _compiled.MAX_ITERATIONS == _solve.MAX_ITERATIONS
    assert _compiled.STATES == terra.STATES
    assert terra.STATES[_compiled.RIGID] == "rigid" and terra.STATES[_compiled.FIRM] == "firm"
    assert terra.STATES[_compiled.ELASTIC] == "elastic"
    assert terra.STATES[_compiled.IMMOBILISED] == "immobilised"
    assert list(elastic_tire.LAWS) == ["1-x^k", "(1-x)^k"]
    floats = {f.name for f in fields(Result)} - {"state", "law"}
    assert sorted(_compiled.FIELDS) == sorted(floats)
    assert _compiled.INPUTS == tuple(f.name for f in fields(Tire)) + tuple(
        f.name for f in fields(Soil)) + ("load", "slip", "k")


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_predict_docstring_examples_pass_with_each_engine(monkeypatch, engine):
    """The doctests run with the default engine (numba here); these run them with each."""
    original = model.predict
    monkeypatch.setattr(model, "predict",
                        lambda *args, **kwargs: original(*args, **{"engine": engine, **kwargs}))
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    for test in doctest.DocTestFinder().find(original, "predict", globs=vars(model).copy()):
        runner.run(test)
    assert runner.tries >= 10 and runner.failures == 0


def _forked_child(inputs, expected):
    values, _, _ = _compiled.evaluate((expected.shape[1],), inputs, 0, parallel=True)
    os._exit(0 if np.array_equal(values, expected, equal_nan=True) else 3)


@pytest.mark.skipif("NUMBA_THREADING_LAYER" in os.environ, reason="threading layer chosen")
def test_a_process_forked_after_the_parallel_kernel_can_run_it(rng):
    """multiprocessing's default start on Linux is fork; GNU OpenMP (numba's default
    layer here) would kill such a child, so _compiled picks a fork-safe layer."""
    tire, soil, load, slip = random_cases(rng, 5000)
    given = dict({f.name: getattr(tire, f.name) for f in fields(Tire)},
                 **{f.name: getattr(soil, f.name) for f in fields(Soil)},
                 load=load, slip=slip, k=1.5)
    inputs = [np.asarray(given[name], dtype=float) for name in _compiled.INPUTS]
    expected, _, _ = _compiled.evaluate(load.shape, inputs, 0, parallel=True)
    child = multiprocessing.get_context("fork").Process(target=_forked_child,
                                                        args=(inputs, expected))
    child.start()
    child.join(120)
    assert child.exitcode == 0
