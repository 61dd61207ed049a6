"""Parquet cases files: cells as :func:`terra.io.tables.read_table` takes them.

A Parquet file is read whole, its columns by name (``name [unit]``, or a bare name with
its unit in the field's metadata); rows are numbered by their position from 1. A terra
output (:mod:`terra.parquet_files`) gives back the input columns its cases file named.
"""

import json

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from ..parquet_files import OPTIONS_KEY, UNIT_KEY
from .errors import TableError
from .schema import TABLES


def read_parquet(path, kind):
    """A Parquet file's cells: numbers as numbers, text as text; rows numbered by their
    position in the file from 1. A field named without a unit takes the one its metadata
    gives (``unit``). A terra output (its file metadata names terra's options) gives its
    input columns only, so that it reads back as a cases file."""
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as err:
        raise TableError("a Parquet file that pyarrow can read",
                         problem=f"not readable as Parquet: {err}") from None
    allowed = TABLES[kind].allowed
    ours = OPTIONS_KEY in (table.schema.metadata or {})
    if ours:    # the inputs its cases file named: not those the run showed beside them
        allowed = json.loads(table.schema.metadata[OPTIONS_KEY]).get("inputs", allowed)
    headers, columns = [], []
    for spec, column in zip(table.schema, table.columns):
        header = spec.name
        if ours and header == "estimated_inputs [-]":
            break                            # terra's results follow its inputs (some,
            # such as the deflection, share an input's name)
        unit = (spec.metadata or {}).get(UNIT_KEY, b"").decode()
        if unit and "[" not in header:
            header = f"{header} [{unit}]"
        if ours and _name(header) not in allowed:
            continue                         # a result column of terra's own output
        if pa.types.is_dictionary(column.type):
            column = column.cast(column.type.value_type)
        headers.append(header)
        numeric = pa.types.is_floating(column.type) or pa.types.is_integer(column.type)
        # text stays in Arrow (pandas' str): the input layer's text operations run there
        columns.append(column.to_numpy(zero_copy_only=False) if numeric else
                       column.to_pandas())
    frame = pd.DataFrame(dict(enumerate(columns))) if columns else pd.DataFrame(
        index=range(table.num_rows))
    return frame, headers, list(range(1, table.num_rows + 1)), {}


def _name(header):
    return str(header).partition(" [")[0].strip()
