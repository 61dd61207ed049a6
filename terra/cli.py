"""The ``terra`` command: ``predict``, ``select``, ``sweep``, ``reports``, ``calibrate``
and ``app``.

>>> args = build_parser().parse_args(["predict", "cases.csv", "-o", "out.csv", "--units", "paper"])
>>> args.command, args.output, args.units
('predict', 'out.csv', 'paper')"""

import argparse
import contextlib
import signal
import sys
import threading
from pathlib import Path

from . import __version__
from .parquet_files import COMPRESSIONS as PARQUET_COMPRESSIONS
from .serve import APP_PORT


class Terminated(BaseException):
    """SIGTERM (``timeout``, Slurm, Kubernetes): unwinds like Ctrl-C, so that every
    ``finally`` runs and no temporary file is left."""


@contextlib.contextmanager
def _sigterm_unwinds():
    """In the block, SIGTERM raises :class:`Terminated` (once: a second is ignored, so it
    cannot cut the clean-up short). Only in the main thread, where signals are handled."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminated(signum, frame):
        signal.signal(signum, signal.SIG_IGN)
        raise Terminated

    previous = signal.signal(signal.SIGTERM, terminated)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _predict(args):
    # lazy, as in every command: pandas, pint and the input layer stay off --help and
    # --version, and each command loads only what it runs
    from .crosscheck import parse_models
    from .files import check_output, remove_stale_temps
    from .io import parameters, tables
    from .output import SUFFIXES

    suffix = Path(args.output).suffix.lower()
    if suffix not in SUFFIXES:
        raise tables.TableError(", ".join(SUFFIXES), path=args.output,
                                problem=f"unknown output type {suffix or '(none)'!r}")
    if args.compression is not None and suffix != ".parquet":
        raise ValueError("--compression is not allowed with a " + suffix + " output; "
                         "allowed: with a .parquet output")
    # before any reading or computing: not the cases file, and a folder that can be written
    check_output(args.output, [("cases file", args.cases)])
    models = ()
    if args.models is not None:
        models = parse_models(args.models)
    if args.uncertainty is not None:
        parameters.check_samples(args.uncertainty, "--uncertainty")
    if args.seed is not None:
        parameters.check_seed(args.seed, "--seed", ", with --uncertainty N",
                              usable=args.uncertainty is not None)
    output = Path(args.output)
    # those of this output left by killed runs (of processes provably gone)
    remove_stale_temps(output.parent, output.name)
    with _sigterm_unwinds():
        # Parquet is written part by part whatever the file, and so is a large CSV as CSV:
        # memory bounded by a part, two parts computed while the one before is written
        if args.scheduler is not None or args.partition_rows is not None or \
                suffix == ".parquet" or (suffix == ".csv" and _large_csv(args.cases)):
            return _predict_in_parts(args, models, suffix)
        return _predict_whole(args, models)


#: A CSV cases file from this size [bytes] (about four parts) is computed in parts.
PARTS_FROM_BYTES = 20_000_000


def _large_csv(cases):
    path = Path(cases)
    return path.suffix.lower() == ".csv" and path.is_file() and \
        path.stat().st_size >= PARTS_FROM_BYTES


#: Good rows (times samples, with --uncertainty) from which a one-pass --mobility shows a
#: progress bar: about 5 s of work.
MOBILITY_BAR_ROWS = 20_000


def _predict_whole(args, models):
    """``terra predict`` in one pass."""
    from .io import cases                   # lazy: as in _predict
    from .output import header_layout, predict_output, run_options, write_output

    table = cases.read_cases(args.cases)
    suffix = Path(args.output).suffix.lower()
    parquet = suffix == ".parquet"
    good = int(table.ok.sum())
    # bars where a stage takes more than a few seconds
    samples = args.uncertainty or 0
    bars = [_bar(args, total=good, unit="case", desc="uncertainty")
            if samples and table.n * samples >= 5_000_000 else None,
            _bar(args, total=good, unit="case", desc="mobility")
            if args.mobility and good >= MOBILITY_BAR_ROWS else None,
            _bar(args, total=good, unit="case", desc="mobility uncertainty")
            if args.mobility and good * samples >= MOBILITY_BAR_ROWS else None]
    updates = [None if bar is None else bar.update for bar in bars]
    try:
        frame, propagation = predict_output(
            table, args.units, models, args.uncertainty,
            args.seed if args.uncertainty else None, progress=updates[0],
            layout=header_layout(table.columns.values(), models, args.mobility)
            if parquet else None,
            mobile=args.mobility, mobility_progress=updates[1], spread_progress=updates[2],
            as_frame=suffix == ".xlsx")        # CSV and Parquet: written from the arrays
    finally:
        for bar in bars:
            if bar is not None:
                bar.close()
    if propagation is not None:
        print(f"uncertainty: {args.uncertainty} samples per case, seed {propagation.seed}",
              file=sys.stderr)
    write_output(frame, args.output, run_options(
        args.cases, args.units, models, args.uncertainty,
        propagation.seed if propagation is not None else None, args.mobility,
        table.columns.values()), args.compression)
    problems = cases.messages(table)
    for message in problems:
        print(message, file=sys.stderr)
    warned = int((frame["warnings [-]"] != "").sum())
    return _predicted(table.n, len(problems), warned, args.output)


def _predicted(n, errors, warned, output):
    print(f"{n} case{'s' * (n != 1)}: {n - errors} computed, {errors} with "
          f"errors{f', {warned} with warnings' if warned else ''}; written to {output}",
          file=sys.stderr)
    return 1 if errors else 0


def _bar(args, **options):
    """A progress bar on stderr where the reports extra installs tqdm, else None."""
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(leave=False, file=sys.stderr, dynamic_ncols=True, **options)


def _predict_in_parts(args, models, suffix):
    """``terra predict`` part by part: here with --partition-rows, or on Dask."""
    from . import cluster, partitioned      # lazy: as in _predict
    from .output import run_options
    from .uncertainty import fresh_seed

    rows = partitioned.PART_ROWS if args.partition_rows is None else args.partition_rows
    if rows < 1:
        raise ValueError(f"--partition-rows = {rows} is not allowed; allowed: a number of "
                         f"rows ≥ 1 (default {partitioned.PART_ROWS})")
    if args.scheduler is not None:                  # a bad address: refused before any work
        cluster.check_address(args.scheduler)
        cluster.timeout()
    table = partitioned.check(args.cases, rows)     # a bad header: refused before any work
    seed = None
    if args.uncertainty:
        seed = fresh_seed() if args.seed is None else args.seed
        print(f"uncertainty: {args.uncertainty} samples per case, seed {seed}",
              file=sys.stderr)
    options = partitioned.Options(str(args.cases), args.units, models, args.uncertainty, seed,
                                  csv=suffix == ".csv", mobility=args.mobility,
                                  parquet=suffix == ".parquet")
    written = {"metadata": run_options(args.cases, args.units, models, args.uncertainty,
                                       seed, args.mobility), "compression": args.compression}
    bar = []                      # made at the first part, after any note of the cluster's

    def progress(n):
        if not bar:
            bar.append(_bar(args, unit="case", unit_scale=True, desc="predict"))
        if bar[0] is not None:
            bar[0].update(n)

    def say(message):
        if bar and bar[0] is not None:
            bar[0].write(message, file=sys.stderr)
        else:
            print(message, file=sys.stderr)

    try:
        if args.scheduler is not None:
            summary = partitioned.predict_on_dask(args.scheduler, args.cases, args.output,
                                                  options, rows, progress, say, table=table,
                                                  **written)
        else:
            with partitioned.on_threads() as (submit, in_flight):
                summary = partitioned.predict_file(args.cases, args.output, options, submit,
                                                   in_flight, rows, progress, say, table=table,
                                                   **written)
    finally:
        if bar and bar[0] is not None:
            bar[0].close()
    return _predicted(summary.cases, summary.errors, summary.warned, args.output)


def _select(args):
    """``terra select``: the tires and pressures that keep a machine moving (docs/machine.md,
    "Choosing tires and pressures")."""
    from .files import check_output, remove_stale_temps  # lazy: as in _predict
    from .io import catalogue, parameters, tables
    from .io.machine import read_machine
    from .selection import frame, recommendation, select, tire_label

    suffix = Path(args.output).suffix.lower()
    if suffix not in tables.WRITE_SUFFIXES:
        raise tables.TableError(", ".join(tables.WRITE_SUFFIXES), path=args.output,
                                problem=f"unknown output type {suffix or '(none)'!r}")
    inputs = [("machine file", args.machine), ("soils file", args.soils),
              ("tire catalogue", args.tires), ("site file", args.site)]
    check_output(args.output, inputs)
    site_output = None
    if args.site_output and not args.site:
        raise ValueError("--site-output is not allowed without --site; allowed: with "
                         "--site SITE")
    if args.site:
        site_output = Path(args.site_output or Path(args.output).with_name(
            f"{Path(args.output).stem}-site{suffix}"))
        if site_output.suffix.lower() not in tables.WRITE_SUFFIXES:
            raise tables.TableError(", ".join(tables.WRITE_SUFFIXES), path=site_output,
                                    problem=f"unknown output type {site_output.suffix!r}")
        check_output(site_output, inputs + [("results file", args.output)])
    samples = None
    if args.uncertainty is not None:
        samples = parameters.check_samples(args.uncertainty, "--uncertainty")
    if args.seed is not None:
        parameters.check_seed(args.seed, "--seed", ", with --uncertainty N",
                              usable=args.uncertainty is not None)
    if args.per_axle and samples:
        raise ValueError("--per-axle is not allowed with --uncertainty; allowed: one of them "
                         "(per-axle pressures are tried without uncertainty)")
    pressures = None if args.pressures is None else parameters.check_pressures(args.pressures)
    machine = read_machine(args.machine)
    site = None
    if args.site:
        from .io.site import read_site  # lazy: with --site only

        site = read_site(args.site)
    soils = catalogue.argument(args.soils, "soil", "--soils")
    tires = None if args.tires is None else catalogue.argument(args.tires, "tire", "--tires")
    output = Path(args.output)
    remove_stale_temps(output.parent, output.name)
    with _sigterm_unwinds():
        sel = select(machine, soils, pressures, tires, per_axle=args.per_axle,
                     samples=samples, seed=args.seed)
        tables.write_table(frame(sel, args.units), args.output)
        if site is not None:
            from . import site as on_site  # lazy: with --site only

            remove_stale_temps(site_output.parent, site_output.name)
            there = on_site.for_selection(sel, site, samples=sel.samples or None,
                                          seed=sel.seed)
            tables.write_table(on_site.frame(there, args.units), site_output)
    if sel.samples:
        print(f"uncertainty: {sel.samples} samples per case, seed {sel.seed}", file=sys.stderr)
    print(recommendation(sel), file=sys.stderr)
    moving = f"{len(sel.order)} tire" + ("s move" if len(sel.order) != 1 else " moves")
    print(f"{len(sel.tires)} tires × {len(sel.soils)} soils × {len(sel.pressures)} pressures: "
          f"{moving} on every soil; written to {args.output}", file=sys.stderr)
    if site is not None:
        print(f"site: {len(site)} points, tire {tire_label(there.tire)}: no-go on "
              f"{there.share_no_go:.1%} of its {there.share_of}; written to {site_output}",
              file=sys.stderr)
    return 0


def _sweep(args):
    from . import sweep      # lazy: the sweep's spec and parts, with this command only

    with _sigterm_unwinds():
        return sweep.main(args, bar=lambda **options: _bar(args, **options))


def _reports(args):
    from .reports import build      # lazy: the report machinery stays out of `terra predict`

    return build.main(args)


def calibrate(args):
    """``terra calibrate MEASURED --fit a,b -o overrides.yaml``; returns the exit code."""
    import math

    import pandas as pd

    from .analysis import calibration   # lazy: as for reports, off the predict path
    from .files import check_output
    from .io import overrides

    try:
        # before any fitting: the output is none of the inputs, and can be written
        check_output(args.output, [("measured-data file", getattr(args, "measured", None)),
                                   ("load–deflection file", getattr(args, "deflection", None)),
                                   ("overrides file", getattr(args, "overrides", None))])
        overrides.check_output(args.output)
        calibration.parse_fit(args.fit)
        result = calibration.calibrate(getattr(args, "measured", None), args.fit,
                                       overrides=getattr(args, "overrides", None),
                                       deflection=getattr(args, "deflection", None))
        overrides.write_overrides(result, args.output)
    except (ValueError, OSError) as err:
        print(f"terra calibrate: error: {err}", file=sys.stderr)
        return 2
    pd.set_option("display.width", 160)
    table = result.table()[["constant", "key", "unit", "initial", "value", "stderr",
                            "status", "reason"]]
    print("Fitted constants (value blank where not determined):")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    if math.isfinite(result.condition_number):
        print(f"condition number of scaled JᵀJ: {result.condition_number:.3g}")
    for d in result.flat_directions:
        print("flat direction: " + ", ".join(f"{k} {v:+.2f}" for k, v in d.items()))
    comparison = result.before_after()
    if comparison is not None:
        print(f"\nStatistics before and after ({result.n_data} measured values; "
              "paper units):")
        print(comparison.to_string(float_format=lambda v: f"{v:.4g}"))
    for note in result.notes:
        print(f"note: {note}")
    undetermined = [p for p in result.parameters if not p.determined]
    if undetermined:
        print(f"{len(undetermined)} constant(s) not determined by these data; not written.",
              file=sys.stderr)
    print(f"overrides written to {args.output}", file=sys.stderr)
    return 0


def _app(args):
    """``terra app``: serve notebooks/app.ipynb with Voilà on 127.0.0.1 until Ctrl-C or
    SIGTERM, which stop the server and shut its kernels down (Voilà's own clean-up)."""
    try:
        from voila.app import Voila     # lazy: the app extra, for this command only
    except ImportError:
        print("terra app: error: the app needs Voilà, which is not installed: "
              "pip install 'terra[app]'", file=sys.stderr)
        return 2
    from . import serve                 # lazy: as in every command
    from .resources import notebook

    if args.port is not None:
        serve.check_port(args.port)
    with _sigterm_unwinds():            # until Voilà's loop runs: SIGTERM unwinds as Ctrl-C does
        return serve.serve(Voila(), notebook("app.ipynb"), args)


def _port(text):
    """``--port``: a whole number 1–65535 (argparse reports anything else, status 2)."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if not 1 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: a port number "
                                         f"1–65535 (leave --port out for {APP_PORT}, or the "
                                         "next free one)")
    return n


def _workers(text):
    """``--jobs``: a whole number ≥ 1; argparse reports anything else as its own error,
    ``argument --jobs: ...``, with status 2."""
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed; allowed: a whole number of "
                                         "parallel workers ≥ 1 (leave --jobs out for all cores)")
    return n


def build_parser():
    parser = argparse.ArgumentParser(
        prog="terra", description="Pneumatic tires on yielding cohesive soil (Fujimoto 1977).")
    parser.add_argument("--version", action="version", version=f"terra {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("predict", help="predict every case of a spreadsheet (CSV, XLSX or YAML)",
                       description="One case per row; headers 'name [unit]'. Rows may name a "
                                   "bundled 'tire' and 'soil' id to fill in what they leave out.")
    p.add_argument("cases", help="cases file (.csv, .xlsx, .yaml, .parquet)")
    p.add_argument("-o", "--output", required=True,
                   help="results file (.csv, .xlsx or .parquet)")
    p.add_argument("--compression", choices=PARQUET_COMPRESSIONS,
                   help="with a .parquet output: its compression (default snappy)")
    p.add_argument("--units", choices=("si", "paper"), default="si",
                   help="units of the output: SI (default) or the paper's kgf, cm, kgf/cm², kgf·m")
    p.add_argument("--models", metavar="LIST",
                   help="add the cone-index models beside Fujimoto's results: 'all' or a "
                        "comma-separated list of wismer-luth, brixius, vti, turnage")
    p.add_argument("--uncertainty", type=int, metavar="N",
                   help="propagate the declared ranges of the estimates and assumptions with "
                        "N Latin-hypercube samples per case: adds 5/50/95 %% percentiles and "
                        "the probability of each state")
    p.add_argument("--mobility", action="store_true",
                   help="add the softest soil each tire crosses towed and driven (minimum q "
                        "and cone index), its operating slip and tractive efficiency, for "
                        "the rows' required_pull (default 0) and maximum_slip (default 0.2, "
                        "an assumption); see docs/mobility.md")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the uncertainty sample (default: a fresh one, written to "
                        "the output)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on Dask: a scheduler's address (tcp://host:8786), a scheduler "
                        "file, or 'local' for a cluster on this machine; the file is read "
                        "and computed in partitions, in bounded memory")
    p.add_argument("--partition-rows", type=int, default=None, metavar="N",
                   help="compute the file in partitions of N rows (default 50000), here "
                        "two at a time on two threads, or with --scheduler on Dask")
    p.set_defaults(run=_predict)

    s = sub.add_parser("select", help="choose a machine's tires and inflation pressures",
                       description="Try each candidate tire on the whole machine at each "
                                   "pressure, keep those within its δ/h limit, and rank the "
                                   "tires that move on every soil (docs/machine.md).")
    s.add_argument("machine", help="machine file (.yaml or .xlsx, docs/machine.md)")
    s.add_argument("--soils", required=True, metavar="IDS|FILE",
                   help="'all' (Table 2), comma-separated Table 2 soil ids, or a soils file "
                        "(a soil id and/or soil inputs per row)")
    s.add_argument("--tires", metavar="IDS|FILE",
                   help="candidates: comma-separated Table 1 ids, or a catalogue file in "
                        "Table 1's columns (default: every Table 1 tire)")
    s.add_argument("--pressures", metavar="LOW:HIGH:STEP",
                   help="pressures to try, with a unit, e.g. '0.8:2.4:0.2 kgf/cm**2' "
                        "(default: 20 over the machine's pressure_range)")
    s.add_argument("--per-axle", action="store_true",
                   help="try every combination of the pressures over the axles (one "
                        "pressure per axle), without --uncertainty")
    s.add_argument("--uncertainty", type=int, metavar="N",
                   help="count a pressure as moving where the machine moves with "
                        "probability ≥ 95 %% over N Latin-hypercube samples")
    s.add_argument("--seed", type=int, default=None,
                   help="seed of the uncertainty sample (default: a fresh one, printed)")
    s.add_argument("--units", choices=("si", "paper"), default="si",
                   help="units of the output: SI (default) or the paper's")
    s.add_argument("--site", metavar="FILE",
                   help="a site file of points (docs/machine.md): each point's go/no-go "
                        "for the recommended tire, written to --site-output")
    s.add_argument("--site-output", metavar="FILE",
                   help="with --site: the points' table (default: OUTPUT's name + '-site')")
    s.add_argument("-o", "--output", required=True, help="results file (.csv or .xlsx)")
    s.set_defaults(run=_select)

    w = sub.add_parser("sweep", help="compute a design space's Cartesian product",
                       description="Compute the product of a spec's axes (docs/sweep.md) in "
                                   "parts, into Parquet (a file, or with --dataset a folder of "
                                   "part files) or CSV, without a cases file.")
    w.add_argument("spec", help="sweep spec (.yaml): axes and fixed inputs")
    w.add_argument("-o", "--output", required=True,
                   help="results: .parquet or .csv, or with --dataset a folder")
    w.add_argument("--dataset", action="store_true", help="a folder of Parquet part files; "
                   "run again, only the missing parts are computed")
    for name, helped in (("--models", "LIST"), ("--uncertainty", "N"), ("--seed", "S")):
        w.add_argument(name, metavar=helped, type=str if name == "--models" else int,
                       help=f"as terra predict's {name}")
    w.add_argument("--units", choices=("si", "paper"), default="si")
    w.add_argument("--mobility", action="store_true", help="as terra predict's --mobility")
    w.add_argument("--scheduler", metavar="ADDRESS", help="each part a task on Dask (as "
                   "terra predict's)")
    w.add_argument("--partition-rows", type=int, metavar="N", help="cases a part (default "
                   "as terra predict's)")
    w.add_argument("--compression", choices=PARQUET_COMPRESSIONS, help="Parquet's (default "
                   "snappy)")
    w.add_argument("--max-cases", type=int, metavar="N", help="allow up to N cases × samples "
                   "(default: the limit docs/sweep.md states)")
    w.set_defaults(run=_sweep)
    r = sub.add_parser("reports", help="build the design reports (HTML and PDF) and the index")
    r.add_argument("--cases", help="cases file (one report per row); default: every Table 1 "
                                   "tire on every Table 2 soil")
    r.add_argument("-o", "--output", default="reports", help="output folder (default: reports)")
    r.add_argument("--jobs", type=_workers, default=None,
                   help="parallel workers, ≥ 1 (default: all cores)")
    r.add_argument("--no-pdf", action="store_true", help="HTML only")
    r.add_argument("--measured", help="measured-data CSV for the validation report")
    r.add_argument("--overrides", help="overrides file (e.g. from terra calibrate)")
    r.add_argument("--selection", metavar="MACHINE",
                   help="build the selection report of a machine file (docs/machine.md) "
                        "instead of the default design reports (beside those of --cases)")
    r.add_argument("--soils", metavar="IDS|FILE",
                   help="with --selection: as terra select's --soils (default: all)")
    r.add_argument("--tires", metavar="IDS|FILE",
                   help="with --selection: as terra select's --tires (default: every "
                        "Table 1 tire)")
    r.add_argument("--pressures", metavar="LOW:HIGH:STEP",
                   help="with --selection: as terra select's --pressures")
    r.add_argument("--site", metavar="FILE",
                   help="with --selection: a site file; the report adds its go/no-go map")
    r.add_argument("--uncertainty", type=int, metavar="N",
                   help="with --selection: as terra select's --uncertainty (the report's "
                        "seed is fixed, so a rebuild gives the same report)")
    r.add_argument("--no-wait", action="store_true",
                   help="if another build is using the output folder, stop at once with exit "
                        "status 1 instead of waiting for it to finish")
    r.add_argument("--scheduler", metavar="ADDRESS",
                   help="run each report as a task on Dask: a scheduler's address "
                        "(tcp://host:8786), a scheduler file, or 'local' for a cluster on "
                        "this machine; the workers need terra's environment (see the README)")
    r.set_defaults(run=_reports)

    c = sub.add_parser("calibrate", help="fit uncertain constants to measured data")
    c.add_argument("measured", nargs="?", default=None,
                   help="measured-data CSV (docs/measured-data.md); may be left out when "
                        "only the hard-ground law is fitted from --deflection")
    c.add_argument("--fit", required=True,
                   help="comma-separated constants to fit, e.g. shear_modulus,k; allowed: "
                        "shear_modulus, shear_modulus_shared, k, carcass_pressure, "
                        "carcass_pressure_shared, eq31, deflection_offset, "
                        "deflection_coefficient, deflection_exponent")
    c.add_argument("-o", "--output", required=True, help="overrides file to write (.yaml)")
    c.add_argument("--deflection", help="load–deflection CSV on rigid ground (tire, load, "
                                        "inflation_pressure, deflection, source) for the "
                                        "hard-ground law δ0, a1, α")
    c.add_argument("--overrides", help="overrides file to start from (a previous calibration)")
    c.set_defaults(run=calibrate)

    a = sub.add_parser("app", help="the app for people who don't code: a tire, a soil and "
                                   "sliders in the browser (needs terra[app])",
                       description="Serves the app's page with Voilà on 127.0.0.1 (this "
                                   "machine only) until Ctrl-C; see docs/app.md.")
    a.add_argument("--port", type=_port, default=None,
                   help=f"port on 127.0.0.1 (default {APP_PORT}, or the next free one)")
    a.add_argument("--no-browser", action="store_true",
                   help="do not open the page in a web browser")
    a.set_defaults(run=_app)
    return parser


def main(argv=None):
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (ValueError, OSError) as err:
        print(f"terra {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"terra {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated:
        written = f"; nothing written to {args.output}" if getattr(args, "output", None) else ""
        print(f"terra {args.command}: terminated (SIGTERM){written}", file=sys.stderr)
        return 128 + signal.SIGTERM


if __name__ == "__main__":
    sys.exit(main())
