"""Parquet tables as terra writes them: a unit per field, a run's options in the file.

Each column keeps its ``name [unit]`` header as its name, and its unit (``""`` for none)
in the Arrow field metadata under ``unit``, so that a reader that drops the brackets
still knows it. Text columns are dictionary-encoded (a few distinct labels per column,
however many rows). The file metadata holds, under ``terra``, a JSON object of the run's
options (units, seed, models, terra's version, ...).

A file is written whole (:func:`write_parquet`) or part by part with one schema fixed
before the first part (:class:`PartWriter`); either way atomically.

>>> import tempfile, pathlib, pandas as pd
>>> path = pathlib.Path(tempfile.mkdtemp()) / "out.parquet"
>>> frame = pd.DataFrame({"tire [-]": ["a", "a", "b"], "load [N]": [1.0, 2.0, float("nan")]})
>>> _ = write_parquet(frame, path, {"units": "si"})
>>> table = read_arrow(path)
>>> table.schema.field("load [N]").metadata, options(table.schema)
({b'unit': b'N'}, {'units': 'si'})
>>> str(table.schema.field("tire [-]").type)
'dictionary<values=string, indices=int32, ordered=0>'
"""

import json
from pathlib import Path

import numpy as np

from .files import atomic_file
from .table_files import columns_of

#: The key of the run's options in the file metadata.
OPTIONS_KEY = b"terra"
#: The key of a field's unit in its metadata.
UNIT_KEY = b"unit"
#: Compressions ``--compression`` offers (pyarrow's names); "none" writes none.
COMPRESSIONS = ("snappy", "zstd", "gzip", "brotli", "lz4", "none")
DEFAULT_COMPRESSION = "snappy"


def unit_of(header):
    """The unit of a ``name [unit]`` header ("" for none or ``[-]``)."""
    name, bracket, rest = str(header).partition(" [")
    unit = rest[:-1] if bracket and rest.endswith("]") else ""
    return "" if unit == "-" else unit


def _is_text(column):
    import pandas as pd

    return not (pd.api.types.is_numeric_dtype(column.dtype)
                or pd.api.types.is_bool_dtype(column.dtype))


def schema_of(frame, metadata=None):
    """The Arrow schema of ``frame`` as written here: text as dictionary-encoded strings,
    numbers as they are, each field's unit, the run's options."""
    import pyarrow as pa

    fields = []
    names, column_of, _ = columns_of(frame)
    for name in names:
        column = column_of(name)
        if _is_text(column):
            kind = pa.dictionary(pa.int32(), pa.string())
        elif pd_is_integer(column):
            kind = pa.int64()
        else:
            kind = pa.float64()
        fields.append(pa.field(str(name), kind, metadata={UNIT_KEY: unit_of(name).encode()}))
    meta = {OPTIONS_KEY: json.dumps(metadata or {}, sort_keys=True).encode()}
    return pa.schema(fields, metadata=meta)


def pd_is_integer(column):
    import pandas as pd

    return pd.api.types.is_integer_dtype(column.dtype) and not pd.api.types.is_bool_dtype(
        column.dtype)


def arrow_table(frame, schema):
    """``frame`` (a DataFrame or a mapping of arrays) as an Arrow table of ``schema``
    (its columns, in its order)."""
    import pyarrow as pa

    arrays = []
    names, column_of, rows = columns_of(frame)
    for field in schema:
        column = column_of(field.name) if field.name in names else None
        if column is None:           # a column this part has none of: empty cells
            arrays.append(pa.nulls(rows, field.type))
        elif pa.types.is_dictionary(field.type):
            try:    # pandas' Arrow-backed text passes as it is; object columns are read
                array = pa.array(column, type=pa.string(), from_pandas=True)
            except (pa.ArrowInvalid, pa.ArrowTypeError):   # numbers among the labels
                array = pa.array([None if v is None or v != v else str(v)
                                  for v in np.asarray(column, dtype=object)], type=pa.string())
            if isinstance(array, pa.ChunkedArray):
                array = array.combine_chunks()
            arrays.append(array.dictionary_encode())
        else:
            arrays.append(pa.array(np.asarray(column), type=field.type, from_pandas=True))
    return pa.Table.from_arrays(arrays, schema=schema)


def _compression(compression):
    if compression not in COMPRESSIONS:
        raise ValueError(f"--compression = {compression!r} is not allowed; allowed: "
                         + ", ".join(COMPRESSIONS))
    return None if compression == "none" else compression


def write_parquet(frame, path, metadata=None, compression=DEFAULT_COMPRESSION):
    """Write ``frame`` as one Parquet file, atomically; return the path."""
    with PartWriter(path, schema_of(frame, metadata), compression) as writer:
        writer.write(frame)
    return Path(path)


class PartWriter:
    """A Parquet file written part by part, in order, with one schema, atomically: the
    file appears complete on :meth:`close`, or not at all when the block raises."""

    def __init__(self, path, schema, compression=DEFAULT_COMPRESSION):
        self.path, self.schema = Path(path), schema
        self.compression = _compression(compression)
        self._atomic = self._writer = None

    def __enter__(self):
        import pyarrow.parquet as pq

        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._atomic = atomic_file(self.path)
        tmp = self._atomic.__enter__()
        self._writer = pq.ParquetWriter(tmp, self.schema, compression=self.compression or
                                        "none")
        return self

    def write(self, frame):
        """Append ``frame``'s rows (its columns those of the schema) as a row group."""
        if columns_of(frame)[2]:
            self._writer.write_table(arrow_table(frame, self.schema))

    def __exit__(self, kind, error, traceback):
        self._writer.close()
        return self._atomic.__exit__(kind, error, traceback)


def read_arrow(path):
    """A Parquet file as an Arrow table."""
    import pyarrow.parquet as pq

    return pq.read_table(path)


def options(schema):
    """The run's options a terra Parquet file holds ({} for another file)."""
    meta = schema.metadata or {}
    return json.loads(meta[OPTIONS_KEY]) if OPTIONS_KEY in meta else {}


__all__ = ["COMPRESSIONS", "DEFAULT_COMPRESSION", "PartWriter", "arrow_table", "options",
           "read_arrow", "schema_of", "unit_of", "write_parquet"]
