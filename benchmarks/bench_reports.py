"""Benchmark the report batch: N notebooks of a kind vs the floor, and a no-change rebuild.

Usage::

    python benchmarks/bench_reports.py                      # the full 13 × 8 design build
    python benchmarks/bench_reports.py --n 8 --no-pdf
    python benchmarks/bench_reports.py --jobs-from test     # the reporting test notebook
    python benchmarks/bench_reports.py --serial             # also n_jobs=1, for the speedup

The floor is ``notebooks/_empty.ipynb`` (one parameters cell) through the same machinery:
it measures pool start-up, kernel start/stop and rendering with nothing to compute. Both
runs use the same machinery, preloaded modules and forked kernels included, so the ratio
is what the notebooks' own work adds. With the default 104 jobs and PDFs on, the design
run's time is the full 13 × 8 build's, printed against its own target.
``--jobs-from module:function`` takes real jobs: the function returns a list of
``terra.batch.Job``; the first N are used.
"""

from __future__ import annotations

import argparse
import importlib
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from terra.batch import Job, build  # noqa: E402


def test_notebook_jobs(n: int) -> list[Job]:
    """Default kind: the reporting test notebook (numpy, pandas, one figure, one table)."""
    nb = ROOT / "tests" / "data" / "reporting_basic.ipynb"
    return [Job(f"basic{i:03d}", nb, {"load": 1.0 + i, "label": f"case {i}"}, f"Case {i}",
                "benchmark") for i in range(n)]


def floor_jobs(n: int) -> list[Job]:
    nb = ROOT / "notebooks" / "_empty.ipynb"
    return [Job(f"floor{i:03d}", nb, {"index": i}, f"Floor {i}") for i in range(n)]


def jobs_from(spec: str) -> list[Job]:
    module, _, func = spec.partition(":")
    if not func:
        raise SystemExit(f"--jobs-from wants 'module:function', got {spec!r}")
    return list(getattr(importlib.import_module(module), func)())


RATIO_TARGET = 1.5
FULL_BUILD_TARGET = 150.0  # [s] the 13 × 8 design reports with PDFs, 2 cores


def timed_build(jobs, out: Path, n_jobs, pdf: bool):
    from terra import __version__
    from terra.reports.build import PRELOAD

    start = time.perf_counter()
    result = build(jobs, out, n_jobs=n_jobs, pdf=pdf, progress=False, preload=PRELOAD,
                   version=__version__)
    return time.perf_counter() - start, result


def stage_medians(result) -> str:
    stages = {}
    for j in result.jobs:
        for stage, seconds in j.timings.items():
            stages.setdefault(stage, []).append(seconds)
    return "  ".join(f"{s} {statistics.median(v):.2f}s" for s, v in stages.items())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=104, help="number of notebooks (default 104)")
    ap.add_argument("--jobs-from", default="terra.reports.build:default_jobs",
                    help="module:function returning a list of Job (default: the 13 × 8 design "
                         "reports); 'test' for the reporting test notebook")
    ap.add_argument("--n-jobs", type=int, default=None, help="worker processes (default: cores)")
    ap.add_argument("--no-pdf", dest="pdf", action="store_false", help="HTML only")
    ap.add_argument("--serial", action="store_true", help="also time n_jobs=1 for the speedup")
    args = ap.parse_args(argv)

    jobs = test_notebook_jobs(args.n) if args.jobs_from == "test" \
        else jobs_from(args.jobs_from)[: args.n]
    n = len(jobs)
    with tempfile.TemporaryDirectory(prefix="bench-reports-") as tmp:
        tmp = Path(tmp)
        t_floor, r_floor = timed_build(floor_jobs(n), tmp / "floor", args.n_jobs, args.pdf)
        t_kind, r_kind = timed_build(jobs, tmp / "kind", args.n_jobs, args.pdf)
        t_again, r_again = timed_build(jobs, tmp / "kind", args.n_jobs, args.pdf)
        print(f"{n} notebooks, pdf={r_kind.pdf}, workers={args.n_jobs or 'cores'}")
        print(f"  floor  (_empty.ipynb): {t_floor:6.2f} s   {t_floor / n:.2f} s/notebook"
              f"   [{stage_medians(r_floor)}]")
        print(f"  kind   ({jobs[0].notebook.name}): {t_kind:6.2f} s   {t_kind / n:.2f} s/notebook"
              f"   [{stage_medians(r_kind)}]")
        ratio = t_kind / t_floor
        print(f"  ratio kind/floor: {ratio:.2f}   target <= {RATIO_TARGET}  "
              f"{'PASS' if ratio <= RATIO_TARGET else 'MISS'}")
        if n == 104 and args.jobs_from.endswith(":default_jobs") and r_kind.pdf:
            print(f"  full 13 x 8 build with PDFs: {t_kind:.1f} s   target <= {FULL_BUILD_TARGET:.0f} s"
                  f"  {'PASS' if t_kind <= FULL_BUILD_TARGET else 'MISS'}")
        print(f"  no-change rebuild: {t_again:.3f} s "
              f"({len(r_again.by_status('cached'))}/{n} cached)   target <= 3 s  "
              f"{'PASS' if t_again <= 3 else 'MISS'}")
        failed = r_kind.failed + r_floor.failed
        if args.serial:
            t_serial, _ = timed_build(jobs, tmp / "serial", 1, args.pdf)
            print(f"  serial (1 worker): {t_serial:.2f} s   speedup {t_serial / t_kind:.2f}x")
    for j in failed:
        print(f"  FAILED {j.key}: {j.reason}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
