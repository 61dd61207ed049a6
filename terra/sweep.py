"""``terra sweep SPEC -o OUT``: a design space's Cartesian product, never a cases file.

A spec (YAML) names **axes**, whose product is the cases (the first axis slowest, as
nested loops), and optionally **fixed** inputs, the same in every case::

    axes:
      tire: [14.00-24-10PR-FG, 23.5-25-12PR-Y103]  # Table 1 ids, 'all', or mappings
      soil: all                                    # of a tire's (a soil's) inputs
      inflation_pressure: 0.8:2.4:0.4 kgf/cm**2    # LOW:HIGH:STEP, ends included
      load: [1000 kgf, 2000 kgf]                   # values, each with its unit
      slip: 0:1:0.25
    fixed:
      law: 1-x^k

Any input of a cases file may be an axis or fixed: q or cone_index make a soil's
strength an axis. The product is computed in parts of ``--partition-rows`` cases, in
order, here or on Dask (each part a task, built on the worker from the spec), through
the one input layer and ``terra predict``'s output (:func:`terra.partitioned.predict_part`):
a case is row n of the product, counting from 1. The output is Parquet (one file, or with
``--dataset`` a folder of part files written atomically, each by the process that
computed it; run again, only the missing parts are computed) or CSV. A product above
:data:`MAX_CASES` cases (cases × samples with ``--uncertainty``) is refused unless
``--max-cases`` allows it.

>>> import tempfile, pathlib
>>> spec = pathlib.Path(tempfile.mkdtemp()) / "sweep.yaml"
>>> _ = spec.write_text("axes:\\n  tire: [14.00-24-10PR-FG]\\n  soil: all\\n"
...                     "  load: 1000:2000:500 kgf\\n  slip: [0, 1]\\n")
>>> s = read_spec(spec)
>>> s.shape, s.cases, [c.header for c in s.part(0, 2).raw().columns]
((1, 8, 3, 2), 48, ['tire', 'soil', 'load [N]', 'slip [-]'])
"""

import difflib
import hashlib
import json
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from . import partitioned
from .io import parameters
from .io.errors import InputError, ParameterError
from .io.paper import soil_ids, tire_ids
from .io.schema import FIELDS, TABLES, unit_for
from .io.tables import RawTable, parse_headers
from .io.values import to_si
from .io.yamlfile import load_yaml
from .model import LAWS

#: Cases (× samples) a sweep may have unless ``--max-cases`` allows more: about an hour
#: here, and 10 GB of Parquet.
MAX_CASES = 20_000_000
#: Values an axis's LOW:HIGH:STEP may give.
MAX_AXIS = 100_000
RANGE = ("LOW:HIGH:STEP with a unit where the input has one, 0 ≤ LOW ≤ HIGH, STEP > 0, "
         f"e.g. '0.8:2.4:0.2 kgf/cm**2' (at most {MAX_AXIS:,} values)")
#: The dataset's record of what it holds: a rerun into the folder must be the same sweep.
RECORD = "_sweep.json"


@dataclass(frozen=True)
class Axis:
    """One axis: its columns (headers) and, per column, a value for each point."""

    name: str
    headers: tuple
    values: tuple              #: per header, an array over the axis's points

    def __len__(self):
        return len(self.values[0])


@dataclass(frozen=True)
class Sweep:
    """A spec read and checked: its axes, its fixed inputs, where it came from."""

    path: str
    axes: tuple
    fixed: dict                #: header → value

    @property
    def shape(self):
        return tuple(len(a) for a in self.axes)

    @property
    def cases(self):
        return int(np.prod(self.shape, dtype=np.int64))

    def part(self, start, stop):
        return SweepPart(self, start, stop)

    def parts(self, rows):
        for start in range(0, self.cases, rows):
            yield self.part(start, min(start + rows, self.cases))

    def fingerprint(self):
        """What the sweep computes, as a digest (the axes' values, exactly)."""
        digest = hashlib.sha256()
        for axis in self.axes:
            for header, values in zip(axis.headers, axis.values):
                digest.update(header.encode())
                digest.update(repr(list(values)).encode())
        digest.update(json.dumps(self.fixed, sort_keys=True, default=str).encode())
        return digest.hexdigest()


@dataclass(frozen=True)
class SweepPart:
    """Cases ``start`` to ``stop`` (from 0) of a sweep: built where it is computed."""

    sweep: Sweep
    start: int
    stop: int

    @property
    def columns(self):
        return self.raw(0).columns

    def raw(self, rows=None):
        """The part as a cases table's cells (numbers in SI, ids as text)."""
        n = self.stop - self.start if rows is None else rows
        index = np.unravel_index(np.arange(self.start, self.start + n), self.sweep.shape)
        headers, cells = [], []
        for axis, at in zip(self.sweep.axes, index):
            for header, values in zip(axis.headers, axis.values):
                headers.append(header)
                cells.append(values[at])
        for header, value in self.sweep.fixed.items():
            headers.append(header)
            cells.append(np.full(n, value, dtype=object if isinstance(value, str) else float))
        frame = pd.DataFrame(dict(enumerate(cells)))
        return RawTable(frame, parse_headers(headers), np.arange(self.start + 1,
                                                                 self.start + n + 1),
                        self.sweep.path)


def read_spec(path):
    """The :class:`Sweep` of a spec file; InputError naming the axis, the key and value."""
    where = str(path)
    if not Path(path).is_file():
        raise InputError("an existing sweep spec (.yaml)", path=where, problem="no such file"
                         if not Path(path).exists() else "not a file")
    try:
        data = load_yaml(Path(path).read_text(encoding="utf-8"), "sweep")
    except OSError as err:
        raise InputError("a readable YAML file", path=where,
                         problem=err.strerror or str(err)) from None
    except InputError as err:            # aliases, a key written twice: said as such
        raise err.at(path=where) from None
    except Exception:            # noqa: BLE001 - any YAML error: one line
        raise InputError("a YAML mapping with 'axes' (and optionally 'fixed')", path=where,
                         problem="not valid YAML") from None
    if not isinstance(data, dict) or not isinstance(data.get("axes"), dict) or not data["axes"]:
        raise InputError("a YAML mapping with 'axes': a mapping of input names to values "
                         "(and optionally 'fixed')", path=where, problem="no axes")
    unknown = set(data) - {"axes", "fixed"}
    if unknown:
        raise InputError("the keys axes and fixed", path=where, column=sorted(unknown)[0],
                         problem="unknown key")
    fixed = data.get("fixed") or {}
    if not isinstance(fixed, dict):
        raise InputError("a mapping of input names to single values", path=where,
                         column="fixed", value=fixed)
    axes = tuple(_axis(str(k), v, where) for k, v in data["axes"].items())
    constants = {}
    for key, value in fixed.items():
        axis = _axis(str(key), value, where, fixed=True)
        constants.update({h: v[0] for h, v in zip(axis.headers, axis.values)})
    seen = {}
    for header in [h for a in axes for h in a.headers] + list(constants):
        name = header.partition(" [")[0]
        if name in seen:
            raise InputError("each input on one axis, or fixed", path=where, column=name,
                             problem="given twice")
        seen[name] = header
    sweep = Sweep(where, axes, constants)
    try:
        sweep.part(0, 1).raw()
    except InputError as err:
        raise err.at(path=where) from None
    return sweep


def _allowed_name(name, where, place):
    allowed = TABLES["cases"].allowed
    if name not in allowed or name == "case":
        close = difflib.get_close_matches(name, allowed, n=1)
        raise InputError((f"did you mean {close[0]!r}? " if close else "")
                         + "an input of a cases file (docs: the README's inputs)",
                         path=where, column=place, value=name, problem="unknown input")


def _axis(name, value, where, fixed=False):
    """An :class:`Axis` of ``name`` from a spec's value: a list, 'all' (tire, soil), a
    LOW:HIGH:STEP range, or (fixed) one value."""
    place = f"{'fixed' if fixed else 'axes'}: {name}"
    _allowed_name(name, where, place)
    kind = FIELDS[name].kind
    if fixed and isinstance(value, (list, dict)):
        raise InputError("one value (fixed inputs are the same in every case)", path=where,
                         column=place, value=value)
    if name in ("tire", "soil") and value == "all":
        value = tire_ids() if name == "tire" else soil_ids()
    if isinstance(value, str) and value.count(":") == 2 and kind == "quantity":
        try:
            numbers = parameters.check_range(value, name, place, RANGE, MAX_AXIS)
        except ParameterError as err:
            raise InputError(err.allowed, path=where, column=place, value=value,
                             problem=err.problem) from None
        return Axis(name, (_header(name),), (numbers,))
    items = value if isinstance(value, list) else [value]
    if not items:
        raise InputError("at least one value", path=where, column=place, value=value)
    rows = [_item(name, item, where, place) for item in items]
    headers = tuple(dict.fromkeys(h for r in rows for h in r))
    values = tuple(np.array([r.get(h, np.nan if "[" in h else None) for r in rows],
                            dtype=float if "[" in h else object) for h in headers)
    return Axis(name, headers, values)


def _header(name):
    si = unit_for(name)
    return f"{name} [{si or '-'}]"


def _item(name, item, where, place):
    """One point of an axis: {header: cell}; a mapping gives several inputs at once."""
    if isinstance(item, dict):
        out = {}
        for key, value in item.items():
            _allowed_name(str(key), where, f"{place}: {key}")
            out.update(_item(str(key), value, where, f"{place}: {key}"))
        return out
    if isinstance(item, (list, dict)) or item is None:
        raise InputError("a value, or a mapping of inputs", path=where, column=place,
                         value=item)
    if FIELDS[name].kind != "quantity":
        text = str(item).strip()
        known = {"tire": tire_ids, "soil": soil_ids, "law": lambda: list(LAWS)}.get(name)
        if known is not None and text not in known():
            close = difflib.get_close_matches(text, known(), n=1)
            raise InputError((f"did you mean {close[0]!r}? " if close else "") + ", ".join(
                known()), path=where, column=place, value=item)
        return {name: text}
    try:
        return {_header(name): to_si(name, item, "", column=place)}
    except InputError as err:
        raise InputError(err.allowed, path=where, column=place, value=item,
                         problem=err.problem) from None


# --------------------------------------------------------------------------- running

def check_size(sweep, samples, maximum):
    """Refuse a sweep of more than ``maximum`` cases (× samples), with its size."""
    size = sweep.cases * (samples or 1)
    if size > maximum:
        what = f"{sweep.cases:,} cases" + (f" × {samples:,} samples = {size:,}" if samples
                                            else "")
        raise ParameterError(f"at most {maximum:,} (set --max-cases N to allow more)",
                             column="the sweep's size", value=what)


def write_dataset(sweep, folder, options, rows, submit=partitioned.run_here, in_flight=1,
                  progress=None, say=None, metadata=None, compression=None):
    """The sweep into ``folder`` as one Parquet file per part, each written atomically
    by the process that computes it; parts already there (from a run of the same sweep)
    are kept. Returns a :class:`~terra.partitioned.Summary`."""
    from collections import deque

    from .parquet_files import DEFAULT_COMPRESSION  # lazy: pyarrow, with Parquet only

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    record = {"fingerprint": sweep.fingerprint(), "rows": rows, "cases": sweep.cases,
              "options": {k: v for k, v in (metadata or {}).items() if k != "terra"}}
    _check_record(folder, record)
    say = say or (lambda message: None)
    parts = list(sweep.parts(rows))
    names = [folder / f"part-{i:05d}.parquet" for i in range(len(parts))]
    first = parts[0].columns
    options = replace(options, layout=partitioned.header_layout(first, options.models,
                                                                options.mobility))
    metadata = {**(metadata or {}), "inputs": [c.name for c in first],
                "sweep": record["fingerprint"]}
    summary = partitioned.Summary()
    pending = deque()

    def take():
        out = pending.popleft().result()
        summary.add(out, say)
        if progress is not None:
            progress(out.cases)

    for part, name in zip(parts, names):
        if name.exists():            # written whole (atomically) by an earlier run
            summary.kept += 1
            if progress is not None:
                progress(part.stop - part.start)
            continue
        pending.append(submit(write_part, part, options, str(name), metadata,
                              compression or DEFAULT_COMPRESSION))
        while len(pending) > max(0, in_flight - 1):
            take()
    while pending:
        take()
    return summary


def write_part(part, options, path, metadata, compression):
    """Compute one part and write it as its own Parquet file (on a worker: there)."""
    from .parquet_files import write_parquet  # lazy: pyarrow, with Parquet only

    out = partitioned.predict_part(part, options)
    write_parquet(out.frame, path, {**metadata, "part": Path(path).name,
                                    "first_case": part.start + 1}, compression)
    return replace(out, frame=None)


def _check_record(folder, record):
    from .files import atomic_file  # lazy: only for a dataset

    path = folder / RECORD
    if path.exists():
        had = json.loads(path.read_text(encoding="utf-8"))
        if had != record:
            raise InputError("a new folder, or the same sweep with the same options and "
                             "--partition-rows", path=str(folder),
                             problem="this dataset holds the parts of another sweep")
        return
    if any(folder.glob("part-*.parquet")):
        raise InputError("an empty folder, or one this sweep wrote", path=str(folder),
                         problem="it holds part files of unknown origin")
    with atomic_file(path) as tmp:
        Path(tmp).write_text(json.dumps(record, indent=1, sort_keys=True), encoding="utf-8")


def say_done(sweep, summary, output, started):
    """The last line: what was computed, how fast, where; the exit status."""
    import time

    seconds = time.perf_counter() - started
    rate = summary.cases / seconds if seconds > 0 else float("nan")
    kept = (f", {sweep.cases - summary.cases:,} in the {summary.kept} parts already there"
            if summary.kept else "")
    print(f"{sweep.cases:,} cases: {summary.cases - summary.errors:,} computed "
          f"({rate:,.0f} cases/s), {summary.errors:,} with errors{kept}; written to {output}",
          file=sys.stderr)
    return 1 if summary.errors else 0


__all__ = ["MAX_CASES", "Sweep", "SweepPart", "check_size", "read_spec", "write_dataset"]


# --------------------------------------------------------------------------- the command

def main(args, bar=None):
    """``terra sweep``; ``bar(**options)`` makes a progress bar (or None). Exit status."""
    import time

    # lazy: what the command runs, off the parser's path (cli builds it at every start)
    from . import cluster
    from .crosscheck import parse_models
    from .files import check_output
    from .output import run_options
    from .uncertainty import fresh_seed

    started = time.perf_counter()
    models = parse_models(args.models) if args.models is not None else ()
    samples = None
    if args.uncertainty is not None:
        samples = parameters.check_samples(args.uncertainty, "--uncertainty")
    if args.seed is not None:
        parameters.check_seed(args.seed, "--seed", ", with --uncertainty N",
                              usable=samples is not None)
    rows = partitioned.PART_ROWS if args.partition_rows is None else args.partition_rows
    if rows < 1:
        raise ParameterError("a number of cases ≥ 1", column="--partition-rows", value=rows)
    out = Path(args.output)
    suffix = out.suffix.lower()
    if args.dataset:
        if out.exists() and not out.is_dir():
            raise InputError("a folder (or a new name) for --dataset", path=str(out),
                             problem="a file of that name exists")
    else:
        if suffix not in (".parquet", ".csv"):
            raise InputError(".parquet or .csv (or --dataset and a folder)", path=str(out),
                             problem=f"unknown output type {suffix or '(none)'!r}")
        check_output(out, [("sweep spec", args.spec)])
    if args.compression is not None and not (args.dataset or suffix == ".parquet"):
        raise ParameterError("with a Parquet output", column="--compression",
                             value=args.compression)
    if args.scheduler is not None:
        cluster.check_address(args.scheduler)
        cluster.timeout()
    sweep = read_spec(args.spec)
    check_size(sweep, samples, MAX_CASES if args.max_cases is None else args.max_cases)
    seed = (fresh_seed() if args.seed is None else args.seed) if samples else None
    if samples:
        print(f"uncertainty: {samples} samples per case, seed {seed}", file=sys.stderr)
    parquet = args.dataset or suffix == ".parquet"
    options = partitioned.Options(str(args.spec), args.units, models, samples, seed,
                                  csv=not parquet, mobility=args.mobility, parquet=parquet)
    metadata = {**run_options(args.spec, args.units, models, samples, seed, args.mobility),
                "sweep": sweep.fingerprint()}
    progress_bar = bar(total=sweep.cases, unit="case", unit_scale=True, desc="sweep") \
        if bar else None

    def progress(n):
        if progress_bar is not None:
            progress_bar.update(n)

    def say(message):
        (progress_bar.write if progress_bar is not None else print)(message, file=sys.stderr)

    def run(submit, in_flight):
        if args.dataset:   # the workers write the parts, the client holds no rows: keep
            # more in flight, so that no worker waits for the next part's round trip
            return write_dataset(sweep, out, options, rows, submit, 4 * in_flight, progress,
                                 say, metadata, args.compression)
        return partitioned.predict_file(args.spec, out, options, submit, in_flight, rows,
                                        progress, say, metadata, args.compression,
                                        parts=lambda: sweep.parts(rows))

    try:
        if args.scheduler is not None:
            with partitioned.on_dask(args.scheduler, rows) as (submit, in_flight):
                summary = run(submit, in_flight)
        else:
            with partitioned.on_threads() as (submit, in_flight):
                summary = run(submit, in_flight)
    finally:
        if progress_bar is not None:
            progress_bar.close()
    return say_done(sweep, summary, out, started)
