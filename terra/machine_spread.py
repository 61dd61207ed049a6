"""How sure a machine's results are: its probability of moving on each soil and the
percentiles of the softest soil it crosses, over the uncertainty module's Latin hypercube.

Every axle's wheels are sampled with :func:`terra.uncertainty.sample_arguments` from the
declared ranges of their own rows (:func:`terra.uncertainty.case_ranges`), at one set of
Latin-hypercube points. The columns of the hypercube are mapped so that what one tire is
stays one tire: the soil's and the model's uncertain inputs (K, q from the cone index, k,
the law) have one column each, shared by every axle; a tire's own (p0, and the factors on
δ and R0/W) have one column per distinct tire of the machine, shared by the axles that
use it. Axles on two different tires draw their constants independently. A candidate tire
tried on the whole machine is one tire.

A sample in which some axle's wheels are outside the model (δ reaching the radius,
R0/W ≥ 1) is left out of the machine's sample (``excluded``). The probability of moving
is over the samples left; the percentiles of the limit are sample values, eq. 31's
scatter included in the cone index, as :mod:`terra.mobility_spread` takes them.

>>> from terra.io.machine import Machine, Axle, Spec
>>> from terra.units import KGF, KGF_CM2
>>> loader = Machine("loader", (Axle(2, 3000 * KGF, True, 0, np.nan),
...                             Axle(2, 2200 * KGF, True, 0, np.nan)),
...                  (Spec("tire", "17.5-25-12PR-Y67A"),), 1.1 * KGF_CM2, (),
...                  required_pull=1500 * KGF)
>>> s = spread(loader, ["volcanic-clay-w75.5"], n=64, seed=1)
>>> lo, mid, hi = s.percentiles["minimum_cone_index"][0, 0, 0] / KGF_CM2
>>> bool(lo < mid < hi), round(float(s.probability_moves[0, 0, 0]), 2)
(True, 1.0)
"""

from dataclasses import dataclass

import numpy as np

from . import mobility
from .io.parameters import check_samples
from .io.schema import FIELDS
from .machine import Wheels, machine_cases, limits, moves
from .mobility_spread import percentiles_of, limit_cone_index
from .uncertainty import (PERCENTILES, case_ranges, fresh_seed, hypercube, outside_model,
                          sample_arguments)

#: Machine case × sample pairs per part at most (memory: each pair scans the q grid).
PAIRS = 100_000
#: The limits whose percentiles are given (SI, Pa).
LIMITS = ("minimum_q", "minimum_cone_index")


@dataclass(frozen=True)
class MachineSpread:
    """The probability of moving and the limit's percentiles, of shape (T, S, P)."""

    n: int
    seed: int
    probability_moves: np.ndarray   #: on each soil as given (its q sampled where uncertain)
    percentiles: dict               #: limit → (T, S, P, 3): p05, p50, p95 (SI; NaN: none)
    excluded: np.ndarray            #: share of samples outside the model
    columns: tuple                  #: the hypercube's columns, per tire where a tire's own


def hypercube_columns(ranges, blocks):
    """The hypercube's columns and, per axle, the column of each of ``ranges.names``:
    one column per shared input, one per tire (``blocks``: each axle's tire) for a
    tire's own inputs. The first tire's are the names themselves, so a one-tire machine
    samples as a case of ``terra predict --uncertainty`` would."""
    names = list(ranges.names)
    own = [n for n in names if n in FIELDS and FIELDS[n].owner == "tire"]
    columns = names + [f"{n} (tire {b + 1})" for b in range(1, int(max(blocks)) + 1)
                       for n in own]
    index = [[columns.index(n if b == 0 or n not in own else f"{n} (tire {b + 1})")
              for n in names] for b in blocks]
    return tuple(columns), np.array(index, dtype=int)


def sample(mc, ranges, u, index, rows):
    """The machine cases ``rows`` × every sample, flat: (Wheels of len(rows)·n cases,
    outside (len(rows), n)). ``u`` are the hypercube's points, ``index`` each axle's
    columns (:func:`hypercube_columns`)."""
    n = len(u)
    w, args, bad = mc.wheels, [], np.zeros((len(rows), n), dtype=bool)
    for axle, columns in enumerate(index):
        own = mobility.take(w.args[axle], rows)
        tire, soil, load, slip, law, k = sample_arguments(
            own, ranges.take(mc.table_rows[axle][rows]), u[:, columns])
        tire, outside = outside_model(tire, load)
        bad |= outside
        args.append(mobility.flat_arguments((tire, soil, load, slip, law, k)))
    repeat = lambda a: np.repeat(a[rows], n)  # noqa: E731
    return Wheels(tuple(args), w.wheels, w.driven, repeat(w.required_pull),
                  repeat(w.grade_resistance), repeat(w.maximum_slip)), bad


def spread(machine, soils=None, pressures=None, tires=None, n=400, seed=None,
           with_limits=True, progress=None):
    """The :class:`MachineSpread` of a machine (or of :class:`~terra.machine.MachineCases`)
    on its soils, pressures and tires (as :func:`terra.machine.machine_cases`).
    ``with_limits=False`` gives the probability of moving only (the limits scan every
    sample: the costly part). ``progress``, if given, is called with the cases done."""
    n = check_samples(n, "samples")
    seed = fresh_seed() if seed is None else int(seed)
    mc = machine if not hasattr(machine, "axles") else machine_cases(
        machine, soils, pressures, tires)
    m, shape = mc.wheels.m, mc.shape
    ranges = case_ranges(mc.table)
    columns, index = hypercube_columns(ranges, mc.blocks)
    u = hypercube(columns, n, seed)
    u_q = u[:, ranges.names.index("q")] if "q" in ranges.names else np.full(n, 0.5)
    probability, excluded = np.full(m, np.nan), np.full(m, np.nan)
    percentiles = {k: np.full((m, len(PERCENTILES)), np.nan) for k in LIMITS}
    todo = np.flatnonzero(~mc.outside)
    step = max(1, PAIRS // n)
    for start in range(0, todo.size, step):
        rows = todo[start:start + step]
        w, bad = sample(mc, ranges, u, index, rows)
        ok = moves(w, np.arange(w.m))[0].reshape(bad.shape)
        computed = (~bad).sum(axis=1)
        with np.errstate(all="ignore"):
            probability[rows] = np.where(computed > 0, (ok & ~bad).sum(axis=1) / computed,
                                         np.nan)
        excluded[rows] = bad.mean(axis=1)
        if with_limits:
            q = limits(w, with_notes=False)[0].reshape(bad.shape)
            percentiles["minimum_q"][rows] = percentiles_of(q, bad)
            percentiles["minimum_cone_index"][rows] = percentiles_of(
                limit_cone_index(q, u_q[None, :]), bad)
        if progress is not None:
            progress(len(rows))
    return MachineSpread(n, seed, probability.reshape(shape),
                         {k: v.reshape(shape + (len(PERCENTILES),)) for k, v in
                          percentiles.items()} if with_limits else {},
                         excluded.reshape(shape), columns)
