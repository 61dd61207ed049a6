"""CPU cost of a design report's uncertainty, against terra.predict alone.

Run from the repository root::

    .venv/bin/python benchmarks/bench_uncertainty.py [--repeat 5]
    .venv/bin/python benchmarks/bench_uncertainty.py --memory

``--memory`` prints instead the peak memory of ``terra predict --uncertainty N`` (its
propagation, ``terra.uncertainty.propagate``) for N up to the limit and tables of one
case to several chunks: each in a fresh process, its peak resident size (``ru_maxrss``)
beside the size after the imports and a small warm-up run.

The target's workload: the 5–95 % spread with N = 4,000 samples over 50 slip points
(target under 0.3 s of CPU). Beside it, for information, everything a report draws:
the spread towed and at 100 % slip, the slip band (4,000 samples at 51 slips), the
pressure and load bands (1,000 samples at 25 points each) and the Sobol indices
(512 × (d + 2) runs). The baseline, in the same run, is ``terra.predict`` alone on as
many cases (the nominal inputs repeated): the ratio is what sampling, inverse
distributions and percentiles add to the model runs. CPU time of this process (all
threads), best of ``--repeat``, after one warm-up call so that imports and compilation
are not counted.
"""

import argparse
import subprocess
import sys
import time

import numpy as np

from terra.reports import design as D

TARGET_CPU = 0.3           # s of CPU per report
CASES = (("14.00-24-10PR-FG", "volcanic-clay-w98.2", "1.2 kgf/cm**2"),    # elastic
         ("64x31-25-12PR-G29", "sandy-loam-w6.9", None),                 # firm
         ("10.00-20-10PR-FG", "sandy-loam-w6.9", None))                  # rigid


def target_workload(d):
    D.spread(d, D.BAND_SAMPLES, D.BAND_SEED, slip=np.linspace(0.0, 1.0, 50))


def uncertainty(d):
    D.result_spread(d)
    D.spread(d, D.BAND_SAMPLES, D.BAND_SEED, slip=D.slip_sweep(d).index.values)
    grid = np.linspace(0.1, 1.5, 25) * max(d.towed.critical_pressure, d.value("inflation_pressure"))
    D.spread(d, D.SWEEP_BAND_SAMPLES, D.BAND_SEED, slip=0.0, inflation_pressure=grid)
    D.spread(d, D.SWEEP_BAND_SAMPLES, D.BAND_SEED, slip=0.0,
             load=np.linspace(0.05, 1.5, 25) * d.value("load"))
    D.sensitivity(d)


def model_runs(d):
    """How many cases the report's uncertainty runs through the model."""
    from terra import uncertainty as U

    ranges = U.case_ranges(d.table)
    dims = sum(bool(ranges.active[n][0]) for n in ranges.names)
    return (2 * D.BAND_SAMPLES + len(D.slip_sweep(d)) * D.BAND_SAMPLES
            + 2 * 25 * D.SWEEP_BAND_SAMPLES + 512 * (dims + 2))


def baseline(d, n):
    """terra.predict (numpy path) on n copies of the case's nominal inputs, slip over 0–1."""
    from dataclasses import replace

    from terra import predict

    tire, soil, load, _, law, k = d.arguments
    many = lambda obj: replace(obj, **{f: np.full(n, getattr(obj, f))  # noqa: E731
                                       for f in obj.__dataclass_fields__})
    return lambda _: predict(many(tire), many(soil), np.full(n, load),
                             np.linspace(0.0, 1.0, n), law, k, engine="numpy")


def model_has_numba():
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def _cpu(fn, d, repeat):
    fn(d)                                     # warm-up: imports, numba cache load
    best = np.inf
    for _ in range(repeat):
        start = time.process_time()
        fn(d)
        best = min(best, time.process_time() - start)
    return best


#: (cases, samples per case) measured by --memory: N up to the limit on one case, then
#: tables that fill one chunk (a million pairs) and two.
MEMORY_RUNS = ((1, 1_000), (1, 10_000), (1, 100_000), (1, 1_000_000), (10, 100_000),
               (1_000, 1_000), (2_000, 1_000))

_MEASURE = """
import resource, sys, tempfile, time
from pathlib import Path
from terra import uncertainty as U
from terra.io.cases import read_cases
m, n = int(sys.argv[1]), int(sys.argv[2])
path = Path(tempfile.mkdtemp()) / "cases.csv"
path.write_text("tire,soil,load [kgf]\\n" + "".join(
    f"14.00-24-10PR-FG,volcanic-clay-w98.2,{2000 + i % 1000}\\n" for i in range(m)))
table = read_cases(path)
U.propagate(read_cases(path), n=10, seed=1)             # imports and one-off allocations
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
U.propagate(table, n=n, seed=1)
print(before, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, time.perf_counter() - start)
"""


def memory():
    """Peak memory of the propagation by cases and samples, each in a fresh process."""
    print("terra predict --uncertainty N: peak memory of the propagation (fresh process "
          "each; MB)")
    print(f"  {'cases':>6} {'N':>10} {'pairs':>11}  {'before':>7} {'peak':>7} {'added':>7}"
          f"  {'time':>7}")
    for m, n in MEMORY_RUNS:
        done = subprocess.run([sys.executable, "-c", _MEASURE, str(m), str(n)],
                              capture_output=True, text=True, check=True)
        before, peak, seconds = (float(v) for v in done.stdout.split())
        print(f"  {m:>6,} {n:>10,} {m * n:>11,}  {before / 1024:>7.0f} {peak / 1024:>7.0f} "
              f"{(peak - before) / 1024:>7.0f}  {seconds:>6.1f}s")
    return 0


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--memory", action="store_true",
                        help="peak memory of --uncertainty N instead of the CPU cost")
    args = parser.parse_args(argv)
    if args.memory:
        return memory()

    print(f"terra report-uncertainty benchmark (CPU seconds per report, best of "
          f"{args.repeat}; numba installed: {model_has_numba()})")
    worst = 0.0
    for tire, soil, pressure in CASES:
        d = D.design(D.build_case(tire=tire, soil=soil, inflation_pressure=pressure))
        cost = _cpu(target_workload, d, args.repeat)
        base = _cpu(baseline(d, 50 * D.BAND_SAMPLES), d, args.repeat)
        whole = _cpu(uncertainty, d, args.repeat)
        n = model_runs(d)
        worst = max(worst, cost)
        print(f"  {tire} on {soil} ({d.towed.state}):\n"
              f"    4,000 samples x 50 slips: {cost:.3f} s; terra.predict (numpy path) alone on 200,000 "
              f"cases {base:.3f} s; ratio {cost / base:.2f}\n"
              f"    everything the report draws ({n:,} model runs): {whole:.3f} s")
    print(f"  worst, 4,000 samples x 50 slips: {worst:.3f} s   target < {TARGET_CPU} s  "
          f"{'PASS' if worst < TARGET_CPU else 'MISS'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
