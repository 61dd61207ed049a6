"""How far to trust each number: the declared ranges of what the paper does not give, propagated.

:func:`declared_ranges` reads each estimate's and assumption's range from
``terra/data/uncertainty.csv`` (a case may give its own, ``<name>_low``/``_high``);
:func:`propagate` runs a Latin hypercube of them through the model (percentiles over the
samples not immobilised, and each state's probability); :func:`sensitivity` gives Sobol
total-order indices. The bands cover the assumptions, not the model's own form error
(docs/uncertainty.md).

The 14.00-24 10PR tire on the volcanic clay of w = 98.2 % at its Table 1 load and
pressure: K, p0, k, the law, R0/W and δ are uncertain; q is Table 2's.

>>> from terra.io.cases import resolve_case
>>> table = resolve_case({"tire": "14.00-24-10PR-FG", "soil": "volcanic-clay-w98.2"})
>>> sorted(n for n, on in case_ranges(table).active.items() if on.any())  # doctest: +NORMALIZE_WHITESPACE
['carcass_pressure', 'deflection', 'k', 'law', 'rigid_rolling_resistance_coefficient',
 'shear_modulus']
>>> p = propagate(table, n=400, seed=1)
>>> lo, mid, hi = p.percentiles["sinkage"][0]
>>> bool(lo < mid < hi), round(float(sum(p.probabilities[s][0] for s in p.probabilities)), 12)
(True, 1.0)
"""

import warnings
from dataclasses import dataclass, fields, replace
from functools import lru_cache
from importlib import resources

import numpy as np
import pandas as pd

from .equations.elastic_tire import LAWS
from .fig20 import fig20_fit
from .io.cases import ESTIMATED, SOURCE_DEFAULT, SOURCE_EQ31, model_arguments, replaced
from .io.parameters import MAX_SAMPLES, check_samples
from .io.schema import RANGE_BOUNDS, unit_for
from .io.values import factor
from .model import STATES, compiled_engine, predict, rigid_ground
from .units import KGF_CM2

RANGES_FILE = "uncertainty.csv"
#: The results whose spread is reported.
OUTPUTS = ("sinkage", "rolling_resistance", "drawbar_pull", "net_drawbar_pull", "torque")
PERCENTILES = (5.0, 50.0, 95.0)
#: Derived inputs, uncertain where the constant they come from is an estimate and the
#: case does not give them directly.
GOVERNED_BY = {"deflection": "deflection_coefficient",
               "rigid_rolling_resistance_coefficient": "hysteresis"}
#: Case × sample pairs in one model call at most: bounds the memory of a large table
#: (about 0.6 KB a pair: some 650 MB a chunk, docs/uncertainty.md); never fewer than one
#: case's samples, whose percentiles need them all at once.
CHUNK = max(1_000_000, MAX_SAMPLES)
#: The seed of the reports' samples (design and validation), printed where used.
DEFAULT_SEED = 1977


@dataclass(frozen=True)
class Range:
    """One declared range: what it applies to, its shape and bounds, and its source."""

    quantity: str
    applies_to: tuple      #: sources of the case's value that make it uncertain
    distribution: str      #: uniform, triangular (mode at the case's value), student-t (q), choice
    low: float             #: SI, or a factor on the case's value when ``relative``
    high: float
    relative: bool
    source: str            #: "assumption", "literature" or "regression"
    reasoning: str


@lru_cache(maxsize=None)
def declared_ranges():
    """{quantity: :class:`Range`} from ``terra/data/uncertainty.csv``, bounds in SI."""
    with resources.files("terra.data").joinpath(RANGES_FILE).open(encoding="utf-8") as f:
        frame = pd.read_csv(f, dtype=str, keep_default_na=False)
    out = {}
    for row in frame.itertuples(index=False):
        relative = row.scale == "relative"
        scale = 1.0 if relative or not row.unit else factor(row.unit, unit_for(row.quantity))
        bound = lambda text: float(text) * scale if text else np.nan  # noqa: E731
        out[row.quantity] = Range(row.quantity, tuple(row.applies_to.split(",")),
                                  row.distribution, bound(row.low), bound(row.high), relative,
                                  row.source, row.reasoning)
    return out


@dataclass(frozen=True)
class CaseRanges:
    """Per row of a case table: which inputs are uncertain, and how.

    For each quantity of :func:`declared_ranges`: ``active`` (bool per row),
    ``distribution`` (per row: the declared one, or ``"uniform"`` for a user's range),
    ``low``/``mode``/``high`` in SI (for q's Student t: scale, centre and degrees of
    freedom; for δ and R0/W, factors on the value computed per sample, a user's range
    divided by the case's own value so that it follows a sweep), and ``origin``
    ("declared" or "user").
    """

    active: dict
    distribution: dict
    low: dict
    mode: dict
    high: dict
    factor: dict
    origin: dict

    @property
    def names(self):
        return tuple(self.active)

    def take(self, mask):
        """The ranges of the rows in ``mask`` (or at the positions given)."""
        pick = lambda d: {k: np.asarray(v)[mask] for k, v in d.items()}  # noqa: E731
        return CaseRanges(*(pick(getattr(self, f.name)) for f in fields(self)))

    def repeat(self, n):
        """One row's ranges for ``n`` points of a sweep."""
        pick = lambda d: {k: np.repeat(np.asarray(v)[:1], n) for k, v in d.items()}  # noqa: E731
        return CaseRanges(*(pick(getattr(self, f.name)) for f in fields(self)))


def case_ranges(table, ranges=None):
    """The :class:`CaseRanges` of a :class:`terra.io.cases.CaseTable`."""
    ranges = declared_ranges() if ranges is None else ranges
    n, v = table.n, table.values

    def sources(name):
        codes = table.sources.get(name)
        if codes is None:
            return np.full(n, "", dtype=object)
        return np.array([(table.source_list[c] or ("",))[0] for c in codes], dtype=object)

    # the words of the ranges file's applies_to, as the input layer's sources
    kinds = {"estimate": ESTIMATED, "assumption": ESTIMATED, "default": (SOURCE_DEFAULT,),
             "eq. (31)": (SOURCE_EQ31,)}
    out = {f.name: {} for f in fields(CaseRanges)}
    for name, spec in ranges.items():
        allowed = tuple(s for a in spec.applies_to for s in kinds.get(a.strip(), (a.strip(),)))
        if name == "law":
            declared = ~table.extra["law_given"]
        elif name in GOVERNED_BY:
            declared = np.isnan(v[name]) & np.isin(sources(GOVERNED_BY[name]), allowed)
        else:
            declared = np.isin(sources(name), allowed)
        nominal = v[name] if name in v else np.full(n, np.nan)
        low, mode, high = (np.full(n, np.nan) for _ in range(3))
        if spec.distribution == "student-t":         # q from eq. 31: the fit's scatter
            fit = fig20_fit()
            ci = v["cone_index"] / KGF_CM2
            scale = fit.prediction_stderr(np.nan_to_num(ci)) * KGF_CM2
            low, mode, high = scale, nominal, np.full(n, fit.n - 2.0)  # scale, centre, dof
        elif spec.distribution != "choice":
            if spec.relative:
                low, mode, high = spec.low * nominal, nominal, spec.high * nominal
            else:
                low = np.fmin(spec.low, nominal)
                high = np.fmax(spec.high, nominal)
                mode = nominal
        factor = np.full(n, name in GOVERNED_BY and spec.relative)
        if name in GOVERNED_BY:                      # a factor on the value per sample
            low, mode, high = (np.full(n, spec.low), np.ones(n), np.full(n, spec.high))
        distribution = np.full(n, spec.distribution, dtype=object)
        origin = np.where(declared, "declared", "").astype(object)
        if name in RANGE_BOUNDS:                     # the case's own range wins
            lo_name, hi_name = RANGE_BOUNDS[name]
            user = ~np.isnan(v[lo_name]) & ~np.isnan(v[hi_name])
            scale = np.ones(n)
            if name in GOVERNED_BY and user.any():   # as factors on the case's own δ, R0/W
                scale = np.where(user, _rigid_ground_values(table)[name], 1.0)
            low = np.where(user, v[lo_name] / scale, low)
            high = np.where(user, v[hi_name] / scale, high)
            mode = np.where(user, 0.5 * (v[lo_name] + v[hi_name]) / scale, mode)
            distribution[user] = "uniform"
            factor = np.where(user, name in GOVERNED_BY, factor)
            origin[user] = "user"
            declared = declared | user
        for key, value in (("active", declared & table.ok), ("distribution", distribution),
                           ("low", low), ("mode", mode), ("high", high), ("factor", factor),
                           ("origin", origin)):
            out[key][name] = value
    return CaseRanges(**out)


def _rigid_ground_values(table):
    """The case's own δ and R0/W on hard ground (given, or eqs. 14 and 16)."""
    tire, _, load, *_ = model_arguments(table)
    deflection, coefficient = rigid_ground(tire, load)
    return {"deflection": deflection, "rigid_rolling_resistance_coefficient": coefficient}


def _quantile(name, u, dist, low, mode, high):
    """Inverse CDF of each row's distribution at the uniforms ``u`` (rows × samples)."""
    from scipy import stats         # lazy, as qmc and SALib below: off terra predict's path

    low, mode, high = (np.asarray(a, dtype=float)[:, None] for a in (low, mode, high))
    dist = np.asarray(dist)
    values = np.broadcast_to(mode, u.shape).copy()
    shared = u.ndim == 2 and u.strides[0] == 0   # every row the same uniforms (one sample)
    for kind in np.unique(dist):                 # each distribution only where it is used
        rows = dist == kind
        uu, lo, mo, hi = u[rows], low[rows], mode[rows], high[rows]
        width = hi - lo
        if kind == "uniform":
            values[rows] = lo + uu * width
        elif kind == "triangular":
            safe = np.where(width > 0, width, 1.0)
            c = np.clip((mo - lo) / safe, 0.0, 1.0)
            values[rows] = np.where(width > 0, _by_distinct_rows(
                lambda q, c, lo, scale: stats.triang.ppf(q, c, loc=lo, scale=scale),
                uu, shared, c, lo, safe), lo)
        elif kind == "student-t":                # low holds the scale, high the dof
            # scipy's ppf is the standard one × scale + loc: the standard t once per dof
            standard = _by_distinct_rows(stats.t.ppf, uu, shared, np.where(hi > 0, hi, 1.0))
            values[rows] = np.where(lo > 0, standard * np.where(lo > 0, lo, 1.0) + mo, mo)
    if name == "q":                              # the t's far tail cannot give q ≤ 0
        values = np.maximum(values, 0.05 * mode)
    return values


def _by_distinct_rows(ppf, u, shared, *params):
    """``ppf(u, *params)`` (params: columns, one value per row), computed once per distinct
    row of parameters where every row has the same uniforms (``shared``): a sweep's
    points share their samples. The same values as computing every row."""
    if not shared or len(u) < 2:
        return ppf(u, *params)
    table = np.column_stack([np.broadcast_to(p, (len(u), 1))[:, 0] for p in params])
    distinct, inverse = np.unique(table, axis=0, return_inverse=True)
    return ppf(u[:1], *(distinct[:, [i]] for i in range(len(params))))[inverse.ravel()]


def sample_arguments(arguments, ranges, u):
    """The model's arguments for every case × sample.

    ``arguments`` is ``(Tire, Soil, load, slip, law, k)`` of m cases (arrays of shape
    (m,)); ``ranges`` their :class:`CaseRanges`; ``u`` uniforms of shape (s, d) with one
    column per name of ``ranges`` (in order). Returns the arguments with shape (m, s).
    """
    tire, soil, load, slip, law, k = arguments
    m, s = len(np.atleast_1d(load)), len(u)
    grid = lambda a: np.broadcast_to(np.asarray(a, dtype=float).reshape(-1, 1)  # noqa: E731
                                     if np.ndim(a) else a, (m, s)).copy()
    tire = replace(tire, **{f.name: grid(getattr(tire, f.name)) for f in fields(tire)})
    soil = replace(soil, **{f.name: grid(getattr(soil, f.name)) for f in fields(soil)})
    load, slip, k = grid(load), grid(slip), grid(k)
    law = np.broadcast_to(np.asarray(law, dtype=object).reshape(-1, 1), (m, s)).copy()
    draws = {}
    for j, name in enumerate(ranges.names):
        on = ranges.active[name]
        if not on.any():
            continue
        if ranges.distribution[name][on][0] == "choice" and name == "law":
            pick = np.asarray(list(LAWS), dtype=object)[(u[:, j] >= 0.5).astype(int)]
            law[on] = pick
            continue
        draws[name] = (on, _quantile(name, np.broadcast_to(u[:, j], (m, s)),
                                     ranges.distribution[name], ranges.low[name],
                                     ranges.mode[name], ranges.high[name]))

    def put(obj, attr, name):
        if name in draws and name not in GOVERNED_BY:
            on, value = draws[name]
            getattr(obj, attr)[on] = value[on]

    put(tire, "carcass_pressure", "carcass_pressure")
    put(soil, "shear_modulus", "shear_modulus")
    put(soil, "radial_stress", "q")
    if "k" in draws:
        k[draws["k"][0]] = draws["k"][1][draws["k"][0]]
    if draws.keys() & GOVERNED_BY.keys():
        # δ and R0/W at each sample's p0, then the sampled factor (or the user's range)
        with np.errstate(all="ignore"):
            deflection, coefficient = rigid_ground(tire, load)
        for name, value in (("deflection", deflection),
                            ("rigid_rolling_resistance_coefficient", coefficient)):
            if name in draws:
                on, drawn = draws[name]
                fixed = np.where(ranges.factor[name][:, None], value * drawn, drawn)
                getattr(tire, name)[on] = fixed[on]
    return tire, soil, load, slip, law, k


def outside_model(tire, load):
    """Samples the model cannot take (δ reaching the radius, R0/W ≥ 1), and the arguments
    with a harmless stand-in there, so that one such sample does not stop the others."""
    with np.errstate(all="ignore"):
        deflection, coefficient = rigid_ground(tire, load)
    radius = 0.5 * tire.diameter
    bad = ~(deflection < radius) | ~(coefficient < 1.0)
    if bad.any():
        tire = replace(tire, deflection=np.where(bad, 0.5 * radius, tire.deflection),
                       rigid_rolling_resistance_coefficient=np.where(
                           bad, 0.0, tire.rigid_rolling_resistance_coefficient))
    return tire, bad


@dataclass(frozen=True)
class Propagation:
    """Percentiles and state probabilities of m cases over ``n`` samples."""

    n: int
    seed: int
    percentiles: dict       #: result name → (m, 3) array: p05, p50, p95 (SI)
    probabilities: dict     #: state → (m,) array, over the samples the model can take
    names: tuple            #: the uncertain inputs sampled (in any row)
    excluded: np.ndarray = None  #: (m,) share of samples outside the model (δ ≥ r, R0/W ≥ 1)


def _chunks(m, n):
    """Slices of m cases, each with at most :data:`CHUNK` case × sample pairs."""
    step = max(1, CHUNK // max(n, 1))
    return [slice(start, start + step) for start in range(0, m, step)]


def propagate(table, n=1000, seed=None, mask=None, progress=None, **si_values):
    """Latin-hypercube propagation of every row's uncertain inputs through :func:`terra.predict`.

    ``si_values`` replace inputs as in :func:`terra.io.cases.predict_table` (e.g.
    ``slip=1.0``). Rows with an error, or outside ``mask``, give NaN. Percentiles are
    taken over the samples that are not immobilised; NaN where every sample is.
    Rows are run in chunks of at most :data:`CHUNK` case × sample pairs; ``progress``,
    if given, is called with the number of rows done after each chunk.
    """
    n = check_samples(n, "samples")
    seed = fresh_seed() if seed is None else int(seed)
    ranges = case_ranges(table)
    ok = table.ok if mask is None else table.ok & mask
    names = tuple(k for k in ranges.names if ranges.active[k][ok].any())
    percentiles = {name: np.full((table.n, len(PERCENTILES)), np.nan) for name in OUTPUTS}
    probabilities = {state: np.full(table.n, np.nan) for state in STATES}
    excluded = np.full(table.n, np.nan)
    rows = np.flatnonzero(ok)
    u = hypercube(ranges.names, n, seed)
    for chunk in _chunks(len(rows), n):
        part = rows[chunk]
        chosen = np.zeros(table.n, dtype=bool)
        chosen[part] = True
        arguments = replaced(model_arguments(table, chosen), chosen, **si_values)
        spread = _propagate_chunk(arguments, ranges.take(part), u, seed)
        for name in OUTPUTS:
            percentiles[name][part] = spread.percentiles[name]
        for state in STATES:
            probabilities[state][part] = spread.probabilities[state]
        excluded[part] = spread.excluded
        if progress is not None:
            progress(len(part))
    return Propagation(n, seed, percentiles, probabilities, names, excluded)


def propagate_arguments(arguments, ranges, n, seed):
    """:func:`propagate` for the model's arguments of m cases (arrays of shape (m,)).

    The same ``n`` Latin-hypercube points (seed ``seed``) serve every case, so the
    cases of a sweep share their samples and a band drawn over the sweep is smooth.
    Cases are run in chunks of at most :data:`CHUNK` case × sample pairs.
    """
    n = check_samples(n, "samples")
    u = hypercube(ranges.names, n, seed)
    m = len(np.atleast_1d(arguments[2]))
    chunks = _chunks(m, n)
    if len(chunks) == 1:
        return _propagate_chunk(arguments, ranges, u, seed)
    parts = [_propagate_chunk(_take_arguments(arguments, c), ranges.take(c), u, seed)
             for c in chunks]
    return Propagation(
        n, int(seed), {k: np.concatenate([p.percentiles[k] for p in parts]) for k in OUTPUTS},
        {k: np.concatenate([p.probabilities[k] for p in parts]) for k in STATES},
        tuple(k for k in ranges.names if ranges.active[k].any()),
        np.concatenate([p.excluded for p in parts]))


def hypercube(names, n, seed):
    """The n Latin-hypercube points (n × one column per name) that every case shares."""
    from scipy.stats import qmc

    return qmc.LatinHypercube(d=max(len(names), 1), seed=int(seed)).random(n)


def _take_arguments(arguments, chunk):
    """The model's arguments (arrays of shape (m,), or scalars) of the cases *chunk*."""
    tire, soil, load, slip, law, k = arguments
    m = len(np.atleast_1d(load))

    def pick(a):     # a value of every case, or one for all (a scalar, shape (1,))
        return a[chunk] if np.ndim(a) and np.shape(a)[0] == m else a

    return (replace(tire, **{f.name: pick(getattr(tire, f.name)) for f in fields(tire)}),
            replace(soil, **{f.name: pick(getattr(soil, f.name)) for f in fields(soil)}),
            pick(load), pick(slip), pick(law), pick(k))


def _propagate_chunk(arguments, ranges, u, seed):
    """:func:`propagate_arguments` of cases that fit one chunk, at the points *u*."""
    n = len(u)
    result, bad = _run(sample_arguments(arguments, ranges, u))
    percentiles = {}
    # percentiles of the cases with a value only: an all-NaN case (immobilised
    # throughout) would warn, and muting that (catch_warnings) is not safe in threads
    with np.errstate(all="ignore"):
        for name in OUTPUTS:
            values = np.where(bad, np.nan, getattr(result, name))
            some = ~np.isnan(values).all(axis=1)
            percentiles[name] = np.full((len(values), len(PERCENTILES)), np.nan)
            if some.any():
                percentiles[name][some] = np.nanpercentile(values[some], PERCENTILES,
                                                           axis=1).T
        computed = (~bad).sum(axis=1)
        probabilities = {state: ((result.state == state) & ~bad).sum(axis=1) / computed
                         for state in STATES}
    names = tuple(k for k in ranges.names if ranges.active[k].any())
    return Propagation(n, int(seed), percentiles, probabilities, names, bad.mean(axis=1))


def fresh_seed():
    """A new seed from the operating system's entropy, to be recorded with the result."""
    return int(np.random.SeedSequence().entropy % 2**32)


def sensitivity(arguments, ranges, outputs=("sinkage", "rolling_resistance"), n=512,
                seed=0):
    """Sobol total-order indices of one case's results to each of its uncertain inputs.

    Saltelli's sample and Jansen's estimators from SALib, over the case's uncertain
    inputs mapped from the unit hypercube through their declared distributions (the law,
    a choice, as u < 0.5 or not). ``arguments`` and ``ranges`` are of one case (arrays of
    shape (1,)). Samples where the tire is immobilised have no rut depth or resistance:
    they are given the largest sampled value (being stuck is the worst outcome), and the
    probability of being immobilised gets its own indices when it lies strictly between
    0 and 1 (column ``immobilised``).

    Returns
    -------
    pandas.DataFrame
        Index: the uncertain inputs; columns: each output (and ``immobilised``); values
        ST in [0, 1] (NaN where the output does not vary). ``attrs["stuck"]`` holds the
        share of immobilised samples, ``attrs["n"]`` the model runs.
    """
    from SALib.analyze import sobol as analyze
    from SALib.sample import sobol as sample

    names = [k for k in ranges.names if ranges.active[k][0]]
    columns = list(outputs)
    if not names:
        return pd.DataFrame(index=pd.Index([], name="input"), columns=columns, dtype=float)
    problem = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    x = sample.sample(problem, n, calc_second_order=False, seed=seed)
    u = np.full((len(x), len(ranges.names)), 0.5)
    for j, name in enumerate(names):
        u[:, ranges.names.index(name)] = x[:, j]
    u = np.clip(u, 1e-12, 1 - 1e-12)                 # the t inverse CDF at 0 or 1
    result, bad = _run(sample_arguments(arguments, ranges, u))
    stuck = (result.state[0] == "immobilised") | bad[0]
    indices = {}
    for name in outputs:
        y = np.asarray(getattr(result, name)[0], dtype=float).copy()
        if stuck.all():
            indices[name] = np.full(len(names), np.nan)
            continue
        y[stuck] = np.nanmax(y)
        indices[name] = _total_order(analyze, problem, y, seed)
    if 0 < stuck.mean() < 1:
        indices["immobilised"] = _total_order(analyze, problem, stuck.astype(float), seed)
    frame = pd.DataFrame(indices, index=pd.Index(names, name="input"))
    frame.attrs.update(stuck=float(stuck.mean()), n=len(x))
    return frame


def _total_order(analyze, problem, y, seed):
    if np.ptp(y) <= 1e-12 * max(np.abs(y).max(), 1e-300):
        return np.full(problem["num_vars"], np.nan)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        si = analyze.analyze(problem, y, calc_second_order=False, seed=seed)
    return np.clip(np.asarray(si["ST"], dtype=float), 0.0, 1.0)


#: From this many case × sample pairs the compiled engine runs them, where installed:
#: a report's bands (about 270,000) then cost a third of the CPU, for numba's import
#: (about 0.4 s, once per process).
COMPILED_FROM = 100_000


def _run(arguments):
    """predict on sampled arguments: (Result, mask of samples outside the model)."""
    tire, soil, load, slip, law, k = arguments
    tire, bad = outside_model(tire, load)
    compiled = load.size >= COMPILED_FROM and compiled_engine("auto") is not None
    engine = "numba" if compiled else "auto"
    first = law.flat[0]
    law = first if (law == first).all() else law.astype(str)   # one law: no string array
    with np.errstate(all="ignore"):
        return predict(tire, soil, load, slip, law, k, engine=engine), bad
