"""``terra predict`` in partitions: a file read, computed and written part by part, in order.

Each part of whole rows (:func:`partitions`) goes through the same input layer, model
and output as a whole file (:func:`predict_part`), in this process or as a Dask task
(:func:`predict_on_dask`); :func:`predict_file` writes them in file order, holding a few
parts, never the file, and writes the bytes of one pass (rows numbered as in the file,
one input layout, one uncertainty seed: docs/dask.md).

A file of 5 rows in parts of 2 gives the same bytes as one pass:

>>> import pathlib, tempfile
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> cases = folder / "cases.csv"
>>> _ = cases.write_text("tire,soil,load [kgf]\\n" + "".join(
...     f"14.00-24-10PR-FG,volcanic-clay-w98.2,{2000 + 100 * i}\\n" for i in range(5)))
>>> summary = predict_file(cases, folder / "parts.csv", Options(str(cases)), rows=2)
>>> summary.cases, summary.parts, summary.recomputed
(5, 3, 0)
>>> from terra.io import cases as c, tables
>>> frame, _ = predict_output(c.read_cases(cases))
>>> _ = tables.write_table(frame, folder / "whole.csv")
>>> (folder / "parts.csv").read_bytes() == (folder / "whole.csv").read_bytes()
True
"""

from collections import deque
from concurrent.futures import ThreadPoolExecutor
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass, field, replace
from itertools import chain
from pathlib import Path

import numpy as np
import pandas as pd

from . import cluster, table_files
from .files import atomic_file, temp_sibling
from .io import cases as _cases
from .io.tables import (XLSX_MAX_ROWS, RawTable, TableError, csv_partitions, no_data,
                        read_table)
from .output import header_layout, output_layout, predict_output

#: Rows per part unless told otherwise: about 5 MB of cases and 30 MB of results.
PART_ROWS = 50_000


@dataclass(frozen=True)
class Options:
    """What every part is computed with (picklable, sent with each part)."""

    path: str                  #: the cases file, for its type and for messages
    system: str = "si"
    models: tuple = ()
    samples: int | None = None
    seed: int | None = None    #: required with ``samples``: one seed for all parts
    csv: bool = True           #: return the rows as CSV text (else a frame: XLSX, Parquet)
    mobility: bool = False     #: add the mobility columns (``--mobility``)
    parquet: bool = False      #: write Parquet: every part with the header's layout
    layout: object = None      #: the input columns every part shows (None: each its own)


@dataclass
class PartResult:
    """One part's output: its rows as CSV (or a frame), its layout and its messages."""

    first_row: int
    cases: int
    layout: object = None      #: :class:`~terra.output.Layout`; None for no rows
    header: bytes = b""
    body: bytes = b""
    frame: object = None
    messages: list = field(default_factory=list)
    warned: int = 0


@dataclass
class Summary:
    cases: int = 0
    errors: int = 0
    warned: int = 0
    parts: int = 0
    recomputed: int = 0        #: parts computed a second time with the file's layout
    kept: int = 0              #: a sweep dataset's parts already written by an earlier run

    def add(self, part, say):
        """Count a finished :class:`PartResult` in, and ``say`` its rows' messages."""
        self.parts += 1
        self.cases += part.cases
        self.errors += len(part.messages)
        self.warned += part.warned
        for message in part.messages:
            say(message)


def read_whole(path):
    """The table of an XLSX or YAML cases file, read whole (an XLSX sheet holds at most
    ~1 million rows); None for a CSV, which is read part by part."""
    path = Path(path)
    return None if path.suffix.lower() == ".csv" else read_table(path, "cases")


def partitions(path, rows=PART_ROWS, table=None):
    """The parts of a cases file: :class:`CsvPart` of a CSV, else slices of the table.

    XLSX and YAML are read whole, then cut; *table*, that file's :func:`read_whole`
    already read, is cut without reading the file again.
    """
    raw = read_whole(path) if table is None else table
    if raw is None:
        yield from csv_partitions(Path(path), rows)
        return
    refused = np.array(sorted(raw.errors), dtype=np.int64)
    for start in range(0, len(raw.frame), rows):
        numbers = raw.rows[start:start + rows]
        # the part's refused rows: a bisection of the sorted row numbers, not a scan of all
        ours = refused[np.searchsorted(refused, numbers[0]):
                       np.searchsorted(refused, numbers[-1], side="right")]
        yield RawTable(raw.frame.iloc[start:start + rows].reset_index(drop=True), raw.columns,
                       numbers, raw.path, raw.kind, raw.delimiter,
                       {int(r): raw.errors[int(r)] for r in ours[np.isin(ours, numbers)]})


def check(path, rows=PART_ROWS):
    """Read the first part here, so that a bad header is refused before any work starts.

    Returns :func:`read_whole` of the file, for :func:`predict_file` (None for a CSV).
    """
    table = read_whole(path)
    if table is None:
        for part in csv_partitions(Path(path), rows):
            read_table(path, "cases", part)
            break
    return table


def predict_part(part, options, layout=None):
    """Resolve, compute and format one part (a :class:`CsvPart` or a :class:`RawTable`).

    ``layout`` imposes the file's input columns; by default the part's own.
    """
    raw = part.raw() if hasattr(part, "raw") else part if isinstance(part, RawTable) else \
        read_table(options.path, "cases", part)      # a sweep's part, a table's, a CSV's
    first = int(raw.rows[0]) if len(raw.rows) else getattr(part, "first_row", 0)
    if not len(raw.frame):
        return PartResult(first, 0)
    table = _cases.resolve(raw)
    layout = layout or options.layout
    frame, _ = predict_output(table, options.system, options.models, options.samples,
                              options.seed, layout, mobile=options.mobility,
                              as_frame=not (options.parquet or options.csv))
    out = PartResult(first, table.n,
                     layout or output_layout(table, options.models, options.mobility),
                     messages=_cases.messages(table),
                     warned=int((frame["warnings [-]"] != "").sum()))
    if options.csv:
        text = table_files.csv_bytes(frame)          # formula-safe, as one pass
        cut = text.index(b"\n") + 1
        out.header, out.body = text[:cut], text[cut:]
    else:
        out.frame = frame
    return out


class _Done:
    """A finished future, for parts computed in this process."""

    def __init__(self, value):
        self._value = value

    def result(self):
        return self._value


def run_here(fn, *args):
    return _Done(fn(*args))


#: Threads computing parts here while the part before is written.
THREADS = 2


@contextmanager
def on_threads(threads=THREADS):
    """``(submit, in_flight)`` for parts computed on *threads* threads of this process
    while the part before is written: the input layer's numpy and Arrow, the model and the
    CSV writer release the GIL (one part at a time takes the model's parallel loop, the
    other's runs serially). Parts not started when the block is left are cancelled; left
    on an error (or SIGTERM), the block does not wait for the parts running, so that the
    command says why at once (the interpreter lets them finish before it exits)."""
    pool = ThreadPoolExecutor(threads, thread_name_prefix="terra-part")
    try:
        yield pool.submit, threads + 1
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def predict_file(cases, output, options, submit=run_here, in_flight=1, rows=PART_ROWS,
                 progress=None, say=None, metadata=None, compression=None, parts=None,
                 table=None):
    """Predict every row of *cases* into *output* (CSV, XLSX or Parquet), part by part,
    atomically.

    ``submit(fn, *args)`` returns a future of ``fn(*args)`` (default: run here); at most
    *in_flight* parts are submitted ahead of the one being written. ``progress(rows)``
    is called after each part is written, and ``say(message)`` with each row's error
    message, in row order. Parquet (``options.parquet``, with ``options.layout``) is
    written part by part as they come, its schema the first part's, with the run's
    ``metadata`` and ``compression``. ``parts()`` gives the parts (default: those of
    the file *cases*, :func:`partitions`, cut from *table*, :func:`check`'s, where it is
    given: else the file is read here, once, for the parts and any part computed again).
    Returns a :class:`Summary`.
    """
    if parts is None:
        table = read_whole(cases) if table is None else table
        parts = (lambda: partitions(cases, rows, table))  # noqa: E731 - read once, cut twice
    if options.parquet:
        return _predict_parquet(cases, output, options, submit, in_flight, parts(),
                                progress, say, metadata, compression)
    output = Path(output)
    say = say or (lambda message: None)
    summary = Summary()
    kept = []                      # per part: (layout, offset, length) or (layout, frame)
    with atomic_file(output) as tmp:
        with open(tmp, "wb") as out:
            pending = deque()

            def take():
                part = pending.popleft().result()
                summary.add(part, say)
                if not options.csv and summary.cases > XLSX_MAX_ROWS:
                    raise TableError(".csv for more than 1,048,575 rows", path=str(output),
                                     problem=f"over {XLSX_MAX_ROWS:,} rows do not fit in "
                                             "an XLSX sheet")
                if part.layout is not None:
                    if options.csv:
                        if out.tell() == 0:
                            out.write(part.header)
                        kept.append((part.layout, out.tell(), len(part.body)))
                        out.write(part.body)
                    else:
                        kept.append((part.layout, part.frame))
                else:
                    kept.append((None, 0, 0) if options.csv else (None, None))
                if progress is not None:
                    progress(part.cases)

            for part in parts():
                pending.append(submit(predict_part, part, options))
                while len(pending) > max(0, in_flight - 1):
                    take()
            while pending:
                take()
        layouts = [k[0] for k in kept if k[0] is not None]
        if not layouts:
            raise no_data(str(cases))
        layout = layouts[0]
        for other in layouts[1:]:
            layout = layout.union(other)
        redo = {i for i, k in enumerate(kept) if k[0] is not None and k[0] != layout}
        summary.recomputed = len(redo)
        redone = {}
        if redo:                   # rare: compute those parts again, with the file's layout
            for i, part in enumerate(parts()):
                if i in redo:
                    redone[i] = submit(predict_part, part, options, layout).result()
        if options.csv:
            if redo:
                _rewrite(tmp, kept, redone)
        else:
            frames = [redone[i].frame if i in redone else k[1] for i, k in enumerate(kept)
                      if k[0] is not None]
            table_files.write_xlsx(pd.concat(frames, ignore_index=True), tmp)
    return summary


def _predict_parquet(cases, output, options, submit, in_flight, parts, progress, say,
                     metadata, compression):
    """:func:`predict_file` into Parquet: each part written as a row group on arrival,
    so that the client holds at most *in_flight* parts, whatever the file."""
    from .parquet_files import DEFAULT_COMPRESSION, PartWriter, schema_of  # lazy: pyarrow

    say = say or (lambda message: None)
    summary = Summary()
    writer = None
    first = next(parts, None)
    if first is None:
        raise no_data(str(cases))
    if options.layout is None:       # the columns the header names: every part's
        columns = first.columns if isinstance(first, RawTable) or hasattr(first, "raw") \
            else read_table(options.path, "cases", first).columns
        options = replace(options, layout=header_layout(columns, options.models,
                                                        options.mobility))
        metadata = {**(metadata or {}), "inputs": [c.name for c in columns]}
    with ExitStack() as stack:       # on an error the writer leaves no file behind
        pending = deque()

        def take():
            nonlocal writer
            part = pending.popleft().result()
            summary.add(part, say)
            if part.frame is not None:
                if writer is None:      # the schema: the first part's, every part's
                    writer = stack.enter_context(PartWriter(
                        output, schema_of(part.frame, metadata),
                        compression or DEFAULT_COMPRESSION))
                writer.write(part.frame)
            if progress is not None:
                progress(part.cases)

        for part in chain([first], parts):
            pending.append(submit(predict_part, part, options))
            while len(pending) > max(0, in_flight - 1):
                take()
        while pending:
            take()
        if writer is None:
            raise no_data(str(cases))
    return summary


def _rewrite(tmp, kept, redone):
    """Rewrite the spooled CSV *tmp*: the parts in *redone* replaced, the file's header."""
    fresh = temp_sibling(Path(tmp))
    try:
        header = next(iter(redone.values())).header
        with open(tmp, "rb") as old, open(fresh, "wb") as new:
            new.write(header)
            for i, (layout, offset, length) in enumerate(kept):
                if layout is None:
                    continue
                if i in redone:
                    new.write(redone[i].body)
                else:
                    old.seek(offset)
                    new.write(old.read(length))
        fresh.replace(tmp)
    finally:
        fresh.unlink(missing_ok=True)


def predict_on_dask(address, cases, output, options, rows, progress=None, say=None,
                    metadata=None, compression=None, parts=None, table=None):
    """``terra predict --scheduler``: :func:`predict_file` on Dask.

    Each part is a task; twice as many parts as the cluster has threads are in flight,
    so the workers never wait for the client, and the client holds at most that many
    parts' results. A part whose worker dies is computed again elsewhere by Dask; a
    cluster left without workers for ``cluster.timeout()`` seconds stops the command.
    """
    with on_dask(address, rows) as (submit, in_flight):
        return predict_file(cases, output, options, submit, in_flight=in_flight, rows=rows,
                            progress=progress, say=say, metadata=metadata,
                            compression=compression, parts=parts, table=table)


@contextmanager
def on_dask(address, rows):
    """``(submit, in_flight)`` for parts as tasks on the scheduler at ``address``; a
    cluster's failure, raised in the block, as one line."""
    with cluster.client(address) as dask_client:
        workers = cluster.wait_for_workers(dask_client, address)
        threads = cluster.worker_threads(dask_client)
        cluster.note(f"predicting on {cluster.describe(address)}: {workers} "
                     f"worker{'s' * (workers != 1)}, {threads} thread{'s' * (threads != 1)}, "
                     f"{rows:,} rows a part")

        watch = cluster.Watch(dask_client, address)  # a cluster left without workers ends it

        def submit(fn, *args):
            future = dask_client.submit(fn, *args, pure=False, retries=cluster.RETRIES)
            return watch.bounded(future)

        try:
            yield submit, 2 * threads
        except cluster.Unavailable as err:  # no worker left: said here, with the outcome
            raise cluster.Unavailable(f"{err}; nothing was written") from None
        except (ValueError, OSError):       # the input's own errors, raised on a worker
            raise
        except Exception as err:            # noqa: BLE001 - e.g. KilledWorker, no terra there
            raise ValueError(f"--scheduler {address}: the cluster could not compute a part "
                             f"({type(err).__name__}: {err}); nothing was written") from None
