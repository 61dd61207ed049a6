"""Benchmark the Dask paths against the local ones, each section in one run.

Usage::

    python benchmarks/bench_dask.py                          # every section
    python benchmarks/bench_dask.py --only reports           # 24 design reports
    python benchmarks/bench_dask.py --only reports --reports 48 --no-pdf
    python benchmarks/bench_dask.py --only predict --predict-rows 2000000
    python benchmarks/bench_dask.py --only sweep --sweep-cases 10000000

reports: the same N design reports (``terra.reports.build:default_jobs``; HTML and PDF
where Chromium is installed) built by the local pool of 2 processes and through a
2-worker Dask cluster (``dask scheduler`` and ``dask worker --nthreads 1``, with their
default nannies, started here on 127.0.0.1 and always stopped), each into a fresh
folder; prints reports/s for both and the ratio Dask/local against its target. Both
builds pay their own warm-up (a pool's preloading, a worker's report processes); the
cluster's start is not counted. The machine's noise is large on a small VM: ``--rounds``
repeats both and compares the medians.

predict: ``terra predict`` of a 10,000,000-row cases file (``--predict-rows``) through a
2-worker cluster against one local pass over 1,000,000 rows (``--baseline-rows``): rows/s
of both, their ratio, and the client's peak memory against its target of 2 GB.

sweep: ``terra sweep`` of about 10,000,000 cases (``--sweep-cases``) to a Parquet dataset,
here and through the 2-worker cluster: cases/s of both, their ratio (target ≥ 1.6) and
the client's peak memory (target ≤ 1 GB).

Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

REPORTS_TARGET = 0.9  # Dask throughput ÷ local, 2 workers against 2 processes
START_TIMEOUT = 60.0  # [s] for the scheduler and the workers to come up


# --- a cluster on this machine ----------------------------------------------------------


@contextlib.contextmanager
def local_dask_cluster(folder: Path, n_workers: int = 2, nthreads: int = 1,
                       nanny: bool = True):
    """A ``dask scheduler`` and *n_workers* ``dask worker`` processes on 127.0.0.1.

    Yields the scheduler's address. The workers run under nannies, as ``dask worker``
    does by default, unless *nanny* is false. Each process runs in its own session, logging into
    *folder*, and is stopped (its session with it) on the way out, whatever happens.
    """
    dask = str(Path(sys.executable).with_name("dask"))
    scheduler_file = folder / "scheduler.json"
    processes = []

    def start(name, *args):
        with open(folder / f"{name}.log", "wb") as log:
            processes.append(subprocess.Popen([dask, *args], stdout=log,
                                              stderr=subprocess.STDOUT, cwd=folder,
                                              start_new_session=True))

    try:
        start("scheduler", "scheduler", "--host", "127.0.0.1", "--port", "0",
              "--no-dashboard", "--scheduler-file", str(scheduler_file),
              "--idle-timeout", "600s")
        deadline = time.monotonic() + START_TIMEOUT
        while not scheduler_file.exists():
            if processes[0].poll() is not None or time.monotonic() > deadline:
                raise RuntimeError("the Dask scheduler did not start: see "
                                   f"{folder / 'scheduler.log'}")
            time.sleep(0.1)
        for i in range(n_workers):
            start(f"worker{i}", "worker", "--scheduler-file", str(scheduler_file),
                  "--nthreads", str(nthreads), "--no-dashboard", "--host", "127.0.0.1",
                  "--name", f"worker{i}", "--death-timeout", "60",
                  "--local-directory", str(folder / f"worker{i}"),
                  *([] if nanny else ["--no-nanny"]))
        from distributed import Client

        with Client(scheduler_file=str(scheduler_file), timeout=START_TIMEOUT) as client:
            client.wait_for_workers(n_workers, timeout=START_TIMEOUT)
        yield json.loads(scheduler_file.read_text())["address"]
    finally:
        # One at a time, the workers first: a worker told to stop while its scheduler
        # stops too sometimes never exits (distributed 2026.8).
        for process in reversed(processes):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(process.pid, signal.SIGTERM)
            try:
                process.wait(20)
            except subprocess.TimeoutExpired:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(process.pid, signal.SIGKILL)
                process.wait(10)


def _jobs(spec: str):
    module, _, func = spec.partition(":")
    if not func:
        raise SystemExit(f"--jobs-from wants 'module:function', got {spec!r}")
    return list(getattr(importlib.import_module(module), func)())


def _verdict(ratio: float, target: float) -> str:
    return f"target >= {target}  {'PASS' if ratio >= target else 'MISS'}"


# --- the sections -----------------------------------------------------------------------


def reports_figures(args) -> int:
    """N reports by the local pool and by the 2-worker cluster: reports/s and the ratio.

    With ``--rounds R`` both builds are made R times, alternately first, each Dask build
    on a cluster of its own (a cluster keeps its workers' report processes warm from one
    build to the next, which a local build cannot); the ratio is that of the medians.
    """
    from terra import __version__
    from terra.batch import build, pdf_available
    from terra.reports.build import PRELOAD

    jobs = _jobs(args.jobs_from)[: args.reports]
    n, pdf = len(jobs), args.pdf and pdf_available()
    print(f"reports: {n} reports ({'HTML and PDF' if pdf else 'HTML only'}), "
          f"{args.workers} local processes against {args.workers} Dask workers of 1 thread"
          f"{'' if args.nanny else ' without nannies'}"
          f"{f', {args.rounds} rounds' if args.rounds > 1 else ''}")
    times = {"local": [], "dask": []}
    results = []
    with tempfile.TemporaryDirectory(prefix="bench-dask-") as tmp:
        tmp = Path(tmp)

        def local_build(folder):
            return build(jobs, folder, n_jobs=args.workers, pdf=pdf, progress=False,
                         preload=PRELOAD, version=__version__)

        def dask_build(folder):
            (folder / "cluster").mkdir(parents=True)
            with local_dask_cluster(folder / "cluster", args.workers,
                                    nanny=args.nanny) as address:
                return build(jobs, folder / "out", pdf=pdf, progress=False, preload=PRELOAD,
                             scheduler=address, version=__version__)

        for i in range(args.rounds):
            order = [("local", local_build), ("dask", dask_build)]
            for name, run in order if i % 2 == 0 else order[::-1]:
                start = time.perf_counter()
                results.append((name, run(tmp / f"{name}{i}")))
                times[name].append(time.perf_counter() - start)
                print(f"  round {i + 1} {name:5s}: {times[name][-1]:6.1f} s", flush=True)

    t_local, t_dask = (statistics.median(times[k]) for k in ("local", "dask"))
    print(f"  local pool ({args.workers} processes): {t_local:6.1f} s   "
          f"{n / t_local:.3f} reports/s")
    print(f"  Dask ({args.workers} workers):          {t_dask:6.1f} s   "
          f"{n / t_dask:.3f} reports/s   (starting the cluster not counted)")
    ratio = t_local / t_dask  # throughput Dask ÷ local
    print(f"  ratio Dask/local: {ratio:.2f}   {_verdict(ratio, REPORTS_TARGET)}")
    statuses = {tuple(j.status for j in r.jobs) for _, r in results}
    if len(statuses) > 1:
        print("  the builds' statuses differ", file=sys.stderr)
    failed = [(name, j) for name, r in results for j in r.failed]
    for name, job in failed:
        print(f"  FAILED ({name}) {job.key}: {job.reason}", file=sys.stderr)
    return 1 if failed or len(statuses) > 1 else 0


PREDICT_ROWS = 10_000_000
BASELINE_ROWS = 1_000_000
CLIENT_RSS_TARGET_MB = 2048.0


def _print_runs(runs, unit):
    """One line per ``(name, count, run's result)``: its time, rate and peak memory, or
    why it failed; returns 1 when one did, else 0."""
    status = 0
    for name, count, (wall, rss, rc, _, err) in runs:
        if rc not in (0, 1):
            print(f"  {name:16}: FAILED (rc {rc}): {err.strip().splitlines()[-1:]}")
            status = 1
            continue
        print(f"  {name:16}: {wall:7.1f} s  {count / wall:10,.0f} {unit}/s  peak RSS "
              f"{rss:7,.0f} MB")
    return status


def predict_figures(args) -> int:
    """``terra predict`` of 10,000,000 rows through the 2-worker cluster, against one local pass.

    Both are the real command in a subprocess (imports included) on files written by the
    seeded generator of benchmarks/bench_predict.py; the local one-pass run reads
    ``--baseline-rows`` rows (it holds its whole file in memory). Prints rows/s of each,
    their ratio, and the client's peak resident memory (``ru_maxrss``) against its target.
    """
    import shutil

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_predict import TERRA, generate, run

    folder = Path(tempfile.mkdtemp(prefix="bench-dask-predict-"))
    status = 0
    try:
        big, small = folder / "cases.csv", folder / "baseline.csv"
        made = generate(big, args.predict_rows, 2024, args.timeout)
        generate(small, args.baseline_rows, 2024, args.timeout)
        local = run([str(TERRA), "predict", str(small), "-o", str(folder / "local.csv")],
                    args.timeout)
        (folder / "cluster").mkdir()
        with local_dask_cluster(folder / "cluster", args.workers, nanny=args.nanny) as address:
            remote = run([str(TERRA), "predict", str(big), "-o", str(folder / "dask.csv"),
                          "--scheduler", address], args.timeout)
        size = big.stat().st_size / 2**20
        print(f"predict: {args.predict_rows:,} rows ({size:,.0f} MB of cases, written in "
              f"{made:.0f} s) through {args.workers} Dask workers, against one local pass "
              f"over {args.baseline_rows:,} rows")
        status = _print_runs((("local, one pass", args.baseline_rows, local),
                              (f"Dask, {args.workers} workers", args.predict_rows, remote)),
                             "rows")
        if not status:
            ratio = (args.predict_rows / remote[0]) / (args.baseline_rows / local[0])
            out = (folder / "dask.csv").stat().st_size / 2**30
            ok = remote[1] <= CLIENT_RSS_TARGET_MB
            print(f"  rows/s Dask / local one pass: {ratio:.2f}")
            print(f"  client peak RSS: {remote[1]:,.0f} MB   target <= "
                  f"{CLIENT_RSS_TARGET_MB:,.0f} MB  {'PASS' if ok else 'MISS'}")
            print(f"  output: {out:.2f} GB of CSV")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return status


#: terra sweep's targets: the client's peak memory, and Dask's rows/s over local's.
SWEEP_RSS_TARGET_MB = 1024.0
SWEEP_RATIO_TARGET = 1.6


def sweep_spec(path: Path, cases: int) -> int:
    """Write a spec of about *cases* cases: every Table 1 tire × Table 2 soil, 25 pressures,
    40 loads and as many slips as make up the rest; returns its number of cases."""
    slips = max(2, round(cases / (13 * 8 * 25 * 40)))
    path.write_text("axes:\n  tire: all\n  soil: all\n"
                    "  inflation_pressure: 0.8:3.2:0.1 kgf/cm**2\n"
                    "  load: 1000:4900:100 kgf\n"
                    f"  slip: 0:1:{1 / (slips - 1)!r}\n", encoding="utf-8")
    return 13 * 8 * 25 * 40 * slips


def sweep_figures(args) -> int:
    """``terra sweep`` of about 10,000,000 cases (``--sweep-cases``) to a Parquet dataset,
    here (one process) and through the 2-worker cluster (each worker writing its own
    parts), the same spec: rows/s of both, their ratio against its target, and the
    client's peak resident memory against its target. Both are the real command in a
    subprocess; the cluster's start is not counted."""
    import shutil

    sys.path.insert(0, str(ROOT / "benchmarks"))
    from bench_predict import TERRA, run

    folder = Path(tempfile.mkdtemp(prefix="bench-dask-sweep-"))
    status = 0
    try:
        spec = folder / "sweep.yaml"
        cases = sweep_spec(spec, args.sweep_cases)
        local = run([str(TERRA), "sweep", str(spec), "-o", str(folder / "local"), "--dataset"],
                    args.timeout)
        (folder / "cluster").mkdir()
        with local_dask_cluster(folder / "cluster", args.workers, nanny=args.nanny) as address:
            remote = run([str(TERRA), "sweep", str(spec), "-o", str(folder / "dask"),
                          "--dataset", "--scheduler", address], args.timeout)
        print(f"sweep: {cases:,} cases to a Parquet dataset (50,000 a part), here and "
              f"through {args.workers} Dask workers")
        status = _print_runs((("local", cases, local),
                              (f"Dask, {args.workers} workers", cases, remote)), "cases")
        if not status:
            ratio = local[0] / remote[0]
            size = sum(p.stat().st_size for p in (folder / "dask").glob("*.parquet")) / 2**20
            print(f"  cases/s Dask / local: {ratio:.2f}   target >= {SWEEP_RATIO_TARGET}  "
                  f"{'PASS' if ratio >= SWEEP_RATIO_TARGET else 'MISS'}")
            print(f"  client peak RSS (Dask run): {remote[1]:,.0f} MB   target <= "
                  f"{SWEEP_RSS_TARGET_MB:,.0f} MB  "
                  f"{'PASS' if remote[1] <= SWEEP_RSS_TARGET_MB else 'MISS'}")
            print(f"  output: {size:,.0f} MB of Parquet in "
                  f"{len(list((folder / 'dask').glob('part-*.parquet')))} parts")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return status


#: The sections, in the order they run; each takes the parsed arguments, returns a status.
SECTIONS = {"reports": reports_figures, "predict": predict_figures, "sweep": sweep_figures}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", action="append", choices=list(SECTIONS),
                    help="run this section only (repeatable; default: all)")
    ap.add_argument("--workers", type=int, default=2,
                    help="local processes and Dask workers (default 2)")
    ap.add_argument("--no-nanny", dest="nanny", action="store_false",
                    help="start the Dask workers without nannies (dask worker --no-nanny)")
    ap.add_argument("--rounds", type=int, default=1,
                    help="run each side this many times, alternately first; the medians "
                         "are compared (default 1)")
    reports = ap.add_argument_group("reports")
    reports.add_argument("--reports", type=int, default=24, metavar="N",
                         help="number of reports (default 24)")
    reports.add_argument("--jobs-from", default="terra.reports.build:default_jobs",
                         help="module:function returning a list of terra.batch.Job "
                              "(default: the design reports)")
    reports.add_argument("--no-pdf", dest="pdf", action="store_false", help="HTML only")
    predict = ap.add_argument_group("predict")
    predict.add_argument("--predict-rows", type=int, default=PREDICT_ROWS, metavar="N",
                         help=f"rows of the cases file sent through Dask (default {PREDICT_ROWS:,})")
    predict.add_argument("--baseline-rows", type=int, default=BASELINE_ROWS, metavar="N",
                         help="rows of the local one-pass run (default 1,000,000)")
    predict.add_argument("--timeout", type=float, default=1800.0,
                         help="seconds before a predict or sweep run is killed (default 1800)")
    sweep = ap.add_argument_group("sweep")
    sweep.add_argument("--sweep-cases", type=int, default=10_000_000, metavar="N",
                       help="about this many cases in the sweep (default 10,000,000)")
    args = ap.parse_args(argv)
    status = 0
    for name in args.only or SECTIONS:
        status |= SECTIONS[name](args)
    return status


if __name__ == "__main__":
    raise SystemExit(main())
