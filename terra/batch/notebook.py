"""Helpers called from inside report notebooks.

These run in the notebook's kernel, so they import nothing heavy at module level.

A report notebook hands data to the batch through two display calls:

* ``display_summary({...})`` in a cell tagged ``summary``: a flat dict of scalars that the
  batch reads back from the executed notebook into ``summary.csv``, ``summary.xlsx`` and
  the index page.
* ``display_table(df, caption=...)``: a table that is typeset as an HTML table in the HTML
  report and as a booktabs ``longtable`` in the PDF.

Summary values become JSON scalars (numpy scalars converted, NaN an empty cell):

>>> import numpy as np
>>> summary_bundle({"pull_kN": np.float64(10.3), "torque_kNm": float("nan"),
...                 "state": "elastic"})[SUMMARY_MIME]
{'pull_kN': 10.3, 'torque_kNm': None, 'state': 'elastic'}
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import Any

SUMMARY_MIME = "application/vnd.terra.summary+json"
"""Mimetype of the summary display output read back by the batch."""

_SCALARS = (str, bool, int, float, type(None))


def _scalar(key: str, value: Any) -> str | bool | int | float | None:
    """Return *value* as a JSON scalar, or raise TypeError naming *key*."""
    if hasattr(value, "item") and not isinstance(value, _SCALARS):
        value = value.item()  # numpy scalar -> Python scalar
    if isinstance(value, numbers.Integral) and not isinstance(value, bool):
        value = int(value)
    elif isinstance(value, numbers.Real) and not isinstance(value, bool):
        value = float(value)
    if not isinstance(value, _SCALARS):
        raise TypeError(
            f"summary field {key!r} is a {type(value).__name__}; summary values must be "
            "str, int, float, bool or None (flatten lists and dicts into several fields)"
        )
    if isinstance(value, float) and not math.isfinite(value):
        return None  # JSON has no NaN/inf; an empty cell in the tables
    return value


def summary_bundle(fields: Mapping[str, Any]) -> dict[str, dict]:
    """Return the mimebundle that ``display_summary`` displays (for tests and tools)."""
    return {SUMMARY_MIME: {str(k): _scalar(str(k), v) for k, v in fields.items()}}


def display_summary(fields: Mapping[str, Any]) -> None:
    """Display *fields* as the report's machine-readable summary.

    Parameters
    ----------
    fields : mapping of str to scalar
        Flat record, e.g. ``{"drawbar_pull_kN": 3.2, "state": "mobile"}``. Put units in
        the field names. Numpy scalars are converted; NaN and infinities become None.

    Notes
    -----
    Call it in a cell tagged ``summary``. Equivalent to
    ``IPython.display.display({SUMMARY_MIME: {...}}, raw=True)``; nothing is shown in
    the rendered report.
    """
    from IPython.display import display

    display(summary_bundle(fields), raw=True)


#: Tables with more rows than this break across pages (longtable) in the PDF.
def table_bundle(df, caption: str | None = None, *, index: bool = True,
                 float_format: str = ".4g") -> dict[str, str]:
    """Return the text/html + text/plain mimebundle for a DataFrame.

    See ``display_table`` for the parameters.
    """
    import html

    def fmt(x):
        return format(x, float_format)

    formatters = {c: fmt for c in df.columns if df[c].dtype.kind == "f"}
    table_html = df.to_html(index=index, formatters=formatters, border=0)
    if caption:
        # pandas' to_html has no caption argument; insert one after the opening tag.
        head, sep, rest = table_html.partition(">")
        table_html = f"{head}{sep}\n  <caption>{html.escape(caption)}</caption>{rest}"

    return {
        "text/plain": df.to_string(index=index),
        "text/html": table_html,
    }


def display_table(df, caption: str | None = None, *, index: bool = True,
                  float_format: str = ".4g") -> None:
    """Display a pandas DataFrame as a real table (the PDF prints the HTML).

    Parameters
    ----------
    df : pandas.DataFrame
        Table to show. Put units in the column labels, e.g. ``"W [kN]"``.
    caption : str, optional
        Table caption, shown above the table.
    index : bool, default True
        Whether to show the DataFrame index as the first column.
    float_format : str, default ".4g"
        Format spec for float columns.
    """
    from IPython.display import display

    display(table_bundle(df, caption, index=index, float_format=float_format), raw=True)
