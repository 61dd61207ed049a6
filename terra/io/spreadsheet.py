"""Case tables (CSV, XLSX, YAML) in and out, one case per row, ``name [unit]`` headers."""

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from . import cases
from ..model import DOMAIN
from .paper import split_header
from ..units import ureg

PASS_THROUGH = ("case",)
SUFFIXES = (".csv", ".xlsx", ".yaml", ".yml")


class TableError(ValueError):
    """A cases file that cannot be read at all."""


def read_table(path):
    """A cases file as a DataFrame of strings and numbers, headers untouched."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise TableError(f"{path}: unknown file type {suffix!r}; allowed: {', '.join(SUFFIXES)}")
    if not path.exists():
        raise TableError(f"{path}: no such file")
    try:
        if suffix == ".csv":
            frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
        elif suffix == ".xlsx":
            frame = pd.read_excel(path, dtype=object)
        else:
            data = yaml.safe_load(path.read_text(encoding="utf-8"))
            data = data.get("cases", data) if isinstance(data, dict) else data
            if not isinstance(data, list) or not all(isinstance(r, dict) for r in data):
                raise TableError(f"{path}: expected a list of cases (mappings of "
                                 "'name [unit]' to value), or a mapping with key 'cases'")
            frame = pd.DataFrame(data)
    except TableError:
        raise
    except Exception as err:  # the readers raise many types; all mean "not readable"
        raise TableError(f"{path}: cannot be read as {suffix[1:].upper()}: {err}") from None
    if frame.empty:
        raise TableError(f"{path}: no cases (no data rows)")
    return frame


def parse_headers(columns):
    """{column: (input name, unit)}; raises TableError naming a column it does not know."""
    known = set(cases.INPUTS) | set(cases.TEXT_INPUTS) | set(PASS_THROUGH)
    out = {}
    for column in columns:
        name, unit = split_header(str(column))
        if name not in known:
            raise TableError(f"column {column!r}: unknown input {name!r}; allowed: "
                             + ", ".join(sorted(known)))
        if unit and name in cases.INPUTS:
            probe = unit.replace("alpha", "1")
            try:
                ureg.Unit(probe)
            except Exception:
                raise TableError(f"column {column!r}: unit {unit!r} is not understood "
                                 f"(write it as pint does, e.g. kgf/cm**2)") from None
        out[column] = (name, unit)
    return out


def _row_case(row, headers):
    case = {}
    for column, (name, unit) in headers.items():
        value = row[column]
        if cases._blank(value) or name in PASS_THROUGH:
            continue
        if name in cases.TEXT_INPUTS:
            case[name] = str(value).strip()
            continue
        number = _number(value)
        case[name] = (number, unit) if number is not None else str(value)
    return case


def _number(value):
    if isinstance(value, (int, float, np.number)) and not isinstance(value, bool):
        return float(value)
    try:
        return float(str(value).strip())
    except ValueError:
        return None


def _allowed(name, unit, alpha):
    """The model's domain for an input, in the column's own unit."""
    lo, lo_in, hi, hi_in, _ = DOMAIN[{"q": "radial_stress"}.get(name, name)]
    unit = unit or cases.unit_for(name, alpha)
    si = cases.unit_for(name, alpha)

    def show(v):
        return f"{ureg.Quantity(v, si).to(unit).magnitude:g}" if unit and si else f"{v:g}"

    text = f"{'≥' if lo_in else '>'} {show(lo)}"
    if np.isfinite(hi):
        text += f" and {'≤' if hi_in else '<'} {show(hi)}"
    return text + (f" {unit}" if unit else "")


def run_cases(frame, system="si"):
    """Resolve and predict every row; returns (output DataFrame, list of row errors).

    Each error is ``(row number, message)`` with rows numbered from 1 as in the file's
    data. Bad rows stay in the output with their error and blank results.
    """
    headers = parse_headers(frame.columns)
    by_name = {name: (column, unit) for column, (name, unit) in headers.items()}
    errors, resolved, good = [], [], []
    for i, (_, row) in enumerate(frame.iterrows()):
        try:
            resolved.append(cases.resolve(_row_case(row, headers)))
            good.append(i)
        except cases.CaseError as err:
            column, unit = by_name.get(err.field, (err.field, ""))
            what = "missing" if err.value is None else f"{err.value!r} is not allowed"
            errors.append((i + 1, f"row {i + 1}: {column}: {what}; allowed: {err.allowed}"))
    # the model's domain, row by row, reported in the column's own unit
    if resolved:
        for j, problem in cases.row_problems(resolved).items():
            i = good[j]
            name = {"radial_stress": "q"}.get(problem.field, problem.field)
            column, unit = by_name.get(name, (name, ""))
            alpha = resolved[j].get("deflection_exponent")
            alpha = alpha.value if alpha else 1.0
            shown = row_value(frame.iloc[i], column) if column in frame.columns else problem.value
            allowed = (_allowed(name, unit, alpha) if name in cases.INPUTS and name in by_name
                       else problem.allowed)
            errors.append((i + 1, f"row {i + 1}: {column}: {shown!r} is not allowed; "
                                  f"allowed: {allowed}"))
    bad = {n - 1 for n, _ in errors}
    keep = [j for j, i in enumerate(good) if i not in bad]
    out_rows = pd.DataFrame(index=range(len(frame)))
    for column in headers:
        if headers[column][0] in PASS_THROUGH:
            out_rows[column] = frame[column].values
    computed = None
    groups = {}
    for j in keep:
        groups.setdefault(resolved[j]["law"].method, []).append(j)
    for law, members in groups.items():
        rows = [resolved[j] for j in members]
        try:
            result = cases.predict_resolved(rows)
        except ValueError as err:  # a derived quantity out of range: find the rows one by one
            result = None
            for j in members:
                try:
                    single = cases.predict_resolved([resolved[j]])
                except ValueError as single_err:
                    errors.append((good[j] + 1, f"row {good[j] + 1}: {single_err}"))
                    continue
                part = cases.result_frame(single, [resolved[j]], system)
                part.index = [good[j]]
                computed = part if computed is None else pd.concat([computed, part])
            continue
        part = cases.result_frame(result, rows, system)
        part.index = [good[j] for j in members]
        computed = part if computed is None else pd.concat([computed, part])
    if computed is not None:
        out_rows = out_rows.join(computed.sort_index())
    errors.sort()
    messages = {n - 1: m.split(": ", 1)[1] for n, m in errors}
    out_rows["error [-]"] = [messages.get(i, "") for i in range(len(frame))]
    return out_rows, errors


def row_value(row, column):
    value = row[column]
    return value.item() if isinstance(value, np.generic) else value


def write_table(frame, path):
    """Write a result table as CSV or XLSX, by the file's suffix, atomically."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".xlsx"):
        raise TableError(f"{path}: unknown output type {suffix!r}; allowed: .csv, .xlsx")
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    if suffix == ".csv":
        frame.to_csv(tmp, index=False)
    else:
        frame.to_excel(tmp, index=False, engine="openpyxl")
    tmp.replace(path)
