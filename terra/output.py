"""``terra predict``'s output: the inputs used and the results of a case table, as columns.

One row per case, ``name [unit]`` headers, in SI or the paper's units; with ``--models``
the cone-index models' columns, with ``--uncertainty`` the percentiles and state
probabilities, with ``--mobility`` the softest soil each tire crosses and its operating
point (:mod:`terra.mobility`). :class:`Layout` fixes the input columns, so that the parts
of a file predicted apart agree on them.

>>> from terra.io.cases import resolve_case
>>> table = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2",
...                       "inflation_pressure": "1.2 kgf/cm**2"})
>>> frame, _ = predict_output(table, system="paper")
>>> str(frame["state [-]"][0]), round(float(frame["sinkage [cm]"][0]), 2)
('elastic', 4.54)
"""

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .crosscheck import (CROSS_CHECK_ASSUMPTIONS, PEER_LIMIT_COLUMNS, cross_check_cases,
                         cross_check_cone_index, minimum_cone_index)
from .io.cases import derived, estimated_inputs, model_arguments, predict_table
from .io.errors import InputError
from .io.schema import FIELDS, INPUTS, unit_for
from .io.values import factor
from .mobility import COLUMNS as MOBILITY_COLUMNS
from .mobility import engine as mobility_engine, mobility, table_demand
from .mobility_spread import spread_table
from .model import Result
from .uncertainty import PERCENTILES, propagate
from .units import convert, paper_unit


#: What ``terra predict`` writes: the tables' types, and Parquet.
SUFFIXES = (".csv", ".xlsx", ".parquet")


def run_options(cases, system, models=(), samples=None, seed=None, mobile=False,
                columns=None):
    """A run's options, as a Parquet output's file metadata keeps them; with the cases
    file's ``columns``, the inputs it named (what reads back as a cases file)."""
    from . import __version__  # lazy: the package's own version, at call time

    out = {"terra": __version__, "cases": Path(cases).name, "units": system,
           "models": list(models), "uncertainty_samples": samples, "seed": seed,
           "mobility": bool(mobile)}
    if columns is not None:
        out["inputs"] = [c.name for c in columns]
    return out


def write_output(frame, path, metadata=None, compression=None):
    """``terra predict``'s output frame into ``path`` by its suffix, atomically; Parquet
    with the run's ``metadata`` (:func:`run_options`) and ``compression``."""
    if Path(path).suffix.lower() == ".parquet":
        from .parquet_files import DEFAULT_COMPRESSION, write_parquet  # lazy: pyarrow

        return write_parquet(frame, path, metadata, compression or DEFAULT_COMPRESSION)
    from .table_files import write_table  # lazy: beside the Parquet writer's

    return write_table(frame, path)


def predict_output(table, system="si", models=(), samples=None, seed=None, layout=None,
                   progress=None, mobile=False, mobility_progress=None, spread_progress=None,
                   as_frame=True):
    """``terra predict`` for a resolved table: its output frame and the propagation.

    ``samples`` (with ``seed``) adds the uncertainty columns (:func:`~terra.uncertainty.propagate`,
    which calls ``progress``); ``mobile`` the mobility columns (:func:`table_mobility`,
    which calls ``mobility_progress``), with ``samples`` their spread as well
    (:func:`terra.mobility_spread.spread_table` with the propagation's seed, which calls
    ``spread_progress``); the other arguments are those of :func:`output_frame`.
    """
    # one engine whatever the rows (predict's "auto" turns on the size of the call): the
    # parts of a file, however cut, give the numbers of one pass
    result = predict_table(table, engine=mobility_engine())
    propagation = None
    if samples:
        propagation = propagate(table, samples, seed, progress=progress)
    moves = None
    if mobile:
        moves = table_mobility(table, mobility_progress)
        if samples:
            moves = replace(moves, spread=spread_table(table, samples, propagation.seed,
                                                       progress=spread_progress))
    return output_frame(table, result, system, models, propagation, layout, moves,
                        as_frame), propagation


#: Rows whose mobility is computed together: its scans hold about 30 kB a row, so memory
#: stays bounded whatever the file (each row's numbers do not depend on its block).
MOBILITY_BLOCK = 10_000


@dataclass(frozen=True)
class TableMobility:
    """The mobility of a table's rows, as the output shows it."""

    values: dict               #: column of :data:`terra.mobility.COLUMNS` → (n,) SI array
    notes: np.ndarray          #: per row, "; "-joined ("" when none)
    spread: object = None      #: :class:`terra.mobility_spread.MobilitySpread`, or None


def table_mobility(table, progress=None):
    """:func:`terra.mobility.mobility` of a table's good rows, as a :class:`TableMobility`
    over all its rows: NaN and no note where a row has an error.
    Computed :data:`MOBILITY_BLOCK` rows at a time; ``progress(rows)`` after each block."""
    values = {name: np.full(table.n, np.nan) for name, _, _ in MOBILITY_COLUMNS}
    notes = np.full(table.n, "", dtype=object)
    good = np.flatnonzero(table.ok)
    for start in range(0, len(good), MOBILITY_BLOCK):
        rows = np.zeros(table.n, dtype=bool)
        rows[good[start:start + MOBILITY_BLOCK]] = True
        moves = mobility(model_arguments(table, rows), table_demand(table, rows))
        for name in values:
            values[name][rows] = getattr(moves, name)
        notes[rows] = moves.notes
        if progress is not None:
            progress(int(rows.sum()))
    return TableMobility(values, notes)


def peer_limits(table, result, models):
    """The peers' mobility limits (:func:`terra.crosscheck.minimum_cone_index`) of every
    row, for the demand of :func:`terra.mobility.table_demand` and the δ of ``result``
    (eq. 14): ``(CrossCheck, models with a limit)``; NaN and no note where a row has an
    error. None when no model chosen has a limit."""
    keys = tuple(k for k in models if k in PEER_LIMIT_COLUMNS)
    if not keys:
        return None
    v, demand, ok = table.values, table_demand(table), table.ok
    check = minimum_cone_index(demand.required_pull, demand.maximum_slip, v["width"],
                               v["diameter"], v["load"], np.asarray(result.deflection, float),
                               v["section_height"], keys)
    values = {name: np.where(ok, value, np.nan) for name, value in check.values.items()}
    return replace(check, values=values, notes=np.where(ok, check.notes, "")), keys


@dataclass(frozen=True)
class Layout:
    """Which input columns an output has, so that partitions of a file can agree on them.

    ``inputs``: the inputs with a value in some row, in :data:`INPUTS` order. ``alphas``:
    per input whose unit carries α (a1), the α of its rows, sorted; each gets a column.
    """

    inputs: tuple = ()
    alphas: tuple = ()         #: ((name, (α, ...)), ...)

    def union(self, other):
        """The layout of two tables' rows together: what one output of both shows."""
        names = set(self.inputs) | set(other.inputs)
        alphas = {}
        for name, values in (*self.alphas, *other.alphas):
            alphas[name] = alphas.get(name, set()) | set(values)
        return Layout(tuple(n for n in INPUTS if n in names),
                      tuple((n, tuple(sorted(alphas[n]))) for n in INPUTS if n in alphas))


#: The demand the mobility columns always show (the values used, defaults filled in).
MOBILITY_SHOWN = ("required_pull", "maximum_slip")
#: A Layout's α for a1 in one column whose unit keeps ``alpha``: the row's α
#: (``deflection_exponent``), for an output whose columns are fixed before any row is read.
ANY_ALPHA = "alpha"


def header_layout(columns, models=(), mobile=False):
    """The :class:`Layout` a file's header fixes before any row is read: the inputs its
    ``columns`` name, and those the models and the mobility columns always show; a1 in
    one column whose unit keeps α (:data:`ANY_ALPHA`). A Parquet output's schema."""
    named = {c.name for c in columns}
    inputs = tuple(n for n in INPUTS if n in named
                   or (models and n in ("section_height", "cone_index"))
                   or (mobile and n in MOBILITY_SHOWN))
    return Layout(inputs, tuple((n, ANY_ALPHA) for n in inputs if "alpha" in FIELDS[n].si))


def _shown_inputs(table, models, mobile=False):
    """The inputs as the output shows them: with models, the CI they used in good rows;
    with mobility, the demand used in good rows (the defaults where a cell is empty)."""
    values = dict(table.values)
    if models:
        values["cone_index"] = np.where(table.ok, cross_check_cone_index(table)[0],
                                        values["cone_index"])
    if mobile:
        demand = table_demand(table)
        for name in MOBILITY_SHOWN:
            values[name] = np.where(table.ok, getattr(demand, name), values[name])
    return values


def output_layout(table, models=(), mobile=False):
    """The :class:`Layout` of :func:`output_frame` for ``table`` on its own (with the
    mobility columns when ``mobile``)."""
    values, alpha = _shown_inputs(table, models, mobile), table.alpha()
    inputs = tuple(n for n in INPUTS if not np.isnan(values[n]).all()
                   or (models and n == "section_height") or (mobile and n in MOBILITY_SHOWN))
    alphas = tuple((n, tuple(float(a) for a in np.unique(alpha[~np.isnan(values[n])])))
                   for n in inputs if "alpha" in FIELDS[n].si)
    return Layout(inputs, alphas)


def output_frame(table, result, system="si", models=(), propagation=None, layout=None,
                 moves=None, as_frame=True):
    """The inputs used and the results, one row per case, ``name [unit]`` headers.

    ``system`` is ``"si"`` or ``"paper"`` (kgf, cm, kgf/cm², kgf·m, degrees). Rows with an
    error keep their labels and inputs, with the error in ``error [-]``. ``models`` (keys
    of :data:`terra.crosscheck.MODEL_KEYS`) adds each model's columns after Fujimoto's,
    with the cone index they used in ``cone_index`` and why a model's cells are empty in
    ``warnings``. ``propagation`` (a :class:`terra.uncertainty.Propagation` of the rows)
    adds ``<name> p05/p50/p95 [unit]`` for each spread result, ``probability_<state>``,
    the sample count, the share of samples left out as outside the model, and the seed.
    ``layout`` (default: :func:`output_layout` of ``table``) chooses the input columns.
    ``as_frame=False`` returns the columns as a mapping of arrays, for Parquet: a frame
    of them would copy every number.
    ``moves`` (a :class:`TableMobility` of the rows) adds its columns after Fujimoto's
    results, shows the ``required_pull`` and ``maximum_slip`` used (and ``maximum_slip``
    among the estimated inputs where it is the default) and joins its notes to
    ``warnings``; with ``propagation``, its spread's ``<limit> p05/p50/p95 [unit]`` after
    the results' and ``probability_self_propelled`` after the states'; with ``models``,
    the peers' limits (:func:`peer_limits`) after the models' columns.
    """
    check = cross_check_cases(table, result, models) if models else None
    mobile = moves is not None
    peers = peer_limits(table, result, models) if mobile else None
    layout = output_layout(table, models, mobile) if layout is None else layout
    data = {}
    for name in ("case", "tire", "soil"):
        if name in table.columns:
            data[table.columns[name].header] = table.text[name]
    alpha = table.alpha()
    values = _shown_inputs(table, models, mobile)
    alphas = dict(layout.alphas)
    for name in layout.inputs:
        data.update(_input_columns(name, values[name], alpha, system, alphas.get(name, ())))
    data["law [-]"] = table.law
    estimated = estimated_inputs(table)
    if mobile:          # the default maximum_slip is an assumption: said where it is used
        assumed = table.ok & np.isnan(table.values["maximum_slip"])
        estimated = np.where(assumed, _joined_with(estimated, "maximum_slip", " "), estimated)
    data["estimated_inputs [-]"] = estimated
    for name, unit in Result.units().items():
        if name == "law":
            continue
        value = getattr(result, name)
        if name == "state":
            data["state [-]"] = value
            continue
        _put(data, name, value, unit, system)
    if mobile:
        for name, unit, _ in MOBILITY_COLUMNS:
            _put(data, name, moves.values[name], unit, system)
    if propagation is not None:
        units = Result.units()
        spread = [] if moves is None or moves.spread is None else \
            [(name, moves.spread.percentiles[name], unit) for name, unit, _ in MOBILITY_COLUMNS
             if name in moves.spread.percentiles]
        for name, values, unit in [(n, v, units[n]) for n, v in
                                   propagation.percentiles.items()] + spread:
            for j, p in enumerate(PERCENTILES):
                _put(data, f"{name} p{p:02.0f}", values[:, j], unit, system)
        for state, values in propagation.probabilities.items():
            data[f"probability_{state} [-]"] = values
        if spread:
            data["probability_self_propelled [-]"] = moves.spread.probability_self_propelled
        data["uncertainty_samples [-]"] = np.where(table.ok, propagation.n, 0)
        data["uncertainty_excluded [-]"] = propagation.excluded
        data["uncertainty_seed [-]"] = propagation.seed
    warnings = _joined(table.warnings, table.n)
    if mobile:
        warnings = _joined_with(warnings, moves.notes)
    if check:
        for name, unit in check[0].units(models).items():
            _put(data, name, check[0].values[name], unit, system)
        warnings = _joined_with(warnings, check[0].notes)
    if peers:
        for key in peers[1]:
            name, unit, _ = PEER_LIMIT_COLUMNS[key]
            _put(data, name, peers[0].values[name], unit, system)
        warnings = _joined_new(warnings, peers[0].notes)
    if check:
        from_rim = derived(table, "section_height")
        data["cross_check_assumptions [-]"] = np.where(
            ~table.ok, "", np.where(from_rim, CROSS_CHECK_ASSUMPTIONS + "; h = (D − rim "
                                    "diameter)/2 from the tire designation",
                                    CROSS_CHECK_ASSUMPTIONS))
    data["warnings [-]"] = warnings
    data["error [-]"] = _joined({i: [_row_message(e)] for i, e in table.errors.items()},
                                table.n)
    if as_frame:
        return pd.DataFrame(data)
    return {k: np.full(table.n, v) if np.ndim(v) == 0 else v for k, v in data.items()}


def _put(data, name, values, unit, system):
    """Column ``name [unit]`` of SI ``values``, in the paper's unit with ``"paper"``."""
    target = paper_unit(unit) if system == "paper" else unit
    data[f"{name} [{target or '-'}]"] = convert(values, unit, target)


def _joined_new(texts, more):
    """:func:`_joined_with`, leaving out the notes of ``more`` that a row already has."""
    out = np.asarray(texts, dtype=object).copy()
    for i in np.flatnonzero(np.asarray(more) != ""):
        have = out[i].split("; ") if out[i] else []
        out[i] = "; ".join(have + [n for n in more[i].split("; ") if n not in have])
    return out


def _joined_with(texts, more, separator="; "):
    """Per row, ``texts`` and ``more`` joined by ``separator`` (either may be empty)."""
    texts, more = np.asarray(texts, dtype=object), np.asarray(more, dtype=object)
    return np.where((texts != "") & (more != ""), texts + separator + more, texts + more)


def _joined(per_row, n):
    out = np.full(n, "", dtype=object)
    for i, texts in per_row.items():
        out[i] = "; ".join(texts)
    return out


def _row_message(err):
    """An error without its file and row (the output row says which)."""
    return str(InputError(err.allowed, column=err.column, value=err.value, problem=err.problem))


def _input_columns(name, values, alpha, system, alphas=()):
    """An input column in the chosen system; a1's unit depends on α: a column per α."""
    if "alpha" not in FIELDS[name].si:
        unit = unit_for(name, system=system)
        return {f"{name} [{unit or '-'}]": convert(values, unit_for(name), unit)}
    out = {}
    given = ~np.isnan(values)
    if alphas == ANY_ALPHA:
        si = FIELDS[name].si
        if system != "paper":
            return {f"{name} [{si}]": values}
        column = np.full(len(values), np.nan)
        for a in np.unique(alpha[given]):
            rows = given & (alpha == a)
            column[rows] = values[rows] / factor(unit_for(name, a, "paper"), unit_for(name, a))
        return {f"{name} [{FIELDS[name].paper}]": column}
    for a in alphas:
        unit = unit_for(name, a, system)
        column = np.where(given & (alpha == a), values, np.nan)
        out[f"{name} [{unit}]"] = column / factor(unit.replace("alpha", f"{a:g}"),
                                                  unit_for(name, a)) \
            if unit != unit_for(name, a) else column
    return out
