"""How sure a mobility limit is: the limits over the uncertain inputs' Latin hypercube.

The same declared ranges and samples as :mod:`terra.uncertainty` (K, p0, k, the law,
R0/W and δ where they are estimates or assumptions; a case's own ranges). Per sample,
:func:`terra.mobility.limits` gives the q limits. The cone-index limits carry eq. 31's
scatter as well: the soil at cone index CI has q = 0.7 CI − 0.6 + ε, with ε from
Student's t scaled by the standard error of a new soil about the Fig. 20 line at CI, so
the sample's limit CI* solves 0.7 CI* − 0.6 + ε(CI*) = q*, and is at least 0.857 kgf/cm²,
where the line gives q = 0 (below it eq. 31 describes no soil). Percentiles are sample values
(the empirical quantile, no interpolation), so that "with 95 % confidence" reads as it
should: at the p95 of ``minimum_cone_index_self_propelled`` the share of samples that
self-propel reaches 0.95. A sample that never moves within the scan counts as an
infinitely firm limit: a percentile that falls on such samples is empty.

>>> from terra.io.cases import resolve_case
>>> table = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2"})
>>> s = spread_table(table, n=64, seed=1)
>>> lo, mid, hi = s.percentiles["minimum_cone_index_self_propelled"][0] / KGF_CM2
>>> bool(lo < mid < hi), round(float(s.probability_self_propelled[0]), 2)
(True, 1.0)
"""

from dataclasses import dataclass, replace

import numpy as np

from . import mobility
from .equations.cone_index import (PAPER_INTERCEPT_KGF_CM2, PAPER_SLOPE,
                                   radial_stress_from_cone_index)
from .fig20 import fig20_fit
from .io.cases import model_arguments
from .io.parameters import check_samples
from .uncertainty import (PERCENTILES, hypercube, outside_model, case_ranges, fresh_seed,
                          sample_arguments)
from .units import KGF_CM2

#: The limits whose percentiles are given (SI, Pa).
LIMITS = ("minimum_q_towed", "minimum_q_self_propelled", "minimum_cone_index_towed",
          "minimum_cone_index_self_propelled")
#: Case × sample pairs per call of the limits (memory: each pair scans the q grid).
PAIRS = 100_000


@dataclass(frozen=True)
class MobilitySpread:
    """Percentiles of the limits and the probability of self-propelling, of m cases."""

    n: int
    seed: int
    percentiles: dict                   #: limit → (m, 3): p05, p50, p95 (SI; NaN: none)
    probability_self_propelled: np.ndarray  #: (m,) on the case's own soil
    excluded: np.ndarray                #: (m,) share of samples outside the model


def limit_cone_index(q_limit, u):
    """CI* with 0.7 CI* − 0.6 + ε(CI*) = q*, ε = t⁻¹(u) × the Fig. 20 standard error at CI*;
    at least the line's zero, 0.6/0.7 kgf/cm².

    ``q_limit`` [Pa] and the uniforms ``u`` broadcast; NaN (no limit) stays NaN.
    """
    from scipy import stats         # lazy: as in terra.uncertainty

    fit = fig20_fit()
    t = stats.t.ppf(np.clip(u, 1e-12, 1 - 1e-12), fit.n - 2)
    q = np.asarray(q_limit, dtype=float) / KGF_CM2
    ci = (q - PAPER_INTERCEPT_KGF_CM2) / PAPER_SLOPE
    for _ in range(8):              # the error's scale varies slowly with CI: a few steps
        ci = (q - PAPER_INTERCEPT_KGF_CM2 - t * fit.prediction_stderr(ci)) / PAPER_SLOPE
    # below the line's zero eq. 31 gives no soil: a limit there is the line's lower end
    return np.fmax(ci, -PAPER_INTERCEPT_KGF_CM2 / PAPER_SLOPE) * KGF_CM2


def percentiles_of(values, bad):
    """Empirical p05/p50/p95 over each row's samples (no interpolation); NaN = never moves."""
    ranked = np.where(bad, np.nan, np.where(np.isnan(values), np.inf, values))
    with np.errstate(all="ignore"):
        out = np.nanpercentile(ranked, PERCENTILES, axis=1, method="inverted_cdf").T
    return np.where(np.isfinite(out), out, np.nan)


def spread_arguments(arguments, ranges, demand=None, n=400, seed=0):
    """The :class:`MobilitySpread` of m cases: model arguments of shape (m,) and their
    :class:`terra.uncertainty.CaseRanges`; ``demand`` a :class:`terra.mobility.Demand`."""
    n = check_samples(n, "samples")
    seed = int(seed)
    args = mobility.flat_arguments(arguments)
    m = len(args[2])
    demand = mobility.full_demand(demand, m)
    u = hypercube(ranges.names, n, seed)
    u_q = u[:, ranges.names.index("q")] if "q" in ranges.names else np.full(n, 0.5)
    percentiles = {name: np.full((m, len(PERCENTILES)), np.nan) for name in LIMITS}
    probability, excluded = np.full(m, np.nan), np.full(m, np.nan)
    step = max(1, PAIRS // n)
    for start in range(0, m, step):
        rows = np.arange(start, min(m, start + step))
        tire, soil, load, slip, law, k = sample_arguments(mobility.take(args, rows),
                                                          ranges.take(rows), u)
        tire, bad = outside_model(tire, load)
        flat = mobility.flat_arguments((tire, soil, load, slip, law, k))
        d = mobility.Demand(*(np.repeat(getattr(demand, f)[rows], n) for f in
                              ("required_pull", "maximum_slip", "maximum_sinkage")))
        q_towed, q_self, _ = mobility.limits(flat, d)
        shape = (len(rows), n)
        values = {"minimum_q_towed": q_towed.reshape(shape),
                  "minimum_q_self_propelled": q_self.reshape(shape)}
        for which in ("towed", "self_propelled"):
            values[f"minimum_cone_index_{which}"] = limit_cone_index(
                values[f"minimum_q_{which}"], u_q[None, :])
        for name in LIMITS:
            percentiles[name][rows] = percentiles_of(values[name], bad)
        moves = mobility.moves_at(flat, d, flat[1].radial_stress, which=(1,))[1].reshape(shape)
        computed = (~bad).sum(axis=1)
        with np.errstate(all="ignore"):
            probability[rows] = np.where(computed > 0, (moves & ~bad).sum(axis=1) / computed,
                                         np.nan)
        excluded[rows] = bad.mean(axis=1)
    return MobilitySpread(n, seed, percentiles, probability, excluded)


def spread_table(table, n=400, seed=None, progress=None):
    """:func:`spread_arguments` for every computable row of a case table (NaN elsewhere);
    ``progress``, if given, is called with the number of rows done after each part."""
    n = check_samples(n, "samples")
    seed = fresh_seed() if seed is None else int(seed)
    ok = table.ok
    percentiles = {name: np.full((table.n, len(PERCENTILES)), np.nan) for name in LIMITS}
    probability, excluded = np.full(table.n, np.nan), np.full(table.n, np.nan)
    rows = np.flatnonzero(ok)
    ranges = case_ranges(table)
    step = max(1, PAIRS // n)
    for start in range(0, len(rows), step):
        part = rows[start:start + step]
        chosen = np.zeros(table.n, dtype=bool)
        chosen[part] = True
        s = spread_arguments(model_arguments(table, chosen), ranges.take(part),
                             mobility.table_demand(table, chosen), n, seed)
        for name in LIMITS:
            percentiles[name][part] = s.percentiles[name]
        probability[part], excluded[part] = s.probability_self_propelled, s.excluded
        if progress is not None:
            progress(len(part))
    return MobilitySpread(n, seed, percentiles, probability, excluded)


def probability_self_propelled(arguments, ranges, demand=None, n=400, seed=0, cone_index=None):
    """The share of samples that self-propel, for each of m cases (the cells of a map).

    One case's ``arguments`` serve every cone index given; ``ranges`` are the m cases'
    (``CaseRanges.repeat``).
    With ``cone_index`` [Pa, shape (m,)], each case's q is eq. 31's at that CI, drawn with
    the fit's scatter (as a case whose q comes from its cone index). NaN where eq. 31
    gives no q (CI ≤ 0.857 kgf/cm²).
    """
    args = mobility.flat_arguments(arguments)
    m = max(len(args[2]), np.size(cone_index) if cone_index is not None else 1)
    tire, soil, load, slip, law, k = args if len(args[2]) == m else \
        mobility.take(args, np.zeros(m, dtype=int))
    if cone_index is not None:
        ci = np.broadcast_to(np.asarray(cone_index, dtype=float), (m,))
        q = radial_stress_from_cone_index(ci, check=False)
        fit = fig20_fit()
        given = np.isfinite(q)
        soil = replace(soil, radial_stress=np.where(given, q, 1.0))
        ranges = replace(ranges, **{
            "active": dict(ranges.active, q=given),
            "distribution": dict(ranges.distribution, q=np.full(m, "student-t", dtype=object)),
            "low": dict(ranges.low, q=fit.prediction_stderr(ci / KGF_CM2) * KGF_CM2),
            "mode": dict(ranges.mode, q=np.where(given, q, 1.0)),
            "high": dict(ranges.high, q=np.full(m, fit.n - 2.0))})
    n = check_samples(n, "samples")
    u = hypercube(ranges.names, n, int(seed))
    demand = mobility.full_demand(demand, m)
    sampled = sample_arguments((tire, soil, load, slip, law, k), ranges, u)
    s_tire, bad = outside_model(sampled[0], sampled[2])
    flat = mobility.flat_arguments((s_tire,) + tuple(sampled[1:]))
    d = mobility.Demand(*(np.repeat(getattr(demand, f), n) for f in
                          ("required_pull", "maximum_slip", "maximum_sinkage")))
    moves = mobility.moves_at(flat, d, flat[1].radial_stress, which=(1,))[1].reshape(m, n)
    computed = (~bad).sum(axis=1)
    with np.errstate(all="ignore"):
        out = np.where(computed > 0, (moves & ~bad).sum(axis=1) / computed, np.nan)
    return np.where(given, out, np.nan) if cone_index is not None else out
