"""End-to-end ``terra predict`` on a large cases CSV against Arrow and pandas read/write floors.

Run from the repository root::

    .venv/bin/python benchmarks/bench_predict.py [--rows 1000000] [--repeat 1] [--profile]
        [--mobility [--mobility-rows 100000]]

It writes (seeded numpy RNG) a cases CSV of N rows, ``tire,soil,inflation_pressure
[kgf/cm**2],load [kgf],slip [-]``, tire and soil ids drawn from the bundled ids, pressure
uniform 0.8–3.0, load uniform 1500–5000, slip uniform 0–1, into a temporary folder that is
removed at the end. Then, each ``--repeat`` times, best kept:

* terra: the real command, ``.venv/bin/terra predict CASES -o OUT``, as a subprocess
  (interpreter start-up and imports included): wall time and peak resident memory;
* the Arrow floor: a subprocess that first reads terra's own output file into an Arrow
  table (untimed), then times ``pyarrow.csv.read_csv(CASES)`` plus writing that table as
  CSV (terra's header line, then ``pyarrow.csv.write_csv`` of the rows, Arrow's defaults:
  its reader on all cores, its writer on one) -- reading the same input and writing the
  same output with nothing computed, as fast as Arrow does it. The ratio terra / this
  floor is the target (at most 2 on 1,000,000 rows);
* the pandas floor: the same with pandas (output loaded untimed, columns that are wholly
  empty put back as the empty text terra writes; timed ``pd.read_csv(CASES)`` plus
  ``frame.to_csv(OUT2, index=False)``), the writer terra used before issue 21;
* where terra's time goes: a subprocess that runs the command's stages in one pass in
  one process, each timed -- imports, the input layer (``read_cases``: reading and
  resolving), the model (``predict_table``), building the output frame (``output_frame``)
  and writing it (``write_table``; of which converting the frame to Arrow). The command
  itself computes a CSV of 20 MB or more in parts, two at a time on two threads, where
  these stages overlap.

It prints rows, both floors, terra, the ratios, terra's rows/s and peak RSS, with the
targets and PASS/MISS, whether the Arrow floor's file is byte-identical to terra's, and
the stages.
Peak RSS is ``ru_maxrss`` of each child from ``os.wait4`` (KiB on Linux). On Linux that
figure is at least the spawning process' resident size (exec keeps the old image's high
water mark), so this process imports nothing heavy: the CSV is written by a child too.

``--mobility`` then compares, on a ``--mobility-rows`` file (default 100,000 rows: the
file above with a ``required_pull [kgf]`` column, uniform 0–0.3 of each row's load),
``terra predict --mobility`` with plain ``terra predict`` on the same file, both the real
command as above: wall and CPU seconds (user + system of the child), peak RSS, and the
ratio of wall times against its target (the mobility columns cost at most 10 times the
plain command).

Then the same cases as a Parquet file (written by pyarrow, untimed) through
``terra predict CASES.parquet -o OUT.parquet``: wall time, rows/s (target ≥ 150,000) and
peak RSS (target ≤ 1.5 GB), and how many times faster than CSV → CSV in the same run.

``--profile`` also runs ``python -m cProfile -o PROF -m terra.cli predict`` (terra in the
profiled process) on a ``--profile-rows`` file (default 200,000) and prints the top 20
functions by cumulative time (terra's own, then all), the top 15 by own time and
the callers of the five heaviest.
"""

import argparse
import ast
import filecmp
import os
import pstats
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
TERRA = Path(PYTHON).with_name("terra")          # the console script beside this Python

TARGET_RATIO = 2.0         # terra / Arrow floor, wall seconds (1,000,000 rows)
TARGET_PANDAS_RATIO = 2.5  # terra / pandas floor: the target before the Arrow writer
TARGET_RSS_MB = 2048.0     # terra peak resident memory
TARGET_MOBILITY_RATIO = 10.0   # terra predict --mobility / terra predict, wall seconds
HEADER = "tire,soil,inflation_pressure [kgf/cm**2],load [kgf],slip [-]"

GENERATE = textwrap.dedent("""
    import sys
    import numpy as np
    import pandas as pd
    from terra.io import paper

    path, n, seed = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    pull = sys.argv[4:] == ["pull"]
    rng = np.random.default_rng(seed)
    tires = np.array(paper.tire_ids(), dtype=object)
    soils = np.array(paper.soil_ids(), dtype=object)
    frame = pd.DataFrame({
        "tire": tires[rng.integers(0, len(tires), n)],
        "soil": soils[rng.integers(0, len(soils), n)],
        "inflation_pressure [kgf/cm**2]": rng.uniform(0.8, 3.0, n),
        "load [kgf]": rng.uniform(1500.0, 5000.0, n),
        "slip [-]": rng.uniform(0.0, 1.0, n),
    })
    if pull:
        frame["required_pull [kgf]"] = rng.uniform(0.0, 0.3, n) * frame["load [kgf]"]
    frame.to_csv(path, index=False)
""")

ARROW_FLOOR = textwrap.dedent("""
    import sys
    import time
    import pyarrow as pa
    from pyarrow import csv

    cases, terra_out, out = sys.argv[1:4]
    with open(terra_out, "rb") as f:            # untimed: terra's header and output table
        header = f.readline()
    table = csv.read_csv(terra_out)
    start = time.perf_counter()
    csv.read_csv(cases)
    read = time.perf_counter()
    with pa.OSFile(out, "wb") as sink:
        sink.write(header)
        csv.write_csv(table, sink, csv.WriteOptions(include_header=False))
    end = time.perf_counter()
    print(repr(end - start), repr(read - start), repr(end - read))
""")

PANDAS_FLOOR = textwrap.dedent("""
    import sys
    import time
    import pandas as pd

    cases, terra_out, out = sys.argv[1:4]
    frame = pd.read_csv(terra_out)              # untimed (floats read back exactly)
    for name in frame.columns:                  # all-empty text columns read back as NaN
        if frame[name].isna().all():
            frame[name] = pd.Series("", index=frame.index, dtype=object)
    start = time.perf_counter()
    pd.read_csv(cases)
    frame.to_csv(out, index=False)
    print(f"{time.perf_counter() - start!r}")
""")


STAGES = textwrap.dedent("""
    import sys
    import time

    cases, out, units = sys.argv[1:4]
    t0 = time.perf_counter()
    import terra.cli  # noqa: F401 - what the command imports before it reads
    from terra import table_files
    from terra.io import cases as c, tables
    from terra.output import output_frame
    t1 = time.perf_counter()
    table = c.read_cases(cases)
    t2 = time.perf_counter()
    result = c.predict_table(table)
    t3 = time.perf_counter()
    frame = output_frame(table, result, units)
    t4 = time.perf_counter()
    table_files.csv_table(frame)
    t5 = time.perf_counter()
    tables.write_table(frame, out)
    t6 = time.perf_counter()
    print(" ".join(repr(t) for t in (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t6 - t5, t5 - t4)))
""")
STAGE_NAMES = ("imports", "input layer (read_cases: read, resolve)", "model (predict_table)",
               "frame building (output_frame)", "writing (write_table)")


def _parts_from_bytes():
    """``terra.cli.PARTS_FROM_BYTES``, read from its source: importing terra here would
    raise this process' resident size, which every child would report as its own."""
    tree = ast.parse((ROOT / "terra" / "cli.py").read_text(encoding="utf-8"))
    return next(ast.literal_eval(node.value) for node in tree.body
                if isinstance(node, ast.Assign)
                and any(getattr(t, "id", "") == "PARTS_FROM_BYTES" for t in node.targets))


def run(cmd, timeout, cpu=None):
    """Run a child; return (wall s, peak RSS MB, rc, stdout, stderr); rc None on timeout.

    ``cpu``, a list, gets the child's CPU seconds (user + system) appended."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        child = subprocess.Popen(cmd, stdout=out, stderr=err, cwd=ROOT)
        deadline = start + timeout
        timed_out = False
        while True:
            pid, status, usage = os.wait4(child.pid, os.WNOHANG)
            if pid:
                break
            if time.perf_counter() > deadline:
                child.kill()
                timed_out = True
                pid, status, usage = os.wait4(child.pid, 0)
                break
            time.sleep(0.005)
        wall = time.perf_counter() - start
        child.returncode = os.waitstatus_to_exitcode(status)    # reaped here, not by Popen
        rss_mb = usage.ru_maxrss / 1024.0 if sys.platform.startswith("linux") \
            else usage.ru_maxrss / 2**20     # bytes on macOS
        if cpu is not None:
            cpu.append(usage.ru_utime + usage.ru_stime)
        out.seek(0)
        err.seek(0)
        rc = None if timed_out else child.returncode
        return wall, rss_mb, rc, out.read().decode(), err.read().decode()


def generate(path, rows, seed, timeout, pull=False):
    wall, _, rc, _, err = run([PYTHON, "-c", GENERATE, str(path), str(rows), str(seed)]
                              + ["pull"] * pull, timeout)
    if rc != 0:
        raise SystemExit(f"writing the cases file failed (rc {rc}):\n{err}")
    return wall


def _verdict(ok):
    return "PASS" if ok else "MISS"


def _last_line(text):
    lines = [line for line in text.strip().splitlines() if line.strip()]
    return lines[-1] if lines else "(no output)"


def mobility(folder, rows, seed, timeout, units, repeat):
    """``terra predict --mobility`` against plain ``terra predict`` on one file; True if
    both ran."""
    cases = folder / f"mobility_{rows}.csv"
    generate(cases, rows, seed, timeout, pull=True)
    out = folder / "mobility_out.csv"
    plain = [str(TERRA), "predict", str(cases), "-o", str(out)] + \
        (["--units", units] if units != "si" else [])
    timings = {}
    for label, cmd in (("plain", plain), ("mobility", plain + ["--mobility"])):
        for _ in range(max(1, repeat)):
            cpu = []
            wall, rss, rc, _, err = run(cmd, timeout, cpu)
            if rc not in (0, 1) or not out.exists():
                print(f"\nterra predict{' --mobility' * (label == 'mobility')} on {rows:,} "
                      f"rows FAILED: {'killed after %.0f s' % timeout if rc is None else f'rc {rc}'}"
                      f": {_last_line(err)}")
                return False
            best = timings.get(label)
            if best is None or wall < best[0]:
                timings[label] = (wall, cpu[0], rss, _last_line(err))
            out.unlink()
    (p_wall, p_cpu, p_rss, _), (m_wall, m_cpu, m_rss, said) = timings["plain"], timings["mobility"]
    ratio = m_wall / p_wall
    print(f"\nterra predict --mobility against plain terra predict ({rows:,} rows with a "
          f"required_pull, best of {max(1, repeat)}, --units {units}; {os.cpu_count()} cores)")
    print(f"  terra predict            : {p_wall:14.2f} s   (CPU {p_cpu:.2f} s; peak RSS "
          f"{p_rss:,.0f} MB)")
    print(f"  terra predict --mobility : {m_wall:14.2f} s   (CPU {m_cpu:.2f} s; peak RSS "
          f"{m_rss:,.0f} MB; {rows / m_wall:,.0f} rows/s)")
    print(f"  ratio mobility/plain     : {ratio:14.2f} x          "
          f"target <= {TARGET_MOBILITY_RATIO:g} x     {_verdict(ratio <= TARGET_MOBILITY_RATIO)}")
    print(f"  terra said               : {said}")
    return True


TARGET_PARQUET_ROWS_PER_S = 150_000   # terra predict Parquet -> Parquet
TARGET_PARQUET_RSS_MB = 1536.0
TO_PARQUET = textwrap.dedent("""
    import sys
    import pyarrow.csv, pyarrow.parquet
    pyarrow.parquet.write_table(pyarrow.csv.read_csv(sys.argv[1]), sys.argv[2])
""")


def parquet(folder, cases, rows, timeout, units, repeat, csv_wall):
    """``terra predict`` of the same cases as a Parquet file into Parquet: rows/s and peak
    memory against their targets, and the ratio to the CSV run's wall time (same run)."""
    source = folder / "cases.parquet"
    subprocess.run([PYTHON, "-c", TO_PARQUET, str(cases), str(source)], check=True,
                   timeout=timeout)
    runs = []
    for _ in range(repeat):
        wall, rss, code, _, err = run([str(TERRA), "predict", str(source), "-o",
                                       str(folder / "out.parquet"), "--units", units], timeout)
        if code not in (0, 1):
            print(f"\nterra predict Parquet -> Parquet FAILED: {_last_line(err)}")
            return False
        runs.append((wall, rss, _last_line(err)))
    wall, rss, said = min(runs)
    rate = rows / wall
    size = (folder / "out.parquet").stat().st_size / 2**20
    print(f"\nterra predict Parquet -> Parquet ({rows:,} rows; the same cases as Parquet)")
    print(f"  wall                     : {wall:14.2f} s   ({csv_wall / wall:.1f}x faster than "
          "CSV -> CSV above)")
    print(f"  rows/s                   : {rate:14,.0f}            target >= "
          f"{TARGET_PARQUET_ROWS_PER_S:,}  {_verdict(rate >= TARGET_PARQUET_ROWS_PER_S)}")
    print(f"  peak RSS                 : {rss:14,.0f} MB         target <= "
          f"{TARGET_PARQUET_RSS_MB:,.0f} MB  {_verdict(rss <= TARGET_PARQUET_RSS_MB)}")
    print(f"  output                   : {size:14,.1f} MB of Parquet (snappy)")
    print(f"  terra said               : {said}")
    return True


def profile(folder, rows, seed, timeout, top):
    cases = folder / f"profile_{rows}.csv"
    generate(cases, rows, seed, timeout)
    prof = folder / "predict.prof"
    cmd = [PYTHON, "-m", "cProfile", "-o", str(prof), "-m", "terra.cli", "predict", str(cases),
           "-o", str(folder / "profile_out.csv")]
    wall, rss, rc, _, err = run(cmd, timeout)
    print(f"\nprofile: terra predict under cProfile on {rows:,} rows: {wall:.2f} s wall, "
          f"peak RSS {rss:,.0f} MB, rc {rc}")
    if rc is None:
        print(f"  (killed after {timeout:.0f} s; no profile written)")
        return
    print(f"  terra said: {_last_line(err)}")
    if not prof.exists():
        print(f"  no profile written; stderr:\n{err}")
        return
    stats = pstats.Stats(str(prof))
    print(f"\nterra's own functions (path contains /terra/), top {top} by cumulative time:")
    stats.sort_stats("cumulative").print_stats(r"/terra/(?!\.venv)", top)
    stats.strip_dirs()
    print(f"top {top} by cumulative time:")
    stats.sort_stats("cumulative").print_stats(top)
    print("top 15 by own time (tottime):")
    stats.sort_stats("tottime").print_stats(15)
    heavy = stats.fcn_list[:5]                  # sorted by tottime just above
    print("callers of the 5 heaviest by own time:")
    for func in heavy:
        callers = stats.stats[func][4]
        ranked = sorted(callers.items(), key=lambda kv: -kv[1][2])[:4]   # by tottime in caller
        print(f"  {pstats.func_std_string(func)} <- " + "; ".join(
            f"{pstats.func_std_string(c)} ({v[2]:.3f} s)" for c, v in ranked))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=1_000_000, help="cases in the CSV")
    parser.add_argument("--repeat", type=int, default=1, help="timings of each; best is kept")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--units", choices=("si", "paper"), default="si",
                        help="terra's --units (the floors write whatever terra wrote)")
    parser.add_argument("--timeout", type=float, default=300.0,
                        help="seconds before a child is killed and reported as too slow")
    parser.add_argument("--mobility", action="store_true",
                        help="also compare terra predict --mobility with plain terra predict")
    parser.add_argument("--mobility-rows", type=int, default=100_000)
    parser.add_argument("--profile", action="store_true",
                        help="also profile terra predict in-process with cProfile")
    parser.add_argument("--profile-rows", type=int, default=200_000)
    parser.add_argument("--top", type=int, default=20, help="profile lines by cumulative time")
    args = parser.parse_args(argv)
    if not TERRA.exists():
        raise SystemExit(f"no terra command beside {PYTHON} (pip install -e . in the venv)")

    folder = Path(tempfile.mkdtemp(prefix="terra_bench_predict_"))
    try:
        cases = folder / "cases.csv"
        gen = generate(cases, args.rows, args.seed, args.timeout)
        with open(cases) as f:
            assert f.readline().strip() == HEADER
        size = cases.stat().st_size / 2**20
        terra_out, floor_out = folder / "terra_out.csv", folder / "floor_out.csv"
        stage_out = folder / "stage_out.csv"

        terra_runs, arrow_runs, pandas_runs, stage_runs = [], [], [], []
        terra_cmd = [str(TERRA), "predict", str(cases), "-o", str(terra_out)]
        if args.units != "si":
            terra_cmd += ["--units", args.units]
        failed = None
        for _ in range(max(1, args.repeat)):
            wall, rss, rc, _, err = run(terra_cmd, args.timeout)
            if rc is None:
                failed = f"killed after {args.timeout:.0f} s (too slow)"
                break
            if rc not in (0, 1) or not terra_out.exists():    # 1: some rows had errors
                failed = f"rc {rc}: {_last_line(err)}"
                break
            terra_runs.append((wall, rss, _last_line(err)))
            for script, runs in ((ARROW_FLOOR, arrow_runs), (PANDAS_FLOOR, pandas_runs)):
                fwall, frss, frc, fout, ferr = run(
                    [PYTHON, "-c", script, str(cases), str(terra_out), str(floor_out)],
                    args.timeout)
                if frc != 0:
                    raise SystemExit(f"floor failed (rc {frc}):\n{ferr}")
                runs.append(([float(x) for x in fout.split()], fwall, frss))
                if script is ARROW_FLOOR:
                    # in blocks: a whole read would raise this process' resident size,
                    # which every child started afterwards reports as its own peak
                    same = filecmp.cmp(terra_out, floor_out, shallow=False)
            swall, _, src, sout, serr = run([PYTHON, "-c", STAGES, str(cases), str(stage_out),
                                            args.units], args.timeout)
            if src != 0:
                raise SystemExit(f"the stages failed (rc {src}):\n{serr}")
            stage_runs.append([float(x) for x in sout.split()])

        print(f"terra predict end-to-end benchmark ({args.rows:,} rows, {size:,.1f} MB cases "
              f"CSV written in {gen:.1f} s; Python {sys.version.split()[0]}, "
              f"best of {max(1, args.repeat)}, --units {args.units}; {os.cpu_count()} cores, "
              f"load average {os.getloadavg()[0]:.2f})")
        if failed:
            print(f"  terra predict FAILED: {failed}")
            if terra_runs:
                print(f"  earlier run: {terra_runs[0][0]:.2f} s")
        else:
            t_wall = min(r[0] for r in terra_runs)
            t_rss = max(r[1] for r in terra_runs)
            a_time, a_read, a_write = min(r[0] for r in arrow_runs)
            a_wall = min(r[1] for r in arrow_runs)
            p_time = min(r[0][0] for r in pandas_runs)
            p_wall = min(r[1] for r in pandas_runs)
            p_rss = max(r[2] for r in pandas_runs)
            ratio, p_ratio = t_wall / a_time, t_wall / p_time
            out_mb = terra_out.stat().st_size / 2**20
            print(f"  rows                     : {args.rows:14,}")
            print(f"  terra predict CSV -> CSV : {t_wall:14.2f} s   "
                  f"({args.rows / t_wall:,.0f} rows/s; the command, imports included)")
            print(f"  Arrow floor              : {a_time:14.2f} s   (read_csv {a_read:.2f} s, "
                  f"write_csv {a_write:.2f} s; subprocess wall {a_wall:.2f} s)")
            print(f"  pandas floor             : {p_time:14.2f} s   (read_csv + to_csv; "
                  f"subprocess wall {p_wall:.2f} s incl. the untimed load; peak RSS "
                  f"{p_rss:,.0f} MB)")
            print(f"  ratio terra/Arrow floor  : {ratio:14.2f} x          "
                  f"target <= {TARGET_RATIO} x    {_verdict(ratio <= TARGET_RATIO)}")
            print(f"  ratio terra/pandas floor : {p_ratio:14.2f} x          "
                  f"target <= {TARGET_PANDAS_RATIO} x    "
                  f"{_verdict(p_ratio <= TARGET_PANDAS_RATIO)}")
            print(f"  terra peak RSS           : {t_rss:14,.0f} MB         "
                  f"target <= {TARGET_RSS_MB:,.0f} MB  {_verdict(t_rss <= TARGET_RSS_MB)}")
            print(f"  output                   : {out_mb:14,.1f} MB; the Arrow floor's file "
                  f"{'byte-identical to' if same else 'DIFFERS from'} terra's")
            print(f"  terra said               : {terra_runs[-1][2]}")
            stages = min(stage_runs, key=lambda r: sum(r[:5]))
            total = sum(stages[:5])
            how = ("in parts, two at a time on two threads" if cases.stat().st_size
                   >= _parts_from_bytes() else "in one pass too")
            print(f"\nwhere terra's time goes: its stages in one pass in one process, "
                  f"{total:.2f} s in all (the command computes this file {how}: "
                  f"{t_wall:.2f} s)")
            for name, seconds in zip(STAGE_NAMES, stages):
                print(f"  {name:40} : {seconds:7.2f} s  {100 * seconds / total:5.1f} %")
            print(f"  {'  of which the frame to Arrow':40} : {stages[5]:7.2f} s")
        if not failed and not parquet(folder, cases, args.rows, args.timeout, args.units,
                                      args.repeat, t_wall):
            failed = "terra predict Parquet -> Parquet"
        if args.mobility and not mobility(folder, args.mobility_rows, args.seed, args.timeout,
                                          args.units, args.repeat):
            failed = failed or "terra predict --mobility"
        if args.profile or failed:
            profile(folder, args.profile_rows, args.seed, args.timeout, args.top)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
