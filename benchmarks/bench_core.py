"""Throughput of terra's vectorised core against a plain scalar brentq loop.

Run from the repository root::

    .venv/bin/python benchmarks/bench_core.py [--n 1000000] [--scalar 3000] [--repeat 5]
                                              [--engine numba]

It prints, in one run: which engine ``terra.predict`` used (numba's compiled kernel, on
how many threads, or numpy) and how long its first call took (compiling the kernels, or
loading them from numba's cache), not counted; cases per second of ``terra.predict`` on
N random valid cases mixing every state (best of ``--repeat`` calls after that first;
here the next two or three calls of a fresh process run up to 2x slower, while the
operating system still assembles the huge pages numpy asks for its large outputs: with
numpy's huge pages off there is no such warm-up, and every call is ~25 % slower); cases
per second of a scalar loop that solves eq. 7 or eq. 19 per case with
``scipy.optimize.brentq`` on terra's scalar equations and then computes the outputs with
terra's functions; their ratio; the targets beside them with PASS/MISS; and the largest
relative difference between the two on the scalar cases, with its target. Both cores of
the machine may be used (issue 9): the compiled kernel runs on numba's threads for a
batch this large.
"""

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import terra  # noqa: E402
from terra.equations import elastic_tire, hard_ground, rigid_wheel, soil as soil_strength  # noqa: E402
from conftest import random_cases, take  # noqa: E402

TARGET_RATE = 2.5e6        # cases/s, vectorised
TARGET_RATIO = 500.0       # vectorised over scalar
TARGET_AGREEMENT = 1e-10   # largest relative difference from the scalar loop
HALF_PI = 0.5 * np.pi
COMPARED = ("sinkage", "rut_resistance", "rolling_resistance", "drawbar_pull", "torque",
            "theta1")


def scalar_case(tire, soil, load, slip, law="1-x^k", k=1.5):
    """One case the plain way: brentq on terra's scalar eq. 7 / eq. 19, then the outputs."""
    r = 0.5 * tire.diameter
    b = tire.width
    q = soil.radial_stress
    tau_m = float(soil_strength.max_shear_stress(q, soil.adhesion, soil.friction_angle))
    shear = (tau_m, slip, soil.shear_modulus)
    delta = float(hard_ground.deflection(load, tire.deflection_offset,
                                         tire.deflection_coefficient, tire.deflection_exponent,
                                         tire.carcass_pressure, tire.inflation_pressure))
    ratio = float(elastic_tire.stiffness_ratio(tire.carcass_pressure, tire.inflation_pressure, q))
    theta2 = float(elastic_tire.exit_angle(hard_ground.contact_half_angle(delta, r), ratio, law, k))
    f_prime = float(elastic_tire.tire_resistance_coefficient(
        tire.rigid_rolling_resistance_coefficient, ratio, law, k))
    nan = dict.fromkeys(COMPARED, np.nan)
    if ratio >= 1.0:
        if load > rigid_wheel.supported_load(HALF_PI, r, b, q, *shear):
            return "immobilised", nan
        theta0 = brentq(lambda t: rigid_wheel.supported_load(t, r, b, q, *shear) - load,
                        0.0, HALF_PI, xtol=1e-15, rtol=4 * np.finfo(float).eps)
        rut = float(rigid_wheel.rut_resistance(theta0, r, b, q))
        return "rigid", dict(
            sinkage=float(rigid_wheel.sinkage(theta0, r)), rut_resistance=rut,
            rolling_resistance=rut, theta1=theta0,
            drawbar_pull=float(rigid_wheel.drawbar_pull(theta0, r, b, q, *shear)),
            torque=float(rigid_wheel.driving_torque(theta0, r, b, *shear)))
    if load <= elastic_tire.firm_load(theta2, r, b, q):
        sigma = load / (b * 2.0 * r * np.sin(theta2))
        tau_f = float(soil_strength.max_shear_stress(sigma, soil.adhesion, soil.friction_angle))
        firm = (tau_f, slip, soil.shear_modulus)
        return "firm", dict(
            sinkage=0.0, rut_resistance=0.0, rolling_resistance=f_prime * load, theta1=theta2,
            drawbar_pull=float(elastic_tire.firm_drawbar_pull(theta2, r, b, *firm)),
            torque=float(elastic_tire.firm_axle_torque(theta2, r, b, *firm)))
    if load > elastic_tire.supported_load(HALF_PI, theta2, r, b, q, *shear):
        return "immobilised", nan
    theta1 = brentq(lambda t: elastic_tire.supported_load(t, theta2, r, b, q, *shear) - load,
                    np.nextafter(theta2, np.inf), HALF_PI, xtol=1e-15,
                    rtol=4 * np.finfo(float).eps)
    rut = float(elastic_tire.rut_resistance(theta1, theta2, r, b, q))
    return "elastic", dict(
        sinkage=float(elastic_tire.sinkage(theta1, theta2, r)), rut_resistance=rut,
        rolling_resistance=float(elastic_tire.rolling_resistance(rut, f_prime, load)),
        theta1=theta1,
        drawbar_pull=float(elastic_tire.drawbar_pull(theta1, theta2, r, b, q, *shear)),
        torque=float(elastic_tire.axle_torque(theta1, theta2, r, b, *shear)))


def _verdict(ok):
    return "PASS" if ok else "MISS"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="vectorised cases")
    parser.add_argument("--scalar", type=int, default=3000, help="scalar-loop cases")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--repeat", type=int, default=5, help="timed calls (best counts)")
    parser.add_argument("--engine", choices=terra.model.ENGINES, default="numba",
                        help="predict's engine (default: numba; auto uses it from "
                             f"{terra.model.AUTO_MIN_CASES:,} cases)")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    tire, soil, load, slip = random_cases(rng, args.n)
    compiled = terra.model.compiled_engine(args.engine)
    start = time.perf_counter()
    terra.predict(tire, soil, load, slip, engine=args.engine)
    first = time.perf_counter() - start
    times = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        res = terra.predict(tire, soil, load, slip, engine=args.engine)
        times.append(time.perf_counter() - start)
    vector_rate = args.n / min(times)
    states, counts = np.unique(res.state, return_counts=True)

    m = min(args.scalar, args.n)
    picks = [take(tire, soil, load, slip, i) for i in range(m)]
    start = time.perf_counter()
    scalar = [scalar_case(*case) for case in picks]
    scalar_rate = m / (time.perf_counter() - start)
    ratio = vector_rate / scalar_rate

    state_mismatch = sum(s != res.state[i] for i, (s, _) in enumerate(scalar))
    worst = {}
    for name in COMPARED:
        got = np.array([v[name] for _, v in scalar])
        ref = getattr(res, name)[:m]
        both = np.isfinite(got) & np.isfinite(ref)
        # relative to the value, floored at 1e-6 of the field's largest: at s = 0 the
        # torque is a rounding-level remainder (±1e-11 N·m) with no relative meaning
        scale = np.maximum(np.abs(ref[both]), 1e-6 * np.nanmax(np.abs(ref)))
        worst[name] = float(np.max(np.abs(got[both] - ref[both]) / scale)) if both.any() else 0.0
        assert np.array_equal(np.isnan(got), np.isnan(ref)), name

    if compiled is None:
        engine = f"numpy {np.__version__} (vectorised over all cases)"
    else:
        import numba
        threads = numba.get_num_threads() if args.n >= compiled.PARALLEL_MIN_CASES else 1
        layer = f", {numba.threading_layer()} threading layer" if threads > 1 else ""
        engine = (f"numba {numba.__version__} compiled kernel on {threads} of "
                  f"{os.cpu_count()} cores{layer}")
    agreement = max(worst.values())
    print(f"terra core benchmark (numpy {np.__version__}, {args.n:,} vectorised cases: "
          + ", ".join(f"{s} {c:,}" for s, c in zip(states, counts)) + ")")
    print(f"  engine                   : {engine}; first call {first:.3f} s, not timed"
          + (" (loading or compiling the kernels, then the cases)" if compiled else ""))
    print(f"  vectorised terra.predict : {vector_rate:14,.0f} cases/s  (best of {args.repeat}: "
          f"{min(times):.3f} s)   target >= {TARGET_RATE:,.0f}  {_verdict(vector_rate >= TARGET_RATE)}")
    print(f"  scalar brentq loop       : {scalar_rate:14,.0f} cases/s  ({m:,} cases)")
    print(f"  ratio vectorised/scalar  : {ratio:14,.0f} x"
          f"{'':33}target >= {TARGET_RATIO:,.0f} x  {_verdict(ratio >= TARGET_RATIO)}")
    print(f"  agreement on {m:,} cases : states differ in {state_mismatch}; max relative "
          "difference " + ", ".join(f"{k} {v:.1e}" for k, v in worst.items())
          + f"   target <= {TARGET_AGREEMENT:.0e}, same states  "
          + _verdict(agreement <= TARGET_AGREEMENT and state_mismatch == 0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
